#include "safeprio/reports/mesh_render.hpp"

#include "safeprio/reports/figure.hpp"

#include "reports/test_images.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <numbers>

namespace safeprio::reports {
namespace {

// Every triangle's normal points away from the centroid (closed, outward).
void expect_outward(const TriangleMesh& m) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& v : m.vertices_m) c += v;
  c /= static_cast<double>(m.vertices_m.size());
  for (const auto& t : m.triangles) {
    const auto& a = m.vertices_m[static_cast<std::size_t>(t[0])];
    const auto& b = m.vertices_m[static_cast<std::size_t>(t[1])];
    const auto& d = m.vertices_m[static_cast<std::size_t>(t[2])];
    const Eigen::Vector3d n = (b - a).cross(d - a);
    EXPECT_GT(n.dot((a + b + d) / 3.0 - c), 0.0);
  }
}

double area(const TriangleMesh& m) {
  double s = 0;
  for (const auto& t : m.triangles) {
    const auto& a = m.vertices_m[static_cast<std::size_t>(t[0])];
    s += 0.5 * (m.vertices_m[static_cast<std::size_t>(t[1])] - a).cross(m.vertices_m[static_cast<std::size_t>(t[2])] - a).norm();
  }
  return s;
}

TEST(Meshes, PrimitivesAreClosedOutwardAndHaveTheRightArea) {
  const TriangleMesh box = box_mesh({0.1, 0.2, 0.3});
  EXPECT_EQ(box.triangles.size(), 12u);
  expect_outward(box);
  EXPECT_NEAR(area(box), 8 * (0.1 * 0.2 + 0.2 * 0.3 + 0.1 * 0.3), 1e-12);
  const TriangleMesh sphere = sphere_mesh(0.5, 24, 48);
  expect_outward(sphere);
  EXPECT_NEAR(area(sphere), 4 * std::numbers::pi * 0.25, 0.02 * 4 * std::numbers::pi * 0.25);
  const TriangleMesh cyl = cylinder_mesh(0.1, 0.4, 64);
  expect_outward(cyl);
  EXPECT_NEAR(area(cyl), 2 * std::numbers::pi * 0.1 * 0.4 + 2 * std::numbers::pi * 0.01, 0.01);
}

TEST(Meshes, ConvexHullOfCubeCornersIsTheCube) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 8; ++i) pts.emplace_back(i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1);
  pts.emplace_back(0.2, 0.1, -0.3);  // inside: not a hull vertex of any face
  const TriangleMesh hull = convex_hull_mesh(pts);
  expect_outward(hull);
  for (const auto& t : hull.triangles) {
    for (int i : t) EXPECT_NE(i, 8);
  }
  EXPECT_EQ(hull.triangles.size(), 12u);
  EXPECT_NEAR(area(hull), 24.0, 1e-9);
}

TEST(Meshes, ConvexHullOfManyPointsIsClosedAndContainsThemAll) {
  // Points on and inside a sphere: every point is behind every hull face,
  // every edge is shared by exactly two faces (closed), Euler: F = 2V − 4.
  std::vector<Eigen::Vector3d> pts;
  std::uint64_t s = 12345;
  auto u = [&s] {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(s >> 11) / 9007199254740992.0 * 2.0 - 1.0;
  };
  for (int i = 0; i < 300; ++i) {
    Eigen::Vector3d p(u(), u(), u());
    if (i % 3 != 0) p.normalize();  // two thirds on the surface
    pts.push_back(0.2 * p);
  }
  const TriangleMesh hull = convex_hull_mesh(pts);
  expect_outward(hull);
  std::map<std::pair<int, int>, int> edges;
  std::set<int> used;
  for (const auto& t : hull.triangles) {
    const auto& a = pts[static_cast<std::size_t>(t[0])];
    const Eigen::Vector3d n = (pts[static_cast<std::size_t>(t[1])] - a).cross(pts[static_cast<std::size_t>(t[2])] - a).normalized();
    for (const auto& p : pts) EXPECT_LE(n.dot(p - a), 1e-9);
    for (int k = 0; k < 3; ++k) {
      ++edges[{std::min(t[static_cast<std::size_t>(k)], t[static_cast<std::size_t>((k + 1) % 3)]),
               std::max(t[static_cast<std::size_t>(k)], t[static_cast<std::size_t>((k + 1) % 3)])}];
      used.insert(t[static_cast<std::size_t>(k)]);
    }
  }
  for (const auto& [e, count] : edges) EXPECT_EQ(count, 2);
  EXPECT_EQ(hull.triangles.size(), 2 * used.size() - 4);
}

