// The mapping service's conversions: core messages <-> team.idl (quantized descriptors, int16
// clouds delta-coded and compressed by cloud_io/codec.hpp), ROS sensor messages -> core inputs, and records <-> store bytes
// (a record is stored as its team message, CDR-encoded, under its channel's name).
//
// Everything that comes from the network is checked here first: sizes, finite values, bounds;
// an error names the field.
#pragma once

#include <span>
#include <string>
#include <string_view>

#include "cairn/explore/allocation.hpp"
#include "cairn/mapper/mapper.hpp"
#include "cairn/result.hpp"
#include "cairn/store/record_store.hpp"
#include "cairn/team.reflect.hpp"
#include "nav_msgs/msg/Odometry.reflect.hpp"
#include "sensor_msgs/msg/PointCloud2.reflect.hpp"

namespace cairn::mapping_service {

inline constexpr std::size_t kMaxCloudPoints = 400'000;   ///< a keyframe cloud larger than this is refused
inline constexpr std::size_t kMaxDeltaItems = 200'000;    ///< vertices + edges + removals in one delta
inline constexpr double kCloudQuantumM = 0.01;            ///< int16 steps of shared clouds [m]

// Core -> wire. The envelope's source, seq and stamp are TeamLink's; destinations are set here.
void ToWire(const mapper::KeyframeOdometry& m, cairn_team_KeyframeOdometry& out);
Result<void> ToWire(const mapper::KeyframeDescriptor& m, cairn_team_Descriptor& out);
void ToWire(const mapper::CloudRequest& m, cairn_team_CloudRequest& out);
Result<void> ToWire(const mapper::KeyframeCloud& m, cairn_team_CloudReply& out);
void ToWire(const mapper::LoopClosure& m, cairn_team_LoopClosure& out);
void ToWire(const mapper::SubgraphUpdate& m, cairn_team_SubgraphDelta& out);
void ToWire(const mapper::SubgraphRequest& m, cairn_team_SubgraphRequest& out);

// Wire -> core, checked.
Result<mapper::KeyframeOdometry> FromWire(const cairn_team_KeyframeOdometry& m);
Result<mapper::KeyframeDescriptor> FromWire(const cairn_team_Descriptor& m);
Result<mapper::CloudRequest> FromWire(const cairn_team_CloudRequest& m);
Result<mapper::KeyframeCloud> FromWire(const cairn_team_CloudReply& m);
Result<mapper::LoopClosure> FromWire(const cairn_team_LoopClosure& m);
Result<mapper::SubgraphUpdate> FromWire(const cairn_team_SubgraphDelta& m);
Result<mapper::SubgraphRequest> FromWire(const cairn_team_SubgraphRequest& m);

/// V_task at 1 Hz: a viewpoint's node is sent as the robot's own subgraph vertex under it (none:
/// 0xffffffff). Received viewpoints are checked (finite, gain >= 0); `from` is the sender.
void ToWire(const std::string& robot, const std::vector<frontier::Viewpoint>& tasks, const std::optional<Eigen::Vector3d>& goal,
            const topo::FusedGraph& graph, cairn_team_TaskViewpoints& out, const std::vector<Eigen::Vector3d>& spent = {});
Result<explore::PeerReport> FromWire(const cairn_team_TaskViewpoints& m, const std::string& from);

/// The team.idl type and channel of each core message, and one way to convert any of them.
template <class Core>
struct WireOf;
template <> struct WireOf<mapper::KeyframeOdometry> { using type = cairn_team_KeyframeOdometry; static constexpr const char* channel = "keyframe_odom"; };
template <> struct WireOf<mapper::KeyframeDescriptor> { using type = cairn_team_Descriptor; static constexpr const char* channel = "descriptor"; };
template <> struct WireOf<mapper::CloudRequest> { using type = cairn_team_CloudRequest; static constexpr const char* channel = "cloud_request"; };
template <> struct WireOf<mapper::KeyframeCloud> { using type = cairn_team_CloudReply; static constexpr const char* channel = "cloud_reply"; };
template <> struct WireOf<mapper::LoopClosure> { using type = cairn_team_LoopClosure; static constexpr const char* channel = "loop_closure"; };
template <> struct WireOf<mapper::SubgraphUpdate> { using type = cairn_team_SubgraphDelta; static constexpr const char* channel = "subgraph_delta"; };
template <> struct WireOf<mapper::SubgraphRequest> { using type = cairn_team_SubgraphRequest; static constexpr const char* channel = "subgraph_request"; };

template <class Core>
Result<void> Convert(const Core& m, typename WireOf<Core>::type& out) {
  if constexpr (std::is_same_v<decltype(ToWire(m, out)), void>) {
    ToWire(m, out);
    return Ok();
  } else {
    return ToWire(m, out);
  }
}

/// A record as the store keeps it, and back.
Result<store::StoredRecord> Encode(const mapper::Record& record, const std::string& robot);
Result<mapper::Record> Decode(std::string_view channel, std::span<const std::uint8_t> bytes);

/// An organized scan from the simulator's (or a driver's) PointCloud2: float32 x, y, z fields,
/// height = rows, width = columns, NaN where nothing returned.
/// An organized cloud (height > 1) as it is; with a layout, also an unorganized one (height 1, as
/// a driver writes a sweep): by its `ring` field (uint16, as Velodyne and Ouster drivers write it)
/// where it has one, else by elevation into the layout's range image.
Result<place_recognition::OrganizedScan> FromPointCloud2(const sensor_msgs_msg_dds__PointCloud2_& cloud,
                                                         const place_recognition::BeamLayout* unorganized = nullptr);
/// The base pose of an Odometry message.
Result<Eigen::Isometry3d> FromOdometry(const nav_msgs_msg_dds__Odometry_& odom);

}  // namespace cairn::mapping_service
