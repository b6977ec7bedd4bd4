/**
 * @file jseg.h
 * @brief JSEG colour-texture segmentation (Deng & Manjunath, TPAMI 23(8), 2001) for panoramas
 * whose x axis wraps. Each stage is described in the header named below.
 *
 * Pipeline (stage names as recorded in Segmentation::times):
 *  - "resize":   the image is resized by `scale` (INTER_AREA); everything below runs on the copy;
 *  - "quantize": peer group filtering + weighted GLA colour quantisation -> class map
 *                (color_quantizer.h);
 *  - "jimage":   the J-images growing needs (jimage.h);
 *  - "grow":     multiscale valley determination and growing (region_growing.h) from the
 *                starting scale S (from the working image size) down num_scales scales;
 *  - "merge":    class-histogram merging of adjacent regions (region_merge.h);
 *  - "upsample": labels back to full resolution by nearest neighbour.
 * With `wrap` every neighbourhood operation wraps in x, so a region crossing the left/right edge
 * is one region, and a circularly shifted panorama (by a multiple of 1/scale pixels) gets the
 * shifted segmentation.
 *
 * Defaults and why (measured on photo mosaics with known regions; figures in
 * bench/bench_jseg.cpp): scale 0.25 (best boundary accuracy at full resolution, 1/5 of the cost
 * of 0.5); peer group window 3 (fewer, cleaner classes than 5 at half the cost); exposure
 * normalisation of L*u*v* to a mean L* of 45 (lighting changes); automatic quantisation threshold
 * ((5 mean peer radii)^2 within [250, 600]); one scale, the starting one (refining at finer
 * scales splits photographic textures into fragments the histogram merge cannot rejoin; pixel-wise
 * growth still places the boundaries with the scale-1 J-image); valley sizes scaled by the
 * working image's area over the starting scale's region area (4.8 for a 2048x618 panorama at any
 * scale); merge threshold 0.4 (the original's).
 */
#pragma once

#include <opencv2/core.hpp>

#include "omni_topo_slam/core/segmentation/region_growing.h"
#include "omni_topo_slam/core/types.h"

namespace omni_topo_slam
{
/// Largest accepted num_scales (the count is clamped to the starting scale anyway).
constexpr int kMaxJsegScales = 6;
/// Starting scale: the largest s (up to this) whose "region size" 64 * 2^(s-1) fits min(W, H)
/// of the working image (4 for 2048x618, 3 for 1024x309, 2 for 512x155).
constexpr int kMaxAutoJsegScales = 4;
constexpr int kJsegRegionSizeScale1 = 64;
/// Scales used when num_scales is 0: the starting scale only (measured best on photo mosaics);
/// pixel-wise growth still refines the boundaries with the scale-1 J-image.
constexpr int kAutoJsegNumScales = 1;
/// merge_threshold range; at sqrt(2) and above every adjacent pair merges.
constexpr double kMaxMergeThreshold = 1.5;

/**
 * @brief Parameters of JSEG (defaults are the original program's unless noted). Each field but
 * those marked "not a parameter" is one parameter of the registry; its key (in the comment),
 * unit, meaning and range are in visitParams() (params.h).
 */
struct JsegParams
{
  bool enabled = true;              ///< segmentation_enabled (false: the whole image is one region)
  double scale = 0.25;              ///< segmentation_scale, (0, 1]
  double quantize_threshold = 0.0;  ///< segmentation_quantize_threshold (squared L*u*v* distance: 250 = 15.8 units)
  int max_classes = 32;             ///< segmentation_max_classes
  /// segmentation_num_scales, counted down from the starting scale (as the original's -l); clamped to
  /// the starting scale.
  int num_scales = 0;
  double merge_threshold = 0.4;  ///< segmentation_merge_threshold
  bool wrap = true;              ///< not a parameter: panorama_wrap, set by the pipeline
  /// Not a parameter: `scale` applies to the image as if it were at most this wide (px; 0 = its
  /// own width), so that a wider camera image is segmented at the same working size (the
  /// pipeline passes its feature width).
  int reference_width = 0;
  int peer_group_window = 3;  ///< segmentation_peer_group_window (measured)
};

/** @brief The result of segmenting one image. */
struct Segmentation
{
  cv::Mat1i labels;  ///< full-resolution label map, values 0..num_regions-1
  int num_regions = 0;
  StageTimes times;  ///< per-stage milliseconds (quantisation, J-images, growing, merging)
};

/** @brief Segments colour images into colour-texture regions. Thread-safe (const). */
class JsegSegmenter
{
public:
  /// @throws std::invalid_argument on parameters out of range
  explicit JsegSegmenter(const JsegParams& params);

  /**
   * Segments a BGR (CV_8UC3), BGRA (CV_8UC4) or grey (CV_8UC1) image. An empty image or another
   * type gives an empty result (num_regions 0) and a warning in the log.
   */
  Segmentation segment(const cv::Mat& image) const;

  /**
   * Stages "jimage", "grow" and "merge" on a ready class map (CV_8U, classes 0..C-1) at its own
   * resolution: no resizing, no quantisation. For tests and benchmarks of the spatial stages.
   */
  Segmentation segmentClassMap(const cv::Mat1b& class_map) const;

  /// Scales and valley sizes used for a working image of this size.
  GrowthParams growthParams(const cv::Size& working_size) const;

  /// Size of the working copy of an image of this size (workingScale applied, at least 1x1).
  cv::Size workingSize(const cv::Size& image_size) const;

  /// The resize factor of an image of this size: `scale`, times reference_width / width for an
  /// image wider than reference_width.
  double workingScale(const cv::Size& image_size) const;

  const JsegParams& params() const { return params_; }

private:
  JsegParams params_;
};

}  // namespace omni_topo_slam
