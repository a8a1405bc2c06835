#include <gtest/gtest.h>

#include <signal.h>

#include <atomic>
#include <future>
#include <map>
#include <mutex>
#include <thread>

#include "cairn/diag.reflect.hpp"
#include "cairn/mesh/rpc.hpp"
#include "cairn/planning.reflect.hpp"
#include "support/mesh_env.hpp"
#include "support/process.hpp"

namespace cairn::mesh {
namespace {

using namespace std::chrono_literals;
using testing::TestDomain;
using testing::UniqueName;

using EchoReq = cairn_diag_EchoRequest;
using EchoRep = cairn_diag_EchoReply;

// A server with Echo (sleep / fail on request) and a validating Allocate, in its own participant.
class RpcTest : public ::testing::Test {
 protected:
  void StartServer(RpcServer::Options options = {}) {
    server_participant_ = std::make_unique<Participant>(TestDomain(), "server");
    server_ = std::make_unique<RpcServer>(*server_participant_, ServiceIdentity{service_, "", "1.0", true}, options);
    server_->Add<EchoReq, EchoRep>("Echo", [this](const EchoReq& q, EchoRep& r) {
      if (q.sleep_ms) std::this_thread::sleep_for(std::chrono::milliseconds(q.sleep_ms));
      if (q.fail_with != cairn_rpc_OK) return Status{static_cast<StatusCode>(q.fail_with), "asked to fail"};
      wire::Assign(r.payload, std::span<const std::uint8_t>(q.payload._buffer, q.payload._length));
      {
        std::lock_guard lock(mutex_);
        ++seen_[q.header.sequence_number];
      }
      return Status::Ok();
    });
    server_->Add<cairn_planning_AllocateRequest, cairn_planning_AllocateReply>(
        "Allocate", [](const cairn_planning_AllocateRequest& q, cairn_planning_AllocateReply&) {
          const std::size_t n = q.robots._length + q.task_count;
          if (q.cost._length != n * n) {
            return Status::InvalidArgument("cost: expected " + std::to_string(n * n) + " entries (" +
                                           std::to_string(n) + " nodes squared), got " + std::to_string(q.cost._length));
          }
          return Status::Ok();
        });
    server_->Add<EchoReq, EchoRep>("Throw", [](const EchoReq&, EchoRep&) -> Status { throw std::runtime_error("boom"); });
    server_->Start();
  }

  Status Echo(RpcClient& client, std::uint32_t sleep_ms, std::chrono::milliseconds timeout,
              cairn_rpc_StatusCode fail = cairn_rpc_OK) {
    wire::Owned<EchoReq> req;
    req->sleep_ms = sleep_ms;
    req->fail_with = fail;
    const std::uint8_t bytes[] = {1, 2, 3};
    wire::Assign(req->payload, std::span<const std::uint8_t>(bytes));
    wire::Owned<EchoRep> rep;
    Status st = client.Call("Echo", *req, rep, timeout);
    if (st.ok()) {
      EXPECT_EQ(rep->payload._length, 3u);
    }
    return st;
  }

