// CDR encoding of samples with Cyclone DDS's own serializer, wrapped with the 4-byte RTPS
// encapsulation header, exactly as a writer puts it on the wire. Used to size traffic, to tunnel
// messages through the radio relay, and to store messages on disk.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "cairn/result.hpp"
#include "cairn/wire/reflect.hpp"

namespace cairn::wire {

/// 1 or 2: the lowest XCDR version that can encode the type (2 when anything in it is
/// @appendable or @mutable). Writers use it as their data representation.
std::uint32_t XcdrVersion(const StructInfo& info);

/// Serializes `sample` (little-endian) with its encapsulation header; fails on a violated bound.
Result<std::vector<std::uint8_t>> Serialize(const StructInfo& info, const void* sample);

/// The size Serialize would produce [bytes], without keeping the bytes.
Result<std::size_t> SerializedSize(const StructInfo& info, const void* sample);

/// Validates `bytes` (header, bounds, lengths, byte order) and decodes them into `sample`, which
/// must be empty (zeroed). On failure `sample` may hold partial contents: FreeContents it.
Result<void> Deserialize(const StructInfo& info, std::span<const std::uint8_t> bytes, void* sample);

template <Reflected T>
Result<std::vector<std::uint8_t>> Serialize(const T& sample) {
  return Serialize(Reflect<T>::Info(), &sample);
}

}  // namespace cairn::wire
