// Typed and type-erased DDS writers and readers over the generated IDL types.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "cairn/mesh/participant.hpp"
#include "cairn/mesh/qos.hpp"
#include "cairn/result.hpp"
#include "cairn/wire/reflect.hpp"
#include "cairn/wire/sample.hpp"

namespace cairn::mesh {

/// Owns a topic entity of one participant.
class Topic {
 public:
  Topic(Participant& participant, const std::string& name, const wire::StructInfo& type);
  ~Topic();
  Topic(const Topic&) = delete;
  Topic& operator=(const Topic&) = delete;
  dds_entity_t handle() const { return handle_; }

 private:
  dds_entity_t handle_;
};

class RawWriter {
 public:
  RawWriter(Participant& participant, std::string topic, const wire::StructInfo& type, QosProfile profile);
  ~RawWriter();
  RawWriter(const RawWriter&) = delete;
  RawWriter& operator=(const RawWriter&) = delete;

  /// Publishes one sample of type(). Fails (without side effects) when the sample violates a
  /// bound or a reliable reader stays blocked past the QoS blocking time.
  Result<void> Write(const void* sample);
  /// Disposes the instance that `key_sample` names (keyed types).
  Result<void> Dispose(const void* key_sample);

  std::uint32_t MatchedReaders() const;
  /// Waits until at least `n` readers matched; false on timeout.
  bool WaitForReaders(std::uint32_t n, std::chrono::milliseconds timeout) const;

  const std::string& topic() const { return topic_name_; }
  const wire::StructInfo& type() const { return *type_; }
  dds_entity_t handle() const { return handle_; }

 private:
  std::string topic_name_;
  const wire::StructInfo* type_;
  Topic topic_;
  dds_entity_t handle_;
  TrafficCounters::Counter* counter_;
};

class RawReader {
 public:
  RawReader(Participant& participant, std::string topic, const wire::StructInfo& type, QosProfile profile);
  RawReader(Participant& participant, std::string topic, const wire::StructInfo& type, const Qos& qos);
  ~RawReader();
  RawReader(const RawReader&) = delete;
  RawReader& operator=(const RawReader&) = delete;

  /// `sample` is null for samples without data (dispose / unregister of a keyed instance).
  using Visitor = std::function<void(const void* sample, const dds_sample_info_t& info)>;

  /// Takes up to `max` samples (loaned, no copy) and visits them in order; returns the count.
  std::size_t Take(const Visitor& visit, std::size_t max = 64);

  /// Takes the next sample with data, decoding it into `sample` (an empty sample of type());
  /// false when there is none. Samples without data are consumed and skipped.
  bool TakeOne(void* sample);

  std::uint32_t MatchedWriters() const;
  bool WaitForWriters(std::uint32_t n, std::chrono::milliseconds timeout) const;

  const std::string& topic() const { return topic_name_; }
  const wire::StructInfo& type() const { return *type_; }
  dds_entity_t handle() const { return handle_; }
  /// Triggers while samples are available (for waitsets).
  dds_entity_t read_condition() const { return read_condition_; }

 private:
  std::string topic_name_;
  const wire::StructInfo* type_;
  Topic topic_;
  dds_entity_t handle_;
  dds_entity_t read_condition_;
};

template <wire::Reflected T>
class Writer : public RawWriter {
 public:
  Writer(Participant& participant, std::string topic, QosProfile profile)
      : RawWriter(participant, std::move(topic), wire::Reflect<T>::Info(), profile) {}
  Result<void> Write(const T& sample) { return RawWriter::Write(&sample); }
  Result<void> Dispose(const T& key_sample) { return RawWriter::Dispose(&key_sample); }
};

template <wire::Reflected T>
class Reader : public RawReader {
 public:
  Reader(Participant& participant, std::string topic, QosProfile profile)
      : RawReader(participant, std::move(topic), wire::Reflect<T>::Info(), profile) {}

  /// Visits samples with data; samples without data are skipped.
  std::size_t Take(const std::function<void(const T&, const dds_sample_info_t&)>& visit, std::size_t max = 64) {
    return RawReader::Take(
        [&](const void* s, const dds_sample_info_t& info) {
          if (s) visit(*static_cast<const T*>(s), info);
        },
        max);
  }
};

}  // namespace cairn::mesh
