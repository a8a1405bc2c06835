#include "mission/runner.hpp"

#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include <spdlog/spdlog.h>

#include "cairn/mesh/clock.hpp"
#include "cairn/mesh/discovery.hpp"
#include "cairn/mesh/names.hpp"
#include "cairn/mesh/rpc.hpp"
#include "cairn/mesh/service_host.hpp"
#include "cairn/mission.reflect.hpp"
#include "cairn/recorder.reflect.hpp"
#include "cairn/sim.reflect.hpp"
#include "cairn/team.reflect.hpp"
#include "cairn/wire/json.hpp"
#include "cairn/wire/sample.hpp"
#include "mission/catalog.hpp"
#include "mission/faults.hpp"
#include "radio/radio_convert.hpp"
#include "mission/supervisor.hpp"

namespace cairn::orchestration {
namespace {

using Steady = std::chrono::steady_clock;
using nlohmann::json;
namespace fs = std::filesystem;

std::string DefaultOutDir(const MissionSpec& m) {
  const std::time_t now = std::time(nullptr);
  char stamp[32];
  std::strftime(stamp, sizeof(stamp), "%Y%m%d-%H%M%S", std::localtime(&now));
  return "results/" + m.name + "-" + stamp;
}

// What the "mission" service reports; shared between the run loop and the RPC threads.
struct SharedState {
  std::mutex mutex;
  Progress progress;
  std::vector<ProcessStatus> processes;
  std::string out_dir;
  std::atomic<bool> stop_requested{false};
  std::string stop_reason;
};

cairn_mission_ProcessState ToMessage(ProcState s) {
  switch (s) {
    case ProcState::kStarting: return cairn_mission_STARTING;
    case ProcState::kRunning: return cairn_mission_RUNNING;
    case ProcState::kRestarting: return cairn_mission_RESTARTING;
    case ProcState::kExited: return cairn_mission_EXITED;
    case ProcState::kFailed: return cairn_mission_FAILED;
  }
  return cairn_mission_FAILED;
}

json ProcessesJson(const std::vector<ProcessStatus>& processes) {
  json out = json::array();
  for (const auto& p : processes) {
    out.push_back({{"name", p.name}, {"state", ToString(p.state)}, {"restarts", p.restarts}, {"exit_code", p.exit_code},
                   {"log", p.log}, {"last_event", p.last_event}, {"cpu_s", p.cpu_s}});
  }
  return out;
}

std::map<std::string, int> LiveInstances(mesh::Directory& dir) {
  std::map<std::string, int> live;
  for (const auto& r : dir.Live()) live[r.instance] = r.pid;
  return live;
}

}  // namespace

namespace {

MissionResult Run(const MissionSpec& spec, mesh::Domain& domain, const RunOptions& options) {
  MissionResult result;
  MissionSpec m = spec;
  if (m.out_dir.empty()) m.out_dir = DefaultOutDir(m);
  result.out_dir = m.out_dir;
  std::error_code ec;
  // A mission starts from nothing: stateful services' stores of an earlier run are removed (a
  // service restarted within this run recovers from its own).
  fs::remove_all(fs::path(m.out_dir) / "state", ec);
  fs::create_directories(fs::path(m.out_dir) / "state", ec);
  fs::create_directories(fs::path(m.out_dir) / "logs", ec);
  if (ec) {
    result.exit_code = 1;
    result.error = "cannot create " + m.out_dir + ": " + ec.message();
    return result;
  }
  const std::string out_abs = fs::absolute(m.out_dir).string();
  if (auto r = ResolveStarts(m); !r) {
    result.exit_code = 2;
    result.error = r.error();
    return result;
  }
  std::ofstream(fs::path(m.out_dir) / "mission.yaml") << ToYaml(m);

  auto planned = PlanProcesses(m, options.bin_dir, out_abs);
  if (!planned) {
    result.exit_code = 2;
    result.error = planned.error();
    return result;
  }
  std::vector<std::string> lockstep_members, instances;
  for (const auto& p : *planned) {
    if (p.lockstep_member) lockstep_members.push_back(p.instance);
    instances.push_back(p.instance);
  }
  if (auto ok = FaultInjector::CheckTargets(m.faults, instances); !ok) {
    result.exit_code = 2;
    result.error = ok.error();
    return result;
  }
  FaultInjector faults(m.faults, m.radio);

  SharedState shared;
  shared.out_dir = out_abs;
  // The mission's own service, answering on its own threads while the loop below drives the clock.
  mesh::ServiceHost host(domain, {"mission", "", "", false}, {.workers = 0});
  host.rpc().Add<cairn_mission_StatusRequest, cairn_mission_StatusReply>(
      "Status", [&](const cairn_mission_StatusRequest&, cairn_mission_StatusReply& r) {
        std::lock_guard lock(shared.mutex);
        wire::SetString(r.mission, m.name);
        wire::SetString(r.state, shared.progress.state);
        wire::SetString(r.out_dir, shared.out_dir);
        r.tick = shared.progress.tick;
        r.sim_time_s = shared.progress.sim_time_s;
        r.wall_time_s = shared.progress.wall_time_s;
        r.time_limit_s = m.time.limit_s;
        auto procs = wire::Resize(r.processes, static_cast<std::uint32_t>(shared.processes.size()));
        for (std::size_t i = 0; i < procs.size(); ++i) {
          const ProcessStatus& p = shared.processes[i];
          wire::SetString(procs[i].name, p.name);
          procs[i].pid = p.pid;
          procs[i].state = ToMessage(p.state);
          procs[i].restarts = p.restarts;
          procs[i].exit_code = p.exit_code;
          wire::SetString(procs[i].log, p.log);
        }
        return mesh::Status::Ok();
      });
  host.rpc().Add<cairn_mission_StopRequest, cairn_mission_StopReply>(
      "Stop", [&](const cairn_mission_StopRequest& q, cairn_mission_StopReply&) {
        std::lock_guard lock(shared.mutex);
        shared.stop_reason = wire::View(q.reason).empty() ? "stop requested" : std::string(wire::View(q.reason));
        shared.stop_requested = true;
        return mesh::Status::Ok();
      });
  std::thread service([&] {
    try {
      host.Run();
    } catch (const std::exception& e) {
      spdlog::error("mission service: {}", e.what());
    }
  });
  // Whatever happens below, the service thread is stopped and joined before `host` goes.
  struct JoinGuard {
    mesh::ServiceHost& host;
    std::thread& thread;
    ~JoinGuard() {
      host.Stop();
      if (thread.joinable()) thread.join();
    }
  } join_guard{host, service};

  const auto wall_start = Steady::now();
  auto publish = [&](const std::string& state, const std::string& note, std::uint64_t tick, double sim_s,
                     const Supervisor& sup) {
    Progress p;
    p.tick = tick;
    p.sim_time_s = sim_s;
    p.limit_s = m.time.limit_s;
    p.wall_time_s = std::chrono::duration<double>(Steady::now() - wall_start).count();
    p.state = state;
    p.note = note;
    const auto procs = sup.Status();
    p.processes_total = static_cast<int>(procs.size());
    for (const auto& s : procs) p.processes_running += s.state == ProcState::kRunning;
    {
      std::lock_guard lock(shared.mutex);
      shared.progress = p;
      shared.processes = procs;
    }
    if (options.on_progress) options.on_progress(p);
  };
  auto interrupted = [&] { return (options.interrupt && options.interrupt->load()) || shared.stop_requested.load(); };

  SupervisorOptions sup_options;
  sup_options.log_dir = out_abs + "/logs";
  sup_options.env = {"CAIRN_RUN_TAG=" + domain.config().run_tag, "CAIRN_DOMAIN_ID=" + std::to_string(domain.config().domain_id)};
  Supervisor supervisor(*planned, sup_options);
  mesh::Participant& participant = host.participant();
  mesh::Directory directory(participant);
  std::string failure;
  int exit_code = 0;
  std::uint64_t ticks = 0;
  double sim_s = 0;

  if (auto r = supervisor.StartAll(); !r) {
    failure = r.error();
    exit_code = 1;
  }
  // Start-up: every process announced, every lockstep member on the clock.
  mesh::ClockSource clock(participant, {static_cast<std::int64_t>(m.time.tick_s * 1e9), m.time.lockstep, m.time.speed});
  while (exit_code == 0) {
    supervisor.Poll(LiveInstances(directory));
    if (auto fatal = supervisor.Fatal()) {
      failure = "start-up: " + *fatal;
      exit_code = 1;
      break;
    }
    if (interrupted()) {
      failure = "interrupted during start-up";
      exit_code = 130;
      break;
    }
    if (supervisor.AllAnnounced() && clock.WaitForMembers(lockstep_members, std::chrono::milliseconds(0))) break;
    publish("starting", "", 0, 0, supervisor);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  const double startup_s = std::chrono::duration<double>(Steady::now() - wall_start).count();

  // Every service is asked for its health once it is up: the mesh's first end-to-end check.
  json health = json::array();
  if (exit_code == 0) {
    for (const auto& p : *planned) {
      mesh::RpcClient client(participant, p.instance);
      wire::Owned<cairn_rpc_HealthRequest> req;
      wire::Owned<cairn_rpc_HealthReply> rep;
      const auto t0 = Steady::now();
      const mesh::Status st = client.Call("Health", *req, rep, std::chrono::milliseconds(3000));
      const double ms = std::chrono::duration<double, std::milli>(Steady::now() - t0).count();
      health.push_back({{"instance", p.instance}, {"status", st.ToString()},
                        {"state", st.ok() ? std::string(wire::View(rep->state)) : ""}, {"first_call_ms", ms}});
    }
  }

  // The mission proper: tick until the time limit, the coverage goal, or until no robot has had
  // anything to explore for kIdleEnd. In lockstep the samples these decisions read (coverage,
  // the robots' states) are waited for after each tick: they come on other writers than the
  // clock's acknowledgements, and the same seed must end at the same tick.
  constexpr double kIdleEnd = 10.0;  // [s] of sim time
  std::unique_ptr<mesh::Reader<cairn_sim_Coverage>> coverage;
  if (m.time.coverage_goal > 0) coverage = std::make_unique<mesh::Reader<cairn_sim_Coverage>>(participant, "cairn/eval/coverage", mesh::QosProfile::kReliableState);
  std::map<std::string, std::unique_ptr<mesh::Reader<cairn_team_RobotState>>> states;
  std::map<std::string, std::pair<std::int64_t, cairn_team_RobotMode>> robot_state;  // latest stamp, mode
  if (Explores(m)) {
    for (const auto& r : m.robots) {
      states[r.id] = std::make_unique<mesh::Reader<cairn_team_RobotState>>(participant, mesh::RobotStateTopic(r.id), mesh::QosProfile::kReliableState);
    }
  }
  bool goal_reached = false, no_frontier = false;
  std::int64_t coverage_ns = -1, next_coverage_ns = 0;  // the simulator's cadence: the first tick, then whole seconds
  double last_busy_s = 0;
  const auto take_samples = [&](std::int64_t tick_ns) {
    const auto until = Steady::now() + std::chrono::seconds(2);
    while (true) {
      if (coverage) {
        coverage->Take([&](const cairn_sim_Coverage& c, const dds_sample_info_t&) {
          coverage_ns = std::max(coverage_ns, c.stamp_ns);
          goal_reached = goal_reached || c.fraction >= m.time.coverage_goal;
        });
      }
      for (auto& [id, reader] : states) {
        reader->Take([&, &robot = id](const cairn_team_RobotState& st, const dds_sample_info_t&) {
          auto& [stamp, mode] = robot_state[robot];
          if (st.header.stamp_ns >= stamp) stamp = st.header.stamp_ns, mode = st.mode;
        });
      }
      if (!m.time.lockstep || tick_ns < 0) return;
      bool complete = !coverage || tick_ns < next_coverage_ns || coverage_ns >= tick_ns;
      for (const auto& [id, st] : robot_state) complete = complete && st.first >= tick_ns;  // robots heard from once
      if (complete || Steady::now() > until) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    if (tick_ns >= next_coverage_ns) next_coverage_ns = (tick_ns / 1'000'000'000 + 1) * 1'000'000'000;
  };
  // The radio's faults go through its Configure call, as an operator's would.
  const FaultInjector::ConfigureRadio configure_radio = [&](const radio::LinkConfig& links,
                                                            const std::vector<std::string>& cut) -> Result<void> {
    mesh::RpcClient client(participant, "radio");
    wire::Owned<cairn_radio_ConfigureRequest> req;
    radio::ToMessage(links, req->config);
    const auto robots = wire::Resize(req->cut, static_cast<std::uint32_t>(cut.size()));
    for (std::size_t i = 0; i < cut.size(); ++i) {
      if (!wire::SetString(robots[i], cut[i])) return Error{"radio.Configure: robot id '" + cut[i] + "' too long"};
    }
    wire::Owned<cairn_radio_ConfigureReply> rep;
    const mesh::Status st = client.Call("Configure", *req, rep, std::chrono::milliseconds(5000));
    if (!st.ok()) return Error{"radio.Configure: " + st.ToString()};
    return Ok();
  };
  const auto run_start = Steady::now();
  auto last_report = Steady::now() - std::chrono::seconds(1);
  auto stalled_since = Steady::now();
  while (exit_code == 0) {
    if (interrupted()) break;
    if (sim_s >= m.time.limit_s - 1e-9) break;
    if (!m.time.lockstep) take_samples(-1);
    if (goal_reached || no_frontier) break;
    const mesh::ClockSource::Step step = clock.Advance(std::chrono::milliseconds(200));
    std::string note;
    if (step.complete) {
      ticks = step.tick;
      sim_s = static_cast<double>(step.time_ns) * 1e-9;
      stalled_since = Steady::now();
      if (m.time.lockstep) take_samples(step.time_ns);
      bool busy = false;
      for (const auto& [id, st] : robot_state) busy = busy || st.second == cairn_team_EXPLORING;
      if (busy) last_busy_s = sim_s;
      no_frontier = !states.empty() && sim_s - last_busy_s >= kIdleEnd;
    } else {
      std::string who;
      for (const auto& w : step.waiting_for) who += (who.empty() ? "" : ", ") + w;
      note = "tick " + std::to_string(step.tick) + " waits for " + who;
      if (Steady::now() - stalled_since > options.stall_timeout) {
        failure = "stalled: " + note + " for " + std::to_string(options.stall_timeout.count() / 1000) + " s";
        exit_code = 1;
        break;
      }
    }
    // Faults at tick boundaries (in lockstep the next tick is not out yet: the same sim time on
    // every run); while one is not recovered from, the supervisor is asked every pass.
    faults.Step(sim_s, supervisor, configure_radio);
    if (faults.Pending()) {
      supervisor.Poll(LiveInstances(directory));
      faults.Step(sim_s, supervisor, configure_radio);
    }
    if (Steady::now() - last_report > std::chrono::milliseconds(500)) {
      supervisor.Poll(LiveInstances(directory));
      if (auto fatal = supervisor.Fatal()) {
        failure = *fatal;
        exit_code = 1;
        break;
      }
      publish("running", note, ticks, sim_s, supervisor);
      last_report = Steady::now();
    }
  }
  const double run_wall_s = std::chrono::duration<double>(Steady::now() - run_start).count();
  publish("stopping", "", ticks, sim_s, supervisor);

  // Results: the recorder writes them while everything is still up.
  json recorder_files = json::array();
  json metrics;
  bool has_recorder = false;
  for (const auto& p : *planned) has_recorder = has_recorder || p.instance == "recorder";
  if (has_recorder && supervisor.AllAnnounced()) {
    mesh::RpcClient recorder(participant, "recorder");
    wire::Owned<cairn_recorder_FinalizeRequest> req;
    wire::SetString(req->reason, exit_code == 0 ? "mission ended" : failure);
    wire::Owned<cairn_recorder_FinalizeReply> rep;
    const mesh::Status st = recorder.Call("Finalize", *req, rep, std::chrono::milliseconds(60000));
    if (st.ok()) {
      for (const auto& f : wire::Elements(rep->files)) recorder_files.push_back(std::string(wire::View(f)));
      metrics = json::parse(std::string(wire::View(rep->metrics_json)), nullptr, false);
    } else if (exit_code == 0) {
      failure = "recorder.Finalize: " + st.ToString();
      exit_code = 1;
    }
  }
  supervisor.StopAll();

  const bool interrupted_run = exit_code == 0 && interrupted();
  if (interrupted_run) {
    std::lock_guard lock(shared.mutex);
    failure = shared.stop_requested ? shared.stop_reason : "interrupted";
  }
  // CPU: every child's (reaped by now) and this process's own (the lockstep clock, the recorder's calls).
  const std::vector<ProcessStatus> processes = supervisor.Status();
  double cpu_s = 0;
  for (const auto& p : processes) cpu_s += p.cpu_s;
  struct rusage self {};
  getrusage(RUSAGE_SELF, &self);
  const double own_cpu_s = CpuSeconds(self);
  json summary = {
      {"mission", m.name},
      {"out_dir", out_abs},
      {"ended", exit_code != 0 ? "failed" : (interrupted_run ? "stopped" : (goal_reached ? "coverage goal" : no_frontier ? "no reachable frontier" : "time limit"))},
      {"error", failure},
      {"robots", m.robots.size()},
      {"lockstep", m.time.lockstep},
      {"ticks", ticks},
      {"sim_time_s", sim_s},
      {"startup_wall_s", startup_s},
      {"run_wall_s", run_wall_s},
      {"speed_vs_realtime", run_wall_s > 0 ? sim_s / run_wall_s : 0.0},
      {"processes", ProcessesJson(processes)},
      {"cpu_s", cpu_s + own_cpu_s},
      {"orchestrator_cpu_s", own_cpu_s},
      {"cpu_s_per_robot_per_sim_s", sim_s > 0 && !m.robots.empty() ? (cpu_s + own_cpu_s) / static_cast<double>(m.robots.size()) / sim_s : 0.0},
      {"health", health},
      {"files", recorder_files},
  };
  const bool have_services = !metrics.is_discarded() && !metrics.is_null() && metrics.contains("services");
  std::vector<std::string> robot_ids;
  for (const auto& r : m.robots) robot_ids.push_back(r.id);
  if (have_services) summary["data_lost"] = DataLost(metrics["services"], robot_ids);
  if (!m.faults.empty()) {
    summary["faults"] = faults.ToJson();
    if (have_services) PeersNoticed(summary["faults"], metrics["services"], robot_ids);
  }
  const bool have_metrics = !metrics.is_discarded() && !metrics.is_null();
  if (have_metrics && (summary.contains("data_lost") || summary.contains("faults"))) {
    if (summary.contains("faults")) metrics["faults"] = summary["faults"];
    if (summary.contains("data_lost")) metrics["data_lost"] = summary["data_lost"];
    std::ofstream(fs::path(m.out_dir) / "metrics.json") << metrics.dump(2) << "\n";
  }
  if (!metrics.is_discarded() && !metrics.is_null()) summary["metrics"] = metrics;
  std::ofstream(fs::path(m.out_dir) / "summary.json") << summary.dump(2) << "\n";
  result.exit_code = interrupted_run ? 130 : exit_code;
  result.error = failure;
  result.summary = std::move(summary);
  return result;
}

}  // namespace

MissionResult RunMission(const MissionSpec& spec, mesh::Domain& domain, const RunOptions& options) {
  try {
    return Run(spec, domain, options);
  } catch (const std::exception& e) {
    // Supervisor and service thread are torn down by their destructors on the way here.
    MissionResult r;
    r.exit_code = 1;
    r.error = e.what();
    r.out_dir = spec.out_dir;
    return r;
  }
}

}  // namespace cairn::orchestration
