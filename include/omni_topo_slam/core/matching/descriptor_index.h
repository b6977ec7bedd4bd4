/**
 * @file descriptor_index.h
 * @brief A typed wrapper around a FLANN randomised KD-tree over 128-D SIFT descriptors.
 *
 * Matching is three named steps: k = 2 nearest neighbours, the absolute distance threshold (and
 * the optional Lowe ratio), then one-to-one (a train feature keeps only its closest query).
 * FLANN's L2 is the squared distance: thresholds are squared here, once.
 *
 * The index is OpenCV's bundled FLANN (cv::flann), seeded before every build so that the same
 * descriptors always give the same trees and the same matches: Debian's libflann 1.9.2 shuffles
 * its trees with std::random_device, which makes decisions vary from run to run. The seed is
 * that of cv::theRNG(), one generator per thread: indices may be built on several threads at once.
 */
#pragma once

#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "omni_topo_slam/core/types.h"

namespace cv::flann
{
class Index;
}  // namespace cv::flann

namespace omni_topo_slam
{
/**
 * @brief Descriptor matching through the FLANN KD-tree, and the place index's queries. Each
 * field is one parameter of the registry; its key (in the comment), unit, meaning and range are
 * in visitParams() (params.h).
 */
struct MatchParams
{
  double max_distance = 250.0;  ///< match_max_distance
  double ratio = 0.8;           ///< match_ratio
  int kdtree_trees = 4;         ///< match_kdtree_trees
  int kdtree_checks = 64;       ///< match_kdtree_checks
  int rank_checks = 64;         ///< match_rank_checks
  int rank_views = 4;           ///< match_rank_views
};

/** @brief Nearest-neighbour search over a fixed set of descriptors (one image). */
class DescriptorIndex
{
public:
  /// Builds the index over a copy of `descriptors` (N x 128, CV_32F). N may be 0.
  DescriptorIndex(const cv::Mat& descriptors, const MatchParams& params);
  /// Builds the index over `descriptors` without a copy (unless it is not continuous): the
  /// buffer is shared, and nothing may write into it while the index lives.
  DescriptorIndex(cv::Mat&& descriptors, const MatchParams& params);
  ~DescriptorIndex();
  DescriptorIndex(const DescriptorIndex&) = delete;
  DescriptorIndex& operator=(const DescriptorIndex&) = delete;

  std::size_t size() const { return static_cast<std::size_t>(data_.rows); }

  /**
   * @brief Tentative matches of `query` rows (N x 128, CV_32F) against the indexed descriptors:
   * kNN (k = 2) -> distance <= max_distance and ratio test -> one-to-one.
   * @param rows optional subset of query rows to match (empty = all)
   */
  std::vector<Correspondence> match(const cv::Mat& query, const std::vector<int>& rows = {}) const;

  /// For each query row: index and L2 distance of the nearest indexed descriptor (-1 if none).
  /// Chunks of rows are searched on every core (cv::parallel_for_).
  void nearest(const cv::Mat& query, std::vector<int>& indices, std::vector<float>& distances) const;

private:
  cv::Mat data_;  ///< owned copy (the index keeps pointers into it)
  MatchParams params_;
  std::unique_ptr<cv::flann::Index> index_;
};

}  // namespace omni_topo_slam
