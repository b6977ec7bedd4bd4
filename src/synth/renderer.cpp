#include "omni_topo_slam/synth/renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <opencv2/core/utility.hpp>

namespace omni_topo_slam
{
namespace synth
{
namespace
{
constexpr int kMinWidth = 16;
constexpr int kMinHeight = 8;
/// Surfaces closer than this to the camera are not drawn (m).
constexpr double kNearPlane = 0.3;
/// Lower bound on cos(incidence) when estimating the footprint on oblique walls.
constexpr double kMinIncidenceCos = 0.15;
constexpr float kInf = std::numeric_limits<float>::infinity();

/// What a column's ray hits: a wall or a sprite, at distance t.
struct Hit
{
  double t;
  double u;        ///< texture u (m)
  double cos_inc;  ///< |cos| of the angle between the ray and the surface normal
  int index;       ///< wall or billboard index
  bool sprite;
};

/// A sprite placed for this render.
struct PlacedSprite
{
  cv::Point2d centre;
  const Billboard* billboard;
};

inline double cross(const cv::Point2d& a, const cv::Point2d& b)
{
  return a.x * b.y - a.y * b.x;
}

/// Ray-rectangle slab test; returns false when the ray (t > 0) misses.
bool rayRect(const cv::Point2d& o, const cv::Point2d& d, const cv::Rect2d& r, double& tin, double& tout)
{
  tin = 0.0;
  tout = std::numeric_limits<double>::infinity();
  const double lo[2] = { r.x, r.y };
  const double hi[2] = { r.x + r.width, r.y + r.height };
  const double oo[2] = { o.x, o.y };
  const double dd[2] = { d.x, d.y };
  for (int k = 0; k < 2; ++k)
  {
    if (std::abs(dd[k]) < 1e-12)
    {
      if (oo[k] < lo[k] || oo[k] > hi[k])
        return false;
      continue;
    }
    double t0 = (lo[k] - oo[k]) / dd[k];
    double t1 = (hi[k] - oo[k]) / dd[k];
    if (t0 > t1)
      std::swap(t0, t1);
    tin = std::max(tin, t0);
    tout = std::min(tout, t1);
  }
  return tout > tin;
}

/**
 * The ground colour at map point p for a pixel footprint of `footprint` metres. The materials of
 * the four nearest raster cells are blended bilinearly, so that boundaries (road markings, kerbs)
 * are smooth ramps rather than cell-sized staircases.
 */
cv::Vec3f groundColour(const World& world, const cv::Point2d& p, double footprint)
{
  const GroundLayer& g = world.ground;
  const double gx = (p.x - g.origin.x) / g.cell - 0.5;
  const double gy = (p.y - g.origin.y) / g.cell - 0.5;
  const int cx = static_cast<int>(std::floor(gx));
  const int cy = static_cast<int>(std::floor(gy));
  const float ax = static_cast<float>(gx - cx);
  const float ay = static_cast<float>(gy - cy);
  const int ids[4] = { g.cellMaterial(cx, cy), g.cellMaterial(cx + 1, cy), g.cellMaterial(cx, cy + 1),
                       g.cellMaterial(cx + 1, cy + 1) };
  const float weights[4] = { (1.f - ax) * (1.f - ay), ax * (1.f - ay), (1.f - ax) * ay, ax * ay };
  auto sampleMaterial = [&](int id) {
    const Texture& tex = world.textures[static_cast<std::size_t>(g.textures[static_cast<std::size_t>(id)])];
    return tex.sample(p.x, -p.y, tex.levelFor(footprint));
  };
  if (ids[0] == ids[1] && ids[0] == ids[2] && ids[0] == ids[3])
    return sampleMaterial(ids[0]);
  cv::Vec3f sum(0.f, 0.f, 0.f);
  for (int i = 0; i < 4; ++i)
  {
    bool seen = false;
    for (int j = 0; j < i; ++j)
      seen = seen || ids[j] == ids[i];
    if (seen)
      continue;
    float w = 0.f;
    for (int j = i; j < 4; ++j)
      if (ids[j] == ids[i])
        w += weights[j];
    if (w > 0.f)
      sum += w * sampleMaterial(ids[i]);
  }
  return sum;
}

inline void put(uchar* px, const cv::Vec3f& c)
{
  px[0] = cv::saturate_cast<uchar>(c[0]);
  px[1] = cv::saturate_cast<uchar>(c[1]);
  px[2] = cv::saturate_cast<uchar>(c[2]);
}
}  // namespace

PanoramaRenderer::PanoramaRenderer(int width, int height) : width_(width), height_(height)
{
  if (width < kMinWidth || width % 2 != 0)
    throw std::invalid_argument("width: must be an even number >= " + std::to_string(kMinWidth) + " (got " +
                                std::to_string(width) + ")");
  if (height < kMinHeight)
    throw std::invalid_argument("height: must be >= " + std::to_string(kMinHeight) + " (got " + std::to_string(height) +
                                ")");
  focal_ = width / (2.0 * M_PI);
  column_azimuth_.resize(static_cast<std::size_t>(width));
  for (int x = 0; x < width; ++x)
    column_azimuth_[static_cast<std::size_t>(x)] = azimuthOfColumn(x);
  row_tan_.resize(static_cast<std::size_t>(height));
  for (int y = 0; y < height; ++y)
    row_tan_[static_cast<std::size_t>(y)] = tanElevationOfRow(y);
}

double PanoramaRenderer::azimuthOfColumn(double x) const
{
  return M_PI - 2.0 * M_PI * (x + 0.5) / width_;
}

double PanoramaRenderer::columnOfAzimuth(double alpha) const
{
  double x = (M_PI - alpha) * width_ / (2.0 * M_PI) - 0.5;
  x = std::fmod(x, static_cast<double>(width_));
  if (x < 0.0)
    x += width_;
  return x < width_ ? x : x - width_;  // -tiny + W rounds to W
}

double PanoramaRenderer::tanElevationOfRow(double y) const
{
  return (0.5 * height_ - (y + 0.5)) / focal_;
}

cv::Mat PanoramaRenderer::render(const World& world, const Pose2D& pose, double time, const Lighting& lighting,
                                 const RenderFlags& flags) const
{
  const int W = width_;
  const int H = height_;
  const double f = focal_;
  const double cam_h = world.camera_height;
  const cv::Point2d o(pose.x, pose.y);
  const cv::Point2d sun(std::cos(lighting.sun_azimuth), std::sin(lighting.sun_azimuth));

  std::vector<PlacedSprite> sprites;
  sprites.reserve(world.billboards.size());
  for (const Billboard& b : world.billboards)
    if (!b.moving || flags.occluders)
      sprites.push_back({ b.positionAt(time), &b });

  // Per wall: length and the sun factor of each side (front, back).
  struct WallInfo
  {
    double len;
    cv::Point2d normal;
    float shade_front;
    float shade_back;
  };
  std::vector<WallInfo> wall_info(world.walls.size());
  for (std::size_t i = 0; i < world.walls.size(); ++i)
  {
    const WallSegment& w = world.walls[i];
    const cv::Point2d e = w.b - w.a;
    const double len = std::hypot(e.x, e.y);
    const cv::Point2d n = len > 0 ? cv::Point2d(e.y / len, -e.x / len) : cv::Point2d(0, 0);
    const auto shade = [&](const cv::Point2d& side) {
      if (!w.sunlit)
        return 1.f;
      const double lambert = std::max(0.0, side.dot(sun));
      return static_cast<float>(1.0 - lighting.sun_strength * (1.0 - lambert));
    };
    wall_info[i] = { len, n, shade(n), shade(-n) };
  }

  const bool hazy = world.haze_distance > 0.0;
  const cv::Vec3f haze = world.haze_colour;
  auto hazed = [&](const cv::Vec3f& c, double d) {
    if (!hazy)
      return c;
    const float keep = static_cast<float>(std::exp(-d / world.haze_distance));
    return keep * c + (1.f - keep) * haze;
  };

  // Per row: where a ray below the horizon meets the ground, and the haze there; the elevation
  // of rays above it (for the sky). These do not depend on the column.
  std::vector<double> ground_d(static_cast<std::size_t>(H), 0.0);
  std::vector<double> ground_footprint(static_cast<std::size_t>(H), 0.0);
  std::vector<float> ground_keep(static_cast<std::size_t>(H), 1.f);
  std::vector<double> sky_v(static_cast<std::size_t>(H), 0.0);
  for (int y = 0; y < H; ++y)
  {
    const double tan_y = row_tan_[static_cast<std::size_t>(y)];
    if (tan_y < 0.0)
    {
      const double d = cam_h / -tan_y;
      ground_d[static_cast<std::size_t>(y)] = d;
      ground_footprint[static_cast<std::size_t>(y)] = d / f * std::sqrt(d / cam_h);
      if (hazy)
        ground_keep[static_cast<std::size_t>(y)] = static_cast<float>(std::exp(-d / world.haze_distance));
    }
    else
    {
      sky_v[static_cast<std::size_t>(y)] = 0.5 * M_PI - std::atan(tan_y);
    }
  }

  cv::Mat columns(W, H, CV_8UC3);  // one row per panorama column, transposed at the end
  const Texture* sky = world.sky_texture >= 0 ? &world.textures[static_cast<std::size_t>(world.sky_texture)] : nullptr;
  const int sky_level = sky ? sky->levelFor(1.0 / f) : 0;

  cv::parallel_for_(cv::Range(0, W), [&](const cv::Range& range) {
    std::vector<Hit> hits;
    std::vector<float> depth(static_cast<std::size_t>(H));
    for (int x = range.start; x < range.end; ++x)
    {
      uchar* out = columns.ptr<uchar>(x);
      const double phi = pose.yaw + column_azimuth_[static_cast<std::size_t>(x)];
      const cv::Point2d dir(std::cos(phi), std::sin(phi));
      std::fill(depth.begin(), depth.end(), kInf);
      int filled = 0;

      // 1. Everything vertical the ray crosses, nearest first.
      hits.clear();
      for (std::size_t i = 0; i < world.walls.size(); ++i)
      {
        const WallSegment& w = world.walls[i];
        const cv::Point2d e = w.b - w.a;
        const double denom = cross(dir, e);
        if (std::abs(denom) < 1e-12)
          continue;
        const cv::Point2d ao = w.a - o;
        const double t = cross(ao, e) / denom;
        const double s = cross(ao, dir) / denom;
        if (t > kNearPlane && s >= 0.0 && s <= 1.0)
          hits.push_back(
              { t, w.u0 + s * wall_info[i].len, std::abs(denom) / wall_info[i].len, static_cast<int>(i), false });
      }
      for (std::size_t i = 0; i < sprites.size(); ++i)
      {
        const cv::Point2d rel = sprites[i].centre - o;
        const double along = rel.dot(dir);
        const double half = 0.5 * sprites[i].billboard->width;
        if (along <= kNearPlane)
          continue;
        // > 0: the sprite centre is left of the ray, so the ray passes right of the centre.
        const double lateral = cross(dir, rel);
        if (std::abs(lateral) > half)
          continue;
        hits.push_back({ along, half + lateral, 1.0, static_cast<int>(i), true });
      }
      std::sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) { return a.t < b.t; });

      // 2. Walls and sprites: each row takes the nearest surface covering it (alpha-tested).
      for (const Hit& hit : hits)
      {
        if (filled == H)
          break;
        double z0, z1;
        const Texture* tex;
        float shade = 1.f;
        double v_top;  // texture v at z = 0 is v_top (v grows downwards)
        double v_scale = 1.0;
        int level;
        if (hit.sprite)
        {
          const Billboard& b = *sprites[static_cast<std::size_t>(hit.index)].billboard;
          z0 = b.z0;
          z1 = b.z1;
          tex = &world.textures[static_cast<std::size_t>(b.texture)];
          v_scale = tex->heightMetres() / (b.z1 - b.z0);
          v_top = b.z1 * v_scale;
          level = tex->levelFor(hit.t / f);
        }
        else
        {
          const WallSegment& w = world.walls[static_cast<std::size_t>(hit.index)];
          const WallInfo& info = wall_info[static_cast<std::size_t>(hit.index)];
          z0 = w.z0;
          z1 = w.z1;
          tex = &world.textures[static_cast<std::size_t>(w.texture)];
          v_top = tex->heightMetres();
          const bool front = (o - w.a).dot(info.normal) >= 0.0;
          shade = front ? info.shade_front : info.shade_back;
          level = tex->levelFor(hit.t / f / std::sqrt(std::max(hit.cos_inc, kMinIncidenceCos)));
        }
        // Rows whose ray height at distance t lies in [z0, z1].
        const int y_first = std::max(0, static_cast<int>(std::ceil(0.5 * H - f * (z1 - cam_h) / hit.t - 0.5)));
        const int y_last = std::min(H - 1, static_cast<int>(std::floor(0.5 * H - f * (z0 - cam_h) / hit.t - 0.5)));
        const bool alpha = tex->hasAlpha();
        const float haze_keep = hazy ? static_cast<float>(std::exp(-hit.t / world.haze_distance)) : 1.f;
        for (int y = y_first; y <= y_last; ++y)
        {
          if (depth[static_cast<std::size_t>(y)] != kInf)
            continue;
          const double z = cam_h + hit.t * row_tan_[static_cast<std::size_t>(y)];
          const double v = v_top - z * v_scale;
          if (alpha && !tex->opaque(hit.u, v))
            continue;
          cv::Vec3f c = tex->sample(hit.u, v, level) * shade;
          if (hazy)
            c = haze_keep * c + (1.f - haze_keep) * haze;
          put(out + 3 * y, c);
          depth[static_cast<std::size_t>(y)] = static_cast<float>(hit.t);
          ++filled;
        }
      }

      // 3. Ceilings (above the horizon), where nearer than the wall found for that row.
      const int horizon = H / 2;  // rows < horizon look up (H even or odd: tan > 0 there)
      for (const CeilingRegion& ceil : world.ceilings)
      {
        double tin, tout;
        if (ceil.height <= cam_h || !rayRect(o, dir, ceil.rect, tin, tout))
          continue;
        const Texture& tex = world.textures[static_cast<std::size_t>(ceil.texture)];
        const double dz = ceil.height - cam_h;
        for (int y = 0; y < horizon; ++y)
        {
          const double tan_y = row_tan_[static_cast<std::size_t>(y)];
          if (tan_y <= 0.0)
            continue;
          const double d = dz / tan_y;
          if (d < tin || d > tout || d >= depth[static_cast<std::size_t>(y)] || d < kNearPlane)
            continue;
          const cv::Point2d p = o + d * dir - ceil.origin;
          const double u = ceil.swap_axes ? p.y : p.x;
          const double v = ceil.swap_axes ? p.x : p.y;
          const int level = tex.levelFor(d / f * std::sqrt(d / dz));
          if (depth[static_cast<std::size_t>(y)] == kInf)
            ++filled;
          put(out + 3 * y, hazed(tex.sample(u, v, level), d));
          depth[static_cast<std::size_t>(y)] = static_cast<float>(d);
        }
      }
      if (filled == H)
        continue;

      // 4. Whatever is left: the ground below the horizon, the sky above it.
      double az = std::fmod(phi, 2.0 * M_PI);
      if (az < 0.0)
        az += 2.0 * M_PI;
      for (int y = 0; y < H; ++y)
      {
        const std::size_t yi = static_cast<std::size_t>(y);
        if (depth[yi] != kInf)
          continue;
        if (row_tan_[yi] < 0.0)
        {
          const cv::Vec3f c = groundColour(world, o + ground_d[yi] * dir, ground_footprint[yi]);
          put(out + 3 * y, hazy ? ground_keep[yi] * c + (1.f - ground_keep[yi]) * haze : c);
        }
        else if (sky)
        {
          put(out + 3 * y, sky->sample(az, sky_v[yi], sky_level));
        }
        else
        {
          put(out + 3 * y, cv::Vec3f(0.f, 0.f, 0.f));
        }
      }
    }
  });

  cv::Mat image;
  cv::transpose(columns, image);

  // Lighting transfer curve, one lookup table per channel.
  cv::Mat lut(1, 256, CV_8UC3);
  for (int i = 0; i < 256; ++i)
    for (int c = 0; c < 3; ++c)
    {
      const double lin = std::min(1.0, lighting.gain * lighting.cast[c] * i / 255.0);
      lut.at<cv::Vec3b>(0, i)[c] = cv::saturate_cast<uchar>(255.0 * std::pow(lin, lighting.gamma));
    }
  cv::LUT(image, lut, image);

  if (flags.noise_sigma > 0.0)
  {
    cv::RNG rng(flags.noise_seed);
    cv::Mat noise(H, W, CV_16SC3);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, flags.noise_sigma);
    cv::add(image, noise, image, cv::noArray(), CV_8U);
  }
  return image;
}

}  // namespace synth
}  // namespace omni_topo_slam
