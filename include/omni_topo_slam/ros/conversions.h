/**
 * @file conversions.h
 * @brief Every conversion between ROS messages and the core's plain types, in pairs side by
 * side: images `...ToCv` / `...FromCv`, everything else `...ToMsg` / `...FromMsg`.
 *
 * Image conversions never throw: a malformed image is a per-frame outcome, returned as an error
 * text that names what is wrong (the caller adds the frame index).
 */
#pragma once

#include <cstdint>
#include <string>

#include <geometry_msgs/Pose.h>
#include <geometry_msgs/Transform.h>
#include <opencv2/core.hpp>
#include <ros/time.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/Header.h>

#include "omni_topo_slam/core/mapping/map_snapshot.h"
#include "omni_topo_slam/core/pipeline.h"
#include "omni_topo_slam/ros/messages.h"

namespace omni_topo_slam_ros
{
/** @brief An image converted for the pipeline, or why it could not be. */
struct ImageConversion
{
  cv::Mat image;      ///< CV_8UC3 (BGR) or CV_8UC1 (grey), owning its pixels; empty on failure
  std::string error;  ///< what is wrong with the message; empty on success

  bool ok() const { return error.empty(); }
};

// ---------------------------------------------------------------------------------------------
// Images
// ---------------------------------------------------------------------------------------------

/**
 * @brief sensor_msgs/Image -> BGR or grey 8-bit image.
 *
 * mono8 and mono16 (scaled by 255/65535) give grey; bgr8, rgb8, bgra8 and rgba8 give BGR. Any
 * other encoding (32FC1, bayer_*, yuv422 ...), a zero size, a row step shorter than a row or
 * data shorter than step * height is refused with a message naming the problem.
 */
ImageConversion imageToCv(const sensor_msgs::Image& msg);
/** @brief BGR (CV_8UC3 -> bgr8) or grey (CV_8UC1 -> mono8) image -> sensor_msgs/Image. */
sensor_msgs::ImagePtr imageFromCv(const cv::Mat& image, const std_msgs::Header& header);

/**
 * @brief sensor_msgs/CompressedImage (PNG, JPEG ... anything cv::imdecode reads) -> BGR or grey
 * 8-bit image; 16-bit images are scaled to 8 bits, alpha is dropped. Undecodable data is refused.
 */
ImageConversion compressedToCv(const sensor_msgs::CompressedImage& msg);
/**
 * @brief Image -> sensor_msgs/CompressedImage in `format` ("png" or "jpeg").
 * @throws std::invalid_argument for another format or an image OpenCV cannot encode.
 */
sensor_msgs::CompressedImage compressedFromCv(const cv::Mat& image, const std_msgs::Header& header,
                                              const std::string& format);

// ---------------------------------------------------------------------------------------------
// Time and poses
// ---------------------------------------------------------------------------------------------

/** @brief Seconds -> ros::Time, clamped to the range ros::Time can hold (0 .. 2^32 s). */
ros::Time timeToMsg(double stamp_sec);
/** @brief ros::Time -> seconds. */
double timeFromMsg(const ros::Time& stamp);

/** @brief Planar pose -> 3D pose at z = 0 with a yaw-only orientation. */
geometry_msgs::Pose poseToMsg(const omni_topo_slam::Pose2D& pose);
/** @brief 3D pose -> planar pose: x, y and the yaw of the orientation. */
omni_topo_slam::Pose2D poseFromMsg(const geometry_msgs::Pose& pose);
/** @brief tf transform (e.g. map -> base_link) -> planar pose of the child frame. */
omni_topo_slam::Pose2D poseFromTransform(const geometry_msgs::Transform& transform);

// ---------------------------------------------------------------------------------------------
// The map
// ---------------------------------------------------------------------------------------------

/**
 * @brief The whole map -> TopologicalMap message. Member and representative stamps come from
 * the map's frame records (0 for a member without a record).
 * @param current place of the last processed frame (kNoPlace if none)
 * @param header stamp of the last processed frame, frame_id the map frame
 */
omni_topo_slam::TopologicalMapMsg mapToMsg(const omni_topo_slam::MapSnapshot& map, omni_topo_slam::PlaceId current,
                                           const std_msgs::Header& header);
/**
 * @brief TopologicalMap message -> map. Frame records are rebuilt from the members (index,
 * stamp, place); what the message does not carry (per-frame similarity, flags, poses) is left
 * at its default.
 */
omni_topo_slam::MapSnapshot mapFromMsg(const omni_topo_slam::TopologicalMapMsg& msg);

// ---------------------------------------------------------------------------------------------
// Per-frame results and queries
// ---------------------------------------------------------------------------------------------

/**
 * @brief The outcome of one processed frame -> PlaceEvent (stage names and milliseconds in
 * pipeline order).
 * @param header the image's header
 * @param rejected_frames frames rejected as malformed so far
 * @param dropped_frames frames dropped from the full queue so far
 * @param unsaved_frames frames not in the database because writing it fails (0 if all are stored)
 */
omni_topo_slam::PlaceEvent eventToMsg(const omni_topo_slam::FrameResult& result, const std_msgs::Header& header,
                                      std::int64_t rejected_frames, std::int64_t dropped_frames,
                                      std::int64_t unsaved_frames = 0);

/**
 * @brief A ranked query -> QueryPlace response: success, ranked places, and the best place if it
 * reaches `join_threshold` (else best_place = -1).
 */
void queryToMsg(const omni_topo_slam::QueryResult& result, double join_threshold,
                omni_topo_slam::QueryPlace::Response& response);

}  // namespace omni_topo_slam_ros
