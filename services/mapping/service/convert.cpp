#include "convert.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "cairn/cloud_io/codec.hpp"
#include "cairn/wire/cdr.hpp"
#include "cairn/wire/sample.hpp"

namespace cairn::mapping_service {
namespace {

std::string N(std::size_t v) { return std::to_string(v); }

geometry_msgs_msg_dds__Pose_ ToPose(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.linear());
  geometry_msgs_msg_dds__Pose_ p{};
  p.position = {T.translation().x(), T.translation().y(), T.translation().z()};
  p.orientation = {q.x(), q.y(), q.z(), q.w()};
  return p;
}

Result<Eigen::Isometry3d> FromPose(const geometry_msgs_msg_dds__Pose_& p, const std::string& field) {
  const Eigen::Vector3d t(p.position.x, p.position.y, p.position.z);
  const Eigen::Quaterniond q(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z);
  if (!t.allFinite() || !q.coeffs().allFinite()) return Error{field + " is not finite"};
  if (std::abs(q.norm() - 1.0) > 1e-3) return Error{field + " orientation is not a unit quaternion (norm " + std::to_string(q.norm()) + ")"};
  if (t.norm() > 1e6) return Error{field + " is more than 1000 km away"};
  return geometry::MakePose(t, q);
}

template <class T>
void UpperTriangle(const geometry::Matrix6d& m, T* out) {
  int k = 0;
  for (int i = 0; i < 6; ++i) {
    for (int j = i; j < 6; ++j) out[k++] = static_cast<T>(m(i, j));
  }
}

template <class T>
Result<geometry::Matrix6d> FromUpperTriangle(const T* in, const std::string& field) {
  geometry::Matrix6d m;
  int k = 0;
  for (int i = 0; i < 6; ++i) {
    for (int j = i; j < 6; ++j) m(i, j) = m(j, i) = static_cast<double>(in[k++]);
  }
  if (!m.allFinite()) return Error{field + " is not finite"};
  if (Eigen::LLT<geometry::Matrix6d>(m).info() != Eigen::Success) return Error{field + " is not positive definite"};
  return m;
}

template <std::size_t K>
Result<std::string> Robot(const char (&s)[K], const std::string& field) {
  const std::string_view v = wire::View(s);
  if (v.empty()) return Error{field + " is empty"};
  return std::string(v);
}

template <std::size_t K>
void SetRobot(char (&field)[K], const std::string& robot) {
  (void)wire::SetString(field, robot.substr(0, K - 1));
}

// Descriptor values <-> bytes: value = offset + scale * byte.
struct Affine {
  float offset = 0, scale = 1;
};
Affine Range(const std::vector<float>& a, const std::vector<float>& b) {
  float lo = 0, hi = 0;
  bool first = true;
  for (const auto* v : {&a, &b}) {
    for (float x : *v) {
      if (first) lo = hi = x, first = false;
      lo = std::min(lo, x), hi = std::max(hi, x);
    }
  }
  return {lo, hi > lo ? (hi - lo) / 255.0f : 1.0f};
}
template <class Seq>
void Quantize(const std::vector<float>& v, const Affine& a, Seq& out) {
  auto bytes = wire::Resize(out, static_cast<std::uint32_t>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) bytes[i] = static_cast<std::uint8_t>(std::clamp(std::lround((v[i] - a.offset) / a.scale), 0L, 255L));
}
template <class Seq>
std::vector<float> Dequantize(const Seq& in, const Affine& a) {
  std::vector<float> v;
  for (std::uint8_t b : wire::Elements(in)) v.push_back(a.offset + a.scale * b);
  return v;
}

template <class Msg>
Result<store::StoredRecord> Stored(const char* channel, Msg& msg) {
  auto bytes = wire::Serialize(msg);
  if (!bytes) return Error{std::string(channel) + ": " + bytes.error()};
  return store::StoredRecord{channel, std::move(*bytes)};
}

template <class Msg>
Result<mapper::Record> Load(std::span<const std::uint8_t> bytes, const char* channel) {
  wire::Owned<Msg> msg;
  if (auto ok = wire::Deserialize(wire::Reflect<Msg>::Info(), bytes, msg.get()); !ok) return Error{std::string(channel) + ": " + ok.error()};
  auto core = FromWire(*msg);
  if (!core) return Error{std::string(channel) + ": " + core.error()};
  return mapper::Record(std::move(*core));
}

}  // namespace

