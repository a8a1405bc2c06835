#include "cairn/sim/scene.hpp"

#include <embree3/rtcore.h>

#include <cmath>
#include <map>
#include <stdexcept>
#include <string>

namespace cairn::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr unsigned kStaticMask = 1u;
unsigned RobotMask(int i) { return 1u << (1 + i); }

struct Tris {
  std::vector<float> v;        // xyz
  std::vector<unsigned> idx;   // 3 per triangle
  unsigned Add(const Eigen::Vector3d& p) {
    v.push_back(static_cast<float>(p.x()));
    v.push_back(static_cast<float>(p.y()));
    v.push_back(static_cast<float>(p.z()));
    return static_cast<unsigned>(v.size() / 3 - 1);
  }
  void Tri(unsigned a, unsigned b, unsigned c) {
    idx.push_back(a);
    idx.push_back(b);
    idx.push_back(c);
  }
};

void AddBox(Tris& t, const Eigen::Vector3d& c, const Eigen::Vector3d& size, const Eigen::Matrix3d& R) {
  const Eigen::Vector3d h = 0.5 * size;
  unsigned v[8];
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d local((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 4) ? h.z() : -h.z());
    v[i] = t.Add(c + R * local);
  }
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    t.Tri(v[f[0]], v[f[1]], v[f[2]]);
    t.Tri(v[f[0]], v[f[2]], v[f[3]]);
  }
}

void AddCylinder(Tris& t, const Cylinder& c) {
  const int n = CircleSegments(c.radius);
  const unsigned bottom = t.Add({c.center.x(), c.center.y(), c.z0});
  const unsigned top = t.Add({c.center.x(), c.center.y(), c.z1});
  std::vector<unsigned> lo(n), hi(n);
  for (int i = 0; i < n; ++i) {
    // Vertices on the circle: the chord error bound holds between them.
    const double a = 2 * kPi * i / n;
    const double x = c.center.x() + c.radius * std::cos(a), y = c.center.y() + c.radius * std::sin(a);
    lo[i] = t.Add({x, y, c.z0});
    hi[i] = t.Add({x, y, c.z1});
  }
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    t.Tri(lo[i], lo[j], hi[j]);
    t.Tri(lo[i], hi[j], hi[i]);
    t.Tri(bottom, lo[j], lo[i]);
    t.Tri(top, hi[i], hi[j]);
  }
}

void AddTerrain(Tris& t, const Terrain& g) {
  const unsigned base = static_cast<unsigned>(t.v.size() / 3);
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      t.Add({g.origin.x() + i * g.cell, g.origin.y() + j * g.cell, g.z[static_cast<std::size_t>(j) * g.nx + i]});
    }
  }
  for (int j = 0; j + 1 < g.ny; ++j) {
    for (int i = 0; i + 1 < g.nx; ++i) {
      const unsigned a = base + static_cast<unsigned>(j * g.nx + i), b = a + 1, c = a + static_cast<unsigned>(g.nx), d = c + 1;
      t.Tri(a, b, d);
      t.Tri(a, d, c);
    }
  }
}

unsigned Attach(RTCDevice device, RTCScene scene, const Tris& t, unsigned mask, RTCBuildQuality quality) {
  RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), t.v.size() / 3));
  std::copy(t.v.begin(), t.v.end(), v);
  auto* idx = static_cast<unsigned*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), t.idx.size() / 3));
  std::copy(t.idx.begin(), t.idx.end(), idx);
  rtcSetGeometryMask(geom, mask);
  rtcSetGeometryBuildQuality(geom, quality);
  rtcCommitGeometry(geom);
  const unsigned id = rtcAttachGeometry(scene, geom);
  rtcReleaseGeometry(geom);
  return id;
}

}  // namespace

int CircleSegments(double r, double eps) {
  if (r <= eps) return 8;
  return std::max(8, static_cast<int>(std::ceil(kPi / std::acos(1.0 - eps / r))));
}

struct Scene::Impl {
  RTCDevice device = nullptr;
  RTCScene statics = nullptr;
  RTCScene robots = nullptr;
  std::vector<Material> materials;  // by static geometry id
  std::vector<unsigned> robot_geoms;
  std::vector<int> robot_of_geom;  // by robot-scene geometry id
  int robot_count = 0;
};

