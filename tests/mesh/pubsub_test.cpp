#include <gtest/gtest.h>

#include <chrono>
#include <map>
#include <thread>

#include "cairn/mesh/endpoint.hpp"
#include "cairn/mesh.reflect.hpp"
#include "cairn/mesh/names.hpp"
#include "cairn/team.reflect.hpp"
#include "cairn/wire/cdr.hpp"
#include "dds/ddsi/ddsi_serdata.h"
#include "nav_msgs/msg/Odometry.reflect.hpp"
#include "sensor_msgs/msg/PointCloud2.reflect.hpp"
#include "support/mesh_env.hpp"

namespace cairn::mesh {
namespace {

using namespace std::chrono_literals;
using testing::TestDomain;
using testing::UniqueName;

// Takes everything that arrives within `timeout` (stops early at `want`).
template <class T, class Fn>
int Collect(Reader<T>& reader, int want, std::chrono::milliseconds timeout, Fn fn) {
  int got = 0;
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (got < want && std::chrono::steady_clock::now() < end) {
    got += static_cast<int>(reader.Take([&](const T& s, const dds_sample_info_t&) { fn(s); }));
    std::this_thread::sleep_for(2ms);
  }
  return got;
}

TEST(PubSub, TypedRoundTripOnRosTopic) {
  Participant a(TestDomain(), "a");
  Participant b(TestDomain(), "b");
  const std::string topic = RosTopic(UniqueName("r"), "odom");
  Writer<nav_msgs_msg_dds__Odometry_> writer(a, topic, QosProfile::kSensorStream);
  Reader<nav_msgs_msg_dds__Odometry_> reader(b, topic, QosProfile::kSensorStream);
  ASSERT_TRUE(writer.WaitForReaders(1, 5s));

  wire::Owned<nav_msgs_msg_dds__Odometry_> odom;
  wire::SetString(odom->header.frame_id, "odom");
  wire::SetString(odom->child_frame_id, "base_link");
  odom->pose.pose.position.x = 1.25;
  odom->pose.covariance[35] = 0.5;
  ASSERT_TRUE(writer.Write(*odom).ok());

  double x = 0, cov = 0;
  std::string child;
  ASSERT_EQ(Collect(reader, 1, 5s, [&](const nav_msgs_msg_dds__Odometry_& o) {
              x = o.pose.pose.position.x;
              cov = o.pose.covariance[35];
              child = wire::View(o.child_frame_id);
            }),
            1);
  EXPECT_EQ(x, 1.25);
  EXPECT_EQ(cov, 0.5);
  EXPECT_EQ(child, "base_link");
}

TEST(PubSub, ReliableStateReachesLateJoinersVolatileDoesNot) {
  Participant a(TestDomain(), "a");
  Participant b(TestDomain(), "b");
  const std::string state_topic = UniqueName("cairn/test/state");
  const std::string event_topic = UniqueName("cairn/test/event");
  Writer<cairn_team_RobotState> state(a, state_topic, QosProfile::kReliableState);
  Writer<cairn_team_RobotState> event(a, event_topic, QosProfile::kEvent);
  wire::Owned<cairn_team_RobotState> s;
  for (int i = 1; i <= 3; ++i) {
    s->keyframe = static_cast<std::uint32_t>(i);
    ASSERT_TRUE(state.Write(*s).ok());
    ASSERT_TRUE(event.Write(*s).ok());
  }
  // Readers created after the writes.
  Reader<cairn_team_RobotState> late_state(b, state_topic, QosProfile::kReliableState);
  Reader<cairn_team_RobotState> late_event(b, event_topic, QosProfile::kEvent);
  ASSERT_TRUE(late_state.WaitForWriters(1, 5s));
  ASSERT_TRUE(late_event.WaitForWriters(1, 5s));
  std::vector<std::uint32_t> seen;
  Collect(late_state, 3, 500ms, [&](const cairn_team_RobotState& r) { seen.push_back(r.keyframe); });
  // Keep-last 1 of the one (key-less) instance: only the latest state.
  EXPECT_EQ(seen, std::vector<std::uint32_t>{3});
  EXPECT_EQ(Collect(late_event, 1, 300ms, [](const cairn_team_RobotState&) {}), 0);
}

TEST(PubSub, EventsArriveAllAndInOrder) {
  Participant a(TestDomain(), "a");
  Participant b(TestDomain(), "b");
  const std::string topic = UniqueName("cairn/test/loops");
  Writer<cairn_team_LoopClosure> writer(a, topic, QosProfile::kEvent);
  Reader<cairn_team_LoopClosure> reader(b, topic, QosProfile::kEvent);
  ASSERT_TRUE(writer.WaitForReaders(1, 5s));
  wire::Owned<cairn_team_LoopClosure> loop;
  for (std::uint32_t i = 0; i < 500; ++i) {
    loop->keyframe_a = i;
    ASSERT_TRUE(writer.Write(*loop).ok());
  }
  std::vector<std::uint32_t> got;
  Collect(reader, 500, 10s, [&](const cairn_team_LoopClosure& l) { got.push_back(l.keyframe_a); });
  ASSERT_EQ(got.size(), 500u);
  for (std::uint32_t i = 0; i < 500; ++i) ASSERT_EQ(got[i], i);
}

// The traffic counters count exactly the serialized bytes Cyclone puts in its samples.
TEST(PubSub, TrafficCountsTheSerializedBytes) {
  Participant a(TestDomain(), "a");
  Participant b(TestDomain(), "b");
  const std::string topic = UniqueName("rt/r1/points");
  Writer<sensor_msgs_msg_dds__PointCloud2_> writer(a, topic, QosProfile::kBulk);
  Reader<sensor_msgs_msg_dds__PointCloud2_> reader(b, topic, QosProfile::kBulk);
  ASSERT_TRUE(writer.WaitForReaders(1, 5s));
  wire::Owned<sensor_msgs_msg_dds__PointCloud2_> cloud;
  wire::SetString(cloud->header.frame_id, "velodyne");
  wire::Resize(cloud->data, 12345);
  ASSERT_TRUE(writer.Write(*cloud).ok());

  // Read the raw sample as it came off the wire.
  std::uint32_t wire_size = 0;
  const auto end = std::chrono::steady_clock::now() + 5s;
  while (wire_size == 0 && std::chrono::steady_clock::now() < end) {
    ddsi_serdata* sd = nullptr;
    dds_sample_info_t info;
    if (dds_takecdr(reader.handle(), &sd, 1, &info, DDS_ANY_STATE) == 1) {
      wire_size = ddsi_serdata_size(sd);
      ddsi_serdata_unref(sd);
    } else {
      std::this_thread::sleep_for(2ms);
    }
  }
  const auto traffic = a.traffic().ByTopic();
  ASSERT_EQ(traffic.size(), 1u);
  EXPECT_EQ(traffic[0].topic, topic);
  EXPECT_EQ(traffic[0].type_name, "sensor_msgs::msg::dds_::PointCloud2_");
  EXPECT_EQ(traffic[0].messages, 1u);
  EXPECT_EQ(traffic[0].bytes, wire_size);
  EXPECT_EQ(traffic[0].bytes, *wire::SerializedSize(wire::Reflect<sensor_msgs_msg_dds__PointCloud2_>::Info(), cloud.get()));
}

TEST(PubSub, KeyedStateKeepsOneSamplePerInstance) {
  Participant a(TestDomain(), "a");
  Participant b(TestDomain(), "b");
  const std::string topic = UniqueName("cairn/test/services");
  Writer<cairn_mesh_ServiceAnnouncement> writer(a, topic, QosProfile::kReliableState);
  wire::Owned<cairn_mesh_ServiceAnnouncement> ann;
  for (const char* name : {"r1/allocator", "r2/allocator", "r1/allocator"}) {
    wire::SetString(ann->instance, name);
    ++ann->heartbeat;
    ASSERT_TRUE(writer.Write(*ann).ok());
  }
  Reader<cairn_mesh_ServiceAnnouncement> reader(b, topic, QosProfile::kReliableState);
  std::map<std::string, std::uint64_t> latest;
  Collect(reader, 2, 3s, [&](const cairn_mesh_ServiceAnnouncement& x) { latest[std::string(wire::View(x.instance))] = x.heartbeat; });
  EXPECT_EQ(latest.size(), 2u);
  EXPECT_EQ(latest["r1/allocator"], 3u);
  EXPECT_EQ(latest["r2/allocator"], 2u);
}

}  // namespace
}  // namespace cairn::mesh

#include "cairn/mesh/graph.hpp"

namespace cairn::mesh {
namespace {

// Regression: discovery data was read (not taken) in batches of 64, so 64 or more endpoints made
// the listing loop forever.
TEST(Graph, ListsManyTopics) {
  Participant a(TestDomain(), "many");
  std::vector<std::unique_ptr<Writer<cairn_team_RobotState>>> writers;
  for (int i = 0; i < 150; ++i) {
    writers.push_back(std::make_unique<Writer<cairn_team_RobotState>>(a, UniqueName("cairn/many") + "_" + std::to_string(i),
                                                                     QosProfile::kEvent));
  }
  Participant b(TestDomain(), "lister");
  std::size_t found = 0;
  for (int attempt = 0; attempt < 10 && found < 150; ++attempt) {
    found = 0;
    for (const auto& t : DiscoverTopics(b, 300ms)) found += t.name.rfind(UniqueName("cairn/many"), 0) == 0;
  }
  EXPECT_EQ(found, 150u);
}

}  // namespace
}  // namespace cairn::mesh
