// cairn-bench-mesh: the mesh against Cyclone's own ddsperf, side by side in one run on loopback.
//   RPC round trip (cairn-diag Echo, 64-byte payload) vs ddsperf ping/pong (64-byte samples);
//   1 MB PointCloud2 throughput (the mesh's bulk QoS) vs ddsperf pub/sub (1 MiB samples).
// Both use the same Cyclone configuration (loopback, 64 kB datagrams), each pair in its own
// processes. Prints a table with the ratios; --json writes them too.
#include <CLI/CLI.hpp>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>
#include <sstream>
#include <thread>

#include "cairn/diag.reflect.hpp"
#include "cairn/mesh/endpoint.hpp"
#include "cairn/mesh/rpc.hpp"
#include "cairn/mesh/shutdown.hpp"
#include "sensor_msgs/msg/PointCloud2.reflect.hpp"

extern char** environ;

namespace {

using namespace std::chrono_literals;
using Steady = std::chrono::steady_clock;
using nlohmann::json;

constexpr const char* kCloudTopic = "rt/bench/points";
constexpr std::uint32_t kCloudBytes = 1u << 20;

std::string SelfDir() {
  char self[4096];
  const ssize_t n = readlink("/proc/self/exe", self, sizeof(self) - 1);
  const std::string path(self, static_cast<std::size_t>(std::max<ssize_t>(n, 0)));
  return path.substr(0, path.find_last_of('/'));
}

// A child process whose stdout goes to a file; killed and reaped on destruction.
class Child {
 public:
  Child(const std::vector<std::string>& argv, const std::vector<std::string>& extra_env, const std::string& out) {
    std::vector<std::string> env_s;
    for (char** e = environ; *e; ++e) env_s.emplace_back(*e);
    env_s.insert(env_s.end(), extra_env.begin(), extra_env.end());
    std::vector<char*> env, args;
    for (auto& e : env_s) env.push_back(e.data());
    env.push_back(nullptr);
    std::vector<std::string> argv_s = argv;
    for (auto& a : argv_s) args.push_back(a.data());
    args.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    sigset_t none;
    sigemptyset(&none);
    posix_spawnattr_setsigmask(&attr, &none);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
    if (posix_spawnp(&pid_, args[0], &fa, &attr, args.data(), env.data()) != 0) {
      throw std::runtime_error("cannot start " + argv[0]);
    }
    posix_spawn_file_actions_destroy(&fa);
    posix_spawnattr_destroy(&attr);
  }
  ~Child() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      int st;
      for (int i = 0; i < 100 && waitpid(pid_, &st, WNOHANG) == 0; ++i) std::this_thread::sleep_for(20ms);
      kill(pid_, SIGKILL);
      waitpid(pid_, &st, 0);
    }
  }
  void Wait() {
    int st;
    waitpid(pid_, &st, 0);
    pid_ = -1;
  }

 private:
  pid_t pid_ = -1;
};

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double Percentile(std::vector<double>& sorted, double p) {
  if (sorted.empty()) return 0;
  return sorted[std::min(sorted.size() - 1, static_cast<std::size_t>(p * static_cast<double>(sorted.size())))];
}

struct Latency {
  double p50_us = 0, p99_us = 0;
  std::size_t samples = 0;
};

// ddsperf prints per second: "... size 64 mean Xus min Xus 50% Xus 90% Xus 99% Xus max Xus cnt N",
// where the figures are half the measured round trip (ddsperf.c: (tnow - source_timestamp) / 2).
// They are doubled here to compare round trip with round trip.
Latency ParseDdsperfPing(const std::string& text) {
  const std::regex re(R"(50% ([0-9.]+)us 90% [0-9.]+us 99% ([0-9.]+)us max [0-9.]+us cnt ([0-9]+))");
  std::vector<double> p50, p99;
  std::size_t count = 0;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator(); ++it) {
    p50.push_back(2 * std::stod((*it)[1]));
    p99.push_back(2 * std::stod((*it)[2]));
    count += std::stoul((*it)[3]);
  }
  if (p50.size() > 2) {  // the first second includes discovery
    p50.erase(p50.begin());
    p99.erase(p99.begin());
  }
  return {Median(p50), Median(p99), count};
}

