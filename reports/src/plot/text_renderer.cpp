#include "plot/text_renderer.hpp"

#include <opencv2/imgproc.hpp>
#ifdef SAFEPRIO_HAVE_FREETYPE
#include <opencv2/freetype.hpp>
#endif

#include <array>
#include <cmath>
#include <utility>

namespace safeprio::reports {

struct TextRenderer::FreeType {
#ifdef SAFEPRIO_HAVE_FREETYPE
  cv::Ptr<cv::freetype::FreeType2> face;
#endif
};

namespace {

// Hershey glyphs are ASCII; these are the non-ASCII symbols the figures use.
constexpr std::array<std::pair<const char*, const char*>, 24> kAscii{{
    {"\u2212", "-"},      {"\u03b1", "alpha"}, {"\u03c3", "sigma"}, {"\u03c6", "phi"},
    {"\u2016", "||"},     {"\u00b7", "*"},     {"\u2013", "-"},     {"\u2014", "-"},
    {"\u2264", "<="},     {"\u2265", ">="},    {"\u00b1", "+/-"},   {"\u2070", "^0"},
    {"\u00b9", "^1"},     {"\u00b2", "^2"},    {"\u00b3", "^3"},    {"\u2074", "^4"},
    {"\u2075", "^5"},     {"\u2076", "^6"},    {"\u2077", "^7"},    {"\u2078", "^8"},
    {"\u2079", "^9"},     {"\u207b", "-"},     {"\u2099", "_n"},    {"\u2009", " "},
}};

constexpr int kHersheyFont = cv::FONT_HERSHEY_SIMPLEX;
// Hershey simplex capitals are ~22 px tall at scale 1; TrueType px is the em.
double hershey_scale(int px) { return 0.72 * px / 22.0; }
int hershey_thickness(int px) { return px >= 22 ? 2 : 1; }

}  // namespace

TextRenderer::TextRenderer(const std::filesystem::path& font) : ft_(std::make_unique<FreeType>()) {
#ifdef SAFEPRIO_HAVE_FREETYPE
  std::error_code ec;
  if (!font.empty() && std::filesystem::is_regular_file(font, ec)) {
    try {
      ft_->face = cv::freetype::createFreeType2();
      ft_->face->loadFontData(font.string(), 0);
      truetype_ = true;
    } catch (const cv::Exception&) {
      ft_->face.release();
      truetype_ = false;
    }
  }
#else
  (void)font;
#endif
}

TextRenderer::~TextRenderer() = default;

std::string TextRenderer::displayable(const std::string& text) const {
  if (truetype_) return text;
  std::string out = text;
  for (const auto& [from, to] : kAscii) {
    const std::string f = from;
    for (auto pos = out.find(f); pos != std::string::npos; pos = out.find(f, pos)) {
      out.replace(pos, f.size(), to);
      pos += std::string(to).size();
    }
  }
  // Anything else outside ASCII would print as '?': drop it.
  std::string ascii;
  for (unsigned char c : out) {
    if (c < 0x80) ascii += static_cast<char>(c);
  }
  return ascii;
}

cv::Size TextRenderer::measure(const std::string& text, int px) const {
  const int height = static_cast<int>(std::ceil(1.25 * px));
  if (text.empty()) return {0, height};
#ifdef SAFEPRIO_HAVE_FREETYPE
  if (truetype_) {
    int baseline = 0;
    const cv::Size s = ft_->face->getTextSize(text, px, -1, &baseline);
    return {s.width + 1, height};
  }
#endif
  int baseline = 0;
  const cv::Size s = cv::getTextSize(displayable(text), kHersheyFont, hershey_scale(px), hershey_thickness(px), &baseline);
  return {s.width + 1, height};
}

void TextRenderer::draw(cv::Mat& image, const std::string& text, cv::Point top_left, int px, Color color,
                        bool vertical) const {
  if (text.empty()) return;
  const cv::Size box = measure(text, px);
  // Render white-on-black coverage first, then blend: the same path for both
  // fonts, rotation for free, and antialiased edges over any background.
  cv::Mat coverage(box.height, box.width + 2, CV_8UC3, cv::Scalar::all(0));
  const int baseline_y = static_cast<int>(std::lround(0.98 * px));
#ifdef SAFEPRIO_HAVE_FREETYPE
  if (truetype_) {
    ft_->face->putText(coverage, text, {0, baseline_y}, px, cv::Scalar::all(255), -1, cv::LINE_AA, true);
  } else
#endif
  {
    cv::putText(coverage, displayable(text), {0, baseline_y}, kHersheyFont, hershey_scale(px), cv::Scalar::all(255),
                hershey_thickness(px), cv::LINE_AA);
  }
  cv::Mat alpha;
  cv::cvtColor(coverage, alpha, cv::COLOR_BGR2GRAY);
  if (vertical) cv::rotate(alpha, alpha, cv::ROTATE_90_COUNTERCLOCKWISE);
  const cv::Rect target = cv::Rect(top_left, alpha.size()) & cv::Rect(0, 0, image.cols, image.rows);
  if (target.empty()) return;
  const cv::Rect source(target.tl() - top_left, target.size());
  for (int r = 0; r < target.height; ++r) {
    const auto* a = alpha.ptr<std::uint8_t>(source.y + r) + source.x;
    auto* dst = image.ptr<cv::Vec3b>(target.y + r) + target.x;
    for (int c = 0; c < target.width; ++c) {
      if (a[c] == 0) continue;
      const int w = a[c];
      const std::array<int, 3> bgr{color.b, color.g, color.r};
      for (int k = 0; k < 3; ++k) dst[c][k] = static_cast<std::uint8_t>((dst[c][k] * (255 - w) + bgr[static_cast<std::size_t>(k)] * w + 127) / 255);
    }
  }
}

}  // namespace safeprio::reports
