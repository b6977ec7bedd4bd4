// rviz/topo_slam.rviz and the node it shows (run by rviz.test, a node with no tf configured).
// rviz reports an error when its fixed frame is not in tf, and any display or view bound to a
// frame nobody publishes shows one too; offsets or a view centre in the file frame one map only.
#include <cmath>
#include <functional>
#include <set>

#include <gtest/gtest.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>
#include <yaml-cpp/yaml.h>

#include "omni_topo_slam/ros/conversions.h"
#include "omni_topo_slam/ros/messages.h"
#include "omni_topo_slam/ros/node_params.h"
#include "omni_topo_slam/ros/visualization.h"
#include "test_support.h"

using namespace omni_topo_slam_test;

namespace
{
constexpr const char* kNode = "/topo_slam";
constexpr const char* kImageTopic = "/rviz_test/image";

YAML::Node rvizConfig()
{
  ros::NodeHandle pnh("~");
  std::string path;
  pnh.param<std::string>("rviz_config", path, "");
  return YAML::LoadFile(path);
}

/// Calls `visit(key, value)` for every scalar entry of the tree.
void forEachScalar(const YAML::Node& node, const std::function<void(const std::string&, const YAML::Node&)>& visit,
                   const std::string& key = "")
{
  if (node.IsMap())
    for (const auto& entry : node)
      forEachScalar(entry.second, visit, entry.first.as<std::string>());
  else if (node.IsSequence())
    for (const auto& item : node)
      forEachScalar(item, visit, key);
  else if (node.IsScalar())
    visit(key, node);
}
}  // namespace

TEST(RvizConfig, EveryFrameItNamesIsOneTheNodePublishesWithoutTf)
{
  const YAML::Node config = rvizConfig();
  const std::string place_frame = omni_topo_slam_ros::NodeParams{}.place_frame;
  EXPECT_EQ(config["Visualization Manager"]["Global Options"]["Fixed Frame"].as<std::string>(),
            omni_topo_slam_ros::kDefaultMarkerFrame);
  int frames = 0;
  forEachScalar(config, [&](const std::string& key, const YAML::Node& value) {
    if (key != "Reference Frame" && key != "Target Frame")
      return;
    ++frames;
    const std::string frame = value.as<std::string>();
    EXPECT_TRUE(frame == "<Fixed Frame>" || frame == place_frame) << key << ": " << frame;
  });
  EXPECT_GT(frames, 0);
}

TEST(RvizConfig, TheViewFollowsThePlaceFrameAndNothingIsPlacedForOneMap)
{
  const YAML::Node config = rvizConfig();
  const YAML::Node view = config["Visualization Manager"]["Views"]["Current"];
  EXPECT_EQ(view["Target Frame"].as<std::string>(), omni_topo_slam_ros::NodeParams{}.place_frame);
  EXPECT_EQ(view["X"].as<double>(), 0.0);
  EXPECT_EQ(view["Y"].as<double>(), 0.0);
  for (const auto& display : config["Visualization Manager"]["Displays"])
    if (display["Offset"])
    {
      EXPECT_EQ(display["Offset"]["X"].as<double>(), 0.0) << display["Name"].as<std::string>();
      EXPECT_EQ(display["Offset"]["Y"].as<double>(), 0.0) << display["Name"].as<std::string>();
    }
}

TEST(RvizConfig, EveryTopicIsOneTheNodeAdvertises)
{
  ASSERT_TRUE(ros::service::waitForService(std::string(kNode) + "/get_map", ros::Duration(60)));
  ros::master::V_TopicInfo topics;
  ASSERT_TRUE(ros::master::getTopics(topics));
  std::set<std::string> advertised;
  for (const auto& t : topics)
    advertised.insert(t.name);
  int checked = 0;
  forEachScalar(rvizConfig(), [&](const std::string& key, const YAML::Node& value) {
    if (key != "Marker Topic" && key != "Image Topic" && key != "Topic")
      return;
    ++checked;
    EXPECT_EQ(advertised.count(value.as<std::string>()), 1u) << key << ": " << value.as<std::string>();
  });
  EXPECT_EQ(checked, 2);
}

TEST(PlaceFrame, WithoutTfTheFixedFrameExistsAndThePlaceFrameSitsAtTheCurrentPlace)
{
  ros::NodeHandle nh;
  ASSERT_TRUE(ros::service::waitForService(std::string(kNode) + "/get_map", ros::Duration(60)));
  tf2_ros::Buffer buffer;
  tf2_ros::TransformListener listener(buffer, nh);
  const std::string place_frame = omni_topo_slam_ros::NodeParams{}.place_frame;
  const std::string fixed = omni_topo_slam_ros::kDefaultMarkerFrame;
  // Before any frame: the fixed frame exists (rviz's "Fixed Frame [map] does not exist").
  ASSERT_TRUE(spinUntil([&] { return buffer._frameExists(fixed); }, std::chrono::seconds(20)))
      << "no tf frame " << fixed;
  EXPECT_TRUE(buffer.canTransform(fixed, place_frame, ros::Time(0)));

  ros::Publisher pub = nh.advertise<sensor_msgs::Image>(kImageTopic, 10);
  EventLog events(nh, std::string(kNode) + "/place");
  visualization_msgs::MarkerArray markers;
  ros::Subscriber markers_sub = nh.subscribe<visualization_msgs::MarkerArray>(
      std::string(kNode) + "/markers", 10, [&](const visualization_msgs::MarkerArray::ConstPtr& m) { markers = *m; });
  ASSERT_TRUE(
      spinUntil([&] { return pub.getNumSubscribers() > 0 && events.publishers() > 0; }, std::chrono::seconds(20)));
  // Four unrelated scenes: four places, the last one current (far from the spiral's origin).
  std_msgs::Header header;
  header.stamp = ros::Time(50.0);
  for (int i = 0; i < 4; ++i)
  {
    header.stamp += ros::Duration(1.0);
    pub.publish(omni_topo_slam_ros::imageFromCv(texturedImage(512, 155, 100 + i), header));
    ASSERT_TRUE(events.waitFor(i, 60.0));
  }
  omni_topo_slam::GetMap get_map;
  ASSERT_TRUE(call(std::string(kNode) + "/get_map", get_map));
  const int current = get_map.response.map.current_place;
  ASSERT_GE(current, 1);
  // Where the markers draw the current place.
  geometry_msgs::Point drawn;
  ASSERT_TRUE(spinUntil(
      [&] {
        for (const auto& m : markers.markers)
          if (m.ns == "places" && m.id == current)
          {
            drawn = m.pose.position;
            return true;
          }
        return false;
      },
      std::chrono::seconds(10)));
  ASSERT_GT(std::hypot(drawn.x, drawn.y), 0.5);
  geometry_msgs::TransformStamped t;
  ASSERT_TRUE(spinUntil(
      [&] {
        if (!buffer.canTransform(fixed, place_frame, ros::Time(0)))
          return false;
        t = buffer.lookupTransform(fixed, place_frame, ros::Time(0));
        return std::abs(t.transform.translation.x - drawn.x) < 1e-6 &&
               std::abs(t.transform.translation.y - drawn.y) < 1e-6;
      },
      std::chrono::seconds(10)))
      << "place frame at " << t.transform.translation.x << ", " << t.transform.translation.y << "; current place "
      << current << " drawn at " << drawn.x << ", " << drawn.y;
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "rviz_test");
  ros::NodeHandle keep_alive;
  return RUN_ALL_TESTS();
}
