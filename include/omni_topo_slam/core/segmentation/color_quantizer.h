/**
 * @file color_quantizer.h
 * @brief JSEG stage A: perceptual colour quantisation into a class map (algorithms.md 2.1),
 * after Deng, Kenney, Moore & Manjunath, "Peer group filtering and perceptual color image
 * quantization" (ISCAS 1999).
 *
 *  1. BGR -> CIE L*u*v* (float input in [0,1], so L is in [0,100]).
 *  2. Peer group filtering (PGF) in a w x w window: the neighbours sorted by colour distance to the
 *     centre are cut where Fisher's criterion is largest; the centre is replaced by the
 *     Gaussian-weighted mean of its peer group, and T = distance to the farthest peer is kept
 *     (small in smooth areas, large in texture). Impulse noise (a jump larger than
 *     kPeerImpulseJump among the first or last w/2 sorted distances) is excluded.
 *  3. Weighted generalised Lloyd algorithm with LBG splitting, weights v = exp(-(T - T_min)), on
 *     N0 = clamp(round(kClustersPerPeerRadius * mean T), 2, max_classes) initial clusters.
 *  4. Agglomerative merging of clusters whose centroids are closer than the threshold (squared
 *     LUV distance); what is left is the number of classes.
 *
 * Speed and order independence: the GLA runs on a weighted colour histogram (cells of
 * kColorCellSize LUV units, each represented by the mean colour of its pixels, carrying the exact
 * integer sums of its pixels' weights and weighted colours) instead of a pixel subsample. It is
 * typically 20-50 times smaller than the image, every pixel contributes, and all sums are integer,
 * so the palette does not depend on pixel order: a circularly shifted panorama gets the same
 * palette and a shifted class map. Splitting is deterministic (along the axis of largest
 * variance), ties go to the lower cluster index.
 */
#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace omni_topo_slam
{
/// Initial cluster count per unit of mean peer-group radius (beta of the PGF paper).
constexpr double kClustersPerPeerRadius = 2.0;
/// Jump in sorted LUV distances that marks impulse noise in peer group filtering.
constexpr float kPeerImpulseJump = 16.f;
/// Standard deviation (px) of the spatial Gaussian weighting the peer-group mean.
constexpr double kPeerGaussSigma = 1.0;
/// Edge length (LUV units) of the colour histogram cells the GLA is trained on.
constexpr double kColorCellSize = 2.0;
/// Largest allowed quantisation threshold (squared LUV distance), as in the original program.
constexpr double kMaxQuantizeThreshold = 600.0;
/// Bounds on the number of colour classes.
constexpr int kMinClassesLimit = 2;
constexpr int kMaxClassesLimit = 64;

/** @brief Parameters of the colour quantiser. */
struct QuantizerParams
{
  /// Cluster-merge threshold on the squared LUV distance of centroids: 0 = automatic
  /// (kAutoThresholdPerRadius2 * T_avg^2, clamped), else (0, 600]; higher -> fewer classes.
  double threshold = 0.0;
  int max_classes = 32;        ///< upper bound on N0 and thus on the classes, [2, 64]
  int peer_group_window = 5;   ///< PGF window: 0 (no filtering), 3, 5 or 7
  bool wrap = true;            ///< x wraps in the PGF window (panorama)
};

/// Automatic threshold = this times the squared mean peer-group radius, clamped to the range below.
constexpr double kAutoThresholdPerRadius2 = 4.0;
constexpr double kAutoThresholdMin = 100.0;
constexpr double kAutoThresholdMax = 400.0;

/** @brief The result of quantising one image. */
struct ColorQuantization
{
  cv::Mat1b class_map;              ///< class per pixel, 0..num_classes-1
  int num_classes = 0;
  std::vector<cv::Vec3d> palette;   ///< class centroids in CIE L*u*v*
  int initial_clusters = 0;         ///< N0 (clusters before merging)
  double mean_peer_radius = 0.0;    ///< T_avg of the peer group filter (LUV units)
  double threshold = 0.0;           ///< merge threshold used (squared LUV distance)
};

/// @brief BGR (CV_8UC3) to CIE L*u*v* (CV_32FC3, L in [0,100]) through float [0,1] input.
cv::Mat3f bgrToLuv(const cv::Mat& bgr);

/**
 * @brief Peer group filter of a LUV image.
 * @param luv CV_32FC3 colours
 * @param window odd window size >= 3
 * @param wrap x wraps around; otherwise the window is truncated at the left/right borders
 * @param smoothed output, the peer-group means
 * @param radius output, the peer-group radius T per pixel (LUV units)
 */
void peerGroupFilter(const cv::Mat3f& luv, int window, bool wrap, cv::Mat3f& smoothed,
                     cv::Mat1f& radius);

/** @brief Quantises colour images into a class map. Thread-safe (const). */
class ColorQuantizer
{
public:
  /// @throws std::invalid_argument on parameters out of range
  explicit ColorQuantizer(const QuantizerParams& params);

  /// Quantises a BGR (CV_8UC3) image; an empty image gives an empty result.
  ColorQuantization quantize(const cv::Mat& bgr) const;

  const QuantizerParams& params() const { return params_; }

private:
  QuantizerParams params_;
};

}  // namespace omni_topo_slam
