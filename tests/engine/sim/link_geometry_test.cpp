// Link-geometry distances (docs/GEOMETRY.md) against closed forms: a box link
// against a box wall, a sphere and a plane at known poses, penetration
// included (GJK, EPA and the plane's support point); two box links of a
// 2-arm robot against each other; the bounding-sphere bound used to cull.
#include "safeprio/engine/sim/sim_world.hpp"

#include <BulletCollision/CollisionShapes/btConvexShape.h>  // the shapes built here are destroyed here
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <random>

#include "engine/two_arms_support.hpp"

namespace safeprio::engine {
namespace {

constexpr double kDeg = M_PI / 180.0;

RobotModel two_arms() { return load_urdf(test::two_arms_file()); }

Eigen::VectorXd q4(double a, double b, double c, double d) {
  Eigen::VectorXd q(4);
  q << a, b, c, d;
  return q;
}

// Body order: the URDF's depth-first order, l_shoulder, l_elbow, r_shoulder, r_elbow.
constexpr int kLeftUpper = 0, kLeftFore = 1, kRightUpper = 2, kRightFore = 3;

TEST(LinkGeometry, BoxLinkAgainstABoxWallMatchesTheClosedForm) {
  const RobotModel model = two_arms();
  ASSERT_EQ(model.body(kRightUpper).link_name, "r_upper");
  SimWorld world(model);
  // The wall's face is the plane y = −0.45, far wider than the arm.
  const int wall = world.add_box("wall", Pose{Eigen::Matrix3d::Identity(), {0.2, -0.5, 0.0}}, {0.5, 0.05, 0.5});
  // The right upper arm, turned by θ about its shoulder (0, −0.3, 0): its
  // lowest corner is at y = −0.3 + 0.4 sin θ − 0.02 cos θ (θ ≤ 0).
  for (const double theta_deg : {0.0, -10.0, -20.0, -30.0, -40.0}) {
    const double t = theta_deg * kDeg;
    world.reset(q4(0, 0, t, 0), Eigen::VectorXd::Zero(4));
    const double lowest = -0.3 + 0.4 * std::sin(t) - 0.02 * std::cos(t);
    const DistanceResult d = world.body_distance(kRightUpper, wall);
    EXPECT_NEAR(d.distance_m, lowest + 0.45, 1e-9) << "theta " << theta_deg << " deg";
    if (lowest + 0.45 < 0.0) {
      EXPECT_LT(d.distance_m, 0.0) << "penetration must be negative";
    }
  }
}

TEST(LinkGeometry, BoxLinkAgainstASphereAndAPlane) {
  const RobotModel model = two_arms();
  SimWorld world(model);
  const int ball = world.add_sphere("ball", {0.2, -0.2, 0.0}, 0.05);
  const int deep = world.add_sphere("deep", {0.2, -0.3, 0.05}, 0.04);
  const int floor = world.add_plane("floor", {0, 0, 1}, -0.1);
  world.reset(q4(0, 0, 0, 0), Eigen::VectorXd::Zero(4));
  // r_upper: x in [0, 0.4], y in [−0.32, −0.28], z in [−0.02, 0.02].
  EXPECT_NEAR(world.body_distance(kRightUpper, ball).distance_m, 0.08 - 0.05, 1e-9);
  // Centre 3 cm above the top face, radius 4 cm: 1 cm deep.
  EXPECT_NEAR(world.body_distance(kRightUpper, deep).distance_m, 0.03 - 0.04, 1e-9);
  EXPECT_NEAR(world.body_distance(kRightUpper, floor).distance_m, -0.02 + 0.1, 1e-12);
}

TEST(LinkGeometry, TwoBoxLinksOfTheTwoArmRobot) {
  const RobotModel model = two_arms();
  SimWorld world(model);
  // Left elbow −90°: the left forearm spans x in [0.38, 0.42], y in [−0.1, 0.3];
  // the right forearm (q = 0) x in [0.4, 0.8], y in [−0.32, −0.28]: 18 cm apart.
  world.reset(q4(0, -90 * kDeg, 0, 0), Eigen::VectorXd::Zero(4));
  EXPECT_NEAR(world.body_pair_distance(kLeftFore, kRightFore).distance_m, 0.18, 1e-9);
  // Right elbow +90° as well: the right forearm spans x in [0.38, 0.42],
  // y in [−0.3, 0.1]; both boxes share x, overlap 0.2 in y: the shallowest
  // way out is along x, 4 cm.
  world.reset(q4(0, -90 * kDeg, 0, 90 * kDeg), Eigen::VectorXd::Zero(4));
  EXPECT_NEAR(world.body_pair_distance(kLeftFore, kRightFore).distance_m, -0.04, 1e-9);
  // Parallel arms at q = 0: 0.6 − 0.04 apart.
  world.reset(q4(0, 0, 0, 0), Eigen::VectorXd::Zero(4));
  EXPECT_NEAR(world.body_pair_distance(kLeftUpper, kRightUpper).distance_m, 0.56, 1e-9);
}

// Penetration between polytopes with parallel faces, where Bullet's EPA
// alone reports 0 or a fraction of the depth: a hull given by a box's 8
// corners against a box, and against a sphere whose centre is inside it.
TEST(LinkGeometry, HullPenetrationDepthIsTheClosedForm) {
  CollisionShape hull;
  hull.type = ShapeType::kConvexHull;
  for (int k = 0; k < 8; ++k)
    hull.vertices_m.emplace_back((k & 1) ? 0.2 : -0.2, (k & 2) ? 0.02 : -0.02, (k & 4) ? 0.02 : -0.02);
  CollisionShape box;
  box.type = ShapeType::kBox;
  box.half_extents_m = {0.2, 0.02, 0.02};
  EXPECT_EQ(polytope_axes(hull).faces.size(), 6u);
  EXPECT_EQ(polytope_axes(hull).edges.size(), 3u);
  const Eigen::Matrix3d quarter = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  // Crossed at right angles, the box 1 cm higher: 3 cm deep (along z).
  const Pose a{Eigen::Matrix3d::Identity(), {0.0, 0.0, 0.0}}, b{quarter, {0.05, 0.0, 0.01}};
  EXPECT_NEAR(shapes_distance({hull}, a, {box}, b).distance_m, -0.03, 1e-9);
  // Side by side along x, overlapping by 2 cm in y: 2 cm deep.
  const Pose c{Eigen::Matrix3d::Identity(), {0.1, 0.02, 0.0}};
  EXPECT_NEAR(shapes_distance({hull}, a, {box}, c).distance_m, -0.02, 1e-9);
  // Apart by 5 cm in y.
  const Pose d{Eigen::Matrix3d::Identity(), {0.1, 0.09, 0.0}};
  EXPECT_NEAR(shapes_distance({hull}, a, {box}, d).distance_m, 0.05, 1e-9);
  // A sphere obstacle of radius 3 cm centred 1 cm inside the hull's top face.
  const auto shape = make_bullet_shape(hull);
  const PolytopeAxes axes = polytope_axes(hull);
  const Obstacle ball = Obstacle::sphere("ball", {0.05, 0.0, 0.01}, 0.03);
  EXPECT_NEAR(convex_distance(*shape, a, ball, make_bullet_shape(ball).get(), &axes).distance_m, -0.01 - 0.03, 1e-9);
  const Obstacle near = Obstacle::sphere("near", {0.05, 0.0, 0.07}, 0.03);
  EXPECT_NEAR(convex_distance(*shape, a, near, make_bullet_shape(near).get(), &axes).distance_m, 0.05 - 0.03, 1e-9);
}

TEST(LinkGeometry, BoundingSphereBoundsTheShapesDistanceFromBelow) {
  const RobotModel model = two_arms();
  SimWorld world(model);
  world.add_box("wall", Pose{Eigen::Matrix3d::Identity(), {0.2, -0.5, 0.0}}, {0.5, 0.05, 0.5});
  world.add_sphere("ball", {0.5, 0.1, 0.05}, 0.1);
  world.add_plane("floor", {0, 0, 1}, -0.03);
  // Box 0.4 × 0.04 × 0.04 about (0.2, 0, 0): its sphere is centred there,
  // radius the half diagonal.
  const auto& s = world.bounding_sphere(kLeftFore);
  EXPECT_NEAR(s.center_m.x(), 0.2, 1e-12);
  EXPECT_NEAR(s.radius_m, std::sqrt(0.2 * 0.2 + 2 * 0.02 * 0.02), 1e-8);
  EXPECT_LT(world.bounding_sphere(-1).radius_m, 1.0);
  for (int b = 0; b < 4; ++b) world.add_link_check(b);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> angle(-2.5, 2.5);
  Eigen::MatrixXd exact(4, 3), culled(4, 3);
  // skip_from = −∞: every pair is culled and gets its bound.
  const Eigen::MatrixXd always = Eigen::MatrixXd::Constant(4, 3, -1e9);
  for (int trial = 0; trial < 200; ++trial) {
    world.reset(q4(angle(rng), angle(rng), angle(rng), angle(rng)), Eigen::VectorXd::Zero(4));
    world.link_distances(exact);
    world.link_distances(culled, &always);
    for (int l = 0; l < 4; ++l)
      for (int o = 0; o < 3; ++o) EXPECT_LE(culled(l, o), exact(l, o) + 1e-12) << trial << " " << l << " " << o;
  }
  EXPECT_EQ(world.culled_pairs(), 200 * 12);
}

TEST(LinkGeometry, SegmentDistanceMatchesADenseSearch) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto point = [&] { return Eigen::Vector3d(u(rng), u(rng), u(rng)); };
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Vector3d p0 = point(), q0 = point();
    // Some segments degenerate to points, some are parallel.
    const Eigen::Vector3d p1 = trial % 7 == 0 ? p0 : point();
    const Eigen::Vector3d q1 = trial % 5 == 0 ? q0 + (p1 - p0) : trial % 11 == 0 ? q0 : point();
    double dense = std::numeric_limits<double>::infinity();
    for (int i = 0; i <= 400; ++i)
      for (int j = 0; j <= 400; ++j)
        dense = std::min(dense, (p0 + (i / 400.0) * (p1 - p0) - q0 - (j / 400.0) * (q1 - q0)).norm());
    const double d = segment_distance(p0, p1, q0, q1);
    EXPECT_LE(d, dense + 1e-12) << trial;
    EXPECT_GE(d, dense - 0.01) << trial;  // the grid's spacing bounds its error
  }
}

