// The supervisor restarts a killed (or hung) stateless service, fails the mission when a stateful
// one dies, and leaves no process behind.
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <thread>

#include "cairn/mesh/discovery.hpp"
#include "mission/supervisor.hpp"
#include "support/mesh_env.hpp"
#include "support/process.hpp"

namespace cairn::orchestration {
namespace {

using namespace std::chrono_literals;

ProcessSpec Diag(const std::string& name, bool restart) {
  return {name, name, {testing::BinaryPath("cairn-diag"), "--name", name, "--heartbeat-ms", "200"}, restart, false};
}

class SupervisorTest : public ::testing::Test {
 protected:
  SupervisorOptions Options() {
    SupervisorOptions o;
    o.log_dir = std::filesystem::temp_directory_path() / testing::UniqueName("sup");
    std::filesystem::create_directories(o.log_dir);
    o.env = {"CAIRN_RUN_TAG=" + testing::TestRunTag(), "CAIRN_LEASE_S=2"};
    o.restart_backoff = 100ms;
    o.heartbeat_timeout = 1500ms;
    return o;
  }

  // Polls until `pred` holds (or 20 s pass).
  template <class Pred>
  bool PollUntil(Supervisor& sup, Pred pred) {
    const auto end = std::chrono::steady_clock::now() + 20s;
    while (std::chrono::steady_clock::now() < end) {
      std::map<std::string, int> live;
      for (const auto& r : dir_.Live()) live[r.instance] = r.pid;
      sup.Poll(live);
      if (pred()) return true;
      std::this_thread::sleep_for(50ms);
    }
    return false;
  }

  mesh::Participant participant_{testing::TestDomain(), "observer"};
  mesh::Directory dir_{participant_};
};

TEST_F(SupervisorTest, RestartsAKilledStatelessServiceAndLeavesNothingBehind) {
  // The supervisor's own settings win over whatever the environment it inherits says.
  setenv("CAIRN_RUN_TAG", "someone-elses-tag", 1);
  const std::string name = testing::UniqueName("diag");
  Supervisor sup({Diag(name, true)}, Options());
  ASSERT_TRUE(sup.StartAll().ok());
  ASSERT_TRUE(PollUntil(sup, [&] { return sup.AllAnnounced(); }));
  const pid_t first = sup.Status()[0].pid;
  ASSERT_TRUE(testing::ProcessAlive(first));

  kill(first, SIGKILL);
  ASSERT_TRUE(PollUntil(sup, [&] {
    const auto s = sup.Status()[0];
    return s.restarts == 1 && s.state == ProcState::kRunning && s.pid != first;
  })) << sup.Status()[0].last_event;
  EXPECT_EQ(sup.Status()[0].last_event, "killed by signal 9");
  EXPECT_FALSE(sup.Fatal());

  const pid_t second = sup.Status()[0].pid;
  sup.StopAll();
  EXPECT_FALSE(testing::ProcessAlive(first));
  EXPECT_FALSE(testing::ProcessAlive(second));
  EXPECT_EQ(sup.Status()[0].state, ProcState::kExited);
  EXPECT_EQ(sup.Status()[0].exit_code, 0);  // SIGTERM: a clean shutdown
}

TEST_F(SupervisorTest, KillsAndRestartsAHungService) {
  const std::string name = testing::UniqueName("diag");
  Supervisor sup({Diag(name, true)}, Options());
  ASSERT_TRUE(sup.StartAll().ok());
  ASSERT_TRUE(PollUntil(sup, [&] { return sup.AllAnnounced(); }));
  const pid_t first = sup.Status()[0].pid;
  kill(first, SIGSTOP);  // alive, but silent
  ASSERT_TRUE(PollUntil(sup, [&] { return sup.Status()[0].restarts == 1 && sup.Status()[0].state == ProcState::kRunning; }));
  EXPECT_NE(sup.Status()[0].last_event.find("stopped heartbeating"), std::string::npos) << sup.Status()[0].last_event;
  EXPECT_FALSE(testing::ProcessAlive(first));
}

TEST_F(SupervisorTest, AStatefulServiceThatDiesIsFatal) {
  const std::string name = testing::UniqueName("diag");
  Supervisor sup({Diag(name, false)}, Options());
  ASSERT_TRUE(sup.StartAll().ok());
  ASSERT_TRUE(PollUntil(sup, [&] { return sup.AllAnnounced(); }));
  kill(sup.Status()[0].pid, SIGKILL);
  ASSERT_TRUE(PollUntil(sup, [&] { return sup.Fatal().has_value(); }));
  EXPECT_NE(sup.Fatal()->find("killed by signal 9 (stateful: not restarted"), std::string::npos) << *sup.Fatal();
  EXPECT_EQ(sup.Status()[0].state, ProcState::kFailed);
}

TEST_F(SupervisorTest, GivesUpAfterTheRestartLimit) {
  const std::string name = testing::UniqueName("diag");
  auto o = Options();
  o.max_restarts = 2;
  // A service that can never start: its flags are bad, so it exits with 2 at once.
  ProcessSpec bad{name, name, {testing::BinaryPath("cairn-diag"), "--workers", "1000"}, true, false};
  Supervisor sup({bad}, o);
  ASSERT_TRUE(sup.StartAll().ok());
  ASSERT_TRUE(PollUntil(sup, [&] { return sup.Fatal().has_value(); }));
  EXPECT_EQ(sup.Status()[0].restarts, 2u);
  EXPECT_NE(sup.Fatal()->find("exited with code"), std::string::npos) << *sup.Fatal();
}

TEST_F(SupervisorTest, CountsTheCpuTimeOfAProcessThatEnded) {
  // A shell loop that burns CPU for a while and exits: its user + system time comes back.
  ProcessSpec busy{"busy", "busy", {"/bin/sh", "-c", "i=0; while [ $i -lt 200000 ]; do i=$((i+1)); done"}, false, false};
  Supervisor sup({busy}, Options());
  ASSERT_TRUE(sup.StartAll().ok());
  EXPECT_EQ(sup.Status()[0].cpu_s, 0.0);
  ASSERT_TRUE(PollUntil(sup, [&] { return sup.Status()[0].pid <= 0; }));
  EXPECT_EQ(sup.Status()[0].exit_code, 0);
  EXPECT_GT(sup.Status()[0].cpu_s, 0.01);
  EXPECT_LT(sup.Status()[0].cpu_s, 60.0);
}

TEST_F(SupervisorTest, AMissingBinaryIsReportedAtStart) {
  Supervisor sup({ProcessSpec{"x", "x", {"/nonexistent/cairn-x"}, true, false}}, Options());
  ASSERT_TRUE(sup.StartAll().ok());  // fork succeeds; exec fails in the child with 127
  ASSERT_TRUE(PollUntil(sup, [&] { return sup.Status()[0].exit_code == 127 || sup.Fatal(); }));
}

}  // namespace
}  // namespace cairn::orchestration
