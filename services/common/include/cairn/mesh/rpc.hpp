// gRPC-like request/reply over DDS.
//
// Method M of service instance S: requests on "rq/S/M", replies on "rr/S/M", each typed by the IDL
// (the request starts with cairn::rpc::RequestHeader, the reply with ReplyHeader). The client
// waits for a matched server before it sends, stamps {client_id, sequence_number, timeout_ns},
// and keeps only the replies addressed to it. Every server answers Health, Describe and Metrics.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "cairn/mesh/endpoint.hpp"
#include "cairn/mesh/executor.hpp"
#include "cairn/rpc.reflect.hpp"

namespace cairn::mesh {

enum class StatusCode : int {
  kOk = cairn_rpc_OK,
  kInvalidArgument = cairn_rpc_INVALID_ARGUMENT,
  kNotFound = cairn_rpc_NOT_FOUND,
  kDeadlineExceeded = cairn_rpc_DEADLINE_EXCEEDED,
  kUnavailable = cairn_rpc_UNAVAILABLE,
  kInternal = cairn_rpc_INTERNAL,
};

const char* ToString(StatusCode code);

struct Status {
  StatusCode code = StatusCode::kOk;
  std::string message;

  bool ok() const { return code == StatusCode::kOk; }
  static Status Ok() { return {}; }
  static Status InvalidArgument(std::string m) { return {StatusCode::kInvalidArgument, std::move(m)}; }
  static Status NotFound(std::string m) { return {StatusCode::kNotFound, std::move(m)}; }
  static Status DeadlineExceeded(std::string m) { return {StatusCode::kDeadlineExceeded, std::move(m)}; }
  static Status Unavailable(std::string m) { return {StatusCode::kUnavailable, std::move(m)}; }
  static Status Internal(std::string m) { return {StatusCode::kInternal, std::move(m)}; }
  /// "INVALID_ARGUMENT: robots[2]: unknown id"
  std::string ToString() const;
};

/// Who a service is. The instance name is "<robot>/<service>", or "<service>" for mission-wide ones.
struct ServiceIdentity {
  std::string service;
  std::string robot;
  std::string version;
  bool stateless = false;

  std::string instance() const { return robot.empty() ? service : robot + "/" + service; }
};

std::string RequestTopic(std::string_view instance, std::string_view method);
std::string ReplyTopic(std::string_view instance, std::string_view method);

struct MethodSpec {
  std::string name;
  const wire::StructInfo* request;
  const wire::StructInfo* reply;
};

class RpcServer {
 public:
  using Steady = std::chrono::steady_clock;
  struct Options {
    /// Threads that run handlers; 0 runs them on the dispatch thread (cheapest round trip).
    unsigned workers = 1;
    /// When set, handlers run on this executor's thread instead (services with state). Stop()
    /// waits for a handler in progress; handlers still queued are skipped.
    Executor* executor = nullptr;
  };
  /// Fills `reply` (zeroed, its header already echoed) from `request`.
  using RawHandler = std::function<Status(const void* request, void* reply)>;
  /// Service-specific counters for Metrics, called on the dispatch thread.
  using CounterSource = std::function<std::vector<std::pair<std::string, double>>()>;

  RpcServer(Participant& participant, ServiceIdentity identity, Options options);
  RpcServer(Participant& participant, ServiceIdentity identity) : RpcServer(participant, std::move(identity), Options()) {}
  ~RpcServer();
  RpcServer(const RpcServer&) = delete;
  RpcServer& operator=(const RpcServer&) = delete;

  template <wire::Reflected Req, wire::Reflected Rep>
  void Add(std::string method, std::function<Status(const Req&, Rep&)> handler) {
    AddRaw(std::move(method), wire::Reflect<Req>::Info(), wire::Reflect<Rep>::Info(),
           [h = std::move(handler)](const void* req, void* rep) {
             return h(*static_cast<const Req*>(req), *static_cast<Rep*>(rep));
           });
  }
  /// Registers a method before Start(). Request and reply types must begin with the RPC headers.
  void AddRaw(std::string method, const wire::StructInfo& request, const wire::StructInfo& reply, RawHandler handler);
  void SetCounterSource(CounterSource source) { counters_ = std::move(source); }
  /// What Health reports: "serving" by default.
  void SetState(std::string state);

  /// Creates the endpoints and begins serving.
  void Start();
  /// Stops serving; pending requests are dropped (their clients see the server go away).
  void Stop();

  const ServiceIdentity& identity() const { return identity_; }
  std::vector<MethodSpec> Methods() const;
  std::uint64_t requests_served() const { return served_.load(); }

