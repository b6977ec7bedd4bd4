/**
 * The outdoor `campus` world: a loop road around a central block, buildings all around, an
 * underpass on the east side and two identical halls of residence (see world.h).
 *
 * Plan (map metres; the road centre line is the rounded rectangle (0, 0)-(80, 36), r = 7):
 *
 *          Engineering   north lawn   Museum    trees   Twin hall B      Tower
 *     y=45 ..........................................................
 *          |        +--------------+     +------------+              |  tunnel building
 *          |        |   Library    | yard| Science lab|     +--------+--+
 *          |        +--------------+     +------------+     |underpass |
 *      y=-9 ..........................................................
 *           trees   Twin hall A  trees  Sports centre  car park  Cafe
 */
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
// ---- layout ----------------------------------------------------------------------------------
const cv::Point2d kRouteMin(0.0, 0.0);
const cv::Point2d kRouteMax(80.0, 36.0);
constexpr double kCornerRadius = 7.0;
constexpr double kCameraHeight = 1.2;  // m
constexpr double kSpeed = 1.5;         // m/s
constexpr double kRoadHalfWidth = 3.3;
constexpr double kKerbHalfWidth = 3.45;
constexpr double kPavementHalfWidth = 5.6;
constexpr double kEdgeLineOffset = 3.0;
constexpr double kLineWidth = 0.12;
constexpr double kDashPeriod = 6.0;
constexpr double kDashLength = 3.0;
// The underpass on the east side of the loop.
constexpr double kTunnelX0 = 76.5;
constexpr double kTunnelX1 = 83.5;
constexpr double kTunnelY0 = 8.0;
constexpr double kTunnelY1 = 28.0;
constexpr double kTunnelHeight = 4.5;
// Half-turn symmetry centre of the twin halls (the centre of the loop).
const cv::Point2d kTwinCentre(40.0, 18.0);

// ---- resolutions (texels per metre at detail 1) ------------------------------------------------
constexpr double kFacadePpm = 40.0;
constexpr double kGroundPpm = 100.0;
constexpr double kSpritePpm = 60.0;
constexpr double kPersonPpm = 120.0;
constexpr int kSkyWidth = 2048;

struct Poster
{
  double u0, z0, w, h;
  std::string photo;
  std::string caption;
};

/** What a building face looks like; paintFacade() turns it into a texture. */
struct Facade
{
  enum class Material
  {
    Brick,
    Plaster,
    Concrete,
    Timber,
    Glass
  };
  Material material = Material::Plaster;
  cv::Scalar colour{ 170, 200, 220 };
  cv::Scalar mortar{ 175, 180, 185 };
  cv::Scalar trim{ 232, 236, 238 };
  double floor_h = 3.3;
  double bay = 3.0;
  double win_w = 1.4;
  double win_h = 1.7;
  double sill = 0.95;
  int mullion_cols = 2;
  int mullion_rows = 1;
  bool ground_windows = true;  ///< windows on the ground floor too
  bool shopfront = false;      ///< large shop windows on the ground floor
  double entrance_u = -1.0;    ///< centre of a glazed entrance (m), < 0 none
  double entrance_w = 2.4;
  std::string sign;
  double sign_u = -1.0;  ///< centre of the sign, < 0: above the entrance
  double sign_z = 3.4;
  double sign_h = 0.45;
  cv::Scalar sign_bg{ 60, 50, 40 };
  cv::Scalar sign_fg{ 240, 240, 240 };
  std::vector<Poster> posters;
  double pilasters = 0.0;      ///< spacing of light vertical pilasters (m), 0 none
  std::string grit = "Storm";  ///< photo whose fine detail roughens the surface
};

bool overlaps(double a0, double a1, double b0, double b1)
{
  return a0 < b1 && b0 < a1;
}

