// cairn services list | describe NAME
#include <iostream>

#include <nlohmann/json.hpp>

#include "cairn/mesh/rpc.hpp"
#include "cairn/wire/json.hpp"
#include "cairn/wire/sample.hpp"
#include "context.hpp"

namespace cairn::cli {
namespace {

using nlohmann::json;

json RecordJson(const mesh::ServiceRecord& r) {
  json methods = json::array();
  for (const auto& m : r.methods) {
    methods.push_back({{"name", m.name}, {"request_type", m.request->name}, {"reply_type", m.reply->name}});
  }
  const double age = std::chrono::duration<double>(std::chrono::steady_clock::now() - r.last_seen).count();
  return {{"instance", r.instance}, {"service", r.service}, {"robot", r.robot}, {"version", r.version},
          {"stateless", r.stateless}, {"pid", r.pid}, {"host", r.host}, {"heartbeat", r.heartbeat},
          {"last_heartbeat_s", age}, {"methods", methods}, {"unknown_methods", r.unknown_types}};
}

void List(Context& ctx, int wait_ms, bool as_json) {
  mesh::Directory dir(ctx.participant());
  // Transient-local announcements arrive right after discovery; wait out one heartbeat period
  // so that an instance caught between two heartbeats is not missed.
  std::this_thread::sleep_for(std::chrono::milliseconds(wait_ms));
  const auto live = dir.Live();
  if (as_json) {
    json out = json::array();
    for (const auto& r : live) out.push_back(RecordJson(r));
    std::cout << Dump(out) << "\n";
    return;
  }
  if (live.empty()) {
    std::cout << "no services on mesh tag '" << ctx.config().run_tag << "'\n";
    return;
  }
  std::vector<std::vector<std::string>> rows = {{"INSTANCE", "SERVICE", "ROBOT", "VERSION", "PID", "KIND", "METHODS"}};
  for (const auto& r : live) {
    std::string methods;
    for (const auto& m : r.methods) {
      if (m.name == "Health" || m.name == "Describe" || m.name == "Metrics") continue;
      methods += (methods.empty() ? "" : ",") + m.name;
    }
    rows.push_back({r.instance, r.service, r.robot.empty() ? "-" : r.robot, r.version, std::to_string(r.pid),
                    r.stateless ? "stateless" : "stateful", methods.empty() ? "-" : methods});
  }
  PrintTable(rows);
}

void Describe(Context& ctx, const std::string& name, int timeout_ms, bool as_json, bool schema) {
  const mesh::ServiceRecord record = ctx.Resolve(name, std::chrono::milliseconds(timeout_ms));
  mesh::RpcClient client(ctx.participant(), record.instance);
  wire::Owned<cairn_rpc_DescribeRequest> req;
  wire::Owned<cairn_rpc_DescribeReply> rep;
  const mesh::Status st = client.Call("Describe", *req, rep, std::chrono::milliseconds(timeout_ms));
  if (!st.ok()) throw Failure("describe " + record.instance + ": " + st.ToString());
  json out = wire::ToJson(*rep);
  out.erase("header");
  if (schema) {
    // A zero request per method: a template for `cairn call ... --json`.
    for (auto& m : out["methods"]) {
      if (const wire::StructInfo* t = wire::FindType(m["request_type"].get<std::string>())) {
        wire::DynamicSample empty(*t);
        json tmpl = wire::ToJson(*t, empty.data());
        tmpl.erase("header");
        m["request_template"] = tmpl;
      }
    }
  }
  if (as_json) {
    std::cout << Dump(out) << "\n";
    return;
  }
  std::cout << out["instance"].get<std::string>() << "  (service " << out["service"].get<std::string>()
            << ", version " << out["version"].get<std::string>() << ", " << (record.stateless ? "stateless" : "stateful")
            << ", pid " << record.pid << " on " << record.host << ")\n";
  std::vector<std::vector<std::string>> rows = {{"METHOD", "REQUEST", "REPLY"}};
  for (const auto& m : out["methods"]) {
    rows.push_back({m["name"].get<std::string>(), m["request_type"].get<std::string>(), m["reply_type"].get<std::string>()});
  }
  PrintTable(rows);
  if (schema) {
    for (const auto& m : out["methods"]) {
      if (m.contains("request_template")) std::cout << "\n" << m["name"].get<std::string>() << ": " << m["request_template"].dump() << "\n";
    }
  }
}

}  // namespace

void AddServicesCommands(CLI::App& app, Context& ctx) {
  auto* services = app.add_subcommand("services", "list and inspect the services on the mesh");
  services->require_subcommand(1);

  auto* list = services->add_subcommand("list", "the live service instances (from their heartbeats)");
  static int list_wait_ms = 1200;
  static bool list_json = false;
  list->add_option("--wait-ms", list_wait_ms, "how long to listen for announcements")->capture_default_str()->check(CLI::Range(0, 60000));
  list->add_flag("--json", list_json, "machine-readable output");
  list->callback([&ctx] { List(ctx, list_wait_ms, list_json); });

  auto* describe = services->add_subcommand("describe", "a service's methods and their request/reply types");
  static std::string name;
  static int timeout_ms = 3000;
  static bool describe_json = false;
  static bool schema = false;
  describe->add_option("NAME", name, "instance (r1/allocator) or service name")->required();
  describe->add_option("--timeout-ms", timeout_ms, "how long to wait for it")->capture_default_str()->check(CLI::Range(1, 600000));
  describe->add_flag("--json", describe_json, "machine-readable output");
  describe->add_flag("--schema", schema, "also print a request template per method");
  describe->callback([&ctx] { Describe(ctx, name, timeout_ms, describe_json, schema); });
}

}  // namespace cairn::cli
