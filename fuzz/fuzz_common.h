/**
 * @file fuzz_common.h
 * @brief What the libFuzzer targets of this folder share: quiet logging, small-image parameters,
 * the byte layout that turns fuzz input into an image, and a check that aborts (libFuzzer
 * reports an abort as a crash, with the input that caused it).
 */
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "omni_topo_slam/core/log.h"
#include "omni_topo_slam/core/params.h"
#include "omni_topo_slam/core/pipeline.h"

namespace omni_topo_slam::fuzz
{
/// A property the fuzz target insists on; a violation is a finding like a crash.
inline void require(bool ok, const char* what)
{
  if (!ok)
  {
    std::fprintf(stderr, "fuzz: property violated: %s\n", what);
    std::abort();
  }
}

/**
 * @brief Set-up shared by the targets: the core warns about odd input (that is its job), which
 * during fuzzing is noise; OpenCV runs its loops on the calling thread (no pool spinning beside
 * the fuzzer, and the same work for the same input).
 */
inline void initialise()
{
  setLogSink([](LogLevel, const std::string&) {});
  cv::setNumThreads(0);
}

/**
 * @brief Parameters for small images: features on the input itself (feature_width 0) or on a
 * slightly larger copy, so one execution stays within tens of milliseconds.
 * @param flags bit 0: wrap off, bit 1: segmentation off, bit 2: features on a 160 px wide copy,
 * bit 3: no contrast equalisation
 */
inline Params smallImageParams(unsigned flags)
{
  Params p;
  p.map.wrap = (flags & 1u) == 0;
  p.segmentation.enabled = (flags & 2u) == 0;
  p.features.width = (flags & 4u) ? 160 : 0;
  p.features.equalize = (flags & 8u) == 0;
  return p;
}

/** @brief An image decoded from fuzz bytes (see imageFromBytes). */
struct FuzzImage
{
  cv::Mat image;
  unsigned param_flags = 0;  ///< for smallImageParams
  int shift = 0;             ///< columns to turn the second frame by
};

/**
 * @brief The image layout shared by fuzz_image and make_fuzz_seeds: 4 header bytes, then pixels.
 *
 *   byte 0, 1  width and height codes: 64 + code % 97 by 64 + code % 33 (all accepted sizes of
 *              64..160 x 64..96); with the "tiny" bit, code % 72 each (0..71: mostly rejected)
 *              and width code 255 gives 16385 columns (too wide)
 *   byte 2     bits 0-2: pixel type (8UC1, 8UC3, 8UC3, 8UC4, 16UC1, 32FC1, 8UC2, 16UC3: the
 *              pipeline takes 8UC1 and 8UC3 only), bit 3: tiny, bits 4-7: parameter flags
 *   byte 3     circular shift of the second frame (columns)
 *   rest       the pixel bytes row by row, repeated to fill the image (zeros if none)
 */
inline FuzzImage imageFromBytes(const std::uint8_t* data, std::size_t size)
{
  static const int kTypes[8] = { CV_8UC1, CV_8UC3, CV_8UC3, CV_8UC4, CV_16UC1, CV_32FC1, CV_8UC2, CV_16UC3 };
  std::uint8_t header[4] = { 0, 0, 1, 0 };
  std::memcpy(header, data, std::min<std::size_t>(size, 4));
  const std::uint8_t* pixels = size > 4 ? data + 4 : nullptr;
  const std::size_t num_pixel_bytes = size > 4 ? size - 4 : 0;

  const bool tiny = (header[2] & 8u) != 0;
  int width = 64 + header[0] % 97;
  int height = 64 + header[1] % 33;
  if (tiny)
  {
    width = header[0] == 255 ? 16385 : header[0] % 72;
    height = header[1] % 72;
  }
  FuzzImage out;
  out.param_flags = header[2] >> 4;
  out.shift = header[3];
  if (width == 0 || height == 0)
    return out;  // an empty image
  out.image.create(height, width, kTypes[header[2] & 7u]);
  // Fill row by row (the Mat is continuous); a float image gets whatever the bytes say, NaN too.
  const std::size_t total = out.image.total() * out.image.elemSize();
  auto* dst = out.image.ptr<std::uint8_t>();
  if (num_pixel_bytes == 0)
    std::memset(dst, 0, total);
  for (std::size_t done = 0; num_pixel_bytes > 0 && done < total; done += num_pixel_bytes)
    std::memcpy(dst + done, pixels, std::min(num_pixel_bytes, total - done));
  return out;
}

/// The inverse of imageFromBytes for an accepted-size image (make_fuzz_seeds).
inline std::string bytesFromImage(const cv::Mat& image, unsigned param_flags, int shift)
{
  std::string out(4, '\0');
  out[0] = static_cast<char>(image.cols - 64);
  out[1] = static_cast<char>(image.rows - 64);
  const int type_code = image.type() == CV_8UC1 ? 0 : image.type() == CV_8UC3 ? 1 : image.type() == CV_8UC4 ? 3 : 4;
  out[2] = static_cast<char>(type_code | (param_flags << 4));
  out[3] = static_cast<char>(shift);
  const cv::Mat continuous = image.isContinuous() ? image : image.clone();
  out.append(reinterpret_cast<const char*>(continuous.data), continuous.total() * continuous.elemSize());
  return out;
}

/**
 * @brief An image's first frame: process() accepts exactly what checkImage() accepted (`problem`,
 * computed by the caller before) and rejects with the same reason. Returns the result.
 */
inline FrameResult processFirst(Pipeline& pipeline, const cv::Mat& image, const std::optional<std::string>& problem)
{
  const FrameResult first = pipeline.process(FrameInput{ image, 100.0, 0, std::nullopt });
  require(first.accepted == !problem.has_value(), "process() accepts exactly what checkImage() accepts");
  if (problem)
    require(first.error == *problem, "process() rejects with checkImage()'s reason");
  return first;
}

/**
 * @brief After an accepted first frame: `second` (a copy of it, perhaps turned) is accepted with
 * C in [0, 1], and a query with `query` answers or says why not.
 */
inline void processSecondAndQuery(Pipeline& pipeline, const cv::Mat& second, const cv::Mat& query)
{
  const FrameResult result = pipeline.process(FrameInput{ second, 100.2, 1, std::nullopt });
  require(result.accepted, "a copy of an accepted frame is accepted");
  require(result.record.similarity >= 0.0 && result.record.similarity <= 1.0 + 1e-9, "C in [0, 1]");
  const QueryResult answer = pipeline.query(query, 3);
  require(answer.ok || !answer.error.empty(), "a failed query says why");
}

}  // namespace omni_topo_slam::fuzz