// ddsperf sub prints per second: "... size N total T lost L delta D lost L rate R kS/s X Mb/s (...)".
double ParseDdsperfSubMBps(const std::string& text) {
  const std::regex re(R"(rate [0-9.]+ kS/s ([0-9.]+) Mb/s \()");
  std::vector<double> rates;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator(); ++it) {
    rates.push_back(std::stod((*it)[1]) / 8.0);  // Mbit/s -> MB/s
  }
  if (rates.size() > 3) rates = std::vector<double>(rates.begin() + 1, rates.end() - 1);  // partial seconds
  return Median(rates);
}

Latency CairnRpc(cairn::mesh::Domain& domain, const std::string& tag, const std::string& bin, int workers,
                 double seconds) {
  const std::string name = "bench_diag_" + std::to_string(workers);
  Child diag({bin + "/cairn-diag", "--name", name, "--workers", std::to_string(workers)}, {"CAIRN_RUN_TAG=" + tag},
             "/tmp/cairn-bench-diag.log");
  cairn::mesh::Participant p(domain, "bench-client");
  cairn::mesh::RpcClient client(p, name);
  cairn::wire::Owned<cairn_diag_EchoRequest> req;
  cairn::wire::Resize(req->payload, 64);
  auto call = [&] {
    cairn::wire::Owned<cairn_diag_EchoReply> rep;
    const auto st = client.Call("Echo", *req, rep, 10s);
    if (!st.ok()) throw std::runtime_error("Echo: " + st.ToString());
  };
  call();  // waits for the server
  for (int i = 0; i < 2000; ++i) call();
  std::vector<double> us;
  const auto end = Steady::now() + std::chrono::duration<double>(seconds);
  while (Steady::now() < end) {
    const auto t0 = Steady::now();
    call();
    us.push_back(std::chrono::duration<double, std::micro>(Steady::now() - t0).count());
  }
  std::sort(us.begin(), us.end());
  return {Percentile(us, 0.5), Percentile(us, 0.99), us.size()};
}

// Hidden mode: subscribe to the bench clouds and print MB/s once a second.
int CloudSub(double seconds) {
  auto config = cairn::mesh::MeshConfig::FromEnvironment();
  if (!config) return 2;
  cairn::mesh::Domain domain(*config);
  cairn::mesh::Participant p(domain, "bench-sub");
  cairn::mesh::Reader<sensor_msgs_msg_dds__PointCloud2_> reader(p, kCloudTopic, cairn::mesh::QosProfile::kBulk);
  dds_entity_t ws = dds_create_waitset(p.handle());
  dds_waitset_attach(ws, reader.read_condition(), 0);
  const auto end = Steady::now() + std::chrono::duration<double>(seconds);
  auto next = Steady::now() + 1s;
  double bytes = 0;
  while (Steady::now() < end) {
    dds_attach_t t;
    dds_waitset_wait(ws, &t, 1, DDS_MSECS(100));
    reader.Take([&](const sensor_msgs_msg_dds__PointCloud2_& c, const dds_sample_info_t&) { bytes += c.data._length; }, 16);
    if (Steady::now() >= next) {
      std::printf("rate %.3f MB/s\n", bytes / 1e6);
      std::fflush(stdout);
      bytes = 0;
      next += 1s;
    }
  }
  return 0;
}

