#include "cairn/mesh/clock.hpp"

#include <algorithm>
#include <thread>

namespace cairn::mesh {

ClockSource::ClockSource(Participant& participant, ClockConfig config)
    : participant_(participant),
      config_(config),
      ticks_(participant, kTickTopic, QosProfile::kEvent),
      ros_clock_(participant, "rt/clock", QosProfile::kSensorStream),
      acks_(participant, kAckTopic, QosProfile::kEvent),
      members_reader_(participant, kMemberTopic, QosProfile::kReliableState) {
  waitset_ = Check(dds_create_waitset(participant.handle()), "dds_create_waitset(clock)");
  Check(dds_waitset_attach(waitset_, acks_.read_condition(), 0), "dds_waitset_attach(acks)");
  Check(dds_waitset_attach(waitset_, members_reader_.read_condition(), 1), "dds_waitset_attach(members)");
  next_realtime_ = std::chrono::steady_clock::now();
}

void ClockSource::Drain() {
  members_reader_.RawReader::Take([&](const void* s, const dds_sample_info_t& info) {
    if (s) {
      const auto& m = *static_cast<const cairn_clock_Member*>(s);
      members_[std::string(wire::View(m.participant))] = {m.stage, m.lockstep};
    } else if (info.instance_state != DDS_IST_ALIVE) {
      wire::Owned<cairn_clock_Member> key;
      if (dds_instance_get_key(members_reader_.handle(), info.instance_handle, key.get()) == DDS_RETCODE_OK) {
        members_.erase(std::string(wire::View(key->participant)));
      }
    }
  });
  acks_.Take([&](const cairn_clock_TickAck& a, const dds_sample_info_t&) {
    acked_[std::string(wire::View(a.participant))] = {a.tick, a.stage};
  });
}

std::map<std::string, std::pair<std::uint32_t, bool>> ClockSource::Members() {
  Drain();
  return members_;
}

bool ClockSource::WaitForMembers(const std::vector<std::string>& names, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    Drain();
    if (std::all_of(names.begin(), names.end(), [&](const std::string& n) { return members_.count(n) > 0; })) return true;
    if (std::chrono::steady_clock::now() >= end) return false;
    dds_attach_t t[2];
    dds_waitset_wait(waitset_, t, 2, DDS_MSECS(50));
  }
}