void ToWire(const mapper::KeyframeOdometry& m, cairn_team_KeyframeOdometry& out) {
  out.keyframe = m.keyframe;
  out.scan_stamp_ns = m.stamp_ns;
  out.T_odom_keyframe = ToPose(m.T_odom_keyframe);
  out.T_previous_keyframe = ToPose(m.T_previous_keyframe);
  UpperTriangle(m.covariance, out.covariance);
}

Result<mapper::KeyframeOdometry> FromWire(const cairn_team_KeyframeOdometry& m) {
  mapper::KeyframeOdometry o;
  auto robot = Robot(m.header.source, "header.source");
  if (!robot) return Error{robot.error()};
  o.robot = *robot;
  o.keyframe = m.keyframe;
  o.stamp_ns = m.scan_stamp_ns;
  auto a = FromPose(m.T_odom_keyframe, "T_odom_keyframe");
  if (!a) return Error{a.error()};
  auto b = FromPose(m.T_previous_keyframe, "T_previous_keyframe");
  if (!b) return Error{b.error()};
  auto c = FromUpperTriangle(m.covariance, "covariance");
  if (!c) return Error{c.error()};
  o.T_odom_keyframe = *a;
  o.T_previous_keyframe = *b;
  o.covariance = *c;
  return o;
}

Result<void> ToWire(const mapper::KeyframeDescriptor& m, cairn_team_Descriptor& out) {
  const auto& d = m.descriptor;
  out.keyframe = m.keyframe;
  if (!d.bits.empty()) return Error{"descriptor: binary (LiDAR-Iris) descriptors are not sent between robots"};
  const bool sga = d.aux.size() >= 2 && d.key == d.data;  // SGA with its full descriptor as the key
  out.kind = sga ? cairn_team_SGA : cairn_team_SCAN_CONTEXT_PP;
  out.encoding = cairn_team_UINT8_AFFINE;
  out.dimension = static_cast<std::uint32_t>(d.data.size());
  const std::vector<float> none;
  const Affine a = Range(d.data, d.alternate_data.empty() ? none : d.alternate_data.front());
  out.offset = a.offset;
  out.scale = a.scale;
  Quantize(d.data, a, out.data);
  if (!d.alternate_data.empty()) Quantize(d.alternate_data.front(), a, out.alternate);
  if (!sga) wire::Assign(out.ring_key, std::span<const float>(d.key));
  std::vector<std::uint16_t> alignment;
  for (float v : d.aux) alignment.push_back(static_cast<std::uint16_t>(std::clamp(v, 0.0f, 65535.0f)));
  wire::Assign(out.alignment, std::span<const std::uint16_t>(alignment));
  return Ok();
}

Result<mapper::KeyframeDescriptor> FromWire(const cairn_team_Descriptor& m) {
  mapper::KeyframeDescriptor o;
  auto robot = Robot(m.header.source, "header.source");
  if (!robot) return Error{robot.error()};
  o.robot = *robot;
  o.keyframe = m.keyframe;
  if (m.encoding != cairn_team_UINT8_AFFINE) return Error{"descriptor: encoding " + N(m.encoding) + " is not UINT8_AFFINE"};
  if (m.data._length != m.dimension || m.dimension == 0 || m.dimension > 4096) {
    return Error{"descriptor: data has " + N(m.data._length) + " bytes for dimension " + N(m.dimension)};
  }
  if (m.alternate._length != 0 && m.alternate._length != m.dimension) return Error{"descriptor: alternate has " + N(m.alternate._length) + " bytes, not " + N(m.dimension)};
  if (!std::isfinite(m.offset) || !std::isfinite(m.scale) || !(m.scale > 0)) return Error{"descriptor: scale and offset must be finite, scale > 0"};
  const Affine a{m.offset, m.scale};
  auto& d = o.descriptor;
  d.data = Dequantize(m.data, a);
  if (m.alternate._length) d.alternate_data.push_back(Dequantize(m.alternate, a));
  if (m.kind == cairn_team_SGA) {
    d.key = d.data;
    d.alternates = d.alternate_data;
    const auto al = wire::Elements(m.alignment);
    if (al.size() != 2 + d.alternate_data.size()) return Error{"descriptor: alignment has " + N(al.size()) + " values, not " + N(2 + d.alternate_data.size())};
    for (std::uint16_t v : al) d.aux.push_back(static_cast<float>(v));
  } else {
    for (float v : wire::Elements(m.ring_key)) {
      if (!std::isfinite(v)) return Error{"descriptor: ring_key is not finite"};
      d.key.push_back(v);
    }
  }
  return o;
}

