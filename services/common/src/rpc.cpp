#include "cairn/mesh/rpc.hpp"

#include <cstring>
#include <random>
#include <stdexcept>

#include "cairn/mesh/names.hpp"
#include "cairn/wire/sample.hpp"

namespace cairn::mesh {
namespace {

using Steady = std::chrono::steady_clock;

constexpr std::chrono::milliseconds kSlice(50);
constexpr std::chrono::milliseconds kFirstRetry(100);
constexpr std::chrono::milliseconds kMaxRetry(1000);
constexpr std::chrono::seconds kRememberReplies(2);  // after the call's deadline
constexpr std::size_t kMaxRemembered = 100000;

const cairn_rpc_RequestHeader& RequestHeaderOf(const void* request) {
  return *static_cast<const cairn_rpc_RequestHeader*>(request);
}
cairn_rpc_ReplyHeader& ReplyHeaderOf(void* reply) { return *static_cast<cairn_rpc_ReplyHeader*>(reply); }

void RequireHeader(const wire::StructInfo& type, const wire::StructInfo& header, const char* role) {
  const auto fields = type.Fields();
  if (fields.empty() || std::string_view(fields[0].name) != "header" || fields[0].offset != 0 ||
      fields[0].type.structure != &header) {
    throw std::invalid_argument(std::string(type.name) + " cannot be an RPC " + role + ": its first field must be '" +
                                header.name + " header'");
  }
}

bool IsBuiltin(std::string_view name) { return name == "Health" || name == "Describe" || name == "Metrics"; }

}  // namespace

const char* ToString(StatusCode code) {
  switch (code) {
    case StatusCode::kOk: return "OK";
    case StatusCode::kInvalidArgument: return "INVALID_ARGUMENT";
    case StatusCode::kNotFound: return "NOT_FOUND";
    case StatusCode::kDeadlineExceeded: return "DEADLINE_EXCEEDED";
    case StatusCode::kUnavailable: return "UNAVAILABLE";
    case StatusCode::kInternal: return "INTERNAL";
  }
  return "UNKNOWN";
}

std::string Status::ToString() const {
  std::string s = mesh::ToString(code);
  if (!message.empty()) s += ": " + message;
  return s;
}

std::string RequestTopic(std::string_view instance, std::string_view method) {
  return "rq/" + std::string(instance) + "/" + std::string(method);
}
std::string ReplyTopic(std::string_view instance, std::string_view method) {
  return "rr/" + std::string(instance) + "/" + std::string(method);
}

// ------------------------------------------------------------------------------------------------
// Server

struct RpcServer::Method {
  std::string name;
  const wire::StructInfo* request;
  const wire::StructInfo* reply;
  RawHandler handler;
  bool inline_handler = false;
  std::unique_ptr<RawReader> reader;
  std::unique_ptr<RawWriter> writer;
  std::atomic<std::uint64_t> requests{0};
  std::atomic<std::uint64_t> errors{0};
  std::atomic<std::uint64_t> handler_ns{0};
};

struct RpcServer::Job {
  Method* method;
  wire::DynamicSample request;
  Steady::time_point deadline;
};

namespace {
RpcServer::Steady::time_point DeadlineOf(const cairn_rpc_RequestHeader& h, RpcServer::Steady::time_point arrival) {
  if (h.timeout_ns <= 0) return RpcServer::Steady::time_point::max();
  const auto room = RpcServer::Steady::time_point::max() - arrival;
  const auto timeout = std::chrono::nanoseconds(h.timeout_ns);
  return timeout >= room ? RpcServer::Steady::time_point::max() : arrival + std::chrono::duration_cast<RpcServer::Steady::duration>(timeout);
}
}  // namespace

RpcServer::RpcServer(Participant& participant, ServiceIdentity identity, Options options)
    : participant_(participant), identity_(std::move(identity)), options_(options) {
  if (auto ok = ValidateServiceName(identity_.service); !ok) throw std::invalid_argument(ok.error());
  if (!identity_.robot.empty()) {
    if (auto ok = ValidateRobotId(identity_.robot); !ok) throw std::invalid_argument(ok.error());
  }
  auto builtin = [this](const char* name, const wire::StructInfo& req, const wire::StructInfo& rep) {
    AddRaw(name, req, rep, [this, n = std::string(name)](const void* q, void* r) { return Builtin(n, q, r); });
    methods_.back()->inline_handler = true;
  };
  builtin("Health", wire::Reflect<cairn_rpc_HealthRequest>::Info(), wire::Reflect<cairn_rpc_HealthReply>::Info());
  builtin("Describe", wire::Reflect<cairn_rpc_DescribeRequest>::Info(), wire::Reflect<cairn_rpc_DescribeReply>::Info());
  builtin("Metrics", wire::Reflect<cairn_rpc_MetricsRequest>::Info(), wire::Reflect<cairn_rpc_MetricsReply>::Info());
}

RpcServer::~RpcServer() { Stop(); }

void RpcServer::AddRaw(std::string name, const wire::StructInfo& request, const wire::StructInfo& reply,
                       RawHandler handler) {
  if (dispatcher_.joinable()) throw std::logic_error("RpcServer::AddRaw(" + name + ") after Start()");
  RequireHeader(request, wire::Reflect<cairn_rpc_RequestHeader>::Info(), "request");
  RequireHeader(reply, wire::Reflect<cairn_rpc_ReplyHeader>::Info(), "reply");
  for (const auto& m : methods_) {
    if (m->name == name) throw std::invalid_argument("method " + name + " registered twice");
  }
  auto m = std::make_unique<Method>();
  m->name = std::move(name);
  m->request = &request;
  m->reply = &reply;
  m->handler = std::move(handler);
  m->inline_handler = options_.workers == 0 && !options_.executor;
  methods_.push_back(std::move(m));
}

void RpcServer::SetState(std::string state) {
  std::lock_guard lock(state_mutex_);
  state_ = std::move(state);
}

std::vector<MethodSpec> RpcServer::Methods() const {
  std::vector<MethodSpec> out;
  for (const auto& m : methods_) out.push_back({m->name, m->request, m->reply});
  return out;
}

void RpcServer::Start() {
  if (dispatcher_.joinable()) return;
  const std::string instance = identity_.instance();
  waitset_ = Check(dds_create_waitset(participant_.handle()), "dds_create_waitset(rpc server)");
  guard_ = Check(dds_create_guardcondition(participant_.handle()), "dds_create_guardcondition(rpc server)");
  Check(dds_waitset_attach(waitset_, guard_, -1), "dds_waitset_attach(guard)");
  for (std::size_t i = 0; i < methods_.size(); ++i) {
    Method& m = *methods_[i];
    m.writer = std::make_unique<RawWriter>(participant_, ReplyTopic(instance, m.name), *m.reply, QosProfile::kEvent);
    m.reader = std::make_unique<RawReader>(participant_, RequestTopic(instance, m.name), *m.request, QosProfile::kEvent);
    Check(dds_waitset_attach(waitset_, m.reader->read_condition(), static_cast<dds_attach_t>(i)),
          "dds_waitset_attach(" + m.reader->topic() + ")");
  }
  started_ = Steady::now();
  stopping_ = false;
  if (!options_.executor) {
    for (unsigned i = 0; i < options_.workers; ++i) workers_.emplace_back([this] { WorkerLoop(); });
  }
  dispatcher_ = std::thread([this] { DispatchLoop(); });
}

void RpcServer::Stop() {
  if (!dispatcher_.joinable()) return;
  {
    std::lock_guard lock(jobs_mutex_);  // a worker between its predicate and its wait must not miss it
    stopping_ = true;
  }
  dds_set_guardcondition(guard_, true);
  dispatcher_.join();
  jobs_cv_.notify_all();
  {
    std::lock_guard lock(gate_->mutex);  // waits for an executor-run handler in progress
    gate_->open = false;
  }
  for (auto& w : workers_) w.join();
  workers_.clear();
  {
    std::lock_guard lock(jobs_mutex_);
    jobs_.clear();
  }
  for (auto& m : methods_) {
    m->reader.reset();
    m->writer.reset();
  }
  dds_delete(guard_);
  dds_delete(waitset_);
}

void RpcServer::DispatchLoop() {
  while (!stopping_) {
    dds_attach_t triggered[32];
    const dds_return_t n = dds_waitset_wait(waitset_, triggered, 32, DDS_SECS(1));
    if (n < 0 || stopping_) break;
    for (dds_return_t i = 0; i < std::min<dds_return_t>(n, 32); ++i) {
      if (triggered[i] < 0) continue;  // the guard
      Method& m = *methods_[static_cast<std::size_t>(triggered[i])];
      for (;;) {
        wire::DynamicSample request(*m.request);
        if (!m.reader->TakeOne(request.data())) break;
        const auto deadline = DeadlineOf(RequestHeaderOf(request.data()), Steady::now());
        if (!FirstTime(m, RequestHeaderOf(request.data()), deadline)) continue;
        if (m.inline_handler) {
          Handle(m, request, deadline);
        } else if (options_.executor) {
          auto shared = std::make_shared<wire::DynamicSample>(std::move(request));
          options_.executor->Post([this, &m, shared, deadline, gate = gate_] {
            std::lock_guard lock(gate->mutex);
            if (gate->open) Handle(m, *shared, deadline);
          });
        } else {
          {
            std::lock_guard lock(jobs_mutex_);
            jobs_.push_back(std::make_unique<Job>(Job{&m, std::move(request), deadline}));
          }
          jobs_cv_.notify_one();
        }
      }
    }
  }
}

void RpcServer::Expire(Steady::time_point now) {
  // Amortised O(log n) per call: only what has expired is visited.
  while (!expiry_.empty() && (expiry_.begin()->first < now || expiry_.size() > kMaxRemembered)) {
    answered_.erase(expiry_.begin()->second);
    expiry_.erase(expiry_.begin());
  }
}

bool RpcServer::FirstTime(Method& m, const cairn_rpc_RequestHeader& h, Steady::time_point deadline) {
  if (h.client_id == 0) return true;  // rejected by Handle
  std::shared_ptr<wire::DynamicSample> cached;
  {
    std::lock_guard lock(answered_mutex_);
    const auto now = Steady::now();
    Expire(now);
    auto [it, inserted] = answered_.try_emplace({h.client_id, h.sequence_number}, nullptr);
    if (inserted) {
      // A retry cannot come after the client gave up; calls without a deadline are kept a while.
      const auto base = deadline == Steady::time_point::max() ? now + std::chrono::seconds(60) : deadline;
      expiry_.emplace(base + kRememberReplies, it->first);
      return true;
    }
    ++retries_;
    cached = it->second;
  }
  if (cached) (void)m.writer->Write(cached->data());
  return false;
}

void RpcServer::Remember(const cairn_rpc_RequestHeader& h, std::shared_ptr<wire::DynamicSample> reply) {
  std::lock_guard lock(answered_mutex_);
  if (auto it = answered_.find({h.client_id, h.sequence_number}); it != answered_.end()) it->second = std::move(reply);
}

void RpcServer::WorkerLoop() {
  for (;;) {
    std::unique_ptr<Job> job;
    {
      std::unique_lock lock(jobs_mutex_);
      jobs_cv_.wait(lock, [this] { return stopping_ || !jobs_.empty(); });
      if (stopping_) return;
      job = std::move(jobs_.front());
      jobs_.erase(jobs_.begin());
    }
    Handle(*job->method, job->request, job->deadline);
  }
}

void RpcServer::Handle(Method& m, wire::DynamicSample& request, Steady::time_point deadline) {
  const cairn_rpc_RequestHeader& rq = RequestHeaderOf(request.data());
  auto shared_reply = std::make_shared<wire::DynamicSample>(*m.reply);
  wire::DynamicSample& reply = *shared_reply;
  Status status;
  const auto begin = Steady::now();
  if (rq.client_id == 0) {
    status = Status::InvalidArgument("header.client_id must not be 0");
  } else if (Steady::now() > deadline) {
    status = Status::DeadlineExceeded("the deadline passed before " + m.name + " was served");
  } else {
    try {
      status = m.handler(request.data(), reply.data());
    } catch (const std::exception& e) {
      status = Status::Internal(m.name + " failed: " + e.what());
    }
  }
  m.handler_ns += static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(Steady::now() - begin).count());
  if (!status.ok()) {
    reply.Clear();  // an error carries no half-filled answer
    ++m.errors;
  }
  cairn_rpc_ReplyHeader& rp = ReplyHeaderOf(reply.data());
  rp.client_id = rq.client_id;
  rp.sequence_number = rq.sequence_number;
  rp.timeout_ns = rq.timeout_ns;
  rp.status = static_cast<cairn_rpc_StatusCode>(status.code);
  wire::SetString(rp.message, status.message);
  ++m.requests;
  ++served_;
  (void)m.writer->Write(reply.data());  // a client that left cannot be told; it times out
  if (rq.client_id != 0) Remember(rq, std::move(shared_reply));
}

