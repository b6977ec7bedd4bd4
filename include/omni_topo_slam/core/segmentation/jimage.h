/**
 * @file jimage.h
 * @brief J-images of a colour-class map (JSEG stage B: the J criterion and its multiscale windows).
 *
 * For the lattice points z of a window and their classes, J = (S_T - S_W) / S_W with
 * S_T = sum ||z - m||^2 and S_W = sum_c sum_{z in class c} ||z - m_c||^2. J is ~0 inside a
 * uniformly textured region and large near region boundaries.
 *
 * The window is the 69-point disc of the 9x9 lattice (offsets |i|, |j| <= 4, |i| + |j| <= 6; rows
 * of 5, 7, 9, 9, 9, 9, 9, 7, 5 points) spread by the scale's lattice step d = 2^(scale-1): the
 * 9x9, 17x17, 33x33 and 65x65 windows of scales 1-4. Windows are truncated at the top and bottom
 * borders (only points inside the image count); in x they wrap (360 degree panorama) or are
 * truncated.
 *
 * Computation: polyphase sliding window. Each row of centres of one lattice phase is swept one
 * lattice step at a time while per-class moments (count, coordinate sums, sum of squared
 * coordinates) are updated for the 9 points that leave and the 9 that enter: O(18 N) per scale,
 * independent of the number of classes, and the window is never re-summed.
 *
 * Exactness: every scatter is an integer (count times scatter) divided by the count, converted
 * to fixed point by a fixed function of (integer, count); sums are integer. J therefore depends
 * only on the window's content, not on the sweep's history or origin, so a circularly shifted
 * class map gives a bit-identically shifted J-image.
 */
#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

namespace omni_topo_slam
{
/// Radius of the basic window in lattice steps (a 9x9 lattice).
constexpr int kJWindowRadius = 4;
/// Number of lattice points of the basic (disc-shaped) window.
constexpr int kJWindowPoints = 69;
/// Fixed-point scale of J in the integer J-image: J_fixed = round(J * kJFixedOne).
constexpr std::int32_t kJFixedOne = 1 << 16;
/// Largest supported number of colour classes in a class map (values 0..255 of a CV_8U map).
constexpr int kMaxClassCount = 256;

/// Lattice step d = 2^(scale-1) of JSEG scale `scale` (1-based).
inline int jImageStep(int scale)
{
  return 1 << (scale - 1);
}
/// Window size in pixels of JSEG scale `scale`: 9, 17, 33, 65, ...
inline int jImageWindowSize(int scale)
{
  return 2 * kJWindowRadius * jImageStep(scale) + 1;
}

/**
 * @brief J-image in fixed point (J * kJFixedOne, clamped to INT32_MAX) of a class map.
 * @param class_map CV_8U class labels (any values 0..255)
 * @param step lattice step d >= 1 (1, 2, 4, 8 for scales 1-4)
 * @param wrap x wraps around (panorama); otherwise windows are truncated at the left/right borders
 * @throws std::invalid_argument if step < 1 or the class map is not CV_8U
 */
cv::Mat1i computeJImageFixed(const cv::Mat1b& class_map, int step, bool wrap);

/// @brief The same J-image as floating-point J values (computeJImageFixed / kJFixedOne).
cv::Mat1f computeJImage(const cv::Mat1b& class_map, int step, bool wrap);

}  // namespace omni_topo_slam
