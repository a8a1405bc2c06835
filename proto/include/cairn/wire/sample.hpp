// Ownership of C samples of the IDL types, and helpers to fill their strings and sequences.
//
// Memory rules (those of the Cyclone DDS C binding): strings and sequence buffers are allocated
// with dds_alloc and owned by the sample; a sequence with `_release == false` does not own its
// buffer. A sample that is zero-initialised is valid and empty.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

#include "cairn/wire/reflect.hpp"

namespace cairn::wire {

/// Frees everything `sample` owns and zeroes it; the sample itself is not freed.
void FreeContents(const StructInfo& info, void* sample);

/// Frees what one value of `type` at `value` owns and zeroes it.
void FreeValue(const TypeRef& type, void* value);

/// A zero-initialised sample of a type known only at run time (CLI, radio, recorder).
class DynamicSample {
 public:
  explicit DynamicSample(const StructInfo& info);
  ~DynamicSample();
  DynamicSample(DynamicSample&& other) noexcept;
  DynamicSample& operator=(DynamicSample&& other) noexcept;
  DynamicSample(const DynamicSample&) = delete;
  DynamicSample& operator=(const DynamicSample&) = delete;

  const StructInfo& info() const { return *info_; }
  void* data() { return data_; }
  const void* data() const { return data_; }
  /// Frees the contents; the sample is empty again.
  void Clear() { FreeContents(*info_, data_); }

 private:
  const StructInfo* info_;
  void* data_;
};

/// A typed sample that owns its contents: `Owned<cairn_rpc_HealthReply> reply; reply->uptime_s = 1;`
template <Reflected T>
class Owned {
 public:
  Owned() { std::memset(static_cast<void*>(&value_), 0, sizeof(T)); }
  ~Owned() { FreeContents(Reflect<T>::Info(), &value_); }
  Owned(Owned&& other) noexcept : Owned() { Swap(other); }
  Owned& operator=(Owned&& other) noexcept {
    Swap(other);
    return *this;
  }
  Owned(const Owned&) = delete;
  Owned& operator=(const Owned&) = delete;

  T& operator*() { return value_; }
  const T& operator*() const { return value_; }
  T* operator->() { return &value_; }
  const T* operator->() const { return &value_; }
  T* get() { return &value_; }
  const T* get() const { return &value_; }

 private:
  void Swap(Owned& other) {
    std::swap_ranges(reinterpret_cast<unsigned char*>(&value_), reinterpret_cast<unsigned char*>(&value_) + sizeof(T),
                     reinterpret_cast<unsigned char*>(&other.value_));
  }
  T value_;
};

// ---- strings ----

/// Replaces an owned C string (unbounded IDL string).
void SetString(char*& field, std::string_view value);

/// Copies into a bounded IDL string; false (and the field unchanged) if it does not fit.
template <std::size_t N>
[[nodiscard]] bool SetString(char (&field)[N], std::string_view value) {
  if (value.size() >= N || value.find('\0') != std::string_view::npos) return false;
  std::memcpy(field, value.data(), value.size());
  std::memset(field + value.size(), 0, N - value.size());
  return true;
}

inline std::string_view View(const char* s) { return s ? std::string_view(s) : std::string_view(); }
template <std::size_t N>
std::string_view View(const char (&s)[N]) {
  return std::string_view(s, strnlen(s, N));
}

// ---- sequences ----

template <class Seq>
using SeqElement = std::remove_pointer_t<decltype(Seq::_buffer)>;

template <class Seq>
std::span<SeqElement<Seq>> Elements(Seq& seq) {
  return {seq._buffer, seq._length};
}
template <class Seq>
std::span<const SeqElement<Seq>> Elements(const Seq& seq) {
  return {seq._buffer, seq._length};
}

/// Resizes a sequence of `element`-typed values; new elements are zero, removed ones freed.
void ResizeSequence(void* seq, const TypeRef& element, std::uint32_t length);

namespace detail {
template <class E>
TypeRef ElementType() {
  if constexpr (Reflected<E>) {
    return {Kind::kStruct, sizeof(E), 0, nullptr, &Reflect<E>::Info(), nullptr};
  } else if constexpr (std::is_same_v<E, char*>) {
    return {Kind::kString, sizeof(E), 0, nullptr, nullptr, nullptr};
  } else {
    static_assert(!requires(E e) { e._buffer; }, "nested sequences: use ResizeSequence with the reflected TypeRef");
    static_assert(std::is_trivially_copyable_v<E>, "sequence of an unsupported element type");
    return {Kind::kUInt8, sizeof(E), 0, nullptr, nullptr, nullptr};  // plain bytes, nothing to free
  }
}
}  // namespace detail

/// `Resize(msg.vertices, 10)`: the sequence then owns a buffer of 10 zeroed elements.
template <class Seq>
std::span<SeqElement<Seq>> Resize(Seq& seq, std::uint32_t length) {
  static const TypeRef element = detail::ElementType<SeqElement<Seq>>();
  ResizeSequence(&seq, element, length);
  return Elements(seq);
}

/// Copies trivially copyable values into a sequence.
template <class Seq, class T>
void Assign(Seq& seq, std::span<const T> values) {
  static_assert(std::is_same_v<SeqElement<Seq>, T> && std::is_trivially_copyable_v<T>);
  auto out = Resize(seq, static_cast<std::uint32_t>(values.size()));
  if (!values.empty()) std::memcpy(out.data(), values.data(), values.size_bytes());
}

}  // namespace cairn::wire
