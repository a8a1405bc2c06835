// What is on the mesh: topics with their types and endpoints, from DDS built-in discovery data.
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include "cairn/mesh/participant.hpp"

namespace cairn::mesh {

struct TopicEndpoints {
  std::string name;
  std::string type_name;
  int writers = 0;
  int readers = 0;
  bool reliable = true;         ///< of the first writer seen
  bool transient_local = false; ///< of the first writer seen
};

/// Endpoints discovered within `wait` (discovery on loopback settles in a few hundred ms),
/// excluding this participant's own, sorted by topic name.
std::vector<TopicEndpoints> DiscoverTopics(Participant& participant, std::chrono::milliseconds wait);

}  // namespace cairn::mesh
