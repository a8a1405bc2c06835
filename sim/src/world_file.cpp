#include "cairn/sim/world_file.hpp"

#include "cairn/cloud_io/cloud_io.hpp"
#include "cairn/yaml/strict.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace cairn::sim {
namespace {

using yaml::Fail;
using yaml::OnlyKeys;
using yaml::SchemaError;

using yaml::Number;
using yaml::Numbers;

Material ParseMaterial(const YAML::Node& n, const std::string& path, Material fallback) {
  if (!n) return fallback;
  static const std::map<std::string, Material> names = {
      {"ground", Material::kGround}, {"road", Material::kRoad},         {"sidewalk", Material::kSidewalk},
      {"ramp", Material::kRamp},     {"building", Material::kBuilding}, {"wall", Material::kWall},
      {"car", Material::kCar},       {"pole", Material::kPole},         {"trunk", Material::kTrunk},
      {"foliage", Material::kFoliage}, {"container", Material::kContainer}, {"fence", Material::kFence},
      {"prop", Material::kProp}};
  const std::string s = n.IsScalar() ? n.Scalar() : "";
  auto it = names.find(s);
  if (it == names.end()) Fail(path, "unknown material '" + s + "'");
  return it->second;
}

// ---- mesh readers ----

Mesh ReadObj(std::istream& in, const std::string& path) {
  Mesh m;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    std::istringstream ss(line);
    std::string tag;
    if (!(ss >> tag)) continue;
    if (tag == "v") {
      double x, y, z;
      if (!(ss >> x >> y >> z)) Fail(path + ":" + std::to_string(n), "a vertex needs x y z");
      m.vertices.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
    } else if (tag == "f") {
      std::vector<int> idx;
      std::string tok;
      while (ss >> tok) {
        const int i = std::atoi(tok.c_str());  // "i", "i/t", "i/t/n"
        if (i == 0) Fail(path + ":" + std::to_string(n), "bad face index '" + tok + "'");
        idx.push_back(i > 0 ? i - 1 : static_cast<int>(m.vertices.size()) + i);
      }
      if (idx.size() < 3) Fail(path + ":" + std::to_string(n), "a face needs 3 vertices");
      for (std::size_t k = 1; k + 1 < idx.size(); ++k) m.triangles.emplace_back(idx[0], idx[k], idx[k + 1]);
    }
  }
  return m;
}

void CheckMesh(const Mesh& m, const std::string& path) {
  for (const auto& v : m.vertices) {
    if (!v.allFinite()) Fail(path, "a vertex is not finite");
  }
  for (const auto& t : m.triangles) {
    for (int k = 0; k < 3; ++k) {
      if (t[k] < 0 || t[k] >= static_cast<int>(m.vertices.size())) Fail(path, "face index " + std::to_string(t[k]) + " out of range");
    }
  }
}

}  // namespace

Result<Mesh> LoadMesh(const std::string& path) {
  try {
    std::ifstream in(path, std::ios::binary);
    if (!in) return Error{path + ": cannot open the mesh"};
    const std::string ext = std::filesystem::path(path).extension().string();
    Mesh m;
    if (ext == ".obj" || ext == ".OBJ") {
      m = ReadObj(in, path);
    } else if (ext == ".ply" || ext == ".PLY") {
      auto ply = cloud_io::ReadPly(path);
      if (!ply) return Error{ply.error()};
      m.vertices = std::move(ply->points);
      m.triangles = std::move(ply->triangles);
    } else {
      return Error{path + ": unknown mesh format (use .ply or .obj)"};
    }
    CheckMesh(m, path);
    if (m.triangles.empty()) return Error{path + ": no faces"};
    return m;
  } catch (const SchemaError& e) {
    return Error{e.message};
  }
}

