// The benchmark data beside the project (../shared/data, absent from a user's clone): tests that
// need it skip with a message naming the missing file.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace cairn::testing {

/// `relative` under the shared data folder ($CAIRN_SHARED_DIR/data, set by ctest).
inline std::string SharedData(const std::string& relative) {
  const char* shared = std::getenv("CAIRN_SHARED_DIR");
  return std::string(shared ? shared : CAIRN_SOURCE_DIR "/../shared") + "/data/" + relative;
}

}  // namespace cairn::testing

/// Skips the test when the shared file is absent; else binds `var` to its path.
#define CAIRN_REQUIRE_SHARED(var, relative)                                                       \
  const std::string var = ::cairn::testing::SharedData(relative);                                 \
  if (!std::filesystem::exists(var)) GTEST_SKIP() << "no " << var << " (../shared/data is not part of a clone)"
