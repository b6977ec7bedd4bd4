// Input as ROS users give it (run by input.test): `image_transport:=compressed` on the launch
// file reads <image>/compressed; a topic of the wrong type is named in an error that says what to
// set (a raw node on a CompressedImage topic, a compressed node on an Image topic); the old
// ~transport key still works, with a deprecation warning; ~max_rate_hz skips frames by stamp.
#include <csignal>
#include <set>

#include <gtest/gtest.h>
#include <sensor_msgs/CompressedImage.h>
#include <opencv2/imgcodecs.hpp>

#include "omni_topo_slam/ros/messages.h"
#include "test_support.h"

using namespace omni_topo_slam_test;

namespace
{
sensor_msgs::CompressedImage jpeg(unsigned seed, double stamp)
{
  sensor_msgs::CompressedImage msg;
  msg.header.stamp = ros::Time(stamp);
  msg.header.frame_id = "camera";
  msg.format = "jpeg";
  cv::imencode(".jpg", texturedImage(512, 155, seed), msg.data);
  return msg;
}

void stop(NodeProcess& node, const std::string& log)
{
  node.process().signal(SIGINT);
  EXPECT_EQ(node.process().wait(std::chrono::seconds(30)), 0) << readText(log);
}
}  // namespace

TEST(Input, TheImageTransportLaunchArgumentReadsTheCompressedSubTopic)
{
  ros::NodeHandle nh;
  ASSERT_TRUE(ros::service::waitForService("/input_compressed/get_map", ros::Duration(60)));
  ros::Publisher pub = nh.advertise<sensor_msgs::CompressedImage>("/input_test/cam/compressed", 10);
  EventLog events(nh, "/input_compressed/place");
  ASSERT_TRUE(
      spinUntil([&] { return pub.getNumSubscribers() > 0 && events.publishers() > 0; }, std::chrono::seconds(20)));
  for (int i = 0; i < 2; ++i)
  {
    pub.publish(jpeg(30 + i, 10.0 + i));
    ASSERT_TRUE(events.waitFor(i, 60.0)) << "no event for compressed frame " << i;
  }
  EXPECT_GT(events.find(1)->num_features, 0);
}

TEST(Input, ACompressedTopicGivenToARawNodeIsNamedWithWhatToSet)
{
  TempDir dir("input_wrong");
  ros::NodeHandle nh;
  DiagnosticsLog diagnostics(nh);
  const std::string topic = "/input_test/wrong";
  ros::Publisher pub = nh.advertise<sensor_msgs::CompressedImage>(topic, 10);
  {
    NodeProcess node("input_raw", topic, { "database:=" }, dir.file("raw.log"));
    ASSERT_TRUE(node.waitUntilUp()) << readText(dir.file("raw.log"));
    for (int i = 0; i < 5; ++i)
    {
      pub.publish(jpeg(40 + i, 20.0 + i));
      spinUntil([] { return false; }, std::chrono::milliseconds(200));
    }
    EXPECT_TRUE(diagnostics.waitFor("input_raw", diagnostic_msgs::DiagnosticStatus::ERROR,
                                    { topic + " carries sensor_msgs/CompressedImage", "image_transport:=compressed" },
                                    20.0))
        << diagnostics.all();
    stop(node, dir.file("raw.log"));
  }
  const std::string log = readText(dir.file("raw.log"));
  EXPECT_NE(log.find("ERROR"), std::string::npos) << log;
  EXPECT_NE(log.find(topic + " carries sensor_msgs/CompressedImage, but the node reads sensor_msgs/Image"),
            std::string::npos)
      << log;
}

TEST(Input, ARawTopicGivenToACompressedNodeIsNamedWithWhatToSet)
{
  TempDir dir("input_raw_topic");
  ros::NodeHandle nh;
  DiagnosticsLog diagnostics(nh);
  const std::string topic = "/input_test/raw_only";
  ros::Publisher pub = nh.advertise<sensor_msgs::Image>(topic, 10);
  NodeProcess node("input_wants_compressed", topic, { "database:=", "image_transport:=compressed" },
                   dir.file("compressed.log"));
  ASSERT_TRUE(node.waitUntilUp()) << readText(dir.file("compressed.log"));
  EXPECT_TRUE(diagnostics.waitFor("input_wants_compressed", diagnostic_msgs::DiagnosticStatus::ERROR,
                                  { topic + " carries sensor_msgs/Image", "image_transport:=raw" }, 20.0))
      << diagnostics.all();
  stop(node, dir.file("compressed.log"));
}

TEST(Input, TheOldTransportKeyStillReadsCompressedImagesAndSaysItIsDeprecated)
{
  TempDir dir("input_old_key");
  const std::string topic = "/input_test/old";
  ros::NodeHandle nh;
  ros::Publisher pub = nh.advertise<sensor_msgs::CompressedImage>(topic + "/compressed", 10);
  {
    NodeProcess node("input_old_key", topic, { "database:=", "transport:=compressed" }, dir.file("old.log"));
    ASSERT_TRUE(node.waitUntilUp()) << readText(dir.file("old.log"));
    EventLog events(nh, node.service("place"));
    ASSERT_TRUE(
        spinUntil([&] { return pub.getNumSubscribers() > 0 && events.publishers() > 0; }, std::chrono::seconds(20)));
    pub.publish(jpeg(50, 30.0));
    EXPECT_TRUE(events.waitFor(0, 60.0));
    stop(node, dir.file("old.log"));
  }
  const std::string log = readText(dir.file("old.log"));
  EXPECT_NE(log.find("parameter 'transport' is deprecated and read as 'image_transport'"), std::string::npos) << log;
}

TEST(Input, MaxRateSkipsFramesByStamp)
{
  TempDir dir("input_rate");
  const std::string topic = "/input_test/fast";
  NodeProcess node("input_rate", topic, { "database:=", "max_rate_hz:=2", "queue_size:=100" }, dir.file("rate.log"));
  ASSERT_TRUE(node.waitUntilUp()) << readText(dir.file("rate.log"));
  ros::NodeHandle nh;
  ros::Publisher pub = nh.advertise<sensor_msgs::Image>(topic, 100);
  EventLog events(nh, node.service("place"));
  ASSERT_TRUE(
      spinUntil([&] { return pub.getNumSubscribers() > 0 && events.publishers() > 0; }, std::chrono::seconds(20)));
  // 21 frames stamped 0.1 s apart (10 Hz) into a node bounded to 2 Hz: one frame in five.
  std_msgs::Header header;
  for (int i = 0; i <= 20; ++i)
  {
    header.stamp = ros::Time(100.0 + 0.1 * i);
    pub.publish(omni_topo_slam_ros::imageFromCv(texturedImage(256, 78, 60 + i), header));
    spinUntil([] { return false; }, std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(events.waitFor(20, 60.0)) << readText(dir.file("rate.log"));
  std::set<omni_topo_slam::FrameIndex> processed;
  for (const auto& e : events.events())
    processed.insert(e.frame);
  EXPECT_EQ(processed, (std::set<omni_topo_slam::FrameIndex>{ 0, 5, 10, 15, 20 }));
  stop(node, dir.file("rate.log"));
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "input_test");
  ros::NodeHandle keep_alive;
  return RUN_ALL_TESTS();
}
