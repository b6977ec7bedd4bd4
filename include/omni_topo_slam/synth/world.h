/**
 * @file world.h
 * @brief The 2.5D synthetic worlds: vertical textured walls, camera-facing sprites (trees, lamp
 * posts, walking people), a textured ground, ceilings, a sky, and the closed route through them.
 *
 * Coordinates: the map frame, x east, y north, z up, metres; yaw counter-clockwise from +x.
 * Everything is deterministic given the world name, the seed and the detail level.
 *
 * Worlds (see worldNames()):
 *  - `campus`: a ~220 m loop road (rounded 80 x 36 m rectangle) between a central block
 *    (library, laboratory, a courtyard with trees) and an outer ring of buildings, lawns, a car
 *    park and lamp posts. The east side runs through a 20 m dark underpass (the tunnel). Two
 *    identical halls of residence stand on opposite sides (perceptual aliasing). People walk on
 *    the pavements and over a zebra crossing. Camera 1.2 m above the ground, 1.5 m/s.
 *  - `corridors`: a ~118 m indoor corridor loop (2.4 m wide, rounded 44 x 16 m rectangle) around
 *    a block of rooms: painted walls with doors, posters, notice boards, windows to the outside,
 *    a tiled floor and a ceiling with light panels. The east corridor has its lights off (the
 *    dark stretch); the middles of the south and north corridors are identical (aliasing).
 *    Camera 1.0 m above the floor, 1.0 m/s.
 *  - `museum`: a ~151 m figure of eight through a museum, built another way than the two above:
 *    an open atrium (14 x 14 m, a glazed roof 7 m up) where the route crosses itself at right
 *    angles once per lap; from it a plain service corridor (bare painted walls and ceiling, the
 *    low-texture stretch) to a gallery of framed pictures that bends by 45 degrees into a north
 *    gallery; back through a narrow plain corridor (walls 1.1 m away) to a south gallery, a
 *    gallery with its lights off (the dark stretch) and a corridor with windows. An 11 m section of
 *    the north gallery is repeated, translated, in the south gallery (aliasing, passed in the same
 *    direction). Photographs from lomiri-wallpapers-16.04, not mate-backgrounds. Visitors walk
 *    through the atrium and the galleries. Its sensor differs too (see SensorModel): shot noise,
 *    five-camera vignetting and JPEG compression. Camera 1.5 m above the floor, 1.2 m/s.
 */
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "omni_topo_slam/core/types.h"
#include "omni_topo_slam/synth/route.h"
#include "omni_topo_slam/synth/texture.h"

namespace omni_topo_slam
{
namespace synth
{
/// Where campus and corridors find their photographs (Debian package mate-backgrounds).
constexpr const char* kDefaultTextureDir = "/usr/share/backgrounds/mate";

/**
 * @brief A vertical textured rectangle standing on the segment a -> b between heights z0 and z1.
 *
 * Seen from the front, a is on the left and b on the right; the front normal is (b - a) turned
 * clockwise by 90 degrees. The texture's bottom row is at z = 0 and its u axis runs from a to b,
 * starting at `u0` metres; the back side shows the same texels (mirrored).
 */
struct WallSegment
{
  cv::Point2d a;
  cv::Point2d b;
  double z0 = 0.0;     ///< bottom (m)
  double z1 = 3.0;     ///< top (m)
  int texture = -1;    ///< index into World::textures
  double u0 = 0.0;     ///< texture u at a (m)
  bool sunlit = true;  ///< shaded by the sun direction (outdoor facades)
};

/**
 * @brief A vertical sprite that always faces the camera (a cylinder impostor): trees, posts,
 * people. Static when p0 == p1, otherwise it walks back and forth between p0 and p1.
 */
struct Billboard
{
  cv::Point2d p0;
  cv::Point2d p1;
  double speed = 0.0;   ///< m/s along the path
  double phase = 0.0;   ///< distance already walked at time 0 (m)
  double width = 1.0;   ///< m
  double z0 = 0.0;      ///< bottom (m)
  double z1 = 2.0;      ///< top (m)
  int texture = -1;     ///< BGRA texture, its width spans `width`, its height z0..z1
  bool moving = false;  ///< a moving occluder (RenderFlags::occluders switches these off)

