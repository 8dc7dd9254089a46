// Animated WebP decoded with libwebp's own demuxer (independent of the
// encoder's code path): every frame as RGBA, with its timestamp.
#pragma once

#include <gtest/gtest.h>
#include <webp/demux.h>

#include <cstdint>
#include <vector>

namespace safeprio::reports::testing {

struct WebpFrames {
  int width = 0, height = 0, frames = 0, loop = -1;
  std::vector<std::vector<std::uint8_t>> rgba;
  std::vector<int> timestamps_ms;
};

inline WebpFrames decode_webp(const std::vector<std::uint8_t>& bytes) {
  WebpFrames d;
  WebPData data{bytes.data(), bytes.size()};
  WebPAnimDecoderOptions options;
  EXPECT_TRUE(WebPAnimDecoderOptionsInit(&options));
  options.color_mode = MODE_RGBA;
  WebPAnimDecoder* decoder = WebPAnimDecoderNew(&data, &options);
  if (!decoder) {
    ADD_FAILURE() << "not an animated WebP libwebp can decode";
    return d;
  }
  WebPAnimInfo info;
  EXPECT_TRUE(WebPAnimDecoderGetInfo(decoder, &info));
  d.width = static_cast<int>(info.canvas_width);
  d.height = static_cast<int>(info.canvas_height);
  d.frames = static_cast<int>(info.frame_count);
  d.loop = static_cast<int>(info.loop_count);
  while (WebPAnimDecoderHasMoreFrames(decoder)) {
    std::uint8_t* pixels = nullptr;
    int timestamp = 0;
    if (!WebPAnimDecoderGetNext(decoder, &pixels, &timestamp)) {
      ADD_FAILURE() << "frame " << d.rgba.size() << " does not decode";
      break;
    }
    d.rgba.emplace_back(pixels, pixels + static_cast<std::size_t>(4 * d.width * d.height));
    d.timestamps_ms.push_back(timestamp);
  }
  WebPAnimDecoderDelete(decoder);
  return d;
}

}  // namespace safeprio::reports::testing
