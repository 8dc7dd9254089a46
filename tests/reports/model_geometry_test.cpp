// The report's robot is the rollouts' robot: config.yaml's robot.packages
// (relative to config.yaml), then the command line's packages, then the
// environment; its base pose places the meshes in the world.
#include "safeprio/reports/model_geometry.hpp"
#include "safeprio/reports/report.hpp"

#include "common/icub_standing.hpp"
#include "reports/webp_frames.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <tuple>

#include <cstdlib>
#include <numbers>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace safeprio::reports {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
  return text;
}

// A run directory whose robot is the LWR with its meshes behind
// package://lwr_meshes/ and whose config.yaml is RB1 with `robot_extra`.
fs::path dir_of(const std::string& name) { return fs::path(SAFEPRIO_BINARY_DIR) / "test_output" / "reports" / name; }

fs::path run_dir(const std::string& name, const std::string& robot_extra) {
  const fs::path dir = dir_of(name);
  fs::remove_all(dir);
  fs::create_directories(dir / "robot");
  const fs::path lwr = fs::path(SAFEPRIO_SOURCE_DIR) / "assets/robots/kuka_lwr4";
  std::ofstream(dir / "robot/lwr.urdf")
      << replaced(read(lwr / "kuka_lwr4.urdf"), "filename=\"meshes/", "filename=\"package://lwr_meshes/meshes/");
  std::string config = read(fs::path(SAFEPRIO_SOURCE_DIR) / "assets/scenarios/rb1.yaml");
  config = replaced(config, "urdf: ../robots/kuka_lwr4/kuka_lwr4.urdf", "urdf: robot/lwr.urdf\n" + robot_extra);
  std::ofstream(dir / "config.yaml") << config;
  return dir;
}

std::string relative_lwr(const fs::path& dir) {
  return fs::relative(fs::path(SAFEPRIO_SOURCE_DIR) / "assets/robots/kuka_lwr4", dir).string();
}

TEST(RobotGeometryFor, UsesTheScenariosPackagesRelativeToConfigYaml) {
  ::unsetenv("SAFEPRIO_PACKAGE_PATH");
  ::unsetenv("ROS_PACKAGE_PATH");
  const fs::path bare = run_dir("geometry_bare", "");
  std::string why_not;
  EXPECT_EQ(robot_geometry_for(load_run(bare), why_not), nullptr);
  EXPECT_THAT(why_not, ::testing::AllOf(HasSubstr("package 'lwr_meshes' of URI"), HasSubstr("is not known")));

  const fs::path dir = run_dir("geometry_packages", "  packages: {lwr_meshes: " + relative_lwr(dir_of("geometry_packages")) + "}");
  why_not.clear();
  const auto robot = robot_geometry_for(load_run(dir), why_not);
  ASSERT_NE(robot, nullptr) << why_not;
  EXPECT_EQ(robot->joint_names().size(), 7u);
  EXPECT_GE(robot->meshes(Eigen::VectorXd::Zero(7)).size(), 8u);  // base and seven links

  // The command line's packages serve when the scenario has none.
  why_not.clear();
  const auto from_cli = robot_geometry_for(load_run(bare), why_not, {{"lwr_meshes", (fs::path(SAFEPRIO_SOURCE_DIR) / "assets/robots/kuka_lwr4").string()}});
  EXPECT_NE(from_cli, nullptr) << why_not;
}

TEST(RobotGeometryFor, MeshesStandWhereTheBasePoseSaysInTheWorld) {
  const fs::path plain = run_dir("geometry_plain", "  packages: {lwr_meshes: " + relative_lwr(dir_of("geometry_plain")) + "}");
  const fs::path moved = run_dir("geometry_moved", "  packages: {lwr_meshes: " + relative_lwr(dir_of("geometry_moved")) +
                                                       "}\n  base: {xyz: [1, 2, 0.5], rpy_deg: [0, 0, 90]}");
  std::string why_not;
  const auto a = robot_geometry_for(load_run(plain), why_not);
  const auto b = robot_geometry_for(load_run(moved), why_not);
  ASSERT_TRUE(a && b) << why_not;
  Eigen::VectorXd q(7);
  q << 0.1, 1.2, -0.3, -1.1, 0.4, 0.9, 0.2;
  const auto ma = a->meshes(q), mb = b->meshes(q);
  ASSERT_EQ(ma.size(), mb.size());
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.translation() = Eigen::Vector3d(1, 2, 0.5);
  for (std::size_t i = 0; i < ma.size(); ++i)
    EXPECT_LT(((t * ma[i].pose).matrix() - mb[i].pose.matrix()).norm(), 1e-12) << i;
}

