/**
 * @file fuzz_ros_image.cpp
 * @brief libFuzzer target: the node's image entry path, from a ROS message to the map.
 *
 * The bytes become a sensor_msgs/Image or sensor_msgs/CompressedImage with every field arbitrary
 * (ros_image_bytes.h: encoding or format from a list or any text; width, height, step and
 * is_bigendian any value; data of any length and content). The message goes through what the
 * node's callbacks call, imageToCv or compressedToCv (src/ros/image_conversions.cpp), and what
 * they return goes where the node sends it: a fresh Pipeline checks it (checkImage) and, if it
 * is small enough for one execution to stay fast (kMaxProcessPixels), processes it twice and
 * answers a query with it.
 *
 * Besides crashes, sanitizer reports, leaks and exceptions (the conversions never throw), the
 * target checks that a raw message is accepted exactly when its encoding is supported, its size
 * is not zero, its step holds a row and its data is step * height bytes long; that an accepted one
 * keeps its size, comes out grey for mono and BGR otherwise, and has the message's pixels (its
 * first and last, with mono16 read in the message's byte order and scaled to 8 bits); that a
 * refusal returns no image; that a decoded compressed image is within the size bounds; and that
 * the pipeline accepts what checkImage accepts.
 */
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "fuzz_common.h"
#include "omni_topo_slam/core/pipeline.h"
#include "omni_topo_slam/ros/image_conversions.h"
#include "ros_image_bytes.h"

using namespace omni_topo_slam;
using omni_topo_slam::fuzz::require;
using omni_topo_slam_ros::ImageConversion;

namespace
{
/// Images up to this many pixels are processed (twice) and queried; larger ones only checked.
constexpr std::size_t kMaxProcessPixels = 256 * 128;

struct EncodingLayout
{
  int channels;  ///< stored channels
  int bytes_per_channel;
  bool colour;  ///< comes out BGR (else grey)
};

std::optional<EncodingLayout> layoutOf(const std::string& encoding)
{
  if (encoding == "mono8")
    return EncodingLayout{ 1, 1, false };
  if (encoding == "mono16")
    return EncodingLayout{ 1, 2, false };
  if (encoding == "bgr8" || encoding == "rgb8")
    return EncodingLayout{ 3, 1, true };
  if (encoding == "bgra8" || encoding == "rgba8")
    return EncodingLayout{ 4, 1, true };
  return std::nullopt;
}

/// What imageToCv must make of the pixel at (x, y) of an accepted message: BGR or grey.
cv::Vec3b expectedPixel(const sensor_msgs::Image& msg, const EncodingLayout& layout, std::uint32_t x, std::uint32_t y)
{
  const std::uint8_t* p = &msg.data[static_cast<std::size_t>(y) * msg.step +
                                    static_cast<std::size_t>(x) * layout.channels * layout.bytes_per_channel];
  if (msg.encoding == "mono8")
    return { p[0], 0, 0 };
  if (msg.encoding == "mono16")
  {
    const unsigned value = msg.is_bigendian ? (p[0] << 8 | p[1]) : (p[1] << 8 | p[0]);
    return { cv::saturate_cast<std::uint8_t>(value * (255.0 / 65535.0)), 0, 0 };
  }
  if (msg.encoding == "rgb8" || msg.encoding == "rgba8")
    return { p[2], p[1], p[0] };
  return { p[0], p[1], p[2] };
}

void checkRaw(const sensor_msgs::Image& msg, const ImageConversion& out)
{
  const std::optional<EncodingLayout> layout = layoutOf(msg.encoding);
  const std::uint64_t row = layout ? std::uint64_t{ msg.width } * layout->channels * layout->bytes_per_channel : 0;
  const bool valid = layout && msg.width > 0 && msg.height > 0 && msg.step >= row &&
                     msg.data.size() == std::uint64_t{ msg.step } * msg.height;
  require(out.ok() == valid, "a raw image is accepted exactly when encoding, size, step and data are valid");
  if (!valid)
    return;
  require(out.image.cols == static_cast<int>(msg.width) && out.image.rows == static_cast<int>(msg.height),
          "an accepted image keeps its size");
  require(out.image.type() == (layout->colour ? CV_8UC3 : CV_8UC1), "mono comes out grey, colour BGR");
  const auto at = [&](std::uint32_t x, std::uint32_t y) {
    return layout->colour ? out.image.at<cv::Vec3b>(static_cast<int>(y), static_cast<int>(x))
                          : cv::Vec3b(out.image.at<std::uint8_t>(static_cast<int>(y), static_cast<int>(x)), 0, 0);
  };
  require(at(0, 0) == expectedPixel(msg, *layout, 0, 0), "the first pixel is the message's");
  require(at(msg.width - 1, msg.height - 1) == expectedPixel(msg, *layout, msg.width - 1, msg.height - 1),
          "the last pixel is the message's");
}

void checkAny(const ImageConversion& out)
{
  if (!out.ok())
  {
    require(out.image.empty(), "a refused message gives no image");
    return;
  }
  require(!out.image.empty(), "an accepted message gives an image");
  require(out.image.type() == CV_8UC3 || out.image.type() == CV_8UC1, "an accepted image is 8-bit BGR or grey");
}

/// Where the node sends a converted image: the pipeline's check, its processing and a query.
void pipelineOn(const cv::Mat& image, unsigned param_flags)
{
  Pipeline pipeline(fuzz::smallImageParams(param_flags));
  const std::optional<std::string> problem = pipeline.checkImage(image);
  if (!problem && image.total() > kMaxProcessPixels)
    return;
  if (!fuzz::processFirst(pipeline, image, problem).accepted)
    return;
  fuzz::processSecondAndQuery(pipeline, image, image);
}
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***)
{
  fuzz::initialise();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  const fuzz::FuzzMessage msg = fuzz::messageFromBytes(data, size);
  const ImageConversion out =
      msg.compressed ? omni_topo_slam_ros::compressedToCv(msg.packed) : omni_topo_slam_ros::imageToCv(msg.raw);
  checkAny(out);
  if (!msg.compressed)
    checkRaw(msg.raw, out);
  if (msg.compressed && msg.packed.data.empty())
    require(!out.ok(), "empty compressed data is refused");
  if (msg.compressed && out.ok())
    require(out.image.cols <= Pipeline::kMaxImageSide && out.image.rows <= Pipeline::kMaxImageSide &&
                out.image.total() <= omni_topo_slam_ros::kMaxCompressedPixels,
            "a decoded image is within the size bounds");
  if (out.ok())
    pipelineOn(out.image, msg.param_flags);
  return 0;
}
