/**
 * @file image_conversions.h
 * @brief The image conversions of the ROS layer, in pairs: sensor_msgs/Image and
 * sensor_msgs/CompressedImage to and from the pipeline's cv::Mat (`...ToCv` / `...FromCv`).
 *
 * They never throw on input: a malformed image is a per-frame outcome, returned as an error
 * text that names what is wrong (the caller adds the frame index).
 *
 * This file and image_conversions.cpp need only Debian's sensor_msgs and cv_bridge, not the
 * package's generated messages, so the ROS-free fuzz build (fuzz/fuzz_ros_image.cpp) compiles
 * them as they are. conversions.h, which the node includes, includes this file.
 */
#pragma once

#include <cstdint>
#include <string>

#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/Header.h>
#include <opencv2/core.hpp>

namespace omni_topo_slam_ros
{
/** @brief An image converted for the pipeline, or why it could not be. */
struct ImageConversion
{
  cv::Mat image;      ///< CV_8UC3 (BGR) or CV_8UC1 (grey), owning its pixels; empty on failure
  std::string error;  ///< what is wrong with the message; empty on success

  bool ok() const { return error.empty(); }
};

// ---------------------------------------------------------------------------------------------
// Images
// ---------------------------------------------------------------------------------------------

/**
 * @brief sensor_msgs/Image -> BGR or grey 8-bit image.
 *
 * mono8 and mono16 (scaled by 255/65535) give grey; bgr8, rgb8, bgra8 and rgba8 give BGR. Any
 * other encoding (32FC1, bayer_*, yuv422 ...), a zero size, a row step shorter than a row or
 * data that is not step * height bytes long (truncated, or longer) is refused with a message
 * naming the problem. mono16 is read in the byte order `is_bigendian` names.
 */
ImageConversion imageToCv(const sensor_msgs::Image& msg);
/** @brief BGR (CV_8UC3 -> bgr8) or grey (CV_8UC1 -> mono8) image -> sensor_msgs/Image. */
sensor_msgs::ImagePtr imageFromCv(const cv::Mat& image, const std_msgs::Header& header);

/// The most pixels a compressed image may declare (16384x4096; a 2048x618 camera has 1.3 M).
constexpr std::uint64_t kMaxCompressedPixels = std::uint64_t{ 1 } << 26;

/**
 * @brief sensor_msgs/CompressedImage (PNG or JPEG, whatever `format` says) -> BGR or grey 8-bit
 * image; 16-bit images are scaled to 8 bits, alpha is dropped.
 *
 * The size the data declares is read from its header and refused before anything is decoded if a
 * side is 0 or beyond Pipeline::kMaxImageSide or the pixels exceed kMaxCompressedPixels: a decoder
 * allocates what the header declares, whatever the data holds. Other formats (TIFF, WebP, BMP ...
 * which cv::imdecode would read) are refused for the same reason, and so is undecodable data.
 */
ImageConversion compressedToCv(const sensor_msgs::CompressedImage& msg);
/**
 * @brief Image -> sensor_msgs/CompressedImage in `format` ("png" or "jpeg").
 * @throws std::invalid_argument for another format or an image OpenCV cannot encode.
 */
sensor_msgs::CompressedImage compressedFromCv(const cv::Mat& image, const std_msgs::Header& header,
                                              const std::string& format);

}  // namespace omni_topo_slam_ros
