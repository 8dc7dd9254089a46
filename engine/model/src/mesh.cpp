#include "safeprio/engine/model/mesh.hpp"

#include "safeprio/engine/model/collada_check.hpp"

#include <LinearMath/btConvexHullComputer.h>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <array>
#include <filesystem>
#include <fstream>
#include <limits>
#include <queue>
#include <stdexcept>


namespace safeprio::engine {
namespace {

// Bullet's hull computer is the one Bullet routine the model layer uses (pure
// geometry, from LinearMath); the rest of Bullet is used only in sim/.
Eigen::Vector3d from_bt(const btVector3& v) { return {v.x(), v.y(), v.z()}; }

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

// assimp trusts the sizes a COLLADA file declares (collada_check.hpp): they
// are checked against the file's data before the import. A zipped COLLADA
// file (which assimp unpacks itself, whatever its name) cannot be checked, so
// it is refused.
void check_collada(const std::string& path, std::uintmax_t size) {
  std::ifstream in(path, std::ios::binary);
  std::string text(static_cast<std::size_t>(std::min<std::uintmax_t>(size, 4096)), '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(std::max<std::streamsize>(in.gcount(), 0)));
  if (!looks_like_collada(path, text)) return;
  if (text.rfind("PK\x03\x04", 0) == 0)
    throw std::invalid_argument("mesh file '" + path +
                                "' is a zip archive (compressed COLLADA): its sizes cannot be checked before the "
                                "import, so it is not read; unzip it to a .dae file");
  const std::size_t head = text.size();
  text.resize(static_cast<std::size_t>(size));
  if (head < text.size()) {
    in.read(text.data() + head, static_cast<std::streamsize>(text.size() - head));
    if (!in) throw std::invalid_argument("mesh file '" + path + "' cannot be read to its end");
  }
  check_collada_sizes(text, path);
}

// A binary STL states its triangle count in bytes 80..83 and is then exactly
// needs 84 + 50 × count bytes: a count the file is too short for (2^32 − 1
// claimed, a file cut short) is named here rather than left to the importer's
// "cannot determine the storage representation". Longer files are the
// importer's to judge (some exporters pad), as are files that begin with
// "solid" (maybe ASCII).
void check_binary_stl(const std::string& path, std::uintmax_t size) {
  std::string extension = std::filesystem::path(path).extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (extension != ".stl" || size < 84) return;
  std::ifstream in(path, std::ios::binary);
  std::array<unsigned char, 84> head{};
  if (!in.read(reinterpret_cast<char*>(head.data()), head.size())) return;
  if (std::string(head.begin(), head.begin() + 5) == "solid") return;
  const std::uint64_t count = std::uint64_t{head[80]} | std::uint64_t{head[81]} << 8 | std::uint64_t{head[82]} << 16 |
                              std::uint64_t{head[83]} << 24;
  const std::uint64_t expected = 84 + 50 * count;
  if (expected > size)
    throw std::invalid_argument("mesh file '" + path + "' is a binary STL that claims " + std::to_string(count) +
                                " triangles (" + std::to_string(expected) + " bytes) but has only " +
                                std::to_string(size) + " bytes: cut short, or not an STL file");
}

}  // namespace

MeshVertices load_mesh(const std::string& path, const Eigen::Vector3d& scale) {
  std::error_code status_error;
  const auto status = std::filesystem::status(path, status_error);
  if (std::filesystem::is_directory(status))
    throw std::invalid_argument("mesh file '" + path + "' is a directory, not a mesh file");
  if (!std::filesystem::is_regular_file(status)) {
    throw std::invalid_argument("mesh file '" + path + "' does not exist" +
                                (std::filesystem::exists(status) ? std::string(" as a regular file") : std::string()));
  }
  // Far above any robot link's mesh (the bundled ones are below 1 MB): a
  // wrong file is refused before the importer spends memory on it.
  constexpr std::uintmax_t kMostBytes = 256u << 20;
  std::error_code error;
  const std::uintmax_t size = std::filesystem::file_size(path, error);
  if (error) throw std::invalid_argument("mesh file '" + path + "' cannot be read: " + error.message());
  if (size > kMostBytes)
    throw std::invalid_argument("mesh file '" + path + "' has " + std::to_string(size) + " bytes; at most " +
                                std::to_string(kMostBytes) + " are read");
  check_collada(path, size);
  check_binary_stl(path, size);
  Assimp::Importer importer;
  // Only vertex positions matter for convex hulls: no normals, no UVs.
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS, aiComponent_NORMALS | aiComponent_TEXCOORDS |
                                                          aiComponent_COLORS | aiComponent_MATERIALS);
  // COLLADA files state a unit and an up axis. assimp applies the unit
  // through the root node's transform (kept: node transforms are applied
  // below) and by default also turns the file into its y-up frame, which
  // turned every Z_UP mesh −90° about x. URDF tools in ROS (RViz, MoveIt)
  // ignore the up axis and take the coordinates as link-frame coordinates,
  // and published files rely on it (docs/ROBOTS.md): so do we.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  const aiScene* scene = importer.ReadFile(path, aiProcess_RemoveComponent);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    throw std::invalid_argument("mesh file '" + path + "' cannot be read: " + importer.GetErrorString());
  }
  MeshVertices out;
  collect_node(*scene, *scene->mRootNode, aiMatrix4x4(), scale, out);
  if (out.vertices_m.empty()) throw std::invalid_argument("mesh file '" + path + "' has no vertices");
  if (out.triangles == 0) throw std::invalid_argument("mesh file '" + path + "' has no faces (0 triangles)");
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

// Closest distance from p to triangle abc: the plane distance when p projects
// inside the triangle, otherwise the nearest of the three edges.
double segment_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double length2 = ab.squaredNorm();
  const double t = length2 > 0.0 ? std::clamp((p - a).dot(ab) / length2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

double triangle_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                         const Eigen::Vector3d& c) {
  const Eigen::Vector3d n = (b - a).cross(c - a);
  const double area2 = n.squaredNorm();
  if (area2 > 0.0) {
    // Barycentric coordinates of p's projection from the sub-triangle areas.
    const double u = (c - b).cross(p - b).dot(n), v = (a - c).cross(p - c).dot(n), w = (b - a).cross(p - a).dot(n);
    if (u >= 0.0 && v >= 0.0 && w >= 0.0) return std::abs((p - a).dot(n)) / std::sqrt(area2);
  }
  return std::min({segment_distance(p, a, b), segment_distance(p, b, c), segment_distance(p, c, a)});
}

// A convex polytope as its boundary triangles and outward face planes: the
// distance from an outside point is the distance to the nearest boundary
// triangle, exactly (GJK's relative termination is too loose on big hulls).
class Polytope {
 public:
  explicit Polytope(const std::vector<Eigen::Vector3d>& points) { rebuild(points); }

