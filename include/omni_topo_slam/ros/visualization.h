/**
 * @file visualization.h
 * @brief What the node draws for people: rviz markers of the map and the debug image.
 */
#pragma once

#include <string>
#include <vector>

#include <geometry_msgs/Point.h>
#include <geometry_msgs/TransformStamped.h>
#include <std_msgs/Header.h>
#include <visualization_msgs/MarkerArray.h>
#include <opencv2/core.hpp>

#include "omni_topo_slam/core/mapping/map_snapshot.h"
#include "omni_topo_slam/core/pipeline.h"

namespace omni_topo_slam_ros
{
/// rviz frame of the markers when ~map_frame is empty (no tf): rviz needs some fixed frame.
constexpr const char* kDefaultMarkerFrame = "map";

/**
 * @brief Where a place is drawn: at its pose if known, else at a stable spot of a Vogel spiral
 * by id (place k at radius ~sqrt(k), golden-angle steps), so places never move between frames.
 */
geometry_msgs::Point placePosition(const omni_topo_slam::PlaceRecord& place);

/**
 * @brief The transform `parent` -> `child` that puts `child` where the current place is drawn
 * (placePosition; the representative's yaw when its pose is known), at the origin when there is
 * no current place. The node broadcasts it as ~place_frame, which rviz/topo_slam.rviz follows.
 * @param parent the markers' frame (empty: kDefaultMarkerFrame)
 */
geometry_msgs::TransformStamped placeTransform(const omni_topo_slam::MapSnapshot& map, omni_topo_slam::PlaceId current,
                                               const std::string& parent, const std::string& child,
                                               const ros::Time& stamp);

/// Width class of an edge marker: floor(log2(traversals)), at most 4 (16+ traversals).
int edgeWidthClass(int traversals);

/**
 * @brief rviz markers for the map: a DELETEALL first (a reset or a load leaves no stale marker),
 * a sphere per place (namespace "places", marker id = place id), the edges as line lists
 * ("edges", one per width class, marker id = edgeWidthClass, wider for more traversals), a text per place with its id and label ("labels"), the current place larger and
 * in another colour.
 * @param header stamp and frame for every marker (empty frame_id: kDefaultMarkerFrame)
 */
visualization_msgs::MarkerArray mapToMarkers(const omni_topo_slam::MapSnapshot& map, omni_topo_slam::PlaceId current,
                                             const std_msgs::Header& header);

/** @brief JPEG quality of place thumbnails (0..100). */
constexpr int kThumbnailQuality = 85;

/**
 * @brief A JPEG picture of a frame for people to look at: resized to `width` px (its aspect
 * kept; never enlarged), quality kThumbnailQuality. Empty for an empty image or width <= 0.
 */
std::vector<unsigned char> thumbnailJpeg(const cv::Mat& image, int width);

/**
 * @brief The debug picture of the last frame (BGR): omni_topo_slam::drawFrameDetails (JSEG
 * region boundaries, every feature as a circle of its scale, the features that survived GTM
 * against the matched representative in bold; seam-aware) and a caption with the frame, place,
 * similarity and match counts. An empty image if the details hold none.
 */
cv::Mat drawDebugImage(const omni_topo_slam::FrameDetails& details, const omni_topo_slam::FrameResult& result);

}  // namespace omni_topo_slam_ros