TEST(LinkGeometry, CapsuleHoldsTheShapeAndBoundsItsDistanceFromBelow) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto hull = [&] {
    CollisionShape s;
    s.type = ShapeType::kConvexHull;
    const Eigen::Vector3d scale(0.15, 0.03, 0.04);  // an elongated link
    for (int k = 0; k < 40; ++k) s.vertices_m.push_back(Eigen::Vector3d(u(rng), u(rng), u(rng)).cwiseProduct(scale));
    s.pose = Pose{Eigen::AngleAxisd(u(rng) * M_PI, Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized())
                      .toRotationMatrix(),
                  Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.05};
    return s;
  };
  auto random_pose = [&] {
    return Pose{Eigen::AngleAxisd(u(rng) * M_PI, Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix(),
                Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.3};
  };
  for (int trial = 0; trial < 100; ++trial) {
    const CollisionShape a = hull(), b = hull();
    const Capsule ca = bounding_capsule_of(a), cb = bounding_capsule_of(b);
    for (const auto& v : a.vertices_m)
      EXPECT_LE(segment_distance(a.pose.apply(v), a.pose.apply(v), ca.a_m, ca.b_m), ca.radius_m + 1e-12);
    // Tighter than the bounding sphere for an elongated shape.
    EXPECT_LT(ca.radius_m, bounding_sphere_of({a}).second);
    const auto sa = make_bullet_shape(a), sb = make_bullet_shape(b);
    const Pose pa = random_pose(), pb = random_pose();
    const double exact = pair_distance(*sa, pa * a.pose, nullptr, *sb, pb * b.pose, nullptr).distance_m;
    EXPECT_LE(capsule_bound(ca, pa, cb, pb), std::max(exact, 0.0)) << trial;
  }
  // A cylinder's capsule is its axis and radius; a sphere's is its centre.
  CollisionShape cylinder;
  cylinder.type = ShapeType::kCylinder;
  cylinder.radius_m = 0.02;
  cylinder.length_m = 0.3;
  const Capsule cc = bounding_capsule_of(cylinder);
  EXPECT_EQ(cc.radius_m, 0.02);
  EXPECT_NEAR((cc.b_m - cc.a_m).norm(), 0.3, 1e-15);
}

