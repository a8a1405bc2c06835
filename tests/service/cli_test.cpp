// The `cairn` CLI against live services: JSON in and out, one-line errors with non-zero codes.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <thread>

#include "support/mesh_env.hpp"
#include "support/process.hpp"

namespace cairn {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;
using testing::BinaryPath;
using testing::RunCommand;

class CliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    diag_ = new testing::ChildProcess({BinaryPath("cairn-diag"), "--robot", "r7", "--heartbeat-ms", "300"});
    // Ready once it answers.
    for (int i = 0; i < 100; ++i) {
      if (Cairn({"call", "r7/diag", "Health", "--timeout-ms", "500"}).exit_code == 0) return;
    }
  }
  static void TearDownTestSuite() { delete diag_; }
  static testing::CommandResult Cairn(std::vector<std::string> args) {
    args.insert(args.begin(), BinaryPath("cairn"));
    return RunCommand(std::move(args));
  }
  static testing::ChildProcess* diag_;
};
testing::ChildProcess* CliTest::diag_ = nullptr;

// One line on stderr that starts with "cairn: ".
void ExpectOneLineError(const testing::CommandResult& r, const std::string& fragment) {
  EXPECT_EQ(r.err.rfind("cairn: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(fragment), std::string::npos) << r.err;
}

TEST_F(CliTest, CallSendsJsonAndPrintsTheJsonReply) {
  const auto r = Cairn({"call", "r7/diag", "Echo", "--json", R"({"payload": "aGVsbG8="})"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json reply = json::parse(r.out);
  EXPECT_EQ(reply["payload"], "aGVsbG8=");
  EXPECT_GT(reply["pid"].get<int>(), 0);
  EXPECT_FALSE(reply.contains("header"));
}

TEST_F(CliTest, ServiceNamesResolveToTheirInstance) {
  const auto r = Cairn({"call", "diag", "Health"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["instance"], "r7/diag");
}

TEST_F(CliTest, BadRequestJsonIsUsageErrorNamingTheField) {
  auto r = Cairn({"call", "r7/diag", "Echo", "--json", R"({"sleep": 5})"});
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneLineError(r, "sleep: not a field of cairn::diag::EchoRequest");
  r = Cairn({"call", "r7/diag", "Echo", "--json", "{not json"});
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneLineError(r, "--json: not valid JSON");
  r = Cairn({"call", "r7/diag", "Teleport"});
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneLineError(r, "r7/diag has no method 'Teleport' (methods: Health, Describe, Metrics, Echo)");
}

TEST_F(CliTest, ServerErrorsAreReportedWithTheirStatus) {
  auto r = Cairn({"call", "r7/diag", "Echo", "--json", R"({"sleep_ms": 100000})"});
  EXPECT_EQ(r.exit_code, 1);
  ExpectOneLineError(r, "r7/diag.Echo: INVALID_ARGUMENT: sleep_ms: 100000 exceeds 60000");
  r = Cairn({"call", "r7/diag", "Echo", "--json", R"({"sleep_ms": 2000})", "--timeout-ms", "300"});
  EXPECT_EQ(r.exit_code, 1);
  ExpectOneLineError(r, "DEADLINE_EXCEEDED");
}

TEST_F(CliTest, UnknownServiceSaysWhatIsAlive) {
  const auto r = Cairn({"call", "allocator", "Allocate", "--timeout-ms", "500"});
  EXPECT_EQ(r.exit_code, 1);
  ExpectOneLineError(r, "no live service 'allocator'");
  EXPECT_NE(r.err.find("r7/diag"), std::string::npos);
}

TEST_F(CliTest, ServicesListAndDescribe) {
  auto r = Cairn({"services", "list", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json list = json::parse(r.out);
  bool found = false;
  for (const auto& s : list) found = found || (s["instance"] == "r7/diag" && s["stateless"] == true);
  EXPECT_TRUE(found) << r.out;
  r = Cairn({"services", "describe", "r7/diag", "--schema"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("cairn::diag::EchoRequest"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"sleep_ms\":0"), std::string::npos) << r.out;
}

TEST_F(CliTest, TopicsListAndEcho) {
  auto r = Cairn({"topics", "list", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  bool found = false;
  for (const auto& t : json::parse(r.out)) found = found || (t["topic"] == "cairn/services" && t["writers"] >= 1);
  EXPECT_TRUE(found) << r.out;
  // Announcements are transient-local: echo gets the current one at once.
  r = Cairn({"topics", "echo", "cairn/services", "--once"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"instance\": \"r7/diag\""), std::string::npos) << r.out;
}

TEST_F(CliTest, BadFlagsAreUsageErrors) {
  auto r = Cairn({"services", "list", "--wait-ms", "abc"});
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneLineError(r, "--wait-ms");
  r = Cairn({"frobnicate"});
  EXPECT_EQ(r.exit_code, 2);
  r = Cairn({"mission", "report", "/nonexistent"});
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneLineError(r, "/nonexistent/summary.json: cannot open");
}

TEST_F(CliTest, HelpWorksOnEveryVerb) {
  for (std::vector<std::string> verb : {std::vector<std::string>{"--help"}, {"services", "--help"}, {"call", "--help"},
                                        {"topics", "echo", "--help"}, {"mission", "run", "--help"}}) {
    const auto r = Cairn(verb);
    EXPECT_EQ(r.exit_code, 0) << verb[0];
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << r.out;
  }
}

}  // namespace
}  // namespace cairn