 private:
  struct Method;
  struct Job;
  void DispatchLoop();
  void WorkerLoop();
  /// `deadline`: when the client gives up, on this host's steady clock (max: never).
  void Handle(Method& method, wire::DynamicSample& request, Steady::time_point deadline);
  /// False when (client, sequence) was seen before: a retry. A retry of a finished call gets its
  /// cached reply again; one of a call in progress is dropped (its reply is coming).
  bool FirstTime(Method& method, const cairn_rpc_RequestHeader& header, Steady::time_point deadline);
  void Remember(const cairn_rpc_RequestHeader& header, std::shared_ptr<wire::DynamicSample> reply);
  void Expire(Steady::time_point now);
  Status Builtin(const std::string& name, const void* request, void* reply);

  Participant& participant_;
  ServiceIdentity identity_;
  Options options_;
  std::vector<std::unique_ptr<Method>> methods_;
  CounterSource counters_;
  std::chrono::steady_clock::time_point started_;
  std::atomic<std::uint64_t> served_{0};
  std::mutex state_mutex_;
  std::string state_ = "serving";

  dds_entity_t waitset_ = 0;
  dds_entity_t guard_ = 0;
  std::atomic<bool> stopping_{false};
  std::thread dispatcher_;
  std::vector<std::thread> workers_;
  std::mutex jobs_mutex_;
  std::condition_variable jobs_cv_;
  std::vector<std::unique_ptr<Job>> jobs_;
  /// Handlers posted to an executor hold the gate while they run; Stop() closes it, so a handler
  /// that runs after Stop() (or after the server is gone) does nothing.
  struct Gate {
    std::mutex mutex;
    bool open = true;
  };
  std::shared_ptr<Gate> gate_ = std::make_shared<Gate>();

  // Calls seen, kept until their deadline has passed (a retry cannot come later than that).
  using CallKey = std::pair<std::uint64_t, std::uint64_t>;  // (client, sequence)
  std::mutex answered_mutex_;
  std::map<CallKey, std::shared_ptr<wire::DynamicSample>> answered_;  // reply; null while in progress
  std::multimap<Steady::time_point, CallKey> expiry_;                // forget after -> call
  std::uint64_t retries_ = 0;
};

class RpcClient {
 public:
  RpcClient(Participant& participant, std::string instance);
  ~RpcClient();
  RpcClient(const RpcClient&) = delete;
  RpcClient& operator=(const RpcClient&) = delete;

  /// Calls `method`: stamps the request's header, waits for a server (UNAVAILABLE if none within
  /// the timeout), then for the reply (DEADLINE_EXCEEDED). `reply` must be empty; on OK it holds
  /// the answer. Thread-safe: many calls may be in flight at once.
  ///
  /// DDS discovery is not symmetric: our writer can see the server's reader before that reader
  /// knows our writer, and a volatile reader never gets what was sent before it knew the writer.
  /// So an unanswered request is sent again (100 ms, then doubling up to 1 s); the server answers
  /// each (client, sequence) once and repeats its cached reply to a retry.
  Status CallRaw(std::string_view method, const wire::StructInfo& request_type, void* request,
                 const wire::StructInfo& reply_type, void* reply, std::chrono::milliseconds timeout);

  template <wire::Reflected Req, wire::Reflected Rep>
  Status Call(std::string_view method, Req& request, wire::Owned<Rep>& reply, std::chrono::milliseconds timeout) {
    return CallRaw(method, wire::Reflect<Req>::Info(), &request, wire::Reflect<Rep>::Info(), reply.get(), timeout);
  }

  /// True once some server of `method` is matched both ways.
  bool Connected(std::string_view method, const wire::StructInfo& request_type, const wire::StructInfo& reply_type);

  const std::string& instance() const { return instance_; }
  std::uint64_t client_id() const { return client_id_; }
  /// Replies that arrived after their call had given up.
  std::uint64_t late_replies() const { return late_.load(); }

 private:
  struct Endpoint;
  struct Pending {
    void* reply;
    bool done = false;
  };
  Endpoint& EndpointFor(std::string_view method, const wire::StructInfo& request_type, const wire::StructInfo& reply_type);
  void Poll(std::chrono::nanoseconds timeout);

  Participant& participant_;
  std::string instance_;
  std::uint64_t client_id_;
  std::atomic<std::uint64_t> next_sequence_{1};
  std::atomic<std::uint64_t> late_{0};
  dds_entity_t waitset_;

  std::mutex endpoints_mutex_;
  std::map<std::string, std::unique_ptr<Endpoint>, std::less<>> endpoints_;
  std::map<dds_entity_t, Endpoint*> by_condition_;

  std::mutex mutex_;  // pending_, reading_
  std::condition_variable cv_;
  std::map<std::uint64_t, Pending*> pending_;
  bool reading_ = false;
};

}  // namespace cairn::mesh
