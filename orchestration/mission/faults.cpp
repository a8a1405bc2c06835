#include "mission/faults.hpp"

#include <signal.h>

#include <algorithm>
#include <map>
#include <optional>

namespace cairn::orchestration {

FaultInjector::FaultInjector(std::vector<FaultSpec> faults, radio::LinkConfig radio) : radio_(radio) {
  std::stable_sort(faults.begin(), faults.end(), [](const FaultSpec& a, const FaultSpec& b) { return a.at_s < b.at_s; });
  for (auto& f : faults) {
    records_.emplace_back();
    records_.back().spec = std::move(f);
  }
}

Result<void> FaultInjector::CheckTargets(const std::vector<FaultSpec>& faults, const std::vector<std::string>& instances) {
  for (const auto& f : faults) {
    const std::string& needed = f.OnRadio() ? std::string("radio") : f.target;
    if (std::find(instances.begin(), instances.end(), needed) != instances.end()) continue;
    if (f.OnRadio()) return Error{"fault '" + ToString(f) + "': the mission has no radio to impair"};
    std::string known;
    for (const auto& i : instances) known += (known.empty() ? "" : ", ") + i;
    return Error{"fault '" + ToString(f) + "': no process '" + f.target + "' in this mission (" + known + ")"};
  }
  return Ok();
}

namespace {

// A radio fault injected and not yet over at sim_s.
bool InForce(const FaultRecord& r, double sim_s) {
  return r.spec.OnRadio() && r.injected && r.error.empty() && sim_s + 1e-9 < r.spec.at_s + r.spec.for_s;
}

}  // namespace

radio::LinkConfig FaultInjector::LinksAt(double sim_s) const {
  radio::LinkConfig c = radio_;
  for (const auto& r : records_) {
    if (!InForce(r, sim_s)) continue;
    if (r.spec.kind == "loss") c.loss = std::max(c.loss, r.spec.value);
    if (r.spec.kind == "corrupt") c.corrupt = std::max(c.corrupt, r.spec.value);
    if (r.spec.kind == "delay") c.delay_s = std::max(c.delay_s, r.spec.value);
    if (r.spec.kind == "bandwidth") {
      const double bps = r.spec.value * 1e6;
      c.bandwidth_bps = c.bandwidth_bps > 0 && bps > 0 ? std::min(c.bandwidth_bps, bps) : std::max(c.bandwidth_bps, bps);
    }
  }
  return c;
}

std::vector<std::string> FaultInjector::CutAt(double sim_s) const {
  std::vector<std::string> cut;
  for (const auto& r : records_) {
    if (r.spec.kind != "cut" || !InForce(r, sim_s)) continue;
    if (std::find(cut.begin(), cut.end(), r.spec.target) == cut.end()) cut.push_back(r.spec.target);
  }
  return cut;
}

void FaultInjector::Step(double sim_s, Supervisor& supervisor, const ConfigureRadio& configure) {
  // The radio's: each begins and ends by setting every link to what is in force then.
  bool radio_changed = false;
  for (FaultRecord& r : records_) {
    if (!r.spec.OnRadio()) continue;
    if (!r.injected && sim_s + 1e-9 >= r.spec.at_s) {
      r.injected = true;
      r.injected_s = sim_s;
      radio_changed = true;
    } else if (r.injected && r.error.empty() && r.recovered_s < 0 && sim_s + 1e-9 >= r.spec.at_s + r.spec.for_s) {
      r.recovered_s = sim_s;
      radio_changed = true;
    }
  }
  if (radio_changed) {
    if (auto ok = configure(LinksAt(sim_s), CutAt(sim_s)); !ok) {
      for (FaultRecord& r : records_) {
        if (r.spec.OnRadio() && r.injected_s == sim_s && r.error.empty()) r.error = ok.error();
      }
    }
  }
  // The supervisor's view is copied only while a process fault is due or not recovered from:
  // Step runs after every tick.
  const bool process_due = std::any_of(records_.begin(), records_.end(), [&](const FaultRecord& r) {
    return !r.spec.OnRadio() && !r.injected && sim_s + 1e-9 >= r.spec.at_s;
  });
  if (!process_due && !Pending()) return;
  const std::vector<ProcessStatus> status = supervisor.Status();
  auto find = [&](const std::string& instance) -> const ProcessStatus* {
    for (const auto& s : status) {
      if (s.instance == instance) return &s;
    }
    return nullptr;
  };
  for (FaultRecord& r : records_) {
    if (r.spec.OnRadio()) continue;
    const ProcessStatus* s = find(r.spec.target);
    if (!r.injected) {
      if (sim_s + 1e-9 < r.spec.at_s) continue;
      r.injected = true;
      r.injected_s = sim_s;
      r.restarts_before = s ? s->restarts : 0;
      const auto pid = supervisor.Signal(r.spec.target, r.spec.kind == "stop" ? SIGSTOP : SIGKILL);
      if (!pid) {
        r.error = pid.error();
        continue;
      }
      r.pid = *pid;
      continue;
    }
    if (!r.error.empty() || r.recovered_s >= 0 || !s) continue;
    const bool replaced = s->restarts > r.restarts_before || s->pid != r.pid;
    if (r.detected_s < 0 && (replaced || s->state != ProcState::kRunning)) r.detected_s = sim_s;
    if (r.spec.kind == "stop" && !r.continued && !replaced && sim_s + 1e-9 >= r.spec.at_s + r.spec.for_s) {
      kill(r.pid, SIGCONT);  // the same process, never a successor
      r.continued = true;
    }
    if (replaced && s->pid > 0 && s->state == ProcState::kRunning) r.recovered_s = sim_s;  // a new instance announced
    if (r.continued && !replaced && s->state == ProcState::kRunning) r.recovered_s = sim_s;  // the stopped one goes on
  }
}

bool FaultInjector::Pending() const {
  for (const auto& r : records_) {
    if (!r.spec.OnRadio() && r.injected && r.error.empty() && r.recovered_s < 0) return true;
  }
  return false;
}

nlohmann::json FaultInjector::ToJson() const {
  nlohmann::json out = nlohmann::json::array();
  auto time = [](double t) { return t >= 0 ? nlohmann::json(t) : nlohmann::json(nullptr); };
  for (const auto& r : records_) {
    nlohmann::json j = {{"spec", ToString(r.spec)},  {"kind", r.spec.kind},          {"target", r.spec.target},
                        {"at_s", r.spec.at_s},       {"injected_s", time(r.injected_s)}, {"detected_s", time(r.detected_s)},
                        {"recovered_s", time(r.recovered_s)}, {"pid", r.pid}};
    if (!r.error.empty()) j["error"] = r.error;
    out.push_back(std::move(j));
  }
  return out;
}

nlohmann::json DataLost(const nlohmann::json& services, const std::vector<std::string>& robots) {
  std::map<std::string, const nlohmann::json*> counters;
  nlohmann::json unknown = nlohmann::json::array();
  for (const auto& r : robots) {
    const auto s = services.find(r + "/mapping");
    if (s == services.end() || !s->is_object() || !s->contains("counters") || !(*s)["counters"].is_object()) {
      unknown.push_back(r);
      continue;
    }
    counters[r] = &(*s)["counters"];
  }
  auto get = [](const nlohmann::json& c, const std::string& key) -> std::optional<double> {
    const auto it = c.find(key);
    if (it == c.end() || !it->is_number()) return std::nullopt;
    return it->get<double>();
  };
  double most_loops = 0;
  for (const auto& [r, c] : counters) most_loops = std::max(most_loops, get(*c, "loops_held").value_or(0));
  nlohmann::json by_robot = nlohmann::json::object();
  double keyframes = 0, own = 0, deltas = 0, loops = 0;
  for (const auto& [maker, mc] : counters) {
    const double made_kf = get(*mc, "keyframes").value_or(0), made_deltas = get(*mc, "subgraph_deltas").value_or(0);
    double fewest_kf = made_kf, most_kf = made_kf, fewest_deltas = made_deltas;
    for (const auto& [holder, hc] : counters) {
      if (holder == maker) continue;
      const double held = get(*hc, "keyframes_held_" + maker).value_or(0);
      fewest_kf = std::min(fewest_kf, held);
      most_kf = std::max(most_kf, held);
      fewest_deltas = std::min(fewest_deltas, get(*hc, "deltas_applied_" + maker).value_or(0));
    }
    const nlohmann::json row = {{"keyframes_not_held", made_kf - fewest_kf},
                                {"own_keyframes_lost", most_kf - made_kf},
                                {"deltas_not_held", made_deltas - fewest_deltas},
                                {"loops_missing", most_loops - get(*mc, "loops_held").value_or(0)}};
    keyframes += row["keyframes_not_held"].get<double>();
    own += row["own_keyframes_lost"].get<double>();
    deltas += row["deltas_not_held"].get<double>();
    loops += row["loops_missing"].get<double>();
    by_robot[maker] = row;
  }
  nlohmann::json out = {{"keyframes_not_held", keyframes}, {"own_keyframes_lost", own}, {"deltas_not_held", deltas}, {"loops_missing", loops},
                        {"by_robot", by_robot}};
  if (!unknown.empty()) out["unknown"] = unknown;
  return out;
}

void PeersNoticed(nlohmann::json& faults, const nlohmann::json& services, const std::vector<std::string>& robots) {
  const auto counter = [&](const std::string& robot, const std::string& key) -> std::optional<double> {
    const auto s = services.find(robot + "/mapping");
    if (s == services.end() || !s->is_object() || !s->contains("counters")) return std::nullopt;
    const auto& c = (*s)["counters"];
    const auto it = c.find(key);
    if (it == c.end() || !it->is_number()) return std::nullopt;
    return it->get<double>();
  };
  for (auto& f : faults) {
    if (f.value("kind", "") != "cut" || !f.contains("injected_s") || !f["injected_s"].is_number()) continue;
    const std::string target = f.value("target", "");
    const double from_s = f["injected_s"].get<double>();
    const auto spec = ParseFault(f.value("spec", ""));
    const double to_s = spec.ok() ? spec->at_s + spec->for_s : from_s;
    std::optional<double> detected, timeout, shared;
    bool all_shared = true;
    nlohmann::json by = nlohmann::json::array();
    for (const std::string& peer : robots) {
      if (peer == target) continue;
      const auto d = counter(peer, "absent_detected_s_" + target);
      // A spell that began within the cut (its timeout may end after it).
      const auto t = counter(peer, "absent_timeout_s_" + target);
      if (!d || !t || *t + 1e-9 < from_s || *t > to_s + 1e-9) continue;
      by.push_back(peer);
      detected = std::min(detected.value_or(*d), *d);
      timeout = std::min(timeout.value_or(*t), *t);
      const auto s = counter(peer, "absent_shared_s_" + target);
      if (!s || *s < 0) {
        all_shared = false;
      } else {
        shared = std::max(shared.value_or(*s), *s);
      }
    }
    if (by.empty()) continue;
    f["detected_s"] = *detected;
    f["timeout_s"] = *timeout;
    f["tasks_shared_s"] = all_shared && shared ? nlohmann::json(*shared) : nlohmann::json(nullptr);
    f["noticed_by"] = by;
  }
}

}  // namespace cairn::orchestration
