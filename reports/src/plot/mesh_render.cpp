#include "safeprio/reports/mesh_render.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace safeprio::reports {

TriangleMesh box_mesh(const Eigen::Vector3d& h) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) {
    m.vertices_m.emplace_back((i & 1 ? 1 : -1) * h.x(), (i & 2 ? 1 : -1) * h.y(), (i & 4 ? 1 : -1) * h.z());
  }
  // Two triangles per face, counter-clockwise seen from outside.
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

TriangleMesh sphere_mesh(double r, int rings, int segments) {
  rings = std::max(rings, 2);
  segments = std::max(segments, 3);
  TriangleMesh m;
  m.vertices_m.emplace_back(0, 0, r);
  for (int i = 1; i < rings; ++i) {
    const double th = std::numbers::pi * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double ph = 2 * std::numbers::pi * j / segments;
      m.vertices_m.emplace_back(r * std::sin(th) * std::cos(ph), r * std::sin(th) * std::sin(ph), r * std::cos(th));
    }
  }
  m.vertices_m.emplace_back(0, 0, -r);
  const int south = static_cast<int>(m.vertices_m.size()) - 1;
  auto ring = [&](int i, int j) { return 1 + (i - 1) * segments + (j % segments); };
  for (int j = 0; j < segments; ++j) m.triangles.push_back({0, ring(1, j), ring(1, j + 1)});
  for (int i = 1; i + 1 < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      m.triangles.push_back({ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)});
      m.triangles.push_back({ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)});
    }
  }
  for (int j = 0; j < segments; ++j) m.triangles.push_back({south, ring(rings - 1, j + 1), ring(rings - 1, j)});
  return m;
}

TriangleMesh cylinder_mesh(double r, double length, int segments) {
  segments = std::max(segments, 3);
  TriangleMesh m;
  const double h = length / 2;
  for (int j = 0; j < segments; ++j) {
    const double ph = 2 * std::numbers::pi * j / segments;
    m.vertices_m.emplace_back(r * std::cos(ph), r * std::sin(ph), -h);
    m.vertices_m.emplace_back(r * std::cos(ph), r * std::sin(ph), h);
  }
  const int bottom = static_cast<int>(m.vertices_m.size());
  m.vertices_m.emplace_back(0, 0, -h);
  m.vertices_m.emplace_back(0, 0, h);
  for (int j = 0; j < segments; ++j) {
    const int a = 2 * j, b = 2 * ((j + 1) % segments);
    m.triangles.push_back({a, b, a + 1});
    m.triangles.push_back({a + 1, b, b + 1});
    m.triangles.push_back({bottom, b, a});
    m.triangles.push_back({bottom + 1, a + 1, b + 1});
  }
  return m;
}

namespace {

struct HullFace {
  std::array<int, 3> v;
  Eigen::Vector3d normal;  // unit, outward
  double offset;           // normal · x = offset on the face plane
  bool alive = true;
};

HullFace make_face(const std::vector<Eigen::Vector3d>& p, int a, int b, int c, const Eigen::Vector3d& inside) {
  HullFace f{{a, b, c}, (p[static_cast<std::size_t>(b)] - p[static_cast<std::size_t>(a)])
                            .cross(p[static_cast<std::size_t>(c)] - p[static_cast<std::size_t>(a)]),
             0.0};
  f.normal.normalize();
  f.offset = f.normal.dot(p[static_cast<std::size_t>(a)]);
  if (f.normal.dot(inside) > f.offset) {  // keep the interior behind every face
    std::swap(f.v[1], f.v[2]);
    f.normal = -f.normal;
    f.offset = -f.offset;
  }
  return f;
}

}  // namespace

