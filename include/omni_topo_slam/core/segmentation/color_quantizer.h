/**
 * @file color_quantizer.h
 * @brief JSEG stage A: perceptual colour quantisation into a class map (the JSEG paper's first step),
 * after Deng, Kenney, Moore & Manjunath, "Peer group filtering and perceptual color image
 * quantization" (ISCAS 1999).
 *
 *  1. BGR -> CIE L*u*v* (sRGB, D65; the values of cv::COLOR_BGR2Luv on float input in [0,1] within
 *     0.02, so L is in [0,100]; computed per pixel by bgrToLuv because OpenCV's vectorised body and
 *     scalar tail round differently, which would make a pixel's value depend on its column), then
 *     exposure normalisation:
 *     L*, u*, v* are scaled by one gain so that the mean L* is kReferenceLightness (a global
 *     exposure change scales all three about equally, so the absolute thresholds below keep their
 *     meaning under lighting changes; the gain is clamped to [0.5, 2] so that a dark frame is not
 *     amplified into noise).
 *  2. Peer group filtering (PGF) in a w x w window: the neighbours sorted by colour distance to the
 *     centre are cut where Fisher's criterion is largest; the centre is replaced by the
 *     Gaussian-weighted mean of its peer group, and T = distance to the farthest peer is kept
 *     (small in smooth areas, large in texture). Impulse noise (a jump larger than
 *     kPeerImpulseJump among the first or last w/2 sorted distances) is excluded.
 *  3. Weighted generalised Lloyd algorithm with LBG splitting (every cluster, or at the last
 *     level the ones of largest distortion, split in two along their axis of largest variance,
 *     then Lloyd iterations until at most 1/1000 of the weight changes cluster), weights
 *     v = exp(-(T - T_min)), up to
 *     N0 = clamp(max(round(kClustersPerPeerRadius * mean T), kMinInitialClusters), 2, max_classes)
 *     clusters.
 *  4. Agglomerative merging of clusters whose centroids are closer than the threshold (squared
 *     LUV distance), closest pair first; what is left is the number of classes. Every pixel gets
 *     the class nearest to its colour cell's mean.
 *
 * Speed and order independence: the GLA runs on a weighted colour histogram (cells of
 * kColorCellSize LUV units, each represented by the mean colour of its pixels, carrying the exact
 * integer sums of its pixels' weights and weighted colours) instead of a pixel subsample. It is
 * typically 50-100 times smaller than the image, every pixel contributes, and all sums are integer,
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
/// Smallest initial cluster count (before merging), so that smooth images keep their colours.
constexpr int kMinInitialClusters = 8;
/// Mean L* after exposure normalisation (40-45 measured best on photo mosaics and for brightness
/// robustness; 50 and above cost boundary precision).
constexpr double kReferenceLightness = 45.0;
constexpr double kMinExposureGain = 0.5;
constexpr double kMaxExposureGain = 2.0;
/// Jump in sorted LUV distances that marks impulse noise in peer group filtering.
constexpr float kPeerImpulseJump = 16.f;
/// Standard deviation (px) of the spatial Gaussian weighting the peer-group mean.
constexpr double kPeerGaussSigma = 1.0;
/// Edge length (LUV units) of the colour histogram cells the GLA is trained on; a pixel is at
/// most 3.5 units from its cell's centre, far below the merge radius (>= 15.8 units).
constexpr double kColorCellSize = 4.0;
/// Largest allowed quantisation threshold (squared LUV distance), as in the original program.
constexpr double kMaxQuantizeThreshold = 600.0;
/// Bounds on the number of colour classes.
constexpr int kMinClassesLimit = 2;
constexpr int kMaxClassesLimit = 64;

/** @brief Parameters of the colour quantiser. */
struct QuantizerParams
{
  /// Cluster-merge threshold on the squared LUV distance of centroids: 0 = automatic
  /// ((kAutoThresholdRadii * T_avg)^2 clamped to [250, 600]), else (0, 600]; higher -> fewer
  /// classes.
  double threshold = 0.0;
  int max_classes = 32;       ///< upper bound on N0 and thus on the classes, [2, 64]
  int peer_group_window = 3;  ///< PGF window: 0 (no filtering), 3, 5 or 7
  bool wrap = true;           ///< x wraps in the PGF window (panorama)
};

/// Automatic threshold: centroids closer than this many mean peer-group radii merge, i.e.
/// (kAutoThresholdRadii * T_avg)^2, clamped to [kAutoThresholdMin, kAutoThresholdMax]
/// (250 is the original program's suggested value for colour images, 600 its upper limit).
constexpr double kAutoThresholdRadii = 5.0;
constexpr double kAutoThresholdMin = 250.0;
constexpr double kAutoThresholdMax = 600.0;

/** @brief The result of quantising one image. */
struct ColorQuantization
{
  cv::Mat1b class_map;  ///< class per pixel, 0..num_classes-1
  int num_classes = 0;
  std::vector<cv::Vec3d> palette;  ///< class centroids in exposure-normalised CIE L*u*v*
  int initial_clusters = 0;        ///< N0 (clusters before merging)
  double mean_peer_radius = 0.0;   ///< T_avg of the peer group filter (LUV units)
  double threshold = 0.0;          ///< merge threshold used (squared LUV distance)
  double exposure_gain = 1.0;      ///< LUV scale applied by the exposure normalisation
};

/**
 * @brief BGR (CV_8UC3, sRGB) to CIE L*u*v* (CV_32FC3, L in [0,100]), a fixed function of each
 * pixel's value (bit-identical wherever the pixel is). @throws std::invalid_argument on another type
 */
cv::Mat3f bgrToLuv(const cv::Mat& bgr);

/**
 * @brief Peer group filter of a LUV image.
 * @param luv CV_32FC3 colours
 * @param window 3, 5 or 7 (@throws std::invalid_argument otherwise)
 * @param wrap x wraps around; otherwise the window is truncated at the left/right borders
 * @param smoothed output, the peer-group means
 * @param radius output, the peer-group radius T per pixel (LUV units)
 */
void peerGroupFilter(const cv::Mat3f& luv, int window, bool wrap, cv::Mat3f& smoothed, cv::Mat1f& radius);

/** @brief Quantises colour images into a class map. Thread-safe (const). */
class ColorQuantizer
{
public:
  /// @throws std::invalid_argument on parameters out of range
  explicit ColorQuantizer(const QuantizerParams& params);

  /// Quantises a BGR (CV_8UC3) image; an empty image gives an empty result.
  /// @throws std::invalid_argument for another image type
  ColorQuantization quantize(const cv::Mat& bgr) const;

  const QuantizerParams& params() const { return params_; }

private:
  QuantizerParams params_;
};

}  // namespace omni_topo_slam
