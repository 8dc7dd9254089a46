// Text on OpenCV images: antialiased TrueType through cv::freetype when the
// font loads, OpenCV's Hershey font otherwise (ASCII only, so the few
// non-ASCII symbols the figures use are spelled out).
#pragma once

#include "safeprio/reports/color.hpp"

#include <opencv2/core.hpp>

#include <filesystem>
#include <memory>
#include <string>

namespace safeprio::reports {

class TextRenderer {
 public:
  explicit TextRenderer(const std::filesystem::path& font);
  ~TextRenderer();
  TextRenderer(const TextRenderer&) = delete;
  TextRenderer& operator=(const TextRenderer&) = delete;

  bool truetype() const { return truetype_; }
  /// Box of a single line at font size `px`: width and a line height that
  /// does not depend on the glyphs (so rows of labels align).
  cv::Size measure(const std::string& text, int px) const;
  /// Draws `text` with its box's top-left corner at `top_left`. `vertical`
  /// turns it 90° counter-clockwise (y-axis labels); the box is then
  /// measure().height wide and measure().width tall.
  void draw(cv::Mat& image, const std::string& text, cv::Point top_left, int px, Color color,
            bool vertical = false) const;
  /// The text as this renderer can show it (identity for TrueType).
  std::string displayable(const std::string& text) const;

 private:
  struct FreeType;
  std::unique_ptr<FreeType> ft_;
  bool truetype_ = false;
};

/// Converts a Color (RGB) to OpenCV's BGR scalar.
inline cv::Scalar to_scalar(Color c) { return cv::Scalar(c.b, c.g, c.r); }

}  // namespace safeprio::reports
