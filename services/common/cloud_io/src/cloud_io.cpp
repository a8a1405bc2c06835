#include <cstdio>
#include <filesystem>
#include <fstream>

#include "cairn/cloud_io/cloud_io.hpp"

namespace cairn::cloud_io {

Result<CloudFile> ReadCloud(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".pcd") return ReadPcd(path);
  if (ext == ".ply") return ReadPly(path);
  if (ext == ".bin") return ReadKittiBin(path);
  return Error{path + ": unknown point cloud format '" + ext + "' (use .pcd, .ply or KITTI .bin)"};
}

Result<CloudFile> ReadKittiBin(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return Error{path + ": cannot open the point cloud"};
  const auto bytes = static_cast<std::size_t>(in.tellg());
  if (bytes % 16 != 0) return Error{path + ": " + std::to_string(bytes) + " bytes is not a whole number of KITTI points (16 bytes each)"};
  const std::size_t n = bytes / 16;
  if (n > kMaxPoints) return Error{path + ": too many points"};
  std::vector<float> raw(n * 4);
  in.seekg(0);
  if (!in.read(reinterpret_cast<char*>(raw.data()), static_cast<std::streamsize>(bytes))) return Error{path + ": read failed"};
  CloudFile c;
  c.width = static_cast<int>(n);
  c.points.reserve(n);
  c.intensity.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    c.points.emplace_back(raw[4 * i], raw[4 * i + 1], raw[4 * i + 2]);
    c.intensity.push_back(raw[4 * i + 3]);
  }
  return c;
}

Result<void> WritePly(const std::string& path, const std::vector<Eigen::Vector3f>& points) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return Error{path + ": cannot create the file"};
  std::fprintf(f, "ply\nformat binary_little_endian 1.0\nelement vertex %zu\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
               points.size());
  bool ok = true;
  for (const auto& p : points) ok = ok && std::fwrite(p.data(), sizeof(float), 3, f) == 3;
  if (std::fclose(f) != 0 || !ok) return Error{path + ": write failed"};
  return Ok();
}

}  // namespace cairn::cloud_io
