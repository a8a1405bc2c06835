// What every fuzz target shares: the input as a file for the readers that take a path, and a
// choice among alternatives taken from the input's first byte.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <set>
#include <span>
#include <string>
#include <system_error>

namespace cairn::fuzz {

/// The files AsFile wrote, removed when the process ends (a fuzz pass leaves nothing behind).
class TemporaryFiles {
 public:
  ~TemporaryFiles() {
    std::error_code ignored;
    for (const std::string& p : paths_) std::filesystem::remove(p, ignored);
  }
  void Add(const std::string& path) { paths_.insert(path); }

 private:
  std::set<std::string> paths_;
};

/// The input written to one file per process and extension (readers dispatch on it), rewritten
/// for every input: the readers under test take paths, as users give them.
inline std::string AsFile(const std::uint8_t* data, std::size_t size, const std::string& extension) {
  static TemporaryFiles written;
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("cairn_fuzz_" + std::to_string(::getpid()) + extension))
                               .string();
  written.Add(path);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) __builtin_trap();  // no temporary directory: nothing can be tested
  if (size > 0 && std::fwrite(data, 1, size, f) != size) __builtin_trap();
  std::fclose(f);
  return path;
}

/// The first byte picks one of `count` alternatives; the rest is the payload.
struct Choice {
  std::size_t index;
  std::span<const std::uint8_t> rest;
};
inline Choice Choose(const std::uint8_t* data, std::size_t size, std::size_t count) {
  if (size == 0 || count == 0) return {0, {}};
  return {data[0] % count, {data + 1, size - 1}};
}

}  // namespace cairn::fuzz
