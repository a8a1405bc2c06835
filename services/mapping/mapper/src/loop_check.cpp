#include "cairn/mapper/loop_check.hpp"

#include <cmath>
#include <string>

#include "cairn/place_recognition/descriptor.hpp"
#include "cairn/place_recognition/sga.hpp"
#include "cairn/registration/cloud.hpp"

namespace cairn::mapper {

Result<registration::Points> ScanLoopCloud(const place_recognition::OrganizedScan& scan, const MapperConfig& config) {
  const registration::SanitizeResult clean = registration::Sanitize(scan.xyz, config.min_range_m, config.max_range_m);
  if (clean.points.size() < 100) {
    return Error{std::to_string(clean.points.size()) + " returns within " + std::to_string(config.min_range_m) + "-" +
                 std::to_string(config.max_range_m) + " m (at least 100 needed)"};
  }
  registration::Points out;
  for (const Eigen::Vector3f& p : LoopCloud(MapCloud(clean.points, config), config)) out.push_back(p.cast<double>());
  return out;
}

Result<LoopCheck> CheckLoop(const place_recognition::OrganizedScan& query, const place_recognition::OrganizedScan& candidate,
                            const MapperConfig& config) {
  const auto method = place_recognition::MakeDescriptor(config.descriptor);
  if (!method) return Error{"unknown descriptor '" + config.descriptor + "'"};
  registration::Points clouds[2];
  const place_recognition::OrganizedScan* scans[2] = {&query, &candidate};
  const char* roles[2] = {"query", "candidate"};
  for (int i = 0; i < 2; ++i) {
    if (auto ok = place_recognition::Validate(*scans[i]); !ok) return Error{std::string(roles[i]) + " scan: " + ok.error()};
    auto cloud = ScanLoopCloud(*scans[i], config);
    if (!cloud) return Error{std::string(roles[i]) + " scan: " + cloud.error()};
    clouds[i] = std::move(*cloud);
  }
  LoopCheck out;
  const place_recognition::Descriptor dq = method->Describe(query), dc = method->Describe(candidate);
  out.descriptor_distance = method->Distance(dq, dc);
  const auto* sga = dynamic_cast<const place_recognition::SgaDescriptor*>(method.get());
  const double yaw = sga ? sga->RelativeYaw(dq, dc) : NAN;
  if (std::isfinite(yaw)) out.yaw_rad = yaw;
  registration::LoopCandidate c;
  c.descriptor_distance = out.descriptor_distance;
  const registration::PreparedScan target(clouds[0], config.gicp), source(clouds[1], config.gicp);
  for (const Eigen::Isometry3d& guess : UntiedGuesses(yaw, config)) {
    c.T_guess = guess;
    out.T_guess = guess;
    ++out.tries;
    out.verdict = registration::VerifyLoop(target, source, c, config.gicp, config.verify);
    // Gate 1 refuses whatever the guess: no second try.
    if (out.verdict.accepted || out.verdict.failed == registration::Gate::kDescriptor) break;
  }
  out.query_points = clouds[0].size();
  out.candidate_points = clouds[1].size();
  return out;
}

}  // namespace cairn::mapper