TriangleMesh convex_hull_mesh(const std::vector<Eigen::Vector3d>& pts) {
  // Incremental hull: start from a tetrahedron of extreme points, then add
  // each point outside the current hull by replacing the faces it sees with a
  // fan from it to their horizon. Points are taken in index order, so the
  // result is deterministic; O(n·faces) is ample for collision hulls.
  TriangleMesh m;
  m.vertices_m = pts;
  const int n = static_cast<int>(pts.size());
  if (n < 4) return m;
  auto P = [&](int i) -> const Eigen::Vector3d& { return pts[static_cast<std::size_t>(i)]; };
  int i0 = 0;
  for (int i = 1; i < n; ++i) {
    if (P(i).x() < P(i0).x()) i0 = i;
  }
  int i1 = i0;
  for (int i = 0; i < n; ++i) {
    if ((P(i) - P(i0)).squaredNorm() > (P(i1) - P(i0)).squaredNorm()) i1 = i;
  }
  const double scale = (P(i1) - P(i0)).norm();
  if (!(scale > 0)) return m;
  const double eps = 1e-9 * scale;
  const Eigen::Vector3d axis = (P(i1) - P(i0)) / scale;
  int i2 = -1;
  double best = eps;
  for (int i = 0; i < n; ++i) {
    const double d = (P(i) - P(i0)).cross(axis).norm();
    if (d > best) {
      best = d;
      i2 = i;
    }
  }
  if (i2 < 0) return m;  // all points on a line
  const Eigen::Vector3d plane_n = (P(i1) - P(i0)).cross(P(i2) - P(i0)).normalized();
  int i3 = -1;
  best = eps;
  for (int i = 0; i < n; ++i) {
    const double d = std::abs(plane_n.dot(P(i) - P(i0)));
    if (d > best) {
      best = d;
      i3 = i;
    }
  }
  if (i3 < 0) return m;  // flat: no volume to draw
  const Eigen::Vector3d inside = (P(i0) + P(i1) + P(i2) + P(i3)) / 4.0;
  std::vector<HullFace> faces{make_face(pts, i0, i1, i2, inside), make_face(pts, i0, i1, i3, inside),
                              make_face(pts, i0, i2, i3, inside), make_face(pts, i1, i2, i3, inside)};
  std::vector<std::pair<int, int>> visible_edges, horizon;
  for (int p = 0; p < n; ++p) {
    if (p == i0 || p == i1 || p == i2 || p == i3) continue;
    visible_edges.clear();
    for (auto& f : faces) {
      if (!f.alive || f.normal.dot(P(p)) - f.offset <= eps) continue;
      f.alive = false;
      for (int k = 0; k < 3; ++k) visible_edges.emplace_back(f.v[static_cast<std::size_t>(k)], f.v[static_cast<std::size_t>((k + 1) % 3)]);
    }
    if (visible_edges.empty()) continue;  // inside the hull
    // Horizon: visible edges whose reverse is not visible, kept in order found.
    horizon.clear();
    for (const auto& e : visible_edges) {
      const bool shared = std::find(visible_edges.begin(), visible_edges.end(), std::pair{e.second, e.first}) !=
                          visible_edges.end();
      if (!shared) horizon.push_back(e);
    }
    for (const auto& [a, b] : horizon) faces.push_back(make_face(pts, a, b, p, inside));
  }
  for (const auto& f : faces) {
    if (f.alive) m.triangles.push_back(f.v);
  }
  return m;
}

View View::top() {
  View v;
  v.rotation << 1, 0, 0, 0, 1, 0, 0, 0, 1;
  return v;
}

View View::side() {
  View v;  // camera at −y looking along +y: right = x, up = z, toward = −y
  v.rotation << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  return v;
}

View View::oblique(double az, double el) {
  const Eigen::Vector3d toward(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  const Eigen::Vector3d right = Eigen::Vector3d::UnitZ().cross(toward).normalized();
  const Eigen::Vector3d up = toward.cross(right);
  View v;
  v.rotation.row(0) = right.transpose();
  v.rotation.row(1) = up.transpose();
  v.rotation.row(2) = toward.transpose();
  return v;
}

std::vector<ShadedTriangle> render_meshes(const std::vector<PlacedMesh>& meshes, const View& view) {
  // Light in camera coordinates: from the upper left, slightly in front.
  const Eigen::Vector3d light_cam = Eigen::Vector3d(-0.4, 0.6, 0.7).normalized();
  const Eigen::Vector3d light = view.rotation.transpose() * light_cam;
  struct Keyed {
    ShadedTriangle t;
    std::size_t order;
  };
  std::vector<Keyed> out;
  std::size_t order = 0;
  for (const auto& pm : meshes) {
    if (pm.mesh == nullptr) continue;
    std::vector<Eigen::Vector3d> world;
    world.reserve(pm.mesh->vertices_m.size());
    for (const auto& v : pm.mesh->vertices_m) world.push_back(pm.pose * v);
    for (const auto& tri : pm.mesh->triangles) {
      for (int idx : tri) {
        if (idx < 0 || static_cast<std::size_t>(idx) >= world.size()) {
          throw std::invalid_argument("render_meshes: triangle index out of range");
        }
      }
      const Eigen::Vector3d& a = world[static_cast<std::size_t>(tri[0])];
      const Eigen::Vector3d& b = world[static_cast<std::size_t>(tri[1])];
      const Eigen::Vector3d& c = world[static_cast<std::size_t>(tri[2])];
      Eigen::Vector3d n = (b - a).cross(c - a);
      if (n.norm() == 0.0) continue;
      n.normalize();
      const double facing = view.rotation.row(2).dot(n);
      // Back faces are hidden by the front faces drawn later; shading uses |n·l|
      // so meshes with inconsistent winding still look solid.
      if (std::abs(facing) < 1e-6) continue;
      if (facing < 0) n = -n;
      const double lambert = std::max(0.0, n.dot(light));
      const double shade = 0.45 + 0.55 * lambert;
      Color col{static_cast<std::uint8_t>(std::lround(pm.color.r * shade)),
                static_cast<std::uint8_t>(std::lround(pm.color.g * shade)),
                static_cast<std::uint8_t>(std::lround(pm.color.b * shade))};
      ShadedTriangle t{{view.project(a), view.project(b), view.project(c)}, view.depth((a + b + c) / 3.0), col,
                       pm.translucent};
      out.push_back({t, order++});
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const Keyed& x, const Keyed& y) { return x.t.depth < y.t.depth; });
  std::vector<ShadedTriangle> sorted;
  sorted.reserve(out.size());
  for (auto& k : out) sorted.push_back(k.t);
  return sorted;
}

}  // namespace safeprio::reports