cv::Mat paintFacade(const Facade& f, double length, double height, double ppm, const PhotoLibrary& photos, cv::RNG& rng)
{
  using paint::Canvas;
  Canvas c(length, height, ppm, f.colour);
  const cv::Rect2d all(0.0, 0.0, length, height);
  const cv::Mat& sky_photo = photos.get("Storm");
  switch (f.material)
  {
    case Facade::Material::Brick:
      paint::brickwork(c, all, f.colour, f.mortar, rng);
      break;
    case Facade::Material::Plaster:
      paint::plaster(c, all, f.colour, rng);
      break;
    case Facade::Material::Concrete:
      paint::concretePanels(c, all, f.colour, 1.5, f.floor_h / 2, rng);
      break;
    case Facade::Material::Timber:
      paint::timberCladding(c, all, photos.get("Wood"), f.colour, rng);
      break;
    case Facade::Material::Glass:
    {
      // A curtain wall: one big reflection, mullions every 1.5 m, dark spandrels per floor.
      c.photo(0.0, 0.0, length, height, photos.get("Aqua"), cv::Rect2d(0.0, 0.0, 0.7, 0.6));
      c.shade(0.0, 0.0, length, height, 0.8);
      for (double z = f.floor_h; z < height; z += f.floor_h)
        c.fill(0.0, z - 0.35, length, z + 0.25, cv::Scalar(70, 72, 75));
      for (double u = 0.0; u <= length; u += 1.5)
      {
        c.fill(u - 0.04, 0.0, u + 0.04, height, cv::Scalar(150, 150, 150));
        for (double z = 0.0; z < height; z += f.floor_h)
          c.shade(u + 0.04, z + 0.25, u + 1.46, z + f.floor_h - 0.35, rng.uniform(0.85, 1.15));
      }
      break;
    }
  }
  if (f.pilasters > 0.0)
    for (double u = 0.5 * f.pilasters; u < length; u += f.pilasters)
      c.fill(u - 0.25, 0.0, u + 0.25, height, f.trim * 0.92);
  // Plinth, string courses at each floor, and a cornice.
  if (f.material != Facade::Material::Glass)
  {
    c.fill(0.0, 0.0, length, 0.45, f.colour * 0.62);
    for (double z = f.floor_h; z < height - 0.8; z += f.floor_h)
      c.fill(0.0, z - 0.08, length, z + 0.04, f.trim * 0.95);
    c.fill(0.0, height - 0.45, length, height, f.trim);
    c.fill(0.0, height - 0.55, length, height - 0.45, f.trim * 0.55);
  }

  const double entrance0 = f.entrance_u - 0.5 * f.entrance_w - 0.6;
  const double entrance1 = f.entrance_u + 0.5 * f.entrance_w + 0.6;
  auto blocked = [&](double u0, double z0, double u1, double z1) {
    if (f.entrance_u >= 0.0 && z0 < 3.1 && overlaps(u0, u1, entrance0, entrance1))
      return true;
    for (const Poster& p : f.posters)
      if (overlaps(u0, u1, p.u0 - 0.3, p.u0 + p.w + 0.3) && overlaps(z0, z1, p.z0 - 0.3, p.z0 + p.h + 0.3))
        return true;
    if (!f.sign.empty())
    {
      const double su = f.sign_u >= 0.0 ? f.sign_u : f.entrance_u;
      const double half = 0.45 * f.sign_h * (f.sign.size() + 2);
      if (overlaps(u0, u1, su - half, su + half) && overlaps(z0, z1, f.sign_z - f.sign_h, f.sign_z + f.sign_h))
        return true;
    }
    return false;
  };

  // Windows, bay by bay and floor by floor.
  if (f.material != Facade::Material::Glass)
  {
    const int bays = std::max(1, static_cast<int>(std::floor((length - 0.6) / f.bay)));
    const double margin = 0.5 * (length - bays * f.bay);
    for (double zf = 0.0; zf + f.sill + f.win_h < height - 0.5; zf += f.floor_h)
    {
      const bool ground = zf == 0.0;
      if (ground && !f.ground_windows)
        continue;
      for (int j = 0; j < bays; ++j)
      {
        const double uc = margin + (j + 0.5) * f.bay;
        double w = f.win_w;
        double h = f.win_h;
        double z0 = zf + f.sill;
        if (ground && f.shopfront)
        {
          w = std::min(f.bay - 0.4, 2.6);
          z0 = 0.45;
          h = 2.3;
        }
        if (blocked(uc - w / 2, z0, uc + w / 2, z0 + h))
          continue;
        paint::WindowLook look;
        look.frame = f.trim;
        look.mullion_cols = ground && f.shopfront ? 1 : f.mullion_cols;
        look.mullion_rows = f.mullion_rows;
        look.sill = !(ground && f.shopfront);
        look.lit = rng.uniform(0.0, 1.0) < 0.25;
        if (rng.uniform(0.0, 1.0) < 0.35)
          look.blinds = rng.uniform(0.2, 0.9);
        if (!(ground && f.shopfront) && rng.uniform(0.0, 1.0) < 0.2)
        {
          look.curtains = true;
          look.curtain = cv::Scalar(rng.uniform(40, 200), rng.uniform(40, 200), rng.uniform(40, 200));
        }
        paint::window(c, uc - w / 2, z0, w, h, look, sky_photo, rng);
      }
    }
  }
  if (f.entrance_u >= 0.0)
  {
    paint::glassDoor(c, f.entrance_u - 0.5 * f.entrance_w, f.entrance_w, 2.5, cv::Scalar(60, 60, 62), sky_photo, rng);
    // Canopy over the door and a step.
    c.fill(f.entrance_u - 0.5 * f.entrance_w - 0.5, 2.65, f.entrance_u + 0.5 * f.entrance_w + 0.5, 2.9,
           cv::Scalar(55, 55, 58));
    c.fill(f.entrance_u - 0.5 * f.entrance_w - 0.3, 0.0, f.entrance_u + 0.5 * f.entrance_w + 0.3, 0.12,
           cv::Scalar(170, 172, 175));
  }
  for (const Poster& p : f.posters)
    paint::poster(c, p.u0, p.z0, p.w, p.h, photos.get(p.photo), cv::Rect2d(0.1, 0.05, 0.8, 0.9), p.caption,
                  cv::Scalar(40, 40, 40));
  if (!f.sign.empty())
    paint::sign(c, f.sign_u >= 0.0 ? f.sign_u : f.entrance_u, f.sign_z, f.sign, f.sign_h, f.sign_bg, f.sign_fg);
  paint::photoGrit(c, photos.get(f.grit), 3.0);
  return c.image();
}

