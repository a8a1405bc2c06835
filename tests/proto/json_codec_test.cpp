#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cairn/planning.reflect.hpp"
#include "cairn/rpc.reflect.hpp"
#include "cairn/team.reflect.hpp"
#include "cairn/wire/cdr.hpp"
#include "cairn/wire/json.hpp"
#include "cairn/wire/sample.hpp"
#include "sensor_msgs/msg/PointCloud2.reflect.hpp"
#include "support/random_sample.hpp"

namespace cairn::wire {
namespace {

using nlohmann::json;

TEST(JsonCodec, EveryTypeRoundTripsThroughJson) {
  std::mt19937_64 rng(3);
  for (const StructInfo* info : AllTypes()) {
    SCOPED_TRACE(info->name);
    DynamicSample sample(*info);
    testing::RandomFill(*info, sample.data(), rng);
    const json j = ToJson(*info, sample.data());
    DynamicSample decoded(*info);
    auto r = FromJson(*info, json::parse(j.dump()), decoded.data());
    ASSERT_TRUE(r.ok()) << r.error() << "\n" << j.dump(2);
    // Same bytes on the wire: the JSON lost nothing.
    EXPECT_EQ(*Serialize(*info, sample.data()), *Serialize(*info, decoded.data()));
  }
}

TEST(JsonCodec, UsesFieldNamesEnumNamesAndBase64) {
  Owned<cairn_team_Descriptor> d;
  ASSERT_TRUE(SetString(d->header.source, "r2"));
  d->keyframe = 17;
  d->kind = cairn_team_SCAN_CONTEXT_PP;
  const std::uint8_t bytes[] = {0, 1, 2, 250};
  Assign(d->data, std::span<const std::uint8_t>(bytes));
  const json j = ToJson(*d);
  EXPECT_EQ(j["header"]["source"], "r2");
  EXPECT_EQ(j["keyframe"], 17);
  EXPECT_EQ(j["kind"], "SCAN_CONTEXT_PP");
  EXPECT_EQ(j["data"], "AAEC+g==");
  EXPECT_TRUE(j["ring_key"].is_array());
}

TEST(JsonCodec, NonFiniteFloatsAreStrings) {
  Owned<cairn_rpc_Counter> c;
  c->value = std::numeric_limits<double>::infinity();
  EXPECT_EQ(ToJson(*c)["value"], "Infinity");
  Owned<cairn_rpc_Counter> back;
  ASSERT_TRUE(FromJson(Reflect<cairn_rpc_Counter>::Info(), json{{"value", "NaN"}}, back.get()).ok());
  EXPECT_TRUE(std::isnan(back->value));
}

TEST(JsonCodec, MissingFieldsStayZero) {
  Owned<cairn_planning_AllocateRequest> req;
  auto r = FromJson(Reflect<cairn_planning_AllocateRequest>::Info(),
                    json::parse(R"({"mode": "MTSP", "robots": ["r1", "r2"], "lambda": 0.5})"), req.get());
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(req->mode, cairn_planning_MTSP);
  ASSERT_EQ(req->robots._length, 2u);
  EXPECT_EQ(View(req->robots._buffer[1]), "r2");
  EXPECT_EQ(req->task_count, 0u);
  EXPECT_EQ(req->header.sequence_number, 0u);
}

struct BadCase {
  const char* json;
  const char* error;  // must appear in the message
};

class JsonCodecErrors : public ::testing::TestWithParam<BadCase> {};

TEST_P(JsonCodecErrors, NameTheFieldAndTheReason) {
  Owned<cairn_planning_AllocateRequest> req;
  auto r = FromJson(Reflect<cairn_planning_AllocateRequest>::Info(), json::parse(GetParam().json), req.get());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find(GetParam().error), std::string::npos) << r.error();
}

INSTANTIATE_TEST_SUITE_P(
    Cases, JsonCodecErrors,
    ::testing::Values(BadCase{R"({"lamda": 1})", "lamda: not a field of cairn::planning::AllocateRequest"},
                      BadCase{R"({"lambda": "x"})", "lambda: expected a number"},
                      BadCase{R"({"task_count": -1})", "task_count: value -1 is out of range"},
                      BadCase{R"({"task_count": 5000000000})", "task_count: value 5000000000 is out of range"},
                      BadCase{R"({"task_count": 1.5})", "task_count: expected an integer"},
                      BadCase{R"({"mode": "FAST"})", "mode: the string \"FAST\" is not a cairn::planning::AllocationMode"},
                      BadCase{R"({"robots": ["0123456789012345678901234567890123"]})", "robots[0]: string of 34 characters exceeds its bound 31"},
                      BadCase{R"({"robots": "r1"})", "robots: expected an array"},
                      BadCase{R"({"header": {"client_id": "1"}})", "header.client_id: expected an integer"},
                      BadCase{R"({"warm_start": [{"tasks": [1, "a"]}]})", "warm_start[0].tasks[1]: expected an integer"},
                      BadCase{R"([1, 2])", "expected an object for cairn::planning::AllocateRequest"}));

TEST(JsonCodec, ArraysMustHaveTheirLength) {
  Owned<cairn_team_LoopClosure> loop;
  auto r = FromJson(Reflect<cairn_team_LoopClosure>::Info(), json::parse(R"({"information": [1, 2, 3]})"), loop.get());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("information: expected 21 elements, got 3"), std::string::npos) << r.error();
}

TEST(JsonCodec, BadBase64IsRejected) {
  Owned<sensor_msgs_msg_dds__PointCloud2_> cloud;
  auto r = FromJson(Reflect<sensor_msgs_msg_dds__PointCloud2_>::Info(), json::parse(R"({"data": "**"})"), cloud.get());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("data: invalid base64"), std::string::npos) << r.error();
}

TEST(JsonCodec, LongSequencesCanBeElided) {
  Owned<sensor_msgs_msg_dds__PointCloud2_> cloud;
  Resize(cloud->data, 1000);
  const json j = ToJson(*cloud, {.bytes_as_base64 = true, .max_elements = 64});
  EXPECT_EQ(j["data"], "<1000 bytes>");
}

TEST(Base64, RoundTripsAllLengths) {
  for (std::size_t n = 0; n < 20; ++n) {
    std::vector<std::uint8_t> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<std::uint8_t>(i * 37 + 1);
    auto decoded = Base64Decode(Base64Encode(v.data(), v.size()));
    ASSERT_TRUE(decoded.ok());
    EXPECT_EQ(std::vector<std::uint8_t>(decoded->begin(), decoded->end()), v);
  }
}

}  // namespace
}  // namespace cairn::wire

namespace cairn::wire {
namespace {

TEST(JsonCodec, IntegersAtTheEdgeOfTheirRangeAreRejectedNotWrapped) {
  Owned<cairn_rpc_RequestHeader> h;
  const StructInfo& info = Reflect<cairn_rpc_RequestHeader>::Info();
  // 2^63 as a float: max() of int64 rounds up to it as a double, so it must not pass.
  auto r = FromJson(info, json::parse(R"({"timeout_ns": 9223372036854775808.0})"), h.get());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("timeout_ns: value"), std::string::npos) << r.error();
  r = FromJson(info, json::parse(R"({"client_id": 18446744073709551616.0})"), h.get());
  ASSERT_FALSE(r.ok());
  ASSERT_TRUE(FromJson(info, json::parse(R"({"client_id": 18446744073709551615})"), h.get()).ok());
  EXPECT_EQ(h->client_id, 18446744073709551615ull);
}

}  // namespace
}  // namespace cairn::wire
