#include "cairn/collision/collision.hpp"

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/broadphase/default_broadphase_callbacks.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>

#include <cmath>

namespace cairn::collision {

Occupancy Occupancy::Empty(const Eigen::Vector3d& origin, double resolution_m, int nx, int ny, int nz) {
  Occupancy o;
  o.origin = origin;
  o.resolution_m = resolution_m;
  o.nx = nx, o.ny = ny, o.nz = nz;
  o.bits.assign((static_cast<std::size_t>(nx) * ny * nz + 7) / 8, 0);
  return o;
}

Result<void> Occupancy::Validate() const {
  if (!origin.allFinite()) return Error{"occupancy.origin is not finite"};
  if (!(resolution_m > 0) || !std::isfinite(resolution_m)) return Error{"occupancy.resolution_m must be > 0"};
  if (nx < 0 || ny < 0 || nz < 0) return Error{"occupancy sizes must be >= 0"};
  const std::size_t voxels = static_cast<std::size_t>(nx) * ny * nz;
  if (voxels > 50'000'000) return Error{"occupancy has " + std::to_string(voxels) + " voxels (at most 50 million)"};
  if (bits.size() == (voxels + 7) / 8) {
    std::size_t occupied = 0;
    for (std::uint8_t b : bits) occupied += static_cast<std::size_t>(__builtin_popcount(b));
    if (occupied > 2'000'000) return Error{"occupancy has " + std::to_string(occupied) + " occupied voxels (at most 2 million)"};
  }
  if (bits.size() != (voxels + 7) / 8) {
    return Error{"occupancy.occupied has " + std::to_string(bits.size()) + " bytes, expected " + std::to_string((voxels + 7) / 8) + " for " +
                 std::to_string(nx) + " x " + std::to_string(ny) + " x " + std::to_string(nz) + " voxels"};
  }
  return Ok();
}

struct CollisionChecker::Impl {
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> voxels;
  fcl::DynamicAABBTreeCollisionManagerd manager;
  std::shared_ptr<fcl::Cylinderd> cylinder;
  double lift = 0;  ///< cylinder centre above the point
  bool bounded = false;
  Eigen::Vector2d lo, hi;  ///< the grid's extent in x-y: outside it is unknown, never free
};

CollisionChecker::CollisionChecker(const Occupancy& o, const RobotShape& robot) : impl_(std::make_unique<Impl>()), robot_(robot) {
  // One box per run of occupied voxels along x (the same union as one box per voxel, with far
  // fewer objects: a floor layer of 210 x 210 voxels becomes 210 boxes).
  for (int z = 0; z < o.nz; ++z) {
    for (int y = 0; y < o.ny; ++y) {
      for (int x = 0; x < o.nx;) {
        if (!o.Occupied(x, y, z)) {
          ++x;
          continue;
        }
        int end = x;
        while (end < o.nx && o.Occupied(end, y, z)) ++end;
        const double len = (end - x) * o.resolution_m;
        auto box = std::make_shared<fcl::Boxd>(len, o.resolution_m, o.resolution_m);
        fcl::Transform3d T = fcl::Transform3d::Identity();
        T.translation() = o.origin + Eigen::Vector3d(x * o.resolution_m + 0.5 * len, (y + 0.5) * o.resolution_m, (z + 0.5) * o.resolution_m);
        impl_->voxels.push_back(std::make_unique<fcl::CollisionObjectd>(box, T));
        x = end;
      }
    }
  }
  std::vector<fcl::CollisionObjectd*> objects;
  for (auto& v : impl_->voxels) objects.push_back(v.get());
  impl_->manager.registerObjects(objects);
  impl_->manager.setup();
  const double h = std::max(1e-3, robot.height_m - robot.ground_clearance_m);
  impl_->cylinder = std::make_shared<fcl::Cylinderd>(robot.radius_m, h);
  impl_->lift = robot.ground_clearance_m + 0.5 * h;
  impl_->bounded = o.nx > 0 && o.ny > 0;
  impl_->lo = o.origin.head<2>();
  impl_->hi = o.origin.head<2>() + o.resolution_m * Eigen::Vector2d(o.nx, o.ny);
}

CollisionChecker::~CollisionChecker() = default;

std::size_t CollisionChecker::boxes() const { return impl_->voxels.size(); }

bool CollisionChecker::Free(const Eigen::Vector3d& p) const {
  if (impl_->bounded && (p.x() < impl_->lo.x() || p.y() < impl_->lo.y() || p.x() > impl_->hi.x() || p.y() > impl_->hi.y())) return false;
  if (impl_->voxels.empty()) return true;
  fcl::Transform3d T = fcl::Transform3d::Identity();
  T.translation() = p + Eigen::Vector3d(0, 0, impl_->lift);
  fcl::CollisionObjectd robot(impl_->cylinder, T);
  fcl::DefaultCollisionData<double> data;
  impl_->manager.collide(&robot, &data, fcl::DefaultCollisionFunction);
  return !data.result.isCollision();
}

bool CollisionChecker::SegmentFree(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double step) const {
  if (!(step > 0)) step = std::max(0.02, 0.5 * robot_.radius_m);
  const double len = (b - a).norm();
  const double samples = std::ceil(len / step);
  if (!(samples <= 1e6)) return false;  // a segment too long (or not finite) to check is not free
  const int n = std::max(1, static_cast<int>(samples));
  for (int i = 0; i <= n; ++i) {
    if (!Free(a + (b - a) * (static_cast<double>(i) / n))) return false;
  }
  return true;
}

namespace {

// CollisionChecker::Free without FCL (see SegmentFree below).
bool FreeAt(const Occupancy& o, const RobotShape& robot, const Eigen::Vector3d& p) {
  if (o.nx > 0 && o.ny > 0) {
    const double hx = o.origin.x() + o.resolution_m * o.nx, hy = o.origin.y() + o.resolution_m * o.ny;
    if (p.x() < o.origin.x() || p.y() < o.origin.y() || p.x() > hx || p.y() > hy) return false;
  }
  const double res = o.resolution_m, r = robot.radius_m;
  const double h = std::max(1e-3, robot.height_m - robot.ground_clearance_m);
  const double z0 = p.z() + robot.ground_clearance_m, z1 = z0 + h;  // the cylinder's heights
  const Eigen::Vector3d q = (p - o.origin) / res;                     // in voxels
  const double rv = r / res;
  const int x0 = std::max(0, static_cast<int>(std::floor(q.x() - rv))), x1 = std::min(o.nx - 1, static_cast<int>(std::floor(q.x() + rv)));
  const int y0 = std::max(0, static_cast<int>(std::floor(q.y() - rv))), y1 = std::min(o.ny - 1, static_cast<int>(std::floor(q.y() + rv)));
  // Voxel z spans [z, z + 1] in voxels: overlap with the cylinder's open interval.
  const int zl = std::max(0, static_cast<int>(std::floor((z0 - o.origin.z()) / res))),
            zh = std::min(o.nz - 1, static_cast<int>(std::ceil((z1 - o.origin.z()) / res)) - 1);
  const double r2 = rv * rv;
  for (int z = zl; z <= zh; ++z) {
    const double vz0 = o.origin.z() + z * res, vz1 = vz0 + res;
    if (!(vz1 > z0 && vz0 < z1)) continue;
    for (int y = y0; y <= y1; ++y) {
      const double dy = std::max({static_cast<double>(y) - q.y(), 0.0, q.y() - static_cast<double>(y + 1)});
      for (int x = x0; x <= x1; ++x) {
        if (!o.Occupied(x, y, z)) continue;
        const double dx = std::max({static_cast<double>(x) - q.x(), 0.0, q.x() - static_cast<double>(x + 1)});
        if (dx * dx + dy * dy < r2) return false;
      }
    }
  }
  return true;
}

}  // namespace

bool SegmentFree(const Occupancy& o, const RobotShape& robot, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double step) {
  if (!(step > 0)) step = std::max(0.02, 0.5 * robot.radius_m);
  const double len = (b - a).norm();
  const double samples = std::ceil(len / step);
  if (!(samples <= 1e6)) return false;
  const int n = std::max(1, static_cast<int>(samples));
  for (int i = 0; i <= n; ++i) {
    if (!FreeAt(o, robot, a + (b - a) * (static_cast<double>(i) / n))) return false;
  }
  return true;
}

}  // namespace cairn::collision
