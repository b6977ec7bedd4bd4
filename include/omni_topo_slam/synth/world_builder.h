/**
 * @file world_builder.h
 * @brief Helpers the world definitions (campus_world.cpp, corridors_world.cpp, museum_world.cpp) share: adding
 * walls, boxes, sprites and walkers, independent seeded random streams, and the ground raster.
 * Not needed by users of the synthetic data, who call buildWorld().
 */
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "omni_topo_slam/synth/texture.h"
#include "omni_topo_slam/synth/world.h"

namespace omni_topo_slam
{
namespace synth
{
/** @brief Incrementally fills a World. */
class WorldBuilder
{
public:
  /** @param detail texture resolution factor in (0, 1]. */
  WorldBuilder(World& world, const PhotoLibrary& photos, std::uint64_t seed, double detail);

  World& world() { return world_; }
  const PhotoLibrary& photos() const { return photos_; }
  double detail() const { return detail_; }

  /**
   * @brief A random stream for one purpose ("trees", "hall facade", ...): the same seed and
   * purpose always give the same numbers, whatever else was drawn before.
   */
  cv::RNG rng(const std::string& purpose) const;

  /** @brief Texels per metre for a nominal (detail = 1) resolution. */
  double ppm(double nominal) const { return nominal * detail_; }

  /** @brief Adds a texture (see Texture's constructor) and returns its index. */
  int addTexture(const cv::Mat& image, double px_per_metre, bool wrap_u, bool wrap_v);

  /** @brief Adds the wall a -> b (front: a on the left) over [z0, z1]. */
  void wall(const cv::Point2d& a, const cv::Point2d& b, double z0, double z1, int texture, double u0 = 0.0,
            bool sunlit = true);

  /**
   * @brief Adds the walls of a closed polygon listed counter-clockwise (fronts face outwards;
   * list it clockwise for fronts facing inwards), one texture per side (u restarts per side).
   */
  void polygon(const std::vector<cv::Point2d>& corners, double z0, double z1, const std::vector<int>& side_textures,
               bool sunlit = true);

  /** @brief A static camera-facing sprite standing at p. */
  void sprite(const cv::Point2d& p, double width, double height, int texture);
  /** @brief A walker pacing p0 <-> p1 at `speed` m/s, `phase` metres along at time 0. */
  void walker(const cv::Point2d& p0, const cv::Point2d& p1, double speed, double phase, double width, double height,
              int texture);

  /**
   * @brief Adds copies of the walls added since `first_wall` rotated by 180 degrees about
   * `centre` (same textures): the same facade layout seen from the mirrored poses.
   */
  void rotatedCopy(std::size_t first_wall, const cv::Point2d& centre);

  /**
   * @brief Adds copies of the walls added since `first_wall` moved by `offset` (same textures,
   * same u): the same layout seen from poses moved by the same offset, heading the same way.
   */
  void translatedCopy(std::size_t first_wall, const cv::Point2d& offset);

  /**
   * @brief Allocates the ground raster covering `area` with cells of `cell` metres, filled with
   * `fill` (a material id); materials are then painted with the helpers below.
   */
  void initGround(const cv::Rect2d& area, double cell, int fill);
  /** @brief Registers a ground material (a tiling texture) and returns its id. */
  int addGroundMaterial(int texture);
  /** @brief Paints a thick polyline of material `m` (width in metres). */
  void groundPolyline(const std::vector<cv::Point2d>& pts, bool closed, double width, int m);
  /** @brief Paints a filled polygon of material `m`. */
  void groundPolygon(const std::vector<cv::Point2d>& pts, int m);
  /** @brief Paints an axis-aligned rectangle of material `m`. */
  void groundRect(const cv::Rect2d& r, int m);

private:
  cv::Point toCell(const cv::Point2d& p) const;

  World& world_;
  const PhotoLibrary& photos_;
  std::uint64_t seed_;
  double detail_;
};

/** @brief SplitMix64 finaliser: mixes 64 bits into 64 well-distributed bits. */
std::uint64_t mixSeed(std::uint64_t x);

}  // namespace synth
}  // namespace omni_topo_slam