/** Builds the campus, step by step. */
class CampusBuilder
{
public:
  explicit CampusBuilder(WorldBuilder& b) : b_(b), w_(b.world()), photos_(b.photos()) {}

  void build()
  {
    w_.outdoor = true;
    w_.camera_height = kCameraHeight;
    w_.nominal_speed = kSpeed;
    w_.max_lateral_offset = 0.7;
    w_.route = Route::roundedRectangle(kRouteMin, kRouteMax, kCornerRadius);
    w_.haze_distance = 450.0;
    w_.haze_colour = cv::Vec3f(222.f, 214.f, 204.f);
    skyAndGround();
    buildings();
    tunnel();
    twinHalls();
    carPark();
    streetFurniture();
    trees();
    walkers();
    w_.dark_stretches.emplace_back(w_.route.nearestArcLength({ 80.0, kTunnelY0 }),
                                   w_.route.nearestArcLength({ 80.0, kTunnelY1 }));
    // Twin hall A is centred at x = 17 south of the road, B is its half-turn image.
    Pose2D a{ 17.0, 0.0, 0.0 };
    Pose2D b{ 2 * kTwinCentre.x - a.x, 2 * kTwinCentre.y - a.y, M_PI };
    w_.alias_pairs.push_back({ a, b, "twin halls of residence" });
  }

private:
  int facade(const Facade& f, double length, double height, const std::string& purpose)
  {
    cv::RNG rng = b_.rng(purpose);
    const double ppm = b_.ppm(kFacadePpm);
    return b_.addTexture(paintFacade(f, length, height, ppm, photos_, rng), ppm, true, false);
  }

  /// A box building over [x0, x1] x [y0, y1]; faces: south, east, north, west.
  void box(double x0, double y0, double x1, double y1, double h, const std::vector<int>& faces)
  {
    b_.polygon({ { x0, y0 }, { x1, y0 }, { x1, y1 }, { x0, y1 } }, 0.0, h, faces);
  }