Status RpcServer::Builtin(const std::string& name, const void*, void* reply) {
  const std::string instance = identity_.instance();
  if (name == "Health") {
    auto& r = *static_cast<cairn_rpc_HealthReply*>(reply);
    wire::SetString(r.instance, instance);
    {
      std::lock_guard lock(state_mutex_);
      wire::SetString(r.state, state_);
    }
    r.uptime_s = std::chrono::duration<double>(Steady::now() - started_).count();
    r.requests_served = served_.load();
    return Status::Ok();
  }
  if (name == "Describe") {
    auto& r = *static_cast<cairn_rpc_DescribeReply*>(reply);
    wire::SetString(r.instance, instance);
    wire::SetString(r.service, identity_.service);
    wire::SetString(r.robot, identity_.robot);
    wire::SetString(r.version, identity_.version);
    auto out = wire::Resize(r.methods, static_cast<std::uint32_t>(methods_.size()));
    for (std::size_t i = 0; i < methods_.size(); ++i) {
      wire::SetString(out[i].name, methods_[i]->name);
      wire::SetString(out[i].request_type, methods_[i]->request->name);
      wire::SetString(out[i].reply_type, methods_[i]->reply->name);
    }
    return Status::Ok();
  }
  auto& r = *static_cast<cairn_rpc_MetricsReply*>(reply);
  std::vector<std::pair<std::string, double>> counters;
  for (const auto& m : methods_) {
    if (IsBuiltin(m->name)) continue;
    counters.emplace_back("rpc." + m->name + ".requests", static_cast<double>(m->requests.load()));
    counters.emplace_back("rpc." + m->name + ".errors", static_cast<double>(m->errors.load()));
    counters.emplace_back("rpc." + m->name + ".handler_s", static_cast<double>(m->handler_ns.load()) * 1e-9);
  }
  {
    std::lock_guard lock(answered_mutex_);
    counters.emplace_back("rpc.retries_received", static_cast<double>(retries_));
  }
  if (counters_) {
    for (auto& c : counters_()) counters.push_back(std::move(c));
  }
  auto out = wire::Resize(r.counters, static_cast<std::uint32_t>(counters.size()));
  for (std::size_t i = 0; i < counters.size(); ++i) {
    wire::SetString(out[i].name, counters[i].first);
    out[i].value = counters[i].second;
  }
  const auto traffic = participant_.traffic().ByTopic();
  auto written = wire::Resize(r.written, static_cast<std::uint32_t>(traffic.size()));
  for (std::size_t i = 0; i < traffic.size(); ++i) {
    wire::SetString(written[i].topic, traffic[i].topic);
    wire::SetString(written[i].type_name, traffic[i].type_name);
    written[i].messages = traffic[i].messages;
    written[i].bytes = traffic[i].bytes;
  }
  return Status::Ok();
}