void ClockSource::Publish(std::uint32_t stage) {
  // Members that join after this point missed the tick; they are waited for from the next one.
  expected_.clear();
  for (const auto& [name, m] : members_) {
    if (m.second && m.first == stage) expected_.insert(name);
  }
  published_at_ = std::chrono::steady_clock::now();
  republish_after_ = std::chrono::milliseconds(200);
  wire::Owned<cairn_clock_Tick> t;
  t->number = tick_;
  t->stage = stage;
  t->time_ns = time_ns();
  t->period_ns = config_.period_ns;
  t->lockstep = config_.lockstep;
  if (auto r = ticks_.Write(*t); !r) throw MeshError(r.error());
  if (stage == kAllStages || stage == 0 || !config_.lockstep) {
    wire::Owned<rosgraph_msgs_msg_dds__Clock_> c;
    c->clock.sec = static_cast<std::int32_t>(t->time_ns / 1'000'000'000);
    c->clock.nanosec = static_cast<std::uint32_t>(t->time_ns % 1'000'000'000);
    (void)ros_clock_.Write(*c);  // best-effort convenience for ROS tools
  }
}

std::vector<std::string> ClockSource::Missing(std::uint32_t stage) const {
  std::vector<std::string> missing;
  for (const auto& [name, m] : members_) {
    if (!m.second || m.first != stage || !expected_.count(name)) continue;
    auto it = acked_.find(name);
    if (it == acked_.end() || it->second.first < tick_ || (it->second.first == tick_ && it->second.second != stage)) {
      missing.push_back(name);
    }
  }
  return missing;
}

ClockSource::Step ClockSource::Advance(std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  Drain();
  if (!config_.lockstep) {
    std::this_thread::sleep_until(next_realtime_);
    next_realtime_ += std::chrono::nanoseconds(static_cast<std::int64_t>(static_cast<double>(config_.period_ns) / config_.speed));
    ++tick_;
    Publish(kAllStages);
    return {true, tick_, time_ns(), {}};
  }
  if (!stage_) {
    ++tick_;
    stage_ = 0;
    // Start from the lowest stage that has members.
    std::set<std::uint32_t> stages;
    for (const auto& [name, m] : members_) {
      if (m.second) stages.insert(m.first);
    }
    stage_ = stages.empty() ? 0 : *stages.begin();
    Publish(*stage_);
  }
  for (;;) {
    Drain();
    std::vector<std::string> missing = Missing(*stage_);
    if (missing.empty()) {
      // Next stage that has lockstep members, if any.
      std::optional<std::uint32_t> next;
      for (const auto& [name, m] : members_) {
        if (m.second && m.first > *stage_ && (!next || m.first < *next)) next = m.first;
      }
      if (!next) {
        stage_.reset();
        return {true, tick_, time_ns(), {}};
      }
      stage_ = *next;
      Publish(*stage_);
      continue;
    }
    const auto now = std::chrono::steady_clock::now();
    if (now - published_at_ > republish_after_) {
      // A volatile reader misses what was written before its writer knew it: say it again.
      const auto backoff = std::min(republish_after_ * 2, std::chrono::milliseconds(2000));
      const std::set<std::string> expected = expected_;
      Publish(*stage_);
      expected_ = expected;  // still waiting for the same members
      republish_after_ = backoff;
    }
    if (now >= end) return {false, tick_, time_ns(), std::move(missing)};
    dds_attach_t t[2];
    dds_waitset_wait(waitset_, t, 2,
                     std::min<std::int64_t>(DDS_MSECS(100), std::chrono::duration_cast<std::chrono::nanoseconds>(end - now).count()));
  }
}

ClockFollower::ClockFollower(Participant& participant, std::string name, std::uint32_t stage, bool lockstep)
    : name_(std::move(name)),
      stage_(stage),
      lockstep_(lockstep),
      ticks_(participant, kTickTopic, QosProfile::kEvent),
      acks_(participant, kAckTopic, QosProfile::kEvent),
      member_(participant, kMemberTopic, QosProfile::kReliableState) {
  wire::SetString(membership_->participant, name_);
  membership_->stage = stage;
  membership_->lockstep = lockstep;
  if (auto r = member_.Write(*membership_); !r) throw MeshError(r.error());
}

ClockFollower::~ClockFollower() { (void)member_.Dispose(*membership_); }

std::optional<cairn_clock_Tick> ClockFollower::Next() {
  std::optional<cairn_clock_Tick> out;
  // Ticks for other stages are consumed here and ignored; ours are returned one at a time.
  for (;;) {
    bool any = false;
    ticks_.Take(
        [&](const cairn_clock_Tick& t, const dds_sample_info_t&) {
          any = true;
          const bool ours = t.stage == stage_ || t.stage == kAllStages || !lockstep_;
          if (!ours) return;
          if (t.number > last_tick_) {
            out = t;
            last_tick_ = t.number;
          } else if (lockstep_ && t.number == last_acked_ && t.stage == stage_) {
            Ack(last_acked_, last_compute_ns_);  // our ack may not have arrived
          }
        },
        1);
    if (out || !any) break;
  }
  if (out) now_ns_ = out->time_ns;
  return out;
}

void ClockFollower::Ack(std::uint64_t tick, std::int64_t compute_ns) {
  last_acked_ = tick;
  last_compute_ns_ = compute_ns;
  wire::Owned<cairn_clock_TickAck> a;
  wire::SetString(a->participant, name_);
  a->tick = tick;
  a->stage = stage_;
  a->compute_ns = compute_ns;
  if (auto r = acks_.Write(*a); !r) throw MeshError(r.error());
}

}  // namespace cairn::mesh
