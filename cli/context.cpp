#include "context.hpp"

#include <unistd.h>

#include <cstdio>

#include <algorithm>
#include <iostream>
#include <thread>

#include "cairn/mesh/config.hpp"
#include "cairn/sim/lidar.hpp"

namespace cairn::cli {

void Context::AddGlobalOptions(CLI::App& app) {
  app.add_option_function<std::string>(
         "--tag", [this](const std::string& t) { tag_ = t; },
         "mesh run tag to join (default: $CAIRN_RUN_TAG, else 'default')")
      ->type_name("TAG");
}

const mesh::MeshConfig& Context::config() {
  if (!config_) {
    auto c = mesh::MeshConfig::FromEnvironment();
    if (!c) throw Failure(c.error(), 2);
    if (tag_) {
      setenv("CAIRN_RUN_TAG", tag_->c_str(), 1);
      auto with_tag = mesh::MeshConfig::FromEnvironment();
      if (!with_tag) throw Failure("--tag: " + with_tag.error(), 2);
      c = std::move(with_tag);
    }
    config_ = *c;
  }
  return *config_;
}

mesh::Domain& Context::domain() {
  if (!domain_) domain_ = std::make_unique<mesh::Domain>(config());
  return *domain_;
}

mesh::Participant& Context::participant() {
  if (!participant_) participant_ = std::make_unique<mesh::Participant>(domain(), "cairn-cli");
  return *participant_;
}

mesh::ServiceRecord Context::Resolve(const std::string& name, std::chrono::milliseconds wait) {
  mesh::Directory dir(participant());
  const auto end = std::chrono::steady_clock::now() + wait;
  std::vector<mesh::ServiceRecord> live;
  for (;;) {
    live = dir.Live();
    for (const auto& r : live) {
      if (r.instance == name) return r;
    }
    std::vector<mesh::ServiceRecord> by_service;
    for (const auto& r : live) {
      if (r.service == name) by_service.push_back(r);
    }
    if (by_service.size() == 1) return by_service.front();
    if (by_service.size() > 1) {
      if (std::all_of(by_service.begin(), by_service.end(), [](const auto& r) { return r.stateless; })) {
        return by_service.front();
      }
      std::string names;
      for (const auto& r : by_service) names += (names.empty() ? "" : ", ") + r.instance;
      throw Failure("'" + name + "' is ambiguous: " + names + " (name the instance)", 2);
    }
    if (std::chrono::steady_clock::now() >= end || interrupted()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  std::string names;
  for (const auto& r : live) names += (names.empty() ? "" : ", ") + r.instance;
  throw Failure("no live service '" + name + "' on mesh tag '" + config().run_tag + "'" +
                (names.empty() ? std::string(" (none is running)") : " (live: " + names + ")"));
}

CLI::Validator LidarCheck() {
  return CLI::Validator(
      [](std::string& value) {
        const auto model = sim::LidarPreset(value);
        return model.ok() ? std::string() : model.error();
      },
      "LIDAR");
}

std::string Dump(const nlohmann::json& j, int indent) {
  return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

void PrintTable(const std::vector<std::vector<std::string>>& rows) {
  std::vector<std::size_t> width;
  for (const auto& row : rows) {
    if (width.size() < row.size()) width.resize(row.size(), 0);
    for (std::size_t i = 0; i < row.size(); ++i) width[i] = std::max(width[i], row[i].size());
  }
  for (const auto& row : rows) {
    std::string line;
    for (std::size_t i = 0; i < row.size(); ++i) {
      line += row[i];
      if (i + 1 < row.size()) line += std::string(width[i] - row[i].size() + 2, ' ');
    }
    std::cout << line << "\n";
  }
}

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

std::string BinDir() {
  char self[4096];
  const ssize_t n = readlink("/proc/self/exe", self, sizeof(self) - 1);
  if (n <= 0) return ".";
  const std::string path(self, static_cast<std::size_t>(n));
  return path.substr(0, path.find_last_of('/'));
}

}  // namespace cairn::cli