void ToWire(const mapper::CloudRequest& m, cairn_team_CloudRequest& out) {
  SetRobot(out.header.destination, m.owner);
  out.keyframe = m.keyframe;
  out.query_keyframe = m.query_keyframe;
  out.voxel_m = static_cast<float>(m.voxel_m);
}

Result<mapper::CloudRequest> FromWire(const cairn_team_CloudRequest& m) {
  auto from = Robot(m.header.source, "header.source");
  if (!from) return Error{from.error()};
  auto to = Robot(m.header.destination, "header.destination");
  if (!to) return Error{to.error()};
  if (!(m.voxel_m >= 0 && m.voxel_m <= 10)) return Error{"cloud request: voxel_m must be in [0, 10]"};
  return mapper::CloudRequest{*from, *to, m.keyframe, m.query_keyframe, m.voxel_m};
}

Result<void> ToWire(const mapper::KeyframeCloud& m, cairn_team_CloudReply& out) {
  SetRobot(out.header.destination, m.requester);
  out.keyframe = m.keyframe;
  out.query_keyframe = m.query_keyframe;
  out.voxel_m = static_cast<float>(m.voxel_m);
  out.quantum_m = static_cast<float>(kCloudQuantumM);
  std::vector<std::int16_t> q;
  q.reserve(3 * m.points.size());
  for (const auto& p : m.points) {
    if (!p.allFinite() || p.cwiseAbs().maxCoeff() > 32767 * kCloudQuantumM) continue;  // beyond 327 m: not worth sending
    for (int k = 0; k < 3; ++k) q.push_back(static_cast<std::int16_t>(std::lround(p[k] / kCloudQuantumM)));
  }
  out.point_count = static_cast<std::uint32_t>(q.size() / 3);
  auto z = cloud_io::EncodeQuantized(q);
  if (!z) return Error{z.error()};
  out.compression = cairn_team_DELTA_ZSTD;
  wire::Assign(out.data, std::span<const std::uint8_t>(*z));
  return Ok();
}

Result<mapper::KeyframeCloud> FromWire(const cairn_team_CloudReply& m) {
  mapper::KeyframeCloud o;
  auto owner = Robot(m.header.source, "header.source");
  if (!owner) return Error{owner.error()};
  o.owner = *owner;
  o.requester = std::string(wire::View(m.header.destination));
  o.keyframe = m.keyframe;
  o.query_keyframe = m.query_keyframe;
  o.voxel_m = m.voxel_m;
  if (m.point_count > kMaxCloudPoints) return Error{"cloud: " + N(m.point_count) + " points exceed " + N(kMaxCloudPoints)};
  if (!(m.quantum_m > 0 && m.quantum_m <= 1)) return Error{"cloud: quantum_m must be in (0, 1]"};
  const auto data = wire::Elements(m.data);
  std::vector<std::int16_t> q;
  if (m.compression == cairn_team_DELTA_ZSTD || m.compression == cairn_team_ZSTD) {
    auto d = cloud_io::DecodeQuantized(data, m.point_count, m.compression == cairn_team_ZSTD ? cloud_io::Packing::kZstd : cloud_io::Packing::kDeltaPlanes);
    if (!d) return Error{"cloud: " + d.error()};
    q = std::move(*d);
  } else if (m.compression == cairn_team_NONE) {
    const std::size_t raw = static_cast<std::size_t>(m.point_count) * 3 * sizeof(std::int16_t);
    if (data.size() != raw) return Error{"cloud: " + N(data.size()) + " bytes for " + N(m.point_count) + " points"};
    q.resize(static_cast<std::size_t>(m.point_count) * 3);
    std::memcpy(q.data(), data.data(), raw);
  } else {
    return Error{"cloud: unknown compression " + N(static_cast<std::uint32_t>(m.compression))};
  }
  o.points.reserve(m.point_count);
  for (std::size_t i = 0; i < m.point_count; ++i) o.points.emplace_back(q[3 * i] * m.quantum_m, q[3 * i + 1] * m.quantum_m, q[3 * i + 2] * m.quantum_m);
  return o;
}

