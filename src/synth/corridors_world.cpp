/**
 * The indoor `corridors` world: a 2.4 m wide corridor loop around a block of rooms (see
 * world.h). The centre line is the rounded rectangle (0, 0)-(44, 16) with r = 1.2 m, so the
 * walls stand 1.2 m either side of it: the room block is [1.2, 42.8] x [1.2, 14.8] and the outer
 * walls enclose [-1.2, 45.2] x [-1.2, 17.2]. The east corridor has its lights off; the middle
 * 16 m of the south corridor and of the north corridor are identical (half-turn symmetric about
 * the block centre (22, 8)).
 */
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "omni_topo_slam/synth/paint.h"
#include "omni_topo_slam/synth/world_builder.h"

namespace omni_topo_slam
{
namespace synth
{
namespace
{
const cv::Point2d kRouteMin(0.0, 0.0);
const cv::Point2d kRouteMax(44.0, 16.0);
constexpr double kCornerRadius = 1.2;
constexpr double kHalfWidth = 1.2;   // corridor half width (m)
constexpr double kWallHeight = 2.7;  // floor to ceiling (m)
constexpr double kCameraHeight = 1.0;
constexpr double kSpeed = 1.0;
constexpr double kTwinU0 = 14.0;  // x range of the identical sections
constexpr double kTwinU1 = 30.0;
const cv::Point2d kTwinCentre(22.0, 8.0);
constexpr double kLintelZ = 2.15;  // underside of the fire-door lintels

constexpr double kWallPpm = 100.0;
constexpr double kFloorPpm = 100.0;
constexpr double kPersonPpm = 120.0;

/** The colour scheme of one corridor. */
struct Scheme
{
  cv::Scalar wall;
  cv::Scalar dado;
  cv::Scalar skirting{ 55, 55, 58 };
  cv::Scalar rail{ 70, 110, 150 };
};

/** Which items a wall may carry. */
enum class WallKind
{
  Inner,  ///< room side: doors, posters, notice boards
  Outer,  ///< facade side: windows, posters, the odd door
  Dark    ///< lights off: bare, two closed doors
};

const char* kPosterPhotos[] = { "YellowFlower", "LadyBird", "TwoWings", "Dune",
                                "FreshFlower",  "Aqua",     "Garden",   "RainDrops" };
const char* kCaptions[] = { "SEMINAR 14:00", "OPEN DAY",  "ROBOTICS TALK", "CHOIR",        "EXAM TIMETABLE",
                            "SAFETY FIRST",  "JOBS FAIR", "LIBRARY HOURS", "QUIET PLEASE", "SPRING BALL" };
constexpr int kViewCount = 3;

/**
 * What a window shows: sky, a tree line and a lawn, composed from photos (the tree line's
 * height varies with the seed).
 */
cv::Mat outdoorView(const PhotoLibrary& photos, cv::RNG& rng)
{
  constexpr int kW = 400;
  constexpr int kH = 300;
  constexpr double kTreeScale = 0.5;  // m of view per metre of canvas: finer foliage = farther trees
  paint::Canvas c(4.0, 3.0, 100.0, cv::Scalar(215, 190, 160));
  c.photo(0.0, 1.4, 4.0, 3.0, photos.get("Storm"), cv::Rect2d(rng.uniform(0.0, 0.5), 0.0, 0.5, 0.35));
  cv::Mat& img = c.image();
  // Lawn and tree line: photos shrunk and mirror-tiled so that their detail reads as distant.
  const cv::Mat lawn = paint::photoTile(photos.get("GreenMeadow"), cv::Rect2d(0.0, 0.2, 1.0, 0.6), kTreeScale, 100.0,
                                        cv::Scalar(100, 105, 110));
  const cv::Mat leaves = paint::photoTile(photos.get(rng.uniform(0, 2) ? "Blinds" : "RainDrops"),
                                          cv::Rect2d(0.0, 0.0, 1.0, 1.0), kTreeScale, 100.0, cv::Scalar(60, 75, 65));
  cv::Mat trees;
  cv::repeat(leaves, kH / leaves.rows + 1, kW / leaves.cols + 1, trees);
  cv::Mat ground;
  cv::repeat(lawn, kH / lawn.rows + 1, kW / lawn.cols + 1, ground);
  ground(cv::Rect(0, 0, kW, 100)).copyTo(img(cv::Rect(0, kH - 100, kW, 100)));
  // A lumpy tree line: each column is foliage from the lawn up to a varying height.
  double top = rng.uniform(1.6, 2.1);
  for (int x = 0; x < kW; ++x)
  {
    top = std::clamp(top + rng.gaussian(0.04), 1.3, 2.3);
    const int y_top = static_cast<int>((3.0 - top) * 100.0);
    for (int y = y_top; y < kH - 100; ++y)
      img.at<cv::Vec3b>(y, x) = trees.at<cv::Vec3b>(y, x);
  }
  return img.clone();
}

/**
 * Paints one corridor wall `length` metres long: paint, dado, skirting, then items left to
 * right at random spacing. `room` numbers the doors.
 */
cv::Mat paintCorridorWall(double length, const Scheme& s, WallKind kind, int room, double ppm,
                          const PhotoLibrary& photos, const std::vector<cv::Mat>& views, cv::RNG& rng)
{
  using paint::Canvas;
  Canvas c(length, kWallHeight, ppm, s.wall);
  paint::plaster(c, cv::Rect2d(0.0, 1.0, length, kWallHeight - 1.0), s.wall, rng);
  paint::plaster(c, cv::Rect2d(0.0, 0.0, length, 1.0), s.dado, rng);
  c.fill(0.0, 0.97, length, 1.03, s.rail);
  c.fill(0.0, 0.0, length, 0.1, s.skirting);
  c.fill(0.0, kWallHeight - 0.08, length, kWallHeight, s.wall * 1.05);

  double u = rng.uniform(0.6, 1.5);
  while (u < length - 1.2)
  {
    const double r = rng.uniform(0.0, 1.0);
    double used = 0.0;
    if (kind == WallKind::Dark)
    {
      if (r < 0.25)
      {
        paint::timberDoor(c, u, 0.95, 2.05, photos.get("Wood"), s.skirting, "");
        c.shade(u - 0.06, 0.0, u + 1.01, 2.11, 0.3);
        used = 1.0;
      }
      u += used + rng.uniform(3.0, 6.0);
      continue;
    }
    if ((kind == WallKind::Inner && r < 0.4) || (kind == WallKind::Outer && r < 0.1))
    {
      const std::string plate =
          std::to_string(room / 100) + "." + (room % 100 < 10 ? "0" : "") + std::to_string(room % 100);
      paint::timberDoor(c, u, 0.95, 2.05, photos.get("Wood"), s.rail * 0.7, plate);
      c.fill(u + 1.15, 1.15, u + 1.23, 1.27, cv::Scalar(235, 235, 235));  // light switch
      c.frame(u + 1.15, 1.15, u + 1.23, 1.27, 0.008, cv::Scalar(150, 150, 150));
      ++room;
      used = 1.3;
    }
    else if (kind == WallKind::Outer && r < 0.6)
    {
      const double w = rng.uniform(1.4, 2.2);
      paint::WindowLook look;
      look.frame = cv::Scalar(235, 235, 235);
      look.mullion_cols = 2;
      look.sill = true;
      look.view = true;
      look.crop = 0.85;
      if (rng.uniform(0.0, 1.0) < 0.4)
        look.blinds = rng.uniform(0.15, 0.5);
      paint::window(c, u, 1.05, w, 1.2, look, views[static_cast<std::size_t>(rng.uniform(0, kViewCount))], rng);
      paint::radiator(c, u + 0.1, 0.2, w - 0.2, 0.55);
      used = w;
    }
    else if (r < 0.75)
    {
      const double w = rng.uniform(0.55, 0.8);
      const double h = w * rng.uniform(1.25, 1.45);
      const int k = rng.uniform(0, 8);
      paint::poster(c, u, 1.15, w, h, photos.get(kPosterPhotos[k]),
                    cv::Rect2d(rng.uniform(0.0, 0.3), rng.uniform(0.0, 0.3), 0.6, 0.7), kCaptions[rng.uniform(0, 10)],
                    cv::Scalar(30, 30, 30));
      used = w;
    }
    else if (r < 0.9)
    {
      const double w = rng.uniform(1.2, 1.8);
      paint::noticeBoard(c, u, 1.05, w, 0.9, rng);
      used = w;
    }
    else
    {
      paint::extinguisher(c, u + 0.15);
      used = 0.3;
    }
    u += used + rng.uniform(0.6, 2.2);
  }
  paint::photoGrit(c, photos.get("Storm"), 1.5);
  return c.image();
}

class CorridorsBuilder
{
public:
  explicit CorridorsBuilder(WorldBuilder& b) : b_(b), w_(b.world()), photos_(b.photos()) {}

