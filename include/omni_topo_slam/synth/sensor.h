/**
 * @file sensor.h
 * @brief What a world's camera adds to a rendered panorama (World::sensor): signal-dependent
 * shot noise, the vignetting of a stitched multi-camera rig and JPEG compression.
 */
#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

#include "omni_topo_slam/synth/world.h"

namespace omni_topo_slam
{
namespace synth
{
/**
 * @brief Applies `sensor` to a bgr8 panorama in place, in this order:
 *  1. vignetting: each of `cameras` sensors covers W / cameras columns (the first centred
 *     straight ahead); a pixel at relative position e in [-1, 1] across its sensor (e = +-1 at the
 *     seams) and v in [-1, 1] from the horizon row to the top or bottom row is multiplied by
 *     (1 - vignetting * e^2) * (1 - vertical_vignetting * v^2): fixed to the camera, not the world;
 *  2. shot noise: zero-mean Gaussian with sigma = shot_noise * sqrt(level / 255), from a
 *     generator seeded with `seed`;
 *  3. JPEG compression and decompression at `jpeg_quality` (8 x 8 blocks, chroma subsampling).
 * The default SensorModel leaves the image unchanged. Deterministic: the same image, model and
 * seed give the same result.
 * @throws std::invalid_argument for an image that is not CV_8UC3.
 */
void applySensorModel(const SensorModel& sensor, cv::Mat& image, std::uint64_t seed);

}  // namespace synth
}  // namespace omni_topo_slam
