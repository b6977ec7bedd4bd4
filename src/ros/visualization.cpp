#include "omni_topo_slam/ros/visualization.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "omni_topo_slam/core/debug_image.h"
#include "omni_topo_slam/core/log.h"

namespace omni_topo_slam_ros
{
using omni_topo_slam::concat;

namespace
{
/// Spiral layout: distance between neighbouring places (m) and the golden angle (rad).
constexpr double kSpiralSpacing = 2.0;
constexpr double kGoldenAngle = 2.399963229728653;
/// Marker sizes (m), for places a few metres apart (a place spans about R = 5 m) seen from above
/// at whole-map zoom: the label sits beside its sphere (+y), not on it.
constexpr double kPlaceDiameter = 1.2;
constexpr double kCurrentPlaceDiameter = 2.2;
constexpr double kEdgeWidth = 0.15;  // of an edge driven once (m)
constexpr int kEdgeWidthClasses = 5;
constexpr double kTextHeight = 1.6;
constexpr double kTextOffset = 1.6;
/// The debug image's caption (the picture itself: omni_topo_slam::drawFrameDetails).
const cv::Scalar kCaptionColour(255, 255, 255);
constexpr double kCaptionScale = 0.45;
constexpr int kCaptionMargin = 3;

std_msgs::ColorRGBA colour(float r, float g, float b, float a = 1.f)
{
  std_msgs::ColorRGBA c;
  c.r = r;
  c.g = g;
  c.b = b;
  c.a = a;
  return c;
}

visualization_msgs::Marker baseMarker(const std_msgs::Header& header, const char* ns, int id, int type)
{
  visualization_msgs::Marker m;
  m.header = header;
  m.ns = ns;
  m.id = id;
  m.type = type;
  m.action = visualization_msgs::Marker::ADD;
  m.pose.orientation.w = 1.0;
  return m;
}
}  // namespace

geometry_msgs::Point placePosition(const omni_topo_slam::PlaceRecord& place)
{
  geometry_msgs::Point p;
  if (place.pose)
  {
    p.x = place.pose->x;
    p.y = place.pose->y;
    return p;
  }
  const double k = std::max(0, place.id);
  const double radius = kSpiralSpacing * std::sqrt(k + 0.5);
  p.x = radius * std::cos(k * kGoldenAngle);
  p.y = radius * std::sin(k * kGoldenAngle);
  return p;
}

geometry_msgs::TransformStamped placeTransform(const omni_topo_slam::MapSnapshot& map, omni_topo_slam::PlaceId current,
                                               const std::string& parent, const std::string& child,
                                               const ros::Time& stamp)
{
  geometry_msgs::TransformStamped t;
  t.header.stamp = stamp;
  t.header.frame_id = parent.empty() ? kDefaultMarkerFrame : parent;
  t.child_frame_id = child;
  t.transform.rotation.w = 1.0;
  const omni_topo_slam::PlaceRecord* place = map.findPlace(current);
  if (!place)
    return t;
  const geometry_msgs::Point p = placePosition(*place);
  t.transform.translation.x = p.x;
  t.transform.translation.y = p.y;
  if (place->pose)
  {
    t.transform.rotation.z = std::sin(0.5 * place->pose->yaw);
    t.transform.rotation.w = std::cos(0.5 * place->pose->yaw);
  }
  return t;
}

int edgeWidthClass(int traversals)
{
  int width_class = 0;
  while (width_class < kEdgeWidthClasses - 1 && traversals >= (2 << width_class))
    ++width_class;
  return width_class;
}

visualization_msgs::MarkerArray mapToMarkers(const omni_topo_slam::MapSnapshot& map, omni_topo_slam::PlaceId current,
                                             const std_msgs::Header& header_in)
{
  std_msgs::Header header = header_in;
  if (header.frame_id.empty())
    header.frame_id = kDefaultMarkerFrame;

  visualization_msgs::MarkerArray out;
  visualization_msgs::Marker clear;
  clear.header = header;
  clear.action = visualization_msgs::Marker::DELETEALL;
  out.markers.push_back(clear);

  for (const auto& node : map.nodes)
  {
    const bool is_current = node.id == current;
    auto sphere = baseMarker(header, "places", node.id, visualization_msgs::Marker::SPHERE);
    sphere.pose.position = placePosition(node);
    const double d = is_current ? kCurrentPlaceDiameter : kPlaceDiameter;
    sphere.scale.x = sphere.scale.y = sphere.scale.z = d;
    sphere.color = is_current ? colour(1.f, 0.45f, 0.f) : colour(0.2f, 0.5f, 1.f);
    out.markers.push_back(sphere);

    auto text = baseMarker(header, "labels", node.id, visualization_msgs::Marker::TEXT_VIEW_FACING);
    text.pose.position = sphere.pose.position;
    text.pose.position.y += kTextOffset;
    text.pose.position.z += kTextOffset;
    text.scale.z = kTextHeight;
    text.color = colour(1.f, 1.f, 1.f);
    text.text = node.label.empty() ? concat(node.id) : concat(node.id, ": ", node.label);
    out.markers.push_back(text);
  }

  // Edges: one line list per width class; the width grows with log2 of the traversal count
  // (1, 2-3, 4-7, 8-15, 16+ traversals), so the paths driven most stand out.
  std::map<int, visualization_msgs::Marker> classes;
  for (const auto& edge : map.edges)
  {
    const auto* a = map.findPlace(edge.a);
    const auto* b = map.findPlace(edge.b);
    if (!a || !b)
      continue;
    const int width_class = edgeWidthClass(edge.traversals);
    auto it = classes.find(width_class);
    if (it == classes.end())
    {
      auto lines = baseMarker(header, "edges", width_class, visualization_msgs::Marker::LINE_LIST);
      lines.scale.x = kEdgeWidth * (1.0 + width_class);
      lines.color = colour(0.8f, 0.8f, 0.8f, 0.8f);
      it = classes.emplace(width_class, lines).first;
    }
    it->second.points.push_back(placePosition(*a));
    it->second.points.push_back(placePosition(*b));
  }
  for (auto& entry : classes)
    out.markers.push_back(std::move(entry.second));
  return out;
}

std::vector<unsigned char> thumbnailJpeg(const cv::Mat& image, int width)
{
  std::vector<unsigned char> jpeg;
  if (image.empty() || width <= 0)
    return jpeg;
  cv::Mat small = image;
  if (image.cols > width)
  {
    const int height = std::max(1, cvRound(static_cast<double>(image.rows) * width / image.cols));
    cv::resize(image, small, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  }
  cv::imencode(".jpg", small, jpeg, { cv::IMWRITE_JPEG_QUALITY, kThumbnailQuality });
  return jpeg;
}

cv::Mat drawDebugImage(const omni_topo_slam::FrameDetails& details, const omni_topo_slam::FrameResult& result)
{
  cv::Mat canvas = omni_topo_slam::drawFrameDetails(details);
  if (canvas.empty())
    return canvas;

  // Two short lines fit even a narrow panorama.
  const std::vector<std::string> caption = {
    concat("frame ", result.record.frame, "  place ", result.decision.place, result.decision.new_place ? " (new)" : "",
           result.decision.loop_closure ? " (loop)" : "", "  C=", cv::format("%.3f", result.decision.similarity)),
    concat("features ", result.num_features, "  matches ", result.num_tentative, "  GTM inliers ", result.num_inliers,
           details.base_frame >= 0 ? concat(" vs frame ", details.base_frame) : std::string()),
  };
  int y = 0;
  for (const auto& line : caption)
  {
    int baseline = 0;
    const cv::Size text = cv::getTextSize(line, cv::FONT_HERSHEY_SIMPLEX, kCaptionScale, 1, &baseline);
    const int height = text.height + baseline + 2 * kCaptionMargin;
    cv::rectangle(canvas, cv::Rect(0, y, std::min(canvas.cols, text.width + 2 * kCaptionMargin), height),
                  cv::Scalar::all(0), cv::FILLED);
    cv::putText(canvas, line, cv::Point(kCaptionMargin, y + kCaptionMargin + text.height), cv::FONT_HERSHEY_SIMPLEX,
                kCaptionScale, kCaptionColour, 1, cv::LINE_AA);
    y += height;
  }
  return canvas;
}

}  // namespace omni_topo_slam_ros
