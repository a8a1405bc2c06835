// The mapping service's wire conversions for keyframe clouds: what a robot sends for a loop
// candidate comes back as the same points, 1 cm steps, in the same order (GICP on the receiver
// then sees what the owner has), and a reply that does not hold its points is refused by name.
#include "convert.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>

#include "cairn/wire/sample.hpp"

namespace cairn::mapping_service {
namespace {

mapper::KeyframeCloud Cloud() {
  mapper::KeyframeCloud c{"r1", "r2", 7, 3, 0.3, {}};
  for (int i = 0; i < 2000; ++i) {
    const double a = 2 * std::numbers::pi * i / 2000;
    c.points.emplace_back(static_cast<float>(12 * std::cos(a)), static_cast<float>(9 * std::sin(a)), static_cast<float>(-0.8 + 0.3 * (i % 5)));
  }
  c.points.emplace_back(std::nanf(""), 0.f, 0.f);  // not sent
  c.points.emplace_back(400.f, 0.f, 0.f);          // beyond int16 steps: not sent
  return c;
}

TEST(CloudReply, PointsComeBackInOrderToTheCentimetre) {
  const mapper::KeyframeCloud c = Cloud();
  wire::Owned<cairn_team_CloudReply> out;
  ASSERT_TRUE(ToWire(c, *out).ok());
  ASSERT_TRUE(wire::SetString(out->header.source, "r1"));
  EXPECT_EQ(out->compression, cairn_team_DELTA_ZSTD);
  EXPECT_EQ(out->point_count, 2000u);
  EXPECT_LT(out->data._length, 2000u * 6 / 2) << "packed to under half of raw int16";
  const auto back = FromWire(*out);
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(back->owner, "r1");
  EXPECT_EQ(back->requester, "r2");
  EXPECT_EQ(back->keyframe, 7u);
  EXPECT_EQ(back->query_keyframe, 3u);
  ASSERT_EQ(back->points.size(), 2000u);
  for (std::size_t i = 0; i < 2000; ++i) {
    EXPECT_LE((back->points[i] - c.points[i]).cwiseAbs().maxCoeff(), 0.005f + 1e-5f) << "point " << i;
  }
}

TEST(CloudReply, UncompressedRepliesStillDecode) {
  wire::Owned<cairn_team_CloudReply> m;
  ASSERT_TRUE(wire::SetString(m->header.source, "r1"));
  m->point_count = 2;
  m->quantum_m = 0.01f;
  m->compression = cairn_team_NONE;
  const std::vector<std::int16_t> q = {100, -200, 3, 0, 1, -1};
  wire::Assign(m->data, std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(q.data()), q.size() * 2));
  const auto back = FromWire(*m);
  ASSERT_TRUE(back.ok()) << back.error();
  ASSERT_EQ(back->points.size(), 2u);
  EXPECT_NEAR(back->points[0].y(), -2.0f, 1e-6f);
}

TEST(CloudReply, RepliesThatDoNotHoldTheirPointsAreRefused) {
  wire::Owned<cairn_team_CloudReply> m;
  ASSERT_TRUE(ToWire(Cloud(), *m).ok());
  ASSERT_TRUE(wire::SetString(m->header.source, "r1"));
  m->point_count = 1999;
  EXPECT_EQ(FromWire(*m).error(), "cloud: cloud codec: compressed data does not hold 1999 points");
  m->point_count = 2000;
  m->data._length -= 3;
  EXPECT_EQ(FromWire(*m).error(), "cloud: cloud codec: zstd data is corrupt");
  m->data._length += 3;
  ASSERT_TRUE(FromWire(*m).ok());
  m->compression = static_cast<cairn_team_CloudCompression>(9);
  EXPECT_EQ(FromWire(*m).error(), "cloud: unknown compression 9");
  m->compression = cairn_team_DELTA_ZSTD;
  m->quantum_m = 0;
  EXPECT_EQ(FromWire(*m).error(), "cloud: quantum_m must be in (0, 1]");
}

TEST(TaskViewpoints, TasksGoalAndSpentPlacesComeBack) {
  topo::FusedGraph graph;
  std::vector<frontier::Viewpoint> tasks(2);
  tasks[0].position = {1, 2, 0};
  tasks[0].gain_m3 = 40;
  tasks[1].position = {-3, 5, 0.2};
  tasks[1].gain_m3 = 12;
  const std::vector<Eigen::Vector3d> spent = {{4, 4, 0}, {-7.5, 2.25, 0.1}};
  wire::Owned<cairn_team_TaskViewpoints> m;
  ToWire("r1", tasks, Eigen::Vector3d(9, 9, 0), graph, *m, spent);
  const auto back = FromWire(*m, "r1");
  ASSERT_TRUE(back.ok()) << back.error();
  ASSERT_EQ(back->tasks.size(), 2u);
  EXPECT_EQ(back->tasks[1].position, tasks[1].position);
  EXPECT_FLOAT_EQ(static_cast<float>(back->tasks[0].gain_m3), 40.f);
  ASSERT_TRUE(back->goal.has_value());
  EXPECT_EQ(*back->goal, Eigen::Vector3d(9, 9, 0));
  EXPECT_EQ(back->spent, spent);
  // A sender with nothing spent (or one that predates the field) sends an empty list.
  wire::Owned<cairn_team_TaskViewpoints> none;
  ToWire("r1", tasks, std::nullopt, graph, *none);
  ASSERT_TRUE(FromWire(*none, "r1").ok());
  EXPECT_TRUE(FromWire(*none, "r1")->spent.empty());
  EXPECT_FALSE(FromWire(*none, "r1")->goal.has_value());
}

TEST(TaskViewpoints, APlaceThatIsNotFiniteIsRefusedByName) {
  topo::FusedGraph graph;
  wire::Owned<cairn_team_TaskViewpoints> m;
  ToWire("r1", {}, std::nullopt, graph, *m, {{1, 1, 0}, {std::nan(""), 0, 0}});
  EXPECT_EQ(FromWire(*m, "r1").error(), "spent place 1 is not finite");
}

// A sweep as a driver writes it: x y z (float32) and ring (uint16), 4 beams at +15, +5, -5, -15
// deg, 16 columns. Organized (height 4) or flattened (height 1, the points in any order).
void Sweep(sensor_msgs_msg_dds__PointCloud2_& c, bool flat, bool with_ring) {
  const int rows = 4, cols = 16;
  c.height = flat ? 1 : rows;
  c.width = flat ? rows * cols : cols;
  const char* names[] = {"x", "y", "z", "ring"};
  auto f = wire::Resize(c.fields, with_ring ? 4 : 3);
  for (std::uint32_t i = 0; i < f.size(); ++i) {
    wire::SetString(f[i].name, names[i]);
    f[i].offset = 4 * i;
    f[i].datatype = i < 3 ? 7 : 4;
    f[i].count = 1;
  }
  c.point_step = 16;
  c.row_step = c.point_step * c.width;
  auto data = wire::Resize(c.data, c.row_step * c.height);
  for (int k = 0; k < rows * cols; ++k) {
    const int slot = flat ? (k * 7) % (rows * cols) : k;  // flattened: shuffled
    const int r = k / cols, col = k % cols;
    const double elevation = (15.0 - 10.0 * r) * std::numbers::pi / 180, azimuth = std::numbers::pi - 2 * std::numbers::pi * (col + 0.5) / cols;
    const double range = 5 + r + 0.1 * col;
    const float xyz[3] = {static_cast<float>(range * std::cos(elevation) * std::cos(azimuth)), static_cast<float>(range * std::cos(elevation) * std::sin(azimuth)),
                          static_cast<float>(range * std::sin(elevation))};
    std::memcpy(data.data() + 16 * slot, xyz, 12);
    const std::uint16_t ring = static_cast<std::uint16_t>(3 - r);  // Velodyne's way: ring 0 the lowest beam
    std::memcpy(data.data() + 16 * slot + 12, &ring, 2);
  }
}

// The same sweep organized, flattened with its rings, and flattened without them comes out as the
// same range image; flattened with no layout it is refused, naming --lidar.
TEST(PointCloud2, AnUnorganizedSweepIsBinnedByRingOrElevation) {
  wire::Owned<sensor_msgs_msg_dds__PointCloud2_> organized, by_ring, by_elevation;
  Sweep(*organized, false, true);
  Sweep(*by_ring, true, true);
  Sweep(*by_elevation, true, false);
  const place_recognition::BeamLayout layout{4, 16, 15, -15};
  const auto a = FromPointCloud2(*organized);
  ASSERT_TRUE(a.ok()) << a.error();
  for (const auto* c : {&*by_ring, &*by_elevation}) {
    const auto b = FromPointCloud2(*c, &layout);
    ASSERT_TRUE(b.ok()) << b.error();
    ASSERT_EQ(b->rows, 4);
    ASSERT_EQ(b->cols, 16);
    for (int r = 0; r < 4; ++r) {
      for (int col = 0; col < 16; ++col) EXPECT_NEAR(b->Range(r, col), a->Range(r, col), 1e-5) << r << " " << col;
    }
  }
  const auto refused = FromPointCloud2(*by_ring);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().find("needs the LiDAR's layout: --lidar"), std::string::npos) << refused.error();
  // Offsets and strides that would read past the data are refused, however they overflow 32 bits.
  {
    wire::Owned<sensor_msgs_msg_dds__PointCloud2_> far;
    Sweep(*far, true, true);
    wire::Elements(far->fields)[0].offset = 0x7ffffffe;  // x, 2 GB into a 16-byte point
    EXPECT_FALSE(FromPointCloud2(*far, &layout).ok());
    wire::Owned<sensor_msgs_msg_dds__PointCloud2_> wide;
    Sweep(*wide, true, true);
    wide->point_step = 65536;
    wide->width = 65536;
    wide->row_step = 0;  // 65536 x 65536 wraps to 0 in 32 bits
    EXPECT_FALSE(FromPointCloud2(*wide, &layout).ok());
  }
  const place_recognition::BeamLayout fewer{2, 16, 15, -15};
  const auto outside = FromPointCloud2(*by_ring, &fewer);
  ASSERT_FALSE(outside.ok());
  EXPECT_NE(outside.error().find("outside the LiDAR's 2 rows"), std::string::npos) << outside.error();
}

}  // namespace
}  // namespace cairn::mapping_service
