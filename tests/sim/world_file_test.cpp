#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "cairn/sim/world_file.hpp"

namespace cairn::sim {
namespace {

namespace fs = std::filesystem;

class WorldFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // One directory level: a parameterized test's name ("Name/3") has a slash.
    std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::replace(name.begin(), name.end(), '/', '_');
    dir_ = fs::temp_directory_path() / ("cairn-world-" + std::to_string(::getpid()) + "-" + name);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
  fs::path dir_;
};

TEST_F(WorldFileTest, LoadsPrimitivesAndMeshes) {
  Write("tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 1\nf 1 2 3\nf 2 4/1 3//2\n");
  Write("quad.ply",
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
        "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n");
  // A binary little-endian PLY: 3 double vertices, one triangle.
  {
    std::string bin = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
                      "property double z\nelement face 1\nproperty list uchar uint vertex_indices\nend_header\n";
    const double v[9] = {0, 0, 0, 2, 0, 0, 0, 2, 0};
    bin.append(reinterpret_cast<const char*>(v), sizeof(v));
    const unsigned char n = 3;
    const std::uint32_t idx[3] = {0, 1, 2};
    bin.append(reinterpret_cast<const char*>(&n), 1);
    bin.append(reinterpret_cast<const char*>(idx), sizeof(idx));
    Write("bin.ply", bin);
  }
  const std::string path = Write("w.yaml", R"(
name: yard
bounds: [[-10, -10], [10, 10]]
ground: {z: 0.5}
boxes: [{center: [1, 2, 1.5], size: [2, 2, 2], yaw: 0.5, material: container}]
cylinders: [{center: [-3, 3], radius: 0.2, z: [0.5, 4], material: pole}]
meshes:
  - {file: tri.obj, position: [5, 5, 0.5], yaw: 1.0, scale: 2.0, material: prop}
  - {file: quad.ply}
  - {file: bin.ply}
spawns: [[-5, -5, 0.0], [-5, -2, 0.0]]
)");
  auto w = LoadWorldFile(path);
  ASSERT_TRUE(w.ok()) << w.error();
  EXPECT_EQ(w->name, "yard");
  EXPECT_NEAR(w->terrain.Height(0, 0), 0.5, 1e-9);
  ASSERT_EQ(w->boxes.size(), 1u);
  EXPECT_EQ(w->boxes[0].material, Material::kContainer);
  ASSERT_EQ(w->meshes.size(), 3u);
  EXPECT_EQ(w->meshes[0].triangles.size(), 2u);
  EXPECT_EQ(w->meshes[1].triangles.size(), 2u);  // the quad, fanned
  EXPECT_EQ(w->meshes[2].triangles.size(), 1u);
  EXPECT_NEAR(w->meshes[2].vertices[1].x(), 2.0f, 1e-6);
  // Placed: scaled by 2, turned by 1 rad, moved to (5, 5, 0.5).
  EXPECT_NEAR(w->meshes[0].vertices[1].x(), 5 + 2 * std::cos(1.0), 1e-5);
  EXPECT_NEAR(w->meshes[0].vertices[1].y(), 5 + 2 * std::sin(1.0), 1e-5);
  EXPECT_EQ(w->spawns.size(), 2u);
}

struct BadWorld {
  const char* yaml;
  const char* error;
};

class WorldFileErrors : public WorldFileTest, public ::testing::WithParamInterface<BadWorld> {};

TEST_P(WorldFileErrors, NameWhatIsWrong) {
  Write("broken.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                      "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n");
  Write("badidx.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  const std::string path = Write("w.yaml", GetParam().yaml);
  auto w = LoadWorldFile(path);
  ASSERT_FALSE(w.ok());
  EXPECT_NE(w.error().find(GetParam().error), std::string::npos) << w.error();
  EXPECT_EQ(w.error().rfind(path, 0), 0u) << "errors start with the file: " << w.error();
}

INSTANTIATE_TEST_SUITE_P(
    Cases, WorldFileErrors,
    ::testing::Values(BadWorld{"name: x\n", "bounds: required"},
                      BadWorld{"bounds: [[0, 0], [-1, 5]]\n", "bounds: max must exceed min"},
                      BadWorld{"bounds: [[0, 0], [10, 10]]\nboxs: []\n", "boxs: unknown key"},
                      BadWorld{"bounds: [[0, 0], [10, 10]]\nboxes: [{center: [1, 2], size: [1, 1, 1]}]\n",
                               "boxes[0].center: expected a list of 3 numbers"},
                      BadWorld{"bounds: [[0, 0], [10, 10]]\nboxes: [{center: [1, 2, 3], size: [1, -1, 1]}]\n",
                               "boxes[0].size: must be positive"},
                      BadWorld{"bounds: [[0, 0], [10, 10]]\ncylinders: [{center: [1, 2], radius: 1, z: [3, 1]}]\n",
                               "cylinders[0].z: top must be above bottom"},
                      BadWorld{"bounds: [[0, 0], [10, 10]]\nboxes: [{center: [1, 2, 3], size: [1, 1, 1], material: lava}]\n",
                               "boxes[0].material: unknown material 'lava'"},
                      BadWorld{"bounds: [[0, 0], [10, 10]]\nmeshes: [{file: missing.ply}]\n", "missing.ply: cannot open the mesh"},
                      BadWorld{"bounds: [[0, 0], [10, 10]]\nmeshes: [{file: broken.ply}]\n", "broken.ply: truncated: 2 of 3 vertices"},
                      BadWorld{"bounds: [[0, 0], [10, 10]]\nmeshes: [{file: badidx.obj}]\n", "face index 8 out of range"},
                      BadWorld{"bounds: [[0, 0], [10, 10]]\nspawns: [[1, 2]]\n", "spawns[0]: expected a list of 3 numbers"},
                      BadWorld{"bounds: [[0, 0], [10, 10]\n", "not valid YAML"}));

TEST(WorldFile, MissingFile) {
  auto w = LoadWorldFile("/nonexistent/world.yaml");
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.error(), "/nonexistent/world.yaml: cannot open the world file");
}

}  // namespace
}  // namespace cairn::sim