  void build()
  {
    w_.outdoor = false;
    w_.camera_height = kCameraHeight;
    w_.nominal_speed = kSpeed;
    w_.max_lateral_offset = 0.7;
    w_.route = Route::roundedRectangle(kRouteMin, kRouteMax, kCornerRadius);
    w_.haze_distance = 0.0;
    w_.sky_texture = -1;
    floorAndCeiling();
    walls();
    walkers();
    w_.dark_stretches.emplace_back(w_.route.nearestArcLength({ 44.0, 1.2 }), w_.route.nearestArcLength({ 44.0, 14.8 }));
    Pose2D a{ 22.0, 0.0, 0.0 };
    Pose2D b{ 2 * kTwinCentre.x - a.x, 2 * kTwinCentre.y - a.y, M_PI };
    w_.alias_pairs.push_back({ a, b, "identical middles of the south and north corridors" });
  }

private:
  int wallTexture(double length, const Scheme& s, WallKind kind, int room, const std::string& purpose)
  {
    cv::RNG rng = b_.rng(purpose);
    const double ppm = b_.ppm(kWallPpm);
    if (views_.empty())
      for (int k = 0; k < kViewCount; ++k)
      {
        cv::RNG view_rng = b_.rng("view " + std::to_string(k));
        views_.push_back(outdoorView(photos_, view_rng));
      }
    return b_.addTexture(paintCorridorWall(length, s, kind, room, ppm, photos_, views_, rng), ppm, true, false);
  }