  void skyAndGround()
  {
    {
      cv::RNG rng = b_.rng("sky");
      const int width = std::max(256, static_cast<int>(kSkyWidth * b_.detail()) / 2 * 2);
      const cv::Mat sky = paint::sky(width, width / 4, photos_.get("GreenMeadow"), rng);
      w_.sky_texture = b_.addTexture(sky, width / (2.0 * M_PI), true, false);
    }
    const double ppm = b_.ppm(kGroundPpm);
    cv::RNG rng = b_.rng("ground");
    const int grass_tex = b_.addTexture(
        paint::photoTile(photos_.get("GreenMeadow"), cv::Rect2d(0.1, 0.2, 0.6, 0.6), 3.0, ppm, cv::Scalar(95, 88, 100)),
        ppm, true, true);
    const int asphalt_tex = b_.addTexture(paint::asphalt(4.0, ppm, 78.0, rng), ppm, true, true);
    const int paint_tex = b_.addTexture(paint::roadPaint(2.0, ppm, cv::Scalar(225, 228, 230), rng), ppm, true, true);
    const int kerb_tex = b_.addTexture(paint::paving(2.0, 1.0, ppm, cv::Scalar(165, 168, 170), rng), ppm, true, true);
    const int pave_tex = b_.addTexture(paint::paving(4.0, 0.5, ppm, cv::Scalar(150, 158, 165), rng), ppm, true, true);
    const int tunnel_tex = b_.addTexture(paint::asphalt(4.0, ppm, 26.0, rng), ppm, true, true);
    const int park_tex = b_.addTexture(paint::asphalt(4.0, ppm, 92.0, rng), ppm, true, true);
    const int plaza_tex = b_.addTexture(paint::paving(3.0, 0.6, ppm, cv::Scalar(135, 165, 190), rng), ppm, true, true);

    const int grass = b_.addGroundMaterial(grass_tex);  // id 0: everything not painted
    const int asphalt = b_.addGroundMaterial(asphalt_tex);
    const int paint_m = b_.addGroundMaterial(paint_tex);
    const int kerb = b_.addGroundMaterial(kerb_tex);
    const int pavement = b_.addGroundMaterial(pave_tex);
    const int tunnel = b_.addGroundMaterial(tunnel_tex);
    const int park = b_.addGroundMaterial(park_tex);
    const int plaza = b_.addGroundMaterial(plaza_tex);
    park_ = park;
    paint_ = paint_m;

    const double cell = b_.detail() >= 0.5 ? 0.05 : 0.1;
    b_.initGround(cv::Rect2d(-40.0, -40.0, 160.0, 116.0), cell, grass);
    const Route& r = w_.route;
    const std::vector<cv::Point2d> centre = r.sample(0.25);
    // Paths from the pavements to the entrances, and the courtyard.
    b_.groundRect(cv::Rect2d(34.0, 5.0, 12.0, 22.0), plaza);
    b_.groundRect(cv::Rect2d(20.0, 5.0, 4.0, 4.6), plaza);   // library entrance
    b_.groundRect(cv::Rect2d(53.0, 5.0, 4.0, 5.1), plaza);   // science lab entrance
    b_.groundRect(cv::Rect2d(15.5, -9.0, 3.0, 4.0), plaza);  // twin hall A entrance
    b_.groundRect(cv::Rect2d(61.5, 40.0, 3.0, 5.0), plaza);  // twin hall B entrance
    b_.groundRect(cv::Rect2d(29.5, 40.0, 3.0, 5.0), plaza);  // museum
    b_.groundRect(cv::Rect2d(-9.0, 16.5, 4.0, 3.0), plaza);  // engineering
    b_.groundPolyline(centre, true, 2 * kPavementHalfWidth, pavement);
    b_.groundPolyline(centre, true, 2 * kKerbHalfWidth, kerb);
    b_.groundPolyline(centre, true, 2 * kRoadHalfWidth, asphalt);
    // Edge lines and the dashed centre line.
    for (double side : { -kEdgeLineOffset, kEdgeLineOffset })
    {
      std::vector<cv::Point2d> line;
      for (double s = 0.0; s < r.length(); s += 0.25)
        line.push_back(r.offsetPoint(s, side));
      b_.groundPolyline(line, true, kLineWidth, paint_m);
    }
    for (double s = 0.0; s + kDashLength < r.length(); s += kDashPeriod)
      b_.groundPolyline({ r.point(s), r.point(s + 0.5 * kDashLength), r.point(s + kDashLength) }, false, kLineWidth,
                        paint_m);
    // Zebra crossing on the south side, between twin hall A and the sports centre.
    for (int k = 0; k < 6; ++k)
      b_.groundRect(cv::Rect2d(31.5, -3.0 + k * 1.05, 3.0, 0.5), paint_m);
    b_.groundRect(cv::Rect2d(kTunnelX0, kTunnelY0, kTunnelX1 - kTunnelX0, kTunnelY1 - kTunnelY0), tunnel);
  }

