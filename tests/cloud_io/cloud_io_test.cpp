#include "cairn/cloud_io/cloud_io.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "support/repo_data.hpp"

namespace cairn::cloud_io {
namespace {

std::string Temp(const std::string& name, const std::string& bytes) {
  const auto path = std::filesystem::temp_directory_path() / ("cairn_cio_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(path, std::ios::binary) << bytes;
  return path.string();
}

std::string Floats(std::initializer_list<float> v) {
  std::string s(v.size() * 4, '\0');
  std::memcpy(s.data(), std::data(v), s.size());
  return s;
}

const std::string kPcdHeader = "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n";

TEST(Pcd, AsciiBinaryAndCompressedReadTheSamePoints) {
  const auto ascii = Temp("a.pcd", kPcdHeader + "WIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n1 2 3 7\nnan nan nan 0\n");
  const auto binary = Temp("b.pcd", kPcdHeader + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary\n" + Floats({1, 2, 3, 7, NAN, NAN, NAN, 0}));
  // binary_compressed stores the fields one after another (x x y y z z i i), LZF-packed: here one
  // literal run of 32 bytes ("31" + the bytes).
  const std::string fields = Floats({1, NAN, 2, NAN, 3, NAN, 7, 0});
  std::uint32_t sizes[2] = {33, 32};
  std::string packed(reinterpret_cast<const char*>(sizes), 8);
  packed += static_cast<char>(31);
  packed += fields;
  const auto compressed = Temp("c.pcd", kPcdHeader + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary_compressed\n" + packed);
  for (const auto& path : {ascii, binary, compressed}) {
    const auto c = ReadCloud(path);
    ASSERT_TRUE(c.ok()) << c.error();
    ASSERT_EQ(c->points.size(), 2u) << path;
    EXPECT_EQ(c->points[0], Eigen::Vector3f(1, 2, 3)) << path;
    EXPECT_TRUE(std::isnan(c->points[1].x())) << path;
    ASSERT_EQ(c->intensity.size(), 2u);
    EXPECT_EQ(c->intensity[0], 7.0f);
    EXPECT_EQ(c->width, 2);
    std::filesystem::remove(path);
  }
}

// A driver's layout (Ouster's ROS PCD: a 4-byte pad field "_", U16 and U32 fields around x y z
// and intensity) and double coordinates with a packed rgb: the extra fields are skipped.
TEST(Pcd, ExtraFieldsPaddingAndDoubleCoordinates) {
  const std::string header =
      "VERSION 0.7\nFIELDS x y z _ intensity t reflectivity ring ambient range\nSIZE 4 4 4 1 4 4 2 2 2 4\n"
      "TYPE F F F U F U U U U U\nCOUNT 1 1 1 4 1 1 1 1 1 1\nWIDTH 2\nHEIGHT 2\nPOINTS 4\nDATA binary\n";
  std::string body;
  for (int i = 0; i < 4; ++i) {
    body += Floats({1.0f * i, 2.0f, -3.0f}) + std::string(4, '\x7f') + Floats({10.0f + i});
    const std::uint32_t t = 100;
    const std::uint16_t small[3] = {7, static_cast<std::uint16_t>(i / 2), 3};
    const std::uint32_t range = 1000;
    body += std::string(reinterpret_cast<const char*>(&t), 4) + std::string(reinterpret_cast<const char*>(small), 6) +
            std::string(reinterpret_cast<const char*>(&range), 4);
  }
  const auto ouster = Temp("ouster.pcd", header + body);
  const auto c = ReadPcd(ouster);
  ASSERT_TRUE(c.ok()) << c.error();
  ASSERT_EQ(c->points.size(), 4u);
  EXPECT_EQ(c->height, 2);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(c->points[i], Eigen::Vector3f(1.0f * i, 2, -3)) << i;
    EXPECT_EQ(c->intensity[i], 10.0f + i) << i;
  }
  EXPECT_EQ(c->ring, (std::vector<int>{0, 0, 1, 1})) << "the driver's laser numbers";
  const auto doubles = Temp("double.pcd", "VERSION 0.7\nFIELDS x y z rgb\nSIZE 8 8 8 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 1\nPOINTS 1\n"
                                          "DATA ascii\n1.5 2.5 3.5 4294967295\n");
  const auto d = ReadPcd(doubles);
  ASSERT_TRUE(d.ok()) << d.error();
  EXPECT_EQ(d->points[0], Eigen::Vector3f(1.5f, 2.5f, 3.5f));
  EXPECT_TRUE(d->intensity.empty());
  EXPECT_TRUE(d->ring.empty());
  const auto half_ring = Temp("ring.pcd", "VERSION 0.7\nFIELDS x y z ring\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH 2\nPOINTS 2\n"
                                          "DATA ascii\n1 2 3 4\n1 2 3 1.5\n");
  const auto r = ReadPcd(half_ring);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("point 1: ring 1.5"), std::string::npos) << r.error();
  EXPECT_NE(r.error().find("is not a laser number"), std::string::npos) << r.error();
  std::filesystem::remove(half_ring);
  std::filesystem::remove(ouster);
  std::filesystem::remove(doubles);
}

TEST(Pcd, LzfBackReferencesDecode) {
  // x field of 4 points = 1, 1, 1, 1 (16 bytes): literal of the first 4 bytes, then a back
  // reference of 12 bytes at distance 4 ("LLL" = 7 with extension 3, 12 = 7 + 3 + 2).
  const std::string one = Floats({1});
  std::string lzf;
  lzf += static_cast<char>(3);
  lzf += one;
  lzf += static_cast<char>((7 << 5) | 0);  // length 7+ext, offset high bits 0
  lzf += static_cast<char>(3);             // extension: 7 + 3 + 2 = 12 bytes
  lzf += static_cast<char>(3);             // offset low: distance 3 + 1 = 4
  std::string y_z;  // y and z fields as literals: 32 bytes in one run
  y_z += static_cast<char>(31);
  y_z += Floats({2, 2, 2, 2, 3, 3, 3, 3});
  const std::string body = lzf + y_z;
  std::uint32_t sizes[2] = {static_cast<std::uint32_t>(body.size()), 48};
  const std::string header = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 4\nHEIGHT 1\nPOINTS 4\nDATA binary_compressed\n";
  const auto path = Temp("lzf.pcd", header + std::string(reinterpret_cast<const char*>(sizes), 8) + body);
  const auto c = ReadPcd(path);
  ASSERT_TRUE(c.ok()) << c.error();
  ASSERT_EQ(c->points.size(), 4u);
  for (const auto& p : c->points) EXPECT_EQ(p, Eigen::Vector3f(1, 2, 3));
  std::filesystem::remove(path);
}

TEST(Pcd, BadFilesNameTheProblem) {
  struct Case {
    std::string text, error;
  } cases[] = {
      {kPcdHeader + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary\n" + Floats({1, 2, 3}), "truncated: the header promises 2 points of 16 bytes"},
      {kPcdHeader + "WIDTH 2\nHEIGHT 2\nPOINTS 2\nDATA ascii\n", "POINTS 2 != WIDTH x HEIGHT"},
      {"FIELDS a b\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2\n", "FIELDS need x, y and z"},
      {"FIELDS x y z\nSIZE 4 4\n", "SIZE lists 2 values for 3 fields"},
      {"FIELDS x y z\nSIZE 4 4 4\nTYPE F F Q\n", "TYPE 'Q' (expected F, U or I)"},
      {kPcdHeader + "WIDTH 1\nPOINTS 1\nDATA ascii\n1 2 x 4\n", "bad point line 0"},
      {kPcdHeader + "WIDTH 99999999999\nPOINTS 99999999999\nDATA binary\n", "too many points"},
      {kPcdHeader + "WIDTH 1\nPOINTS 1\nDATA lzma\n", "DATA 'lzma' (expected ascii, binary or binary_compressed)"},
      {"hello\n", "bad header line 'hello'"},
      // Found by tests/fuzz: promises larger than the file are refused before anything is allocated.
      {kPcdHeader + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary_compressed\n" + std::string("\x21\x00\x00\x80\x20\x00\x00\x00", 8) +
           std::string(33, '\0'),
       "truncated compressed data: 2147483681 bytes promised, 33 in the file"},
      {kPcdHeader + "WIDTH 50000000\nPOINTS 50000000\nDATA binary_compressed\n" + std::string(64, '\0'),
       "compressed data of 64 bytes cannot hold 50000000 points of 16 bytes"},
      {"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 0\n", "COUNT 0 (expected 1 to 4096)"},
      {kPcdHeader + "WIDTH 4294967296\nHEIGHT 4294967296\nDATA ascii\n", "too many points"},
  };
  for (const auto& c : cases) {
    const auto path = Temp("bad.pcd", c.text);
    const auto r = ReadPcd(path);
    ASSERT_FALSE(r.ok()) << c.error;
    EXPECT_EQ(r.error(), path + ": " + c.error);
    std::filesystem::remove(path);
  }
  EXPECT_EQ(ReadCloud("/nonexistent.pcd").error(), "/nonexistent.pcd: cannot open the PCD file");
  EXPECT_EQ(ReadCloud("scan.xyz").error(), "scan.xyz: unknown point cloud format '.xyz' (use .pcd, .ply or KITTI .bin)");
}

TEST(Ply, WriteThenReadAndAsciiWithFaces) {
  const std::vector<Eigen::Vector3f> pts = {{1, 2, 3}, {-4, 5.5f, 6}};
  const auto path = Temp("w.ply", "");
  ASSERT_TRUE(WritePly(path, pts).ok());
  const auto back = ReadCloud(path);
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(back->points, pts);
  const auto ascii = Temp("a.ply",
                          "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                          "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n");
  const auto quad = ReadPly(ascii);
  ASSERT_TRUE(quad.ok()) << quad.error();
  EXPECT_EQ(quad->triangles.size(), 2u);
  const auto bad = Temp("b.ply", "ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty float x\nend_header\n");
  EXPECT_EQ(ReadPly(bad).error(), bad + ": PLY format 'binary_big_endian' not supported");
  const auto noxyz = Temp("c.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n");
  EXPECT_EQ(ReadPly(noxyz).error(), noxyz + ": vertices need x, y and z properties");
  const auto face_oob = Temp("d.ply",
                             "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                             "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n3 0 1 7\n");
  EXPECT_EQ(ReadPly(face_oob).error(), face_oob + ": face index 7 out of range");
  // Found by tests/fuzz: a binary face count or index that is negative or beyond the vertices.
  const std::string binary_header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list char int vertex_indices\nend_header\n" + std::string(36, '\0');
  const auto negative = Temp("e.ply", binary_header + "\xff");
  EXPECT_EQ(ReadPly(negative).error(), negative + ": face with -1 vertices");
  const int beyond[3] = {0, 1, 1 << 30};
  const auto far = Temp("f.ply", binary_header + "\x03" + std::string(reinterpret_cast<const char*>(beyond), sizeof beyond));
  EXPECT_EQ(ReadPly(far).error(), far + ": face index 1.07374e+09 out of range");
  const auto short_body = Temp("g.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 40000000\nproperty float x\nproperty float y\n"
                                        "property float z\nend_header\n" + std::string(12, '\0'));
  EXPECT_EQ(ReadPly(short_body).error(), short_body + ": truncated: the header promises 40000000 vertices");
  for (const auto& p : {path, ascii, bad, noxyz, face_oob, negative, far, short_body}) std::filesystem::remove(p);
}

TEST(Ply, RealScanPairHasItsPointsAndIntensity) {
  CAIRN_REQUIRE_DATA(path, "scan_pairs/source.ply");
  const auto c = ReadCloud(path);
  ASSERT_TRUE(c.ok()) << c.error();
  EXPECT_EQ(c->points.size(), 69792u);
  EXPECT_EQ(c->intensity.size(), 69792u);
}

TEST(KittiBin, ReadsFloatQuadruplesAndRejectsRaggedFiles) {
  const auto path = Temp("k.bin", Floats({1, 2, 3, 0.5f, 4, 5, 6, 0.25f}));
  const auto c = ReadCloud(path);
  ASSERT_TRUE(c.ok()) << c.error();
  ASSERT_EQ(c->points.size(), 2u);
  EXPECT_EQ(c->points[1], Eigen::Vector3f(4, 5, 6));
  EXPECT_EQ(c->intensity[1], 0.25f);
  const auto ragged = Temp("r.bin", Floats({1, 2, 3}));
  EXPECT_EQ(ReadKittiBin(ragged).error(), ragged + ": 12 bytes is not a whole number of KITTI points (16 bytes each)");
  std::filesystem::remove(path);
  std::filesystem::remove(ragged);
}

}  // namespace
}  // namespace cairn::cloud_io
