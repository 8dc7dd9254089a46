// Meshes (STL, DAE, OBJ, ... through assimp) → bounded convex hulls.
//
// GJK cost grows with the number of hull vertices, so a mesh's convex hull is
// reduced greedily: start from extreme vertices, keep adding the full-hull
// vertex farthest outside the current reduced hull, stop when every full-hull
// vertex lies within `tolerance_m` of it or `max_vertices` are used. Since the
// reduced hull is inside the full one and the distance to a convex set is
// convex, the largest vertex gap is exactly the Hausdorff distance between the
// two hulls, hence the bound on any point-to-shape distance error.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <string>
#include <vector>

namespace safeprio::engine {

/// Defaults: the tolerance decides (1.5 mm keeps every iCub upper-body hull
/// under the 2 mm the distance constraints can afford); the budget only caps
/// pathological smooth meshes.
struct HullOptions {
  int max_vertices = 256;
  double tolerance_m = 1.5e-3;
};

struct MeshVertices {
  std::vector<Eigen::Vector3d> vertices_m;  ///< scaled, mesh frame, duplicates removed
  std::size_t triangles = 0;
};

/// Reads every mesh of a file and applies `scale` per axis; throws
/// std::invalid_argument naming the file when assimp cannot read it or it has
/// no vertices.
MeshVertices load_mesh(const std::string& path, const Eigen::Vector3d& scale);

struct ReducedHull {
  std::vector<Eigen::Vector3d> vertices_m;
  std::size_t full_hull_vertices = 0;
  double error_m = 0.0;  ///< Hausdorff distance between the full and reduced hulls
};

/// Vertices of the exact convex hull of `points`.
std::vector<Eigen::Vector3d> convex_hull_vertices(const std::vector<Eigen::Vector3d>& points);

/// The full hull of `points` reduced as described above.
ReducedHull reduce_hull(const std::vector<Eigen::Vector3d>& points, const HullOptions& options);

/// Euclidean distance from `p` to the convex hull of `vertices` (0 inside).
double distance_to_hull(const std::vector<Eigen::Vector3d>& vertices, const Eigen::Vector3d& p);

}  // namespace safeprio::engine
