/**
 * @file conversions.h
 * @brief Every conversion between ROS messages and the core's plain types, in pairs side by
 * side: images `...ToCv` / `...FromCv` (image_conversions.h, included here), everything else
 * `...ToMsg` / `...FromMsg`.
 */
#pragma once

#include <cstdint>
#include <string>

#include <geometry_msgs/Pose.h>
#include <geometry_msgs/Transform.h>
#include <ros/time.h>
#include <std_msgs/Header.h>
#include <opencv2/core.hpp>

#include "omni_topo_slam/core/mapping/map_snapshot.h"
#include "omni_topo_slam/core/pipeline.h"
#include "omni_topo_slam/core/route.h"
#include "omni_topo_slam/ros/image_conversions.h"
#include "omni_topo_slam/ros/messages.h"

namespace omni_topo_slam_ros
{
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
omni_topo_slam::TopologicalMap mapToMsg(const omni_topo_slam::MapSnapshot& map, omni_topo_slam::PlaceId current,
                                        const std_msgs::Header& header);
/**
 * @brief TopologicalMap message -> map. Frame records are rebuilt from the members (index,
 * stamp, place); what the message does not carry (per-frame similarity, flags, poses) is left
 * at its default.
 */
omni_topo_slam::MapSnapshot mapFromMsg(const omni_topo_slam::TopologicalMap& msg);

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
 * @brief A localisation-mode answer for one frame -> PlaceEvent: `localization` set, the best
 * ranked place if it reaches `join_threshold` (else place -1, "unknown"), its similarity and
 * inliers, the feature count, `total_ms`; no new place, no loop closure.
 * @param frame the frame's index in the input stream
 */
omni_topo_slam::PlaceEvent localizationToMsg(const omni_topo_slam::QueryResult& result, double join_threshold,
                                             const std_msgs::Header& header, omni_topo_slam::FrameIndex frame,
                                             double total_ms, std::int64_t rejected_frames,
                                             std::int64_t dropped_frames);

/**
 * @brief A ranked query -> QueryPlace response: success, ranked places, and the best place if it
 * reaches `join_threshold` (else best_place = -1).
 */
void queryToMsg(const omni_topo_slam::QueryResult& result, double join_threshold,
                omni_topo_slam::QueryPlace::Response& response);

/**
 * @brief A route -> GetRoute response: one RouteStep per place (label, pose if known, traversals
 * of the edge into it) and the length (NaN when a pose on the route is unknown).
 */
void routeToMsg(const omni_topo_slam::Route& route, const omni_topo_slam::MapSnapshot& map,
                omni_topo_slam::GetRoute::Response& response);

}  // namespace omni_topo_slam_ros
