// One interface for the global descriptors compared in the paper (Sec. III-A, Table I): each
// turns an organized scan into a descriptor with a fixed-length retrieval key (what the KD-tree
// indexes) and a distance for re-ranking the retrieved candidates.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "cairn/place_recognition/scan.hpp"

namespace cairn::place_recognition {

struct Descriptor {
  std::vector<float> key;                     ///< retrieval vector (L2 in the KD-tree)
  std::vector<float> data;                    ///< the full descriptor the distance compares
  std::vector<std::vector<float>> alternates; ///< extra retrieval keys of the same scan (SGA's second alignment, SC++'s shifted roots)
  std::vector<std::vector<float>> alternate_data;  ///< the full descriptors that go with them
  bool store_alternates = false;              ///< a database keeps the alternates too (else only queries use them)
  std::vector<std::uint64_t> bits;            ///< binary codes (LiDAR-Iris)
  std::vector<float> aux;                     ///< method-specific extras (LiDAR-Iris: row spectra)
};

class PlaceDescriptor {
 public:
  virtual ~PlaceDescriptor() = default;
  virtual std::string name() const = 0;
  virtual std::size_t key_size() const = 0;
  /// The descriptor of a scan (assumed valid: see Validate in scan.hpp).
  virtual Descriptor Describe(const OrganizedScan& scan) const = 0;
  /// Dissimilarity of two descriptors for re-ranking, >= 0 (0: identical).
  virtual double Distance(const Descriptor& query, const Descriptor& candidate) const = 0;
  /// Bytes of a descriptor on the wire as the method would send it.
  virtual std::size_t WireBytes() const = 0;
  /// Candidates to take from the KD-tree before re-ranking (0: compare against every entry).
  virtual std::size_t candidates() const = 0;
};

/// "sga", "sc++" or "iris" with default parameters, or a measured SGA variant ("sga-range",
/// "sga-mixed", "sga-single", "sga-ringkey"; see sga.hpp); nullptr for an unknown name.
std::unique_ptr<PlaceDescriptor> MakeDescriptor(const std::string& name);
std::vector<std::string> DescriptorNames();

}  // namespace cairn::place_recognition
