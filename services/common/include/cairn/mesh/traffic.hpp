// Bytes written per topic and message type: what the mesh reports as metrics and what the
// paper's communication tables are made of. Thread-safe; adding is lock-free.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace cairn::mesh {

struct TopicTraffic {
  std::string topic;
  std::string type_name;
  std::uint64_t messages = 0;
  std::uint64_t bytes = 0;  ///< serialized payload, encapsulation header included
};

class TrafficCounters {
 public:
  struct Counter {
    std::atomic<std::uint64_t> messages{0};
    std::atomic<std::uint64_t> bytes{0};
    void Add(std::uint64_t n) {
      messages.fetch_add(1, std::memory_order_relaxed);
      bytes.fetch_add(n, std::memory_order_relaxed);
    }
  };

  /// The counter of (topic, type); stable for the lifetime of this object.
  Counter& For(const std::string& topic, const std::string& type_name);

  /// Per topic, sorted by topic name.
  std::vector<TopicTraffic> ByTopic() const;
  /// Per message type, summed over topics, sorted by type name.
  std::vector<TopicTraffic> ByType() const;

 private:
  mutable std::mutex mutex_;
  std::map<std::string, std::pair<std::string, Counter>> counters_;  // topic -> (type, counter)
};

}  // namespace cairn::mesh
