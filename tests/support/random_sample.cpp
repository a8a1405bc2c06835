#include "support/random_sample.hpp"

#include <cstring>
#include <string>

#include "cairn/wire/sample.hpp"

namespace cairn::testing {
namespace {

using wire::Kind;
using wire::TypeRef;

struct GenericSequence {
  std::uint32_t _maximum;
  std::uint32_t _length;
  unsigned char* _buffer;
  bool _release;
};

template <class T>
void Put(void* p, T v) {
  std::memcpy(p, &v, sizeof(T));
}

std::string RandomText(std::mt19937_64& rng, std::uint32_t max_len) {
  std::uniform_int_distribution<std::uint32_t> len(0, max_len);
  std::uniform_int_distribution<int> ch('a', 'z');
  std::string s(len(rng), ' ');
  for (char& c : s) c = static_cast<char>(ch(rng));
  return s;
}

void FillValue(const TypeRef& t, void* p, std::mt19937_64& rng, const RandomFillOptions& o) {
  auto bits = [&rng] { return rng(); };
  switch (t.kind) {
    case Kind::kBool: Put<bool>(p, bits() & 1); break;
    case Kind::kChar: Put<char>(p, static_cast<char>('A' + bits() % 26)); break;
    case Kind::kInt8: Put<std::int8_t>(p, static_cast<std::int8_t>(bits())); break;
    case Kind::kUInt8: Put<std::uint8_t>(p, static_cast<std::uint8_t>(bits())); break;
    case Kind::kInt16: Put<std::int16_t>(p, static_cast<std::int16_t>(bits())); break;
    case Kind::kUInt16: Put<std::uint16_t>(p, static_cast<std::uint16_t>(bits())); break;
    case Kind::kInt32: Put<std::int32_t>(p, static_cast<std::int32_t>(bits())); break;
    case Kind::kUInt32: Put<std::uint32_t>(p, static_cast<std::uint32_t>(bits())); break;
    case Kind::kInt64: Put<std::int64_t>(p, static_cast<std::int64_t>(bits())); break;
    case Kind::kUInt64: Put<std::uint64_t>(p, bits()); break;
    case Kind::kFloat: Put<float>(p, std::uniform_real_distribution<float>(-1e3f, 1e3f)(rng)); break;
    case Kind::kDouble: Put<double>(p, std::uniform_real_distribution<double>(-1e6, 1e6)(rng)); break;
    case Kind::kString: wire::SetString(*static_cast<char**>(p), RandomText(rng, o.max_string)); break;
    case Kind::kBoundedString: {
      const std::string s = RandomText(rng, std::min(t.bound, o.max_string));
      std::memcpy(p, s.data(), s.size());
      break;
    }
    case Kind::kEnum: {
      const auto values = t.enumeration->Values();
      Put<std::int32_t>(p, values[bits() % values.size()].value);
      break;
    }
    case Kind::kStruct: RandomFill(*t.structure, p, rng, o); break;
    case Kind::kSequence: {
      std::uint32_t n = static_cast<std::uint32_t>(bits() % (o.max_sequence + 1));
      if (t.bound) n = std::min(n, t.bound);
      wire::ResizeSequence(p, *t.element, n);
      auto& seq = *static_cast<GenericSequence*>(p);
      for (std::uint32_t i = 0; i < n; ++i) FillValue(*t.element, seq._buffer + std::size_t{i} * t.element->size, rng, o);
      break;
    }
    case Kind::kArray:
      for (std::uint32_t i = 0; i < t.bound; ++i) {
        FillValue(*t.element, static_cast<unsigned char*>(p) + std::size_t{i} * t.element->size, rng, o);
      }
      break;
  }
}

}  // namespace

void RandomFill(const wire::StructInfo& info, void* sample, std::mt19937_64& rng, const RandomFillOptions& options) {
  for (const wire::FieldInfo& f : info.Fields()) {
    FillValue(f.type, static_cast<unsigned char*>(sample) + f.offset, rng, options);
  }
}

}  // namespace cairn::testing
