// cairn call SERVICE METHOD --json '{...}' | --file F [--timeout-ms N]
// JSON in, JSON out; on the wire the request and reply stay the typed IDL messages.
#include <fstream>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cairn/mesh/rpc.hpp"
#include "cairn/wire/json.hpp"
#include "cairn/wire/sample.hpp"
#include "context.hpp"

namespace cairn::cli {
namespace {

using nlohmann::json;

json ReadRequest(const std::string& inline_json, const std::string& file) {
  if (!inline_json.empty() && !file.empty()) throw Failure("give the request with --json or --file, not both", 2);
  std::string text = inline_json;
  std::string origin = "--json";
  if (!file.empty()) {
    std::ifstream in(file == "-" ? "/dev/stdin" : file);
    if (!in) throw Failure("--file " + file + ": cannot open", 2);
    std::stringstream ss;
    ss << in.rdbuf();
    text = ss.str();
    origin = file;
  }
  if (text.empty()) return json::object();
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    throw Failure(origin + ": not valid JSON: " + e.what(), 2);
  }
}

void Call(Context& ctx, const std::string& service, const std::string& method, const std::string& inline_json,
          const std::string& file, int timeout_ms) {
  json request_json = ReadRequest(inline_json, file);
  if (request_json.is_object() && request_json.contains("header")) {
    throw Failure("the request must not set 'header': the client fills it in", 2);
  }
  const mesh::ServiceRecord record = ctx.Resolve(service, std::chrono::milliseconds(timeout_ms));
  const mesh::MethodSpec* spec = nullptr;
  for (const auto& m : record.methods) {
    if (m.name == method) spec = &m;
  }
  if (!spec) {
    std::string names;
    for (const auto& m : record.methods) names += (names.empty() ? "" : ", ") + m.name;
    throw Failure(record.instance + " has no method '" + method + "' (methods: " + names + ")", 2);
  }
  wire::DynamicSample request(*spec->request);
  if (auto r = wire::FromJson(*spec->request, request_json, request.data()); !r) {
    throw Failure("request for " + record.instance + "." + method + ": " + r.error(), 2);
  }
  wire::DynamicSample reply(*spec->reply);
  mesh::RpcClient client(ctx.participant(), record.instance);
  const mesh::Status st = client.CallRaw(method, *spec->request, request.data(), *spec->reply, reply.data(),
                                         std::chrono::milliseconds(timeout_ms));
  if (!st.ok()) throw Failure(record.instance + "." + method + ": " + st.ToString());
  json out = wire::ToJson(*spec->reply, reply.data());
  out.erase("header");
  std::cout << Dump(out) << "\n";
}

}  // namespace

void AddCallCommand(CLI::App& app, Context& ctx) {
  auto* call = app.add_subcommand("call", "call a service method with a JSON request; prints the JSON reply");
  static std::string service, method, inline_json, file;
  static int timeout_ms = 5000;
  call->add_option("SERVICE", service, "instance (r1/allocator) or service name")->required();
  call->add_option("METHOD", method, "method name (see `cairn services describe`)")->required();
  call->add_option("--json", inline_json, "the request as JSON (fields left out are zero)");
  call->add_option("--file", file, "read the request from a JSON file ('-' for stdin)");
  call->add_option("--timeout-ms", timeout_ms, "deadline of the call")->capture_default_str()->check(CLI::Range(1, 3600000));
  call->callback([&ctx] { Call(ctx, service, method, inline_json, file, timeout_ms); });
}

}  // namespace cairn::cli
