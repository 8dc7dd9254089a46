// Decoding and probing rendered PNGs in tests.
#pragma once

#include "safeprio/reports/color.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace safeprio::reports::testing {

inline cv::Mat decode(const std::vector<std::uint8_t>& png) { return cv::imdecode(png, cv::IMREAD_COLOR); }
inline cv::Mat load(const std::filesystem::path& p) { return cv::imread(p.string(), cv::IMREAD_COLOR); }

/// Whole file as bytes (empty when unreadable).
inline std::string read_all(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline Color pixel(const cv::Mat& img, int x, int y) {
  const auto v = img.at<cv::Vec3b>(y, x);
  return {v[2], v[1], v[0]};
}

/// Largest channel difference between two colours.
inline int distance(Color a, Color b) {
  return std::max({std::abs(a.r - b.r), std::abs(a.g - b.g), std::abs(a.b - b.b)});
}

/// Pixels within `tolerance` of colour c.
inline int count_color(const cv::Mat& img, Color c, int tolerance = 20) {
  int n = 0;
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) n += distance(pixel(img, x, y), c) <= tolerance ? 1 : 0;
  }
  return n;
}

/// Fraction of pixels that are not (near) white.
inline double ink_fraction(const cv::Mat& img) {
  return 1.0 - static_cast<double>(count_color(img, colors::kWhite, 8)) / (static_cast<double>(img.rows) * img.cols);
}

/// Is colour c within `tolerance` somewhere in the (2r+1)² neighbourhood of (x, y)?
inline bool near(const cv::Mat& img, int x, int y, Color c, int r = 1, int tolerance = 40) {
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      const int xx = x + dx, yy = y + dy;
      if (xx < 0 || yy < 0 || xx >= img.cols || yy >= img.rows) continue;
      if (distance(pixel(img, xx, yy), c) <= tolerance) return true;
    }
  }
  return false;
}

}  // namespace safeprio::reports::testing
