// The front end on real photographs: three 360-degree equirectangular panoramas of rooms whose walls
// carry photographs of real places (Debian package lomiri-wallpapers-16.04), painted plain
// everywhere else, as a dual-fisheye camera records them: dim indoor exposure, sensor noise
// resampled by the stitching, JPEG. Two panoramas of one room 12 cm apart must join; the third,
// of another room, must not.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "omni_topo_slam/core/pipeline.h"
#include "omni_topo_slam/synth/paint.h"

using namespace omni_topo_slam;

namespace
{
constexpr const char* kPhotoDir = "/usr/share/backgrounds/";  // lomiri-wallpapers-16.04
constexpr const char* kPhotoPackage = "lomiri-wallpapers-16.04";

// ---- the rooms -------------------------------------------------------------------------------
constexpr int kWidth = 2048;  // the panoramas: 2048 x 1024 equirectangular, as the camera writes them
constexpr int kHeight = 1024;
constexpr double kRoomHeight = 2.6;    // m
constexpr double kCameraHeight = 1.5;  // m: on a tripod or a robot's mast
constexpr double kWallPpm = 150.0;     // texels per metre on the walls
constexpr double kCeilingPpm = 50.0;   // and on the ceiling and floor
constexpr double kPhotoWidth = 1.4;    // m: the photographs on the walls (a large print)
constexpr double kPhotoHeight = 0.95;
constexpr double kPhotoBottom = 1.0;     // m above the floor
const cv::Scalar kPaint(196, 204, 208);  // BGR: pale grey-beige walls
const cv::Scalar kWhite(235, 238, 240);  // skirting, window and door frames
const cv::Scalar kCeilingPaint(225, 228, 230);
const cv::Scalar kFloor(90, 110, 140);

/// A room: the photos on its four walls, the view out of its window, its floor plan.
struct RoomSpec
{
  std::vector<std::string> photos;  ///< one per wall
  std::string view;                 ///< what the window shows
  double width;                     ///< m along x
  double depth;                     ///< m along y
};

/// A room made of textures: four walls seen from inside (u to the right, row 0 at the ceiling),
/// the ceiling and the floor (u along x, row 0 at the largest y), in linear light (CV_32FC3).
struct Room
{
  double width = 0.0, depth = 0.0;
  std::vector<cv::Mat> walls;
  cv::Mat ceiling, floor;
};

/// The room's corners seen from above, wall k running from corner k to corner k + 1 with the room on its left.
std::vector<cv::Point2d> corners(double width, double depth)
{
  return { { width / 2, -depth / 2 }, { width / 2, depth / 2 }, { -width / 2, depth / 2 }, { -width / 2, -depth / 2 } };
}

/// The lamp: a pendant in the middle of the ceiling. Walls get its light with the cosine law and
/// the square of the distance, plus the light the room reflects (kAmbient of the lamp's light at 2 m).
const cv::Point3d kLamp(0.0, 0.0, kRoomHeight - 0.35);
constexpr double kAmbient = 0.55;
constexpr double kLampAtTwoMetres = 4.0;  // m^2: 1 / r^2 scaled so that a wall 2 m away gets 1
constexpr double kMaxLight = 1.5;

/// Multiplies a BGR canvas by the light at each texel: `at(u, v)` is the texel's point in the room.
cv::Mat lit(const cv::Mat& canvas, double ppm, const std::function<cv::Point3d(double, double)>& at,
            const cv::Point3d& normal, const cv::Point3d& light)
{
  cv::Mat out;
  canvas.convertTo(out, CV_32FC3);
  for (int y = 0; y < out.rows; ++y)
  {
    for (int x = 0; x < out.cols; ++x)
    {
      const cv::Point3d to_light = light - at((x + 0.5) / ppm, (out.rows - y - 0.5) / ppm);
      const double r2 = to_light.dot(to_light);
      const double cosine = std::max(0.0, normal.dot(to_light) / std::sqrt(r2));
      const double light_level = kAmbient + (1.0 - kAmbient) * std::min(kMaxLight, kLampAtTwoMetres * cosine / r2);
      out.at<cv::Vec3f>(y, x) *= static_cast<float>(light_level);
    }
  }
  return out;
}

/// The room's textures; false (and a message) when a photo is missing.
bool buildRoom(const RoomSpec& spec, Room& room, std::string& missing)
{
  const auto read = [&](const std::string& name) {
    cv::Mat photo = cv::imread(std::string(kPhotoDir) + name, cv::IMREAD_COLOR);
    if (photo.empty())
      missing = std::string(kPhotoDir) + name;
    return photo;
  };
  room.width = spec.width;
  room.depth = spec.depth;
  const auto c = corners(spec.width, spec.depth);
  for (int k = 0; k < 4; ++k)
  {
    const cv::Point2d a = c[static_cast<std::size_t>(k)], b = c[static_cast<std::size_t>((k + 1) % 4)];
    const double length = cv::norm(b - a);
    synth::paint::Canvas wall(length, kRoomHeight, kWallPpm, kPaint);
    wall.fill(0.0, 0.0, length, 0.08, kWhite);  // skirting board
    double photo_u = 0.25 * (length - kPhotoWidth);
    if (k == 0)
    {
      // A window with its frame and a mullion, then the photo further along.
      const cv::Mat view = read(spec.view);
      if (view.empty())
        return false;
      const double u = 0.1 * length;
      wall.frame(u - 0.05, 0.85, u + 1.35, 2.25, 0.06, kWhite);
      wall.photo(u, 0.9, u + 1.3, 2.2, view, cv::Rect2d(0.2, 0.1, 0.5, 0.6));
      wall.fill(u + 0.62, 0.9, u + 0.68, 2.2, kWhite);
      photo_u = 0.75 * (length - kPhotoWidth);
    }
    else if (k == 2)
    {
      // A door, painted a shade darker, with its frame and handle.
      const double u = 0.15 * length;
      wall.frame(u - 0.05, 0.0, u + 0.9, 2.1, 0.05, kWhite);
      wall.fill(u, 0.0, u + 0.85, 2.05, kPaint * 0.9);
      wall.disc(u + 0.75, 1.0, 0.03, cv::Scalar(60, 60, 60));
      photo_u = 0.65 * (length - kPhotoWidth);
    }
    const cv::Mat photo = read(spec.photos[static_cast<std::size_t>(k)]);
    if (photo.empty())
      return false;
    const double h = kPhotoHeight * (k % 2 ? 1.0 : 0.9);
    wall.frame(photo_u - 0.04, kPhotoBottom - 0.04, photo_u + kPhotoWidth + 0.04, kPhotoBottom + h + 0.04, 0.04,
               cv::Scalar(40, 40, 45));
    wall.photo(photo_u, kPhotoBottom, photo_u + kPhotoWidth, kPhotoBottom + h, photo, cv::Rect2d(0.0, 0.0, 1.0, 1.0));
    const cv::Point2d along = (b - a) / length;
    const cv::Point3d inwards(-along.y, along.x, 0.0);
    room.walls.push_back(lit(
        wall.image(), kWallPpm,
        [&](double u, double z) { return cv::Point3d(a.x + along.x * u, a.y + along.y * u, z); }, inwards, kLamp));
  }
  // The ceiling gets the light the walls reflect, most of it in the middle; the lamp's rose.
  synth::paint::Canvas ceiling(spec.width, spec.depth, kCeilingPpm, kCeilingPaint);
  ceiling.disc(spec.width / 2, spec.depth / 2, 0.12, cv::Scalar(250, 250, 250));
  room.ceiling = lit(
      ceiling.image(), kCeilingPpm,
      [&](double u, double v) { return cv::Point3d(u - spec.width / 2, v - spec.depth / 2, kRoomHeight); },
      cv::Point3d(0.0, 0.0, -1.0), cv::Point3d(0.0, 0.0, 0.3));
  synth::paint::Canvas floor(spec.width, spec.depth, kCeilingPpm, kFloor);
  room.floor = lit(
      floor.image(), kCeilingPpm,
      [&](double u, double v) { return cv::Point3d(u - spec.width / 2, v - spec.depth / 2, 0.0); },
      cv::Point3d(0.0, 0.0, 1.0), kLamp);
  return true;
}

cv::Vec3f bilinear(const cv::Mat& texture, double x, double y)
{
  x = std::clamp(x - 0.5, 0.0, texture.cols - 1.001);
  y = std::clamp(y - 0.5, 0.0, texture.rows - 1.001);
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const float ax = static_cast<float>(x - x0), ay = static_cast<float>(y - y0);
  const cv::Vec3f* r0 = texture.ptr<cv::Vec3f>(y0);
  const cv::Vec3f* r1 = texture.ptr<cv::Vec3f>(y0 + 1);
  return (r0[x0] * (1.f - ax) + r0[x0 + 1] * ax) * (1.f - ay) + (r1[x0] * (1.f - ax) + r1[x0 + 1] * ax) * ay;
}

/// What the camera at `eye` sees along the unit direction `ray`.
cv::Vec3f trace(const Room& room, const cv::Point3d& eye, const cv::Point3d& ray)
{
  double nearest = std::numeric_limits<double>::infinity();
  cv::Vec3f colour(0.f, 0.f, 0.f);
  if (ray.z != 0.0)
  {
    const bool up = ray.z > 0.0;
    nearest = ((up ? kRoomHeight : 0.0) - eye.z) / ray.z;
    const cv::Point3d p = eye + nearest * ray;
    colour = bilinear(up ? room.ceiling : room.floor, (p.x + room.width / 2) * kCeilingPpm,
                      (room.depth / 2 - p.y) * kCeilingPpm);
  }
  const auto c = corners(room.width, room.depth);
  for (std::size_t k = 0; k < 4; ++k)
  {
    const cv::Point2d a = c[k], b = c[(k + 1) % 4];
    const cv::Point2d along = (b - a) / cv::norm(b - a);
    const cv::Point2d inwards(-along.y, along.x);
    const double towards = inwards.x * ray.x + inwards.y * ray.y;
    if (towards >= 0.0)
      continue;  // the ray leaves this wall's side
    const double t = (inwards.x * (a.x - eye.x) + inwards.y * (a.y - eye.y)) / towards;
    if (t <= 0.0 || t >= nearest)
      continue;
    nearest = t;
    const cv::Point3d p = eye + t * ray;
    const double u = (p.x - a.x) * along.x + (p.y - a.y) * along.y;
    colour = bilinear(room.walls[k], u * kWallPpm, (kRoomHeight - p.z) * kWallPpm);
  }
  return colour;
}

/// Direction of panorama pixel (x, y) for a camera turned by `yaw`: x is the azimuth (the
/// package's convention, pi - 2 pi (x + 0.5) / W from the heading), y the elevation.
cv::Point3d rayOf(double x, double y, double yaw)
{
  const double elevation = CV_PI / 2 - CV_PI * (y + 0.5) / kHeight;
  const double azimuth = yaw + CV_PI - 2.0 * CV_PI * (x + 0.5) / kWidth;
  return { std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth), std::sin(elevation) };
}

