#include "omni_topo_slam/synth/world.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "omni_topo_slam/synth/world_builder.h"

namespace omni_topo_slam
{
namespace synth
{
// Defined in campus_world.cpp, corridors_world.cpp and museum_world.cpp.
void buildCampus(WorldBuilder& builder);
void buildCorridors(WorldBuilder& builder);
void buildMuseum(WorldBuilder& builder);
/// The museum's photographs (museum_world.cpp).
PhotoPackage museumPhotos();

namespace
{
constexpr const char* kMatePackage = "mate-backgrounds";

/// FNV-1a of a purpose string, for independent random streams.
std::uint64_t purposeHash(const std::string& s)
{
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s)
  {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}
}  // namespace

std::uint64_t mixSeed(std::uint64_t x)
{
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

cv::Point2d Billboard::positionAt(double time) const
{
  const cv::Point2d d = p1 - p0;
  const double len = std::hypot(d.x, d.y);
  if (len <= 0.0 || speed <= 0.0)
    return p0;
  // Ping-pong: distance walked modulo a round trip, folded back on the way home.
  double s = std::fmod(phase + speed * time, 2.0 * len);
  if (s < 0.0)
    s += 2.0 * len;
  if (s > len)
    s = 2.0 * len - s;
  return p0 + d * (s / len);
}

const std::vector<std::string>& worldNames()
{
  static const std::vector<std::string> names = { "campus", "corridors", "museum" };
  return names;
}

namespace
{
[[noreturn]] void unknownWorld(const std::string& name)
{
  std::string known;
  for (const std::string& n : worldNames())
    known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("world: unknown world '" + name + "' (known: " + known + ")");
}
}  // namespace

PhotoPackage worldPhotos(const std::string& name)
{
  if (name == "campus" || name == "corridors")
    return PhotoPackage{ kMatePackage, kDefaultTextureDir, {} };
  if (name == "museum")
    return museumPhotos();
  unknownWorld(name);
}

World buildWorld(const std::string& name, std::uint64_t seed, double detail, const PhotoLibrary& photos)
{
  if (!(detail > 0.0) || detail > 1.0)
    throw std::invalid_argument("detail: must be in (0, 1] (got " + std::to_string(detail) + ")");
  World world;
  world.name = name;
  WorldBuilder builder(world, photos, seed, detail);
  if (name == "campus")
    buildCampus(builder);
  else if (name == "corridors")
    buildCorridors(builder);
  else if (name == "museum")
    buildMuseum(builder);
  else
    unknownWorld(name);
  return world;
}

// ---- WorldBuilder -----------------------------------------------------------------------------

WorldBuilder::WorldBuilder(World& world, const PhotoLibrary& photos, std::uint64_t seed, double detail)
  : world_(world), photos_(photos), seed_(seed), detail_(detail)
{
}

cv::RNG WorldBuilder::rng(const std::string& purpose) const
{
  std::uint64_t state = mixSeed(seed_ ^ mixSeed(purposeHash(purpose)));
  if (state == 0)
    state = 1;  // cv::RNG treats 0 specially
  return cv::RNG(state);
}

int WorldBuilder::addTexture(const cv::Mat& image, double px_per_metre, bool wrap_u, bool wrap_v)
{
  return world_.addTexture(Texture(image, px_per_metre, wrap_u, wrap_v));
}

void WorldBuilder::wall(const cv::Point2d& a, const cv::Point2d& b, double z0, double z1, int texture, double u0,
                        bool sunlit)
{
  WallSegment w;
  w.a = a;
  w.b = b;
  w.z0 = z0;
  w.z1 = z1;
  w.texture = texture;
  w.u0 = u0;
  w.sunlit = sunlit;
  world_.walls.push_back(w);
}

void WorldBuilder::polygon(const std::vector<cv::Point2d>& corners, double z0, double z1,
                           const std::vector<int>& side_textures, bool sunlit)
{
  if (side_textures.size() != corners.size())
    throw std::invalid_argument("WorldBuilder::polygon: one texture per side required");
  for (std::size_t i = 0; i < corners.size(); ++i)
    wall(corners[i], corners[(i + 1) % corners.size()], z0, z1, side_textures[i], 0.0, sunlit);
}

void WorldBuilder::sprite(const cv::Point2d& p, double width, double height, int texture)
{
  Billboard b;
  b.p0 = b.p1 = p;
  b.width = width;
  b.z1 = height;
  b.texture = texture;
  world_.billboards.push_back(b);
}

void WorldBuilder::walker(const cv::Point2d& p0, const cv::Point2d& p1, double speed, double phase, double width,
                          double height, int texture)
{
  Billboard b;
  b.p0 = p0;
  b.p1 = p1;
  b.speed = speed;
  b.phase = phase;
  b.width = width;
  b.z1 = height;
  b.texture = texture;
  b.moving = true;
  world_.billboards.push_back(b);
}

void WorldBuilder::rotatedCopy(std::size_t first_wall, const cv::Point2d& centre)
{
  const std::size_t end = world_.walls.size();
  for (std::size_t i = first_wall; i < end; ++i)
  {
    WallSegment w = world_.walls[i];
    w.a = 2.0 * centre - w.a;
    w.b = 2.0 * centre - w.b;
    world_.walls.push_back(w);
  }
}

void WorldBuilder::translatedCopy(std::size_t first_wall, const cv::Point2d& offset)
{
  const std::size_t end = world_.walls.size();
  for (std::size_t i = first_wall; i < end; ++i)
  {
    WallSegment w = world_.walls[i];
    w.a += offset;
    w.b += offset;
    world_.walls.push_back(w);
  }
}

void WorldBuilder::initGround(const cv::Rect2d& area, double cell, int fill)
{
  GroundLayer& g = world_.ground;
  g.origin = cv::Point2d(area.x, area.y);
  g.cell = cell;
  g.material.create(static_cast<int>(std::ceil(area.height / cell)), static_cast<int>(std::ceil(area.width / cell)),
                    CV_8U);
  g.material.setTo(fill);
  g.outside_material = fill;
}

int WorldBuilder::addGroundMaterial(int texture)
{
  world_.ground.textures.push_back(texture);
  return static_cast<int>(world_.ground.textures.size()) - 1;
}

cv::Point WorldBuilder::toCell(const cv::Point2d& p) const
{
  const GroundLayer& g = world_.ground;
  return cv::Point(static_cast<int>(std::lround((p.x - g.origin.x) / g.cell)),
                   static_cast<int>(std::lround((p.y - g.origin.y) / g.cell)));
}

void WorldBuilder::groundPolyline(const std::vector<cv::Point2d>& pts, bool closed, double width, int m)
{
  std::vector<cv::Point> cells;
  cells.reserve(pts.size());
  for (const cv::Point2d& p : pts)
    cells.push_back(toCell(p));
  const int thickness = std::max(1, static_cast<int>(std::lround(width / world_.ground.cell)));
  cv::polylines(world_.ground.material, cells, closed, cv::Scalar(m), thickness, cv::LINE_8);
}

void WorldBuilder::groundPolygon(const std::vector<cv::Point2d>& pts, int m)
{
  std::vector<cv::Point> cells;
  cells.reserve(pts.size());
  for (const cv::Point2d& p : pts)
    cells.push_back(toCell(p));
  cv::fillPoly(world_.ground.material, std::vector<std::vector<cv::Point>>{ cells }, cv::Scalar(m));
}

void WorldBuilder::groundRect(const cv::Rect2d& r, int m)
{
  groundPolygon({ { r.x, r.y }, { r.x + r.width, r.y }, { r.x + r.width, r.y + r.height }, { r.x, r.y + r.height } },
                m);
}

}  // namespace synth
}  // namespace omni_topo_slam
