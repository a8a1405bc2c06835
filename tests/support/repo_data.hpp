// The benchmark data the repo ships (data/, provenance and terms in data/PROVENANCE.md): tests
// that use it fail, naming the file, when it is missing (a broken checkout, not a skip).
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace cairn::testing {

/// `relative` under the repo's data folder ($CAIRN_DATA_DIR, set by ctest; else the source tree's).
inline std::string RepoData(const std::string& relative) {
  const char* dir = std::getenv("CAIRN_DATA_DIR");
  return std::string(dir ? dir : CAIRN_SOURCE_DIR "/data") + "/" + relative;
}

}  // namespace cairn::testing

/// Binds `var` to the data file's path; the test fails when the file is absent.
#define CAIRN_REQUIRE_DATA(var, relative)                    \
  const std::string var = ::cairn::testing::RepoData(relative); \
  ASSERT_TRUE(std::filesystem::exists(var)) << "no " << var << " (data/ is part of the repo: is the checkout complete?)"