/// The noise-free equirectangular panorama seen from `pose` (linear light, CV_32FC3).
cv::Mat render(const Room& room, const Pose2D& pose)
{
  cv::Mat out(kHeight, kWidth, CV_32FC3);
  const cv::Point3d eye(pose.x, pose.y, kCameraHeight);
  cv::parallel_for_(cv::Range(0, kHeight), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y)
      for (int x = 0; x < kWidth; ++x)
        out.at<cv::Vec3f>(y, x) = trace(room, eye, rayOf(x, y, pose.yaw));
  });
  return out;
}

// ---- the camera ------------------------------------------------------------------------------
// Two back-to-back fisheye lenses (equidistant, 190 degrees), each on a sensor of kLensPixels
// square, stitched into the equirectangular image. The sensor noise lives on the sensors' pixels,
// and the stitching resamples it: near the zenith and nadir one sensor pixel covers many
// panorama columns, so the noise there is stretched into streaks, as in real stitched panoramas.
constexpr int kLensPixels = 1088;        // a lens circle as wide as the panorama is high, about
constexpr double kLensHalfAngle = 95.0;  // degrees
constexpr double kExposure = 0.5;        // a dim room: the walls at about 40 % of white
constexpr double kShotNoise = 6.0;       // grey levels at white, growing with sqrt(level)
constexpr double kReadNoise = 2.0;       // grey levels
constexpr double kDenoiseSigma = 1.0;    // px on the sensor: the camera's noise reduction leaves blotches
constexpr int kJpegQuality = 80;

