#include "cairn/mesh/graph.hpp"

#include <cstring>
#include <map>
#include <thread>

namespace cairn::mesh {
namespace {

void Drain(dds_entity_t reader, bool writers, const dds_guid_t& self, std::map<std::string, TopicEndpoints>& out) {
  void* samples[64] = {nullptr};
  dds_sample_info_t infos[64];
  for (;;) {
    const dds_return_t n = dds_take(reader, samples, infos, 64, 64);  // take: a read would return the same 64 forever
    if (n <= 0) return;
    for (dds_return_t i = 0; i < n; ++i) {
      if (!infos[i].valid_data || infos[i].instance_state != DDS_IST_ALIVE) continue;
      const auto* ep = static_cast<const dds_builtintopic_endpoint_t*>(samples[i]);
      if (std::memcmp(&ep->participant_key, &self, sizeof(self)) == 0) continue;
      TopicEndpoints& t = out[ep->topic_name];
      if (t.name.empty()) {
        t.name = ep->topic_name;
        t.type_name = ep->type_name;
      }
      if (writers) {
        if (t.writers == 0 && ep->qos) {
          dds_reliability_kind_t rel;
          dds_duration_t blocking;
          if (dds_qget_reliability(ep->qos, &rel, &blocking)) t.reliable = rel == DDS_RELIABILITY_RELIABLE;
          dds_durability_kind_t dur;
          if (dds_qget_durability(ep->qos, &dur)) t.transient_local = dur != DDS_DURABILITY_VOLATILE;
        }
        ++t.writers;
      } else {
        ++t.readers;
      }
    }
    dds_return_loan(reader, samples, n);
    if (n < 64) return;
  }
}

}  // namespace

std::vector<TopicEndpoints> DiscoverTopics(Participant& participant, std::chrono::milliseconds wait) {
  dds_guid_t self;
  Check(dds_get_guid(participant.handle(), &self), "dds_get_guid");
  const dds_entity_t pubs = Check(dds_create_reader(participant.handle(), DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr),
                                  "dds_create_reader(DCPSPublication)");
  const dds_entity_t subs = Check(dds_create_reader(participant.handle(), DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr, nullptr),
                                  "dds_create_reader(DCPSSubscription)");
  std::this_thread::sleep_for(wait);
  std::map<std::string, TopicEndpoints> topics;
  Drain(pubs, true, self, topics);
  Drain(subs, false, self, topics);
  dds_delete(pubs);
  dds_delete(subs);
  std::vector<TopicEndpoints> out;
  for (auto& [name, t] : topics) out.push_back(std::move(t));
  return out;
}

}  // namespace cairn::mesh
