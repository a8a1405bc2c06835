// A static 3-D KD-tree over a point set (nanoflann), for nearest-neighbour and k-NN queries.
// The tree refers to the points; they must outlive it and stay unchanged. Queries are const and
// safe from many threads at once.
#pragma once

#include <memory>

#include "cairn/registration/cloud.hpp"

namespace cairn::registration {

class KdTree {
 public:
  explicit KdTree(const Points& points);
  ~KdTree();
  KdTree(const KdTree&) = delete;
  KdTree& operator=(const KdTree&) = delete;

  /// The nearest point: its index and squared distance; false for an empty tree.
  bool Nearest(const Eigen::Vector3d& q, std::size_t* index, double* sq_distance) const;
  /// Up to k nearest, closest first; returns how many.
  std::size_t Knn(const Eigen::Vector3d& q, std::size_t k, std::size_t* indices, double* sq_distances) const;
  std::size_t size() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cairn::registration
