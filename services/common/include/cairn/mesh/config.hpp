// How a process joins the mesh: domain, network and discovery settings, rendered as the Cyclone
// DDS XML configuration of its domain.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cairn/result.hpp"

namespace cairn::mesh {

struct MeshConfig {
  /// `loopback`: everything on `lo`, unicast discovery to 127.0.0.1, no multicast (local runs,
  /// tests, simulation). `system`: Cyclone's own defaults or $CYCLONEDDS_URI (real robots).
  enum class Profile { kLoopback, kSystem };

  Profile profile = Profile::kLoopback;
  std::uint32_t domain_id = 0;
  /// Isolates concurrent runs: participants with different tags never discover each other.
  std::string run_tag = "default";
  std::string interface = "lo";
  std::vector<std::string> peers = {"127.0.0.1"};
  /// Cyclone's default of 9 allows ~10 processes per host; a 6-robot mission has ~30.
  std::uint32_t max_participant_index = 119;
  double lease_s = 10.0;  ///< participant lease: how long a killed process lingers [s]
  /// Largest UDP payload; loopback carries 64 kB datagrams, which multiplies cloud throughput.
  std::uint32_t max_message_bytes = 65000;
  std::uint32_t socket_buffer_bytes = 8u << 20;  ///< receive buffer requested [bytes]

  /// Reads CAIRN_RUN_TAG, CAIRN_DOMAIN_ID, CAIRN_LEASE_S and CAIRN_DDS_PROFILE (loopback|system)
  /// over the defaults; a malformed value is an error naming the variable.
  static Result<MeshConfig> FromEnvironment();
};

/// The XML given to dds_create_domain; empty for the `system` profile.
std::string CycloneXml(const MeshConfig& config);

}  // namespace cairn::mesh
