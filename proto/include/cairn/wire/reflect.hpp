// Reflection of the IDL types' C layout, generated from the IDL by cairn's idlc plugin
// (proto/idlc_reflect). It is what lets one codec turn any message into JSON and back, size it,
// and look a type up by name, without hand-written tables that could drift from the IDL.
#pragma once

#include <concepts>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

struct dds_topic_descriptor;

namespace cairn::wire {

enum class Kind : std::uint8_t {
  kBool,
  kChar,
  kInt8,
  kUInt8,
  kInt16,
  kUInt16,
  kInt32,
  kUInt32,
  kInt64,
  kUInt64,
  kFloat,
  kDouble,
  kString,         ///< char*, owned, allocated with dds_alloc
  kBoundedString,  ///< char[bound + 1], inline
  kEnum,           ///< C enum (int)
  kStruct,
  kSequence,       ///< dds_sequence_* {_maximum, _length, _buffer, _release}
  kArray,          ///< T[bound], inline
};

enum class Extensibility : std::uint8_t { kFinal, kAppendable, kMutable };

struct StructInfo;
struct EnumInfo;

/// The C layout of one value.
struct TypeRef {
  Kind kind;
  std::uint32_t size;            ///< sizeof the C value [bytes]
  std::uint32_t bound;           ///< string/sequence bound (0 = unbounded); array length
  const TypeRef* element;        ///< element of a sequence or array
  const StructInfo* structure;   ///< kStruct
  const EnumInfo* enumeration;   ///< kEnum
};

struct FieldInfo {
  const char* name;
  std::uint32_t offset;  ///< offsetof in the C struct [bytes]
  TypeRef type;
  bool key;
};

struct Enumerator {
  const char* name;
  std::int32_t value;
};

struct EnumInfo {
  const char* name;  ///< IDL scoped name, "cairn::rpc::StatusCode"
  const Enumerator* values;
  std::uint32_t count;

  std::span<const Enumerator> Values() const { return {values, count}; }
};

struct StructInfo {
  const char* name;    ///< IDL scoped name, "sensor_msgs::msg::dds_::PointCloud2_"
  const char* c_name;  ///< C type name, "sensor_msgs_msg_dds__PointCloud2_"
  std::uint32_t size;
  std::uint32_t align;
  const FieldInfo* fields;
  std::uint32_t field_count;
  const dds_topic_descriptor* descriptor;  ///< null for @nested types
  Extensibility extensibility;

  std::span<const FieldInfo> Fields() const { return {fields, field_count}; }
  /// The field called `field_name`, or null.
  const FieldInfo* Field(std::string_view field_name) const;
};

/// Specialised by the generated code for every IDL struct: `Reflect<T>::Info()`.
template <class T>
struct Reflect;

template <class T>
concept Reflected = requires { { Reflect<T>::Info() } -> std::same_as<const StructInfo&>; };

/// Every struct of the project's IDL, sorted by scoped name.
std::span<const StructInfo* const> AllTypes();

/// Looks a type up by IDL scoped name ("cairn::rpc::HealthRequest") or C name; null if unknown.
const StructInfo* FindType(std::string_view name);

}  // namespace cairn::wire
