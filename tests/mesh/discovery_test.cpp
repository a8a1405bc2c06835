#include <gtest/gtest.h>
#include <signal.h>

#include <thread>

#include "cairn/diag.reflect.hpp"
#include "cairn/mesh/discovery.hpp"
#include "support/mesh_env.hpp"
#include "support/process.hpp"

namespace cairn::mesh {
namespace {

using namespace std::chrono_literals;
using testing::TestDomain;

bool Listed(Directory& dir, const std::string& instance) {
  for (const auto& r : dir.Live()) {
    if (r.instance == instance) return true;
  }
  return false;
}

template <class Pred>
bool Eventually(Pred pred, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(20ms);
  }
  return true;
}

TEST(Discovery, ServiceAppearsWithItsMethodsAndDisappearsOnShutdown) {
  Participant sp(TestDomain(), "svc");
  const ServiceIdentity id{testing::UniqueName("allocator"), "r1", "9.9", true};
  RpcServer server(sp, id);
  server.Add<cairn_diag_EchoRequest, cairn_diag_EchoReply>(
      "Echo", [](const cairn_diag_EchoRequest&, cairn_diag_EchoReply&) { return Status::Ok(); });
  Participant lp(TestDomain(), "listener");
  Directory dir(lp);
  {
    Announcer announcer(sp, id, server.Methods(), 100ms);
    ASSERT_TRUE(dir.WaitFor(id.instance(), 5s));
    for (const auto& r : dir.Live()) {
      if (r.instance != id.instance()) continue;
      EXPECT_EQ(r.service, id.service);
      EXPECT_EQ(r.robot, "r1");
      EXPECT_EQ(r.version, "9.9");
      EXPECT_TRUE(r.stateless);
      ASSERT_EQ(r.methods.size(), 4u);  // Health, Describe, Metrics, Echo
      EXPECT_EQ(r.methods[3].name, "Echo");
      EXPECT_EQ(r.methods[3].request, &wire::Reflect<cairn_diag_EchoRequest>::Info());
      EXPECT_TRUE(r.unknown_types.empty());
    }
  }
  EXPECT_TRUE(Eventually([&] { return !Listed(dir, id.instance()); }, 3s));
}

TEST(Discovery, KilledServiceIsDroppedWhenItStopsAnswering) {
  const std::string name = testing::UniqueName("diag");
  testing::ChildProcess child({testing::BinaryPath("cairn-diag"), "--name", name, "--heartbeat-ms", "200"});
  Participant lp(TestDomain(), "listener");
  Directory dir(lp);
  ASSERT_TRUE(dir.WaitFor(name, 10s));
  child.Signal(SIGKILL);
  child.Wait(5s);
  // Silent for three heartbeat periods (0.6 s) => gone, well before the participant lease ends.
  EXPECT_TRUE(Eventually([&] { return !Listed(dir, name); }, 5s));
}

TEST(Discovery, LateListenerSeesLiveServicesAtOnce) {
  Participant sp(TestDomain(), "svc");
  const ServiceIdentity id{testing::UniqueName("radio"), "", "1", false};
  Announcer announcer(sp, id, {}, 5000ms);  // slow heartbeat: only transient-local can tell
  std::this_thread::sleep_for(300ms);
  Participant lp(TestDomain(), "late");
  Directory dir(lp);
  EXPECT_TRUE(dir.WaitFor(id.instance(), 3s));
}

}  // namespace
}  // namespace cairn::mesh
