#include "omni_topo_slam/ros/image_conversions.h"

#include <algorithm>
#include <cstdint>
#include <map>
#include <stdexcept>

#include <cv_bridge/cv_bridge.h>
#include <sensor_msgs/image_encodings.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "omni_topo_slam/core/log.h"
#include "omni_topo_slam/core/pipeline.h"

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
    { enc::MONO8, { 1, 1, "mono8" } }, { enc::MONO16, { 1, 2, "mono8" } }, { enc::BGR8, { 3, 1, "bgr8" } },
    { enc::RGB8, { 3, 1, "bgr8" } },   { enc::BGRA8, { 4, 1, "bgr8" } },   { enc::RGBA8, { 4, 1, "bgr8" } },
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

/// A mono16 message of valid size and step, in the byte order it names -> 8-bit grey (255/65535).
cv::Mat mono16ToGrey(const sensor_msgs::Image& msg)
{
  cv::Mat1w native(static_cast<int>(msg.height), static_cast<int>(msg.width));
  const int high = msg.is_bigendian ? 0 : 1;  // the byte holding the upper 8 bits
  for (int y = 0; y < native.rows; ++y)
  {
    const std::uint8_t* src = msg.data.data() + static_cast<std::size_t>(y) * msg.step;
    std::uint16_t* dst = native[y];
    for (int x = 0; x < native.cols; ++x, src += 2)
      dst[x] = static_cast<std::uint16_t>(src[high] << 8 | src[1 - high]);
  }
  cv::Mat grey;
  native.convertTo(grey, CV_8U, k16To8);
  return grey;
}

/** @brief The size a compressed image declares in its header, before anything is decoded. */
struct DeclaredSize
{
  const char* kind = nullptr;  ///< "PNG" or "JPEG"; nullptr: neither, or no size found
  std::uint32_t width = 0;
  std::uint32_t height = 0;
};

std::uint32_t bigEndian(const std::uint8_t* p, int bytes)
{
  std::uint32_t v = 0;
  for (int i = 0; i < bytes; ++i)
    v = v << 8 | p[i];
  return v;
}

