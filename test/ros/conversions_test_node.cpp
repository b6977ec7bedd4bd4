// Unit tests of the ROS layer's pure parts: message conversions, markers, the debug image, the
// frame queue and the warning throttle. No master is needed (run by conversions.test).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <thread>

#include <gtest/gtest.h>
#include <sensor_msgs/image_encodings.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "omni_topo_slam/ros/conversions.h"
#include "omni_topo_slam/ros/frame_queue.h"
#include "omni_topo_slam/ros/log_throttle.h"
#include "omni_topo_slam/ros/visualization.h"

namespace enc = sensor_msgs::image_encodings;
using namespace omni_topo_slam_ros;
using omni_topo_slam::FrameRecord;
using omni_topo_slam::MapSnapshot;
using omni_topo_slam::PlaceRecord;
using omni_topo_slam::Pose2D;

namespace
{
/// A message of `width` x `height` pixels of `bytes_per_pixel` bytes, row `step` bytes, data
/// filled with `fill` (padding included).
sensor_msgs::Image makeImage(const std::string& encoding, int width, int height, int bytes_per_pixel, int padding = 0,
                             std::uint8_t fill = 0)
{
  sensor_msgs::Image msg;
  msg.encoding = encoding;
  msg.width = width;
  msg.height = height;
  msg.step = width * bytes_per_pixel + padding;
  msg.data.assign(static_cast<std::size_t>(msg.step) * height, fill);
  return msg;
}

std::uint8_t* pixel(sensor_msgs::Image& msg, int x, int y, int bytes_per_pixel)
{
  return &msg.data[static_cast<std::size_t>(y) * msg.step + static_cast<std::size_t>(x) * bytes_per_pixel];
}

MapSnapshot twoPlaceMap()
{
  MapSnapshot map;
  PlaceRecord a;
  a.id = 0;
  a.representative = 1;
  a.members = { 0, 1, 2 };
  a.min_similarity = 0.4;
  a.label = "hall";
  a.pose = Pose2D{ 1.0, 2.0, 0.5 };
  PlaceRecord b;
  b.id = 1;
  b.representative = 3;
  b.members = { 3, 4 };
  b.min_similarity = 0.7;
  b.session = 1;
  map.nodes = { a, b };
  map.edges = { { 0, 1, 3 } };
  for (int f = 0; f < 5; ++f)
  {
    FrameRecord r;
    r.frame = f;
    r.stamp = 1290000000.0 + 0.2 * f;
    r.node = f < 3 ? 0 : 1;
    map.frames.push_back(r);
  }
  return map;
}
}  // namespace

// --------------------------------------------------------------------------------- raw images

TEST(ImageToCv, Bgr8IsCopiedPixelForPixelWithoutRowPadding)
{
  sensor_msgs::Image msg = makeImage(enc::BGR8, 5, 3, 3, /*padding=*/7, /*fill=*/99);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 5; ++x)
    {
      std::uint8_t* p = pixel(msg, x, y, 3);
      p[0] = static_cast<std::uint8_t>(10 * x);
      p[1] = static_cast<std::uint8_t>(20 * y);
      p[2] = static_cast<std::uint8_t>(x + y);
    }
  const ImageConversion out = imageToCv(msg);
  ASSERT_TRUE(out.ok()) << out.error;
  ASSERT_EQ(out.image.type(), CV_8UC3);
  ASSERT_EQ(out.image.cols, 5);
  ASSERT_EQ(out.image.rows, 3);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 5; ++x)
      EXPECT_EQ(out.image.at<cv::Vec3b>(y, x), cv::Vec3b(10 * x, 20 * y, x + y)) << x << "," << y;
  // The image owns its pixels: changing the message afterwards does not change it.
  msg.data.assign(msg.data.size(), 0);
  EXPECT_EQ(out.image.at<cv::Vec3b>(2, 4), cv::Vec3b(40, 40, 6));
}

TEST(ImageToCv, ColourOrdersAndAlphaBecomeBgr)
{
  struct Case
  {
    const char* encoding;
    int bytes;
    std::vector<std::uint8_t> pixel;  // the stored bytes of the pixel (R=10, G=20, B=30, A=40)
  };
  const std::vector<Case> cases = { { "rgb8", 3, { 10, 20, 30 } },
                                    { "bgr8", 3, { 30, 20, 10 } },
                                    { "rgba8", 4, { 10, 20, 30, 40 } },
                                    { "bgra8", 4, { 30, 20, 10, 40 } } };
  for (const auto& c : cases)
  {
    sensor_msgs::Image msg = makeImage(c.encoding, 4, 2, c.bytes);
    std::memcpy(pixel(msg, 3, 1, c.bytes), c.pixel.data(), c.pixel.size());
    const ImageConversion out = imageToCv(msg);
    ASSERT_TRUE(out.ok()) << c.encoding << ": " << out.error;
    ASSERT_EQ(out.image.type(), CV_8UC3) << c.encoding;
    EXPECT_EQ(out.image.at<cv::Vec3b>(1, 3), cv::Vec3b(30, 20, 10)) << c.encoding;
    EXPECT_EQ(out.image.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 0)) << c.encoding;
  }
}

TEST(ImageToCv, Mono8StaysGrey)
{
  sensor_msgs::Image msg = makeImage(enc::MONO8, 3, 2, 1);
  *pixel(msg, 2, 1, 1) = 77;
  const ImageConversion out = imageToCv(msg);
  ASSERT_TRUE(out.ok()) << out.error;
  ASSERT_EQ(out.image.type(), CV_8UC1);
  EXPECT_EQ(out.image.at<std::uint8_t>(1, 2), 77);
  EXPECT_EQ(out.image.at<std::uint8_t>(0, 0), 0);
}

