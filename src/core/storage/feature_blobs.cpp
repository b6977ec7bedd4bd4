#include "feature_blobs.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "omni_topo_slam/core/log.h"

namespace omni_topo_slam::storage
{
namespace
{
// Little-endian arrays, independent of the host's byte order.
bool hostIsLittleEndian()
{
  const std::uint16_t one = 1;
  unsigned char first = 0;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

template <class T>
void putLittleEndian(const T* values, std::size_t n, unsigned char* out)
{
  if (n == 0)
    return;
  std::memcpy(out, values, n * sizeof(T));
  if (!hostIsLittleEndian())
  {
    for (std::size_t i = 0; i < n; ++i)
      std::reverse(out + i * sizeof(T), out + (i + 1) * sizeof(T));
  }
}

template <class T>
void getLittleEndian(const unsigned char* in, std::size_t n, T* values)
{
  if (n == 0)
    return;
  std::memcpy(values, in, n * sizeof(T));
  if (!hostIsLittleEndian())
  {
    auto* bytes = reinterpret_cast<unsigned char*>(values);
    for (std::size_t i = 0; i < n; ++i)
      std::reverse(bytes + i * sizeof(T), bytes + (i + 1) * sizeof(T));
  }
}

}  // namespace

EncodedFeatures encodeFeatures(const FeatureSet& set)
{
  const std::size_t n = set.size();
  if (set.regions.size() != n || static_cast<std::size_t>(set.descriptors.rows) != n)
    throw std::invalid_argument("MapStore: keypoints, regions and descriptors differ in size");
  if (n > 0 && (set.descriptors.type() != CV_32F || set.descriptors.cols != kDescriptorLength))
    throw std::invalid_argument(concat("MapStore: descriptors must be N x ", kDescriptorLength, " CV_32F"));
  EncodedFeatures out;

  std::vector<float> points(n * kKeypointValues);
  for (std::size_t i = 0; i < n; ++i)
  {
    points[kKeypointValues * i] = set.keypoints[i].pt.x;
    points[kKeypointValues * i + 1] = set.keypoints[i].pt.y;
    points[kKeypointValues * i + 2] = set.keypoints[i].size;
  }
  out.keypoints.resize(points.size() * sizeof(float));
  putLittleEndian(points.data(), points.size(), out.keypoints.data());

  std::vector<std::int32_t> regions(set.regions.begin(), set.regions.end());
  out.regions.resize(regions.size() * sizeof(std::int32_t));
  putLittleEndian(regions.data(), regions.size(), out.regions.data());

  // uint8 when that is lossless: every value an integer in 0..255 (OpenCV's SIFT scales by 512
  // and saturate_casts to uchar before storing floats). Otherwise float32, verbatim.
  const std::size_t values = n * kDescriptorLength;
  out.descriptor_bytes = kDescriptorBytesUint8;
  out.descriptors.resize(values);
  if (n == 0)
    return out;
  const cv::Mat descriptors = set.descriptors.isContinuous() ? set.descriptors : set.descriptors.clone();
  cv::Mat bytes(static_cast<int>(n), kDescriptorLength, CV_8U, out.descriptors.data());
  descriptors.convertTo(bytes, CV_8U);  // rounds and saturates, into out.descriptors
  cv::Mat back;
  bytes.convertTo(back, CV_32F);
  if (cv::countNonZero(descriptors != back) == 0)  // NaN compares unequal: stays float
    return out;
  out.descriptor_bytes = kDescriptorBytesFloat32;
  out.descriptors.resize(values * sizeof(float));
  putLittleEndian(descriptors.ptr<float>(), values, out.descriptors.data());
  return out;
}

bool consistent(const FeatureBlobs& b)
{
  const auto n = static_cast<std::size_t>(std::max<std::int64_t>(b.count, 0));
  return b.count >= 0 &&
         (b.descriptor_bytes == kDescriptorBytesUint8 || b.descriptor_bytes == kDescriptorBytesFloat32) &&
         b.keypoints_size == n * kKeypointValues * sizeof(float) && b.regions_size == n * sizeof(std::int32_t) &&
         b.descriptors_size == n * kDescriptorLength * static_cast<std::size_t>(b.descriptor_bytes) &&
         n <= static_cast<std::size_t>(std::numeric_limits<int>::max());
}

void decodeFeatures(const FeatureBlobs& b, FeatureSet& set)
{
  const auto n = static_cast<std::size_t>(b.count);
  std::vector<float> points(n * kKeypointValues);
  getLittleEndian(b.keypoints, points.size(), points.data());
  set.keypoints.clear();
  set.keypoints.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
    set.keypoints.emplace_back(points[kKeypointValues * i], points[kKeypointValues * i + 1],
                               points[kKeypointValues * i + 2]);
  std::vector<std::int32_t> regions(n);
  getLittleEndian(b.regions, n, regions.data());
  set.regions.assign(regions.begin(), regions.end());
  set.descriptors = cv::Mat(static_cast<int>(n), kDescriptorLength, CV_32F);
  if (b.descriptor_bytes == kDescriptorBytesUint8)
  {
    if (n > 0)
      cv::Mat(static_cast<int>(n), kDescriptorLength, CV_8U, const_cast<unsigned char*>(b.descriptors))
          .convertTo(set.descriptors, CV_32F);
  }
  else
  {
    getLittleEndian(b.descriptors, n * kDescriptorLength, set.descriptors.ptr<float>());
  }
}

}  // namespace omni_topo_slam::storage