void ToWire(const mapper::LoopClosure& m, cairn_team_LoopClosure& out) {
  SetRobot(out.robot_a, m.robot_a);
  SetRobot(out.robot_b, m.robot_b);
  out.keyframe_a = m.keyframe_a;
  out.keyframe_b = m.keyframe_b;
  out.T_a_b = ToPose(m.T_a_b);
  UpperTriangle(m.information, out.information);
  out.fitness = static_cast<float>(m.fitness);
  out.inlier_ratio = static_cast<float>(m.inlier_ratio);
  out.similarity = static_cast<float>(m.similarity);
}

Result<mapper::LoopClosure> FromWire(const cairn_team_LoopClosure& m) {
  mapper::LoopClosure o;
  auto a = Robot(m.robot_a, "robot_a");
  if (!a) return Error{a.error()};
  auto b = Robot(m.robot_b, "robot_b");
  if (!b) return Error{b.error()};
  auto T = FromPose(m.T_a_b, "T_a_b");
  if (!T) return Error{T.error()};
  auto info = FromUpperTriangle(m.information, "information");
  if (!info) return Error{info.error()};
  o.robot_a = *a;
  o.robot_b = *b;
  o.keyframe_a = m.keyframe_a;
  o.keyframe_b = m.keyframe_b;
  o.T_a_b = *T;
  o.information = *info;
  o.fitness = m.fitness;
  o.inlier_ratio = m.inlier_ratio;
  o.similarity = m.similarity;
  return o;
}

void ToWire(const mapper::SubgraphUpdate& m, cairn_team_SubgraphDelta& out) {
  const auto& d = m.delta;
  out.delta_seq = d.seq;
  out.keyframe = d.keyframe;
  auto v = wire::Resize(out.vertices, static_cast<std::uint32_t>(d.vertices.size()));
  for (std::size_t i = 0; i < d.vertices.size(); ++i) {
    v[i].id = d.vertices[i].id;
    v[i].anchor_keyframe = d.vertices[i].anchor_keyframe;
    for (int k = 0; k < 3; ++k) v[i].offset[k] = static_cast<float>(d.vertices[i].offset[k]);
  }
  auto edges = [](const std::vector<topo::TopoEdge>& in, auto& seq) {
    auto e = wire::Resize(seq, static_cast<std::uint32_t>(in.size()));
    for (std::size_t i = 0; i < in.size(); ++i) e[i] = {in[i].a, in[i].b, static_cast<float>(in[i].cost)};
  };
  edges(d.edges, out.edges);
  edges(d.removed_edges, out.removed_edges);
  wire::Assign(out.removed, std::span<const std::uint32_t>(d.removed));
}

Result<mapper::SubgraphUpdate> FromWire(const cairn_team_SubgraphDelta& m) {
  mapper::SubgraphUpdate o;
  auto robot = Robot(m.header.source, "header.source");
  if (!robot) return Error{robot.error()};
  o.robot = *robot;
  const std::size_t items = m.vertices._length + m.edges._length + m.removed._length + m.removed_edges._length;
  if (items > kMaxDeltaItems) return Error{"subgraph delta: " + N(items) + " items exceed " + N(kMaxDeltaItems)};
  auto& d = o.delta;
  d.seq = m.delta_seq;
  d.keyframe = m.keyframe;
  for (const auto& v : wire::Elements(m.vertices)) {
    const Eigen::Vector3d off(v.offset[0], v.offset[1], v.offset[2]);
    if (!off.allFinite()) return Error{"subgraph delta: vertex " + N(v.id) + " offset is not finite"};
    d.vertices.push_back({v.id, v.anchor_keyframe, off});
  }
  auto edges = [](const auto& seq, std::vector<topo::TopoEdge>& out) -> Result<void> {
    for (const auto& e : wire::Elements(seq)) {
      if (!std::isfinite(e.cost) || e.cost < 0) return Error{"subgraph delta: edge " + N(e.a) + "-" + N(e.b) + " cost must be finite and >= 0"};
      out.push_back({e.a, e.b, e.cost});
    }
    return Ok();
  };
  if (auto ok = edges(m.edges, d.edges); !ok) return Error{ok.error()};
  if (auto ok = edges(m.removed_edges, d.removed_edges); !ok) return Error{ok.error()};
  for (std::uint32_t r : wire::Elements(m.removed)) d.removed.push_back(r);
  return o;
}

void ToWire(const mapper::SubgraphRequest& m, cairn_team_SubgraphRequest& out) {
  SetRobot(out.header.destination, m.owner);
  out.from_seq = m.from_seq;
  out.to_seq = m.to_seq;
}

