#include "omni_topo_slam/ros/conversions.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <tf2/LinearMath/Quaternion.h>
#include <tf2/utils.h>

#include "omni_topo_slam/core/log.h"

namespace omni_topo_slam_ros
{
using omni_topo_slam::concat;

namespace
{
/**
 * @brief The stamp of a frame by binary search over the map's frame records, which are in index
 * order: the map message is rebuilt up to twice a second from a map of every frame, and a lookup
 * table of its own (a std::map of 64-byte nodes) was as large again as the records each time.
 * Records out of order (a map from elsewhere) are sorted into a copy first.
 */
class FrameStamps
{
public:
  explicit FrameStamps(const std::vector<omni_topo_slam::FrameRecord>& frames) : frames_(&frames)
  {
    if (!std::is_sorted(frames.begin(), frames.end(), byIndex))
    {
      sorted_ = frames;
      std::stable_sort(sorted_.begin(), sorted_.end(), byIndex);  // the first record of an index wins
      frames_ = &sorted_;
    }
  }

  /// The stamp of `frame`, or 0 if the map has no record of it.
  ros::Time operator()(omni_topo_slam::FrameIndex frame) const
  {
    const auto it = std::lower_bound(
        frames_->begin(), frames_->end(), frame,
        [](const omni_topo_slam::FrameRecord& r, omni_topo_slam::FrameIndex f) { return r.frame < f; });
    return it != frames_->end() && it->frame == frame ? timeToMsg(it->stamp) : ros::Time();
  }

private:
  static bool byIndex(const omni_topo_slam::FrameRecord& a, const omni_topo_slam::FrameRecord& b)
  {
    return a.frame < b.frame;
  }

