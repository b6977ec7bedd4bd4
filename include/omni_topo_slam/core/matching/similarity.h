/**
 * @file similarity.h
 * @brief The image similarity of Romero & Cazorla: C(i,j) = verified matches / min(NP_i, NP_j).
 *
 * Named steps: per region of the current image, tentative matches against the base image's
 * whole descriptor index; each region's matches form one group ("graph"); GTM filters each
 * group on the panorama's circular geometry; C counts the survivors.
 */
#pragma once

#include <limits>
#include <memory>
#include <mutex>
#include <vector>

#include "omni_topo_slam/core/matching/descriptor_index.h"
#include "omni_topo_slam/core/matching/gtm.h"
#include "omni_topo_slam/core/matching/panoramic_verification.h"
#include "omni_topo_slam/core/types.h"

namespace omni_topo_slam
{
/**
 * @brief The features of one image, every one inside a region, with a descriptor index that is
 * built the first time the image serves as a base (most frames never do).
 */
class IndexedFeatures
{
public:
  /// @throws std::invalid_argument if a feature has no region (drop those first)
  IndexedFeatures(FeatureSet set, const MatchParams& params);

  const FeatureSet& features() const { return features_; }
  /// NP: the number of features.
  int size() const { return static_cast<int>(features_.size()); }
  /// The index over the descriptors (built on first use; thread-safe).
  const DescriptorIndex& index() const;

private:
  FeatureSet features_;
  MatchParams params_;
  mutable std::once_flag index_once_;
  mutable std::unique_ptr<DescriptorIndex> index_;
};

/// Removes the features that lie in no region (the paper discards them).
void dropUnassigned(FeatureSet& set);

/** @brief The outcome of comparing two images. */
struct Similarity
{
  double value = 0.0;   ///< C in [0, 1]: inliers / min(NP_current, NP_base)
  int tentative = 0;    ///< matches after kNN, threshold and one-to-one
  int gtm_inliers = 0;  ///< matches surviving GTM
  int inliers = 0;      ///< matches surviving GTM and the panoramic verification
  /// Relative heading of the current image to the base (rad, see PanoramicFit::heading); NaN
  /// when the verification did not run or had nothing to fit.
  double heading = std::numeric_limits<double>::quiet_NaN();
  double log10_nfa = 0.0;  ///< significance of the verified inliers (PanoramicFit)
  /// azimuthCoverage of the verified inliers in the current image (NaN when not verified).
  double coverage = std::numeric_limits<double>::quiet_NaN();
  std::vector<Correspondence> matches;  ///< the surviving matches (query = current, train = base)
};

/** @brief Computes C(current, base). Thread-safe (const). */
class SimilarityMeasure
{
public:
  SimilarityMeasure(const MatchParams& matching, const GtmParams& gtm, const VerifyParams& verify, bool wrap);

  Similarity compare(const IndexedFeatures& current, const IndexedFeatures& base) const;

  const MatchParams& matching() const { return matching_; }

private:
  /// GTM on the matches grouped by region (or all in one group).
  std::vector<Correspondence> gtm(const std::vector<Correspondence>& matches, const FeatureSet& cur,
                                  const FeatureSet& ref) const;
  /// The panoramic verification's inliers among `matches`; fills heading and significance.
  std::vector<Correspondence> verify(const std::vector<Correspondence>& matches, const FeatureSet& cur,
                                     const FeatureSet& ref, Similarity& result) const;

  MatchParams matching_;
  GtmParams gtm_;
  VerifyParams verify_;
  bool wrap_;
};

}  // namespace omni_topo_slam
