// The ROS-facing types must be what rmw_cyclonedds puts on the wire, so that RViz2,
// `ros2 topic echo` and MCAP recorders can read our topics: type names
// `<pkg>::msg::dds_::<Name>_`, @final, key-less, XCDR1, and fields as in the ROS 2 .msg files.
#include <gtest/gtest.h>

#include <cstring>
#include <regex>
#include <string>
#include <vector>

#include "cairn/wire/cdr.hpp"
#include "cairn/wire/reflect.hpp"
#include "cairn/wire/sample.hpp"
#include "dds/dds.h"
#include "nav_msgs/msg/Odometry.reflect.hpp"
#include "sensor_msgs/msg/PointCloud2.reflect.hpp"
#include "std_msgs/msg/Header.reflect.hpp"

namespace cairn::wire {
namespace {

bool IsRosType(const StructInfo& info) {
  static const std::regex ros(R"(^[a-z0-9_]+::msg::dds_::[A-Za-z0-9]+_$)");
  return std::regex_match(info.name, ros);
}

std::string KindName(const TypeRef& t) {
  switch (t.kind) {
    case Kind::kBool: return "boolean";
    case Kind::kChar: return "char";
    case Kind::kInt8: return "int8";
    case Kind::kUInt8: return "uint8";
    case Kind::kInt16: return "int16";
    case Kind::kUInt16: return "uint16";
    case Kind::kInt32: return "int32";
    case Kind::kUInt32: return "uint32";
    case Kind::kInt64: return "int64";
    case Kind::kUInt64: return "uint64";
    case Kind::kFloat: return "float32";
    case Kind::kDouble: return "float64";
    case Kind::kString: return "string";
    case Kind::kBoundedString: return "string<=" + std::to_string(t.bound);
    case Kind::kEnum: return t.enumeration->name;
    case Kind::kStruct: return t.structure->name;
    case Kind::kSequence: return KindName(*t.element) + "[]";
    case Kind::kArray: return KindName(*t.element) + "[" + std::to_string(t.bound) + "]";
  }
  return "?";
}

// "type name" per field, in the notation of the ROS 2 .msg files (nested types as DDS names).
std::string Signature(const StructInfo& info) {
  std::string s;
  for (const FieldInfo& f : info.Fields()) s += KindName(f.type) + " " + f.name + "\n";
  return s;
}

TEST(RosCompat, EveryRosTypeIsFinalKeylessXcdr1) {
  int ros_types = 0;
  for (const StructInfo* info : AllTypes()) {
    if (!IsRosType(*info)) continue;
    ++ros_types;
    SCOPED_TRACE(info->name);
    EXPECT_EQ(info->extensibility, Extensibility::kFinal);
    ASSERT_NE(info->descriptor, nullptr);
    EXPECT_STREQ(info->descriptor->m_typename, info->name);
    EXPECT_EQ(info->descriptor->m_nkeys, 0u);
    for (const FieldInfo& f : info->Fields()) EXPECT_FALSE(f.key) << f.name;
    EXPECT_EQ(XcdrVersion(*info), 1u);
  }
  EXPECT_EQ(ros_types, 19);
}

// Transcribed from the ROS 2 (Humble) message definitions.
TEST(RosCompat, FieldsMatchTheRos2Definitions) {
  const std::vector<std::pair<const char*, const char*>> expected = {
      {"builtin_interfaces::msg::dds_::Time_", "int32 sec\nuint32 nanosec\n"},
      {"std_msgs::msg::dds_::Header_", "builtin_interfaces::msg::dds_::Time_ stamp\nstring frame_id\n"},
      {"geometry_msgs::msg::dds_::Quaternion_", "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n"},
      {"geometry_msgs::msg::dds_::Pose_",
       "geometry_msgs::msg::dds_::Point_ position\ngeometry_msgs::msg::dds_::Quaternion_ orientation\n"},
      {"geometry_msgs::msg::dds_::PoseWithCovariance_",
       "geometry_msgs::msg::dds_::Pose_ pose\nfloat64[36] covariance\n"},
      {"geometry_msgs::msg::dds_::TransformStamped_",
       "std_msgs::msg::dds_::Header_ header\nstring child_frame_id\ngeometry_msgs::msg::dds_::Transform_ transform\n"},
      {"sensor_msgs::msg::dds_::PointField_", "string name\nuint32 offset\nuint8 datatype\nuint32 count\n"},
      {"sensor_msgs::msg::dds_::PointCloud2_",
       "std_msgs::msg::dds_::Header_ header\nuint32 height\nuint32 width\nsensor_msgs::msg::dds_::PointField_[] fields\n"
       "boolean is_bigendian\nuint32 point_step\nuint32 row_step\nuint8[] data\nboolean is_dense\n"},
      {"nav_msgs::msg::dds_::Odometry_",
       "std_msgs::msg::dds_::Header_ header\nstring child_frame_id\ngeometry_msgs::msg::dds_::PoseWithCovariance_ pose\n"
       "geometry_msgs::msg::dds_::TwistWithCovariance_ twist\n"},
      {"nav_msgs::msg::dds_::Path_", "std_msgs::msg::dds_::Header_ header\ngeometry_msgs::msg::dds_::PoseStamped_[] poses\n"},
      {"tf2_msgs::msg::dds_::TFMessage_", "geometry_msgs::msg::dds_::TransformStamped_[] transforms\n"},
      {"rosgraph_msgs::msg::dds_::Clock_", "builtin_interfaces::msg::dds_::Time_ clock\n"},
  };
  for (const auto& [name, signature] : expected) {
    const StructInfo* info = FindType(name);
    ASSERT_NE(info, nullptr) << name;
    EXPECT_EQ(Signature(*info), signature) << name;
  }
}

// Little-endian CDR writer for hand-building expected bytes (alignment relative to the body).
struct CdrBytes {
  std::vector<std::uint8_t> body;
  void Align(std::size_t a) {
    while (body.size() % a) body.push_back(0);
  }
  template <class T>
  void Put(T v) {
    Align(sizeof(T));
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    body.insert(body.end(), p, p + sizeof(T));
  }
  void String(const std::string& s) {
    Put<std::uint32_t>(static_cast<std::uint32_t>(s.size() + 1));
    body.insert(body.end(), s.begin(), s.end());
    body.push_back(0);
  }
  std::vector<std::uint8_t> Xcdr1() const {
    const std::size_t pad = (4 - body.size() % 4) % 4;
    std::vector<std::uint8_t> out(4 + body.size() + pad, 0);
    out[1] = 0x01;  // CDR_LE
    out[3] = static_cast<std::uint8_t>(pad);
    std::copy(body.begin(), body.end(), out.begin() + 4);
    return out;
  }
};

TEST(RosCompat, HeaderEncodesAsPlainCdr) {
  Owned<std_msgs_msg_dds__Header_> header;
  header->stamp.sec = 1700000000;
  header->stamp.nanosec = 250000000;
  SetString(header->frame_id, "map");

  CdrBytes want;
  want.Put<std::int32_t>(1700000000);
  want.Put<std::uint32_t>(250000000);
  want.String("map");
  auto got = Serialize(*header);
  ASSERT_TRUE(got.ok()) << got.error();
  EXPECT_EQ(*got, want.Xcdr1());
}

TEST(RosCompat, PointCloud2EncodesAsPlainCdr) {
  Owned<sensor_msgs_msg_dds__PointCloud2_> cloud;
  cloud->header.stamp.sec = 3;
  SetString(cloud->header.frame_id, "velo");
  cloud->height = 1;
  cloud->width = 1;
  auto fields = Resize(cloud->fields, 1);
  SetString(fields[0].name, "x");
  fields[0].offset = 0;
  fields[0].datatype = 7;  // FLOAT32
  fields[0].count = 1;
  cloud->point_step = 4;
  cloud->row_step = 4;
  const float x = 1.5f;
  std::uint8_t raw[4];
  std::memcpy(raw, &x, 4);
  Assign(cloud->data, std::span<const std::uint8_t>(raw, 4));
  cloud->is_dense = true;

  CdrBytes want;
  want.Put<std::int32_t>(3);
  want.Put<std::uint32_t>(0);
  want.String("velo");
  want.Put<std::uint32_t>(1);  // height
  want.Put<std::uint32_t>(1);  // width
  want.Put<std::uint32_t>(1);  // fields.length
  want.String("x");
  want.Put<std::uint32_t>(0);
  want.Put<std::uint8_t>(7);
  want.Put<std::uint32_t>(1);
  want.Put<std::uint8_t>(0);  // is_bigendian
  want.Put<std::uint32_t>(4);
  want.Put<std::uint32_t>(4);
  want.Put<std::uint32_t>(4);  // data.length
  for (std::uint8_t b : raw) want.Put<std::uint8_t>(b);
  want.Put<std::uint8_t>(1);  // is_dense
  auto got = Serialize(*cloud);
  ASSERT_TRUE(got.ok()) << got.error();
  EXPECT_EQ(*got, want.Xcdr1());
}

TEST(RosCompat, OdometryUsesEightByteAlignmentOfXcdr1) {
  // XCDR1 aligns float64 to 8 (XCDR2 would use 4): the pose starts at 8 after "odom" + child.
  Owned<nav_msgs_msg_dds__Odometry_> odom;
  SetString(odom->header.frame_id, "odom");
  SetString(odom->child_frame_id, "b");
  odom->pose.pose.position.x = 2.0;
  auto bytes = Serialize(*odom);
  ASSERT_TRUE(bytes.ok());
  CdrBytes want;
  want.Put<std::int32_t>(0);
  want.Put<std::uint32_t>(0);
  want.String("odom");
  want.String("b");
  want.Put<double>(2.0);
  const auto& got = *bytes;
  ASSERT_GE(got.size(), 4 + want.body.size());
  EXPECT_TRUE(std::equal(want.body.begin(), want.body.end(), got.begin() + 4));
}

}  // namespace
}  // namespace cairn::wire