  void buildings()
  {
    // Library: red brick, four floors, entrance facing the south road.
    {
      Facade f;
      f.material = Facade::Material::Brick;
      f.colour = cv::Scalar(62, 78, 150);
      f.floor_h = 3.6;
      f.win_h = 2.0;
      f.mullion_rows = 2;
      f.entrance_u = 12.0;
      f.sign = "LIBRARY";
      f.sign_z = 3.6;
      f.sign_h = 0.6;
      f.sign_bg = cv::Scalar(40, 40, 40);
      const int south = facade(f, 24.0, 15.0, "library south");
      Facade n = f;
      n.entrance_u = 6.0;
      n.sign = "LIBRARY - REAR ENTRANCE";
      n.sign_h = 0.35;
      const int north = facade(n, 24.0, 15.0, "library north");
      Facade side = f;
      side.entrance_u = -1.0;
      side.sign.clear();
      side.posters = { { 4.0, 3.2, 5.0, 7.0, "YellowFlower", "BOOK WEEK" } };
      const int west = facade(side, 17.0, 15.0, "library west");
      side.posters.clear();
      const int east = facade(side, 17.0, 15.0, "library east");
      box(10.0, 9.5, 34.0, 26.5, 15.0, { south, east, north, west });
    }
    // Science lab: fair-faced concrete with long windows.
    {
      Facade f;
      f.material = Facade::Material::Concrete;
      f.colour = cv::Scalar(172, 176, 178);
      f.trim = cv::Scalar(90, 90, 92);
      f.floor_h = 3.4;
      f.win_w = 2.6;
      f.mullion_cols = 3;
      f.entrance_u = 9.0;
      f.sign = "SCIENCE LAB";
      f.sign_z = 3.6;
      f.sign_bg = cv::Scalar(120, 60, 20);
      f.grit = "Storm";
      const int south = facade(f, 18.0, 10.0, "lab south");
      Facade n = f;
      n.sign = "LECTURE THEATRE";
      n.entrance_u = 12.0;
      n.sign_bg = cv::Scalar(30, 90, 30);
      const int north = facade(n, 18.0, 10.0, "lab north");
      Facade side = f;
      side.entrance_u = -1.0;
      side.sign.clear();
      side.posters = { { 5.0, 1.2, 3.0, 4.2, "Garden", "OPEN DAY" } };
      const int east = facade(side, 16.0, 10.0, "lab east");
      side.posters.clear();
      const int west = facade(side, 16.0, 10.0, "lab west");
      box(46.0, 10.0, 64.0, 26.0, 10.0, { south, east, north, west });
    }
    // Sports centre: timber and big windows.
    {
      Facade f;
      f.material = Facade::Material::Timber;
      f.colour = cv::Scalar(110, 130, 150);
      f.trim = cv::Scalar(50, 50, 50);
      f.floor_h = 4.0;
      f.win_w = 2.6;
      f.win_h = 2.2;
      f.mullion_cols = 2;
      f.entrance_u = 5.0;
      f.sign = "SPORTS CENTRE";
      f.sign_z = 6.6;
      f.sign_u = 9.0;
      f.sign_bg = cv::Scalar(150, 90, 20);
      f.posters = { { 11.0, 0.6, 2.4, 3.2, "Aqua", "SWIM" } };
      f.grit = "Wood";
      const int north = facade(f, 18.0, 8.0, "gym north");
      Facade side = f;
      side.entrance_u = -1.0;
      side.sign.clear();
      side.posters.clear();
      const int other = facade(side, 18.0, 8.0, "gym side");
      const int ends = facade(side, 10.0, 8.0, "gym ends");
      box(37.0, -20.0, 55.0, -10.0, 8.0, { other, ends, north, ends });
    }
    // Cafe: yellow brick, shop front with flower posters.
    {
      Facade f;
      f.material = Facade::Material::Brick;
      f.colour = cv::Scalar(95, 165, 205);
      f.floor_h = 3.4;
      f.shopfront = true;
      f.entrance_u = 3.0;
      f.entrance_w = 1.6;
      f.sign = "CAFE FLORA";
      f.sign_u = 9.0;
      f.sign_z = 3.0;
      f.sign_h = 0.42;
      f.sign_bg = cv::Scalar(40, 80, 30);
      f.posters = { { 13.0, 0.6, 1.6, 2.2, "FreshFlower", "" } };
      const int north = facade(f, 16.0, 7.0, "cafe north");
      Facade side = f;
      side.shopfront = false;
      side.entrance_u = -1.0;
      side.sign.clear();
      side.posters.clear();
      const int other = facade(side, 16.0, 7.0, "cafe side");
      const int ends = facade(side, 9.0, 7.0, "cafe ends");
      box(74.0, -18.0, 90.0, -9.0, 7.0, { other, ends, north, ends });
    }
    // Innovation centre: a glass tower at the north-east corner.
    {
      Facade f;
      f.material = Facade::Material::Glass;
      f.floor_h = 3.6;
      f.sign = "INNOVATION CENTRE";
      f.sign_u = 7.0;
      f.sign_z = 4.2;
      f.sign_h = 0.5;
      f.sign_bg = cv::Scalar(30, 30, 30);
      const int south = facade(f, 14.0, 22.0, "tower south");
      Facade plain = f;
      plain.sign.clear();
      const int other = facade(plain, 16.0, 22.0, "tower side");
      box(88.0, 31.0, 102.0, 47.0, 22.0, { south, other, other, other });
    }
    // Museum: sandstone with pilasters and exhibition banners.
    {
      Facade f;
      f.material = Facade::Material::Plaster;
      f.colour = cv::Scalar(150, 192, 212);
      f.trim = cv::Scalar(205, 225, 235);
      f.floor_h = 4.2;
      f.win_w = 1.3;
      f.win_h = 2.5;
      f.mullion_rows = 3;
      f.bay = 3.6;
      f.pilasters = 3.6;
      f.entrance_u = 11.0;
      f.sign = "MUSEUM";
      f.sign_z = 10.8;
      f.sign_h = 0.9;
      f.sign_bg = cv::Scalar(150, 192, 212);
      f.sign_fg = cv::Scalar(40, 50, 60);
      f.posters = { { 2.2, 4.6, 1.8, 4.6, "TwoWings", "NATURE" }, { 18.0, 4.6, 1.8, 4.6, "LadyBird", "INSECTS" } };
      // The museum faces south (towards the north road): CCW box, north side listed third.
      const int south = facade(f, 22.0, 13.0, "museum south");
      Facade side = f;
      side.entrance_u = -1.0;
      side.sign.clear();
      side.posters.clear();
      const int other = facade(side, 22.0, 13.0, "museum side");
      const int ends = facade(side, 13.0, 13.0, "museum ends");
      box(20.0, 45.0, 42.0, 58.0, 13.0, { south, ends, other, ends });
    }
    // Engineering: a long dark-brick block along the west road.
    {
      Facade f;
      f.material = Facade::Material::Brick;
      f.colour = cv::Scalar(55, 62, 105);
      f.mortar = cv::Scalar(150, 155, 160);
      f.floor_h = 3.0;
      f.win_w = 1.5;
      f.win_h = 1.5;
      f.entrance_u = 20.0;
      f.sign = "ENGINEERING";
      f.sign_z = 3.3;
      f.sign_bg = cv::Scalar(20, 20, 110);
      f.posters = { { 6.0, 0.8, 1.4, 2.0, "RainDrops", "ROBOTICS TALK" },
                    { 30.5, 0.8, 1.4, 2.0, "Dune", "FIELD TRIP" } };
      const int east = facade(f, 40.0, 9.0, "engineering east");
      Facade side = f;
      side.entrance_u = -1.0;
      side.sign.clear();
      side.posters.clear();
      const int other = facade(side, 40.0, 9.0, "engineering back");
      const int ends = facade(side, 12.0, 9.0, "engineering ends");
      box(-21.0, -2.0, -9.0, 38.0, 9.0, { ends, east, ends, other });
    }
    // A free-standing advertising hoarding on the north lawn, facing the road.
    {
      paint::Canvas c(5.0, 3.5, b_.ppm(kFacadePpm), cv::Scalar(40, 40, 40));
      paint::poster(c, 0.0, 0.9, 5.0, 2.6, photos_.get("FreshFlower"), cv::Rect2d(0.0, 0.1, 1.0, 0.8), "SPRING CONCERT",
                    cv::Scalar(30, 30, 30));
      const int front = b_.addTexture(c.image(), b_.ppm(kFacadePpm), false, false);
      paint::Canvas back(5.0, 3.5, b_.ppm(kFacadePpm), cv::Scalar(95, 98, 100));
      paint::photoGrit(back, photos_.get("Storm"), 5.0);
      const int back_tex = b_.addTexture(back.image(), b_.ppm(kFacadePpm), false, false);
      b_.wall({ 2.0, 44.0 }, { 7.0, 44.0 }, 0.9, 3.5, front);
      b_.wall({ 7.0, 44.08 }, { 2.0, 44.08 }, 0.9, 3.5, back_tex);
      for (double x : { 2.3, 6.7 })
        box(x - 0.08, 44.0, x + 0.08, 44.08, 0.9, { back_tex, back_tex, back_tex, back_tex });
    }
  }

