#include "cairn/wire/json.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <string_view>

#include "cairn/wire/sample.hpp"
#include "dds/dds.h"

namespace cairn::wire {
namespace {

using nlohmann::json;

struct GenericSequence {
  std::uint32_t _maximum;
  std::uint32_t _length;
  unsigned char* _buffer;
  bool _release;
};

template <class T>
T Load(const void* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}
template <class T>
void Store(void* p, T v) {
  std::memcpy(p, &v, sizeof(T));
}

bool IsByte(const TypeRef& t) { return t.kind == Kind::kUInt8 || t.kind == Kind::kInt8; }

json FloatToJson(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "Infinity" : "-Infinity";
  return v;
}

json ValueToJson(const TypeRef& t, const void* p, const JsonOptions& opt) {
  switch (t.kind) {
    case Kind::kBool: return Load<bool>(p);
    case Kind::kChar: return std::string(1, Load<char>(p));
    case Kind::kInt8: return Load<std::int8_t>(p);
    case Kind::kUInt8: return Load<std::uint8_t>(p);
    case Kind::kInt16: return Load<std::int16_t>(p);
    case Kind::kUInt16: return Load<std::uint16_t>(p);
    case Kind::kInt32: return Load<std::int32_t>(p);
    case Kind::kUInt32: return Load<std::uint32_t>(p);
    case Kind::kInt64: return Load<std::int64_t>(p);
    case Kind::kUInt64: return Load<std::uint64_t>(p);
    case Kind::kFloat: return FloatToJson(Load<float>(p));
    case Kind::kDouble: return FloatToJson(Load<double>(p));
    case Kind::kString: {
      const char* s = Load<const char*>(p);
      return s ? std::string(s) : std::string();
    }
    case Kind::kBoundedString: return std::string(static_cast<const char*>(p), strnlen(static_cast<const char*>(p), t.size));
    case Kind::kEnum: {
      const std::int32_t v = Load<std::int32_t>(p);
      for (const Enumerator& e : t.enumeration->Values()) {
        if (e.value == v) return e.name;
      }
      return v;
    }
    case Kind::kStruct: return ToJson(*t.structure, p, opt);
    case Kind::kSequence: {
      const auto& seq = *static_cast<const GenericSequence*>(p);
      if (IsByte(*t.element) && opt.bytes_as_base64) {
        if (opt.max_elements && seq._length > opt.max_elements) return "<" + std::to_string(seq._length) + " bytes>";
        return Base64Encode(seq._buffer, seq._length);
      }
      if (opt.max_elements && seq._length > opt.max_elements) return "<" + std::to_string(seq._length) + " elements>";
      json arr = json::array();
      for (std::uint32_t i = 0; i < seq._length; ++i) arr.push_back(ValueToJson(*t.element, seq._buffer + std::size_t{i} * t.element->size, opt));
      return arr;
    }
    case Kind::kArray: {
      json arr = json::array();
      const auto* base = static_cast<const unsigned char*>(p);
      for (std::uint32_t i = 0; i < t.bound; ++i) arr.push_back(ValueToJson(*t.element, base + std::size_t{i} * t.element->size, opt));
      return arr;
    }
  }
  return nullptr;
}

std::string TypeOf(const json& j) {
  if (j.is_string()) return "the string " + j.dump();
  if (j.is_boolean()) return j.dump();
  if (j.is_number()) return "the number " + j.dump();
  if (j.is_null()) return "null";
  if (j.is_array()) return "an array";
  return "an object";
}

Error Bad(const std::string& path, const std::string& what) { return Error{(path.empty() ? "message" : path) + ": " + what}; }

template <class I>
Result<void> StoreInteger(const json& j, void* p, const std::string& path) {
  if (!j.is_number_integer()) {
    if (j.is_number_float()) {
      const double d = j.get<double>();
      if (std::floor(d) == d && std::isfinite(d)) {
        // Integral floats ("3.0") are accepted when they are exactly representable.
        // The upper bound is 2^digits exactly: max() itself rounds up to it as a double.
        if (d < static_cast<double>(std::numeric_limits<I>::min()) || d >= std::ldexp(1.0, std::numeric_limits<I>::digits))
          return Bad(path, "value " + j.dump() + " is out of range");
        Store<I>(p, static_cast<I>(d));
        return Ok();
      }
    }
    return Bad(path, "expected an integer, got " + TypeOf(j));
  }
  if (j.is_number_unsigned()) {
    const auto v = j.get<std::uint64_t>();
    if (v > static_cast<std::uint64_t>(std::numeric_limits<I>::max())) return Bad(path, "value " + j.dump() + " is out of range");
    Store<I>(p, static_cast<I>(v));
  } else {
    const auto v = j.get<std::int64_t>();
    if constexpr (std::is_unsigned_v<I>) {
      if (v < 0) return Bad(path, "value " + j.dump() + " is out of range (must be >= 0)");
      if (static_cast<std::uint64_t>(v) > std::numeric_limits<I>::max()) return Bad(path, "value " + j.dump() + " is out of range");
    } else {
      if (v < std::numeric_limits<I>::min() || v > std::numeric_limits<I>::max()) return Bad(path, "value " + j.dump() + " is out of range");
    }
    Store<I>(p, static_cast<I>(v));
  }
  return Ok();
}

Result<double> FloatFromJson(const json& j, const std::string& path) {
  if (j.is_number()) return j.get<double>();
  if (j.is_string()) {
    const auto& s = j.get_ref<const std::string&>();
    if (s == "NaN") return std::numeric_limits<double>::quiet_NaN();
    if (s == "Infinity") return std::numeric_limits<double>::infinity();
    if (s == "-Infinity") return -std::numeric_limits<double>::infinity();
  }
  return Bad(path, "expected a number, got " + TypeOf(j));
}

Result<void> ValueFromJson(const TypeRef& t, const json& j, void* p, const std::string& path);

Result<void> ElementsFromJson(const TypeRef& elem, const json& j, unsigned char* base, std::uint32_t n, const std::string& path) {
  for (std::uint32_t i = 0; i < n; ++i) {
    if (auto r = ValueFromJson(elem, j[i], base + std::size_t{i} * elem.size, path + "[" + std::to_string(i) + "]"); !r) return r;
  }
  return Ok();
}

Result<void> ValueFromJson(const TypeRef& t, const json& j, void* p, const std::string& path) {
  switch (t.kind) {
    case Kind::kBool:
      if (!j.is_boolean()) return Bad(path, "expected true or false, got " + TypeOf(j));
      Store<bool>(p, j.get<bool>());
      return Ok();
    case Kind::kChar:
      if (!j.is_string() || j.get_ref<const std::string&>().size() != 1) return Bad(path, "expected a one-character string, got " + TypeOf(j));
      Store<char>(p, j.get_ref<const std::string&>()[0]);
      return Ok();
    case Kind::kInt8: return StoreInteger<std::int8_t>(j, p, path);
    case Kind::kUInt8: return StoreInteger<std::uint8_t>(j, p, path);
    case Kind::kInt16: return StoreInteger<std::int16_t>(j, p, path);
    case Kind::kUInt16: return StoreInteger<std::uint16_t>(j, p, path);
    case Kind::kInt32: return StoreInteger<std::int32_t>(j, p, path);
    case Kind::kUInt32: return StoreInteger<std::uint32_t>(j, p, path);
    case Kind::kInt64: return StoreInteger<std::int64_t>(j, p, path);
    case Kind::kUInt64: return StoreInteger<std::uint64_t>(j, p, path);
    case Kind::kFloat: {
      auto v = FloatFromJson(j, path);
      if (!v) return Error{v.error()};
      Store<float>(p, static_cast<float>(*v));
      return Ok();
    }
    case Kind::kDouble: {
      auto v = FloatFromJson(j, path);
      if (!v) return Error{v.error()};
      Store<double>(p, *v);
      return Ok();
    }
    case Kind::kString:
      if (!j.is_string()) return Bad(path, "expected a string, got " + TypeOf(j));
      SetString(*static_cast<char**>(p), j.get_ref<const std::string&>());
      return Ok();
    case Kind::kBoundedString: {
      if (!j.is_string()) return Bad(path, "expected a string, got " + TypeOf(j));
      const auto& s = j.get_ref<const std::string&>();
      if (s.size() > t.bound) return Bad(path, "string of " + std::to_string(s.size()) + " characters exceeds its bound " + std::to_string(t.bound));
      if (s.find('\0') != std::string::npos) return Bad(path, "string contains a NUL character");
      std::memset(p, 0, t.size);
      std::memcpy(p, s.data(), s.size());
      return Ok();
    }
    case Kind::kEnum: {
      if (j.is_string()) {
        for (const Enumerator& e : t.enumeration->Values()) {
          if (j.get_ref<const std::string&>() == e.name) {
            Store<std::int32_t>(p, e.value);
            return Ok();
          }
        }
      } else if (j.is_number_integer()) {
        for (const Enumerator& e : t.enumeration->Values()) {
          if (j.get<std::int64_t>() == e.value) {
            Store<std::int32_t>(p, e.value);
            return Ok();
          }
        }
      }
      std::string names;
      for (const Enumerator& e : t.enumeration->Values()) names += (names.empty() ? "" : ", ") + std::string(e.name);
      return Bad(path, TypeOf(j) + " is not a " + t.enumeration->name + " (one of " + names + ")");
    }
    case Kind::kStruct: {
      auto r = FromJson(*t.structure, j, p);
      if (!r) return Error{path.empty() ? r.error() : path + "." + r.error()};
      return Ok();
    }
    case Kind::kSequence: {
      std::string bytes;
      const json* arr = &j;
      std::uint32_t n = 0;
      if (IsByte(*t.element) && j.is_string()) {
        auto decoded = Base64Decode(j.get_ref<const std::string&>());
        if (!decoded) return Bad(path, decoded.error());
        bytes = std::move(*decoded);
        n = static_cast<std::uint32_t>(bytes.size());
      } else if (j.is_array()) {
        if (j.size() > std::numeric_limits<std::uint32_t>::max()) return Bad(path, "too many elements");
        n = static_cast<std::uint32_t>(j.size());
      } else {
        return Bad(path, std::string("expected an array") + (IsByte(*t.element) ? " or a base64 string" : "") + ", got " + TypeOf(j));
      }
      if (t.bound && n > t.bound) return Bad(path, std::to_string(n) + " elements exceed the bound " + std::to_string(t.bound));
      ResizeSequence(p, *t.element, n);
      auto& seq = *static_cast<GenericSequence*>(p);
      if (!bytes.empty() || (IsByte(*t.element) && j.is_string())) {
        if (n) std::memcpy(seq._buffer, bytes.data(), n);
        return Ok();
      }
      return ElementsFromJson(*t.element, *arr, seq._buffer, n, path);
    }
    case Kind::kArray:
      if (!j.is_array()) return Bad(path, "expected an array of " + std::to_string(t.bound) + " elements, got " + TypeOf(j));
      if (j.size() != t.bound) return Bad(path, "expected " + std::to_string(t.bound) + " elements, got " + std::to_string(j.size()));
      return ElementsFromJson(*t.element, j, static_cast<unsigned char*>(p), t.bound, path);
  }
  return Bad(path, "unsupported type");
}

constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

}  // namespace

json ToJson(const StructInfo& info, const void* sample, const JsonOptions& options) {
  json out = json::object();
  const auto* base = static_cast<const unsigned char*>(sample);
  for (const FieldInfo& f : info.Fields()) out[f.name] = ValueToJson(f.type, base + f.offset, options);
  return out;
}

Result<void> FromJson(const StructInfo& info, const json& j, void* sample) {
  if (!j.is_object()) return Error{std::string("expected an object for ") + info.name + ", got " + TypeOf(j)};
  auto* base = static_cast<unsigned char*>(sample);
  for (auto it = j.begin(); it != j.end(); ++it) {
    const FieldInfo* f = info.Field(it.key());
    if (!f) {
      std::string names;
      for (const FieldInfo& g : info.Fields()) names += (names.empty() ? "" : ", ") + std::string(g.name);
      return Error{it.key() + ": not a field of " + info.name + " (fields: " + names + ")"};
    }
    if (auto r = ValueFromJson(f->type, it.value(), base + f->offset, f->name); !r) return r;
  }
  return Ok();
}

std::string Base64Encode(const std::uint8_t* data, std::size_t size) {
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  for (std::size_t i = 0; i < size; i += 3) {
    const std::uint32_t n = (std::uint32_t{data[i]} << 16) | (i + 1 < size ? std::uint32_t{data[i + 1]} << 8 : 0) |
                            (i + 2 < size ? data[i + 2] : 0);
    out += kAlphabet[(n >> 18) & 63];
    out += kAlphabet[(n >> 12) & 63];
    out += i + 1 < size ? kAlphabet[(n >> 6) & 63] : '=';
    out += i + 2 < size ? kAlphabet[n & 63] : '=';
  }
  return out;
}

Result<std::string> Base64Decode(std::string_view text) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+' || c == '-') return 62;
    if (c == '/' || c == '_') return 63;
    return -1;
  };
  while (!text.empty() && text.back() == '=') text.remove_suffix(1);
  if (text.size() % 4 == 1) return Error{"invalid base64 length"};
  std::string out;
  out.reserve(text.size() * 3 / 4);
  std::uint32_t acc = 0;
  int bits = 0;
  for (char c : text) {
    const int v = value(c);
    if (v < 0) return Error{std::string("invalid base64 character '") + c + "'"};
    acc = (acc << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((acc >> bits) & 0xff);
    }
  }
  return out;
}

}  // namespace cairn::wire
