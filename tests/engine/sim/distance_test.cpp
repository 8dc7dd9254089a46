// Exact point/sphere distances, GJK distances of link shapes, and the error
// of the reduced convex hulls.
#include "safeprio/engine/sim/distance.hpp"

#include <BulletCollision/CollisionShapes/btConvexShape.h>  // the shapes these tests build are destroyed here
#include "safeprio/engine/model/mesh.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <random>

#include "engine/engine_test_support.hpp"

namespace safeprio::engine {
namespace {

// Independent closed form for an axis-aligned box centred at the origin.
double box_distance_formula(const Eigen::Vector3d& p, const Eigen::Vector3d& h) {
  const Eigen::Vector3d q = p.cwiseAbs() - h;
  const double outside = q.cwiseMax(0.0).norm();
  const double inside = std::min(q.maxCoeff(), 0.0);
  return outside + inside;
}

TEST(Distance, PointAndSphereToRotatedBoxMatchTheFormula) {
  Pose pose;
  pose.rotation = (Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized())).toRotationMatrix();
  pose.translation_m = {0.3, -0.2, 0.5};
  const Eigen::Vector3d h(0.2, 0.05, 0.1);
  const Obstacle box = Obstacle::box("b", pose, h);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  int inside = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const Eigen::Vector3d local(u(rng), u(rng) * 0.5, u(rng) * 0.5);
    const Eigen::Vector3d p = pose.apply(local);
    const double expected = box_distance_formula(local, h);
    Eigen::Vector3d surface;
    EXPECT_NEAR(signed_distance(box, p, &surface), expected, 1e-9);
    // The witness lies on the surface at exactly |d| from the point.
    EXPECT_NEAR(box_distance_formula(pose.inverse().apply(surface), h), 0.0, 1e-9);
    EXPECT_NEAR((surface - p).norm(), std::abs(expected), 1e-9);
    const DistanceResult sphere = sphere_distance(p, 0.03, box);
    EXPECT_NEAR(sphere.distance_m, expected - 0.03, 1e-9);
    if (expected != 0.0) {
      EXPECT_NEAR((sphere.on_robot_m - p).norm(), 0.03, 1e-9);
    }
    inside += expected < 0.0;
  }
  EXPECT_GT(inside, 100);  // the inside branch was exercised
}

TEST(Distance, PointToSphereAndPlane) {
  const Obstacle ball = Obstacle::sphere("s", {1, 2, 3}, 0.5);
  EXPECT_NEAR(signed_distance(ball, {1, 2, 4}), 0.5, 1e-15);
  EXPECT_NEAR(signed_distance(ball, {1, 2.25, 3}), -0.25, 1e-15);
  const Obstacle plane = Obstacle::plane("p", {0, 0, 2}, 1.0);  // z = 0.5 after normalization
  Eigen::Vector3d surface;
  EXPECT_NEAR(signed_distance(plane, {0.3, 0.1, 0.2}, &surface), -0.3, 1e-15);
  EXPECT_NEAR(surface.z(), 0.5, 1e-15);
}

TEST(Distance, InvalidObstaclesAreRejected) {
  EXPECT_THROW(Obstacle::box("b", Pose{}, {0.1, -0.1, 0.1}), std::invalid_argument);
  EXPECT_THROW(Obstacle::sphere("s", {0, 0, 0}, 0.0), std::invalid_argument);
  EXPECT_THROW(Obstacle::plane("p", {0, 0, 0}, 1.0), std::invalid_argument);
}

// GJK/EPA with margin 0 on a sphere shape against a box must reproduce the
// exact sphere formula, outside and in penetration.
TEST(Distance, GjkOfSphereShapeMatchesTheExactFormula) {
  CollisionShape sphere_shape;
  sphere_shape.type = ShapeType::kSphere;
  sphere_shape.radius_m = 0.05;
  const auto sphere = make_bullet_shape(sphere_shape);
  Pose pose;
  pose.rotation = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Obstacle box = Obstacle::box("b", pose, {0.2, 0.1, 0.3});
  const auto box_shape = make_bullet_shape(box);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (int trial = 0; trial < 200; ++trial) {
    Pose at;
    at.translation_m = {u(rng), u(rng), u(rng)};
    const double exact = sphere_distance(at.translation_m, 0.05, box).distance_m;
    const DistanceResult gjk = convex_distance(*sphere, at, box, box_shape.get());
    EXPECT_NEAR(gjk.distance_m, exact, 1e-6) << at.translation_m.transpose();
  }
}

TEST(Distance, BoxShapeAgainstPlaneUsesTheSupportPoint) {
  CollisionShape cube;
  cube.type = ShapeType::kBox;
  cube.half_extents_m = {0.1, 0.1, 0.1};
  const auto shape = make_bullet_shape(cube);
  Pose pose;
  pose.rotation = Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitX()).toRotationMatrix();
  pose.translation_m = {0, 0, 0.5};
  const Obstacle floor = Obstacle::plane("floor", {0, 0, 1}, 0.0);
  const DistanceResult d = convex_distance(*shape, pose, floor, nullptr);
  EXPECT_NEAR(d.distance_m, 0.5 - 0.1 * std::sqrt(2.0), 1e-12);
}

