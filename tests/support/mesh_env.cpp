#include "support/mesh_env.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <memory>
#include <random>

namespace cairn::testing {

const std::string& TestRunTag() {
  static const std::string tag = [] {
    std::random_device rd;
    return "test-" + std::to_string(getpid()) + "-" + std::to_string(rd() % 100000);
  }();
  return tag;
}

mesh::Domain& TestDomain() {
  static mesh::Domain* domain = [] {
    mesh::MeshConfig config;
    config.run_tag = TestRunTag();
    config.lease_s = 2.0;
    return new mesh::Domain(config);  // lives until exit: participants are torn down first
  }();
  return *domain;
}

std::string UniqueName(const std::string& prefix) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string full = info ? std::string(info->test_suite_name()) + "." + info->name() : "x";
  std::uint32_t h = 2166136261u;  // FNV-1a: short, stable, distinct per test
  for (unsigned char c : full) h = (h ^ c) * 16777619u;
  std::string head = info ? info->name() : "x";
  head = head.substr(0, 24);
  char hash[16];
  std::snprintf(hash, sizeof(hash), "%08x", h);
  std::string name = prefix + "_" + head + "_" + hash;
  for (char& c : name) {
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '/') c = '_';
  }
  return name;
}

}  // namespace cairn::testing
