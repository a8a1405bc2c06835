#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "cairn/mesh/executor.hpp"
#include "cairn/team.reflect.hpp"
#include "support/mesh_env.hpp"

namespace cairn::mesh {
namespace {

using namespace std::chrono_literals;

TEST(Executor, RunsReaderCallbacksTimersAndPostsOnOneThread) {
  Participant p(testing::TestDomain(), "exec");
  const std::string topic = testing::UniqueName("cairn/test/exec");
  Writer<cairn_team_RobotState> writer(p, topic, QosProfile::kEvent);
  Reader<cairn_team_RobotState> reader(p, topic, QosProfile::kEvent);
  Executor exec(p);

  std::thread::id loop_thread;
  int samples = 0, ticks = 0, posts = 0;
  bool same_thread = true;
  auto check = [&] {
    if (loop_thread == std::thread::id()) loop_thread = std::this_thread::get_id();
    same_thread = same_thread && loop_thread == std::this_thread::get_id();
  };
  exec.Watch(reader, [&] {
    check();
    samples += static_cast<int>(reader.Take([](const cairn_team_RobotState&, const dds_sample_info_t&) {}));
    if (samples == 3) exec.Post([&] { check(); ++posts; });
  });
  exec.Every(5ms, [&] {
    check();
    ++ticks;
    if (posts == 1 && ticks >= 3) exec.Stop();
  });
  ASSERT_TRUE(writer.WaitForReaders(1, 5s));
  wire::Owned<cairn_team_RobotState> s;
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(writer.Write(*s).ok());
  std::thread watchdog([&] {
    std::this_thread::sleep_for(10s);
    exec.Stop();
  });
  exec.Run();
  watchdog.detach();
  EXPECT_EQ(samples, 3);
  EXPECT_EQ(posts, 1);
  EXPECT_GE(ticks, 3);
  EXPECT_TRUE(same_thread);
}

// A callback that leaves its samples in the reader wakes the executor at once, again and again;
// the executor counts those wake-ups. One that takes them is woken once per sample batch.
TEST(Executor, CountsCallbacksThatLeaveSamplesUnread) {
  Participant p(testing::TestDomain(), "exec");
  const std::string topic = testing::UniqueName("cairn/test/unread");
  Writer<cairn_team_RobotState> writer(p, topic, QosProfile::kEvent);
  Reader<cairn_team_RobotState> reader(p, topic, QosProfile::kEvent);
  ASSERT_TRUE(writer.WaitForReaders(1, 5s));
  wire::Owned<cairn_team_RobotState> s;
  ASSERT_TRUE(writer.Write(*s).ok());
  {
    Executor exec(p);
    int calls = 0;
    exec.Watch(reader, [&] { ++calls; });  // takes nothing
    const auto end = std::chrono::steady_clock::now() + 5s;
    while (calls < 50 && std::chrono::steady_clock::now() < end) exec.SpinOnce(100ms);
    EXPECT_GE(calls, 50);
    EXPECT_EQ(exec.unread_wakeups(), static_cast<std::uint64_t>(calls));
  }
  Executor exec(p);
  int taken = 0;
  exec.Watch(reader, [&] { taken += static_cast<int>(reader.Take([](const cairn_team_RobotState&, const dds_sample_info_t&) {})); });
  const auto end = std::chrono::steady_clock::now() + 5s;
  while (taken < 1 && std::chrono::steady_clock::now() < end) exec.SpinOnce(100ms);
  EXPECT_EQ(taken, 1);
  exec.SpinOnce(10ms);
  EXPECT_EQ(exec.unread_wakeups(), 0u);
}

TEST(Executor, StopFromAnotherThreadEndsRun) {
  Participant p(testing::TestDomain(), "exec");
  Executor exec(p);
  std::atomic<bool> returned{false};
  std::thread t([&] {
    exec.Run();
    returned = true;
  });
  std::this_thread::sleep_for(20ms);
  exec.Stop();
  t.join();
  EXPECT_TRUE(returned);
  EXPECT_TRUE(exec.stopped());
}

TEST(Executor, CancelledTimerDoesNotFire) {
  Participant p(testing::TestDomain(), "exec");
  Executor exec(p);
  int fired = 0;
  const auto id = exec.Every(1ms, [&] { ++fired; });
  exec.Cancel(id);
  exec.SpinOnce(20ms);
  EXPECT_EQ(fired, 0);
}

}  // namespace
}  // namespace cairn::mesh
