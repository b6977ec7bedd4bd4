/**
 * @file mser_sift.h
 * @brief Local features of a panorama: MSER regions (both polarities) described by upright SIFT.
 *
 * Steps (algorithms.md sections 3 and 8): grey image at the feature scale, global histogram
 * equalisation (makes MSER insensitive to global gain and gamma), wrap padding of the x axis so
 * regions crossing the seam are found once, MSER, moment ellipses, de-duplication of nested
 * near-identical regions, SIFT descriptors on the padded image with octave packing. Keypoints are
 * returned in the coordinates of the input image, x in [0, width).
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