double CairnCloud(cairn::mesh::Domain& domain, const std::string& tag, double seconds) {
  const std::string out = "/tmp/cairn-bench-sub.txt";
  Child sub({SelfDir() + "/cairn-bench-mesh", "--cloud-sub", std::to_string(seconds + 3)}, {"CAIRN_RUN_TAG=" + tag}, out);
  cairn::mesh::Participant p(domain, "bench-pub");
  cairn::mesh::Writer<sensor_msgs_msg_dds__PointCloud2_> writer(p, kCloudTopic, cairn::mesh::QosProfile::kBulk);
  if (!writer.WaitForReaders(1, 20s)) throw std::runtime_error("cloud subscriber did not match");
  std::this_thread::sleep_for(500ms);  // let the reader side match too
  cairn::wire::Owned<sensor_msgs_msg_dds__PointCloud2_> cloud;
  cairn::wire::SetString(cloud->header.frame_id, "bench");
  cloud->height = 1;
  cloud->width = kCloudBytes / 16;
  cloud->point_step = 16;
  cloud->row_step = kCloudBytes;
  cairn::wire::Resize(cloud->data, kCloudBytes);
  const auto end = Steady::now() + std::chrono::duration<double>(seconds + 1);
  while (Steady::now() < end) {
    if (auto r = writer.Write(*cloud); !r) std::this_thread::sleep_for(1ms);
  }
  sub.Wait();
  const std::regex re(R"(rate ([0-9.]+) MB/s)");
  const std::string text = Slurp(out);
  std::vector<double> rates;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator(); ++it) {
    rates.push_back(std::stod((*it)[1]));
  }
  if (rates.size() > 3) rates = std::vector<double>(rates.begin() + 1, rates.end() - 1);
  return Median(rates);
}

}  // namespace