// A rounded box (superellipsoid) sampled densely: many hull vertices, so the
// reduction has real work to do.
std::vector<Eigen::Vector3d> rounded_box_points() {
  std::vector<Eigen::Vector3d> points;
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 1500; ++i) {
    Eigen::Vector3d d(n(rng), n(rng), n(rng));
    d.normalize();
    const Eigen::Vector3d p = d.array().sign() * d.array().abs().pow(0.5);  // squarish
    points.push_back(p.cwiseProduct(Eigen::Vector3d(0.08, 0.05, 0.12)));
  }
  return points;
}

// The reduced hull's error against the full hull, measured independently of
// the reduction: distances from random points around the shape.
void expect_hull_error_bounded(const std::vector<Eigen::Vector3d>& points, const HullOptions& options) {
  const ReducedHull reduced = reduce_hull(points, options);
  const std::vector<Eigen::Vector3d> full = convex_hull_vertices(points);
  EXPECT_LE(reduced.vertices_m.size(), static_cast<std::size_t>(options.max_vertices));
  // Either the tolerance was met or the vertex budget ran out.
  EXPECT_TRUE(reduced.error_m <= options.tolerance_m ||
              reduced.vertices_m.size() == static_cast<std::size_t>(options.max_vertices));
  Eigen::Vector3d lo = full.front(), hi = full.front();
  for (const auto& v : full) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double worst = 0.0;
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Vector3d t(u(rng), u(rng), u(rng));
    const Eigen::Vector3d p = (lo.array() - 0.03).matrix() + t.cwiseProduct((hi - lo).array().matrix() +
                                                                            Eigen::Vector3d::Constant(0.06));
    const double d_full = distance_to_hull(full, p);
    const double d_reduced = distance_to_hull(reduced.vertices_m, p);
    EXPECT_GE(d_reduced, d_full - 1e-9);  // the reduced hull lies inside the full one
    worst = std::max(worst, d_reduced - d_full);
  }
  EXPECT_LE(worst, reduced.error_m + 1e-9);
  EXPECT_GT(worst, 0.2 * reduced.error_m);  // the sampling does find gaps of the reported size
  std::printf("hull %zu -> %zu vertices, reported error %.3f mm, worst sampled %.3f mm\n", full.size(),
              reduced.vertices_m.size(), 1e3 * reduced.error_m, 1e3 * worst);
}

// A smooth 16 × 10 × 24 cm rounded box is the hard case for a vertex budget
// (CAD parts are flatter: see the iCub test): 64 vertices leave ~5 mm, and
// the tolerance, not the budget, decides once the budget is large enough.
TEST(Mesh, ReducedHullErrorIsBoundedAndMeasured) {
  const auto points = rounded_box_points();
  expect_hull_error_bounded(points, HullOptions{64, 1e-3});
  const ReducedHull fine = reduce_hull(points, HullOptions{300, 2e-3});
  EXPECT_LE(fine.error_m, 2e-3);
  EXPECT_LT(fine.vertices_m.size(), 300u);
  expect_hull_error_bounded(points, HullOptions{300, 2e-3});
}

TEST(Mesh, GeneratedLwrMeshLoadsThroughAssimp) {
  const std::string path = std::string(SAFEPRIO_SOURCE_DIR) + "/assets/robots/kuka_lwr4/meshes/link_3.stl";
  const MeshVertices mesh = load_mesh(path, {1.0, 1.0, 1.0});
  EXPECT_EQ(mesh.triangles, 96u);
  double max_radius = 0.0, max_z = 0.0;
  for (const auto& v : mesh.vertices_m) {
    max_radius = std::max(max_radius, std::hypot(v.x(), v.y()));
    max_z = std::max(max_z, v.z());
  }
  EXPECT_NEAR(max_radius, 0.06, 1e-7);  // STL stores floats
  EXPECT_NEAR(max_z, 0.20, 1e-7);
  EXPECT_EQ(convex_hull_vertices(mesh.vertices_m).size(), 48u);
  const Eigen::Vector3d scale(2.0, 3.0, 0.5);
  const MeshVertices scaled = load_mesh(path, scale);
  ASSERT_EQ(scaled.vertices_m.size(), mesh.vertices_m.size());
  for (std::size_t i = 0; i < mesh.vertices_m.size(); ++i) {
    EXPECT_EQ(scaled.vertices_m[i], mesh.vertices_m[i].cwiseProduct(scale));
  }
  EXPECT_THROW(load_mesh(path + ".missing", {1, 1, 1}), std::invalid_argument);
}

}  // namespace
}  // namespace safeprio::engine

namespace safeprio::engine {
namespace {

TEST(Mesh, ObjMeshesLoadToo) {
  const std::string obj = test::write_file("cube.obj",
                                           "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\n"
                                           "v -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n"
                                           "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\n"
                                           "f 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n");
  const MeshVertices mesh = load_mesh(obj, {0.1, 0.2, 0.3});
  EXPECT_EQ(mesh.triangles, 12u);
  const auto hull = convex_hull_vertices(mesh.vertices_m);
  EXPECT_EQ(hull.size(), 8u);
  EXPECT_NEAR(distance_to_hull(hull, {0.5, 0.0, 0.0}), 0.4, 1e-12);
  EXPECT_EQ(distance_to_hull(hull, {0.05, 0.1, -0.2}), 0.0);
}

}  // namespace
}  // namespace safeprio::engine