TEST(ImageToCv, Mono16IsScaledTo8Bits)
{
  sensor_msgs::Image msg = makeImage(enc::MONO16, 3, 1, 2);
  msg.is_bigendian = false;
  const std::uint16_t values[3] = { 0, 32896, 65535 };  // 32896 * 255 / 65535 = 128 exactly
  for (int x = 0; x < 3; ++x)
    std::memcpy(pixel(msg, x, 0, 2), &values[x], 2);  // this machine is little-endian
  const ImageConversion out = imageToCv(msg);
  ASSERT_TRUE(out.ok()) << out.error;
  ASSERT_EQ(out.image.type(), CV_8UC1);
  EXPECT_EQ(out.image.at<std::uint8_t>(0, 0), 0);
  EXPECT_EQ(out.image.at<std::uint8_t>(0, 1), 128);
  EXPECT_EQ(out.image.at<std::uint8_t>(0, 2), 255);
}

TEST(ImageToCv, UnsupportedEncodingsAreNamed)
{
  for (const char* encoding : { "32FC1", "bayer_rggb8", "yuv422", "16UC3", "" })
  {
    const ImageConversion out = imageToCv(makeImage(encoding, 4, 4, 4));
    EXPECT_FALSE(out.ok()) << encoding;
    EXPECT_TRUE(out.image.empty());
    EXPECT_NE(out.error.find("unsupported encoding '" + std::string(encoding) + "'"), std::string::npos) << out.error;
  }
}

TEST(ImageToCv, MalformedSizesAreRefused)
{
  const ImageConversion zero = imageToCv(makeImage(enc::BGR8, 0, 10, 3));
  EXPECT_FALSE(zero.ok());
  EXPECT_NE(zero.error.find("zero-sized"), std::string::npos) << zero.error;

  sensor_msgs::Image truncated = makeImage(enc::BGR8, 64, 64, 3);
  truncated.data.resize(truncated.data.size() - 1);
  const ImageConversion short_data = imageToCv(truncated);
  EXPECT_FALSE(short_data.ok());
  EXPECT_NE(short_data.error.find("truncated"), std::string::npos) << short_data.error;

  sensor_msgs::Image narrow = makeImage(enc::RGB8, 64, 4, 3);
  narrow.step = 64 * 3 - 1;
  const ImageConversion short_step = imageToCv(narrow);
  EXPECT_FALSE(short_step.ok());
  EXPECT_NE(short_step.error.find("row step"), std::string::npos) << short_step.error;
}

// Found by fuzz_ros_image (its seed of a big-endian mono16 strip): cv_bridge 1.16 returned a
// big-endian mono16 image as two 8-bit channels, which the pipeline then refused as "2 channels".
TEST(ImageToCv, BigEndianMono16IsReadInItsByteOrder)
{
  const std::uint16_t values[3] = { 0x0180, 0x8001, 0xffff };
  for (const bool big_endian : { false, true })
  {
    sensor_msgs::Image msg = makeImage(enc::MONO16, 3, 1, 2);
    msg.is_bigendian = big_endian;
    for (int x = 0; x < 3; ++x)
    {
      std::uint8_t* p = pixel(msg, x, 0, 2);
      p[big_endian ? 0 : 1] = static_cast<std::uint8_t>(values[x] >> 8);
      p[big_endian ? 1 : 0] = static_cast<std::uint8_t>(values[x] & 0xff);
    }
    const ImageConversion out = imageToCv(msg);
    ASSERT_TRUE(out.ok()) << out.error;
    ASSERT_EQ(out.image.type(), CV_8UC1) << "big-endian: " << big_endian;
    EXPECT_EQ(out.image.at<std::uint8_t>(0, 0), 1) << big_endian;    // 384 * 255 / 65535 = 1.49
    EXPECT_EQ(out.image.at<std::uint8_t>(0, 1), 128) << big_endian;  // 32769 * 255 / 65535 = 127.504
    EXPECT_EQ(out.image.at<std::uint8_t>(0, 2), 255) << big_endian;
  }
}

// Found by fuzz_ros_image: an 80x64 mono8 message (step 80) with 267264 bytes of data was refused
// by cv_bridge's "height * step != size", where imageToCv's documentation refused only shorter
// data, and mono16, read without cv_bridge since the test above, took it. Now every encoding
// refuses data that is not step * height bytes long, naming both sizes.
TEST(ImageToCv, DataLongerThanStepTimesHeightIsRefused)
{
  for (const auto& [encoding, bytes] : { std::pair<const char*, int>{ "mono8", 1 }, { "mono16", 2 }, { "bgr8", 3 } })
  {
    sensor_msgs::Image msg = makeImage(encoding, 80, 64, bytes);
    msg.data.resize(267264, 7);
    const ImageConversion out = imageToCv(msg);
    EXPECT_FALSE(out.ok()) << encoding;
    EXPECT_TRUE(out.image.empty()) << encoding;
    EXPECT_NE(out.error.find("267264 bytes is longer than step*height = " + std::to_string(80 * 64 * bytes)),
              std::string::npos)
        << out.error;
  }
}

