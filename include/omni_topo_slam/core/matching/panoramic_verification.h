/**
 * @file panoramic_verification.h
 * @brief Geometric verification made for 360-degree panoramas: the matches of a true revisit
 * agree on one azimuth shift (the change of heading), up to the parallax of the translation.
 *
 * Model. Between two panoramas taken at nearby positions of a planar robot, a scene point seen
 * at azimuth a in the current image appears at azimuth
 *     b = a + s + A sin(a - phi) + e,
 * where s is the heading change (a circular shift of the whole image), the sinusoid is the
 * first-order parallax of a translation in direction phi for points at one typical depth
 * (A = translation / depth), and e is what depth differences add. Rows change little: a point's
 * elevation changes with its distance only. A match is an inlier when its azimuth residual
 * |e| <= azimuth_tolerance and its row moved by at most vertical_tolerance of the height.
 * Random (false) matches spread uniformly over the circle, so they agree with one shift only
 * by chance, while true ones pile up: the test is cheap (O(n log n)), needs no calibration of
 * the vertical field of view, and holds whatever the heading (a reverse traversal is a shift by
 * half the width).
 *
 * Fit (deterministic):
 *  1. Matches whose row moved more than vertical_tolerance are out.
 *  2. The shift s0 is the centre of the densest azimuth window of width 2 azimuth_tolerance
 *     (a circular sweep over the sorted differences; ties to the smaller difference).
 *  3. With max_parallax > 0, (s, A cos phi, A sin phi) are fitted by least squares to the
 *     matches within azimuth_tolerance + max_parallax of s0, re-weighted (Tukey's biweight)
 *     a few times; A is clamped to max_parallax. With max_parallax = 0 the model is the shift
 *     alone (its circular mean).
 *  4. Inliers: residual within azimuth_tolerance of the model; then one refit on them.
 *
 * Significance: the number of false alarms NFA = tests * P(Binomial(n, p) >= k), with n the
 * matches in, k the inliers, p the chance that a random match is an inlier (window share
 * times vertical share) and `tests` the number of distinguishable models. log10(NFA) well
 * below 0 means the agreement is no accident, whatever the image's texture or feature count.
 */
#pragma once

#include <limits>
#include <vector>

#include <opencv2/core.hpp>

namespace omni_topo_slam
{
/**
 * @brief Parameters of the panoramic verification. Each field is one parameter of the registry;
 * its key (in the comment), unit, meaning and range are in visitParams() (params.h).
 */
struct VerifyParams
{
  bool enabled = true;               ///< verify_enabled (false: every correspondence is an inlier, no heading)
  double azimuth_tolerance = 6.0;    ///< verify_azimuth_tolerance
  double vertical_tolerance = 0.08;  ///< verify_vertical_tolerance
  double max_parallax = 15.0;        ///< verify_max_parallax
  bool before_gtm = false;           ///< verify_before_gtm (SimilarityMeasure's)
  double min_coverage = 0.0;         ///< verify_min_coverage (SimilarityMeasure's; see azimuthCoverage)
};

/** @brief The outcome of verifying one set of correspondences. */
struct PanoramicFit
{
  std::vector<int> inliers;  ///< indices into p/q, ascending
  /// Relative heading of the current image to the base image (rad, in (-pi, pi]): positive when
  /// the current view is turned counter-clockwise (to the left), for panoramas whose x runs
  /// clockwise (left to right, the usual unwrapping). NaN when nothing was fitted.
  double heading = std::numeric_limits<double>::quiet_NaN();
  double parallax = 0.0;  ///< rad: fitted amplitude A of the translation term
  /// log10 of the number of false alarms of the inlier count (0 when nothing was fitted).
  double log10_nfa = 0.0;
  int candidates = 0;  ///< correspondences that passed the vertical test
};

/**
 * @brief Fits the panoramic model to correspondences p[i] (current) <-> q[i] (base).
 * @param size_p size of the current image (x wraps at its width)
 * @param size_q size of the base image
 * @throws std::invalid_argument if p.size() != q.size() or a size is empty
 */
PanoramicFit verifyPanoramic(const std::vector<cv::Point2f>& p, const std::vector<cv::Point2f>& q,
                             const cv::Size& size_p, const cv::Size& size_q, const VerifyParams& params);

/// Azimuth sectors of azimuthCoverage (30 degrees each).
constexpr int kCoverageSectors = 12;
/// Features a sector needs to count as textured in azimuthCoverage.
constexpr int kTexturedSectorFeatures = 3;

/**
 * @brief How much of the panorama's texture a set of matches spans: of the kCoverageSectors
 * azimuth sectors holding at least kTexturedSectorFeatures of `features`, the share that holds
 * at least one of `matched` (x in [0, width), the columns of a 360-degree panorama); 0 when no
 * sector is textured.
 *
 * A revisit matches all around the robot; a look-alike facade elsewhere matches only where the
 * facade is, however many matches it has there.
 */
double azimuthCoverage(const std::vector<cv::Point2f>& features, const std::vector<cv::Point2f>& matched, int width);

/// log10 of P(Binomial(n, p) >= k), exact (summed in log space); 0 for k <= 0.
double log10BinomialTail(int n, int k, double p);

}  // namespace omni_topo_slam