Result<mapper::SubgraphRequest> FromWire(const cairn_team_SubgraphRequest& m) {
  auto from = Robot(m.header.source, "header.source");
  if (!from) return Error{from.error()};
  auto to = Robot(m.header.destination, "header.destination");
  if (!to) return Error{to.error()};
  return mapper::SubgraphRequest{*from, *to, m.from_seq, m.to_seq};
}

Result<store::StoredRecord> Encode(const mapper::Record& record, const std::string& robot) {
  return std::visit(
      [&](const auto& r) -> Result<store::StoredRecord> {
        using R = std::decay_t<decltype(r)>;
        wire::Owned<typename WireOf<R>::type> m;
        if (auto ok = Convert(r, *m); !ok) return Error{ok.error()};
        // The envelope's source says whose record it is (a loop: the robot that stored it).
        if constexpr (std::is_same_v<R, mapper::KeyframeCloud>) SetRobot(m->header.source, r.owner);
        else if constexpr (std::is_same_v<R, mapper::LoopClosure>) SetRobot(m->header.source, robot);
        else SetRobot(m->header.source, r.robot);
        return Stored(WireOf<R>::channel, *m);
      },
      record);
}

Result<mapper::Record> Decode(std::string_view channel, std::span<const std::uint8_t> bytes) {
  if (channel == "keyframe_odom") return Load<cairn_team_KeyframeOdometry>(bytes, "keyframe_odom");
  if (channel == "descriptor") return Load<cairn_team_Descriptor>(bytes, "descriptor");
  if (channel == "cloud_reply") return Load<cairn_team_CloudReply>(bytes, "cloud_reply");
  if (channel == "loop_closure") return Load<cairn_team_LoopClosure>(bytes, "loop_closure");
  if (channel == "subgraph_delta") return Load<cairn_team_SubgraphDelta>(bytes, "subgraph_delta");
  return Error{"unknown record channel '" + std::string(channel) + "'"};
}

Result<place_recognition::OrganizedScan> FromPointCloud2(const sensor_msgs_msg_dds__PointCloud2_& c, const place_recognition::BeamLayout* unorganized) {
  // Field offsets past any point this can hold are refused below (point_step is at most 2^32).
  std::int64_t ox = -1, oy = -1, oz = -1, oring = -1;
  for (const auto& f : wire::Elements(c.fields)) {
    const std::string_view name = wire::View(f.name);
    const std::int64_t off = f.offset;
    if (name == "ring" && f.datatype == 4 /* UINT16 */) oring = off;
    if (f.datatype != 7 /* FLOAT32 */) continue;
    if (name == "x") ox = off;
    if (name == "y") oy = off;
    if (name == "z") oz = off;
  }
  if (ox < 0 || oy < 0 || oz < 0) return Error{"points: no float32 x, y and z fields"};
  if (c.is_bigendian) return Error{"points: big-endian clouds are not supported"};
  const bool organized = c.height >= 2;
  if (!organized && !unorganized) {
    return Error{"points: " + N(c.height) + " x " + N(c.width) + " is not an organized scan (an unorganized one needs the LiDAR's layout: --lidar)"};
  }
  if (c.height < 1 || c.width < 8 || static_cast<std::size_t>(c.height) * c.width > 2'000'000) {
    return Error{"points: " + N(c.height) + " x " + N(c.width) + " is not a scan of at most 2M points"};
  }
  const std::int64_t top = std::max({ox + 4, oy + 4, oz + 4, oring >= 0 ? oring + 2 : std::int64_t{0}});  // the end of the last field read
  if (static_cast<std::int64_t>(c.point_step) < top || static_cast<std::uint64_t>(c.row_step) < static_cast<std::uint64_t>(c.point_step) * c.width ||
      static_cast<std::uint64_t>(c.data._length) < static_cast<std::uint64_t>(c.row_step) * c.height) {
    return Error{"points: data (" + N(c.data._length) + " bytes) does not hold " + N(c.height) + " rows of " + N(c.row_step) + " bytes"};
  }
  const std::uint8_t* base = c.data._buffer;
  // A point as a return: inf or huge values are bad returns, a hole like NaN.
  const auto point = [&](std::uint32_t r, std::uint32_t col) {
    const std::uint8_t* p = base + static_cast<std::size_t>(r) * c.row_step + static_cast<std::size_t>(col) * c.point_step;
    float v[3];
    std::memcpy(&v[0], p + ox, 4);
    std::memcpy(&v[1], p + oy, 4);
    std::memcpy(&v[2], p + oz, 4);
    const Eigen::Vector3f q(v[0], v[1], v[2]);
    return q.allFinite() && q.norm() < 1e4f ? q : Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  };
  if (!organized) {
    std::vector<Eigen::Vector3f> points(c.width);
    std::vector<int> ring;
    for (std::uint32_t i = 0; i < c.width; ++i) points[i] = point(0, i);
    if (oring >= 0) {
      ring.resize(c.width);
      for (std::uint32_t i = 0; i < c.width; ++i) {
        std::uint16_t r = 0;
        std::memcpy(&r, base + static_cast<std::size_t>(i) * c.point_step + oring, 2);
        ring[i] = r;
      }
      auto s = place_recognition::ProjectByRing(points, ring, unorganized->rows, unorganized->cols);
      if (!s) return Error{"points: " + s.error()};
      return s;
    }
    return place_recognition::ProjectToBeams(points, unorganized->rows, unorganized->cols, unorganized->top_beam_deg, unorganized->bottom_beam_deg);
  }
  place_recognition::OrganizedScan s;
  s.rows = static_cast<int>(c.height);
  s.cols = static_cast<int>(c.width);
  s.xyz.resize(static_cast<std::size_t>(s.rows) * s.cols);
  s.range.resize(s.xyz.size());
  for (int r = 0; r < s.rows; ++r) {
    for (int col = 0; col < s.cols; ++col) {
      const std::size_t i = static_cast<std::size_t>(r) * s.cols + col;
      s.xyz[i] = point(static_cast<std::uint32_t>(r), static_cast<std::uint32_t>(col));
      s.range[i] = s.xyz[i].allFinite() ? s.xyz[i].norm() : 0.0f;
    }
  }
  return s;
}