TEST(ImageFromCv, RoundTripsBgrAndGrey)
{
  std_msgs::Header header;
  header.frame_id = "camera";
  header.stamp = ros::Time(5, 6);
  cv::Mat bgr(4, 6, CV_8UC3);
  cv::randu(bgr, cv::Scalar::all(0), cv::Scalar::all(256));
  const sensor_msgs::ImagePtr msg = imageFromCv(bgr, header);
  EXPECT_EQ(msg->encoding, "bgr8");
  EXPECT_EQ(msg->header.frame_id, "camera");
  EXPECT_EQ(msg->header.stamp, ros::Time(5, 6));
  const ImageConversion back = imageToCv(*msg);
  ASSERT_TRUE(back.ok()) << back.error;
  EXPECT_EQ(cv::norm(back.image, bgr, cv::NORM_INF), 0.0);

  cv::Mat grey(3, 3, CV_8UC1, cv::Scalar(9));
  EXPECT_EQ(imageFromCv(grey, header)->encoding, "mono8");
  EXPECT_THROW(imageFromCv(cv::Mat(2, 2, CV_32FC1), header), std::invalid_argument);
}

// -------------------------------------------------------------------------- compressed images

TEST(CompressedToCv, PngRoundTripIsExact)
{
  cv::Mat bgr(20, 30, CV_8UC3);
  cv::randu(bgr, cv::Scalar::all(0), cv::Scalar::all(256));
  const ImageConversion out = compressedToCv(compressedFromCv(bgr, std_msgs::Header(), "png"));
  ASSERT_TRUE(out.ok()) << out.error;
  ASSERT_EQ(out.image.type(), CV_8UC3);
  EXPECT_EQ(cv::norm(out.image, bgr, cv::NORM_INF), 0.0);
}

TEST(CompressedToCv, JpegRoundTripIsClose)
{
  cv::Mat bgr(64, 64, CV_8UC3, cv::Scalar(40, 120, 200));
  cv::circle(bgr, cv::Point(32, 32), 12, cv::Scalar(200, 30, 60), cv::FILLED);
  const sensor_msgs::CompressedImage msg = compressedFromCv(bgr, std_msgs::Header(), "jpeg");
  EXPECT_EQ(msg.format, "jpeg");
  const ImageConversion out = compressedToCv(msg);
  ASSERT_TRUE(out.ok()) << out.error;
  EXPECT_LT(cv::norm(out.image, bgr, cv::NORM_L1) / bgr.total() / 3, 4.0);
}

TEST(CompressedToCv, SixteenBitsAndAlphaAreNormalised)
{
  cv::Mat deep(8, 8, CV_16UC1, cv::Scalar(65535));
  deep.at<std::uint16_t>(0, 0) = 0;
  sensor_msgs::CompressedImage msg;
  msg.format = "png";
  ASSERT_TRUE(cv::imencode(".png", deep, msg.data));
  const ImageConversion grey = compressedToCv(msg);
  ASSERT_TRUE(grey.ok()) << grey.error;
  ASSERT_EQ(grey.image.type(), CV_8UC1);
  EXPECT_EQ(grey.image.at<std::uint8_t>(0, 0), 0);
  EXPECT_EQ(grey.image.at<std::uint8_t>(7, 7), 255);

  cv::Mat bgra(8, 8, CV_8UC4, cv::Scalar(1, 2, 3, 4));
  ASSERT_TRUE(cv::imencode(".png", bgra, msg.data));
  const ImageConversion colour = compressedToCv(msg);
  ASSERT_TRUE(colour.ok()) << colour.error;
  ASSERT_EQ(colour.image.type(), CV_8UC3);
  EXPECT_EQ(colour.image.at<cv::Vec3b>(3, 3), cv::Vec3b(1, 2, 3));
}

TEST(CompressedToCv, GarbageAndEmptyDataAreRefused)
{
  sensor_msgs::CompressedImage msg;
  msg.format = "jpeg";
  const ImageConversion empty = compressedToCv(msg);
  EXPECT_FALSE(empty.ok());
  EXPECT_NE(empty.error.find("empty"), std::string::npos) << empty.error;
  msg.data = { 1, 2, 3, 4, 5, 6, 7, 8, 9, 10 };
  const ImageConversion garbage = compressedToCv(msg);
  EXPECT_FALSE(garbage.ok());
  EXPECT_NE(garbage.error.find("10 bytes"), std::string::npos) << garbage.error;
  EXPECT_THROW(compressedFromCv(cv::Mat(2, 2, CV_8UC3), std_msgs::Header(), "gif"), std::invalid_argument);
}

/// Sets the size a JPEG's first frame header (SOF0) declares.
void declareJpegSize(std::vector<std::uint8_t>& jpeg, std::uint16_t width, std::uint16_t height)
{
  for (std::size_t i = 2; i + 8 < jpeg.size(); ++i)
  {
    if (jpeg[i] == 0xff && jpeg[i + 1] == 0xc0)
    {
      jpeg[i + 5] = static_cast<std::uint8_t>(height >> 8);
      jpeg[i + 6] = static_cast<std::uint8_t>(height & 0xff);
      jpeg[i + 7] = static_cast<std::uint8_t>(width >> 8);
      jpeg[i + 8] = static_cast<std::uint8_t>(width & 0xff);
      return;
    }
  }
  ADD_FAILURE() << "no SOF0 marker";
}