  std::string service_ = UniqueName("svc");
  std::unique_ptr<Participant> server_participant_;
  std::unique_ptr<RpcServer> server_;
  std::mutex mutex_;
  std::map<std::uint64_t, int> seen_;
};

TEST_F(RpcTest, CallSucceedsAndEchoes) {
  StartServer();
  Participant cp(TestDomain(), "client");
  RpcClient client(cp, service_);
  EXPECT_TRUE(Echo(client, 0, 5s).ok());
}

TEST_F(RpcTest, HealthDescribeMetricsAreBuiltIn) {
  StartServer();
  Participant cp(TestDomain(), "client");
  RpcClient client(cp, service_);
  ASSERT_TRUE(Echo(client, 0, 5s).ok());

  wire::Owned<cairn_rpc_HealthRequest> hq;
  wire::Owned<cairn_rpc_HealthReply> hr;
  ASSERT_TRUE(client.Call("Health", *hq, hr, 5s).ok());
  EXPECT_EQ(wire::View(hr->instance), service_);
  EXPECT_EQ(wire::View(hr->state), "serving");
  EXPECT_GE(hr->requests_served, 1u);

  wire::Owned<cairn_rpc_DescribeRequest> dq;
  wire::Owned<cairn_rpc_DescribeReply> dr;
  ASSERT_TRUE(client.Call("Describe", *dq, dr, 5s).ok());
  std::map<std::string, std::string> methods;
  for (const auto& m : wire::Elements(dr->methods)) methods[std::string(wire::View(m.name))] = wire::View(m.request_type);
  EXPECT_EQ(methods["Echo"], "cairn::diag::EchoRequest");
  EXPECT_EQ(methods["Allocate"], "cairn::planning::AllocateRequest");
  EXPECT_EQ(methods["Health"], "cairn::rpc::HealthRequest");
  EXPECT_EQ(methods.count("Describe"), 1u);
  EXPECT_EQ(methods.count("Metrics"), 1u);

  wire::Owned<cairn_rpc_MetricsRequest> mq;
  wire::Owned<cairn_rpc_MetricsReply> mr;
  ASSERT_TRUE(client.Call("Metrics", *mq, mr, 5s).ok());
  double echo_requests = -1;
  for (const auto& c : wire::Elements(mr->counters)) {
    if (wire::View(c.name) == "rpc.Echo.requests") echo_requests = c.value;
  }
  EXPECT_EQ(echo_requests, 1.0);
  bool saw_reply_topic = false;
  for (const auto& t : wire::Elements(mr->written)) {
    if (wire::View(t.topic) == ReplyTopic(service_, "Echo")) saw_reply_topic = t.messages >= 1 && t.bytes > 0;
  }
  EXPECT_TRUE(saw_reply_topic);
}

TEST_F(RpcTest, MalformedRequestIsInvalidArgumentNamingTheField) {
  StartServer();
  Participant cp(TestDomain(), "client");
  RpcClient client(cp, service_);
  wire::Owned<cairn_planning_AllocateRequest> req;
  auto robots = wire::Resize(req->robots, 2);
  ASSERT_TRUE(wire::SetString(robots[0], "r1"));
  ASSERT_TRUE(wire::SetString(robots[1], "r2"));
  req->task_count = 3;
  wire::Resize(req->cost, 7);
  wire::Owned<cairn_planning_AllocateReply> rep;
  const Status st = client.Call("Allocate", *req, rep, 5s);
  EXPECT_EQ(st.code, StatusCode::kInvalidArgument);
  EXPECT_EQ(st.message, "cost: expected 25 entries (5 nodes squared), got 7");
}

TEST_F(RpcTest, RequestWithoutClientIdIsRejected) {
  StartServer();
  Participant cp(TestDomain(), "raw");
  Writer<EchoReq> writer(cp, RequestTopic(service_, "Echo"), QosProfile::kEvent);
  Reader<EchoRep> reader(cp, ReplyTopic(service_, "Echo"), QosProfile::kEvent);
  ASSERT_TRUE(writer.WaitForReaders(1, 5s));
  ASSERT_TRUE(reader.WaitForWriters(1, 5s));
  wire::Owned<EchoReq> req;  // client_id 0
  ASSERT_TRUE(writer.Write(*req).ok());
  std::string message;
  int status = -1;
  for (int i = 0; i < 500 && status < 0; ++i) {
    reader.Take([&](const EchoRep& r, const dds_sample_info_t&) {
      status = r.header.status;
      message = wire::View(r.header.message);
    });
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_EQ(status, cairn_rpc_INVALID_ARGUMENT);
  EXPECT_EQ(message, "header.client_id must not be 0");
}

TEST_F(RpcTest, SlowServerGivesDeadlineExceeded) {
  StartServer();
  Participant cp(TestDomain(), "client");
  RpcClient client(cp, service_);
  ASSERT_TRUE(Echo(client, 0, 5s).ok());  // connected
  const Status st = Echo(client, 1500, 200ms);
  EXPECT_EQ(st.code, StatusCode::kDeadlineExceeded) << st.ToString();
  // The late answer is dropped, and the client keeps working.
  std::this_thread::sleep_for(1500ms);
  EXPECT_TRUE(Echo(client, 0, 5s).ok());
  EXPECT_EQ(client.late_replies(), 1u);
}

TEST_F(RpcTest, NoServerGivesUnavailable) {
  Participant cp(TestDomain(), "client");
  RpcClient client(cp, service_);
  const Status st = Echo(client, 0, 300ms);
  EXPECT_EQ(st.code, StatusCode::kUnavailable);
  EXPECT_NE(st.message.find("no server for " + service_ + ".Echo"), std::string::npos) << st.message;
}

TEST_F(RpcTest, HandlerStatusAndExceptionsReachTheClient) {
  StartServer();
  Participant cp(TestDomain(), "client");
  RpcClient client(cp, service_);
  EXPECT_EQ(Echo(client, 0, 5s, cairn_rpc_NOT_FOUND).code, StatusCode::kNotFound);
  wire::Owned<EchoReq> req;
  wire::Owned<EchoRep> rep;
  const Status st = client.Call("Throw", *req, rep, 5s);
  EXPECT_EQ(st.code, StatusCode::kInternal);
  EXPECT_EQ(st.message, "Throw failed: boom");
}

TEST_F(RpcTest, HundredConcurrentCallsAreAllAnsweredOnce) {
  StartServer({.workers = 4});
  Participant cp(TestDomain(), "client");
  RpcClient client(cp, service_);
  ASSERT_TRUE(Echo(client, 0, 5s).ok());
  {
    std::lock_guard lock(mutex_);
    seen_.clear();
  }
  std::vector<std::future<Status>> calls;
  for (int i = 0; i < 100; ++i) {
    calls.push_back(std::async(std::launch::async, [&] { return Echo(client, 2, 20s); }));
  }
  int ok = 0;
  for (auto& c : calls) ok += c.get().ok();
  EXPECT_EQ(ok, 100);
  std::lock_guard lock(mutex_);
  EXPECT_EQ(seen_.size(), 100u);
  for (const auto& [seq, n] : seen_) EXPECT_EQ(n, 1) << "sequence " << seq;
  EXPECT_EQ(client.late_replies(), 0u);
}

TEST_F(RpcTest, ServerKilledMidCallIsUnavailable) {
  testing::ChildProcess server({testing::BinaryPath("cairn-diag"), "--name", service_});
  Participant cp(TestDomain(), "client");
  RpcClient client(cp, service_);
  ASSERT_TRUE(Echo(client, 0, 10s).ok());
  auto call = std::async(std::launch::async, [&] { return Echo(client, 5000, 20s); });
  std::this_thread::sleep_for(300ms);
  server.Signal(SIGKILL);
  const Status st = call.get();
  // Cyclone notices the dead participant when its lease (2 s in tests) runs out.
  EXPECT_EQ(st.code, StatusCode::kUnavailable) << st.ToString();
}

TEST_F(RpcTest, ExecutorModeRunsHandlersOnTheExecutorThread) {
  Participant sp(TestDomain(), "server");
  Executor exec(sp);
  RpcServer server(sp, ServiceIdentity{service_, "r1", "1", false}, {.workers = 0, .executor = &exec});
  std::thread::id handler_thread;
  server.Add<EchoReq, EchoRep>("Echo", [&](const EchoReq& q, EchoRep& r) {
    handler_thread = std::this_thread::get_id();
    wire::Assign(r.payload, std::span<const std::uint8_t>(q.payload._buffer, q.payload._length));
    return Status::Ok();
  });
  server.Start();
  std::thread loop([&] { exec.Run(); });
  Participant cp(TestDomain(), "client");
  RpcClient client(cp, "r1/" + service_);
  EXPECT_TRUE(Echo(client, 0, 5s).ok());
  exec.Stop();
  const auto loop_id = loop.get_id();
  loop.join();
  server.Stop();
  EXPECT_EQ(handler_thread, loop_id);
}

}  // namespace
}  // namespace cairn::mesh
