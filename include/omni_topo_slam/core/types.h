/**
 * @file types.h
 * @brief Plain data types shared by every stage of the ROS-free core.
 *
 * Everything that crosses a stage boundary (segmentation -> features -> matching -> mapping ->
 * storage) is one of these structs. None of them knows about ROS.
 */
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace omni_topo_slam
{
/// Index of an image in the input stream (0-based, counting skipped messages).
using FrameIndex = std::int64_t;
/// Identifier of a place (node of the topological map).
using PlaceId = std::int32_t;

constexpr PlaceId kNoPlace = -1;
/// Region label of a feature that lies in no segmented region.
constexpr int kNoRegion = -1;

/** @brief A planar pose in the map frame (metres, radians). */
struct Pose2D
{
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;
};

/**
 * @brief The local features of one panorama.
 *
 * Row i of `descriptors` describes `keypoints[i]`, which lies in region `regions[i]`.
 * Keypoint x coordinates are in [0, image_width): the panorama wraps at image_width.
 */
struct FeatureSet
{
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;       ///< N x 128, CV_32F (SIFT; values in [0, 255])
  std::vector<int> regions;  ///< region label per feature, kNoRegion if none
  int image_width = 0;       ///< width of the image the coordinates refer to (px)
  int image_height = 0;      ///< height of the image the coordinates refer to (px)

  std::size_t size() const { return keypoints.size(); }
  bool empty() const { return keypoints.empty(); }
};

/** @brief A tentative or verified match: feature `query` of one image with `train` of another. */
struct Correspondence
{
  int query = -1;
  int train = -1;
  float distance = 0.f;  ///< L2 distance between the descriptors
};

/** @brief Milliseconds spent in each named stage of one frame, in pipeline order. */
struct StageTimes
{
  std::vector<std::pair<std::string, double>> stages;

  void add(const std::string& name, double ms);
  double get(const std::string& name) const;  ///< 0 if the stage did not run
  double total() const;
};

}  // namespace omni_topo_slam