/// Unit-variance noise as the two sensors record it, resampled onto the panorama grid.
cv::Mat stitchedNoise(cv::RNG& rng)
{
  std::vector<cv::Mat> sensors(2);
  for (auto& s : sensors)
  {
    s.create(kLensPixels, kLensPixels, CV_32FC1);
    rng.fill(s, cv::RNG::NORMAL, 0.0, 1.0);
    cv::GaussianBlur(s, s, cv::Size(), kDenoiseSigma);
    cv::Scalar mean, sd;
    cv::meanStdDev(s, mean, sd);
    s *= 1.0 / sd[0];
  }
  const double f = 0.5 * kLensPixels / (kLensHalfAngle * CV_PI / 180.0);  // px per radian
  cv::Mat map_x(kHeight, kWidth, CV_32FC1), map_y(kHeight, kWidth, CV_32FC1), front(kHeight, kWidth, CV_8UC1);
  for (int y = 0; y < kHeight; ++y)
  {
    for (int x = 0; x < kWidth; ++x)
    {
      const cv::Point3d v = rayOf(x, y, 0.0);
      const bool is_front = v.x >= 0.0;  // the front lens looks along +x, the back one along -x
      const double side = is_front ? v.y : -v.y;
      const double theta = std::acos(std::clamp(is_front ? v.x : -v.x, -1.0, 1.0));
      const double r = std::hypot(side, v.z);
      map_x.at<float>(y, x) = static_cast<float>(0.5 * kLensPixels - 0.5 + (r > 0.0 ? f * theta * side / r : 0.0));
      map_y.at<float>(y, x) = static_cast<float>(0.5 * kLensPixels - 0.5 - (r > 0.0 ? f * theta * v.z / r : 0.0));
      front.at<uchar>(y, x) = is_front ? 255 : 0;
    }
  }
  cv::Mat from_front, from_back;
  cv::remap(sensors[0], from_front, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REFLECT);
  cv::remap(sensors[1], from_back, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REFLECT);
  from_front.copyTo(from_back, front);
  return from_back;
}

