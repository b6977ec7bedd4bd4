#include "omni_topo_slam/ros/conversions.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

#include <cv_bridge/cv_bridge.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sensor_msgs/image_encodings.h>
#include <tf2/LinearMath/Quaternion.h>
#include <tf2/utils.h>

#include "omni_topo_slam/core/log.h"

namespace omni_topo_slam_ros
{
namespace enc = sensor_msgs::image_encodings;
using omni_topo_slam::concat;

namespace
{
/// Scale from 16-bit to 8-bit intensities (cv_bridge's and OpenCV's convention).
constexpr double k16To8 = 255.0 / 65535.0;

/** @brief What a supported input encoding is read as. */
struct EncodingInfo
{
  int channels;
  int bytes_per_channel;
  const char* target;  ///< encoding handed to cv_bridge: mono8 or bgr8
};

/// The encodings the node accepts, or nullptr.
const EncodingInfo* supportedEncoding(const std::string& encoding)
{
  static const std::map<std::string, EncodingInfo> kSupported = {
    { enc::MONO8, { 1, 1, "mono8" } },  { enc::MONO16, { 1, 2, "mono8" } }, { enc::BGR8, { 3, 1, "bgr8" } },
    { enc::RGB8, { 3, 1, "bgr8" } },    { enc::BGRA8, { 4, 1, "bgr8" } },   { enc::RGBA8, { 4, 1, "bgr8" } },
  };
  const auto it = kSupported.find(encoding);
  return it == kSupported.end() ? nullptr : &it->second;
}

ImageConversion failure(std::string error)
{
  ImageConversion out;
  out.error = std::move(error);
  return out;
}

/// Any decoded image -> 8-bit grey or BGR.
cv::Mat to8BitGreyOrBgr(const cv::Mat& decoded)
{
  cv::Mat eight = decoded;
  if (decoded.depth() == CV_16U)
    decoded.convertTo(eight, CV_MAKETYPE(CV_8U, decoded.channels()), k16To8);
  else if (decoded.depth() != CV_8U)
    decoded.convertTo(eight, CV_MAKETYPE(CV_8U, decoded.channels()));
  cv::Mat out;
  if (eight.channels() == 4)
    cv::cvtColor(eight, out, cv::COLOR_BGRA2BGR);
  else if (eight.channels() == 2)  // grey + alpha
    cv::extractChannel(eight, out, 0);
  else
    out = eight;
  return out;
}

ros::Time stampOf(const std::map<omni_topo_slam::FrameIndex, double>& stamps, omni_topo_slam::FrameIndex frame)
{
  const auto it = stamps.find(frame);
  return it == stamps.end() ? ros::Time() : timeToMsg(it->second);
}
}  // namespace

// ---------------------------------------------------------------------------------------------
// Images
// ---------------------------------------------------------------------------------------------

ImageConversion imageToCv(const sensor_msgs::Image& msg)
{
  const EncodingInfo* info = supportedEncoding(msg.encoding);
  if (!info)
    return failure(concat("unsupported encoding '", msg.encoding,
                          "' (supported: mono8, mono16, bgr8, rgb8, bgra8, rgba8)"));
  if (msg.width == 0 || msg.height == 0)
    return failure(concat("zero-sized image (", msg.width, "x", msg.height, ")"));
  const std::uint64_t row_bytes = static_cast<std::uint64_t>(msg.width) * info->channels * info->bytes_per_channel;
  if (msg.step < row_bytes)
    return failure(concat("row step ", msg.step, " is shorter than a row of ", msg.width, " ", msg.encoding,
                          " pixels (", row_bytes, " bytes)"));
  const std::uint64_t needed = static_cast<std::uint64_t>(msg.step) * msg.height;
  if (msg.data.size() < needed)
    return failure(concat("truncated image: ", msg.data.size(), " bytes of data, step*height = ", needed));
  try
  {
    // toCvCopy converts colour order and scales mono16 (255/65535); the result owns its pixels.
    ImageConversion out;
    out.image = cv_bridge::toCvCopy(msg, info->target)->image;
    return out;
  }
  catch (const std::exception& e)  // cv_bridge::Exception, cv::Exception
  {
    return failure(concat("cannot convert ", msg.encoding, " image: ", e.what()));
  }
}

sensor_msgs::ImagePtr imageFromCv(const cv::Mat& image, const std_msgs::Header& header)
{
  if (image.type() != CV_8UC3 && image.type() != CV_8UC1)
    throw std::invalid_argument(concat("imageFromCv: expected an 8-bit BGR or grey image, got type ", image.type()));
  return cv_bridge::CvImage(header, image.channels() == 3 ? enc::BGR8 : enc::MONO8, image).toImageMsg();
}

ImageConversion compressedToCv(const sensor_msgs::CompressedImage& msg)
{
  if (msg.data.empty())
    return failure(concat("empty compressed image (format '", msg.format, "')"));
  cv::Mat decoded;
  try
  {
    decoded = cv::imdecode(msg.data, cv::IMREAD_UNCHANGED);
  }
  catch (const cv::Exception& e)
  {
    return failure(concat("cannot decode compressed image (format '", msg.format, "', ", msg.data.size(),
                          " bytes): ", e.what()));
  }
  if (decoded.empty())
    return failure(concat("undecodable compressed image (format '", msg.format, "', ", msg.data.size(), " bytes)"));
  if (decoded.channels() > 4)
    return failure(concat("compressed image with ", decoded.channels(), " channels is not supported"));
  ImageConversion out;
  out.image = to8BitGreyOrBgr(decoded);
  return out;
}

sensor_msgs::CompressedImage compressedFromCv(const cv::Mat& image, const std_msgs::Header& header,
                                              const std::string& format)
{
  if (format != "png" && format != "jpeg")
    throw std::invalid_argument(concat("compressedFromCv: format '", format, "' is not one of: png, jpeg"));
  sensor_msgs::CompressedImage msg;
  msg.header = header;
  msg.format = format;
  if (!cv::imencode(format == "png" ? ".png" : ".jpg", image, msg.data))
    throw std::invalid_argument(concat("compressedFromCv: cannot encode a ", image.cols, "x", image.rows,
                                       " image of type ", image.type(), " as ", format));
  return msg;
}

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

omni_topo_slam::TopologicalMapMsg mapToMsg(const omni_topo_slam::MapSnapshot& map, omni_topo_slam::PlaceId current,
                                           const std_msgs::Header& header)
{
  std::map<omni_topo_slam::FrameIndex, double> stamps;
  for (const auto& frame : map.frames)
    stamps.emplace_hint(stamps.end(), frame.frame, frame.stamp);

  omni_topo_slam::TopologicalMapMsg msg;
  msg.header = header;
  msg.places.reserve(map.nodes.size());
  for (const auto& node : map.nodes)
  {
    omni_topo_slam::PlaceMsg place;
    place.id = node.id;
    place.representative = node.representative;
    place.representative_stamp = stampOf(stamps, node.representative);
    place.members.assign(node.members.begin(), node.members.end());
    place.member_stamps.reserve(node.members.size());
    for (const auto member : node.members)
      place.member_stamps.push_back(stampOf(stamps, member));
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

omni_topo_slam::MapSnapshot mapFromMsg(const omni_topo_slam::TopologicalMapMsg& msg)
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
  std::sort(map.frames.begin(), map.frames.end(),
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

void queryToMsg(const omni_topo_slam::QueryResult& result, double join_threshold,
                omni_topo_slam::QueryPlace::Response& response)
{
  response.success = result.ok;
  response.message = result.error;
  response.best_place = omni_topo_slam::kNoPlace;
  response.best_similarity = 0.0;
  response.ranked.clear();
  if (!result.ok)
    return;
  for (const auto& ranked : result.ranked)
  {
    omni_topo_slam::RankedPlaceMsg msg;
    msg.place = ranked.place;
    msg.similarity = ranked.similarity;
    msg.num_inliers = ranked.inliers;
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
    response.message = concat("best place ", response.best_place, " (similarity ", response.best_similarity, ")");
  }
  else
  {
    response.message = concat("no place reaches join_threshold ", join_threshold, " (best: place ",
                              result.ranked.front().place, ", similarity ", response.best_similarity, ")");
  }
}

}  // namespace omni_topo_slam_ros
