// Malformed input into topo_slam_node (run by bad_input.test): every bad frame is rejected and
// counted, the node keeps running and its map holds exactly the good frames. Two nodes run: one
// on raw images (/bad_raw), one with ~image_transport compressed (/bad_compressed).
#include <cstring>

#include <gtest/gtest.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <opencv2/imgcodecs.hpp>

#include "omni_topo_slam/ros/conversions.h"
#include "omni_topo_slam/ros/messages.h"
#include "test_support.h"

using namespace omni_topo_slam_test;
using omni_topo_slam::FrameIndex;

namespace
{
constexpr int kWidth = 512;
constexpr int kHeight = 155;

std_msgs::Header headerAt(double stamp)
{
  std_msgs::Header h;
  h.stamp = ros::Time(stamp);
  h.frame_id = "camera";
  return h;
}

sensor_msgs::Image good(unsigned seed, double stamp)
{
  return *omni_topo_slam_ros::imageFromCv(texturedImage(kWidth, kHeight, seed), headerAt(stamp));
}

/// The same scene in another encoding.
sensor_msgs::Image encoded(const sensor_msgs::Image& bgr, const std::string& encoding)
{
  cv::Mat image = omni_topo_slam_ros::imageToCv(bgr).image;
  cv::Mat converted;
  sensor_msgs::Image msg;
  msg.header = bgr.header;
  msg.encoding = encoding;
  if (encoding == "rgb8")
    cv::cvtColor(image, converted, cv::COLOR_BGR2RGB);
  else if (encoding == "bgra8")
    cv::cvtColor(image, converted, cv::COLOR_BGR2BGRA);
  else if (encoding == "rgba8")
    cv::cvtColor(image, converted, cv::COLOR_BGR2RGBA);
  else if (encoding == "mono8")
    cv::cvtColor(image, converted, cv::COLOR_BGR2GRAY);
  else if (encoding == "mono16")
  {
    cv::Mat grey;
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
    grey.convertTo(converted, CV_16U, 257.0);
    msg.is_bigendian = false;
  }
  msg.width = converted.cols;
  msg.height = converted.rows;
  msg.step = static_cast<std::uint32_t>(converted.cols * converted.elemSize());
  msg.data.assign(converted.datastart, converted.dataend);
  return msg;
}

class BadInput : public ::testing::Test
{
protected:
  void SetUp() override
  {
    ASSERT_TRUE(ros::service::waitForService("/bad_raw/get_map", ros::Duration(60)));
    ASSERT_TRUE(ros::service::waitForService("/bad_compressed/get_map", ros::Duration(60)));
  }
};

/// Number of rejected frames reported by an event.
std::int64_t rejectedAt(const EventLog& events, FrameIndex frame)
{
  const auto* e = events.find(frame);
  return e ? e->rejected_frames : -1;
}
}  // namespace

