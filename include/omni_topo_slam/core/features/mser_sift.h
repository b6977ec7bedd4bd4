/**
 * @file mser_sift.h
 * @brief Local features of a panorama: MSER regions (both polarities) described by upright SIFT.
 *
 * Steps (algorithms.md sections 3 and 8): grey image at the feature scale, the bottom
 * `mask_bottom` of its rows cut off, global histogram equalisation (makes MSER insensitive to global gain and gamma), wrap padding of the x axis so
 * regions crossing the seam are found once, MSER, moment ellipses, de-duplication of nested
 * near-identical regions, SIFT descriptors on the padded image with octave packing, or, with
 * `affine_patches`, on each region's affine-normalised patch (its moment ellipse warped onto a
 * circle, all patches described by one SIFT call on a mosaic of them). Keypoints are returned
 * in the coordinates of the input image, x in [0, width).
 *
 * Why the bottom mask: below the horizon an omnidirectional camera sees the ground close to the
 * robot (and often the robot itself). Asphalt, gravel and floor tiles give many MSERs whose
 * descriptors match the same ground anywhere: on the generated campus they were 60 % of all
 * features but carried 2 % of the GTM inliers between frames 2 m apart, and 80 % of those
 * between frames 15+ m apart. Cutting them raised C at 2-3.5 m from ~0.1 to ~0.25 while the
 * hardest far-apart pairs fell (tune_defaults --study; the README's "Choosing the defaults").
 */
#pragma once

#include <opencv2/core.hpp>

#include "omni_topo_slam/core/params.h"
#include "omni_topo_slam/core/types.h"

namespace omni_topo_slam
{
/** @brief Extracts MSER + SIFT features. Thread-safe (const). */
class FeatureExtractor
{
public:
  /// @param wrap true if the image x axis wraps (360-degree panorama)
  FeatureExtractor(const FeatureParams& params, bool wrap);

  /**
   * @brief Features of a BGR (CV_8UC3) or grey (CV_8UC1) image.
   * Records the stages "mser" and "descriptors" in `times` when given. Regions are left at
   * kNoRegion.
   */
  FeatureSet extract(const cv::Mat& image, StageTimes* times = nullptr) const;

  const FeatureParams& params() const { return params_; }

private:
  FeatureParams params_;
  bool wrap_;
};

}  // namespace omni_topo_slam