Scene::Scene(const World& world) : impl_(std::make_unique<Impl>()) {
  impl_->device = rtcNewDevice("threads=0");
  if (!impl_->device) throw std::runtime_error("embree: cannot create a device");
  impl_->statics = rtcNewScene(impl_->device);
  rtcSetSceneBuildQuality(impl_->statics, RTC_BUILD_QUALITY_HIGH);
  // One geometry per material keeps the BVH lean and gives the material from the geometry id.
  std::map<Material, Tris> by_material;
  AddTerrain(by_material[Material::kGround], world.terrain);
  for (const Box& b : world.boxes) {
    AddBox(by_material[b.material], b.center, b.size, Eigen::AngleAxisd(b.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix());
  }
  for (const Cylinder& c : world.cylinders) AddCylinder(by_material[c.material], c);
  for (const Mesh& m : world.meshes) {
    Tris& t = by_material[m.material];
    const unsigned base = static_cast<unsigned>(t.v.size() / 3);
    for (const auto& v : m.vertices) t.Add(v.cast<double>());
    for (const auto& tri : m.triangles) t.Tri(base + tri[0], base + tri[1], base + tri[2]);
  }
  for (const auto& [material, tris] : by_material) {
    if (tris.idx.empty()) continue;
    const unsigned id = Attach(impl_->device, impl_->statics, tris, kStaticMask, RTC_BUILD_QUALITY_HIGH);
    if (impl_->materials.size() <= id) impl_->materials.resize(id + 1, Material::kProp);
    impl_->materials[id] = material;
    triangles_ += tris.idx.size() / 3;
  }
  rtcCommitScene(impl_->statics);
  impl_->robots = rtcNewScene(impl_->device);
  rtcSetSceneFlags(impl_->robots, RTC_SCENE_FLAG_DYNAMIC);
  rtcSetSceneBuildQuality(impl_->robots, RTC_BUILD_QUALITY_LOW);
  rtcCommitScene(impl_->robots);
}

Scene::~Scene() {
  rtcReleaseScene(impl_->robots);
  rtcReleaseScene(impl_->statics);
  rtcReleaseDevice(impl_->device);
}

void Scene::SetRobots(const std::vector<RobotBody>& bodies) {
  if (bodies.size() > static_cast<std::size_t>(kMaxRobots)) throw std::invalid_argument("at most 30 robots");
  for (unsigned id : impl_->robot_geoms) rtcDetachGeometry(impl_->robots, id);
  impl_->robot_geoms.clear();
  impl_->robot_of_geom.clear();
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    Tris t;
    const Eigen::Isometry3d& T = bodies[i].T_world_body;
    const Eigen::Vector3d centre = T * Eigen::Vector3d(0, 0, 0.5 * bodies[i].size.z());
    AddBox(t, centre, bodies[i].size, T.linear());
    const unsigned id = Attach(impl_->device, impl_->robots, t, RobotMask(static_cast<int>(i)), RTC_BUILD_QUALITY_LOW);
    impl_->robot_geoms.push_back(id);
    if (impl_->robot_of_geom.size() <= id) impl_->robot_of_geom.resize(id + 1, -1);
    impl_->robot_of_geom[id] = static_cast<int>(i);
  }
  impl_->robot_count = static_cast<int>(bodies.size());
  rtcCommitScene(impl_->robots);
}

void Scene::Cast(const RayPacket& in, HitPacket& out) const {
  alignas(64) RTCRayHit16 rh;
  alignas(64) int valid[16];
  const unsigned mask = in.robot >= 0 ? ~RobotMask(in.robot) : ~0u;
  for (int i = 0; i < 16; ++i) {
    valid[i] = i < in.count ? -1 : 0;
    const int k = i < in.count ? i : 0;
    rh.ray.org_x[i] = in.ox[k];
    rh.ray.org_y[i] = in.oy[k];
    rh.ray.org_z[i] = in.oz[k];
    rh.ray.dir_x[i] = in.dx[k];
    rh.ray.dir_y[i] = in.dy[k];
    rh.ray.dir_z[i] = in.dz[k];
    rh.ray.tnear[i] = 0.0f;
    rh.ray.tfar[i] = in.tmax[k];
    rh.ray.time[i] = 0.0f;
    rh.ray.mask[i] = mask;
    rh.ray.id[i] = static_cast<unsigned>(i);
    rh.ray.flags[i] = 0;
    rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
  }
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcIntersect16(valid, impl_->statics, &ctx, &rh);
  unsigned static_geom[16];
  for (int i = 0; i < 16; ++i) static_geom[i] = rh.hit.geomID[i];
  if (impl_->robot_count > 0) {
    // Robots: only hits nearer than the static one (tfar was shortened by the first cast).
    for (int i = 0; i < 16; ++i) rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect16(valid, impl_->robots, &ctx, &rh);
  }
  for (int i = 0; i < in.count; ++i) {
    out.robot[i] = -1;
    unsigned geom = static_geom[i];
    bool robot_hit = false;
    if (impl_->robot_count > 0 && rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID) {
      geom = rh.hit.geomID[i];
      robot_hit = true;
    }
    if (geom == RTC_INVALID_GEOMETRY_ID) {
      out.t[i] = std::numeric_limits<float>::infinity();
      out.cos_incidence[i] = 0;
      out.material[i] = Material::kGround;
      continue;
    }
    out.t[i] = rh.ray.tfar[i];
    const Eigen::Vector3f n(rh.hit.Ng_x[i], rh.hit.Ng_y[i], rh.hit.Ng_z[i]);
    const Eigen::Vector3f d(in.dx[i], in.dy[i], in.dz[i]);
    const float nn = n.norm();
    out.cos_incidence[i] = nn > 0 ? std::abs(n.dot(d)) / nn : 1.0f;
    if (robot_hit) {
      out.material[i] = Material::kRobot;
      out.robot[i] = impl_->robot_of_geom[geom];
    } else {
      out.material[i] = impl_->materials[geom];
    }
  }
}

Hit Scene::Cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double tmax, int robot) const {
  RayPacket p;
  p.count = 1;
  p.robot = robot;
  p.ox[0] = static_cast<float>(origin.x());
  p.oy[0] = static_cast<float>(origin.y());
  p.oz[0] = static_cast<float>(origin.z());
  p.dx[0] = static_cast<float>(dir.x());
  p.dy[0] = static_cast<float>(dir.y());
  p.dz[0] = static_cast<float>(dir.z());
  p.tmax[0] = static_cast<float>(tmax);
  HitPacket h;
  Cast(p, h);
  return {h.t[0], h.cos_incidence[0], h.material[0], h.robot[0]};
}

}  // namespace cairn::sim
