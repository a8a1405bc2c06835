// The mission clock on the mesh (proto/cairn/clock.idl).
//
// Lockstep: tick k is published stage by stage; stage s's members process it and acknowledge,
// and only when every lockstep member of stage s did is tick k published to stage s+1; tick k+1
// starts when all stages are done. Nothing depends on wall time, so runs repeat exactly.
// Real time: ticks go out every period / speed of wall time to all stages at once.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "cairn/clock.reflect.hpp"
#include "cairn/mesh/endpoint.hpp"
#include "rosgraph_msgs/msg/Clock.reflect.hpp"

namespace cairn::mesh {

inline constexpr const char* kTickTopic = "cairn/clock/tick";
inline constexpr const char* kAckTopic = "cairn/clock/ack";
inline constexpr const char* kMemberTopic = "cairn/clock/members";
/// Tick.stage of real-time ticks: every stage processes them.
inline constexpr std::uint32_t kAllStages = 0xffffffffu;

/// Conventional stages: the simulator steps the world first, the radio delivers, robots think.
namespace stage {
inline constexpr std::uint32_t kSimulator = 0;
inline constexpr std::uint32_t kRadio = 1;
inline constexpr std::uint32_t kRobots = 2;
}  // namespace stage

struct ClockConfig {
  std::int64_t period_ns = 100'000'000;  ///< sim time per tick [ns]
  bool lockstep = true;
  double speed = 1.0;                    ///< real-time mode: sim seconds per wall second
};

class ClockSource {
 public:
  ClockSource(Participant& participant, ClockConfig config);

  struct Step {
    bool complete = false;                 ///< every lockstep member acknowledged
    std::uint64_t tick = 0;
    std::int64_t time_ns = 0;
    std::vector<std::string> waiting_for;  ///< members that had not acknowledged (stall)
  };

  /// Waits up to `timeout` until every name in `members` has joined the clock.
  bool WaitForMembers(const std::vector<std::string>& members, std::chrono::milliseconds timeout);

  /// Publishes the next tick and, in lockstep, drives it through all stages. An incomplete step
  /// (timeout) can be resumed by calling Step again, which keeps waiting for the same tick.
  Step Advance(std::chrono::milliseconds timeout);

  std::uint64_t tick() const { return tick_; }
  std::int64_t time_ns() const { return static_cast<std::int64_t>(tick_) * config_.period_ns; }
  const ClockConfig& config() const { return config_; }
  /// Current members: name -> (stage, lockstep).
  std::map<std::string, std::pair<std::uint32_t, bool>> Members();

 private:
  void Publish(std::uint32_t stage);
  void Drain();
  std::vector<std::string> Missing(std::uint32_t stage) const;

  Participant& participant_;
  ClockConfig config_;
  Writer<cairn_clock_Tick> ticks_;
  Writer<rosgraph_msgs_msg_dds__Clock_> ros_clock_;
  Reader<cairn_clock_TickAck> acks_;
  Reader<cairn_clock_Member> members_reader_;
  dds_entity_t waitset_;
  std::map<std::string, std::pair<std::uint32_t, bool>> members_;
  std::map<std::string, std::pair<std::uint64_t, std::uint32_t>> acked_;  // name -> (tick, stage)
  std::uint64_t tick_ = 0;
  std::optional<std::uint32_t> stage_;     // stage in progress of tick_, if any
  std::set<std::string> expected_;         // lockstep members of stage_ when it was published
  std::chrono::steady_clock::time_point published_at_;
  std::chrono::milliseconds republish_after_{200};
  std::chrono::steady_clock::time_point next_realtime_;
};

/// A participant's side of the clock: registers as a member, receives its ticks, acknowledges.
class ClockFollower {
 public:
  ClockFollower(Participant& participant, std::string name, std::uint32_t stage, bool lockstep = true);
  ~ClockFollower();  ///< leaves the clock (disposes its membership)

  /// The next tick for this follower's stage, if one arrived. A follower that is not a lockstep
  /// member gets each tick once, at whichever stage it is first published. A repeated tick (the
  /// clock re-sends when an acknowledgement is slow: discovery may have lost the first copy of a
  /// tick or of its ack) is not returned again; its acknowledgement is re-sent instead.
  std::optional<cairn_clock_Tick> Next();
  /// Acknowledges `tick` (lockstep members must, or the clock waits).
  void Ack(std::uint64_t tick, std::int64_t compute_ns = 0);

  RawReader& reader() { return ticks_; }
  std::int64_t now_ns() const { return now_ns_; }
  const std::string& name() const { return name_; }

 private:
  std::string name_;
  std::uint32_t stage_;
  bool lockstep_;
  std::uint64_t last_tick_ = 0;
  std::uint64_t last_acked_ = 0;
  std::int64_t last_compute_ns_ = 0;
  Reader<cairn_clock_Tick> ticks_;
  Writer<cairn_clock_TickAck> acks_;
  Writer<cairn_clock_Member> member_;
  wire::Owned<cairn_clock_Member> membership_;
  std::int64_t now_ns_ = 0;
};

}  // namespace cairn::mesh