/// PNG: the IHDR chunk libpng requires first. JPEG: the first SOF marker, found the way libjpeg
/// finds markers (bytes between segments, 0xFF fill bytes and 0xFF 0x00 pairs skipped, segments
/// skipped by their length); none before the scan (SOS) or the end means no size.
DeclaredSize declaredSize(const std::vector<std::uint8_t>& data)
{
  static const std::uint8_t kPngSignature[8] = { 0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n' };
  DeclaredSize out;
  const std::size_t n = data.size();
  if (n >= 24 && std::equal(kPngSignature, kPngSignature + 8, data.begin()) &&
      std::equal(data.begin() + 12, data.begin() + 16, "IHDR"))
  {
    out.kind = "PNG";
    out.width = bigEndian(&data[16], 4);
    out.height = bigEndian(&data[20], 4);
    return out;
  }
  if (n < 3 || data[0] != 0xff || data[1] != 0xd8 || data[2] != 0xff)  // OpenCV's JPEG signature
    return out;
  std::size_t i = 2;
  while (i < n)
  {
    while (i < n && data[i] != 0xff)
      ++i;
    while (i < n && data[i] == 0xff)
      ++i;
    if (i >= n)
      break;
    const std::uint8_t marker = data[i++];
    if (marker == 0x00)  // a stuffed 0xFF data byte, not a marker: libjpeg reads on
      continue;
    const bool sof = marker >= 0xc0 && marker <= 0xcf && marker != 0xc4 && marker != 0xc8 && marker != 0xcc;
    if (sof)
    {
      // length (2), precision (1), height (2), width (2)
      if (i + 7 > n)
        break;
      out.kind = "JPEG";
      out.height = bigEndian(&data[i + 3], 2);
      out.width = bigEndian(&data[i + 5], 2);
      return out;
    }
    if (marker == 0xda || marker == 0xd9)  // the scan or the end before any frame header
      break;
    if (marker == 0x01 || (marker >= 0xd0 && marker <= 0xd7))  // no length
      continue;
    if (i + 2 > n)
      break;
    const std::uint32_t length = bigEndian(&data[i], 2);
    if (length < 2)
      break;
    i += length;
  }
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
}  // namespace

// ---------------------------------------------------------------------------------------------
// Images
// ---------------------------------------------------------------------------------------------

ImageConversion imageToCv(const sensor_msgs::Image& msg)
{
  const EncodingInfo* info = supportedEncoding(msg.encoding);
  if (!info)
    return failure(
        concat("unsupported encoding '", msg.encoding, "' (supported: mono8, mono16, bgr8, rgb8, bgra8, rgba8)"));
  if (msg.width == 0 || msg.height == 0)
    return failure(concat("zero-sized image (", msg.width, "x", msg.height, ")"));
  const std::uint64_t row_bytes = static_cast<std::uint64_t>(msg.width) * info->channels * info->bytes_per_channel;
  if (msg.step < row_bytes)
    return failure(concat("row step ", msg.step, " is shorter than a row of ", msg.width, " ", msg.encoding,
                          " pixels (", row_bytes, " bytes)"));
  const std::uint64_t needed = static_cast<std::uint64_t>(msg.step) * msg.height;
  if (msg.data.size() < needed)
    return failure(concat("truncated image: ", msg.data.size(), " bytes of data, step*height = ", needed));
  // sensor_msgs/Image holds exactly step * height bytes; cv_bridge refuses more as well.
  if (msg.data.size() > needed)
    return failure(concat("image data of ", msg.data.size(), " bytes is longer than step*height = ", needed, " (",
                          msg.height, " rows of ", msg.step, " bytes)"));
  try
  {
    // toCvCopy converts colour order; the result owns its pixels. mono16 is read here instead:
    // cv_bridge 1.16 returns a big-endian one as two 8-bit channels.
    ImageConversion out;
    out.image = msg.encoding == enc::MONO16 ? mono16ToGrey(msg) : cv_bridge::toCvCopy(msg, info->target)->image;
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
  // The decoders allocate the whole image their header declares before reading any pixel: a
  // 700-byte JPEG declaring 30000x30000 took 2.7 GB and 11 s. So the size is read from the
  // header and bounded first, which is why only PNG and JPEG (what the compressed transport
  // sends) are decoded.
  const DeclaredSize declared = declaredSize(msg.data);
  if (!declared.kind)
    return failure(concat("compressed image is neither PNG nor JPEG, or declares no size (format '", msg.format, "', ",
                          msg.data.size(), " bytes): only PNG and JPEG are decoded"));
  const std::uint64_t pixels = std::uint64_t{ declared.width } * declared.height;
  if (declared.width == 0 || declared.height == 0 ||
      declared.width > static_cast<std::uint32_t>(omni_topo_slam::Pipeline::kMaxImageSide) ||
      declared.height > static_cast<std::uint32_t>(omni_topo_slam::Pipeline::kMaxImageSide) ||
      pixels > kMaxCompressedPixels)
    return failure(concat(declared.kind, " image of ", msg.data.size(), " bytes declares ", declared.width, "x",
                          declared.height, " pixels: refused before decoding (1 to ",
                          omni_topo_slam::Pipeline::kMaxImageSide, " px per side, at most ", kMaxCompressedPixels,
                          " pixels)"));
  cv::Mat decoded;
  try
  {
    decoded = cv::imdecode(msg.data, cv::IMREAD_UNCHANGED);
  }
  catch (const cv::Exception& e)
  {
    return failure(
        concat("cannot decode compressed image (format '", msg.format, "', ", msg.data.size(), " bytes): ", e.what()));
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

}  // namespace omni_topo_slam_ros
