#include <gtest/gtest.h>

#include <set>
#include <string>

#include "cairn/rpc.reflect.hpp"
#include "cairn/wire/reflect.hpp"
#include "dds/dds.h"

namespace cairn::wire {
namespace {

TEST(Reflect, EveryTypeHasItsDescriptorAndUniqueName) {
  std::set<std::string> names;
  ASSERT_GT(AllTypes().size(), 50u);
  for (const StructInfo* info : AllTypes()) {
    EXPECT_TRUE(names.insert(info->name).second) << info->name;
    ASSERT_NE(info->descriptor, nullptr) << info->name;
    EXPECT_STREQ(info->descriptor->m_typename, info->name);
    EXPECT_EQ(info->descriptor->m_size, info->size) << info->name;
    EXPECT_GT(info->field_count, 0u) << info->name;
  }
}

TEST(Reflect, FieldsCoverTheStructInOrder) {
  for (const StructInfo* info : AllTypes()) {
    std::uint32_t end = 0;
    for (const FieldInfo& f : info->Fields()) {
      EXPECT_GE(f.offset, end) << info->name << "." << f.name;
      end = f.offset + f.type.size;
    }
    EXPECT_LE(end, info->size) << info->name;
    EXPECT_GT(end + info->align, info->size) << info->name << ": trailing bytes not covered by fields";
  }
}

TEST(Reflect, FindsByScopedOrCName) {
  EXPECT_EQ(FindType("cairn::rpc::HealthRequest"), &Reflect<cairn_rpc_HealthRequest>::Info());
  EXPECT_EQ(FindType("cairn_rpc_HealthRequest"), &Reflect<cairn_rpc_HealthRequest>::Info());
  EXPECT_EQ(FindType("cairn::rpc::Nope"), nullptr);
}

TEST(Reflect, KeysAreMarked) {
  const StructInfo* ann = FindType("cairn::mesh::ServiceAnnouncement");
  ASSERT_NE(ann, nullptr);
  EXPECT_TRUE(ann->Field("instance")->key);
  EXPECT_FALSE(ann->Field("service")->key);
  EXPECT_EQ(ann->descriptor->m_nkeys, 1u);
}

}  // namespace
}  // namespace cairn::wire
