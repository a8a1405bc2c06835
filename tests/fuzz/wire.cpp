// The wire: CDR samples of every type the mesh carries (Cyclone's deserializer behind our
// bounds checks), the JSON codec of `cairn call`, and the mapping service's FromWire / store
// decoders on samples that decoded. The first byte picks the type.
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>

#include "cairn/cloud_io/codec.hpp"
#include "cairn/wire/cdr.hpp"
#include "cairn/wire/json.hpp"
#include "cairn/wire/reflect.hpp"
#include "cairn/wire/sample.hpp"
#include "fuzz_input.hpp"

#if CAIRN_FUZZ_TEAM
#include "convert.hpp"
#endif

namespace {

using cairn::fuzz::Choose;
namespace wire = cairn::wire;

[[maybe_unused]] void Cdr(const std::uint8_t* data, std::size_t size) {
  const auto types = wire::AllTypes();
  const auto [index, rest] = Choose(data, size, types.size());
  if (types.empty()) return;
  wire::DynamicSample sample(*types[index]);
  if (wire::Deserialize(*types[index], rest, sample.data()).ok()) {
    // What decoded must encode again (the relay re-sends what it received).
    if (!wire::Serialize(*types[index], sample.data()).ok()) __builtin_trap();
  }
}

[[maybe_unused]] void Json(const std::uint8_t* data, std::size_t size) {
  const auto types = wire::AllTypes();
  const auto [index, rest] = Choose(data, size, types.size());
  if (types.empty()) return;
  const nlohmann::json j = nlohmann::json::parse(rest.begin(), rest.end(), nullptr, false);
  if (j.is_discarded()) return;
  wire::DynamicSample sample(*types[index]);
  if (wire::FromJson(*types[index], j, sample.data()).ok()) (void)wire::ToJson(*types[index], sample.data());
}

// The radio's cloud codec: the first byte picks the packing, the next two the point count.
[[maybe_unused]] void CloudCodec(const std::uint8_t* data, std::size_t size) {
  if (size < 3) return;
  const auto packing = (data[0] & 1) ? cairn::cloud_io::Packing::kZstd : cairn::cloud_io::Packing::kDeltaPlanes;
  const std::size_t points = data[1] | (std::size_t{data[2]} << 8);
  const auto xyz = cairn::cloud_io::DecodeQuantized({data + 3, size - 3}, points, packing);
  if (xyz.ok() && xyz->size() != 3 * points) __builtin_trap();
}

#if CAIRN_FUZZ_TEAM
template <class Wire>
void Team(std::span<const std::uint8_t> bytes, auto&& from_wire) {
  const wire::StructInfo& info = wire::Reflect<Wire>::Info();
  wire::DynamicSample sample(info);
  if (!wire::Deserialize(info, bytes, sample.data()).ok()) return;
  (void)from_wire(*static_cast<const Wire*>(sample.data()));
}

[[maybe_unused]] void TeamMessages(const std::uint8_t* data, std::size_t size) {
  namespace m = cairn::mapping_service;
  const auto [index, rest] = Choose(data, size, 12);
  auto plain = [](const auto& w) { return m::FromWire(w); };
  switch (index) {
    case 0: return Team<cairn_team_KeyframeOdometry>(rest, plain);
    case 1: return Team<cairn_team_Descriptor>(rest, plain);
    case 2: return Team<cairn_team_CloudRequest>(rest, plain);
    case 3: return Team<cairn_team_CloudReply>(rest, plain);
    case 4: return Team<cairn_team_LoopClosure>(rest, plain);
    case 5: return Team<cairn_team_SubgraphDelta>(rest, plain);
    case 6: return Team<cairn_team_SubgraphRequest>(rest, plain);
    case 7: return Team<cairn_team_TaskViewpoints>(rest, [](const auto& w) { return m::FromWire(w, "r9"); });
    case 8: return Team<sensor_msgs_msg_dds__PointCloud2_>(rest, [](const auto& w) {
      // Organized as the simulator writes them, and unorganized as a driver does (by ring or elevation).
      static const cairn::place_recognition::BeamLayout layout{16, 1800, 15, -15};
      (void)m::FromPointCloud2(w);
      return m::FromPointCloud2(w, &layout);
    });
    case 9: return Team<nav_msgs_msg_dds__Odometry_>(rest, [](const auto& w) { return m::FromOdometry(w); });
    default: {
      // A store record: the channel from the next byte, the bytes as the journal holds them.
      static const char* const kChannels[] = {"keyframe_odom", "descriptor",   "cloud_request",   "cloud_reply",
                                              "loop_closure",      "subgraph_delta", "subgraph_request", "unknown"};
      const auto [channel, record] = Choose(rest.data(), rest.size(), std::size(kChannels));
      (void)m::Decode(kChannels[channel], record);
    }
  }
}
#endif

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  CAIRN_FUZZ_WIRE(data, size);
  return 0;
}