  void floorAndCeiling()
  {
    const double ppm = b_.ppm(kFloorPpm);
    cv::RNG rng = b_.rng("floor");
    // 0.4 m tiles: 44 and 16 are multiples, so the half-turn symmetry keeps the grid.
    const int lino = b_.addTexture(
        paint::floorTiles(2.4, 0.4, ppm, cv::Scalar(150, 160, 165), cv::Scalar(135, 145, 152), rng), ppm, true, true);
    cv::Mat dark_tiles = paint::floorTiles(2.4, 0.4, ppm, cv::Scalar(34, 36, 37), cv::Scalar(30, 32, 33), rng);
    const int dark = b_.addTexture(dark_tiles, ppm, true, true);
    const int m_lino = b_.addGroundMaterial(lino);
    const int m_dark = b_.addGroundMaterial(dark);
    b_.initGround(cv::Rect2d(-2.0, -2.0, 48.0, 20.0), 0.05, m_lino);
    b_.groundRect(cv::Rect2d(42.8, 1.2, 2.4, 13.6), m_dark);

    const double cppm = b_.ppm(kFloorPpm) * 0.6;
    const int lit = b_.addTexture(paint::ceilingTiles(3.6, 2.4, cppm, true, rng), cppm, true, true);
    cv::Mat off = paint::ceilingTiles(3.6, 2.4, cppm, true, rng);
    off.convertTo(off, -1, 0.14);
    const int unlit = b_.addTexture(off, cppm, true, true);
    auto ceiling = [&](const cv::Rect2d& r, int tex, bool swap, const cv::Point2d& origin) {
      CeilingRegion c;
      c.rect = r;
      c.height = kWallHeight;
      c.texture = tex;
      c.swap_axes = swap;
      c.origin = origin;
      w_.ceilings.push_back(c);
    };
    // Light panels centred on the corridor axis; the north origin mirrors the south one
    // (panel centres at x = 0.6 + 3.6 k in the south, 43.4 - 3.6 k in the north).
    ceiling({ -1.2, -1.2, 46.4, 2.4 }, lit, false, { -1.2, -1.2 });
    ceiling({ -1.2, 14.8, 46.4, 2.4 }, lit, false, { -1.6, 14.8 });
    ceiling({ -1.2, 1.2, 2.4, 13.6 }, lit, true, { -1.2, 1.2 });
    ceiling({ 42.8, 1.2, 2.4, 13.6 }, unlit, true, { 42.8, 1.2 });
  }

