// cairn mission run | status | stop | report
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include "cairn/mesh/rpc.hpp"
#include "cairn/mission.reflect.hpp"
#include "cairn/wire/json.hpp"
#include "cairn/wire/sample.hpp"
#include "context.hpp"
#include "mission/mission.hpp"
#include "mission/runner.hpp"

namespace cairn::cli {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;


std::string Bytes(double b) {
  if (b >= 1e6) return Fixed(b / 1e6, 2) + " MB";
  if (b >= 1e3) return Fixed(b / 1e3, 1) + " kB";
  return Fixed(b, 0) + " B";
}


void PrintReport(const json& s) {
  std::cout << "\nmission " << s.value("mission", "?") << ": " << s.value("ended", "?");
  if (!s.value("error", "").empty()) std::cout << " (" << s["error"].get<std::string>() << ")";
  std::cout << "\n  results      " << s.value("out_dir", "?") << "\n";
  std::cout << "  robots       " << s.value("robots", 0) << "   clock " << (s.value("lockstep", true) ? "lockstep" : "real time")
            << "   ticks " << s.value("ticks", 0) << "\n";
  std::cout << "  sim time     " << Fixed(s.value("sim_time_s", 0.0), 1) << " s in " << Fixed(s.value("run_wall_s", 0.0), 1)
            << " s wall (" << Fixed(s.value("speed_vs_realtime", 0.0), 1) << "x real time), start-up "
            << Fixed(s.value("startup_wall_s", 0.0), 1) << " s\n\n";
  std::vector<std::vector<std::string>> rows = {{"PROCESS", "STATE", "RESTARTS", "EXIT", "CPU", "LAST EVENT"}};
  const json processes = s.value("processes", json::array());
  for (const auto& p : processes) {
    rows.push_back({p.value("name", ""), p.value("state", ""), std::to_string(p.value("restarts", 0)),
                    std::to_string(p.value("exit_code", 0)), Fixed(p.value("cpu_s", 0.0), 1) + " s", p.value("last_event", "")});
  }
  PrintTable(rows);
  if (s.contains("cpu_s")) {
    std::cout << "CPU " << Fixed(s.value("cpu_s", 0.0), 1) << " s in all (this process " << Fixed(s.value("orchestrator_cpu_s", 0.0), 1)
              << " s): " << Fixed(s.value("cpu_s_per_robot_per_sim_s", 0.0), 2) << " CPU-s per robot per sim-s\n";
  }
  if (s.contains("faults") && !s["faults"].empty()) {
    auto t = [](const json& v) { return v.is_number() ? Fixed(v.get<double>(), 1) + " s" : std::string("-"); };
    std::vector<std::vector<std::string>> faults = {{"FAULT", "INJECTED", "DETECTED", "RECOVERED", "NOTE"}};
    for (const auto& f : s["faults"]) {
      std::string note = f.value("error", "");
      if (note.empty() && f.contains("noticed_by")) {
        // A cut robot, as its peers saw it go: their timeout, and when its tasks were shared out.
        note = "absent to " + std::to_string(f["noticed_by"].size()) + " peers from " + t(f["timeout_s"]) + ", its tasks shared out at " +
               t(f["tasks_shared_s"]);
      }
      faults.push_back({f.value("spec", ""), t(f["injected_s"]), t(f["detected_s"]), t(f["recovered_s"]), note});
    }
    std::cout << "\nFaults injected (sim time):\n";
    PrintTable(faults);
  }
  if (s.contains("data_lost") && s["data_lost"].is_object()) {
    const json& d = s["data_lost"];
    auto n = [&](const char* key) { return Fixed(d.value(key, 0.0), 0); };
    std::cout << "Not held at the end (the last tick's messages may be on their way): keyframes " << n("keyframes_not_held") << ", deltas "
              << n("deltas_not_held") << ", loops " << n("loops_missing") << "; keyframes a store lost " << n("own_keyframes_lost") << "\n";
  }
  if (s.contains("health") && !s["health"].empty()) {
    std::vector<std::vector<std::string>> health = {{"SERVICE", "HEALTH", "STATE", "FIRST CALL"}};
    for (const auto& h : s["health"]) {
      health.push_back({h.value("instance", ""), h.value("status", ""), h.value("state", ""),
                        Fixed(h.value("first_call_ms", 0.0), 1) + " ms"});
    }
    std::cout << "\nHealth of every service, asked over the mesh at start-up:\n";
    PrintTable(health);
  }
  if (s.contains("metrics")) {
    const json& m = s["metrics"];
    if (m.contains("traffic") && m["traffic"].is_object() && !m["traffic"].empty()) {
      const json& t = m["traffic"];
      std::cout << "\ninter-robot traffic (radio payload): " << Bytes(t.value("total_bytes", 0.0)) << ", "
                << Fixed(t.value("kb_per_s", 0.0), 2) << " kB/s\n";
      std::vector<std::vector<std::string>> cat = {{"CATEGORY", "BYTES"}};
      for (const auto& [k, v] : t["by_category_bytes"].items()) cat.push_back({k, Bytes(v.get<double>())});
      if (cat.size() > 1) PrintTable(cat);
    }
    if (m.contains("exploration") && m["exploration"].is_object()) {
      const json& x = m["exploration"];
      const json& cov = m.value("coverage", json::object());
      std::cout << "\nexploration: coverage " << Fixed(100 * cov.value("fraction", 0.0), 1) << " % ("
                << Fixed(cov.value("covered_m2", 0.0), 0) << " m^2), ";
      if (x["exploration_time_s"].is_number()) {
        std::cout << Fixed(100 * x.value("coverage_goal", 0.0), 0) << " % reached at " << Fixed(x["exploration_time_s"].get<double>(), 1) << " s";
      } else {
        std::cout << Fixed(100 * x.value("coverage_goal", 0.0), 0) << " % not reached";
      }
      std::cout << "; distance " << Fixed(x.value("total_distance_m", 0.0), 1) << " m, overlap " << Fixed(x.value("overlap_m", 0.0), 1)
                << " m, path balance " << Fixed(x.value("path_balance", 0.0), 3) << ", loop closures " << Fixed(x.value("loop_closures_inter", 0.0), 0)
                << " inter / " << Fixed(x.value("loop_closures_intra", 0.0), 0) << " intra\n";
      std::vector<std::vector<std::string>> rob = {{"ROBOT", "DISTANCE", "OVERLAP", "ATE (ESTIMATE)", "ATE (ODOMETRY)"}};
      const json robots = x.value("robots", json::object());
      for (const auto& item : robots.items()) {
        const json& r = item.value();  // not a structured binding: the lambda captures it
        auto m_or = [&](const char* k) { return r.contains(k) ? Fixed(r[k].get<double>(), 3) + " m" : std::string("-"); };
        rob.push_back({item.key(), Fixed(r.value("distance_m", 0.0), 1) + " m", Fixed(r.value("overlap_m", 0.0), 1) + " m", m_or("ate_m"), m_or("ate_odom_m")});
      }
      PrintTable(rob);
    }
    if (m.contains("services")) {
      std::vector<std::vector<std::string>> svc = {{"SERVICE", "TOPICS WRITTEN", "MESSAGES", "BYTES"}};
      for (const auto& [name, v] : m["services"].items()) {
        std::uint64_t msgs = 0;
        double bytes = 0;
        int topics = 0;
        const json written = v.value("written", json::object());
        for (const auto& [topic, w] : written.items()) {
          ++topics;
          msgs += w.value("messages", 0ull);
          bytes += w.value("bytes", 0.0);
        }
        svc.push_back({name, std::to_string(topics), std::to_string(msgs), Bytes(bytes)});
      }
      std::cout << "\nmesh traffic written per service (all topics, DDS payload):\n";
      PrintTable(svc);
    }
  }
  if (s.contains("files") && !s["files"].empty()) {
    std::cout << "\nfiles:\n";
    for (const auto& f : s["files"]) std::cout << "  " << f.get<std::string>() << "\n";
  }
}

struct RunFlags {
  std::string file;
  int robots = 0;
  std::string world, size, out;
  std::int64_t seed = -1;
  double duration = 0, speed = 0;
  bool realtime = false, json_out = false, unknown_starts = false;
  double delay_s = -1, jitter_s = -1, bandwidth_mbps = -1, loss = -1, range_m = -1;
  std::vector<std::string> faults;
};

void Run(Context& ctx, const RunFlags& f) {
  orchestration::MissionSpec m;
  if (!f.file.empty()) {
    auto loaded = orchestration::LoadMission(f.file);
    if (!loaded) throw Failure(loaded.error(), 2);
    m = std::move(*loaded);
  } else {
    m = orchestration::DefaultMission(f.robots > 0 ? f.robots : 3);
    m.time.limit_s = 60;
  }
  if (f.robots > 0 && !f.file.empty()) m.robots = orchestration::DefaultMission(f.robots).robots;
  if (!f.world.empty()) m.world.name = f.world;
  if (!f.size.empty()) m.world.size = f.size;
  if (f.seed >= 0) m.seed = m.world.seed = static_cast<std::uint64_t>(f.seed);
  if (f.duration > 0) m.time.limit_s = f.duration;
  if (f.realtime) m.time.lockstep = false;
  if (f.unknown_starts) m.known_starts = false;
  if (f.speed > 0) m.time.speed = f.speed;
  if (f.delay_s >= 0) m.radio.delay_s = f.delay_s;
  if (f.jitter_s >= 0) m.radio.jitter_s = f.jitter_s;
  if (f.bandwidth_mbps >= 0) m.radio.bandwidth_bps = f.bandwidth_mbps * 1e6;
  if (f.loss >= 0) m.radio.loss = f.loss;
  if (f.range_m >= 0) m.radio.range_m = f.range_m;
  if (!f.out.empty()) m.out_dir = f.out;
  for (const auto& spec : f.faults) {
    auto fault = orchestration::ParseFault(spec);
    if (!fault) throw Failure("--fault: " + fault.error(), 2);
    m.faults.push_back(*fault);
  }
  if (auto ok = orchestration::Validate(m); !ok) throw Failure("mission: " + ok.error(), 2);

  std::atomic<bool> interrupt{false};
  ctx.signals().OnSignal([&](int) { interrupt = true; });
  const bool tty = isatty(STDOUT_FILENO);
  auto last_line = std::chrono::steady_clock::now() - std::chrono::hours(1);
  orchestration::RunOptions options;
  options.bin_dir = BinDir();
  options.interrupt = &interrupt;
  options.on_progress = [&](const orchestration::Progress& p) {
    const auto now = std::chrono::steady_clock::now();
    if (!tty && now - last_line < std::chrono::seconds(5)) return;
    last_line = now;
    char line[256];
    std::snprintf(line, sizeof(line), "[%-8s] tick %6llu  sim %7.1f / %.0f s  wall %6.1f s  processes %d/%d %s",
                  p.state.c_str(), static_cast<unsigned long long>(p.tick), p.sim_time_s, p.limit_s, p.wall_time_s,
                  p.processes_running, p.processes_total, p.note.c_str());
    if (tty) {
      std::printf("\r%-110s", line);
    } else {
      std::printf("%s\n", line);
    }
    std::fflush(stdout);
  };
  std::cout << "mission " << m.name << ": " << m.robots.size() << " robots, world " << m.world.name << "-" << m.world.size
            << ", " << (m.time.lockstep ? "lockstep" : "real time") << ", " << m.time.limit_s << " s, mesh tag '"
            << ctx.config().run_tag << "'" << std::endl;
  const orchestration::MissionResult r = orchestration::RunMission(m, ctx.domain(), options);
  if (tty) std::printf("\n");
  if (f.json_out) {
    std::cout << Dump(r.summary) << "\n";
  } else if (!r.summary.is_null()) {
    PrintReport(r.summary);
  }
  if (r.exit_code != 0) throw Failure("mission " + m.name + ": " + r.error, r.exit_code == 2 ? 2 : r.exit_code);
}

void Status(Context& ctx, bool as_json, int timeout_ms) {
  ctx.Resolve("mission", std::chrono::milliseconds(timeout_ms));
  mesh::RpcClient client(ctx.participant(), "mission");
  wire::Owned<cairn_mission_StatusRequest> req;
  wire::Owned<cairn_mission_StatusReply> rep;
  const mesh::Status st = client.Call("Status", *req, rep, std::chrono::milliseconds(timeout_ms));
  if (!st.ok()) throw Failure("mission.Status: " + st.ToString());
  json j = wire::ToJson(*rep);
  j.erase("header");
  if (as_json) {
    std::cout << Dump(j) << "\n";
    return;
  }
  std::cout << "mission " << j["mission"].get<std::string>() << ": " << j["state"].get<std::string>() << ", tick "
            << j["tick"] << ", sim " << Fixed(j["sim_time_s"].get<double>(), 1) << " / "
            << Fixed(j["time_limit_s"].get<double>(), 0) << " s, wall " << Fixed(j["wall_time_s"].get<double>(), 1)
            << " s\nresults: " << j["out_dir"].get<std::string>() << "\n\n";
  std::vector<std::vector<std::string>> rows = {{"PROCESS", "PID", "STATE", "RESTARTS", "LOG"}};
  for (const auto& p : j["processes"]) {
    rows.push_back({p["name"], std::to_string(p["pid"].get<int>()), p["state"], std::to_string(p["restarts"].get<int>()), p["log"]});
  }
  PrintTable(rows);
}

void Stop(Context& ctx, const std::string& reason, int timeout_ms) {
  ctx.Resolve("mission", std::chrono::milliseconds(timeout_ms));
  mesh::RpcClient client(ctx.participant(), "mission");
  wire::Owned<cairn_mission_StopRequest> req;
  wire::SetString(req->reason, reason);
  wire::Owned<cairn_mission_StopReply> rep;
  const mesh::Status st = client.Call("Stop", *req, rep, std::chrono::milliseconds(timeout_ms));
  if (!st.ok()) throw Failure("mission.Stop: " + st.ToString());
  std::cout << "stop requested; the mission writes its results and shuts down\n";
}

void Report(const std::string& dir, bool as_json) {
  const fs::path summary = fs::path(dir) / "summary.json";
  std::ifstream in(summary);
  if (!in) throw Failure(summary.string() + ": cannot open (is " + dir + " a mission results directory?)", 2);
  json s = json::parse(in, nullptr, false);
  if (s.is_discarded()) throw Failure(summary.string() + ": not valid JSON", 2);
  if (as_json) {
    std::cout << Dump(s) << "\n";
  } else {
    PrintReport(s);
  }
}

}  // namespace

