// Point clouds and meshes from files: PCD (ascii, binary, binary_compressed), PLY (ascii and
// binary little endian; vertices and faces) and KITTI Velodyne .bin (float32 x y z intensity).
// Every reader checks its header against the file's size and names what is wrong.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "cairn/result.hpp"

namespace cairn::cloud_io {

struct CloudFile {
  std::vector<Eigen::Vector3f> points;     ///< in file order; organized clouds keep NaN holes
  std::vector<float> intensity;            ///< empty when the file has none
  std::vector<int> ring;                   ///< the laser of each point (a PCD "ring" field, as drivers write it); empty when none
  std::vector<Eigen::Vector3i> triangles;  ///< PLY faces (fans split into triangles)
  int width = 0, height = 1;               ///< PCD organization (height > 1: an organized scan)
};

/// By extension: .pcd, .ply or .bin.
Result<CloudFile> ReadCloud(const std::string& path);
Result<CloudFile> ReadPcd(const std::string& path);
Result<CloudFile> ReadPly(const std::string& path);
Result<CloudFile> ReadKittiBin(const std::string& path);

/// Binary little-endian PLY of the points (x y z as float).
Result<void> WritePly(const std::string& path, const std::vector<Eigen::Vector3f>& points);

/// Files larger than this many points are refused (a corrupt header cannot allocate the machine).
inline constexpr std::size_t kMaxPoints = 50'000'000;

}  // namespace cairn::cloud_io
