// The radio service: carries every inter-robot packet through RadioModel (range, loss, bandwidth,
// delay in sim time) and counts bytes per robot, channel and direction. A thin adapter: packets
// and ticks in, one model call, packets out.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "cairn/mesh/clock.hpp"
#include "cairn/mesh/service_host.hpp"
#include "cairn/mesh/team.hpp"
#include "cairn/radio.reflect.hpp"
#include "nav_msgs/msg/Odometry.reflect.hpp"
#include "radio/radio_model.hpp"

namespace cairn::radio {

struct RadioOptions {
  std::vector<std::string> robots;
  LinkConfig link;
  std::uint64_t seed = 1;
  bool lockstep = true;                       ///< join the clock as a lockstep member (stage 1)
  std::chrono::milliseconds marker_timeout{3000};  ///< wall time to wait for a robot's END_OF_TICK
};

class RadioNode {
 public:
  RadioNode(mesh::ServiceHost& host, RadioOptions options);

 private:
  struct ChannelCount {
    std::uint64_t tx_messages = 0, tx_bytes = 0, rx_messages = 0, rx_bytes = 0;
  };
  struct Inbox {
    std::unique_ptr<mesh::Reader<cairn_radio_Packet>> reader;
    std::vector<std::shared_ptr<wire::Owned<cairn_radio_Packet>>> pending;
    std::uint64_t marker_tick = 0;  ///< last END_OF_TICK seen
    bool active = false;            ///< has sent a marker: expected to close every tick
  };

  struct Outbox {
    std::unique_ptr<mesh::Writer<cairn_radio_Packet>> writer;
    /// Until the writer knows the robot's reader, what it writes would be lost: hold it.
    bool linked = false;
    std::vector<std::pair<std::shared_ptr<wire::Owned<cairn_radio_Packet>>, std::string>> held;  // packet, channel
    std::uint64_t marker_tick = 0;  ///< last END_OF_TICK owed to the robot
  };
  void OnTick(const cairn_clock_Tick& tick);
  void Flush(const std::string& robot, Outbox& out);
  void DrainInboxes();
  void WaitForMarkers(std::uint64_t tick);
  void OfferPending(std::int64_t now_ns);
  void Deliver(std::int64_t now_ns, std::uint64_t tick);
  mesh::Status Stats(cairn_radio_StatsReply& reply);
  mesh::Status Configure(const cairn_radio_ConfigureRequest& request);

  mesh::ServiceHost& host_;
  RadioOptions options_;
  RadioModel model_;
  mesh::ClockFollower clock_;
  std::map<std::string, Inbox> inboxes_;
  std::map<std::string, Outbox> outboxes_;
  std::vector<std::unique_ptr<mesh::Reader<nav_msgs_msg_dds__Odometry_>>> ground_truth_;
  struct Payload {
    std::shared_ptr<wire::Owned<cairn_radio_Packet>> packet;
    int copies_in_flight;
  };
  std::map<std::uint64_t, Payload> payloads_;
  std::map<std::pair<std::string, std::string>, ChannelCount> channels_;  // (robot, channel)
  std::uint64_t next_id_ = 1;
  std::int64_t now_ns_ = 0;
};

LinkConfig FromMessage(const cairn_radio_LinkConfig& m);
void ToMessage(const LinkConfig& c, cairn_radio_LinkConfig& m);

}  // namespace cairn::radio
