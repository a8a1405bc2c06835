// Service discovery. Each service instance announces {instance, service, robot, methods, version}
// on "cairn/services" every period from its own thread; a Directory lists the instances whose
// announcements are fresh and forgets those that stopped (disposed, or silent for 3 periods).
#pragma once

#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "cairn/mesh/endpoint.hpp"
#include "cairn/mesh/rpc.hpp"
#include "cairn/mesh.reflect.hpp"

namespace cairn::mesh {

inline constexpr const char* kServicesTopic = "cairn/services";

class Announcer {
 public:
  Announcer(Participant& participant, const ServiceIdentity& identity, std::vector<MethodSpec> methods,
            std::chrono::milliseconds period = std::chrono::milliseconds(1000));
  /// Disposes the announcement, so listeners drop this instance at once.
  ~Announcer();
  Announcer(const Announcer&) = delete;
  Announcer& operator=(const Announcer&) = delete;

  std::uint64_t heartbeats() const;

 private:
  void Loop();

  Writer<cairn_mesh_ServiceAnnouncement> writer_;
  wire::Owned<cairn_mesh_ServiceAnnouncement> announcement_;
  std::chrono::milliseconds period_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;
};

struct ServiceRecord {
  std::string instance;
  std::string service;
  std::string robot;
  std::string version;
  bool stateless = false;
  int pid = 0;
  std::string host;
  std::vector<MethodSpec> methods;  ///< request/reply types resolved in this process's registry
  std::vector<std::string> unknown_types;  ///< type names this process does not know
  std::uint64_t heartbeat = 0;
  double period_s = 1.0;
  std::chrono::steady_clock::time_point last_seen;
};

class Directory {
 public:
  explicit Directory(Participant& participant);

  /// Takes what arrived and returns the live instances, sorted by instance name.
  std::vector<ServiceRecord> Live();
  /// Waits up to `timeout` for `instance` to be live.
  bool WaitFor(const std::string& instance, std::chrono::milliseconds timeout);

 private:
  void Drain();

  Reader<cairn_mesh_ServiceAnnouncement> reader_;
  std::map<std::string, ServiceRecord> records_;
};

}  // namespace cairn::mesh