  /** @brief Position at `time` seconds (ping-pong along p0 -> p1). */
  cv::Point2d positionAt(double time) const;
};

/** @brief A horizontal ceiling over an axis-aligned rectangle; texture tiled in map metres. */
struct CeilingRegion
{
  cv::Rect2d rect;         ///< x, y, width, height in map metres
  double height = 3.0;     ///< z of the ceiling (m)
  int texture = -1;        ///< tiling texture; u along x (or y with swap_axes), v along the other
  bool swap_axes = false;  ///< lay the texture's u axis along map y
  cv::Point2d origin;      ///< map point of texture coordinate (0, 0)
};

/** @brief The ground: a raster of material ids, each material a tiling texture in map metres. */
struct GroundLayer
{
  cv::Mat material;           ///< CV_8U material id per cell; row 0 is the smallest y
  cv::Point2d origin;         ///< map coordinates of the corner of cell (0, 0)
  double cell = 0.05;         ///< cell side (m)
  std::vector<int> textures;  ///< material id -> index into World::textures
  int outside_material = 0;   ///< material beyond the raster

  /** @brief Material id of cell (column c, row r); outside_material beyond the raster. */
  int cellMaterial(int c, int r) const
  {
    if (c < 0 || r < 0 || c >= material.cols || r >= material.rows)
      return outside_material;
    return material.at<uchar>(r, c);
  }
  /** @brief Material id at a map point (nearest cell). */
  int materialAt(double x, double y) const
  {
    return cellMaterial(static_cast<int>(std::floor((x - origin.x) / cell)),
                        static_cast<int>(std::floor((y - origin.y) / cell)));
  }
};

/** @brief Two robot poses from which the same facade is seen the same way (aliasing). */
struct AliasPair
{
  Pose2D a;
  Pose2D b;
  std::string what;  ///< e.g. "twin halls of residence"
};

/**
 * @brief What a world's camera does to each frame after rendering (SyntheticSequence::renderFrame
 * applies it; see applySensorModel() in sensor.h). The defaults change nothing.
 */
struct SensorModel
{
  double shot_noise = 0.0;           ///< photon noise: sigma (grey levels) at white, scaling with sqrt(level)
  int cameras = 0;                   ///< cameras around the rig whose images are stitched; 0 = no vignetting
  double vignetting = 0.0;           ///< relative darkening at the seams between cameras (0..1)
  double vertical_vignetting = 0.0;  ///< relative darkening at the top and bottom rows (0..1)
  int jpeg_quality = 0;              ///< JPEG-compress each frame at this quality (1..100); 0 = off
};

/** @brief Everything the renderer needs to draw a world, plus facts the tests rely on. */
struct World
{
  std::string name;
  bool outdoor = true;
  double camera_height = 1.2;       ///< m above the ground
  double nominal_speed = 1.5;       ///< m/s the robot drives
  double max_lateral_offset = 0.7;  ///< largest offset from the route the trajectory uses (m)
  Route route;

  std::vector<Texture> textures;
  std::vector<WallSegment> walls;
  std::vector<Billboard> billboards;
  std::vector<CeilingRegion> ceilings;
  GroundLayer ground;
  int sky_texture = -1;                          ///< -1: no sky (indoors); u = azimuth, v = 90 deg - elevation
  cv::Vec3f haze_colour{ 215.f, 205.f, 195.f };  ///< BGR the far distance fades to
  double haze_distance = 0.0;                    ///< e-folding distance of the haze (m), 0 = none

  std::vector<std::pair<double, double>> dark_stretches;   ///< route arc-length intervals (m)
  std::vector<std::pair<double, double>> plain_stretches;  ///< low-texture intervals (m): bare walls
  std::vector<AliasPair> alias_pairs;
  SensorModel sensor;  ///< what the camera adds to each frame

  /** @brief Appends a texture and returns its index. */
  int addTexture(Texture texture)
  {
    textures.push_back(std::move(texture));
    return static_cast<int>(textures.size()) - 1;
  }
};

/** @brief The names buildWorld() accepts, for --help texts: {"campus", "corridors", "museum"}. */
const std::vector<std::string>& worldNames();

/**
 * @brief Where a world's photographs come from by default: every photo of mate-backgrounds for
 * campus and corridors, fourteen listed photographs of lomiri-wallpapers-16.04 for the museum.
 * @throws std::invalid_argument for an unknown name.
 */
PhotoPackage worldPhotos(const std::string& name);

/**
 * @brief Builds a world.
 * @param name one of worldNames().
 * @param seed varies the details (tree positions, colours, posters, window blinds, parked cars,
 * walkers), not the road layout.
 * @param detail texture resolution factor in (0, 1]: 1 suits 2048-px panoramas; smaller values
 * build coarser textures faster for small images.
 * @param photos the photographs to texture with.
 * @throws std::invalid_argument for an unknown name (listing the known ones) or a bad detail.
 */
World buildWorld(const std::string& name, std::uint64_t seed, double detail, const PhotoLibrary& photos);

}  // namespace synth
}  // namespace omni_topo_slam
