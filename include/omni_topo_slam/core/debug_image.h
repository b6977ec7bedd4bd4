/**
 * @file debug_image.h
 * @brief The debug picture of a frame, for people to look at: region boundaries, features and
 * the features matched with the frame the map compared it with. One drawer for the node's
 * ~debug_image and the tools; seam-aware, since a panorama's left and right edges meet.
 */
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "omni_topo_slam/core/pipeline.h"
#include "omni_topo_slam/core/types.h"

namespace omni_topo_slam
{
/** @brief Colours and sizes of a debug picture. */
struct DebugStyle
{
  cv::Scalar boundary = cv::Scalar(255, 0, 255);  ///< region boundaries (BGR)
  cv::Scalar feature = cv::Scalar(0, 220, 255);   ///< features (BGR), a circle of their scale, 1 px
  cv::Scalar inlier = cv::Scalar(0, 255, 0);      ///< matched features (BGR), 2 px
  int min_feature_radius = 2;                     ///< px
  /// The image is a 360-degree panorama: a boundary between the last and the first column is
  /// drawn, and a circle crossing the left or right edge continues on the other side.
  bool wrap = true;
};

/**
 * @brief Draws a circle (cv::circle's thickness; cv::LINE_AA) that, when `wrap`, continues
 * across the left/right edge of the image instead of being cut there.
 */
void drawWrappedCircle(cv::Mat& canvas, cv::Point centre, int radius, const cv::Scalar& colour, int thickness,
                       bool wrap);

/**
 * @brief Draws `features` onto `canvas` (BGR): each a circle of half its scale, at least
 * style.min_feature_radius, in style.feature; those named as `query` by a match in
 * style.inlier. Coordinates refer to an image of features.image_width columns and are scaled to
 * the canvas.
 */
void drawFeatures(cv::Mat& canvas, const FeatureSet& features, const std::vector<Correspondence>& matches,
                  const DebugStyle& style = {});

/**
 * @brief The debug picture of a frame (BGR, the image's size): its region boundaries (the
 * labels scaled to the image when they are smaller), every feature, and the features that
 * survived the match with details.base_frame highlighted (drawFeatures). An empty image when
 * the details hold none.
 */
cv::Mat drawFrameDetails(const FrameDetails& details, const DebugStyle& style = {});

}  // namespace omni_topo_slam