// --- a floating base in the filmstrip ---------------------------------------

// The standing iCub's run directory: config.yaml with its contacts and a
// three-row best_rollout.csv, every joint at 0, the root link at (x, y) and at
// the height that puts the soles on the ground (z = 0).
fs::path standing_dir(const std::string& name, double x, double y) {
  const fs::path dir = dir_of(name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "config.yaml") << test::icub_standing_text(SAFEPRIO_SOURCE_DIR, "1");
  std::string why_not;
  const auto robot = robot_geometry_for(load_run(dir), why_not);
  EXPECT_NE(robot, nullptr) << why_not;
  if (!robot) return dir;
  const auto joints = robot->joint_names();
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(joints.size()));
  const double sole_z = robot->link_pose("r_sole_contact", q, Eigen::Isometry3d::Identity())->translation().z();
  std::ofstream csv(dir / "best_rollout.csv");
  csv << "t";
  for (const auto& j : joints) csv << ",q_" << j;
  csv << ",base_x,base_y,base_z,base_qx,base_qy,base_qz,base_qw\n";
  for (const double t : {0.0, 0.5, 1.0}) {
    csv << t;
    for (std::size_t j = 0; j < joints.size(); ++j) csv << ",0";
    csv << "," << x << "," << y << "," << std::setprecision(17) << -sole_z << ",0,0,0,1\n";
  }
  return dir;
}

Color pixel_at(const cv::Mat& img, const Mapping& m, const Eigen::Vector2d& p) {
  const auto v = img.at<cv::Vec3b>(static_cast<int>(std::floor(m.y_px(p.y()))), static_cast<int>(std::floor(m.x_px(p.x()))));
  return {v[2], v[1], v[0]};
}

int channel_distance(Color a, Color b) { return std::max({std::abs(a.r - b.r), std::abs(a.g - b.g), std::abs(a.b - b.b)}); }

// Pixels in the bounding box of a sole's projection (0.1989 × 0.098 ×
// 0.0105 m, its frame at the centre of the lower face), inside the panel's
// plot area, of the filmstrip's sole colour {80, 90, 105}: its outline drawn
// over the robot, and its faces where the foot does not cover them.
int sole_pixels(const cv::Mat& img, const Mapping& m, const View& view, const Eigen::Isometry3d& sole) {
  double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector2d p = view.project(
        sole * Eigen::Vector3d((c & 1 ? 0.5 : -0.5) * 0.1989, (c & 2 ? 0.5 : -0.5) * 0.098, c & 4 ? 0.0105 : 0.0));
    x0 = std::min(x0, m.x_px(p.x()));
    x1 = std::max(x1, m.x_px(p.x()));
    y0 = std::min(y0, m.y_px(p.y()));
    y1 = std::max(y1, m.y_px(p.y()));
  }
  int n = 0;
  for (int r = std::max(0, static_cast<int>(y0)); r <= std::min(img.rows - 1, static_cast<int>(y1)); ++r) {
    for (int c = std::max(0, static_cast<int>(x0)); c <= std::min(img.cols - 1, static_cast<int>(x1)); ++c) {
      if (!m.contains_px(c + 0.5, r + 0.5)) continue;
      const auto v = img.at<cv::Vec3b>(r, c);
      n += std::max({std::abs(v[2] - 80), std::abs(v[1] - 90), std::abs(v[0] - 105)}) <= 8 ? 1 : 0;
    }
  }
  return n;
}