// Found by hand while checking how the decoders bound sizes (fuzz_ros_image had not produced one
// in its first 20 min): a 693-byte JPEG whose header declares 30000x30000 was decoded into a
// 30000x30000 image, 2.7 GB and 11 s in the image callback, before the pipeline refused its size.
// The declared size is now bounded before decoding, and only PNG and JPEG are decoded at all.
TEST(CompressedToCv, DeclaredSizeIsBoundedBeforeDecoding)
{
  const cv::Mat bgr(64, 64, CV_8UC3, cv::Scalar(10, 20, 30));
  sensor_msgs::CompressedImage msg = compressedFromCv(bgr, std_msgs::Header(), "jpeg");
  ASSERT_TRUE(compressedToCv(msg).ok());
  declareJpegSize(msg.data, 30000, 30000);
  ImageConversion out = compressedToCv(msg);
  EXPECT_FALSE(out.ok());
  EXPECT_TRUE(out.image.empty());
  EXPECT_NE(out.error.find("declares 30000x30000 pixels: refused before decoding"), std::string::npos) << out.error;
  declareJpegSize(msg.data, 16384, 4097);  // each side allowed, but beyond kMaxCompressedPixels
  EXPECT_FALSE(compressedToCv(msg).ok());
  declareJpegSize(msg.data, 64, 0);  // a height defined later (DNL): libjpeg does not take it
  EXPECT_FALSE(compressedToCv(msg).ok());

  msg = compressedFromCv(bgr, std_msgs::Header(), "png");
  const std::uint8_t ihdr_20000x20000[8] = { 0, 0, 0x4e, 0x20, 0, 0, 0x4e, 0x20 };
  std::copy(ihdr_20000x20000, ihdr_20000x20000 + 8, msg.data.begin() + 16);  // IHDR width, height
  out = compressedToCv(msg);
  EXPECT_FALSE(out.ok());
  EXPECT_NE(out.error.find("PNG image of"), std::string::npos) << out.error;
  EXPECT_NE(out.error.find("declares 20000x20000"), std::string::npos) << out.error;

  // Other formats cv::imdecode reads are refused: their size is not checked here.
  for (const char* extension : { ".bmp", ".tiff", ".ppm" })
  {
    ASSERT_TRUE(cv::imencode(extension, bgr, msg.data)) << extension;
    out = compressedToCv(msg);
    EXPECT_FALSE(out.ok()) << extension;
    EXPECT_NE(out.error.find("neither PNG nor JPEG"), std::string::npos) << out.error;
  }
}

// libjpeg reads past bytes between segments, 0xFF 0x00 pairs included ("extraneous bytes before
// marker"): the size check must find the frame header where libjpeg does, or it would refuse
// images libjpeg decodes (or check a header libjpeg does not use).
TEST(CompressedToCv, JpegSizeIsFoundPastExtraneousBytes)
{
  const cv::Mat bgr(64, 64, CV_8UC3, cv::Scalar(10, 20, 30));
  sensor_msgs::CompressedImage msg = compressedFromCv(bgr, std_msgs::Header(), "jpeg");
  const std::uint8_t extraneous[4] = { 0xff, 0x00, 0x00, 0x10 };
  for (std::size_t i = 2; i + 1 < msg.data.size(); ++i)
  {
    if (msg.data[i] == 0xff && msg.data[i + 1] == 0xc0)
    {
      msg.data.insert(msg.data.begin() + static_cast<std::ptrdiff_t>(i), extraneous, extraneous + 4);
      break;
    }
  }
  ASSERT_FALSE(cv::imdecode(msg.data, cv::IMREAD_UNCHANGED).empty());  // libjpeg takes it
  const ImageConversion out = compressedToCv(msg);
  ASSERT_TRUE(out.ok()) << out.error;
  EXPECT_EQ(out.image.size(), cv::Size(64, 64));
  declareJpegSize(msg.data, 30000, 30000);
  EXPECT_FALSE(compressedToCv(msg).ok());
}

// ----------------------------------------------------------------------------- time and poses

TEST(Time, SecondsConvertBothWaysAndInvalidStampsClamp)
{
  const ros::Time t = timeToMsg(1290000000.25);
  EXPECT_EQ(t.sec, 1290000000u);
  EXPECT_NEAR(t.nsec, 250000000u, 1000u);
  EXPECT_NEAR(timeFromMsg(t), 1290000000.25, 1e-6);
  EXPECT_EQ(timeToMsg(-3.0), ros::Time());
  EXPECT_EQ(timeToMsg(std::nan("")), ros::Time());
  EXPECT_EQ(timeToMsg(1e12).sec, 4294967295u);
}

TEST(Pose, PlanarPoseRoundTripsThroughPoseAndTransform)
{
  for (const double yaw : { 0.0, 1.0, -2.5, 3.1 })
  {
    const Pose2D pose{ 3.5, -1.25, yaw };
    const geometry_msgs::Pose msg = poseToMsg(pose);
    EXPECT_DOUBLE_EQ(msg.position.x, 3.5);
    EXPECT_DOUBLE_EQ(msg.position.y, -1.25);
    EXPECT_DOUBLE_EQ(msg.position.z, 0.0);
    EXPECT_NEAR(msg.orientation.z, std::sin(yaw / 2), 1e-12);
    EXPECT_NEAR(msg.orientation.w, std::cos(yaw / 2), 1e-12);
    const Pose2D back = poseFromMsg(msg);
    EXPECT_NEAR(back.yaw, yaw, 1e-9);

    geometry_msgs::Transform transform;
    transform.translation.x = pose.x;
    transform.translation.y = pose.y;
    transform.rotation = msg.orientation;
    const Pose2D from_tf = poseFromTransform(transform);
    EXPECT_DOUBLE_EQ(from_tf.x, 3.5);
    EXPECT_DOUBLE_EQ(from_tf.y, -1.25);
    EXPECT_NEAR(from_tf.yaw, yaw, 1e-9);
  }
}

// --------------------------------------------------------------------------------------- map