/// The photograph the camera writes of `radiance`: exposure, noise, 8 bits, JPEG.
cv::Mat photograph(const cv::Mat& radiance, std::uint64_t seed)
{
  cv::RNG rng(seed);
  const cv::Mat noise = stitchedNoise(rng);
  cv::Mat out(radiance.size(), CV_8UC3);
  for (int y = 0; y < out.rows; ++y)
  {
    for (int x = 0; x < out.cols; ++x)
    {
      const cv::Vec3f v = radiance.at<cv::Vec3f>(y, x) * static_cast<float>(kExposure);
      const double level = std::max(0.0, (v[0] + v[1] + v[2]) / 3.0);
      const float e = noise.at<float>(y, x) *
                      static_cast<float>(std::sqrt(kShotNoise * kShotNoise * level / 255.0 + kReadNoise * kReadNoise));
      for (int c = 0; c < 3; ++c)
        out.at<cv::Vec3b>(y, x)[c] = cv::saturate_cast<uchar>(v[c] + e);
    }
  }
  std::vector<uchar> jpeg;
  cv::imencode(".jpg", out, jpeg, { cv::IMWRITE_JPEG_QUALITY, kJpegQuality });
  return cv::imdecode(jpeg, cv::IMREAD_COLOR);
}

/// Whether the noise-free grey panorama has structure (an edge, a print, a frame) within
/// `radius` px of `p`: its local range over a 9 x 9 window exceeds kStructureLevels somewhere
/// there. Smooth shading is no structure.
constexpr double kStructureLevels = 8.0;
bool onStructure(const cv::Mat& range, const cv::Point2f& p, double radius)
{
  const int r = static_cast<int>(std::ceil(radius));
  for (int dy = -r; dy <= r; ++dy)
  {
    const int y = static_cast<int>(std::lround(p.y)) + dy;
    if (y < 0 || y >= range.rows)
      continue;
    for (int dx = -r; dx <= r; ++dx)
    {
      if (dx * dx + dy * dy > r * r)
        continue;
      const int x = ((static_cast<int>(std::lround(p.x)) + dx) % range.cols + range.cols) % range.cols;
      if (range.at<uchar>(y, x) > kStructureLevels)
        return true;
    }
  }
  return false;
}

