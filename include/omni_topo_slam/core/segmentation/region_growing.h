/**
 * @file region_growing.h
 * @brief JSEG spatial segmentation: valley determination, valley growing and the multiscale loop
 * (as in Deng & Manjunath 2001), on precomputed J-images.
 *
 * At the starting scale S the whole image is one region; at each scale s = S, S-1, ... down to
 * S - num_scales + 1 every current region R is refined on its own:
 *  1. Valleys: with mu, sigma = mean and standard deviation of J_s over R, the pixels with
 *     J <= mu + a*sigma form 4-connected candidate components; the ones of at least
 *     minValleySize(s) * valley_size_factor pixels are valleys. Of a in {-0.6, -0.4, -0.2, 0, 0.2, 0.4} the one giving
 *     the most valleys is kept (ties: the smaller a). Computed for all six a at once by
 *     activating pixels in order of their threshold level in one incremental union-find.
 *  2. With fewer than two valleys R stays as it is. Otherwise the valleys are seeds and:
 *     a. holes are filled: a component of unassigned pixels of R whose neighbours all belong to
 *        one seed, touching neither the top/bottom image border nor another region (a seed
 *        enclosed by another seed stays a seed: small objects survive);
 *     b. growing areas: unassigned pixels with J_s below their mean over R's unassigned pixels
 *        form components; one adjacent to exactly one seed joins it;
 *     c. step b once more with the next smaller scale's J-image J_{s-1} (J_1 at s = 1);
 *     d. pixel-wise growth with J_1: a priority flood from the seeds (key: J_1, then the
 *        distance in steps from the seed boundary, so that flat plateaus split fairly, then the
 *        pixel index); a pixel joins the neighbouring region whose pixel has the lowest J_1
 *        (ties: left, right, up, down).
 * Every neighbourhood (components, holes, adjacency, growth) wraps in x when `wrap` is set, so a
 * region crossing the panorama seam is one region, and every decision depends only on J values
 * and integer counts, never on the raster position, so a circular shift gives the shifted result
 * (up to label numbering; only exact ties in the flood would break this).
 * Cost: O(N) passes plus O(N log N) for the flood; all sums are exact integers (64/128 bit).
 */
#pragma once

#include <array>
#include <vector>

#include <opencv2/core.hpp>

namespace omni_topo_slam
{
/// The valley thresholds mu + a*sigma tried at every scale.
constexpr std::array<double, 6> kValleyThresholdFactors = { -0.6, -0.4, -0.2, 0.0, 0.2, 0.4 };
/// Minimum valley size (px) at scale 1; it grows by 4 per scale (32, 128, 512, 2048).
constexpr int kMinValleySizeScale1 = 32;

/// Minimum valley size in pixels at JSEG scale `scale` (1-based) of the working image.
inline int minValleySize(int scale)
{
  return kMinValleySizeScale1 << (2 * (scale - 1));
}

/** @brief A label map with labels 0..num_regions-1. */
struct RegionMap
{
  cv::Mat1i labels;
  int num_regions = 0;
};

/** @brief Parameters of the multiscale growing. */
struct GrowthParams
{
  int start_scale = 1;              ///< coarsest scale; the whole image is one region there
  int num_scales = 1;               ///< scales start_scale, start_scale-1, ... (>= 1, <= start_scale)
  double valley_size_factor = 1.0;  ///< multiplies minValleySize(s), > 0
  bool wrap = true;                 ///< the x axis wraps (panorama)
};

/// The J-image scales growRegions reads (ascending): the valley scales, the next smaller one,
/// and scale 1.
std::vector<int> requiredJImageScales(const GrowthParams& params);

/**
 * @brief Multiscale valley determination and growing.
 * @param jimages fixed-point J-images (computeJImageFixed): jimages[s-1] is scale s, for s up to
 *        params.start_scale; only the scales of requiredJImageScales() are read (others may be
 *        empty); all the same size
 * @return every pixel labelled, labels numbered in raster order of first appearance
 * @throws std::invalid_argument on inconsistent parameters or J-images
 */
RegionMap growRegions(const std::vector<cv::Mat1i>& jimages, const GrowthParams& params);

}  // namespace omni_topo_slam
