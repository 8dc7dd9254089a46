#include "safeprio/engine/mesh.hpp"

#include <BulletCollision/CollisionShapes/btConvexHullShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <LinearMath/btConvexHullComputer.h>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <filesystem>
#include <queue>
#include <stdexcept>

#include "bullet_convert.hpp"

namespace safeprio::engine {
namespace {

void collect_node(const aiScene& scene, const aiNode& node, const aiMatrix4x4& parent, const Eigen::Vector3d& scale,
                  MeshVertices& out) {
  const aiMatrix4x4 transform = parent * node.mTransformation;
  for (unsigned m = 0; m < node.mNumMeshes; ++m) {
    const aiMesh& mesh = *scene.mMeshes[node.mMeshes[m]];
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D p = transform * mesh.mVertices[v];
      out.vertices_m.emplace_back(scale.x() * p.x, scale.y() * p.y, scale.z() * p.z);
    }
    out.triangles += mesh.mNumFaces;
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) collect_node(scene, *node.mChildren[c], transform, scale, out);
}

}  // namespace

MeshVertices load_mesh(const std::string& path, const Eigen::Vector3d& scale) {
  if (!std::filesystem::is_regular_file(path)) {
    throw std::invalid_argument("mesh file '" + path + "' does not exist");
  }
  Assimp::Importer importer;
  // Only vertex positions matter for convex hulls: no normals, no UVs.
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS, aiComponent_NORMALS | aiComponent_TEXCOORDS |
                                                          aiComponent_COLORS | aiComponent_MATERIALS);
  const aiScene* scene = importer.ReadFile(path, aiProcess_RemoveComponent);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    throw std::invalid_argument("mesh file '" + path + "' cannot be read: " + importer.GetErrorString());
  }
  MeshVertices out;
  collect_node(*scene, *scene->mRootNode, aiMatrix4x4(), scale, out);
  if (out.vertices_m.empty()) throw std::invalid_argument("mesh file '" + path + "' has no vertices");
  for (const auto& v : out.vertices_m) {
    if (!v.allFinite()) throw std::invalid_argument("mesh file '" + path + "' has a non-finite vertex");
  }
  return out;
}

std::vector<Eigen::Vector3d> convex_hull_vertices(const std::vector<Eigen::Vector3d>& points) {
  if (points.empty()) return {};
  btConvexHullComputer computer;
  computer.compute(points.front().data(), static_cast<int>(sizeof(Eigen::Vector3d)), static_cast<int>(points.size()),
                   0.0, 0.0);
  std::vector<Eigen::Vector3d> out;
  out.reserve(static_cast<std::size_t>(computer.vertices.size()));
  for (int i = 0; i < computer.vertices.size(); ++i) out.push_back(from_bt(computer.vertices[i]));
  if (out.empty()) out.push_back(points.front());  // all points coincide
  return out;
}

namespace {

class HullDistance {
 public:
  HullDistance() { hull_.setMargin(0.0); }
  void add(const Eigen::Vector3d& v) { hull_.addPoint(to_bt(v), true); }
  double operator()(const Eigen::Vector3d& p) const {
    Pose at_p;
    at_p.translation_m = p;
    const DistanceResult d = gjk_distance(point_, at_p, hull_, Pose{});
    return std::max(0.0, d.distance_m);
  }

 private:
  btConvexHullShape hull_;
  btSphereShape point_{0.0};
};

}  // namespace

double distance_to_hull(const std::vector<Eigen::Vector3d>& vertices, const Eigen::Vector3d& p) {
  HullDistance hull;
  for (const auto& v : vertices) hull.add(v);
  return hull(p);
}

ReducedHull reduce_hull(const std::vector<Eigen::Vector3d>& points, const HullOptions& options) {
  ReducedHull out;
  const std::vector<Eigen::Vector3d> full = convex_hull_vertices(points);
  out.full_hull_vertices = full.size();
  const std::size_t budget = static_cast<std::size_t>(std::max(options.max_vertices, 4));
  if (full.size() <= budget) {
    out.vertices_m = full;
    return out;
  }
  std::vector<char> used(full.size(), 0);
  HullDistance hull;
  auto take = [&](std::size_t i) {
    used[i] = 1;
    hull.add(full[i]);
    out.vertices_m.push_back(full[i]);
  };
  // Seed with the extremes along the coordinate axes (the bounding box).
  for (int axis = 0; axis < 3; ++axis) {
    for (const double sign : {-1.0, 1.0}) {
      std::size_t best = 0;
      for (std::size_t i = 1; i < full.size(); ++i) {
        if (sign * full[i][axis] > sign * full[best][axis]) best = i;
      }
      if (!used[best]) take(best);
    }
  }
  // Lazy greedy: distances to the growing hull only shrink, so a stale value
  // is an upper bound and only the top of the heap needs recomputing.
  using Entry = std::pair<double, std::size_t>;
  std::priority_queue<Entry> heap;
  for (std::size_t i = 0; i < full.size(); ++i) {
    if (!used[i]) heap.emplace(hull(full[i]), i);
  }
  while (!heap.empty()) {
    const auto [bound, index] = heap.top();
    heap.pop();
    const double distance = hull(full[index]);
    if (!heap.empty() && distance < heap.top().first) {
      heap.emplace(distance, index);
      continue;
    }
    // `distance` is the largest gap left.
    if (distance <= options.tolerance_m || out.vertices_m.size() >= budget) {
      out.error_m = distance;
      return out;
    }
    take(index);
  }
  out.error_m = 0.0;
  return out;
}

}  // namespace safeprio::engine