TEST(MapToMsg, CarriesPlacesEdgesAndMemberStamps)
{
  const MapSnapshot map = twoPlaceMap();
  std_msgs::Header header;
  header.frame_id = "map";
  const auto msg = mapToMsg(map, 1, header);
  EXPECT_EQ(msg.header.frame_id, "map");
  EXPECT_EQ(msg.frames_processed, 5);
  EXPECT_EQ(msg.current_place, 1);
  ASSERT_EQ(msg.places.size(), 2u);
  const auto& p0 = msg.places[0];
  EXPECT_EQ(p0.id, 0);
  EXPECT_EQ(p0.representative, 1);
  EXPECT_NEAR(p0.representative_stamp.toSec(), 1290000000.2, 1e-6);
  ASSERT_EQ(p0.members.size(), 3u);
  ASSERT_EQ(p0.member_stamps.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i)
    EXPECT_NEAR(p0.member_stamps[i].toSec(), map.frames[p0.members[i]].stamp, 1e-6);
  EXPECT_TRUE(p0.has_pose);
  EXPECT_DOUBLE_EQ(p0.pose.position.x, 1.0);
  EXPECT_EQ(p0.label, "hall");
  EXPECT_DOUBLE_EQ(p0.min_similarity, 0.4);
  const auto& p1 = msg.places[1];
  EXPECT_FALSE(p1.has_pose);
  EXPECT_EQ(p1.session, 1);
  EXPECT_NEAR(p1.member_stamps[1].toSec(), 1290000000.8, 1e-6);
  ASSERT_EQ(msg.edges.size(), 1u);
  EXPECT_EQ(msg.edges[0].a, 0);
  EXPECT_EQ(msg.edges[0].b, 1);
  EXPECT_EQ(msg.edges[0].traversals, 3);
}

TEST(MapToMsg, StampsComeFromRecordsInAnyOrderAndZeroWithout)
{
  MapSnapshot map = twoPlaceMap();
  map.nodes[1].members.push_back(9);  // a member without a frame record
  std::reverse(map.frames.begin(), map.frames.end());
  const auto msg = mapToMsg(map, 1, std_msgs::Header());
  ASSERT_EQ(msg.places[1].member_stamps.size(), 3u);
  EXPECT_NEAR(msg.places[1].member_stamps[0].toSec(), 1290000000.6, 1e-6);
  EXPECT_NEAR(msg.places[1].member_stamps[1].toSec(), 1290000000.8, 1e-6);
  EXPECT_EQ(msg.places[1].member_stamps[2], ros::Time());
  EXPECT_NEAR(msg.places[0].representative_stamp.toSec(), 1290000000.2, 1e-6);
}

TEST(MapFromMsg, InvertsMapToMsg)
{
  const MapSnapshot map = twoPlaceMap();
  const MapSnapshot back = mapFromMsg(mapToMsg(map, 0, std_msgs::Header()));
  ASSERT_EQ(back.nodes.size(), map.nodes.size());
  for (std::size_t i = 0; i < map.nodes.size(); ++i)
  {
    EXPECT_EQ(back.nodes[i].id, map.nodes[i].id);
    EXPECT_EQ(back.nodes[i].representative, map.nodes[i].representative);
    EXPECT_EQ(back.nodes[i].members, map.nodes[i].members);
    EXPECT_EQ(back.nodes[i].label, map.nodes[i].label);
    EXPECT_EQ(back.nodes[i].session, map.nodes[i].session);
    EXPECT_EQ(back.nodes[i].pose.has_value(), map.nodes[i].pose.has_value());
  }
  EXPECT_NEAR(back.nodes[0].pose->yaw, 0.5, 1e-9);
  ASSERT_EQ(back.frames.size(), map.frames.size());
  for (std::size_t i = 0; i < map.frames.size(); ++i)
  {
    EXPECT_EQ(back.frames[i].frame, map.frames[i].frame);
    EXPECT_EQ(back.frames[i].node, map.frames[i].node);
    EXPECT_NEAR(back.frames[i].stamp, map.frames[i].stamp, 1e-6);
  }
  ASSERT_EQ(back.edges.size(), 1u);
  EXPECT_EQ(back.edges[0].traversals, 3);
}

// -------------------------------------------------------------------------- events and queries

TEST(EventToMsg, CopiesDecisionCountsAndStagesInOrder)
{
  omni_topo_slam::FrameResult result;
  result.accepted = true;
  result.record.frame = 42;
  result.decision.place = 7;
  result.decision.loop_closure = true;
  result.decision.similarity = 0.33;
  result.decision.num_compared = 4;
  result.decision.base_frame = 17;
  result.heading = -0.75;
  result.num_regions = 11;
  result.num_features = 500;
  result.num_tentative = 80;
  result.num_inliers = 60;
  result.times.stages = { { "segmentation", 30.0 }, { "mser", 12.5 }, { "map", 0.5 } };
  std_msgs::Header header;
  header.frame_id = "camera";
  const auto msg = eventToMsg(result, header, 3, 2);
  EXPECT_EQ(msg.header.frame_id, "camera");
  EXPECT_EQ(msg.frame, 42);
  EXPECT_EQ(msg.place, 7);
  EXPECT_TRUE(msg.loop_closure);
  EXPECT_FALSE(msg.new_place);
  EXPECT_DOUBLE_EQ(msg.similarity, 0.33);
  EXPECT_EQ(msg.num_compared, 4);
  EXPECT_EQ(msg.num_regions, 11);
  EXPECT_EQ(msg.num_features, 500);
  EXPECT_EQ(msg.num_tentative, 80);
  EXPECT_EQ(msg.num_inliers, 60);
  EXPECT_EQ(msg.stage_names, (std::vector<std::string>{ "segmentation", "mser", "map" }));
  EXPECT_EQ(msg.stage_ms, (std::vector<double>{ 30.0, 12.5, 0.5 }));
  EXPECT_DOUBLE_EQ(msg.total_ms, 43.0);
  EXPECT_EQ(msg.rejected_frames, 3);
  EXPECT_EQ(msg.dropped_frames, 2);
  EXPECT_EQ(msg.compared_frame, 17);
  EXPECT_DOUBLE_EQ(msg.relative_heading, -0.75);
  // A new place was compared with nothing.
  result.decision.new_place = true;
  EXPECT_EQ(eventToMsg(result, header, 3, 2).compared_frame, -1);
}