  void tunnel()
  {
    const double ppm = b_.ppm(kFacadePpm);
    // The building the road passes under, x 72..92, y 8..28, 11 m tall.
    Facade f;
    f.material = Facade::Material::Concrete;
    f.colour = cv::Scalar(140, 142, 146);
    f.trim = cv::Scalar(80, 80, 82);
    f.floor_h = 3.2;
    f.ground_windows = false;
    f.grit = "Storm";
    const double portal_u_south = kTunnelX0 - 72.0;  // the opening on the south face, from its left
    auto portal = [&](double u_open, const std::string& purpose) {
      Facade p = f;
      p.sign = "UNDERPASS";
      p.sign_u = u_open + 0.5 * (kTunnelX1 - kTunnelX0);
      p.sign_z = kTunnelHeight + 0.6;
      p.sign_h = 0.38;
      p.sign_bg = cv::Scalar(25, 120, 220);
      p.sign_fg = cv::Scalar(20, 20, 20);
      return facade(p, 20.0, 11.0, purpose);
    };
    const int south = portal(portal_u_south, "tunnel south");
    // The north face runs east to west: the opening starts 92 - 83.5 m from its left end.
    const int north = portal(92.0 - kTunnelX1, "tunnel north");
    const int side = facade(f, 20.0, 11.0, "tunnel sides");
    const double open_w = kTunnelX1 - kTunnelX0;
    b_.wall({ 72.0, kTunnelY0 }, { kTunnelX0, kTunnelY0 }, 0.0, 11.0, south, 0.0);
    b_.wall({ kTunnelX0, kTunnelY0 }, { kTunnelX1, kTunnelY0 }, kTunnelHeight, 11.0, south, portal_u_south);
    b_.wall({ kTunnelX1, kTunnelY0 }, { 92.0, kTunnelY0 }, 0.0, 11.0, south, portal_u_south + open_w);
    b_.wall({ 92.0, kTunnelY0 }, { 92.0, kTunnelY1 }, 0.0, 11.0, side);
    b_.wall({ 92.0, kTunnelY1 }, { kTunnelX1, kTunnelY1 }, 0.0, 11.0, north, 0.0);
    b_.wall({ kTunnelX1, kTunnelY1 }, { kTunnelX0, kTunnelY1 }, kTunnelHeight, 11.0, north, 92.0 - kTunnelX1);
    b_.wall({ kTunnelX0, kTunnelY1 }, { 72.0, kTunnelY1 }, 0.0, 11.0, north, 92.0 - kTunnelX0);
    b_.wall({ 72.0, kTunnelY1 }, { 72.0, kTunnelY0 }, 0.0, 11.0, side);

    // Inside: dark, almost featureless concrete, a few dim lamps, a dark ceiling.
    cv::RNG rng = b_.rng("tunnel");
    const double len = kTunnelY1 - kTunnelY0;
    paint::Canvas wall(len, kTunnelHeight, ppm, cv::Scalar(0, 0, 0));
    wall.image() = paint::darkConcrete(len, kTunnelHeight, ppm, 30.0, rng);
    for (double u = 2.5; u < len; u += 5.0)
      wall.fill(u - 0.3, 3.6, u + 0.3, 3.75, cv::Scalar(90, 150, 170));  // dim sodium lamps
    wall.fill(0.0, 0.0, len, 0.25, cv::Scalar(40, 40, 40));              // kerb
    const int wall_tex = b_.addTexture(wall.image(), ppm, false, false);
    b_.wall({ kTunnelX0, kTunnelY0 }, { kTunnelX0, kTunnelY1 }, 0.0, kTunnelHeight, wall_tex, 0.0, false);
    b_.wall({ kTunnelX1, kTunnelY1 }, { kTunnelX1, kTunnelY0 }, 0.0, kTunnelHeight, wall_tex, 0.0, false);
    const int ceil_tex = b_.addTexture(paint::darkConcrete(4.0, 4.0, b_.ppm(kGroundPpm) / 2, 22.0, rng),
                                       b_.ppm(kGroundPpm) / 2, true, true);
    CeilingRegion c;
    c.rect = cv::Rect2d(kTunnelX0, kTunnelY0, kTunnelX1 - kTunnelX0, kTunnelY1 - kTunnelY0);
    c.height = kTunnelHeight;
    c.texture = ceil_tex;
    c.origin = cv::Point2d(kTunnelX0, kTunnelY0);
    w_.ceilings.push_back(c);
  }

