#include "support/mesh_env.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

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
  std::string name = prefix + "_" + (info ? std::string(info->test_suite_name()) + "_" + info->name() : "x");
  for (char& c : name) {
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '/') c = '_';
  }
  return name;
}

}  // namespace cairn::testing
