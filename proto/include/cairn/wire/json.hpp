// JSON <-> sample codec driven by the generated reflection, so it follows the IDL by construction.
//
// Mapping (close to the proto3 JSON mapping): structs are objects with the IDL field names; enums
// are enumerator names; octet/uint8 sequences are base64 strings; other sequences and arrays are
// arrays; NaN and infinities are the strings "NaN", "Infinity", "-Infinity". Decoding rejects
// unknown fields, wrong types, out-of-range integers and over-bound strings or sequences, naming
// the field path; fields left out stay zero.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "cairn/result.hpp"
#include "cairn/wire/reflect.hpp"

namespace cairn::wire {

struct JsonOptions {
  bool bytes_as_base64 = true;      ///< octet sequences as base64 (else arrays of numbers)
  std::uint32_t max_elements = 0;   ///< longer sequences print as "<N elements>"; 0 = all
};

nlohmann::json ToJson(const StructInfo& info, const void* sample, const JsonOptions& options = {});

/// Fills the zeroed `sample` from `json`. On error the sample may hold partial contents.
Result<void> FromJson(const StructInfo& info, const nlohmann::json& json, void* sample);

template <Reflected T>
nlohmann::json ToJson(const T& sample, const JsonOptions& options = {}) {
  return ToJson(Reflect<T>::Info(), &sample, options);
}

std::string Base64Encode(const std::uint8_t* data, std::size_t size);
Result<std::string> Base64Decode(std::string_view text);

}  // namespace cairn::wire