Result<World> LoadWorldFile(const std::string& path) {
  try {
    YAML::Node root;
    try {
      root = YAML::LoadFile(path);
    } catch (const YAML::BadFile&) {
      return Error{path + ": cannot open the world file"};
    } catch (const YAML::Exception& e) {
      return Error{path + ": not valid YAML: " + e.what()};
    }
    OnlyKeys(root, "", {"name", "bounds", "ground", "boxes", "cylinders", "meshes", "spawns"});
    World w;
    w.name = root["name"] ? root["name"].as<std::string>() : std::filesystem::path(path).stem().string();
    if (!root["bounds"] || !root["bounds"].IsSequence() || root["bounds"].size() != 2) Fail("bounds", "required: [[xmin, ymin], [xmax, ymax]]");
    const auto lo = Numbers(root["bounds"][0], "bounds[0]", 2), hi = Numbers(root["bounds"][1], "bounds[1]", 2);
    if (!(hi[0] > lo[0] && hi[1] > lo[1])) Fail("bounds", "max must exceed min");
    if (hi[0] - lo[0] > 5000 || hi[1] - lo[1] > 5000) Fail("bounds", "at most 5 km across");
    w.min = {lo[0], lo[1]};
    w.max = {hi[0], hi[1]};
    double ground_z = 0;
    if (const auto g = root["ground"]) {
      OnlyKeys(g, "ground", {"z"});
      if (g["z"]) ground_z = Number(g["z"], "ground.z");
    }
    w.terrain = FlatTerrain(w.min, w.max, ground_z);
    if (const auto boxes = root["boxes"]) {
      if (!boxes.IsSequence()) Fail("boxes", "expected a list");
      for (std::size_t i = 0; i < boxes.size(); ++i) {
        const std::string p = "boxes[" + std::to_string(i) + "]";
        OnlyKeys(boxes[i], p, {"center", "size", "yaw", "material"});
        const auto c = Numbers(boxes[i]["center"], p + ".center", 3), s = Numbers(boxes[i]["size"], p + ".size", 3);
        if (s[0] <= 0 || s[1] <= 0 || s[2] <= 0) Fail(p + ".size", "must be positive");
        w.boxes.push_back({{c[0], c[1], c[2]}, {s[0], s[1], s[2]}, boxes[i]["yaw"] ? Number(boxes[i]["yaw"], p + ".yaw") : 0.0,
                           ParseMaterial(boxes[i]["material"], p + ".material", Material::kBuilding)});
      }
    }
    if (const auto cyl = root["cylinders"]) {
      if (!cyl.IsSequence()) Fail("cylinders", "expected a list");
      for (std::size_t i = 0; i < cyl.size(); ++i) {
        const std::string p = "cylinders[" + std::to_string(i) + "]";
        OnlyKeys(cyl[i], p, {"center", "radius", "z", "material"});
        const auto c = Numbers(cyl[i]["center"], p + ".center", 2), z = Numbers(cyl[i]["z"], p + ".z", 2);
        const double r = Number(cyl[i]["radius"], p + ".radius");
        if (r <= 0) Fail(p + ".radius", "must be positive");
        if (z[1] <= z[0]) Fail(p + ".z", "top must be above bottom");
        w.cylinders.push_back({{c[0], c[1]}, r, z[0], z[1], ParseMaterial(cyl[i]["material"], p + ".material", Material::kPole)});
      }
    }
    if (const auto meshes = root["meshes"]) {
      if (!meshes.IsSequence()) Fail("meshes", "expected a list");
      for (std::size_t i = 0; i < meshes.size(); ++i) {
        const std::string p = "meshes[" + std::to_string(i) + "]";
        OnlyKeys(meshes[i], p, {"file", "position", "yaw", "scale", "material"});
        if (!meshes[i]["file"]) Fail(p + ".file", "required");
        std::filesystem::path file = meshes[i]["file"].as<std::string>();
        if (file.is_relative()) file = std::filesystem::path(path).parent_path() / file;
        auto mesh = LoadMesh(file.string());
        if (!mesh) Fail(p + ".file", mesh.error());
        const auto pos = meshes[i]["position"] ? Numbers(meshes[i]["position"], p + ".position", 3) : std::vector<double>{0, 0, 0};
        const double yaw = meshes[i]["yaw"] ? Number(meshes[i]["yaw"], p + ".yaw") : 0.0;
        const double scale = meshes[i]["scale"] ? Number(meshes[i]["scale"], p + ".scale") : 1.0;
        if (scale <= 0) Fail(p + ".scale", "must be positive");
        const double c = std::cos(yaw), s = std::sin(yaw);
        for (auto& v : mesh->vertices) {
          const double x = scale * v.x(), y = scale * v.y();
          v = Eigen::Vector3f(static_cast<float>(pos[0] + c * x - s * y), static_cast<float>(pos[1] + s * x + c * y),
                              static_cast<float>(pos[2] + scale * v.z()));
        }
        mesh->material = ParseMaterial(meshes[i]["material"], p + ".material", Material::kProp);
        w.meshes.push_back(std::move(*mesh));
      }
    }
    if (const auto sp = root["spawns"]) {
      if (!sp.IsSequence()) Fail("spawns", "expected a list of [x, y, yaw]");
      for (std::size_t i = 0; i < sp.size(); ++i) {
        const auto v = Numbers(sp[i], "spawns[" + std::to_string(i) + "]", 3);
        w.spawns.push_back({v[0], v[1], v[2]});
      }
    } else {
      for (int i = 0; i < 8; ++i) w.spawns.push_back({w.min.x() + 3 + 3.0 * (i / 2), (i % 2 ? -1.5 : 1.5), 0.0});
    }
    return w;
  } catch (const SchemaError& e) {
    return Error{path + ": " + e.message};
  } catch (const YAML::Exception& e) {
    return Error{path + ": " + e.what()};
  }
}

}  // namespace cairn::sim