TEST(QueryToMsg, BestPlaceOnlyAtOrAboveTheJoinThreshold)
{
  omni_topo_slam::QueryResult result;
  result.ok = true;
  result.ranked = { { 4, 0.30, 50 }, { 2, 0.10, 9 } };
  omni_topo_slam::QueryPlace::Response res;
  queryToMsg(result, 0.12, res);
  EXPECT_TRUE(res.success);
  EXPECT_EQ(res.best_place, 4);
  EXPECT_DOUBLE_EQ(res.best_similarity, 0.30);
  ASSERT_EQ(res.ranked.size(), 2u);
  EXPECT_EQ(res.ranked[1].place, 2);
  EXPECT_EQ(res.ranked[1].num_inliers, 9);

  queryToMsg(result, 0.31, res);
  EXPECT_TRUE(res.success);
  EXPECT_EQ(res.best_place, -1);
  EXPECT_EQ(res.ranked.size(), 2u);

  result.ranked.clear();
  queryToMsg(result, 0.12, res);
  EXPECT_TRUE(res.success);
  EXPECT_EQ(res.best_place, -1);

  result.ok = false;
  result.error = "the map is empty";
  queryToMsg(result, 0.12, res);
  EXPECT_FALSE(res.success);
  EXPECT_EQ(res.message, "the map is empty");
}

TEST(LocalizationToMsg, NamesTheBestPlaceAndItsHeadingOnlyAtOrAboveTheJoinThreshold)
{
  omni_topo_slam::QueryResult result;
  result.ok = true;
  result.num_features = 120;
  result.ranked = { { 4, 0.30, 50, 1.25, 17 }, { 2, 0.10, 9, -0.5, 3 } };
  std_msgs::Header header;
  header.frame_id = "camera";
  omni_topo_slam::PlaceEvent msg = localizationToMsg(result, 0.12, header, 42, 7.5, 1, 0);
  EXPECT_TRUE(msg.localization);
  EXPECT_EQ(msg.frame, 42);
  EXPECT_EQ(msg.place, 4);
  EXPECT_DOUBLE_EQ(msg.similarity, 0.30);
  EXPECT_EQ(msg.num_inliers, 50);
  EXPECT_DOUBLE_EQ(msg.relative_heading, 1.25);
  EXPECT_EQ(msg.compared_frame, 17);
  EXPECT_FALSE(msg.new_place);

  // Below the threshold the place is unknown, and so is the heading; the similarity still says how close.
  msg = localizationToMsg(result, 0.31, header, 43, 7.5, 1, 0);
  EXPECT_EQ(msg.place, -1);
  EXPECT_DOUBLE_EQ(msg.similarity, 0.30);
  EXPECT_TRUE(std::isnan(msg.relative_heading));
  EXPECT_EQ(msg.compared_frame, -1);

  result.ranked.clear();
  msg = localizationToMsg(result, 0.12, header, 44, 7.5, 1, 0);
  EXPECT_EQ(msg.place, -1);
  EXPECT_TRUE(std::isnan(msg.relative_heading));
}

// ----------------------------------------------------------------------------- visualisation

TEST(Markers, OneSpherePerPlaceEdgesLabelsAndTheCurrentPlaceHighlighted)
{
  const MapSnapshot map = twoPlaceMap();
  const auto markers = mapToMarkers(map, 1, std_msgs::Header());
  ASSERT_FALSE(markers.markers.empty());
  EXPECT_EQ(markers.markers[0].action, visualization_msgs::Marker::DELETEALL);
  std::map<int, visualization_msgs::Marker> spheres;
  int texts = 0;
  const visualization_msgs::Marker* lines = nullptr;
  for (const auto& m : markers.markers)
  {
    if (m.action == visualization_msgs::Marker::ADD)
    {
      EXPECT_EQ(m.header.frame_id, kDefaultMarkerFrame);
    }
    if (m.ns == "places")
      spheres[m.id] = m;
    if (m.ns == "labels")
    {
      ++texts;
      if (m.id == 0)
      {
        EXPECT_EQ(m.text, "0: hall");
      }
    }
    if (m.ns == "edges")
      lines = &m;
  }
  ASSERT_EQ(spheres.size(), 2u);
  EXPECT_EQ(texts, 2);
  EXPECT_DOUBLE_EQ(spheres[0].pose.position.x, 1.0);  // place 0 has a pose
  EXPECT_DOUBLE_EQ(spheres[0].pose.position.y, 2.0);
  EXPECT_GT(spheres[1].scale.x, spheres[0].scale.x);  // current place
  EXPECT_NE(spheres[1].color.r, spheres[0].color.r);
  ASSERT_NE(lines, nullptr);
  ASSERT_EQ(lines->points.size(), 2u);
  EXPECT_DOUBLE_EQ(lines->points[0].x, 1.0);
  EXPECT_DOUBLE_EQ(lines->points[1].x, spheres[1].pose.position.x);
  EXPECT_EQ(lines->id, edgeWidthClass(3));  // the edge was driven 3 times
}

