// The mesh's named QoS profiles. Readers and writers always get explicit QoS (Cyclone's default
// reader is best-effort keep-last 1, which silently loses data).
#pragma once

#include <cstdint>

#include "dds/dds.h"

namespace cairn::mesh {

enum class QosProfile {
  /// Scans, odometry: reliable keep-last 4, volatile. Reliable writers also match ROS 2
  /// best-effort (sensor_data) subscribers.
  kSensorStream,
  /// Who is alive, robot state, clock membership: reliable, transient-local, keep-last 1 per
  /// instance, so a late joiner gets the current state at once.
  kReliableState,
  /// Keyframe clouds and other large samples: reliable keep-all with at most 16 samples queued
  /// (the writer blocks beyond that: flow control), volatile.
  kBulk,
  /// Everything that must arrive once and in order (RPC, ticks, loop closures, radio packets):
  /// reliable keep-all, volatile.
  kEvent,
};

const char* ToString(QosProfile profile);

/// Owns a dds_qos_t.
class Qos {
 public:
  /// `xcdr_version`: the data representation of the type (wire::XcdrVersion).
  Qos(QosProfile profile, bool writer, std::uint32_t xcdr_version);
  /// A reader that matches a writer with the given reliability and durability and keeps the
  /// last `depth` samples (tools such as `cairn topics echo`).
  static Qos ReaderFor(bool reliable, bool transient_local, std::int32_t depth, std::uint32_t xcdr_version);
  Qos(Qos&& other) noexcept : qos_(other.qos_) { other.qos_ = nullptr; }
  ~Qos() {
    if (qos_) dds_delete_qos(qos_);
  }
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;

  const dds_qos_t* get() const { return qos_; }
  dds_qos_t* get() { return qos_; }

 private:
  Qos() : qos_(dds_create_qos()) {}
  dds_qos_t* qos_;
};

}  // namespace cairn::mesh
