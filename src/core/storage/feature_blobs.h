/**
 * @file feature_blobs.h
 * @brief The BLOB format of the features table, private to src/core/storage: little-endian
 * arrays, independent of the host's byte order (the schema at the top of map_store.cpp).
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "omni_topo_slam/core/types.h"

namespace omni_topo_slam::storage
{
/// SIFT descriptor length.
constexpr int kDescriptorLength = 128;
/// Bytes per stored descriptor value: uint8 (lossless for OpenCV's SIFT) or float32.
constexpr int kDescriptorBytesUint8 = 1;
constexpr int kDescriptorBytesFloat32 = 4;
/// Values per stored keypoint (x, y, size).
constexpr int kKeypointValues = 3;

/** @brief The BLOB columns of one features row, to write. */
struct EncodedFeatures
{
  std::vector<unsigned char> keypoints;
  std::vector<unsigned char> regions;
  std::vector<unsigned char> descriptors;
  int descriptor_bytes = kDescriptorBytesUint8;
};

/**
 * @brief The BLOBs of a feature set: keypoints as float32 x, y, size; regions as int32;
 * descriptors as uint8 when every value is an integer in 0..255, else float32 verbatim.
 * @throws std::invalid_argument if keypoints, regions and descriptors differ in size, or the
 * descriptors are not N x 128 CV_32F
 */
EncodedFeatures encodeFeatures(const FeatureSet& set);

/** @brief The BLOB columns of one features row as read (the bytes valid while the row is). */
struct FeatureBlobs
{
  std::int64_t count = 0;             ///< the row's `count`
  std::int64_t descriptor_bytes = 0;  ///< the row's `descriptor_bytes`
  const unsigned char* keypoints = nullptr;
  std::size_t keypoints_size = 0;
  const unsigned char* regions = nullptr;
  std::size_t regions_size = 0;
  const unsigned char* descriptors = nullptr;
  std::size_t descriptors_size = 0;
};

/**
 * @brief Whether the BLOBs hold exactly `count` features of a known descriptor width (a row
 * that does not comes from a foreign or damaged file).
 */
bool consistent(const FeatureBlobs& blobs);

/**
 * @brief Decodes keypoints, regions and descriptors (N x 128 CV_32F) into `set`; the image size
 * is the caller's. Needs consistent(blobs).
 */
void decodeFeatures(const FeatureBlobs& blobs, FeatureSet& set);

}  // namespace omni_topo_slam::storage