void AddMissionCommands(CLI::App& app, Context& ctx) {
  auto* mission = app.add_subcommand("mission", "run and control missions");
  mission->require_subcommand(1);

  static RunFlags f;
  auto* run = mission->add_subcommand("run", "run a mission (a file, or the default: 3 robots, urban S, lockstep)");
  run->add_option("FILE", f.file, "mission file (YAML); flags below override it")->check(CLI::ExistingFile);
  run->add_option("--robots", f.robots, "number of robots (r1..rN)")->check(CLI::Range(1, 16));
  run->add_option("--world", f.world, "world name");
  run->add_option("--size", f.size, "world size: S, M or L");
  run->add_option("--seed", f.seed, "mission and world seed")->check(CLI::NonNegativeNumber);
  run->add_option("--duration", f.duration, "sim time limit [s] (default 60 without a file)")->check(CLI::PositiveNumber);
  run->add_flag("--realtime", f.realtime, "real-time clock instead of lockstep");
  run->add_flag("--unknown-starts", f.unknown_starts, "robots do not know their relative start poses: loop closures tie their frames");
  run->add_option("--speed", f.speed, "real-time factor")->check(CLI::PositiveNumber);
  run->add_option("--delay-s", f.delay_s, "radio delay [s]")->check(CLI::NonNegativeNumber);
  run->add_option("--jitter-s", f.jitter_s, "radio delay jitter [s]")->check(CLI::NonNegativeNumber);
  run->add_option("--bandwidth-mbps", f.bandwidth_mbps, "radio bandwidth cap per link [Mbit/s]")->check(CLI::NonNegativeNumber);
  run->add_option("--loss", f.loss, "radio loss probability")->check(CLI::Range(0.0, 1.0));
  run->add_option("--range-m", f.range_m, "radio range [m]")->check(CLI::NonNegativeNumber);
  run->add_option("--out", f.out, "results directory (default results/<name>-<time>)");
  run->add_option("--fault", f.faults,
                  "inject a fault, KIND:TARGET@T[+D] in sim seconds (repeatable): kill:r2/mapping@25 (SIGKILL), stop:r1/allocator@10+5 "
                  "(SIGSTOP, SIGCONT after D)");
  run->add_flag("--json", f.json_out, "print the summary as JSON");
  run->callback([&ctx] { Run(ctx, f); });

  static bool status_json = false;
  static int timeout_ms = 3000;
  auto* status = mission->add_subcommand("status", "state of the running mission (on this mesh tag)");
  status->add_flag("--json", status_json, "machine-readable output");
  status->add_option("--timeout-ms", timeout_ms, "how long to look for it")->capture_default_str();
  status->callback([&ctx] { Status(ctx, status_json, timeout_ms); });

  static std::string reason = "stopped from the CLI";
  auto* stop = mission->add_subcommand("stop", "stop the running mission; it still writes its results");
  stop->add_option("--reason", reason, "recorded in the results")->capture_default_str();
  stop->add_option("--timeout-ms", timeout_ms, "how long to look for it")->capture_default_str();
  stop->callback([&ctx] { Stop(ctx, reason, timeout_ms); });

  static std::string dir;
  static bool report_json = false;
  auto* report = mission->add_subcommand("report", "print the results of a finished mission");
  report->add_option("DIR", dir, "results directory")->required();
  report->add_flag("--json", report_json, "the summary as JSON");
  report->callback([] { Report(dir, report_json); });
}

}  // namespace cairn::cli