  void rebuild(const std::vector<Eigen::Vector3d>& points) {
    vertices_.clear();
    triangles_.clear();
    normals_.clear();
    btConvexHullComputer hull;
    hull.compute(points.front().data(), static_cast<int>(sizeof(Eigen::Vector3d)), static_cast<int>(points.size()),
                 0.0, 0.0);
    for (int i = 0; i < hull.vertices.size(); ++i) vertices_.push_back(from_bt(hull.vertices[i]));
    if (vertices_.empty()) vertices_.push_back(points.front());
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const auto& v : vertices_) centroid += v;
    centroid /= static_cast<double>(vertices_.size());
    for (int f = 0; f < hull.faces.size(); ++f) {
      const btConvexHullComputer::Edge* first = &hull.edges[hull.faces[f]];
      const int a = first->getSourceVertex();
      const btConvexHullComputer::Edge* edge = first->getNextEdgeOfFace();
      while (edge->getTargetVertex() != a) {
        const std::array<int, 3> t{a, edge->getSourceVertex(), edge->getTargetVertex()};
        triangles_.push_back(t);
        Eigen::Vector3d n = (vertices_[t[1]] - vertices_[t[0]]).cross(vertices_[t[2]] - vertices_[t[0]]);
        if (n.dot(vertices_[t[0]] - centroid) < 0.0) n = -n;
        normals_.push_back(n.normalized());
        edge = edge->getNextEdgeOfFace();
      }
    }
  }

  double distance(const Eigen::Vector3d& p) const {
    if (triangles_.empty()) {
      double best = std::numeric_limits<double>::infinity();  // a point or a segment
      for (std::size_t i = 0; i < vertices_.size(); ++i) {
        for (std::size_t j = i; j < vertices_.size(); ++j) best = std::min(best, segment_distance(p, vertices_[i], vertices_[j]));
      }
      return best;
    }
    bool inside = true;
    for (std::size_t k = 0; k < triangles_.size() && inside; ++k) {
      inside = normals_[k].dot(p - vertices_[static_cast<std::size_t>(triangles_[k][0])]) <= 0.0;
    }
    if (inside) return 0.0;
    double best = std::numeric_limits<double>::infinity();
    for (const auto& t : triangles_) {
      best = std::min(best, triangle_distance(p, vertices_[static_cast<std::size_t>(t[0])],
                                              vertices_[static_cast<std::size_t>(t[1])],
                                              vertices_[static_cast<std::size_t>(t[2])]));
    }
    return best;
  }

  const std::vector<Eigen::Vector3d>& vertices() const { return vertices_; }

 private:
  std::vector<Eigen::Vector3d> vertices_;
  std::vector<std::array<int, 3>> triangles_;
  std::vector<Eigen::Vector3d> normals_;
};

}  // namespace

double distance_to_hull(const std::vector<Eigen::Vector3d>& vertices, const Eigen::Vector3d& p) {
  if (vertices.empty()) throw std::invalid_argument("distance_to_hull: no vertices");
  return Polytope(vertices).distance(p);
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
  auto take = [&](std::size_t i) {
    used[i] = 1;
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
  Polytope hull(out.vertices_m);
  using Entry = std::pair<double, std::size_t>;
  std::priority_queue<Entry> heap;
  for (std::size_t i = 0; i < full.size(); ++i) {
    if (!used[i]) heap.emplace(hull.distance(full[i]), i);
  }
  while (!heap.empty()) {
    const auto [bound, index] = heap.top();
    heap.pop();
    const double distance = hull.distance(full[index]);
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
    hull.rebuild(out.vertices_m);
  }
  out.error_m = 0.0;
  return out;
}

}  // namespace safeprio::engine