  void walls()
  {
    const Scheme cream{ { 200, 226, 236 }, { 140, 170, 150 } };
    const Scheme blue{ { 232, 214, 195 }, { 150, 115, 85 } };
    const Scheme dark{ { 34, 35, 37 }, { 27, 28, 30 }, { 20, 20, 20 }, { 30, 30, 30 } };
    const double x0 = kRouteMin.x + kHalfWidth;  // room block
    const double x1 = kRouteMax.x - kHalfWidth;
    const double y0 = kRouteMin.y + kHalfWidth;
    const double y1 = kRouteMax.y - kHalfWidth;
    const double X0 = kRouteMin.x - kHalfWidth;  // outer walls
    const double X1 = kRouteMax.x + kHalfWidth;
    const double Y0 = kRouteMin.y - kHalfWidth;
    const double Y1 = kRouteMax.y + kHalfWidth;

    // The identical sections first, then their half-turn copies.
    const std::size_t first = w_.walls.size();
    const int twin_in = wallTexture(kTwinU1 - kTwinU0, cream, WallKind::Inner, 108, "twin inner");
    const int twin_out = wallTexture(kTwinU1 - kTwinU0, cream, WallKind::Outer, 150, "twin outer");
    b_.wall({ kTwinU0, y0 }, { kTwinU1, y0 }, 0.0, kWallHeight, twin_in, 0.0, false);
    b_.wall({ kTwinU1, Y0 }, { kTwinU0, Y0 }, 0.0, kWallHeight, twin_out, 0.0, false);
    b_.rotatedCopy(first, kTwinCentre);

    // South corridor (fronts face the corridor, u runs left to right as seen from it).
    b_.wall({ x0, y0 }, { kTwinU0, y0 }, 0.0, kWallHeight,
            wallTexture(kTwinU0 - x0, cream, WallKind::Inner, 101, "south inner west"), 0.0, false);
    b_.wall({ kTwinU1, y0 }, { x1, y0 }, 0.0, kWallHeight,
            wallTexture(x1 - kTwinU1, cream, WallKind::Inner, 114, "south inner east"), 0.0, false);
    b_.wall({ X1, Y0 }, { kTwinU1, Y0 }, 0.0, kWallHeight,
            wallTexture(X1 - kTwinU1, cream, WallKind::Outer, 160, "south outer east"), 0.0, false);
    b_.wall({ kTwinU0, Y0 }, { X0, Y0 }, 0.0, kWallHeight,
            wallTexture(kTwinU0 - X0, cream, WallKind::Outer, 170, "south outer west"), 0.0, false);
    // North corridor.
    b_.wall({ x1, y1 }, { kTwinU1, y1 }, 0.0, kWallHeight,
            wallTexture(x1 - kTwinU1, cream, WallKind::Inner, 201, "north inner east"), 0.0, false);
    b_.wall({ kTwinU0, y1 }, { x0, y1 }, 0.0, kWallHeight,
            wallTexture(kTwinU0 - x0, cream, WallKind::Inner, 214, "north inner west"), 0.0, false);
    b_.wall({ X0, Y1 }, { kTwinU0, Y1 }, 0.0, kWallHeight,
            wallTexture(kTwinU0 - X0, cream, WallKind::Outer, 260, "north outer west"), 0.0, false);
    b_.wall({ kTwinU1, Y1 }, { X1, Y1 }, 0.0, kWallHeight,
            wallTexture(X1 - kTwinU1, cream, WallKind::Outer, 270, "north outer east"), 0.0, false);
    // West corridor, blue.
    b_.wall({ x0, y1 }, { x0, y0 }, 0.0, kWallHeight, wallTexture(y1 - y0, blue, WallKind::Inner, 301, "west inner"),
            0.0, false);
    b_.wall({ X0, Y0 }, { X0, Y1 }, 0.0, kWallHeight, wallTexture(Y1 - Y0, blue, WallKind::Outer, 350, "west outer"),
            0.0, false);
    // East corridor, lights off; its outer wall's lit ends close the south and north corridors.
    b_.wall({ x1, y0 }, { x1, y1 }, 0.0, kWallHeight, wallTexture(y1 - y0, dark, WallKind::Dark, 401, "east inner"),
            0.0, false);
    b_.wall({ X1, y1 }, { X1, y0 }, 0.0, kWallHeight, wallTexture(y1 - y0, dark, WallKind::Dark, 450, "east outer"),
            0.0, false);
    b_.wall({ X1, Y1 }, { X1, y1 }, 0.0, kWallHeight, endWall("NORTH STAIRS", "end north"), 0.0, false);
    b_.wall({ X1, y0 }, { X1, Y0 }, 0.0, kWallHeight, endWall("SOUTH STAIRS", "end south"), 0.0, false);
    // Fire-door lintels at both ends of the dark corridor: lit face outside, dark face inside.
    const int lit_lintel = lintel("SERVICE CORRIDOR", cream);
    const int dark_lintel = lintel("", dark);
    b_.wall({ x1, y0 }, { X1, y0 }, kLintelZ, kWallHeight, lit_lintel, 0.0, false);
    b_.wall({ X1, y0 + 0.05 }, { x1, y0 + 0.05 }, kLintelZ, kWallHeight, dark_lintel, 0.0, false);
    b_.wall({ X1, y1 }, { x1, y1 }, kLintelZ, kWallHeight, lit_lintel, 0.0, false);
    b_.wall({ x1, y1 - 0.05 }, { X1, y1 - 0.05 }, kLintelZ, kWallHeight, dark_lintel, 0.0, false);
  }