TEST(Markers, EdgeWidthGrowsWithTraversals)
{
  EXPECT_EQ(edgeWidthClass(1), 0);
  EXPECT_EQ(edgeWidthClass(2), 1);
  EXPECT_EQ(edgeWidthClass(3), 1);
  EXPECT_EQ(edgeWidthClass(4), 2);
  EXPECT_EQ(edgeWidthClass(15), 3);
  EXPECT_EQ(edgeWidthClass(16), 4);
  EXPECT_EQ(edgeWidthClass(1000), 4);
  // Two edges driven 1 and 9 times: two line lists, the busier one wider.
  MapSnapshot map = twoPlaceMap();
  PlaceRecord third;
  third.id = 2;
  third.representative = 9;
  third.members = { 9 };
  map.nodes.push_back(third);
  map.edges = { { 0, 1, 1 }, { 1, 2, 9 } };
  std::vector<visualization_msgs::Marker> lines;
  for (const auto& m : mapToMarkers(map, 1, std_msgs::Header()).markers)
  {
    if (m.ns == "edges")
      lines.push_back(m);
  }
  ASSERT_EQ(lines.size(), 2u);
  const auto& once = lines[0].id == 0 ? lines[0] : lines[1];
  const auto& busy = lines[0].id == 0 ? lines[1] : lines[0];
  EXPECT_EQ(busy.id, 3);
  EXPECT_EQ(once.points.size(), 2u);
  EXPECT_EQ(busy.points.size(), 2u);
  EXPECT_GT(busy.scale.x, 2.0 * once.scale.x);
}

TEST(Markers, SpiralLayoutIsStableAndKeepsPlacesApart)
{
  std::vector<geometry_msgs::Point> points;
  for (int id = 0; id < 200; ++id)
  {
    PlaceRecord place;
    place.id = id;
    points.push_back(placePosition(place));
    const geometry_msgs::Point again = placePosition(place);
    EXPECT_EQ(again.x, points.back().x);
    EXPECT_EQ(again.y, points.back().y);
  }
  double closest = 1e9;
  for (std::size_t i = 0; i < points.size(); ++i)
    for (std::size_t j = i + 1; j < points.size(); ++j)
      closest = std::min(closest, std::hypot(points[i].x - points[j].x, points[i].y - points[j].y));
  EXPECT_GT(closest, 1.0);  // larger than a sphere: no two places overlap
}

TEST(DebugImage, DrawsBoundariesFeaturesAndInliers)
{
  omni_topo_slam::FrameDetails details;
  EXPECT_TRUE(drawDebugImage(details, omni_topo_slam::FrameResult()).empty());

  details.image = cv::Mat(100, 200, CV_8UC1, cv::Scalar(128));
  details.labels = cv::Mat1i(100, 200, 0);
  details.labels(cv::Rect(100, 0, 100, 100)).setTo(1);  // a vertical boundary at x = 99|100
  details.features.image_width = 200;
  details.features.image_height = 100;
  details.features.keypoints = { cv::KeyPoint(30.f, 70.f, 10.f), cv::KeyPoint(160.f, 70.f, 10.f) };
  details.match.matches = { { 1, 0, 5.f } };  // feature 1 survived GTM
  omni_topo_slam::FrameResult result;
  const cv::Mat canvas = drawDebugImage(details, result);
  ASSERT_EQ(canvas.type(), CV_8UC3);
  ASSERT_EQ(canvas.size(), details.image.size());
  const cv::Vec3b grey(128, 128, 128);
  EXPECT_NE(canvas.at<cv::Vec3b>(90, 99), grey);  // boundary pixel
  EXPECT_EQ(canvas.at<cv::Vec3b>(90, 50), grey);  // inside a region
  // Around each feature: the inlier is drawn in green, the other feature in yellow.
  const auto count = [&canvas](cv::Point centre, auto predicate) {
    int n = 0;
    for (int y = centre.y - 8; y <= centre.y + 8; ++y)
      for (int x = centre.x - 8; x <= centre.x + 8; ++x)
        n += predicate(canvas.at<cv::Vec3b>(y, x)) ? 1 : 0;
    return n;
  };
  const auto green = [](const cv::Vec3b& c) { return c[1] > 200 && c[0] < 80 && c[2] < 80; };
  const auto yellow = [](const cv::Vec3b& c) { return c[2] > 200 && c[1] > 160 && c[0] < 80; };
  EXPECT_GE(count(cv::Point(160, 70), green), 8);
  EXPECT_EQ(count(cv::Point(160, 70), yellow), 0);
  EXPECT_GE(count(cv::Point(30, 70), yellow), 8);
  EXPECT_EQ(count(cv::Point(30, 70), green), 0);
}

// ------------------------------------------------------------------------------- frame queue

TEST(FrameQueue, DropsTheOldestWhenFullAndStopsOnClose)
{
  FrameQueue queue(2);
  EXPECT_THROW(FrameQueue(0), std::invalid_argument);
  const auto frame = [](omni_topo_slam::FrameIndex index) {
    QueuedFrame f;
    f.input.frame = index;
    return f;
  };
  EXPECT_FALSE(queue.push(frame(0)));
  EXPECT_FALSE(queue.push(frame(1)));
  EXPECT_TRUE(queue.push(frame(2)));  // frame 0 dropped
  EXPECT_EQ(queue.size(), 2u);
  EXPECT_EQ(queue.pop()->input.frame, 1);
  EXPECT_EQ(queue.pop()->input.frame, 2);

  // A consumer blocked in pop() is woken by close() and gets nothing.
  std::optional<QueuedFrame> got = frame(99);
  std::thread consumer([&] { got = queue.pop(); });
  queue.close();
  consumer.join();
  EXPECT_FALSE(got.has_value());
  EXPECT_FALSE(queue.push(frame(3)));
  EXPECT_EQ(queue.size(), 0u);
  EXPECT_FALSE(queue.pop().has_value());
}

