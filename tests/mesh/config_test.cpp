#include <gtest/gtest.h>

#include <cstdlib>

#include "cairn/mesh/config.hpp"
#include "cairn/mesh/names.hpp"

namespace cairn::mesh {
namespace {

TEST(MeshConfig, LoopbackXmlKeepsDdsOnLoWithoutMulticast) {
  MeshConfig c;
  c.run_tag = "t1";
  const std::string xml = CycloneXml(c);
  EXPECT_NE(xml.find("<NetworkInterface name=\"lo\"/>"), std::string::npos);
  EXPECT_NE(xml.find("<AllowMulticast>false</AllowMulticast>"), std::string::npos);
  EXPECT_NE(xml.find("<Peer address=\"127.0.0.1\"/>"), std::string::npos);
  EXPECT_NE(xml.find("<Tag>cairn-t1</Tag>"), std::string::npos);
  EXPECT_NE(xml.find("<MaxAutoParticipantIndex>119</MaxAutoParticipantIndex>"), std::string::npos);
}

TEST(MeshConfig, SystemProfileDefersToCyclone) {
  MeshConfig c;
  c.profile = MeshConfig::Profile::kSystem;
  EXPECT_TRUE(CycloneXml(c).empty());
}

TEST(MeshConfig, EnvironmentOverridesAndBadValuesNameTheVariable) {
  setenv("CAIRN_RUN_TAG", "run-7", 1);
  setenv("CAIRN_DOMAIN_ID", "12", 1);
  auto ok = MeshConfig::FromEnvironment();
  ASSERT_TRUE(ok.ok()) << ok.error();
  EXPECT_EQ(ok->run_tag, "run-7");
  EXPECT_EQ(ok->domain_id, 12u);

  setenv("CAIRN_DOMAIN_ID", "12x", 1);
  auto bad = MeshConfig::FromEnvironment();
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("CAIRN_DOMAIN_ID"), std::string::npos);
  unsetenv("CAIRN_DOMAIN_ID");

  setenv("CAIRN_RUN_TAG", "a b", 1);
  bad = MeshConfig::FromEnvironment();
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("CAIRN_RUN_TAG"), std::string::npos);
  unsetenv("CAIRN_RUN_TAG");

  setenv("CAIRN_DDS_PROFILE", "wifi", 1);
  bad = MeshConfig::FromEnvironment();
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("CAIRN_DDS_PROFILE"), std::string::npos);
  unsetenv("CAIRN_DDS_PROFILE");
}

TEST(Names, RosTopicsAndRobotIds) {
  EXPECT_EQ(RosTopic("r1", "points"), "rt/r1/points");
  EXPECT_EQ(RosTopic("", "clock"), "rt/clock");
  EXPECT_TRUE(ValidateRobotId("r1").ok());
  EXPECT_TRUE(ValidateRobotId("ugv_12").ok());
  EXPECT_FALSE(ValidateRobotId("").ok());
  EXPECT_FALSE(ValidateRobotId("1r").ok());
  EXPECT_FALSE(ValidateRobotId("R1").ok());
  EXPECT_FALSE(ValidateRobotId("r/1").ok());
  EXPECT_FALSE(ValidateRobotId(std::string(40, 'a')).ok());
}

}  // namespace
}  // namespace cairn::mesh