// ------------------------------------------------------------------------------------------------
// Client

struct RpcClient::Endpoint {
  std::string method;
  const wire::StructInfo* request;
  const wire::StructInfo* reply;
  RawWriter writer;
  RawReader reader;
  Endpoint(Participant& p, const std::string& instance, std::string_view name, const wire::StructInfo& req,
           const wire::StructInfo& rep)
      : method(name),
        request(&req),
        reply(&rep),
        writer(p, RequestTopic(instance, name), req, QosProfile::kEvent),
        reader(p, ReplyTopic(instance, name), rep, QosProfile::kEvent) {}
  bool Matched() const { return writer.MatchedReaders() > 0 && reader.MatchedWriters() > 0; }
};

RpcClient::RpcClient(Participant& participant, std::string instance)
    : participant_(participant), instance_(std::move(instance)) {
  std::random_device rd;
  do {
    client_id_ = (std::uint64_t{rd()} << 32) ^ rd() ^
                 static_cast<std::uint64_t>(std::chrono::system_clock::now().time_since_epoch().count());
  } while (client_id_ == 0);
  waitset_ = Check(dds_create_waitset(participant.handle()), "dds_create_waitset(rpc client)");
}

RpcClient::~RpcClient() {
  std::lock_guard lock(endpoints_mutex_);
  endpoints_.clear();
  dds_delete(waitset_);
}