TEST(Render, TopViewProjectsWorldXYAndSortsFarToNear) {
  const TriangleMesh box = box_mesh({0.5, 0.5, 0.5});
  Eigen::Isometry3d low = Eigen::Isometry3d::Identity(), high = Eigen::Isometry3d::Identity();
  low.translation() = Eigen::Vector3d(2.0, 1.0, 0.0);
  high.translation() = Eigen::Vector3d(2.3, 1.0, 2.0);
  // The high box is listed first, but from above it is nearer: it must come last.
  const auto tris = render_meshes({{&box, high, colors::kBlue}, {&box, low, colors::kOrange}}, View::top());
  ASSERT_FALSE(tris.empty());
  for (std::size_t i = 1; i < tris.size(); ++i) EXPECT_LE(tris[i - 1].depth, tris[i].depth);
  double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
  for (const auto& t : tris) {
    for (const auto& p : t.screen_m) {
      x0 = std::min(x0, p.x());
      x1 = std::max(x1, p.x());
      y0 = std::min(y0, p.y());
      y1 = std::max(y1, p.y());
    }
  }
  EXPECT_NEAR(x0, 1.5, 1e-12);
  EXPECT_NEAR(x1, 2.8, 1e-12);
  EXPECT_NEAR(y0, 0.5, 1e-12);
  EXPECT_NEAR(y1, 1.5, 1e-12);
  // Side faces are edge-on from above and dropped: only top and bottom remain.
  EXPECT_EQ(tris.size(), 8u);
}

TEST(Render, NearerMeshCoversTheFartherOneInTheImage) {
  const TriangleMesh box = box_mesh({0.5, 0.5, 0.5});
  Eigen::Isometry3d back = Eigen::Isometry3d::Identity(), front = Eigen::Isometry3d::Identity();
  back.translation() = Eigen::Vector3d(0, 0, 0);
  front.translation() = Eigen::Vector3d(0.3, -2.0, 0.2);  // side view looks along +y: smaller y is nearer
  const auto tris = render_meshes({{&box, front, colors::kBlue}, {&box, back, colors::kOrange}}, View::side());
  const FigureOptions o = FigureOptions::grid(500, 400);
  Figure fig(o);
  Axes& ax = fig.at(0, 0);
  for (const auto& t : tris) {
    ax.polygon({t.screen_m[0].x(), t.screen_m[1].x(), t.screen_m[2].x()},
               {t.screen_m[0].y(), t.screen_m[1].y(), t.screen_m[2].y()}, t.color);
  }
  ax.equal_aspect();
  const cv::Mat img = testing::decode(fig.png());
  const Mapping& m = ax.mapping();
  // (0.1, 0.1) is inside both silhouettes: the front (blue) box must show there.
  const Color seen = testing::pixel(img, static_cast<int>(m.x_px(0.1)), static_cast<int>(m.y_px(0.1)));
  EXPECT_GT(seen.b, seen.r);
  // (−0.4, −0.4) is only behind: orange.
  const Color back_seen = testing::pixel(img, static_cast<int>(m.x_px(-0.4)), static_cast<int>(m.y_px(-0.4)));
  EXPECT_GT(back_seen.r, back_seen.b);
}

TEST(Render, FacesTowardTheLightAreBrighter) {
  const TriangleMesh box = box_mesh({0.5, 0.5, 0.5});
  const View view = View::oblique(-std::numbers::pi / 4, std::numbers::pi / 6);
  const auto tris = render_meshes({{&box, Eigen::Isometry3d::Identity(), colors::kWhite}}, view);
  // Three faces visible from an oblique view, each with its own flat shade.
  std::vector<int> shades;
  for (const auto& t : tris) {
    if (t.depth > 0) shades.push_back(t.color.r);
  }
  std::sort(shades.begin(), shades.end());
  shades.erase(std::unique(shades.begin(), shades.end()), shades.end());
  EXPECT_EQ(shades.size(), 3u);
  EXPECT_EQ(render_meshes({{&box, Eigen::Isometry3d::Identity(), colors::kWhite}}, view).size(), tris.size());
}

TEST(Render, ObliqueViewIsARotation) {
  const View v = View::oblique(0.7, 0.3);
  EXPECT_TRUE((v.rotation * v.rotation.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  EXPECT_NEAR(v.rotation.determinant(), 1.0, 1e-12);
  EXPECT_TRUE(View::side().rotation.determinant() > 0.99);
}

}  // namespace
}  // namespace safeprio::reports
