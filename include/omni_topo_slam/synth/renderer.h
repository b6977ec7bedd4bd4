/**
 * @file renderer.h
 * @brief Renders 360-degree cylindrical panoramas of a synthetic World by casting one ray per
 * image column (2.5D ray casting: vertical walls and sprites, horizontal ground and ceilings).
 *
 * ## Camera model
 * The camera sits on the robot's vertical axis, `World::camera_height` above the ground, and
 * looks all around. For an image of W x H pixels:
 *  - **Columns** map to azimuth relative to the robot heading, counter-clockwise positive:
 *    `alpha(x) = pi - 2*pi*(x + 0.5) / W`, for x in [0, W). The image centre (between columns
 *    W/2 - 1 and W/2) looks straight ahead, column W/4 - 1/2 to the left (+90 deg), 3W/4 - 1/2 to
 *    the right (-90 deg), and columns 0 and W - 1 both look backwards: the image wraps at W.
 *    The world azimuth of column x is `yaw + alpha(x)`.
 *  - **Rows** follow a cylindrical projection with focal length f = W / (2*pi) px (square
 *    pixels): the ray through row y rises with `tan(elevation) = (H/2 - (y + 0.5)) / f`; the
 *    horizon lies at H/2. A point at horizontal distance d and height z appears at row
 *    `y = H/2 - f * (z - camera_height) / d - 0.5`. Vertical field of view:
 *    2 * atan(H / (2 f)) (about 87 deg for 2048 x 618).
 *  - Hence a pure yaw rotation by dyaw is a circular column shift by W * dyaw / (2*pi); with W
 *    even, yaw + pi is exactly the shift by W/2 (identical samples, not just approximately).
 *
 * ## Photometry
 * Each surface shows its texture (bilinear, from the mip level matching the pixel footprint),
 * times a sun term on outdoor facades (`Lighting::sun_strength`), faded towards the haze colour
 * with distance outdoors. Then the whole image goes through the lighting transfer
 * `out = 255 * min(1, gain * cast_c * in / 255) ^ gamma` per channel c, and finally zero-mean
 * Gaussian sensor noise of `RenderFlags::noise_sigma` grey levels, from a seeded generator, is
 * added. Everything is deterministic: the same inputs give bit-identical images (columns are
 * rendered independently, so multi-threading does not change the result).
 */
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "omni_topo_slam/core/types.h"
#include "omni_topo_slam/synth/world.h"

namespace omni_topo_slam
{
namespace synth
{
/** @brief Illumination of one traversal (lap). Lap 0 uses the defaults. */
struct Lighting
{
  double gain = 1.0;                ///< overall exposure factor
  double gamma = 1.0;               ///< tone curve exponent (> 1 darkens mid-tones)
  cv::Vec3d cast{ 1.0, 1.0, 1.0 };  ///< per-channel B, G, R multipliers (colour cast)
  double sun_azimuth = 0.9;         ///< map azimuth the sunlight comes from (rad)
  double sun_strength = 0.3;        ///< how much darker facades facing away from the sun are (0..1)
};

/** @brief Per-render switches. */
struct RenderFlags
{
  bool occluders = true;         ///< draw the moving occluders (walking people)
  double noise_sigma = 0.0;      ///< Gaussian sensor noise (grey levels), 0 = none
  std::uint64_t noise_seed = 0;  ///< seeds the noise generator
};

/** @brief Casts panoramas of a World (see the camera model in the file comment). */
class PanoramaRenderer
{
public:
  /**
   * @param width image width W (px), >= 16 and even.
   * @param height image height H (px), >= 8.
   * @throws std::invalid_argument naming `width` or `height` and its range.
   */
  PanoramaRenderer(int width, int height);

  int width() const { return width_; }
  int height() const { return height_; }
  /** @brief f = W / (2 pi), in pixels. */
  double focal() const { return focal_; }
  /** @brief Azimuth relative to the heading of (fractional) column x: pi - 2 pi (x + 0.5) / W. */
  double azimuthOfColumn(double x) const;
  /** @brief The (fractional) column that looks at relative azimuth alpha, in [0, W). */
  double columnOfAzimuth(double alpha) const;
  /** @brief tan(elevation) of the ray through (fractional) row y. */
  double tanElevationOfRow(double y) const;

  /**
   * @brief Renders the panorama seen from `pose` at `time` seconds (which places the walkers).
   * @return CV_8UC3 (bgr8) image of height() x width().
   */
  cv::Mat render(const World& world, const Pose2D& pose, double time, const Lighting& lighting,
                 const RenderFlags& flags) const;

private:
  int width_;
  int height_;
  double focal_;
  std::vector<double> column_azimuth_;  ///< alpha(x) per column
  std::vector<double> row_tan_;         ///< tan(elevation) per row
};

}  // namespace synth
}  // namespace omni_topo_slam
