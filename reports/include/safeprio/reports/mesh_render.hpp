// Headless rendering of triangle meshes for robot filmstrips: orthographic
// projection, flat (Lambert) shading, painter's depth ordering. No GPU, no
// window; the output is a list of shaded 2-D triangles that Axes::polygon
// draws far-to-near, so the views share the plotting layer's axes in metres.
#pragma once

#include "safeprio/reports/color.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <vector>

namespace safeprio::reports {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices_m;
  std::vector<std::array<int, 3>> triangles;  ///< vertex indices
};

/// Closed meshes of simple shapes, centred at the origin.
TriangleMesh box_mesh(const Eigen::Vector3d& half_extents_m);
TriangleMesh sphere_mesh(double radius_m, int rings = 10, int segments = 16);
/// Along z, from -length/2 to +length/2.
TriangleMesh cylinder_mesh(double radius_m, double length_m, int segments = 16);
/// Convex hull of points (e.g. a collision hull's vertices), outward-facing.
TriangleMesh convex_hull_mesh(const std::vector<Eigen::Vector3d>& points_m);

struct PlacedMesh {
  const TriangleMesh* mesh = nullptr;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< world ← mesh
  Color color = colors::kGrey;
  bool translucent = false;  ///< drawn see-through (obstacles in front of the robot)
};

/// Orthographic camera: screen x = right·p, screen y = up·p, depth = toward·p
/// (larger = nearer the viewer). Rows of `rotation` are right, up, toward.
struct View {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  /// Looking down −z: screen (x, y) = world (x, y).
  static View top();
  /// Looking along +y: screen (x, y) = world (x, z).
  static View side();
  /// Camera at azimuth (about z, from +x) and elevation above the x-y plane, in rad.
  static View oblique(double azimuth_rad, double elevation_rad);
  Eigen::Vector2d project(const Eigen::Vector3d& p) const { return (rotation.topRows<2>() * p); }
  double depth(const Eigen::Vector3d& p) const { return rotation.row(2).dot(p); }
};

struct ShadedTriangle {
  std::array<Eigen::Vector2d, 3> screen_m;
  double depth = 0;  ///< of the centroid
  Color color;
  bool translucent = false;
};

/// Projects and shades every triangle, sorted far → near (ties keep input
/// order, so the result is deterministic). The light comes from the viewer's
/// upper left; faces seen edge-on are dropped.
std::vector<ShadedTriangle> render_meshes(const std::vector<PlacedMesh>& meshes, const View& view);

}  // namespace safeprio::reports
