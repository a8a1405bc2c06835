#include "cairn/mesh/participant.hpp"

#include <string>

namespace cairn::mesh {

dds_return_t Check(dds_return_t rc, std::string_view what) {
  if (rc < 0) throw MeshError(std::string(what) + ": " + dds_strretcode(rc));
  return rc;
}

Domain::Domain(MeshConfig config) : config_(std::move(config)) {
  const std::string xml = CycloneXml(config_);
  if (!xml.empty()) {
    handle_ = dds_create_domain(config_.domain_id, xml.c_str());
    Check(handle_, "dds_create_domain(" + std::to_string(config_.domain_id) + ")");
  }
}

Domain::~Domain() {
  if (handle_ > 0) dds_delete(handle_);
}

Participant::Participant(Domain& domain, std::string name) : domain_(&domain), name_(std::move(name)) {
  dds_qos_t* qos = dds_create_qos();
  dds_qset_entity_name(qos, name_.c_str());
  handle_ = dds_create_participant(domain.config().domain_id, qos, nullptr);
  dds_delete_qos(qos);
  Check(handle_, "dds_create_participant(" + name_ + ")");
}

Participant::~Participant() {
  if (handle_ > 0) dds_delete(handle_);
}

TrafficCounters::Counter& TrafficCounters::For(const std::string& topic, const std::string& type_name) {
  std::lock_guard lock(mutex_);
  auto [it, inserted] = counters_.try_emplace(topic);
  if (inserted) it->second.first = type_name;
  return it->second.second;
}

std::vector<TopicTraffic> TrafficCounters::ByTopic() const {
  std::lock_guard lock(mutex_);
  std::vector<TopicTraffic> out;
  for (const auto& [topic, entry] : counters_) {
    out.push_back({topic, entry.first, entry.second.messages.load(), entry.second.bytes.load()});
  }
  return out;
}

std::vector<TopicTraffic> TrafficCounters::ByType() const {
  std::map<std::string, TopicTraffic> by_type;
  for (const TopicTraffic& t : ByTopic()) {
    TopicTraffic& sum = by_type[t.type_name];
    sum.type_name = t.type_name;
    sum.messages += t.messages;
    sum.bytes += t.bytes;
  }
  std::vector<TopicTraffic> out;
  for (auto& [name, t] : by_type) out.push_back(std::move(t));
  return out;
}

}  // namespace cairn::mesh
