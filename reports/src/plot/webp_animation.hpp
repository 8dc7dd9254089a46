// Animated WebP encoding of rendered frames (libwebpmux's WebPAnimEncoder).
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

namespace safeprio::reports {

/// Lossless animated WebP of `frames` (8-bit BGR, all the same size), each
/// shown `frame_ms`, looping forever. Deterministic: same frames ⇒ same bytes.
/// Throws std::runtime_error when libwebp fails.
std::vector<std::uint8_t> encode_webp_animation(const std::vector<cv::Mat>& frames, int frame_ms);

}  // namespace safeprio::reports
