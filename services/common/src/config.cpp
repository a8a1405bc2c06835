#include "cairn/mesh/config.hpp"

#include <cctype>
#include <charconv>
#include <cstdlib>
#include <sstream>
#include <string_view>

namespace cairn::mesh {
namespace {

bool ValidTag(std::string_view tag) {
  if (tag.empty() || tag.size() > 64) return false;
  for (char c : tag) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.')) return false;
  }
  return true;
}

}  // namespace

Result<MeshConfig> MeshConfig::FromEnvironment() {
  MeshConfig config;
  if (const char* tag = std::getenv("CAIRN_RUN_TAG"); tag && *tag) {
    if (!ValidTag(tag)) {
      return Error{std::string("CAIRN_RUN_TAG='") + tag + "': use 1-64 letters, digits, '-', '_' or '.'"};
    }
    config.run_tag = tag;
  }
  if (const char* id = std::getenv("CAIRN_DOMAIN_ID"); id && *id) {
    const std::string_view s(id);
    std::uint32_t value = 0;
    auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
    if (ec != std::errc() || end != s.data() + s.size() || value > 230) {
      return Error{std::string("CAIRN_DOMAIN_ID='") + id + "': expected an integer in [0, 230]"};
    }
    config.domain_id = value;
  }
  if (const char* lease = std::getenv("CAIRN_LEASE_S"); lease && *lease) {
    char* end = nullptr;
    const double v = std::strtod(lease, &end);
    if (end == lease || *end != '\0' || !(v >= 0.5 && v <= 600)) {
      return Error{std::string("CAIRN_LEASE_S='") + lease + "': expected seconds in [0.5, 600]"};
    }
    config.lease_s = v;
  }
  if (const char* profile = std::getenv("CAIRN_DDS_PROFILE"); profile && *profile) {
    const std::string_view p(profile);
    if (p == "loopback") {
      config.profile = Profile::kLoopback;
    } else if (p == "system") {
      config.profile = Profile::kSystem;
    } else {
      return Error{std::string("CAIRN_DDS_PROFILE='") + profile + "': expected 'loopback' or 'system'"};
    }
  }
  return config;
}

std::string CycloneXml(const MeshConfig& c) {
  if (c.profile == MeshConfig::Profile::kSystem) return {};
  std::ostringstream x;
  x << "<CycloneDDS><Domain Id=\"any\">"
    << "<General><Interfaces><NetworkInterface name=\"" << c.interface << "\"/></Interfaces>"
    << "<AllowMulticast>false</AllowMulticast>"
    << "<MaxMessageSize>" << c.max_message_bytes << "B</MaxMessageSize>"
    << "<FragmentSize>" << (c.max_message_bytes - 1000) << "B</FragmentSize></General>"
    << "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
    << "<MaxAutoParticipantIndex>" << c.max_participant_index << "</MaxAutoParticipantIndex>"
    << "<Peers>";
  for (const std::string& peer : c.peers) x << "<Peer address=\"" << peer << "\"/>";
  x << "</Peers><Tag>cairn-" << c.run_tag << "</Tag>"
    << "<LeaseDuration>" << static_cast<long>(c.lease_s * 1000) << "ms</LeaseDuration></Discovery>"
    << "<Internal><SocketReceiveBufferSize min=\"default\" max=\"" << c.socket_buffer_bytes << "B\"/></Internal>"
    << "</Domain></CycloneDDS>";
  return x.str();
}

}  // namespace cairn::mesh
