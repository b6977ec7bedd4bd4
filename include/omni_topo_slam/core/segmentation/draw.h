/**
 * @file draw.h
 * @brief Debug drawing of segmentations: region boundaries over the image.
 */
#pragma once

#include <opencv2/core.hpp>

namespace omni_topo_slam
{
/**
 * @brief Boundary pixels of a label map: 255 where the right or lower neighbour (the first
 * column, for the last, when wrapping) has another label, else 0.
 */
cv::Mat1b boundaryMask(const cv::Mat1i& labels, bool wrap = true);

/**
 * @brief The image (BGR, or grey shown as BGR) with the region boundaries drawn in `colour`.
 * @param image CV_8UC1, CV_8UC3 or CV_8UC4 of the labels' size
 * @param labels region labels
 * @param colour boundary colour (BGR)
 * @param thickness boundary width in pixels (>= 1; the mask is dilated for larger values)
 * @param wrap the x axis wraps (a boundary at the seam is drawn)
 * @throws std::invalid_argument on size or type mismatch
 */
cv::Mat drawSegmentation(const cv::Mat& image, const cv::Mat1i& labels,
                         const cv::Scalar& colour = cv::Scalar(0, 0, 255), int thickness = 1, bool wrap = true);

}  // namespace omni_topo_slam
