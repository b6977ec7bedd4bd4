/**
 * @file region_merge.h
 * @brief JSEG stage C: agglomerative merging of adjacent regions by colour-class histogram
 * (the last step of JSEG, Deng & Manjunath 2001).
 *
 * Each region's histogram over the colour classes is normalised to sum 1; the distance of two
 * adjacent regions is the Euclidean distance of their histograms (at most sqrt(2)). The closest
 * adjacent pair is merged (histograms add, pixel-count weighted) and its distances to its
 * neighbours are recomputed, until the smallest distance is not below the threshold.
 * Implementation: a region adjacency graph (4-neighbourhood, across the seam when wrapping),
 * a min-heap of (distance, pair) with lazy invalidation by version stamps, union-find labels.
 * Complexity O(E log E * C) for E adjacencies and C classes.
 */
#pragma once

#include <opencv2/core.hpp>

#include "omni_topo_slam/core/segmentation/region_growing.h"

namespace omni_topo_slam
{
/// Largest possible distance of two normalised histograms.
constexpr double kMaxHistogramDistance = 1.4142135623730951;

/**
 * @brief Merges adjacent regions whose class histograms are closer than `threshold`.
 * @param regions labels 0..num_regions-1
 * @param class_map CV_8U classes of the same size
 * @param threshold in [0, sqrt(2)]; 0 merges nothing
 * @param wrap the x axis wraps (regions touching across the seam are adjacent)
 * @return the merged map, labels numbered in raster order of first appearance
 * @throws std::invalid_argument on size mismatch
 */
RegionMap mergeRegions(const RegionMap& regions, const cv::Mat1b& class_map, double threshold, bool wrap);

}  // namespace omni_topo_slam
