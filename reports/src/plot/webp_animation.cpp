#include "plot/webp_animation.hpp"

#include <opencv2/imgproc.hpp>

#include <webp/encode.h>
#include <webp/mux.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace safeprio::reports {

std::vector<std::uint8_t> encode_webp_animation(const std::vector<cv::Mat>& frames, int frame_ms) {
  if (frames.empty()) throw std::runtime_error("WebP animation: no frames");
  const int width = frames.front().cols, height = frames.front().rows;
  WebPAnimEncoderOptions options;
  if (!WebPAnimEncoderOptionsInit(&options)) throw std::runtime_error("WebP animation: libwebp version mismatch");
  options.anim_params.loop_count = 0;  // forever
  const std::unique_ptr<WebPAnimEncoder, decltype(&WebPAnimEncoderDelete)> encoder(
      WebPAnimEncoderNew(width, height, &options), &WebPAnimEncoderDelete);
  if (!encoder) throw std::runtime_error("WebP animation: cannot create the encoder");
  WebPConfig config;
  if (!WebPConfigInit(&config)) throw std::runtime_error("WebP animation: libwebp version mismatch");
  config.lossless = 1;
  config.quality = 25;  // lossless: effort, not fidelity
  config.method = 1;
  int timestamp = 0;
  cv::Mat rgb;
  for (const cv::Mat& frame : frames) {
    if (frame.cols != width || frame.rows != height || frame.type() != CV_8UC3)
      throw std::runtime_error("WebP animation: frames differ in size or type");
    cv::cvtColor(frame, rgb, cv::COLOR_BGR2RGB);
    WebPPicture picture;
    if (!WebPPictureInit(&picture)) throw std::runtime_error("WebP animation: libwebp version mismatch");
    picture.width = width;
    picture.height = height;
    picture.use_argb = 1;
    const bool imported = WebPPictureImportRGB(&picture, rgb.data, static_cast<int>(rgb.step)) != 0;
    const bool added = imported && WebPAnimEncoderAdd(encoder.get(), &picture, timestamp, &config) != 0;
    WebPPictureFree(&picture);
    if (!added)
      throw std::runtime_error(std::string("WebP animation: cannot add a frame: ") +
                               WebPAnimEncoderGetError(encoder.get()));
    timestamp += frame_ms;
  }
  if (!WebPAnimEncoderAdd(encoder.get(), nullptr, timestamp, nullptr))
    throw std::runtime_error("WebP animation: cannot close the animation");
  WebPData data;
  WebPDataInit(&data);
  if (!WebPAnimEncoderAssemble(encoder.get(), &data)) throw std::runtime_error("WebP animation: cannot assemble");
  std::vector<std::uint8_t> bytes(data.bytes, data.bytes + data.size);
  WebPDataClear(&data);
  return bytes;
}

}  // namespace safeprio::reports
