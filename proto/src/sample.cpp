#include "cairn/wire/sample.hpp"

#include <cassert>
#include <cstdlib>
#include <new>

#include "dds/dds.h"

namespace cairn::wire {
namespace {

struct GenericSequence {
  std::uint32_t _maximum;
  std::uint32_t _length;
  unsigned char* _buffer;
  bool _release;
};
static_assert(sizeof(GenericSequence) == sizeof(dds_sequence_t));

bool OwnsMemory(const TypeRef& type) {
  switch (type.kind) {
    case Kind::kString:
    case Kind::kSequence:
      return true;
    case Kind::kArray:
      return OwnsMemory(*type.element);
    case Kind::kStruct:
      for (const FieldInfo& f : type.structure->Fields()) {
        if (OwnsMemory(f.type)) return true;
      }
      return false;
    default:
      return false;
  }
}

}  // namespace

void FreeValue(const TypeRef& type, void* value) {
  auto* bytes = static_cast<unsigned char*>(value);
  switch (type.kind) {
    case Kind::kString: {
      char*& s = *static_cast<char**>(value);
      dds_free(s);
      s = nullptr;
      return;
    }
    case Kind::kSequence: {
      auto& seq = *static_cast<GenericSequence*>(value);
      if (seq._buffer && OwnsMemory(*type.element)) {
        const std::uint32_t n = std::max(seq._maximum, seq._length);
        for (std::uint32_t i = 0; i < n; ++i) FreeValue(*type.element, seq._buffer + std::size_t{i} * type.element->size);
      }
      if (seq._release) dds_free(seq._buffer);
      seq = GenericSequence{};
      return;
    }
    case Kind::kArray:
      if (OwnsMemory(*type.element)) {
        for (std::uint32_t i = 0; i < type.bound; ++i) FreeValue(*type.element, bytes + std::size_t{i} * type.element->size);
      }
      std::memset(value, 0, type.size);
      return;
    case Kind::kStruct:
      FreeContents(*type.structure, value);
      return;
    default:
      std::memset(value, 0, type.size);
      return;
  }
}

void FreeContents(const StructInfo& info, void* sample) {
  auto* bytes = static_cast<unsigned char*>(sample);
  for (const FieldInfo& f : info.Fields()) FreeValue(f.type, bytes + f.offset);
  std::memset(sample, 0, info.size);
}

void ResizeSequence(void* sequence, const TypeRef& element, std::uint32_t length) {
  auto& seq = *static_cast<GenericSequence*>(sequence);
  if (length == seq._length && (seq._release || length == 0)) return;
  const std::size_t elem = element.size;
  auto* buffer = static_cast<unsigned char*>(length ? dds_alloc(std::size_t{length} * elem) : nullptr);  // zeroed
  if (length && !buffer) throw std::bad_alloc();
  const std::uint32_t keep = std::min(length, seq._length);
  if (keep) std::memcpy(buffer, seq._buffer, std::size_t{keep} * elem);
  if (seq._buffer && OwnsMemory(element)) {
    if (seq._release) {
      // Elements [keep, max) are dropped; [0, keep) moved to the new buffer.
      const std::uint32_t n = std::max(seq._maximum, seq._length);
      for (std::uint32_t i = keep; i < n; ++i) FreeValue(element, seq._buffer + std::size_t{i} * elem);
    } else {
      // A borrowed buffer: deep ownership stays with its owner, so nothing of it may be kept.
      std::memset(buffer, 0, std::size_t{keep} * elem);
    }
  }
  if (seq._release) dds_free(seq._buffer);
  seq._buffer = buffer;
  seq._length = length;
  seq._maximum = length;
  seq._release = length > 0;
}

void SetString(char*& field, std::string_view value) {
  char* copy = static_cast<char*>(dds_alloc(value.size() + 1));
  if (!copy) throw std::bad_alloc();
  std::memcpy(copy, value.data(), value.size());
  copy[value.size()] = '\0';
  dds_free(field);
  field = copy;
}

DynamicSample::DynamicSample(const StructInfo& info) : info_(&info), data_(dds_alloc(info.size)) {
  if (!data_) throw std::bad_alloc();
}

DynamicSample::~DynamicSample() {
  if (data_) {
    FreeContents(*info_, data_);
    dds_free(data_);
  }
}

DynamicSample::DynamicSample(DynamicSample&& other) noexcept : info_(other.info_), data_(other.data_) {
  other.data_ = nullptr;
}

DynamicSample& DynamicSample::operator=(DynamicSample&& other) noexcept {
  std::swap(info_, other.info_);
  std::swap(data_, other.data_);
  return *this;
}

}  // namespace cairn::wire
