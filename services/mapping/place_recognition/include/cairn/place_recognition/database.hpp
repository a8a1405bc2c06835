// A growing database of place descriptors (one robot's keyframes and its peers'), with KD-tree
// retrieval (nanoflann, incremental) and re-ranking by the method's own distance. A filter picks
// which entries a query may return (other robots only, not the last N keyframes, ...).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "cairn/place_recognition/descriptor.hpp"
#include "cairn/result.hpp"

namespace cairn::place_recognition {

struct PlaceEntry {
  std::uint32_t robot = 0;
  std::uint64_t keyframe = 0;
  double stamp = 0;  ///< [s]
};

struct PlaceMatch {
  std::size_t entry = 0;  ///< index into the database
  double distance = 0;    ///< the method's distance (smaller: more alike)
};

class PlaceDatabase {
 public:
  using Filter = std::function<bool(const PlaceEntry&)>;

  /// The method must outlive the database.
  explicit PlaceDatabase(const PlaceDescriptor& method);
  ~PlaceDatabase();
  PlaceDatabase(const PlaceDatabase&) = delete;
  PlaceDatabase& operator=(const PlaceDatabase&) = delete;

  /// Adds a keyframe's descriptor; an error (and no change) for a key of the wrong size or with
  /// non-finite values. Returns the entry index.
  Result<std::size_t> Add(Descriptor descriptor, const PlaceEntry& entry);

  /// The `top_k` best entries that pass `accept`, best first: KD-tree candidates (at least the
  /// method's count and top_k) re-ranked by the method's distance, or every accepted entry for a
  /// method that asks for none. Only entries with distance <= max_distance are returned.
  std::vector<PlaceMatch> Query(const Descriptor& query, std::size_t top_k, const Filter& accept = {},
                                double max_distance = 1e300) const;

  std::size_t size() const { return entries_.size(); }
  const PlaceEntry& entry(std::size_t i) const { return entries_[i]; }
  const Descriptor& descriptor(std::size_t i) const { return descriptors_[i]; }

 private:
  struct Index;
  const PlaceDescriptor& method_;
  std::vector<PlaceEntry> entries_;
  std::vector<Descriptor> descriptors_;
  std::unique_ptr<Index> index_;
};

}  // namespace cairn::place_recognition
