/**
 * @file debug_image.cpp
 * @brief The debug picture of a frame (see debug_image.h).
 */
#include "omni_topo_slam/core/debug_image.h"

#include <algorithm>
#include <set>

#include <opencv2/imgproc.hpp>

#include "omni_topo_slam/core/segmentation/draw.h"

namespace omni_topo_slam
{
void drawWrappedCircle(cv::Mat& canvas, cv::Point centre, int radius, const cv::Scalar& colour, int thickness,
                       bool wrap)
{
  cv::circle(canvas, centre, radius, colour, thickness, cv::LINE_AA);
  if (!wrap)
    return;
  // The part beyond an edge, drawn again one image width over (cv::circle clips the rest).
  const int reach = radius + std::max(thickness, 1);
  if (centre.x - reach < 0)
    cv::circle(canvas, centre + cv::Point(canvas.cols, 0), radius, colour, thickness, cv::LINE_AA);
  if (centre.x + reach >= canvas.cols)
    cv::circle(canvas, centre - cv::Point(canvas.cols, 0), radius, colour, thickness, cv::LINE_AA);
}

void drawFeatures(cv::Mat& canvas, const FeatureSet& features, const std::vector<Correspondence>& matches,
                  const DebugStyle& style)
{
  const double to_canvas = features.image_width > 0 ? static_cast<double>(canvas.cols) / features.image_width : 1.0;
  std::set<int> matched;
  for (const auto& match : matches)
    matched.insert(match.query);
  for (std::size_t i = 0; i < features.keypoints.size(); ++i)
  {
    const auto& kp = features.keypoints[i];
    const cv::Point centre(cvRound(kp.pt.x * to_canvas), cvRound(kp.pt.y * to_canvas));
    const int radius = std::max(style.min_feature_radius, cvRound(0.5 * kp.size * to_canvas));
    if (matched.count(static_cast<int>(i)))
      drawWrappedCircle(canvas, centre, radius, style.inlier, 2, style.wrap);
    else
      drawWrappedCircle(canvas, centre, radius, style.feature, 1, style.wrap);
  }
}

cv::Mat drawFrameDetails(const FrameDetails& details, const DebugStyle& style)
{
  if (details.image.empty())
    return cv::Mat();
  cv::Mat canvas;
  if (details.image.channels() == 1)
    cv::cvtColor(details.image, canvas, cv::COLOR_GRAY2BGR);
  else if (details.image.channels() == 4)
    cv::cvtColor(details.image, canvas, cv::COLOR_BGRA2BGR);
  else
    canvas = details.image.clone();
  if (!details.labels.empty())
  {
    cv::Mat1i labels = details.labels;
    if (labels.size() != canvas.size())
      cv::resize(details.labels, labels, canvas.size(), 0, 0, cv::INTER_NEAREST);
    canvas.setTo(style.boundary, boundaryMask(labels, style.wrap));
  }
  drawFeatures(canvas, details.features, details.match.matches, style);
  return canvas;
}

}  // namespace omni_topo_slam