  void twinHalls()
  {
    // Identical halls of residence: A south of the road at x 6..28, B its half-turn image.
    Facade f;
    f.material = Facade::Material::Plaster;
    f.colour = cv::Scalar(172, 212, 232);
    f.trim = cv::Scalar(235, 240, 242);
    f.floor_h = 3.4;
    f.win_w = 1.3;
    f.win_h = 1.6;
    f.entrance_u = 11.0;
    f.sign = "RESIDENCE";
    f.sign_z = 3.3;
    f.sign_h = 0.4;
    f.sign_bg = cv::Scalar(90, 40, 40);
    f.posters = { { 17.0, 0.7, 1.5, 2.1, "LadyBird", "WELCOME" } };
    const int front = facade(f, 22.0, 12.0, "twin hall front");
    Facade plain = f;
    plain.entrance_u = -1.0;
    plain.sign.clear();
    plain.posters.clear();
    const int back = facade(plain, 22.0, 12.0, "twin hall back");
    const int ends = facade(plain, 12.0, 12.0, "twin hall ends");
    const std::size_t first = w_.walls.size();
    box(6.0, -21.0, 28.0, -9.0, 12.0, { back, ends, front, ends });
    b_.rotatedCopy(first, kTwinCentre);
  }

  void carPark()
  {
    // Bays x 57..72, y -21..-8, markings, three parked cars nose to the road.
    b_.groundRect(cv::Rect2d(57.0, -21.0, 15.0, 13.0), park_);
    for (double x = 57.5; x <= 71.6; x += 2.6)
      b_.groundRect(cv::Rect2d(x, -21.0, 0.1, 5.2), paint_);
    cv::RNG rng = b_.rng("cars");
    const double ppm = b_.ppm(kFacadePpm);
    const cv::Scalar colours[] = { { 30, 30, 160 }, { 160, 90, 30 }, { 200, 200, 200 },
                                   { 40, 40, 40 },  { 40, 120, 40 }, { 30, 150, 200 } };
    for (int bay = 0; bay < 5; ++bay)
    {
      if (rng.uniform(0.0, 1.0) < 0.35)
        continue;
      const cv::Scalar body = colours[rng.uniform(0, 6)];
      const double cx = 57.5 + 2.6 * bay + 1.3;
      const double x0 = cx - 0.9;
      const double x1 = cx + 0.9;
      const double y0 = -20.6;
      const double y1 = y0 + 4.3;
      const cv::Mat side = paint::carSide(4.3, 1.45, ppm, body, photos_.get("Storm"), rng);
      cv::Mat side_flipped;
      cv::flip(side, side_flipped, 1);
      const int east = b_.addTexture(side, ppm, false, false);
      const int west = b_.addTexture(side_flipped, ppm, false, false);
      const int front = b_.addTexture(paint::carEnd(1.8, 1.45, ppm, body, true), ppm, false, false);
      const int rear = b_.addTexture(paint::carEnd(1.8, 1.45, ppm, body, false), ppm, false, false);
      box(x0, y0, x1, y1, 1.45, { rear, east, front, west });
    }
  }

