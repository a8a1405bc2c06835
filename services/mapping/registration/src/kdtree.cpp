#include "cairn/registration/kdtree.hpp"

#include <nanoflann.hpp>

namespace cairn::registration {

struct KdTree::Impl {
  struct Adaptor {
    const Points* points;
    std::size_t kdtree_get_point_count() const { return points->size(); }
    double kdtree_get_pt(std::size_t i, std::size_t dim) const { return (*points)[i][static_cast<int>(dim)]; }
    template <class BBox>
    bool kdtree_get_bbox(BBox&) const {
      return false;
    }
  };
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Adaptor>, Adaptor, 3, std::size_t>;

  explicit Impl(const Points& points) : adaptor{&points}, tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10)) {}
  Adaptor adaptor;
  Tree tree;
};

KdTree::KdTree(const Points& points) : impl_(std::make_unique<Impl>(points)) {}
KdTree::~KdTree() = default;

std::size_t KdTree::size() const { return impl_->adaptor.points->size(); }

bool KdTree::Nearest(const Eigen::Vector3d& q, std::size_t* index, double* sq_distance) const {
  if (size() == 0) return false;
  return impl_->tree.knnSearch(q.data(), 1, index, sq_distance) == 1;
}

std::size_t KdTree::Knn(const Eigen::Vector3d& q, std::size_t k, std::size_t* indices, double* sq_distances) const {
  if (size() == 0 || k == 0) return 0;
  return impl_->tree.knnSearch(q.data(), k, indices, sq_distances);
}

}  // namespace cairn::registration
