// The report's animation: decoded with libwebp's own demuxer, independent of
// the encoder's code path.
#include "safeprio/reports/report.hpp"

#include "reports/synthetic_dirs.hpp"
#include "reports/webp_frames.hpp"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include <cmath>
#include <fstream>
#include <iterator>

namespace safeprio::reports {
namespace {

namespace fs = std::filesystem;

using testing::decode_webp;

TEST(Animation, DecodesToOneFramePerQuarterSecondOfDifferentImages) {
  const fs::path dir = fs::path(SAFEPRIO_BINARY_DIR) / "test_output" / "reports" / "animation";
  fs::remove_all(dir);
  testing::SyntheticRun cfg;
  testing::write_run_dir(dir, cfg);
  const RunData run = load_run(dir);
  const ReportAnimation a = run_animation(run);
  ASSERT_FALSE(a.webp.empty());
  const testing::WebpFrames d = decode_webp(a.webp);
  // One frame at t = 0, 0.25, ... up to the last recorded instant.
  const int expected = static_cast<int>(std::floor(cfg.duration_s / 0.25 + 1e-9)) + 1 +
                       (std::fmod(cfg.duration_s, 0.25) > 1e-9 ? 1 : 0);
  EXPECT_EQ(d.frames, expected);
  EXPECT_EQ(a.frames, expected);
  ASSERT_EQ(static_cast<int>(d.rgba.size()), expected);
  EXPECT_EQ(d.width, 480);
  EXPECT_EQ(d.height, 400);
  EXPECT_EQ(d.loop, 0);  // forever
  EXPECT_EQ(d.timestamps_ms.front(), 100);  // each frame shown 100 ms (its end time)
  EXPECT_EQ(d.timestamps_ms.back(), 100 * expected);
  // The scene moves: every frame differs from the one before, in many pixels.
  for (std::size_t i = 1; i < d.rgba.size(); ++i) {
    std::size_t changed = 0;
    for (std::size_t p = 0; p < d.rgba[i].size(); p += 4)
      changed += (d.rgba[i][p] != d.rgba[i - 1][p] || d.rgba[i][p + 1] != d.rgba[i - 1][p + 1] ||
                  d.rgba[i][p + 2] != d.rgba[i - 1][p + 2])
                     ? 1
                     : 0;
    EXPECT_GT(changed, 100u) << "frame " << i;
  }
  // Not blank: the first frame has ink (non-white pixels).
  std::size_t ink = 0;
  for (std::size_t p = 0; p < d.rgba[0].size(); p += 4) ink += (d.rgba[0][p] < 200 || d.rgba[0][p + 2] < 200) ? 1 : 0;
  EXPECT_GT(ink, 1000u);
  // write_report writes the same bytes next to the PNGs.
  write_report(dir);
  std::ifstream in(dir / "animation.webp", std::ios::binary);
  const std::vector<std::uint8_t> file{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  EXPECT_EQ(file, a.webp);
}

// The MP4 decoded with OpenCV's VideoCapture (the backend's decoder, not the
// encoder's code path): the same frame count and size, and frames that move.
TEST(Animation, Mp4DecodesToTheSameFramesWhereTheBackendHasAnEncoder) {
  const fs::path dir = fs::path(SAFEPRIO_BINARY_DIR) / "test_output" / "reports" / "animation_mp4";
  fs::remove_all(dir);
  testing::SyntheticRun cfg;
  testing::write_run_dir(dir, cfg);
  const ReportAnimation a = run_animation(load_run(dir));
  ASSERT_FALSE(a.webp.empty());
  write_report(dir);
  std::ifstream md_in(dir / "report.md");
  const std::string md{std::istreambuf_iterator<char>(md_in), std::istreambuf_iterator<char>()};
  if (a.mp4.empty()) {
    EXPECT_FALSE(a.mp4_note.empty());
    EXPECT_NE(md.find("No MP4"), std::string::npos);
    EXPECT_FALSE(fs::exists(dir / "animation.mp4"));
    GTEST_SKIP() << "no MP4 encoder in OpenCV's video backend: " << a.mp4_note;
  }
  EXPECT_TRUE(a.mp4_codec == "avc1" || a.mp4_codec == "mp4v") << a.mp4_codec;
  EXPECT_NE(md.find("[animation.mp4](animation.mp4)"), std::string::npos);
  ASSERT_TRUE(fs::exists(dir / "animation.mp4"));
  EXPECT_EQ(fs::file_size(dir / "animation.mp4"), a.mp4.size());
  cv::VideoCapture capture((dir / "animation.mp4").string());
  ASSERT_TRUE(capture.isOpened());
  std::vector<cv::Mat> frames;
  for (cv::Mat frame; capture.read(frame);) frames.push_back(frame.clone());
  ASSERT_EQ(static_cast<int>(frames.size()), a.frames);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].cols, 480) << "frame " << i;
    EXPECT_EQ(frames[i].rows, 400) << "frame " << i;
  }
  // Lossy codec: count pixels that change clearly (> 40 of 255 in some channel).
  for (std::size_t i = 1; i < frames.size(); ++i) {
    cv::Mat diff;
    cv::absdiff(frames[i], frames[i - 1], diff);
    std::vector<cv::Mat> channels;
    cv::split(diff, channels);
    const cv::Mat largest = cv::max(cv::max(channels[0], channels[1]), channels[2]);
    EXPECT_GT(cv::countNonZero(largest > 40), 100) << "frame " << i;
  }
  EXPECT_NEAR(capture.get(cv::CAP_PROP_FPS), 10.0, 1e-6);
}

TEST(Animation, WithoutARolloutThereIsNoAnimationAndTheReportSaysWhy) {
  const fs::path dir = fs::path(SAFEPRIO_BINARY_DIR) / "test_output" / "reports" / "animation_none";
  fs::remove_all(dir);
  testing::write_run_dir(dir);
  fs::remove(dir / "best_rollout.csv");
  const ReportAnimation a = run_animation(load_run(dir));
  EXPECT_TRUE(a.webp.empty());
  ASSERT_FALSE(a.problems.empty());
  write_report(dir);
  EXPECT_FALSE(fs::exists(dir / "animation.webp"));
  EXPECT_FALSE(fs::exists(dir / "animation.mp4"));
}

}  // namespace
}  // namespace safeprio::reports