  void streetFurniture()
  {
    const double ppm = b_.ppm(kSpritePpm);
    const int lamp = b_.addTexture(paint::lampPost(0.7, 5.5, ppm), ppm, false, false);
    const Route& r = w_.route;
    const auto [dark0, dark1] =
        std::make_pair(r.nearestArcLength({ 80.0, kTunnelY0 - 2.0 }), r.nearestArcLength({ 80.0, kTunnelY1 + 2.0 }));
    for (double s = 4.0; s < r.length(); s += 18.0)
    {
      if (s > dark0 && s < dark1)
        continue;
      b_.sprite(r.offsetPoint(s, 5.3), 0.7, 5.5, lamp);
    }
  }

  void trees()
  {
    const double ppm = b_.ppm(kSpritePpm);
    constexpr int kKinds = 6;
    std::vector<int> kinds;
    const char* foliage[] = { "Blinds", "RainDrops", "GreenMeadow" };
    for (int k = 0; k < kKinds; ++k)
    {
      cv::RNG rng = b_.rng("tree " + std::to_string(k));
      const double width = rng.uniform(4.0, 6.0);
      const double height = rng.uniform(6.5, 9.5);
      kinds.push_back(b_.addTexture(
          paint::tree(width, height, ppm, photos_.get(foliage[k % 3]), photos_.get("Wood"), rng), ppm, false, false));
      kind_size_.emplace_back(width, height);
    }
    // Lawns and gaps between buildings (x, y, w, h) and how many trees each gets.
    struct Zone
    {
      cv::Rect2d r;
      int count;
    };
    const Zone zones[] = {
      { { -8.0, -22.0, 12.0, 14.0 }, 4 }, { { 29.5, -21.0, 6.0, 12.0 }, 2 }, { { 57.0, -26.0, 15.0, 4.0 }, 3 },
      { { -8.0, 45.5, 8.0, 10.0 }, 2 },   { { 9.0, 46.5, 10.0, 8.0 }, 2 },   { { 43.0, 46.0, 7.0, 9.0 }, 2 },
      { { 35.5, 12.0, 9.0, 12.0 }, 3 },   { { 65.0, 11.0, 5.5, 14.0 }, 2 },  { { 90.0, -6.0, 8.0, 12.0 }, 2 },
      { { 93.0, 10.0, 6.0, 16.0 }, 2 },   { { 76.0, 47.0, 10.0, 8.0 }, 2 },  { { -20.0, -12.0, 10.0, 8.0 }, 2 },
      { { -20.0, 40.0, 10.0, 8.0 }, 2 },
    };
    cv::RNG rng = b_.rng("tree placement");
    for (const Zone& z : zones)
      for (int i = 0; i < z.count; ++i)
      {
        const int k = rng.uniform(0, kKinds);
        const cv::Point2d p(z.r.x + rng.uniform(0.0, z.r.width), z.r.y + rng.uniform(0.0, z.r.height));
        b_.sprite(p, kind_size_[static_cast<std::size_t>(k)].first, kind_size_[static_cast<std::size_t>(k)].second,
                  kinds[static_cast<std::size_t>(k)]);
      }
  }

  void walkers()
  {
    const double ppm = b_.ppm(kPersonPpm);
    const char* tops[] = { "Blinds", "FreshFlower", "Storm", "Aqua", "TwoWings", "YellowFlower" };
    const char* bottoms[] = { "Storm", "Wood", "Dune" };
    struct Path
    {
      cv::Point2d p0, p1;
    };
    const Path paths[] = {
      { { 8.0, -4.6 }, { 40.0, -4.6 } },   // south pavement
      { { 33.0, -5.0 }, { 33.0, 5.0 } },   // over the zebra crossing
      { { 20.0, 4.6 }, { 62.0, 4.6 } },    // inner south pavement
      { { 10.0, 40.6 }, { 60.0, 40.6 } },  // north pavement
      { { -4.6, 6.0 }, { -4.6, 30.0 } },   // west pavement
      { { 84.6, -4.0 }, { 84.6, 5.0 } },   // by the cafe
    };
    cv::RNG rng = b_.rng("walkers");
    int k = 0;
    for (const Path& p : paths)
    {
      cv::RNG look = b_.rng("walker " + std::to_string(k));
      const double height = look.uniform(1.6, 1.9);
      const int tex =
          b_.addTexture(paint::person(0.62, height, ppm, photos_.get(tops[k % 6]), photos_.get(bottoms[k % 3]), look),
                        ppm, false, false);
      const double speed = rng.uniform(1.0, 1.5);
      const double phase = rng.uniform(0.0, 100.0);
      b_.walker(p.p0, p.p1, speed, phase, 0.62, height, tex);
      ++k;
    }
  }

  WorldBuilder& b_;
  World& w_;
  const PhotoLibrary& photos_;
  std::vector<std::pair<double, double>> kind_size_;
  int park_ = 0;
  int paint_ = 0;
};
}  // namespace

void buildCampus(WorldBuilder& builder)
{
  CampusBuilder(builder).build();
}

}  // namespace synth
}  // namespace omni_topo_slam