// ---------------------------------------------------------------------------- warning throttle

TEST(LogThrottle, EachKindOfProblemIsThrottledOnItsOwn)
{
  LogThrottle throttle(5.0);
  const auto t0 = LogThrottle::Clock::now();
  const auto at = [t0](double s) {
    return t0 + std::chrono::duration_cast<LogThrottle::Clock::duration>(std::chrono::duration<double>(s));
  };
  std::int64_t suppressed = -1;
  EXPECT_TRUE(throttle.allow("truncated", suppressed, at(0)));
  EXPECT_EQ(suppressed, 0);
  EXPECT_FALSE(throttle.allow("truncated", suppressed, at(1)));
  EXPECT_FALSE(throttle.allow("truncated", suppressed, at(4.9)));
  EXPECT_TRUE(throttle.allow("encoding", suppressed, at(2)));  // another kind is not held back
  EXPECT_TRUE(throttle.allow("truncated", suppressed, at(5.1)));
  EXPECT_EQ(suppressed, 2);  // the two held back since the last one
  EXPECT_FALSE(throttle.allow("truncated", suppressed, at(6)));

  EXPECT_EQ(LogThrottle::kindOf("image size changed to 256x155 at frame 12"),
            LogThrottle::kindOf("image size changed to 300x155 at frame 7"));
  EXPECT_NE(LogThrottle::kindOf("truncated image: 10 bytes"), LogThrottle::kindOf("unsupported encoding '32FC1'"));
  EXPECT_EQ(LogThrottle::kindOf("a 12 b 3"), "a # b #");
}

// Every encoding a publisher may send used to be a kind of its own (kindOf kept quoted text), so
// a stream of ever new encodings was logged in full and grew the throttle by a key per message.
TEST(LogThrottle, KindsChosenByTheInputStayFew)
{
  LogThrottle throttle(5.0);
  const auto now = LogThrottle::Clock::now();
  int logged = 0;
  for (int i = 0; i < 1000; ++i)
  {
    std::string encoding = "enc_";
    for (int k = i; k > 0; k /= 26)
      encoding.push_back(static_cast<char>('a' + k % 26));  // letters only: no digits to fold
    const ImageConversion out = imageToCv(makeImage(encoding, 4, 4, 1));
    ASSERT_FALSE(out.ok());
    std::int64_t suppressed = 0;
    logged += throttle.allow("reject: " + LogThrottle::kindOf(out.error), suppressed, now) ? 1 : 0;
  }
  EXPECT_EQ(logged, 1);
  EXPECT_EQ(throttle.size(), 1u);
  EXPECT_EQ(LogThrottle::kindOf("no \"base_link\" in 'map' at 12"), "no \"*\" in '*' at #");
  EXPECT_EQ(LogThrottle::kindOf("the robot's frame 3"), "the robot's frame #");  // a lone quote stays

  // A backstop beyond kindOf: the kinds remembered are bounded, the oldest forgotten first.
  for (int i = 0; i < 1000; ++i)
  {
    std::int64_t suppressed = 0;
    throttle.allow("kind " + std::to_string(i), suppressed, now + std::chrono::milliseconds(i));
  }
  EXPECT_EQ(throttle.size(), LogThrottle::kMaxKinds);
  std::int64_t suppressed = 0;
  EXPECT_FALSE(throttle.allow("kind 999", suppressed, now + std::chrono::milliseconds(1000)));
  EXPECT_TRUE(throttle.allow("kind 0", suppressed, now + std::chrono::milliseconds(1000)));  // forgotten
}

TEST(StampThrottle, AdmitsAtMostTheRateOnAverageAndEveryFrameOfAJitteryCameraAtThatRate)
{
  // A 5 Hz camera whose stamps come up to 10 ms early, bounded to 5 Hz: every frame.
  StampThrottle at_rate(5.0);
  int admitted = 0;
  for (int i = 0; i < 50; ++i)
    admitted += at_rate.admit(10.0 + 0.2 * i - (i % 3 == 1 ? 0.01 : 0.0)) ? 1 : 0;
  EXPECT_EQ(admitted, 50);
  // 5.5 Hz into 5 Hz: no more than 5 per second over 10 s (plus the first frame).
  StampThrottle faster(5.0);
  admitted = 0;
  for (int i = 0; i < 55; ++i)
    admitted += faster.admit(10.0 + i / 5.5) ? 1 : 0;
  EXPECT_LE(admitted, 51);
  EXPECT_GE(admitted, 45);
  // 0 admits everything.
  StampThrottle off(0.0);
  for (int i = 0; i < 10; ++i)
    EXPECT_TRUE(off.admit(1.0));
}

TEST(StampThrottle, APauseIsNotMadeUpByABurstAndALoopedBagRestartsTheSchedule)
{
  StampThrottle throttle(2.0);  // one frame per 0.5 s
  EXPECT_TRUE(throttle.admit(0.0));
  EXPECT_FALSE(throttle.admit(0.1));
  EXPECT_TRUE(throttle.admit(0.5));
  // 10 s of silence, then 30 Hz: the first frame, then one per 0.5 s again.
  EXPECT_TRUE(throttle.admit(10.5));
  EXPECT_FALSE(throttle.admit(10.5 + 1.0 / 30));
  EXPECT_FALSE(throttle.admit(10.5 + 10.0 / 30));
  EXPECT_TRUE(throttle.admit(11.0));
  // Stamps jump back (a looped bag): admitted at once.
  EXPECT_TRUE(throttle.admit(0.2));
  EXPECT_FALSE(throttle.admit(0.3));
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::Time::init();
  return RUN_ALL_TESTS();
}
