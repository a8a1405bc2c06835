#include "cairn/mesh/endpoint.hpp"

#include <thread>

#include "cairn/wire/cdr.hpp"

namespace cairn::mesh {
namespace {

template <class Pred>
bool WaitUntil(Pred pred, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  auto pause = std::chrono::microseconds(200);
  while (!pred()) {
    if (std::chrono::steady_clock::now() >= end) return false;
    std::this_thread::sleep_for(pause);
    pause = std::min(pause * 2, std::chrono::microseconds(10000));
  }
  return true;
}

}  // namespace

Topic::Topic(Participant& participant, const std::string& name, const wire::StructInfo& type) {
  if (!type.descriptor) throw MeshError("topic " + name + ": type " + type.name + " has no topic descriptor");
  handle_ = dds_create_topic(participant.handle(), type.descriptor, name.c_str(), nullptr, nullptr);
  Check(handle_, "dds_create_topic(" + name + ", " + type.name + ")");
}

Topic::~Topic() { dds_delete(handle_); }

RawWriter::RawWriter(Participant& participant, std::string topic, const wire::StructInfo& type, QosProfile profile)
    : topic_name_(std::move(topic)),
      type_(&type),
      topic_(participant, topic_name_, type),
      counter_(&participant.traffic().For(topic_name_, type.name)) {
  const Qos qos(profile, true, wire::XcdrVersion(type));
  handle_ = dds_create_writer(participant.handle(), topic_.handle(), qos.get(), nullptr);
  Check(handle_, "dds_create_writer(" + topic_name_ + ")");
}

RawWriter::~RawWriter() { dds_delete(handle_); }

Result<void> RawWriter::Write(const void* sample) {
  auto size = wire::SerializedSize(*type_, sample);
  if (!size) return Error{"write to " + topic_name_ + ": " + size.error()};
  const dds_return_t rc = dds_write(handle_, sample);
  if (rc < 0) return Error{"write to " + topic_name_ + ": " + dds_strretcode(rc)};
  counter_->Add(*size);
  return Ok();
}

Result<void> RawWriter::Dispose(const void* key_sample) {
  const dds_return_t rc = dds_dispose(handle_, key_sample);
  if (rc < 0) return Error{"dispose on " + topic_name_ + ": " + dds_strretcode(rc)};
  return Ok();
}

std::uint32_t RawWriter::MatchedReaders() const {
  dds_publication_matched_status_t st{};
  if (dds_get_publication_matched_status(handle_, &st) < 0) return 0;
  return st.current_count;
}

bool RawWriter::WaitForReaders(std::uint32_t n, std::chrono::milliseconds timeout) const {
  return WaitUntil([&] { return MatchedReaders() >= n; }, timeout);
}

RawReader::RawReader(Participant& participant, std::string topic, const wire::StructInfo& type, QosProfile profile)
    : RawReader(participant, std::move(topic), type, Qos(profile, false, wire::XcdrVersion(type))) {}

RawReader::RawReader(Participant& participant, std::string topic, const wire::StructInfo& type, const Qos& qos)
    : topic_name_(std::move(topic)), type_(&type), topic_(participant, topic_name_, type) {
  handle_ = dds_create_reader(participant.handle(), topic_.handle(), qos.get(), nullptr);
  Check(handle_, "dds_create_reader(" + topic_name_ + ")");
  read_condition_ = dds_create_readcondition(handle_, DDS_ANY_STATE);
  Check(read_condition_, "dds_create_readcondition(" + topic_name_ + ")");
}

RawReader::~RawReader() { dds_delete(handle_); }

std::size_t RawReader::Take(const Visitor& visit, std::size_t max) {
  constexpr std::size_t kBatch = 64;
  std::size_t total = 0;
  while (total < max) {
    void* samples[kBatch] = {nullptr};
    dds_sample_info_t infos[kBatch];
    const std::size_t want = std::min(kBatch, max - total);
    const dds_return_t n = dds_take(handle_, samples, infos, want, static_cast<uint32_t>(want));
    if (n <= 0) break;
    try {
      for (dds_return_t i = 0; i < n; ++i) visit(infos[i].valid_data ? samples[i] : nullptr, infos[i]);
    } catch (...) {
      dds_return_loan(handle_, samples, n);
      throw;
    }
    dds_return_loan(handle_, samples, n);
    total += static_cast<std::size_t>(n);
    if (static_cast<std::size_t>(n) < want) break;
  }
  return total;
}

bool RawReader::TakeOne(void* sample) {
  for (;;) {
    void* buf[1] = {sample};
    dds_sample_info_t info;
    const dds_return_t n = dds_take(handle_, buf, &info, 1, 1);
    if (n <= 0) return false;
    if (info.valid_data) return true;
  }
}

std::uint32_t RawReader::MatchedWriters() const {
  dds_subscription_matched_status_t st{};
  if (dds_get_subscription_matched_status(handle_, &st) < 0) return 0;
  return st.current_count;
}

bool RawReader::WaitForWriters(std::uint32_t n, std::chrono::milliseconds timeout) const {
  return WaitUntil([&] { return MatchedWriters() >= n; }, timeout);
}

}  // namespace cairn::mesh