/// The 9 x 9 local range (dilation - erosion) of the noise-free grey panorama.
cv::Mat structureOf(const cv::Mat& radiance)
{
  cv::Mat bgr, grey, hi, lo, range;
  radiance.convertTo(bgr, CV_8UC3, kExposure);
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  const cv::Mat box = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(9, 9));
  cv::dilate(grey, hi, box, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  cv::erode(grey, lo, box, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  cv::subtract(hi, lo, range);
  return range;
}

const RoomSpec kLivingRoom{ { "Wine_by_Jakkub_Mede.jpg", "friends_by_Aitzol_Berasategi.jpg",
                              "greentock_by_Peter_Nerlich.jpg", "free_by_Peter_Nerlich.jpg" },
                            "aitzgorri_by_Aitzol_Berasategi.jpg",
                            5.0,
                            4.0 };
const RoomSpec kStudy{ { "Picture_0B_by_freespace.jpg", "Picture_1A_by_freespace.jpg", "Bridge_by_Sander_Klootwijk.jpg",
                         "life_by_Aitzol_Berasategi.jpg" },
                       "picosdeeuropa_by_Aitzol_Berasategi.jpg",
                       4.4,
                       3.6 };

/// The three panoramas and what the test needs of them, made once.
struct Shots
{
  bool ok = false;
  std::string missing;
  cv::Mat first, second, other;                    ///< the photographs
  cv::Mat first_range, second_range, other_range;  ///< structure of the noise-free panoramas
};

const Shots& shots()
{
  static const Shots s = [] {
    Shots out;
    Room living, study;
    if (!buildRoom(kLivingRoom, living, out.missing) || !buildRoom(kStudy, study, out.missing))
      return out;
    // The second panorama: 12 cm from the first (as the real pair), turned by 5 degrees.
    const Pose2D first{ 0.0, 0.0, 0.0 }, second{ 0.10, 0.066, 5.0 * CV_PI / 180.0 }, other{ 0.2, -0.1, 1.0 };
    const cv::Mat r1 = render(living, first), r2 = render(living, second), r3 = render(study, other);
    out.first = photograph(r1, 1);  // independent noise in every photograph
    out.second = photograph(r2, 2);
    out.other = photograph(r3, 3);
    out.first_range = structureOf(r1);
    out.second_range = structureOf(r2);
    out.other_range = structureOf(r3);
    out.ok = true;
    return out;
  }();
  return s;
}

#define SKIP_WITHOUT_PHOTOS()                                                                   \
  do                                                                                            \
  {                                                                                             \
    if (!shots().ok)                                                                            \
      GTEST_SKIP() << "missing " << shots().missing << ": the Debian package " << kPhotoPackage \
                   << " is not installed (scripts/setup installs it)";                          \
  } while (false)
}  // namespace

// Features come from the photographs, the frames and the window, not from the noise on the
// plain walls and ceiling, and there are enough of them to decide.
TEST(RealPhotos, FeaturesComeFromStructureNotFromNoise)
{
  SKIP_WITHOUT_PHOTOS();
  const Params params;
  const FeatureExtractor extractor(params.features, params.map.wrap);
  const std::pair<const cv::Mat*, const cv::Mat*> frames[] = { { &shots().first, &shots().first_range },
                                                               { &shots().second, &shots().second_range },
                                                               { &shots().other, &shots().other_range } };
  for (const auto& [image, range] : frames)
  {
    const FeatureSet f = extractor.extract(*image);
    // Half as many again as the map's own floor (min_features, below which a frame is only of
    // low confidence), and below the cap.
    EXPECT_GE(static_cast<int>(f.size()), 3 * params.map.min_features / 2);
    EXPECT_LT(static_cast<int>(f.size()), params.features.max_features);
    std::size_t on_noise = 0;
    for (const auto& kp : f.keypoints)
      on_noise += onStructure(*range, kp.pt, std::max(4.0, 0.5 * kp.size)) ? 0 : 1;
    EXPECT_LE(on_noise, f.size() / 20) << on_noise << " of " << f.size() << " features lie where the scene is plain";
  }
}

// With the default parameters the pipeline joins the two panoramas of the living room (same
// place, by similarity, not as a low-confidence frame) and opens a new place for the study.
TEST(RealPhotos, SameRoomJoinsAndAnotherRoomDoesNot)
{
  SKIP_WITHOUT_PHOTOS();
  const Params params;
  Pipeline pipeline(params);
  const FrameResult first = pipeline.process(FrameInput{ shots().first, 10.0, 0, std::nullopt });
  ASSERT_TRUE(first.accepted) << first.error;
  EXPECT_TRUE(first.record.new_place);
  const FrameResult second = pipeline.process(FrameInput{ shots().second, 10.2, 1, std::nullopt });
  ASSERT_TRUE(second.accepted) << second.error;
  EXPECT_FALSE(second.decision.low_confidence) << second.num_features << " features";
  EXPECT_FALSE(second.record.new_place);
  EXPECT_EQ(second.record.node, first.record.node);
  EXPECT_GE(second.record.similarity, params.map.join_threshold)
      << second.num_inliers << " inliers of " << second.num_tentative << " tentative matches";
  const FrameResult other = pipeline.process(FrameInput{ shots().other, 10.4, 2, std::nullopt });
  ASSERT_TRUE(other.accepted) << other.error;
  EXPECT_FALSE(other.decision.low_confidence) << other.num_features << " features";
  EXPECT_TRUE(other.record.new_place) << "similarity " << other.record.similarity;
  EXPECT_NE(other.record.node, first.record.node);
}
