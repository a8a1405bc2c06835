// Inter-robot channels and a robot's link to its team.
//
// Direct mode (real robots): channel C is the DDS topic "cairn/team/C", which every robot writes
// and reads. Relay mode (simulation): every message goes as a radio Packet on
// "cairn/radio/tx/<robot>" and arrives on "cairn/radio/rx/<robot>", so the radio can impose range,
// loss, bandwidth and delay; in lockstep each side closes a tick with an END_OF_TICK packet.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "cairn/mesh/endpoint.hpp"
#include "cairn/radio.reflect.hpp"
#include "cairn/team.reflect.hpp"

namespace cairn::mesh {

struct TeamChannel {
  const char* name;
  const wire::StructInfo* type;
  /// Accounting category of the paper's traffic tables: odometry, descriptors, keyframes,
  /// topo_map, other.
  const char* category;
};

/// Every inter-robot channel.
std::span<const TeamChannel> TeamChannels();
const TeamChannel* FindTeamChannel(std::string_view name);
/// The channel that carries type T (each channel has its own type).
const TeamChannel& ChannelOf(const wire::StructInfo& type);

std::string TeamTopic(std::string_view channel);
std::string RadioTxTopic(std::string_view robot);
std::string RadioRxTopic(std::string_view robot);

enum class TeamMode { kDirect, kRelay };

class TeamLink {
 public:
  TeamLink(Participant& participant, std::string robot, TeamMode mode);
  ~TeamLink();

  /// Fills the envelope (source, seq, stamp; destination stays as set) and sends.
  template <wire::Reflected T>
  Result<void> Send(T& message) {
    return SendRaw(ChannelOf(wire::Reflect<T>::Info()), &message);
  }
  Result<void> SendRaw(const TeamChannel& channel, void* message);

  /// Sim time for envelopes [ns].
  void SetTime(std::int64_t now_ns) { now_ns_ = now_ns; }

  /// Receives what arrived for this robot, in order. Messages that fail to decode or carry a
  /// bad envelope are dropped and counted in rejected().
  using Handler = std::function<void(const TeamChannel& channel, const void* message)>;
  std::size_t Receive(const Handler& handler);

  /// Relay + lockstep: marks the end of what this robot sent for `tick`.
  Result<void> EndTick(std::uint64_t tick);
  /// Relay + lockstep: the last tick whose deliveries are complete (radio's END_OF_TICK).
  std::uint64_t delivered_tick() const { return delivered_tick_; }

  /// Relay mode: true once our transmit topic reaches the radio (a writer that does not know its
  /// reader yet loses what it writes). Direct mode: always true.
  bool Connected() const;
  bool WaitConnected(std::chrono::milliseconds timeout) const;

  /// Readers to watch in an executor.
  std::vector<RawReader*> readers();

  TeamMode mode() const { return mode_; }
  const std::string& robot() const { return robot_; }
  std::uint64_t rejected() const { return rejected_; }
  const std::string& last_rejection() const { return last_rejection_; }

 private:
  bool Accept(const TeamChannel& channel, const void* message);

  Participant& participant_;
  std::string robot_;
  TeamMode mode_;
  std::int64_t now_ns_ = 0;
  std::map<std::string, std::uint64_t> next_seq_;  // per channel
  std::uint64_t marker_seq_ = 0;
  std::uint64_t delivered_tick_ = 0;
  std::uint64_t rejected_ = 0;
  std::string last_rejection_;
  // direct mode
  std::map<std::string, std::unique_ptr<RawWriter>> writers_;
  std::map<std::string, std::unique_ptr<RawReader>> readers_;
  // relay mode
  std::unique_ptr<Writer<cairn_radio_Packet>> tx_;
  std::unique_ptr<Reader<cairn_radio_Packet>> rx_;
};

}  // namespace cairn::mesh
