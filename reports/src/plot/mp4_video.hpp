// MP4 video of rendered frames through OpenCV's VideoWriter, where its
// backend (usually FFmpeg) has an encoder: H.264 ('avc1') first, then
// MPEG-4 Part 2 ('mp4v'). Which one opens is decided at run time.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace safeprio::reports {

struct Mp4Video {
  std::vector<std::uint8_t> bytes;  ///< the file; empty when no encoder opened
  std::string codec;                ///< "avc1" or "mp4v" when written
  std::string why_not;              ///< why `bytes` is empty
};

/// Encodes `frames` (8-bit BGR, all the same size) at `fps` frames per
/// second into an MP4 written to a temporary file and read back. Never
/// throws for a missing encoder: the result says why there is no video.
Mp4Video encode_mp4(const std::vector<cv::Mat>& frames, double fps);

}  // namespace safeprio::reports