TEST_F(BadInput, RawImagesAreRejectedAndCountedWithTheMapIntact)
{
  ros::NodeHandle nh;
  ros::Publisher pub = nh.advertise<sensor_msgs::Image>("/bad/image", 20);
  EventLog events(nh, "/bad_raw/place");
  ASSERT_TRUE(
      spinUntil([&] { return pub.getNumSubscribers() > 0 && events.publishers() > 0; }, std::chrono::seconds(20)));
  double stamp = 1000.0;
  FrameIndex frame = 0;
  std::vector<FrameIndex> accepted;
  const auto send = [&](const sensor_msgs::Image& msg) {
    pub.publish(msg);
    return frame++;
  };
  const auto sendGood = [&](const sensor_msgs::Image& msg) {
    const FrameIndex f = send(msg);
    EXPECT_TRUE(events.waitFor(f)) << "no event for good frame " << f;
    accepted.push_back(f);
    return f;
  };

  const sensor_msgs::Image first = good(1, stamp);
  sendGood(first);

  sensor_msgs::Image float_image = first;
  float_image.encoding = "32FC1";
  float_image.step = kWidth * 4;
  float_image.data.resize(static_cast<std::size_t>(float_image.step) * kHeight);
  send(float_image);
  sensor_msgs::Image bayer = first;
  bayer.encoding = "bayer_rggb8";
  bayer.step = kWidth;
  bayer.data.resize(static_cast<std::size_t>(kWidth) * kHeight);
  send(bayer);
  sensor_msgs::Image truncated = good(2, stamp += 0.2);
  truncated.data.resize(truncated.data.size() / 2);
  send(truncated);
  sensor_msgs::Image empty = first;
  empty.width = empty.height = 0;
  empty.step = 0;
  empty.data.clear();
  send(empty);
  send(*omni_topo_slam_ros::imageFromCv(texturedImage(kWidth / 2, kHeight, 3), headerAt(stamp += 0.2)));  // size change
  sensor_msgs::Image short_step = good(4, stamp += 0.2);
  short_step.step = kWidth * 3 - 3;
  send(short_step);
  constexpr int kBad = 6;

  // Every supported encoding of the same size is processed; the count of rejects shows up.
  const sensor_msgs::Image scene = good(5, stamp += 0.2);
  const FrameIndex mono = sendGood(encoded(scene, "mono8"));
  EXPECT_EQ(mono, kBad + 1);  // rejected frames keep their indices
  EXPECT_EQ(rejectedAt(events, mono), kBad);
  for (const char* encoding : { "rgb8", "bgra8", "rgba8", "mono16" })
  {
    sensor_msgs::Image msg = encoded(good(6 + frame, stamp += 0.2), encoding);
    const FrameIndex f = sendGood(msg);
    EXPECT_EQ(rejectedAt(events, f), kBad) << encoding;
  }

  // Stamps going backwards (a looped bag): warned about, still processed.
  const FrameIndex back = sendGood(good(20, 10.0));
  EXPECT_NE(events.find(back), nullptr);

  // A dark frame without features stays in the current place, with low confidence.
  sensor_msgs::Image dark =
      *omni_topo_slam_ros::imageFromCv(cv::Mat(kHeight, kWidth, CV_8UC3, cv::Scalar::all(3)), headerAt(11.0));
  const FrameIndex dark_frame = sendGood(dark);
  const auto* dark_event = events.find(dark_frame);
  ASSERT_NE(dark_event, nullptr);
  EXPECT_TRUE(dark_event->low_confidence);
  EXPECT_EQ(dark_event->num_features, 0);
  EXPECT_EQ(dark_event->place, events.find(back)->place);

  omni_topo_slam::GetMap map;
  ASSERT_TRUE(call("/bad_raw/get_map", map));
  EXPECT_EQ(framesOf(map.response.map), accepted);
  omni_topo_slam::GetCurrentPlace current;
  ASSERT_TRUE(call("/bad_raw/get_current_place", current));
  EXPECT_TRUE(current.response.success) << current.response.message;

  // Query images are checked the same way.
  omni_topo_slam::QueryPlace query;
  query.request.image = truncated;
  ASSERT_TRUE(call("/bad_raw/query_place", query));
  EXPECT_FALSE(query.response.success);
  EXPECT_NE(query.response.message.find("truncated"), std::string::npos) << query.response.message;
  query.request.image = *omni_topo_slam_ros::imageFromCv(texturedImage(kWidth / 2, kHeight, 3), headerAt(12.0));
  ASSERT_TRUE(call("/bad_raw/query_place", query));
  EXPECT_FALSE(query.response.success);
  EXPECT_NE(query.response.message.find("size"), std::string::npos) << query.response.message;
}

TEST_F(BadInput, UndecodableCompressedImagesAreRejected)
{
  ros::NodeHandle nh;
  ros::Publisher pub = nh.advertise<sensor_msgs::CompressedImage>("/bad/cimage/compressed", 20);
  EventLog events(nh, "/bad_compressed/place");
  ASSERT_TRUE(
      spinUntil([&] { return pub.getNumSubscribers() > 0 && events.publishers() > 0; }, std::chrono::seconds(20)));
  pub.publish(omni_topo_slam_ros::compressedFromCv(texturedImage(kWidth, kHeight, 7), headerAt(1.0), "png"));
  ASSERT_TRUE(events.waitFor(0));
  sensor_msgs::CompressedImage garbage;
  garbage.header = headerAt(1.2);
  garbage.format = "jpeg";
  garbage.data.assign(5000, 0x5a);
  pub.publish(garbage);
  pub.publish(omni_topo_slam_ros::compressedFromCv(texturedImage(kWidth, kHeight, 8), headerAt(1.4), "jpeg"));
  ASSERT_TRUE(events.waitFor(2));
  EXPECT_EQ(rejectedAt(events, 2), 1);
  EXPECT_EQ(events.find(1), nullptr);
  omni_topo_slam::GetMap map;
  ASSERT_TRUE(call("/bad_compressed/get_map", map));
  EXPECT_EQ(framesOf(map.response.map), (std::vector<FrameIndex>{ 0, 2 }));
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "bad_input_test");
  ros::NodeHandle keep_alive;
  return RUN_ALL_TESTS();
}