RpcClient::Endpoint& RpcClient::EndpointFor(std::string_view method, const wire::StructInfo& req,
                                            const wire::StructInfo& rep) {
  std::lock_guard lock(endpoints_mutex_);
  if (auto it = endpoints_.find(method); it != endpoints_.end()) {
    if (it->second->request != &req || it->second->reply != &rep) {
      throw std::invalid_argument("method " + std::string(method) + " of " + instance_ + " called with other types");
    }
    return *it->second;
  }
  auto ep = std::make_unique<Endpoint>(participant_, instance_, method, req, rep);
  Check(dds_waitset_attach(waitset_, ep->reader.read_condition(), ep->reader.read_condition()),
        "dds_waitset_attach(" + ep->reader.topic() + ")");
  Endpoint& ref = *ep;
  by_condition_[ep->reader.read_condition()] = ep.get();
  endpoints_.emplace(std::string(method), std::move(ep));
  return ref;
}

bool RpcClient::Connected(std::string_view method, const wire::StructInfo& req, const wire::StructInfo& rep) {
  return EndpointFor(method, req, rep).Matched();
}

void RpcClient::Poll(std::chrono::nanoseconds timeout) {
  dds_attach_t triggered[16];
  const dds_return_t n = dds_waitset_wait(waitset_, triggered, 16, timeout.count());
  for (dds_return_t i = 0; i < std::min<dds_return_t>(n, 16); ++i) {
    Endpoint* ep = nullptr;
    {
      std::lock_guard lock(endpoints_mutex_);
      auto it = by_condition_.find(static_cast<dds_entity_t>(triggered[i]));
      if (it != by_condition_.end()) ep = it->second;
    }
    if (!ep) continue;
    wire::DynamicSample reply(*ep->reply);
    while (ep->reader.TakeOne(reply.data())) {
      const cairn_rpc_ReplyHeader& h = ReplyHeaderOf(reply.data());
      if (h.client_id != client_id_) {
        reply.Clear();  // another client's answer
        continue;
      }
      std::lock_guard lock(mutex_);
      auto it = pending_.find(h.sequence_number);
      if (it == pending_.end() || it->second->done) {
        ++late_;
        reply.Clear();
        continue;
      }
      // Hand the decoded reply over by moving its bytes: ownership of its contents moves too.
      std::memcpy(it->second->reply, reply.data(), ep->reply->size);
      std::memset(reply.data(), 0, ep->reply->size);
      it->second->done = true;
      pending_.erase(it);
    }
  }
}

