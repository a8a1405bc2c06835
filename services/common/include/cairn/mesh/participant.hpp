// RAII ownership of the Cyclone DDS domain and participants of a process.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

#include "cairn/mesh/config.hpp"
#include "cairn/mesh/traffic.hpp"
#include "dds/dds.h"

namespace cairn::mesh {

/// A DDS call failed at a boundary (bad configuration, resources); the message names the call.
class MeshError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Returns `rc`, or throws MeshError("<what>: <Cyclone's reason>") when it is an error.
dds_return_t Check(dds_return_t rc, std::string_view what);

/// The process's domain with cairn's configuration. Create one per process (per domain id)
/// before any Participant and keep it alive until they are gone.
class Domain {
 public:
  explicit Domain(MeshConfig config);
  ~Domain();
  Domain(const Domain&) = delete;
  Domain& operator=(const Domain&) = delete;

  const MeshConfig& config() const { return config_; }

 private:
  MeshConfig config_;
  dds_entity_t handle_ = 0;
};

/// A DDS participant; every endpoint created through it counts its written bytes in traffic().
class Participant {
 public:
  Participant(Domain& domain, std::string name);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  dds_entity_t handle() const { return handle_; }
  const std::string& name() const { return name_; }
  const MeshConfig& config() const { return domain_->config(); }
  TrafficCounters& traffic() { return traffic_; }
  const TrafficCounters& traffic() const { return traffic_; }

 private:
  Domain* domain_;
  std::string name_;
  dds_entity_t handle_ = 0;
  TrafficCounters traffic_;
};

}  // namespace cairn::mesh