  /// The 2.4 m wall closing a corridor end: a big poster and a stairs sign.
  int endWall(const std::string& text, const std::string& purpose)
  {
    cv::RNG rng = b_.rng(purpose);
    const double ppm = b_.ppm(kWallPpm);
    paint::Canvas c(2 * kHalfWidth, kWallHeight, ppm, cv::Scalar(200, 226, 236));
    paint::plaster(c, cv::Rect2d(0.0, 0.0, 2 * kHalfWidth, kWallHeight), cv::Scalar(200, 226, 236), rng);
    c.fill(0.0, 0.0, 2 * kHalfWidth, 0.1, cv::Scalar(55, 55, 58));
    paint::poster(c, 0.35, 0.8, 1.7, 1.3, photos_.get(purpose == "end north" ? "Garden" : "TwoWings"),
                  cv::Rect2d(0.05, 0.05, 0.9, 0.9), "", cv::Scalar(30, 30, 30));
    paint::sign(c, kHalfWidth, 2.4, text, 0.12, cv::Scalar(40, 120, 20), cv::Scalar(245, 245, 245));
    paint::photoGrit(c, photos_.get("Dune"), 2.5);
    return b_.addTexture(c.image(), ppm, false, false);
  }

  int lintel(const std::string& text, const Scheme& s)
  {
    const double ppm = b_.ppm(kWallPpm);
    paint::Canvas c(2 * kHalfWidth, kWallHeight, ppm, s.wall);
    c.fill(0.0, kLintelZ, 2 * kHalfWidth, kLintelZ + 0.08, s.skirting);
    if (!text.empty())
      paint::sign(c, kHalfWidth, kLintelZ + 0.28, text, 0.1, cv::Scalar(40, 120, 20), cv::Scalar(245, 245, 245));
    return b_.addTexture(c.image(), ppm, false, false);
  }

  void walkers()
  {
    const double ppm = b_.ppm(kPersonPpm);
    const char* tops[] = { "FreshFlower", "Storm", "Blinds", "YellowFlower" };
    const char* bottoms[] = { "Storm", "Wood", "Dune" };
    struct Path
    {
      cv::Point2d p0, p1;
    };
    const Path paths[] = {
      { { 3.0, -0.65 }, { 41.0, -0.65 } },
      { { 40.0, 16.6 }, { 4.0, 16.6 } },
      { { 0.6, 2.0 }, { 0.6, 14.0 } },
      { { 6.0, 0.6 }, { 36.0, 0.6 } },
    };
    cv::RNG rng = b_.rng("walkers");
    int k = 0;
    for (const Path& p : paths)
    {
      cv::RNG look = b_.rng("walker " + std::to_string(k));
      const double height = look.uniform(1.6, 1.9);
      const int tex =
          b_.addTexture(paint::person(0.55, height, ppm, photos_.get(tops[k % 4]), photos_.get(bottoms[k % 3]), look),
                        ppm, false, false);
      b_.walker(p.p0, p.p1, rng.uniform(0.9, 1.3), rng.uniform(0.0, 80.0), 0.55, height, tex);
      ++k;
    }
  }

  WorldBuilder& b_;
  World& w_;
  const PhotoLibrary& photos_;
  std::vector<cv::Mat> views_;  ///< what the windows show
};
}  // namespace

void buildCorridors(WorldBuilder& builder)
{
  CorridorsBuilder(builder).build();
}

}  // namespace synth
}  // namespace omni_topo_slam