  const std::vector<omni_topo_slam::FrameRecord>* frames_;
  std::vector<omni_topo_slam::FrameRecord> sorted_;
};
}  // namespace

// ---------------------------------------------------------------------------------------------
// Time and poses
// ---------------------------------------------------------------------------------------------

ros::Time timeToMsg(double stamp_sec)
{
  // ros::Time holds unsigned 32-bit seconds and throws outside; a map file may hold anything.
  constexpr double kMaxSec = static_cast<double>(std::numeric_limits<std::uint32_t>::max());
  if (!std::isfinite(stamp_sec) || stamp_sec <= 0.0)
    return ros::Time();
  return ros::Time(std::min(stamp_sec, kMaxSec));
}

double timeFromMsg(const ros::Time& stamp)
{
  return stamp.toSec();
}

geometry_msgs::Pose poseToMsg(const omni_topo_slam::Pose2D& pose)
{
  geometry_msgs::Pose msg;
  msg.position.x = pose.x;
  msg.position.y = pose.y;
  msg.position.z = 0.0;
  tf2::Quaternion q;
  q.setRPY(0.0, 0.0, pose.yaw);
  msg.orientation.x = q.x();
  msg.orientation.y = q.y();
  msg.orientation.z = q.z();
  msg.orientation.w = q.w();
  return msg;
}

omni_topo_slam::Pose2D poseFromMsg(const geometry_msgs::Pose& pose)
{
  const tf2::Quaternion q(pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w);
  return omni_topo_slam::Pose2D{ pose.position.x, pose.position.y, tf2::getYaw(q) };
}

omni_topo_slam::Pose2D poseFromTransform(const geometry_msgs::Transform& transform)
{
  const tf2::Quaternion q(transform.rotation.x, transform.rotation.y, transform.rotation.z, transform.rotation.w);
  return omni_topo_slam::Pose2D{ transform.translation.x, transform.translation.y, tf2::getYaw(q) };
}

// ---------------------------------------------------------------------------------------------
// The map
// ---------------------------------------------------------------------------------------------

omni_topo_slam::TopologicalMap mapToMsg(const omni_topo_slam::MapSnapshot& map, omni_topo_slam::PlaceId current,
                                        const std_msgs::Header& header)
{
  const FrameStamps stampOf(map.frames);

  omni_topo_slam::TopologicalMap msg;
  msg.header = header;
  msg.places.reserve(map.nodes.size());
  for (const auto& node : map.nodes)
  {
    omni_topo_slam::Place place;
    place.id = node.id;
    place.representative = node.representative;
    place.representative_stamp = stampOf(node.representative);
    place.members.assign(node.members.begin(), node.members.end());
    place.member_stamps.reserve(node.members.size());
    for (const auto member : node.members)
      place.member_stamps.push_back(stampOf(member));
    place.min_similarity = node.min_similarity;
    place.has_pose = node.pose.has_value();
    if (node.pose)
      place.pose = poseToMsg(*node.pose);
    else
      place.pose.orientation.w = 1.0;
    place.label = node.label;
    place.session = node.session;
    msg.places.push_back(std::move(place));
  }
  msg.edges.reserve(map.edges.size());
  for (const auto& edge : map.edges)
  {
    omni_topo_slam::PlaceEdge e;
    e.a = edge.a;
    e.b = edge.b;
    e.traversals = edge.traversals;
    msg.edges.push_back(e);
  }
  msg.frames_processed = static_cast<std::int64_t>(map.frames.size());
  msg.current_place = current;
  return msg;
}

omni_topo_slam::MapSnapshot mapFromMsg(const omni_topo_slam::TopologicalMap& msg)
{
  omni_topo_slam::MapSnapshot map;
  map.nodes.reserve(msg.places.size());
  for (const auto& place : msg.places)
  {
    omni_topo_slam::PlaceRecord node;
    node.id = place.id;
    node.representative = place.representative;
    node.members.assign(place.members.begin(), place.members.end());
    node.min_similarity = place.min_similarity;
    node.label = place.label;
    node.session = place.session;
    if (place.has_pose)
      node.pose = poseFromMsg(place.pose);
    for (std::size_t i = 0; i < place.members.size(); ++i)
    {
      omni_topo_slam::FrameRecord frame;
      frame.frame = place.members[i];
      frame.stamp = i < place.member_stamps.size() ? timeFromMsg(place.member_stamps[i]) : 0.0;
      frame.node = place.id;
      map.frames.push_back(frame);
    }
    map.nodes.push_back(std::move(node));
  }
  std::sort(map.nodes.begin(), map.nodes.end(),
            [](const omni_topo_slam::PlaceRecord& a, const omni_topo_slam::PlaceRecord& b) { return a.id < b.id; });
  std::sort(
      map.frames.begin(), map.frames.end(),
      [](const omni_topo_slam::FrameRecord& a, const omni_topo_slam::FrameRecord& b) { return a.frame < b.frame; });
  for (const auto& edge : msg.edges)
    map.edges.push_back(omni_topo_slam::EdgeRecord{ edge.a, edge.b, edge.traversals });
  return map;
}

// ---------------------------------------------------------------------------------------------
// Per-frame results and queries
// ---------------------------------------------------------------------------------------------

omni_topo_slam::PlaceEvent eventToMsg(const omni_topo_slam::FrameResult& result, const std_msgs::Header& header,
                                      std::int64_t rejected_frames, std::int64_t dropped_frames,
                                      std::int64_t unsaved_frames)
{
  omni_topo_slam::PlaceEvent msg;
  msg.header = header;
  msg.frame = result.record.frame;
  msg.place = result.decision.place;
  msg.new_place = result.decision.new_place;
  msg.loop_closure = result.decision.loop_closure;
  msg.low_confidence = result.decision.low_confidence;
  msg.similarity = result.decision.similarity;
  msg.num_regions = result.num_regions;
  msg.num_features = result.num_features;
  msg.num_tentative = result.num_tentative;
  msg.num_inliers = result.num_inliers;
  msg.relative_heading = result.heading;
  msg.compared_frame = result.decision.new_place ? -1 : result.decision.base_frame;
  msg.num_compared = result.decision.num_compared;
  msg.stage_names.reserve(result.times.stages.size());
  msg.stage_ms.reserve(result.times.stages.size());
  for (const auto& [name, ms] : result.times.stages)
  {
    msg.stage_names.push_back(name);
    msg.stage_ms.push_back(ms);
  }
  msg.total_ms = result.times.total();
  msg.rejected_frames = rejected_frames;
  msg.dropped_frames = dropped_frames;
  msg.unsaved_frames = unsaved_frames;
  return msg;
}

omni_topo_slam::PlaceEvent localizationToMsg(const omni_topo_slam::QueryResult& result, double join_threshold,
                                             const std_msgs::Header& header, omni_topo_slam::FrameIndex frame,
                                             double total_ms, std::int64_t rejected_frames, std::int64_t dropped_frames)
{
  omni_topo_slam::PlaceEvent msg;
  msg.header = header;
  msg.frame = frame;
  msg.localization = true;
  msg.place = omni_topo_slam::kNoPlace;
  msg.num_features = result.num_features;
  msg.num_compared = static_cast<std::int32_t>(result.ranked.size());
  msg.relative_heading = std::numeric_limits<double>::quiet_NaN();
  msg.compared_frame = -1;
  if (!result.ranked.empty())
  {
    const omni_topo_slam::PlaceScore& best = result.ranked.front();
    msg.similarity = best.similarity;
    msg.num_inliers = best.inliers;
    if (best.similarity >= join_threshold)
    {
      msg.place = best.place;
      msg.relative_heading = best.heading;
      msg.compared_frame = best.frame;
    }
  }
  msg.stage_names.push_back("localization");
  msg.stage_ms.push_back(total_ms);
  msg.total_ms = total_ms;
  msg.rejected_frames = rejected_frames;
  msg.dropped_frames = dropped_frames;
  return msg;
}

void queryToMsg(const omni_topo_slam::QueryResult& result, double join_threshold,
                omni_topo_slam::QueryPlace::Response& response)
{
  response.success = result.ok;
  response.message = result.error;
  response.best_place = omni_topo_slam::kNoPlace;
  response.best_similarity = 0.0;
  response.best_relative_heading = std::numeric_limits<double>::quiet_NaN();
  response.ranked.clear();
  if (!result.ok)
    return;
  for (const auto& ranked : result.ranked)
  {
    omni_topo_slam::RankedPlace msg;
    msg.place = ranked.place;
    msg.similarity = ranked.similarity;
    msg.num_inliers = ranked.inliers;
    msg.relative_heading = ranked.heading;
    response.ranked.push_back(msg);
  }
  if (result.ranked.empty())
  {
    response.message = "no place shares features with the image";
    return;
  }
  response.best_similarity = result.ranked.front().similarity;
  if (response.best_similarity >= join_threshold)
  {
    response.best_place = result.ranked.front().place;
    response.best_relative_heading = result.ranked.front().heading;
    response.message = concat("best place ", response.best_place, " (similarity ", response.best_similarity, ")");
  }
  else
  {
    response.message = concat("no place reaches map_join_threshold ", join_threshold, " (best: place ",
                              result.ranked.front().place, ", similarity ", response.best_similarity, ")");
  }
}

void routeToMsg(const omni_topo_slam::Route& route, const omni_topo_slam::MapSnapshot& map,
                omni_topo_slam::GetRoute::Response& response)
{
  response.steps.clear();
  for (std::size_t i = 0; i < route.places.size(); ++i)
  {
    omni_topo_slam::RouteStep step;
    step.place = route.places[i];
    step.traversals = i < route.traversals.size() ? route.traversals[i] : 0;
    step.pose.orientation.w = 1.0;
    if (const omni_topo_slam::PlaceRecord* place = map.findPlace(route.places[i]))
    {
      step.label = place->label;
      step.has_pose = place->pose.has_value();
      if (place->pose)
        step.pose = poseToMsg(*place->pose);
    }
    response.steps.push_back(step);
  }
  response.length = route.length ? *route.length : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace omni_topo_slam_ros