Status RpcClient::CallRaw(std::string_view method, const wire::StructInfo& request_type, void* request,
                          const wire::StructInfo& reply_type, void* reply, std::chrono::milliseconds timeout) {
  Endpoint& ep = EndpointFor(method, request_type, reply_type);
  const auto deadline = Steady::now() + timeout;
  const std::string what = instance_ + "." + std::string(method);
  // The request writer matching the server's reader is not enough: the server's reply writer
  // must also have matched our reader, or the answer would be lost.
  auto pause = std::chrono::microseconds(100);
  while (!ep.Matched()) {
    if (Steady::now() >= deadline) {
      return Status::Unavailable("no server for " + what + " within " + std::to_string(timeout.count()) + " ms");
    }
    std::this_thread::sleep_for(pause);
    pause = std::min(pause * 2, std::chrono::microseconds(5000));
  }
  auto& header = *static_cast<cairn_rpc_RequestHeader*>(request);
  header.client_id = client_id_;
  header.sequence_number = next_sequence_++;
  header.timeout_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - Steady::now()).count();
  const std::uint64_t seq = header.sequence_number;

  Pending pending{reply};
  {
    std::lock_guard lock(mutex_);
    pending_[seq] = &pending;
  }
  if (auto w = ep.writer.Write(request); !w) {
    std::lock_guard lock(mutex_);
    pending_.erase(seq);
    return Status::Unavailable(w.error());
  }

  auto retry_after = kFirstRetry;
  auto last_sent = Steady::now();
  std::unique_lock lock(mutex_);
  while (!pending.done) {
    const auto now = Steady::now();
    if (now - last_sent >= retry_after) {
      lock.unlock();
      header.timeout_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - now).count();
      (void)ep.writer.Write(request);  // same client id and sequence: answered once
      lock.lock();
      last_sent = now;
      retry_after = std::min(retry_after * 2, kMaxRetry);
      continue;
    }
    if (now >= deadline) {
      pending_.erase(seq);
      return Status::DeadlineExceeded("no reply from " + what + " within " + std::to_string(timeout.count()) + " ms");
    }
    const auto slice = std::min<Steady::duration>({deadline - now, kSlice, last_sent + retry_after - now});
    if (!reading_) {
      // Leader/follower: one waiting caller reads replies for everyone, so a lone call is woken
      // straight by DDS without a hand-off between threads.
      reading_ = true;
      lock.unlock();
      Poll(slice);
      lock.lock();
      reading_ = false;
      cv_.notify_all();
    } else {
      cv_.wait_for(lock, slice);
    }
    if (!pending.done && !ep.Matched()) {
      pending_.erase(seq);
      return Status::Unavailable("server of " + what + " went away");
    }
  }
  lock.unlock();
  const cairn_rpc_ReplyHeader& rh = ReplyHeaderOf(reply);
  return Status{static_cast<StatusCode>(rh.status), std::string(wire::View(rh.message))};
}

}  // namespace cairn::mesh