// Culling against any threshold: a pair whose distance is below it comes
// out exactly (bitwise), any other with a lower bound at or above it.
TEST(LinkGeometry, CullingIsExactBelowTheThresholdAndALowerBoundAbove) {
  const RobotModel model = two_arms();
  SimWorld world(model);
  world.add_box("wall", Pose{Eigen::Matrix3d::Identity(), {0.2, -0.5, 0.0}}, {0.5, 0.05, 0.5});
  world.add_sphere("ball", {0.5, 0.1, 0.05}, 0.1);
  world.add_plane("floor", {0, 0, 1}, -0.03);
  for (int b = 0; b < 4; ++b) world.add_link_check(b);
  world.add_self_pair(kLeftFore, 2);
  world.add_self_pair(kLeftFore, 3);
  world.add_self_pair(0, 3);
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> angle(-2.5, 2.5), threshold(-0.05, 0.6);
  Eigen::MatrixXd exact(4, 3), culled(4, 3), skip(4, 3);
  Eigen::VectorXd self_exact(3), self_culled(3), self_skip(3);
  for (int trial = 0; trial < 300; ++trial) {
    world.reset(q4(angle(rng), angle(rng), angle(rng), angle(rng)), Eigen::VectorXd::Zero(4));
    for (int l = 0; l < 4; ++l)
      for (int o = 0; o < 3; ++o) skip(l, o) = threshold(rng);
    for (int p = 0; p < 3; ++p) self_skip(p) = threshold(rng);
    world.link_distances(exact);
    world.link_distances(culled, &skip);
    world.self_distances(self_exact);
    world.self_distances(self_culled, &self_skip);
    for (int l = 0; l < 4; ++l)
      for (int o = 0; o < 3; ++o) {
        if (exact(l, o) < skip(l, o)) EXPECT_EQ(culled(l, o), exact(l, o)) << trial << " " << l << " " << o;
        else EXPECT_TRUE(culled(l, o) >= skip(l, o) && culled(l, o) <= exact(l, o)) << trial << " " << l << " " << o;
      }
    for (int p = 0; p < 3; ++p) {
      if (self_exact(p) < self_skip(p)) EXPECT_EQ(self_culled(p), self_exact(p)) << trial << " " << p;
      else EXPECT_TRUE(self_culled(p) >= self_skip(p) && self_culled(p) <= self_exact(p)) << trial << " " << p;
    }
  }
}

TEST(LinkGeometry, BodiesWithoutShapesAreRefused) {
  const RobotModel model = load_urdf(test::lwr_urdf(), LoadOptions{});
  LoadOptions bare;
  bare.load_collision = false;
  const RobotModel shapeless = load_urdf(test::lwr_urdf(), bare);
  SimWorld world(shapeless);
  EXPECT_LT(world.bounding_sphere(0).radius_m, 0.0);
  EXPECT_THROW(world.add_link_check(0), std::invalid_argument);
  SimWorld full(model);
  EXPECT_EQ(full.add_link_check(0), 0);
  EXPECT_THROW(full.add_link_check(7), std::invalid_argument);
}

}  // namespace
}  // namespace safeprio::engine