TEST(FilmstripFloatingBase, TheRobotStandsAtItsRecordedBasePoseOnTheGroundWithItsSoles) {
  // The filmstrip's camera (filmstrip.cpp) and its unshaded ground colour.
  const View view = View::oblique(-60.0 * std::numbers::pi / 180.0, 25.0 * std::numbers::pi / 180.0);
  const Color ground{214, 222, 205};
  for (const auto& [name, x, y] : {std::tuple{"standing_origin", 0.0, 0.0}, std::tuple{"standing_moved", 0.3, 0.2}}) {
    const fs::path dir = standing_dir(name, x, y);
    std::string why_not;
    const RunData run = load_run(dir);
    const auto robot = robot_geometry_for(run, why_not);
    ASSERT_NE(robot, nullptr) << why_not;
    auto figures = run_figures(run, robot.get());
    const auto it = std::find_if(figures.begin(), figures.end(), [](const ReportFigure& f) { return f.file == "filmstrip.png"; });
    ASSERT_NE(it, figures.end());
    const cv::Mat img = cv::imdecode(it->figure.png(), cv::IMREAD_COLOR);
    const Mapping& m = it->figure.axes(0).mapping();
    const Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(robot->joint_names().size()));
    Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
    base.translation() = Eigen::Vector3d(x, y, -robot->link_pose("r_sole_contact", q, Eigen::Isometry3d::Identity())->translation().z());
    // Each sole is drawn where the recorded base puts it: pixels of the
    // sole's colour (any shade) inside the bounding box of its projection.
    for (const char* frame : {"r_sole_contact", "l_sole_contact"}) {
      const Eigen::Isometry3d f = *robot->link_pose(frame, q, base);
      EXPECT_NEAR(f.translation().z(), 0.0, 1e-9) << frame;  // standing on the ground
      EXPECT_GT(sole_pixels(img, m, view, f), 40) << name << " " << frame;
      // Not where the model's own base pose (the origin) would put it.
      if (x != 0.0) {
        Eigen::Isometry3d unmoved = f;
        unmoved.translation() -= Eigen::Vector3d(x, y, 0);
        EXPECT_EQ(sole_pixels(img, m, view, unmoved), 0) << name << " " << frame;
      }
    }
    // The ground: around the feet, 0.2 m in front of the right sole (toward the camera's side).
    const Eigen::Vector3d r = robot->link_pose("r_sole_contact", q, base)->translation();
    int ground_seen = 0;
    for (const auto& d : {Eigen::Vector3d(0.2, -0.2, 0), Eigen::Vector3d(-0.2, -0.2, 0), Eigen::Vector3d(0.2, 0.2, 0)})
      ground_seen += channel_distance(pixel_at(img, m, view.project(r + d)), ground) <= 3 ? 1 : 0;
    EXPECT_GE(ground_seen, 2) << name;
  }
}

// The animation draws the same scene: its (lossless) first frame holds the
// ground's fill and the soles' outline colour.
TEST(FilmstripFloatingBase, TheAnimationShowsTheGroundAndTheSoles) {
  const fs::path dir = standing_dir("standing_animation", 0.3, 0.2);
  std::string why_not;
  const RunData run = load_run(dir);
  const auto robot = robot_geometry_for(run, why_not);
  ASSERT_NE(robot, nullptr) << why_not;
  const ReportAnimation a = run_animation(run, robot.get());
  EXPECT_TRUE(a.problems.empty()) << a.problems.front();
  const testing::WebpFrames d = testing::decode_webp(a.webp);
  ASSERT_FALSE(d.rgba.empty());
  int ground = 0, sole = 0;
  const auto& px = d.rgba.front();
  for (std::size_t p = 0; p + 3 < px.size(); p += 4) {
    ground += px[p] == 214 && px[p + 1] == 222 && px[p + 2] == 205 ? 1 : 0;
    sole += std::max({std::abs(px[p] - 80), std::abs(px[p + 1] - 90), std::abs(px[p + 2] - 105)}) <= 8 ? 1 : 0;
  }
  EXPECT_GT(ground, 2000);
  EXPECT_GT(sole, 30);
}

}  // namespace
}  // namespace safeprio::reports
