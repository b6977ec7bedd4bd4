/**
 * @file mser_sift.h
 * @brief Local features of a panorama: MSER regions (both polarities) described by upright SIFT.
 *
 * Steps: grey image at the feature scale, the bottom `mask_bottom` of its rows cut off, global
 * contrast-limited histogram equalisation (makes MSER insensitive to global gain and gamma), wrap
 * padding of the x axis so regions crossing the seam are found once, MSER, moment ellipses,
 * de-duplication of nested near-identical regions, SIFT descriptors on the padded image with
 * octave packing, or, with `affine_patches`, on each region's affine-normalised patch (its moment
 * ellipse warped onto a circle, all patches described by one SIFT call on a mosaic of them).
 * Keypoints are returned in the coordinates of the input image, x in [0, width).
 *
 * The noise floor (`noise_floor`): MSER keeps a region whose area hardly changes over `mser_delta`
 * grey levels, and on a plain wall or ceiling the camera's noise makes such regions once the step
 * falls below about the noise's standard deviation (correlated noise and JPEG blocks more readily
 * than white noise). The equalisation multiplies the noise by its gain, which is largest on the
 * levels where the histogram peaks, that is on those plain surfaces. So the noise of the frame's
 * flattest areas is measured (flatNoiseLevel()), the equalisation's clip limit is lowered until
 * its gain keeps that noise below `mser_delta / noise_floor`, and where even no gain is too much
 * the step itself is raised. Textured levels keep their contrast; a clean frame is equalised
 * exactly as without the floor.
 *
 * The finer pass (`fine_delta`, `fine_min_area`, `fine_below`, `fine_texture`): when the first pass
 * keeps fewer than `fine_below` regions (plain corridors, dim rooms), MSER runs again with a finer
 * step and a smaller least area, under the same noise floor, and its regions join the first
 * pass's (both polarities, duplicates removed). A frame that is plain at a glance (less than
 * `fine_texture` of its noise blocks show structure) goes straight to the finer pass instead:
 * its regions include nearly all of the first pass's, and an MSER pass is most of the stage's
 * cost. Frames with enough features pay nothing for it.
 *
 * Why the bottom mask: below the horizon an omnidirectional camera sees the ground close to the
 * robot (and often the robot itself). Asphalt, gravel and floor tiles give many MSERs whose
 * descriptors match the same ground anywhere: on the generated campus they were 60 % of all
 * features but carried 2 % of the GTM inliers between frames 2 m apart, and 80 % of those
 * between frames 15+ m apart. Cutting them raised C at 2-3.5 m from ~0.1 to ~0.25 while the
 * hardest far-apart pairs fell (tune_defaults --study; doc/evaluation.md, "Choosing the defaults").
 */
#pragma once

#include <opencv2/core.hpp>

#include "omni_topo_slam/core/types.h"

namespace omni_topo_slam
{
/**
 * @brief MSER detection and SIFT description. Each field is one parameter of the registry; its
 * key (in the comment), unit, meaning and range are in visitParams() (params.h).
 */
struct FeatureParams
{
  int width = 1024;                  ///< feature_width
  int mser_delta = 5;                ///< feature_mser_delta
  int mser_min_area = 30;            ///< feature_mser_min_area
  double mser_max_area = 0.015;      ///< feature_mser_max_area
  double mser_max_variation = 0.25;  ///< feature_mser_max_variation
  double noise_floor = 0.8;          ///< feature_mser_noise_floor
  int fine_delta = 3;                ///< feature_mser_fine_delta
  int fine_min_area = 10;            ///< feature_mser_fine_min_area
  int fine_below = 150;              ///< feature_mser_fine_below
  double fine_texture = 0.55;        ///< feature_mser_fine_texture
  int max_features = 1500;           ///< feature_max_count
  bool equalize = true;              ///< feature_equalize
  double equalize_clip = 2.0;        ///< feature_equalize_clip
  double mask_bottom = 0.3;          ///< feature_mask_bottom
  bool affine_patches = true;        ///< feature_affine_patches
};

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
  /// The grey image equalised as params_ ask, with a gain of at most `max_gain`; `gain` is set
  /// to the gain used (1 without equalisation).
  cv::Mat equalise(const cv::Mat& grey, double max_gain, double& gain) const;

  FeatureParams params_;
  bool wrap_;
};

/**
 * @brief Noise of a grey (CV_8UC1) image's flattest areas: the standard deviation (grey levels)
 * left in square blocks (24 px per 1024 px of image width, at least 8) once each block's best
 * plane is removed (so smooth shading is not noise), at the 5th percentile over the blocks (so
 * texture is not noise while a twentieth of the image is plain). Blocks with a pixel at 0 or 255
 * are skipped: clipping hides the noise. 0 when the image has no such block.
 */
double flatNoiseLevel(const cv::Mat& grey);

}  // namespace omni_topo_slam
