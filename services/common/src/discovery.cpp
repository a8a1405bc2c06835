#include "cairn/mesh/discovery.hpp"

#include <unistd.h>

#include <climits>

namespace cairn::mesh {
namespace {

std::string HostName() {
  char buf[HOST_NAME_MAX + 1] = {0};
  if (gethostname(buf, sizeof(buf) - 1) != 0) return "unknown";
  return buf;
}

}  // namespace

Announcer::Announcer(Participant& participant, const ServiceIdentity& identity, std::vector<MethodSpec> methods,
                     std::chrono::milliseconds period)
    : writer_(participant, kServicesTopic, QosProfile::kReliableState), period_(period) {
  auto& a = *announcement_;
  wire::SetString(a.instance, identity.instance());
  wire::SetString(a.service, identity.service);
  wire::SetString(a.robot, identity.robot);
  wire::SetString(a.version, identity.version);
  a.stateless = identity.stateless;
  a.pid = static_cast<std::int32_t>(getpid());
  wire::SetString(a.host, HostName());
  a.period_s = std::chrono::duration<double>(period).count();
  auto out = wire::Resize(a.methods, static_cast<std::uint32_t>(methods.size()));
  for (std::size_t i = 0; i < methods.size(); ++i) {
    wire::SetString(out[i].name, methods[i].name);
    wire::SetString(out[i].request_type, methods[i].request->name);
    wire::SetString(out[i].reply_type, methods[i].reply->name);
  }
  thread_ = std::thread([this] { Loop(); });
}

Announcer::~Announcer() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
  (void)writer_.Dispose(*announcement_);
}

std::uint64_t Announcer::heartbeats() const {
  std::lock_guard lock(mutex_);
  return announcement_->heartbeat;
}

void Announcer::Loop() {
  std::unique_lock lock(mutex_);
  while (!stop_) {
    ++announcement_->heartbeat;
    (void)writer_.Write(*announcement_);  // a failed heartbeat is retried next period
    cv_.wait_for(lock, period_, [this] { return stop_; });
  }
}

Directory::Directory(Participant& participant) : reader_(participant, kServicesTopic, QosProfile::kReliableState) {}

void Directory::Drain() {
  const auto now = std::chrono::steady_clock::now();
  reader_.RawReader::Take([&](const void* sample, const dds_sample_info_t& info) {
    if (!sample) {
      if (info.instance_state != DDS_IST_ALIVE) {
        // Disposed or writer gone: find the record by instance handle via a key-only read.
        wire::Owned<cairn_mesh_ServiceAnnouncement> key;
        if (dds_instance_get_key(reader_.handle(), info.instance_handle, key.get()) == DDS_RETCODE_OK) {
          records_.erase(std::string(wire::View(key->instance)));
        }
      }
      return;
    }
    const auto& a = *static_cast<const cairn_mesh_ServiceAnnouncement*>(sample);
    ServiceRecord r;
    r.instance = wire::View(a.instance);
    r.service = wire::View(a.service);
    r.robot = wire::View(a.robot);
    r.version = wire::View(a.version);
    r.stateless = a.stateless;
    r.pid = a.pid;
    r.host = wire::View(a.host);
    r.heartbeat = a.heartbeat;
    r.period_s = a.period_s > 0 ? a.period_s : 1.0;
    r.last_seen = now;
    for (const auto& m : wire::Elements(a.methods)) {
      const wire::StructInfo* req = wire::FindType(wire::View(m.request_type));
      const wire::StructInfo* rep = wire::FindType(wire::View(m.reply_type));
      if (req && rep) {
        r.methods.push_back({std::string(wire::View(m.name)), req, rep});
      } else {
        r.unknown_types.push_back(std::string(wire::View(m.name)) + "(" + std::string(wire::View(m.request_type)) + ")");
      }
    }
    records_[r.instance] = std::move(r);
  });
}

std::vector<ServiceRecord> Directory::Live() {
  Drain();
  const auto now = std::chrono::steady_clock::now();
  std::vector<ServiceRecord> out;
  for (auto it = records_.begin(); it != records_.end();) {
    const auto silent = std::chrono::duration<double>(now - it->second.last_seen).count();
    if (silent > 3.0 * it->second.period_s) {
      it = records_.erase(it);  // stopped answering without saying goodbye
    } else {
      out.push_back(it->second);
      ++it;
    }
  }
  return out;
}

bool Directory::WaitFor(const std::string& instance, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    for (const auto& r : Live()) {
      if (r.instance == instance) return true;
    }
    if (std::chrono::steady_clock::now() >= end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace cairn::mesh
