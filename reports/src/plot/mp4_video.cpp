#include "plot/mp4_video.hpp"

#include <opencv2/videoio.hpp>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <system_error>

#include <unistd.h>

namespace safeprio::reports {
namespace {

namespace fs = std::filesystem;

// A temporary path no other process or thread uses at the same time.
fs::path temporary_mp4() {
  static std::atomic<unsigned> counter{0};
  std::error_code ec;
  fs::path dir = fs::temp_directory_path(ec);
  if (ec) dir = ".";
  return dir / ("safeprio-animation-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ".mp4");
}

}  // namespace

Mp4Video encode_mp4(const std::vector<cv::Mat>& frames, double fps) {
  Mp4Video out;
  if (frames.empty()) {
    out.why_not = "no frames";
    return out;
  }
  const cv::Size size = frames.front().size();
  const fs::path path = temporary_mp4();
  std::string tried;
  for (const char* codec : {"avc1", "mp4v"}) {
    std::error_code ec;
    fs::remove(path, ec);
    cv::VideoWriter writer;
    try {
      writer.open(path.string(), cv::VideoWriter::fourcc(codec[0], codec[1], codec[2], codec[3]), fps, size, true);
    } catch (const cv::Exception&) {
      writer.release();
    }
    if (!writer.isOpened()) {
      tried += tried.empty() ? codec : std::string(", ") + codec;
      continue;
    }
    bool ok = true;
    for (const cv::Mat& frame : frames) {
      if (frame.size() != size || frame.type() != CV_8UC3) {
        ok = false;
        break;
      }
      writer.write(frame);
    }
    writer.release();
    std::ifstream in(path, std::ios::binary);
    std::vector<std::uint8_t> bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    in.close();
    fs::remove(path, ec);
    if (!ok) {
      out.why_not = "frames differ in size or type";
      return out;
    }
    if (bytes.empty()) {
      tried += tried.empty() ? codec : std::string(", ") + codec;
      continue;
    }
    out.bytes = std::move(bytes);
    out.codec = codec;
    return out;
  }
  out.why_not = "OpenCV's video writer has no MP4 encoder here (tried fourcc " + tried +
                "); the animated WebP above shows the same frames";
  return out;
}

}  // namespace safeprio::reports