Result<Eigen::Isometry3d> FromOdometry(const nav_msgs_msg_dds__Odometry_& odom) { return FromPose(odom.pose.pose, "odometry pose"); }

void ToWire(const std::string& robot, const std::vector<frontier::Viewpoint>& tasks, const std::optional<Eigen::Vector3d>& goal,
            const topo::FusedGraph& graph, cairn_team_TaskViewpoints& out, const std::vector<Eigen::Vector3d>& spent) {
  out.has_goal = goal.has_value();
  if (goal) out.goal = {goal->x(), goal->y(), goal->z()};
  auto sp = wire::Resize(out.spent, static_cast<std::uint32_t>(spent.size()));
  for (std::size_t i = 0; i < spent.size(); ++i) sp[i] = {spent[i].x(), spent[i].y(), spent[i].z()};
  auto v = wire::Resize(out.viewpoints, static_cast<std::uint32_t>(tasks.size()));
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const auto& p = tasks[i];
    v[i].id = static_cast<std::uint32_t>(i);
    v[i].position = {p.position.x(), p.position.y(), p.position.z()};
    v[i].yaw = static_cast<float>(p.yaw);
    v[i].gain = static_cast<float>(p.gain_m3);
    const auto member = graph.FirstMember(p.node);
    v[i].node = member && member->first == robot ? member->second : 0xffffffffu;
  }
}

Result<explore::PeerReport> FromWire(const cairn_team_TaskViewpoints& m, const std::string& from) {
  explore::PeerReport out;
  for (const auto& v : wire::Elements(m.viewpoints)) {
    const Eigen::Vector3d p(v.position.x, v.position.y, v.position.z);
    if (!p.allFinite() || !std::isfinite(v.gain) || v.gain < 0) return Error{"viewpoint " + std::to_string(v.id) + " is not finite or has a negative gain"};
    out.tasks.push_back({p, v.gain, from});
  }
  if (m.has_goal) {
    const Eigen::Vector3d g(m.goal.x, m.goal.y, m.goal.z);
    if (!g.allFinite()) return Error{"goal is not finite"};
    out.goal = g;
  }
  for (const auto& p : wire::Elements(m.spent)) {
    const Eigen::Vector3d q(p.x, p.y, p.z);
    if (!q.allFinite()) return Error{"spent place " + std::to_string(out.spent.size()) + " is not finite"};
    out.spent.push_back(q);
  }
  return out;
}

}  // namespace cairn::mapping_service