int main(int argc, char** argv) {
  cairn::mesh::ShutdownSignals signals;
  CLI::App app{"cairn-bench-mesh: RPC round trip and cloud throughput of the mesh, side by side with ddsperf"};
  double seconds = 5;
  double sub_seconds = 0;
  std::string json_path;
  app.add_option("--seconds", seconds, "measuring time per case [s]")->capture_default_str()->check(CLI::Range(1.0, 600.0));
  app.add_option("--json", json_path, "also write the figures as JSON");
  app.add_option("--cloud-sub", sub_seconds, "(internal) run the cloud subscriber")->group("");
  CLI11_PARSE(app, argc, argv);
  if (sub_seconds > 0) return CloudSub(sub_seconds);

  try {
    std::random_device rd;
    const std::string tag = "bench-" + std::to_string(getpid()) + "-" + std::to_string(rd() % 10000);
    setenv("CAIRN_RUN_TAG", tag.c_str(), 1);
    auto config = cairn::mesh::MeshConfig::FromEnvironment();
    if (!config) throw std::runtime_error(config.error());
    const std::string xml_path = "/tmp/cairn-bench-" + tag + ".xml";
    std::ofstream(xml_path) << cairn::mesh::CycloneXml(*config);
    const std::vector<std::string> dds_env = {"CYCLONEDDS_URI=file://" + xml_path};
    const std::string bin = SelfDir();
    const std::string secs = std::to_string(static_cast<int>(seconds) + 1);
    cairn::mesh::Domain domain(*config);

    std::cerr << "ddsperf ping/pong ...\n";
    Latency dds_lat;
    {
      Child pong({"ddsperf", "-D", std::to_string(static_cast<int>(seconds) + 3), "pong", "waitset"}, dds_env, "/tmp/cairn-bench-pong.txt");
      Child ping({"ddsperf", "-D", secs, "ping", "size", "64", "waitset"}, dds_env, "/tmp/cairn-bench-ping.txt");
      ping.Wait();
      dds_lat = ParseDdsperfPing(Slurp("/tmp/cairn-bench-ping.txt"));
    }
    std::cerr << "cairn RPC (answered on the dispatch thread) ...\n";
    const Latency rpc0 = CairnRpc(domain, tag, bin, 0, seconds);
    std::cerr << "cairn RPC (one worker thread) ...\n";
    const Latency rpc1 = CairnRpc(domain, tag, bin, 1, seconds);
    // Throughput on this VM is bimodal from run to run (ddsperf: ~0.8 or ~2.9 kS/s of 1 MiB with
    // the same configuration): alternate the two three times and
    // keep each one's better run.
    double dds_mbps = 0, cairn_mbps = 0;
    for (int round = 0; round < 3; ++round) {
      std::cerr << "ddsperf pub/sub 1 MiB (round " << round + 1 << ") ...\n";
      {
        Child sub({"ddsperf", "-D", std::to_string(static_cast<int>(seconds) + 3), "sub", "waitset"}, dds_env, "/tmp/cairn-bench-ddssub.txt");
        std::this_thread::sleep_for(500ms);
        Child pub({"ddsperf", "-D", secs, "pub", "size", "1M"}, dds_env, "/tmp/cairn-bench-ddspub.txt");
        pub.Wait();
        std::this_thread::sleep_for(1500ms);
        dds_mbps = std::max(dds_mbps, ParseDdsperfSubMBps(Slurp("/tmp/cairn-bench-ddssub.txt")));
      }
      std::cerr << "cairn PointCloud2 1 MB (round " << round + 1 << ") ...\n";
      cairn_mbps = std::max(cairn_mbps, CairnCloud(domain, tag, seconds));
    }
    std::remove(xml_path.c_str());

    auto ratio = [](double a, double b) { return b > 0 ? a / b : 0.0; };
    std::printf("\n%-44s %10s %10s %8s\n", "round trip, loopback, same Cyclone config", "p50 [us]", "p99 [us]", "samples");
    std::printf("%-44s %10.1f %10.1f %8zu\n", "ddsperf ping/pong round trip, 64 B", dds_lat.p50_us, dds_lat.p99_us, dds_lat.samples);
    std::printf("%-44s %10.1f %10.1f %8zu\n", "cairn RPC Echo, 64 B, dispatch-thread handler", rpc0.p50_us, rpc0.p99_us, rpc0.samples);
    std::printf("%-44s %10.1f %10.1f %8zu\n", "cairn RPC Echo, 64 B, worker-thread handler", rpc1.p50_us, rpc1.p99_us, rpc1.samples);
    std::printf("  ratio p50 cairn/ddsperf: %.2fx (dispatch), %.2fx (worker)   goal <= 1.5x\n\n",
                ratio(rpc0.p50_us, dds_lat.p50_us), ratio(rpc1.p50_us, dds_lat.p50_us));
    std::printf("%-44s %10s\n", "1 MB samples, pub -> sub", "MB/s");
    std::printf("%-44s %10.1f\n", "ddsperf pub/sub (reliable keep-all)", dds_mbps);
    std::printf("%-44s %10.1f\n", "cairn PointCloud2, bulk QoS (keep-all, 16)", cairn_mbps);
    std::printf("  ratio cairn/ddsperf: %.2f   goal >= 0.5\n", ratio(cairn_mbps, dds_mbps));
    if (!json_path.empty()) {
      const json j = {{"ddsperf_roundtrip_p50_us", dds_lat.p50_us}, {"ddsperf_roundtrip_p99_us", dds_lat.p99_us},
                      {"rpc_dispatch_p50_us", rpc0.p50_us}, {"rpc_dispatch_p99_us", rpc0.p99_us},
                      {"rpc_worker_p50_us", rpc1.p50_us}, {"rpc_worker_p99_us", rpc1.p99_us},
                      {"rpc_p50_ratio", ratio(rpc0.p50_us, dds_lat.p50_us)},
                      {"ddsperf_1MB_MBps", dds_mbps}, {"cairn_1MB_MBps", cairn_mbps},
                      {"throughput_ratio", ratio(cairn_mbps, dds_mbps)}};
      std::ofstream(json_path) << j.dump(2) << "\n";
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "cairn-bench-mesh: " << e.what() << "\n";
    return 1;
  }
}
