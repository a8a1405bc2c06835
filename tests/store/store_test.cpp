#include "cairn/store/record_store.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace cairn::store {
namespace {

// This process's scratch directory, removed when the test binary exits.
const std::filesystem::path& ScratchDir() {
  struct Scratch {
    std::filesystem::path dir = std::filesystem::temp_directory_path() / ("cairn-store-" + std::to_string(::getpid()));
    ~Scratch() {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
  };
  static const Scratch scratch;
  return scratch.dir;
}

std::string TempPath(const std::string& name) {
  std::filesystem::create_directories(ScratchDir());
  const auto p = ScratchDir() / name;
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(p.string() + suffix);
  return p.string();
}

StoredRecord Make(int i) {
  StoredRecord r;
  r.channel = i % 2 ? "odometry" : "loop";
  for (int k = 0; k <= i % 50; ++k) r.payload.push_back(static_cast<std::uint8_t>(i + k));
  return r;
}

TEST(RecordStore, RecordsComeBackInOrderAfterReopening) {
  const std::string path = TempPath("order.db");
  {
    auto s = RecordStore::Open(path, "a");
    ASSERT_TRUE(s.ok()) << s.error();
    for (int i = 0; i < 20; ++i) ASSERT_TRUE((*s)->Append({Make(2 * i), Make(2 * i + 1)}).ok());
    EXPECT_EQ((*s)->count(), 40u);
  }
  auto s = RecordStore::Open(path, "a");
  ASSERT_TRUE(s.ok()) << s.error();
  EXPECT_EQ((*s)->count(), 40u);
  int i = 0;
  const auto n = (*s)->ForEach([&](std::string_view channel, std::span<const std::uint8_t> payload) -> Result<void> {
    const StoredRecord want = Make(i++);
    EXPECT_EQ(channel, want.channel);
    EXPECT_EQ(std::vector<std::uint8_t>(payload.begin(), payload.end()), want.payload);
    return Ok();
  });
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(*n, 40u);
  // A reader's error stops the replay and says where.
  const auto stopped = (*s)->ForEach([](std::string_view, std::span<const std::uint8_t>) -> Result<void> { return Error{"bad bytes"}; });
  EXPECT_EQ(stopped.error(), "record 1: bad bytes");
}

// A writer killed with SIGKILL in the middle of its work loses nothing it had appended.
TEST(RecordStore, SurvivesKillNine) {
  const std::string path = TempPath("kill.db");
  int pipefd[2];
  ASSERT_EQ(::pipe(pipefd), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(pipefd[0]);
    auto s = RecordStore::Open(path, "a");
    if (!s.ok()) ::_exit(3);
    for (int i = 0;; ++i) {
      if (!(*s)->Append({Make(i)}).ok()) ::_exit(4);
      const int done = i + 1;
      if (::write(pipefd[1], &done, sizeof done) != sizeof done) ::_exit(5);
    }
  }
  ::close(pipefd[1]);
  int acknowledged = 0, v = 0;
  while (acknowledged < 300 && ::read(pipefd[0], &v, sizeof v) == sizeof v) acknowledged = v;
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  ::close(pipefd[0]);
  auto s = RecordStore::Open(path, "a");
  ASSERT_TRUE(s.ok()) << s.error();
  EXPECT_GE((*s)->count(), static_cast<std::size_t>(acknowledged));
  int i = 0;
  ASSERT_TRUE((*s)->ForEach([&](std::string_view channel, std::span<const std::uint8_t> payload) -> Result<void> {
                   const StoredRecord want = Make(i++);
                   if (channel != want.channel || std::vector<std::uint8_t>(payload.begin(), payload.end()) != want.payload) return Error{"differs"};
                   return Ok();
                 }).ok());
}

TEST(RecordStore, RefusesAnotherRobotsStoreAndBadFiles) {
  const std::string path = TempPath("owner.db");
  ASSERT_TRUE(RecordStore::Open(path, "a").ok());
  EXPECT_EQ(RecordStore::Open(path, "b").error(), path + ": the store belongs to robot 'a', not 'b'");
  const std::string junk = TempPath("junk.db");
  std::ofstream(junk) << std::string(4096, 'x');
  const auto bad = RecordStore::Open(junk, "a");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("not a usable cairn store"), std::string::npos) << bad.error();
  EXPECT_FALSE(RecordStore::Open("/nonexistent/dir/x.db", "a").ok());
}

}  // namespace
}  // namespace cairn::store
