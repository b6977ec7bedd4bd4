/**
 * @file ros_image_bytes.h
 * @brief The message layout shared by fuzz_ros_image and make_fuzz_seeds: fuzz bytes <->
 * sensor_msgs/Image or sensor_msgs/CompressedImage, every field arbitrary.
 *
 *   byte 0       bit 0: 0 raw Image, 1 CompressedImage; bits 4-7: parameter flags
 *                (fuzz_common.h, smallImageParams)
 *   byte 1       encoding (raw) or format (compressed): a code below the size of the list of
 *                kRawEncodings / kCompressedFormats picks one; any other code c takes the next
 *                c - size bytes after the header as the string (arbitrary text)
 *   raw only:
 *   bytes 2-13   width, height, step: uint32 little-endian each
 *   byte 14      is_bigendian (any value)
 *   bytes 15-18  the length of data: uint32 little-endian, modulo kMaxRawData + 1
 *   rest         the data bytes, repeated to fill that length (zeros if none)
 *   compressed:
 *   rest         the data, exactly
 * A missing header byte reads as 0.
 */
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>

namespace omni_topo_slam::fuzz
{
/// Raw encodings by code: the six the node takes first, then some it refuses.
inline const std::vector<std::string> kRawEncodings = {
  "mono8", "mono16", "bgr8",        "rgb8",   "bgra8", "rgba8", "32FC1",
  "16UC1", "8UC3",   "bayer_rggb8", "yuv422", "rgb16", "MONO8", "",
};
/// Compressed formats by code (the node decodes any data whatever the format says).
inline const std::vector<std::string> kCompressedFormats = {
  "png", "jpeg", "jpg", "", "bmp", "bgr8; jpeg compressed bgr8", "mono8; png compressed",
};
/// Upper bound of the raw data length (bytes): a 512x512 BGR image takes 768 KiB.
constexpr std::uint32_t kMaxRawData = 1u << 20;
constexpr std::size_t kRawHeaderSize = 19;
constexpr std::size_t kCompressedHeaderSize = 2;

/** @brief A message decoded from fuzz bytes: one of the two, per `compressed`. */
struct FuzzMessage
{
  bool compressed = false;
  unsigned param_flags = 0;
  sensor_msgs::Image raw;
  sensor_msgs::CompressedImage packed;
};

namespace detail
{
inline std::uint32_t readU32(const std::uint8_t* p)
{
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
         static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}

inline void writeU32(std::string& out, std::uint32_t v)
{
  for (int i = 0; i < 4; ++i)
    out.push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
}

/// The string of `code` from `names`, or the next bytes of the body (advancing `body`).
inline std::string pickString(std::uint8_t code, const std::vector<std::string>& names, const std::uint8_t*& body,
                              std::size_t& body_size)
{
  if (code < names.size())
    return names[code];
  const std::size_t n = std::min<std::size_t>(code - names.size(), body_size);
  std::string s(reinterpret_cast<const char*>(body), n);
  body += n;
  body_size -= n;
  return s;
}

/// The code of a name in `names`; a name not listed is written into the body (at most 255 - size bytes).
inline std::uint8_t codeOf(const std::string& name, const std::vector<std::string>& names, std::string& body_prefix)
{
  const auto it = std::find(names.begin(), names.end(), name);
  if (it != names.end())
    return static_cast<std::uint8_t>(it - names.begin());
  const std::string s = name.substr(0, 255 - names.size());
  body_prefix = s;
  return static_cast<std::uint8_t>(names.size() + s.size());
}
}  // namespace detail

inline FuzzMessage messageFromBytes(const std::uint8_t* data, std::size_t size)
{
  std::uint8_t header[kRawHeaderSize] = {};
  const std::uint8_t first = size > 0 ? data[0] : 0;
  FuzzMessage out;
  out.compressed = (first & 1u) != 0;
  out.param_flags = first >> 4;
  const std::size_t header_size = out.compressed ? kCompressedHeaderSize : kRawHeaderSize;
  std::memcpy(header, data, std::min(size, header_size));
  const std::uint8_t* body = size > header_size ? data + header_size : nullptr;
  std::size_t body_size = size > header_size ? size - header_size : 0;

  if (out.compressed)
  {
    out.packed.format = detail::pickString(header[1], kCompressedFormats, body, body_size);
    if (body_size > 0)
      out.packed.data.assign(body, body + body_size);
    return out;
  }
  sensor_msgs::Image& msg = out.raw;
  msg.encoding = detail::pickString(header[1], kRawEncodings, body, body_size);
  msg.width = detail::readU32(header + 2);
  msg.height = detail::readU32(header + 6);
  msg.step = detail::readU32(header + 10);
  msg.is_bigendian = header[14];
  const std::size_t length = detail::readU32(header + 15) % (kMaxRawData + 1);
  msg.data.assign(length, 0);
  for (std::size_t done = 0; body_size > 0 && done < length; done += body_size)
    std::memcpy(msg.data.data() + done, body, std::min(body_size, length - done));
  return out;
}

/// The inverse of messageFromBytes for a raw message (make_fuzz_seeds).
inline std::string bytesFromMessage(const sensor_msgs::Image& msg, unsigned param_flags)
{
  std::string body;
  const std::uint8_t code = detail::codeOf(msg.encoding, kRawEncodings, body);
  std::string out;
  out.push_back(static_cast<char>(param_flags << 4));
  out.push_back(static_cast<char>(code));
  detail::writeU32(out, msg.width);
  detail::writeU32(out, msg.height);
  detail::writeU32(out, msg.step);
  out.push_back(static_cast<char>(msg.is_bigendian));
  detail::writeU32(out, static_cast<std::uint32_t>(msg.data.size()));
  out += body;
  out.append(reinterpret_cast<const char*>(msg.data.data()), msg.data.size());
  return out;
}

/// The inverse of messageFromBytes for a compressed message (make_fuzz_seeds).
inline std::string bytesFromMessage(const sensor_msgs::CompressedImage& msg, unsigned param_flags)
{
  std::string body;
  const std::uint8_t code = detail::codeOf(msg.format, kCompressedFormats, body);
  std::string out;
  out.push_back(static_cast<char>(1u | param_flags << 4));
  out.push_back(static_cast<char>(code));
  out += body;
  out.append(reinterpret_cast<const char*>(msg.data.data()), msg.data.size());
  return out;
}

}  // namespace omni_topo_slam::fuzz
