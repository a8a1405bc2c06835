// cairn topics list | echo TOPIC [--once] | hz TOPIC
#include <cmath>
#include <iostream>
#include <numeric>

#include <nlohmann/json.hpp>

#include "cairn/mesh/endpoint.hpp"
#include "cairn/mesh/graph.hpp"
#include "cairn/wire/cdr.hpp"
#include "cairn/wire/json.hpp"
#include "context.hpp"
#include "dds/ddsi/ddsi_serdata.h"

namespace cairn::cli {
namespace {

using nlohmann::json;
using Steady = std::chrono::steady_clock;

mesh::TopicEndpoints FindTopic(Context& ctx, const std::string& topic, int wait_ms) {
  const auto end = Steady::now() + std::chrono::milliseconds(wait_ms);
  for (;;) {
    for (const auto& t : mesh::DiscoverTopics(ctx.participant(), std::chrono::milliseconds(200))) {
      if (t.name == topic && t.writers > 0) return t;
    }
    if (Steady::now() >= end || ctx.interrupted()) break;
  }
  throw Failure("no writer on topic '" + topic + "' (see `cairn topics list`)");
}

const wire::StructInfo& TypeOf(const mesh::TopicEndpoints& t) {
  const wire::StructInfo* type = wire::FindType(t.type_name);
  if (!type) throw Failure("topic " + t.name + " has type " + t.type_name + ", which this cairn does not know");
  return *type;
}

void List(Context& ctx, int wait_ms, bool as_json) {
  const auto topics = mesh::DiscoverTopics(ctx.participant(), std::chrono::milliseconds(wait_ms));
  if (as_json) {
    json out = json::array();
    for (const auto& t : topics) {
      out.push_back({{"topic", t.name}, {"type", t.type_name}, {"writers", t.writers}, {"readers", t.readers},
                     {"reliable", t.reliable}, {"transient_local", t.transient_local}});
    }
    std::cout << Dump(out) << "\n";
    return;
  }
  std::vector<std::vector<std::string>> rows = {{"TOPIC", "TYPE", "WRITERS", "READERS"}};
  for (const auto& t : topics) rows.push_back({t.name, t.type_name, std::to_string(t.writers), std::to_string(t.readers)});
  if (topics.empty()) {
    std::cout << "no topics on mesh tag '" << ctx.config().run_tag << "'\n";
  } else {
    PrintTable(rows);
  }
}

void Echo(Context& ctx, const std::string& topic, bool once, int count, int max_elements, int wait_ms) {
  const mesh::TopicEndpoints t = FindTopic(ctx, topic, wait_ms);
  const wire::StructInfo& type = TypeOf(t);
  mesh::RawReader reader(ctx.participant(), topic, type,
                         mesh::Qos::ReaderFor(t.reliable, t.transient_local, 100, wire::XcdrVersion(type)));
  const wire::JsonOptions options{.bytes_as_base64 = true, .max_elements = static_cast<std::uint32_t>(max_elements)};
  int printed = 0;
  const int limit = once ? 1 : count;
  while (!ctx.interrupted() && (limit <= 0 || printed < limit)) {
    reader.Take(
        [&](const void* sample, const dds_sample_info_t&) {
          if (!sample || (limit > 0 && printed >= limit)) return;
          std::cout << Dump(wire::ToJson(type, sample, options)) << "\n---" << std::endl;
          ++printed;
        },
        16);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

void Hz(Context& ctx, const std::string& topic, double duration_s, int window, int wait_ms) {
  const mesh::TopicEndpoints t = FindTopic(ctx, topic, wait_ms);
  const wire::StructInfo& type = TypeOf(t);
  mesh::RawReader reader(ctx.participant(), topic, type,
                         mesh::Qos::ReaderFor(t.reliable, false, 1000, wire::XcdrVersion(type)));
  std::vector<double> stamps;  // arrival times [s]
  std::vector<double> sizes;   // [bytes]
  const auto start = Steady::now();
  auto next_report = start + std::chrono::seconds(1);
  while (!ctx.interrupted()) {
    ddsi_serdata* sd[32];
    dds_sample_info_t info[32];
    const dds_return_t n = dds_takecdr(reader.handle(), sd, 32, info, DDS_ANY_STATE);
    const double now = std::chrono::duration<double>(Steady::now() - start).count();
    for (dds_return_t i = 0; i < n; ++i) {
      if (info[i].valid_data) {
        stamps.push_back(now);
        sizes.push_back(ddsi_serdata_size(sd[i]));
      }
      ddsi_serdata_unref(sd[i]);
    }
    if (static_cast<int>(stamps.size()) > window) {
      stamps.erase(stamps.begin(), stamps.end() - window);
      sizes.erase(sizes.begin(), sizes.end() - window);
    }
    if (Steady::now() >= next_report) {
      next_report += std::chrono::seconds(1);
      if (stamps.size() < 2) {
        std::cout << "no new messages" << std::endl;
      } else {
        std::vector<double> gaps;
        for (std::size_t i = 1; i < stamps.size(); ++i) gaps.push_back(stamps[i] - stamps[i - 1]);
        const double mean = std::accumulate(gaps.begin(), gaps.end(), 0.0) / static_cast<double>(gaps.size());
        double var = 0;
        for (double g : gaps) var += (g - mean) * (g - mean);
        const double span = stamps.back() - stamps.front();
        const double bytes = std::accumulate(sizes.begin() + 1, sizes.end(), 0.0);
        std::printf("average rate: %.3f Hz  min: %.4fs max: %.4fs std dev: %.5fs  bandwidth: %.1f kB/s  window: %zu\n",
                    1.0 / mean, *std::min_element(gaps.begin(), gaps.end()), *std::max_element(gaps.begin(), gaps.end()),
                    std::sqrt(var / static_cast<double>(gaps.size())), span > 0 ? bytes / span / 1000.0 : 0.0, stamps.size());
        std::fflush(stdout);
      }
    }
    if (duration_s > 0 && std::chrono::duration<double>(Steady::now() - start).count() >= duration_s) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

}  // namespace

void AddTopicsCommands(CLI::App& app, Context& ctx) {
  auto* topics = app.add_subcommand("topics", "list, print and measure the topics on the mesh");
  topics->require_subcommand(1);

  static int list_wait_ms = 800;
  static bool list_json = false;
  auto* list = topics->add_subcommand("list", "topics with writers or readers, and their types");
  list->add_option("--wait-ms", list_wait_ms, "how long to listen to discovery")->capture_default_str()->check(CLI::Range(0, 60000));
  list->add_flag("--json", list_json, "machine-readable output");
  list->callback([&ctx] { List(ctx, list_wait_ms, list_json); });

  static std::string echo_topic;
  static bool once = false;
  static int count = 0, max_elements = 32, echo_wait_ms = 3000;
  auto* echo = topics->add_subcommand("echo", "print the messages of a topic as JSON");
  echo->add_option("TOPIC", echo_topic, "DDS topic name, e.g. rt/r1/odom")->required();
  echo->add_flag("--once", once, "print one message and exit");
  echo->add_option("--count", count, "exit after N messages (0: until Ctrl-C)")->check(CLI::NonNegativeNumber);
  echo->add_option("--max-elements", max_elements, "longer sequences print as their size (0: print all)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  echo->add_option("--wait-ms", echo_wait_ms, "how long to wait for a writer")->capture_default_str()->check(CLI::Range(0, 600000));
  echo->callback([&ctx] { Echo(ctx, echo_topic, once, count, max_elements, echo_wait_ms); });

  static std::string hz_topic;
  static double duration_s = 0;
  static int window = 100, hz_wait_ms = 3000;
  auto* hz = topics->add_subcommand("hz", "rate and bandwidth of a topic, once a second");
  hz->add_option("TOPIC", hz_topic, "DDS topic name")->required();
  hz->add_option("--duration", duration_s, "stop after S seconds (0: until Ctrl-C)")->check(CLI::NonNegativeNumber);
  hz->add_option("--window", window, "messages in the moving window")->capture_default_str()->check(CLI::Range(2, 100000));
  hz->add_option("--wait-ms", hz_wait_ms, "how long to wait for a writer")->capture_default_str()->check(CLI::Range(0, 600000));
  hz->callback([&ctx] { Hz(ctx, hz_topic, duration_s, window, hz_wait_ms); });
}

}  // namespace cairn::cli
