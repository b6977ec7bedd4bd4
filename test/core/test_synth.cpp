/**
 * Tests of the synthetic world renderer (include/omni_topo_slam/synth/): the camera model on
 * a hand-built world with known geometry, the circular-shift property of yaw, determinism, the
 * trajectory and its ground truth, and the required features of the three worlds (reverse lap,
 * dark tunnel, aliased facades, lighting changes, walkers), the museum's own (a route that crosses
 * itself, low-texture corridors, no collisions, its photographs and its sensor model).
 *
 * The world-level tests need the photographs of the Debian packages mate-backgrounds (campus,
 * corridors) and lomiri-wallpapers-16.04 (museum); without them they are skipped (with a
 * message), the others still run. Images are small (256 x 78).
 */
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "omni_topo_slam/synth/renderer.h"
#include "omni_topo_slam/synth/sensor.h"
#include "omni_topo_slam/synth/synthetic_sequence.h"
#include "omni_topo_slam/synth/texture.h"
#include "omni_topo_slam/synth/world.h"

using namespace omni_topo_slam;
using namespace omni_topo_slam::synth;

namespace
{
constexpr int kW = 256;
constexpr int kH = 78;

bool photosInstalled()
{
  return std::filesystem::is_directory(kDefaultTextureDir);
}

/// Whether every photograph the museum uses is installed (lomiri-wallpapers-16.04).
bool museumPhotosInstalled()
{
  const PhotoPackage p = worldPhotos("museum");
  for (const std::string& f : p.files)
    if (!std::filesystem::is_regular_file(std::filesystem::path(p.dir) / f))
      return false;
  return true;
}

#define REQUIRE_PHOTOS()  \
  if (!photosInstalled()) \
  GTEST_SKIP() << "no photographs in " << kDefaultTextureDir << " (install mate-backgrounds)"
#define REQUIRE_MUSEUM_PHOTOS() \
  if (!museumPhotosInstalled()) \
  GTEST_SKIP() << "the museum's photographs are missing (install lomiri-wallpapers-16.04)"
/// For the tests over all three worlds.
#define REQUIRE_ALL_PHOTOS() \
  REQUIRE_PHOTOS();          \
  REQUIRE_MUSEUM_PHOTOS()

SynthOptions smallOptions(const std::string& world)
{
  SynthOptions o;
  o.world = world;
  o.width = kW;
  o.height = kH;
  o.seed = 7;
  return o;
}

/// Zero-mean normalised cross-correlation of two equally sized images (grey).
double ncc(const cv::Mat& a, const cv::Mat& b)
{
  cv::Mat ga, gb;
  cv::cvtColor(a, ga, cv::COLOR_BGR2GRAY);
  cv::cvtColor(b, gb, cv::COLOR_BGR2GRAY);
  cv::Mat r;
  cv::matchTemplate(ga, gb, r, cv::TM_CCOEFF_NORMED);
  return r.at<float>(0, 0);
}

/// The image rolled right by `shift` columns (column x moves to x + shift mod W).
cv::Mat roll(const cv::Mat& img, int shift)
{
  const int w = img.cols;
  shift = ((shift % w) + w) % w;
  if (shift == 0)
    return img.clone();
  cv::Mat out;
  cv::hconcat(img.colRange(w - shift, w), img.colRange(0, w - shift), out);
  return out;
}

double meanGrey(const cv::Mat& img)
{
  cv::Mat g;
  cv::cvtColor(img, g, cv::COLOR_BGR2GRAY);
  return cv::mean(g)[0];
}

double angleDiff(double a, double b)
{
  return std::remainder(a - b, 2.0 * M_PI);
}

RenderFlags clean()
{
  RenderFlags f;
  f.occluders = false;
  f.noise_sigma = 0.0;
  return f;
}

/// A plain world: black ground, no sky, one white 4 m wide, 2 m tall wall 5 m east of the origin.
World boxWorld()
{
  World w;
  w.name = "box";
  w.outdoor = false;
  w.camera_height = 1.0;
  w.haze_distance = 0.0;
  w.textures.emplace_back(cv::Mat(8, 8, CV_8UC3, cv::Scalar(0, 0, 0)), 8.0, true, true);
  w.textures.emplace_back(cv::Mat(16, 32, CV_8UC3, cv::Scalar(255, 255, 255)), 8.0, true, false);
  w.ground.material = cv::Mat(4, 4, CV_8U, cv::Scalar(0));
  w.ground.origin = { -1.0, -1.0 };
  w.ground.cell = 0.5;
  w.ground.textures = { 0 };
  WallSegment wall;
  wall.a = { 5.0, 2.0 };  // seen from the origin looking east: a (north) is on the left
  wall.b = { 5.0, -2.0 };
  wall.z0 = 0.0;
  wall.z1 = 2.0;
  wall.texture = 1;
  wall.sunlit = false;
  w.walls.push_back(wall);
  return w;
}

/// Shared small sequences (building a world takes a fraction of a second).
class SynthWorlds : public ::testing::Test
{
protected:
  static void SetUpTestSuite()
  {
    if (photosInstalled())
    {
      campus_ = std::make_unique<SyntheticSequence>(smallOptions("campus"));
      corridors_ = std::make_unique<SyntheticSequence>(smallOptions("corridors"));
    }
    if (museumPhotosInstalled())
      museum_ = std::make_unique<SyntheticSequence>(smallOptions("museum"));
  }
  static void TearDownTestSuite()
  {
    campus_.reset();
    corridors_.reset();
    museum_.reset();
  }
  static const SyntheticSequence& seq(const std::string& world)
  {
    return world == "campus" ? *campus_ : world == "corridors" ? *corridors_ : *museum_;
  }
  static std::unique_ptr<SyntheticSequence> campus_;
  static std::unique_ptr<SyntheticSequence> corridors_;
  static std::unique_ptr<SyntheticSequence> museum_;
};
std::unique_ptr<SyntheticSequence> SynthWorlds::campus_;
std::unique_ptr<SyntheticSequence> SynthWorlds::corridors_;
std::unique_ptr<SyntheticSequence> SynthWorlds::museum_;
}  // namespace

// ---- camera model and renderer on a hand-built world -------------------------------------------

TEST(PanoramaRenderer, ColumnAzimuthMappingIsTheDocumentedOne)
{
  const PanoramaRenderer r(kW, kH);
  EXPECT_DOUBLE_EQ(r.focal(), kW / (2.0 * M_PI));
  EXPECT_NEAR(r.azimuthOfColumn(kW / 2.0 - 0.5), 0.0, 1e-12);       // straight ahead
  EXPECT_NEAR(r.azimuthOfColumn(kW / 4.0 - 0.5), M_PI / 2, 1e-12);  // left
  EXPECT_NEAR(r.azimuthOfColumn(3 * kW / 4.0 - 0.5), -M_PI / 2, 1e-12);
  for (double x : { 0.0, 10.5, 127.0, 255.9 })
    EXPECT_NEAR(r.columnOfAzimuth(r.azimuthOfColumn(x)), x, 1e-9);
  EXPECT_NEAR(r.tanElevationOfRow(kH / 2.0 - 0.5), 0.0, 1e-12);
  EXPECT_GT(r.tanElevationOfRow(0), 0.0);  // row 0 looks up
}

TEST(PanoramaRenderer, RejectsBadSizes)
{
  EXPECT_THROW(PanoramaRenderer(255, kH), std::invalid_argument);
  EXPECT_THROW(PanoramaRenderer(8, kH), std::invalid_argument);
  EXPECT_THROW(PanoramaRenderer(kW, 4), std::invalid_argument);
  try
  {
    PanoramaRenderer(101, kH);
    FAIL() << "odd width accepted";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("width"), std::string::npos) << e.what();
  }
}

TEST(PanoramaRenderer, WallAppearsWhereTheProjectionSaysAndNowhereElse)
{
  const World w = boxWorld();
  const PanoramaRenderer r(kW, kH);
  const cv::Mat img = r.render(w, { 0.0, 0.0, 0.0 }, 0.0, Lighting{}, clean());
  cv::Mat grey;
  cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
  const double f = r.focal();
  // Columns: the wall spans azimuth +-atan(2 / 5) around straight ahead.
  const double half = std::atan2(2.0, 5.0);
  for (int x = 0; x < kW; ++x)
  {
    const double az = r.azimuthOfColumn(x);
    const bool inside = std::abs(az) < half - 0.02;
    const bool outside = std::abs(az) > half + 0.02;
    const int y_mid = static_cast<int>(kH / 2.0 + 2);  // just below the horizon: on the wall
    if (inside || outside)
    {
      EXPECT_EQ(grey.at<uchar>(y_mid, x), inside ? 255 : 0) << "column " << x;
    }
  }
  // Rows in the centre column: top of the wall at z = 2 (1 m above the camera), 5 m away.
  const int xc = kW / 2;
  const double d = 5.0 / std::cos(r.azimuthOfColumn(xc));
  const double y_top = kH / 2.0 - f * (2.0 - 1.0) / d - 0.5;
  const double y_bottom = kH / 2.0 - f * (0.0 - 1.0) / d - 0.5;
  for (int y = 0; y < kH; ++y)
  {
    const bool on_wall = y > y_top + 0.6 && y < y_bottom - 0.6;
    const bool off_wall = y < y_top - 0.6 || y > y_bottom + 0.6;
    if (on_wall || off_wall)
    {
      EXPECT_EQ(grey.at<uchar>(y, xc), on_wall ? 255 : 0) << "row " << y;
    }
  }
}

TEST(PanoramaRenderer, SpriteOccludesTheWallAndIsTransparentWhereItsAlphaIsZero)
{
  World w = boxWorld();
  // A 1 m wide sprite 2.5 m ahead: red left half opaque, right half transparent.
  cv::Mat sprite(16, 8, CV_8UC4, cv::Scalar(0, 0, 255, 255));
  sprite.colRange(4, 8).setTo(cv::Scalar(0, 255, 0, 0));
  w.textures.emplace_back(sprite, 8.0, false, false);
  Billboard b;
  b.p0 = b.p1 = { 2.5, 0.0 };
  b.width = 1.0;
  b.z1 = 2.0;
  b.texture = 2;
  w.billboards.push_back(b);
  const PanoramaRenderer r(kW, kH);
  const cv::Mat img = r.render(w, { 0.0, 0.0, 0.0 }, 0.0, Lighting{}, clean());
  const int y = kH / 2 + 1;
  // The sprite's left half (u < 0.5 m) is on the left of the image centre.
  const double left_col = r.columnOfAzimuth(std::atan2(0.25, 2.5));
  const double right_col = r.columnOfAzimuth(std::atan2(-0.25, 2.5));
  const cv::Vec3b l = img.at<cv::Vec3b>(y, static_cast<int>(left_col));
  const cv::Vec3b rr = img.at<cv::Vec3b>(y, static_cast<int>(right_col));
  EXPECT_EQ(l, cv::Vec3b(0, 0, 255));       // red sprite in front of the wall
  EXPECT_EQ(rr, cv::Vec3b(255, 255, 255));  // see-through: the white wall behind
}

TEST(PanoramaRenderer, HalfTurnIsAnExactHalfWidthShift)
{
  const World w = boxWorld();
  const PanoramaRenderer r(kW, kH);
  const Pose2D p{ 0.3, -0.4, 0.2 };
  const Pose2D q{ p.x, p.y, p.yaw + M_PI };
  const cv::Mat a = r.render(w, p, 0.0, Lighting{}, clean());
  const cv::Mat b = r.render(w, q, 0.0, Lighting{}, clean());
  EXPECT_EQ(cv::norm(roll(b, kW / 2), a, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(b, a, cv::NORM_L1), 0.0);  // unshifted they differ
}

TEST(PanoramaRenderer, LightingCurveAndNoise)
{
  const World w = boxWorld();
  const PanoramaRenderer r(kW, kH);
  Lighting dim;
  dim.gain = 0.5;
  dim.gamma = 1.0;
  const cv::Mat img = r.render(w, { 0.0, 0.0, 0.0 }, 0.0, dim, clean());
  // White wall through gain 0.5: 255 * 0.5 -> 127 or 128.
  const cv::Vec3b centre = img.at<cv::Vec3b>(kH / 2 + 1, kW / 2);
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(centre[c], 127.5, 0.6);
  Lighting cast;
  cast.cast = cv::Vec3d(0.5, 1.0, 1.0);
  const cv::Vec3b blueless = r.render(w, { 0.0, 0.0, 0.0 }, 0.0, cast, clean()).at<cv::Vec3b>(kH / 2 + 1, kW / 2);
  EXPECT_NEAR(blueless[0], 127.5, 0.6);
  EXPECT_EQ(blueless[2], 255);

  RenderFlags noisy = clean();
  noisy.noise_sigma = 5.0;
  noisy.noise_seed = 11;
  const cv::Mat n1 = r.render(w, { 0.0, 0.0, 0.0 }, 0.0, Lighting{}, noisy);
  const cv::Mat n2 = r.render(w, { 0.0, 0.0, 0.0 }, 0.0, Lighting{}, noisy);
  EXPECT_EQ(cv::norm(n1, n2, cv::NORM_INF), 0.0);  // seeded
  noisy.noise_seed = 12;
  const cv::Mat n3 = r.render(w, { 0.0, 0.0, 0.0 }, 0.0, Lighting{}, noisy);
  EXPECT_GT(cv::norm(n1, n3, cv::NORM_L1), 0.0);
  // On the black ground (a zero-mean noise clipped at 0) about half the pixels brighten.
  cv::Mat ground;
  cv::extractChannel(n1.rowRange(kH - 10, kH), ground, 1);
  const double bright = cv::countNonZero(ground) / static_cast<double>(ground.total());
  EXPECT_GT(bright, 0.35);
  EXPECT_LT(bright, 0.65);
}

// ---- building blocks ------------------------------------------------------------------------------

TEST(Route, RoundedRectangleIsClosedSmoothAndHasTheRightLength)
{
  const Route r = Route::roundedRectangle({ 0, 0 }, { 10, 4 }, 1.0);
  EXPECT_NEAR(r.length(), 2 * (10 + 4) - 8 * 1.0 + 2 * M_PI * 1.0, 1e-9);
  EXPECT_NEAR(cv::norm(r.point(0.0) - cv::Point2d(5, 0)), 0.0, 1e-12);
  EXPECT_NEAR(cv::norm(r.point(r.length()) - r.point(0.0)), 0.0, 1e-9);
  EXPECT_NEAR(r.heading(0.0), 0.0, 1e-12);
  // Continuous position and heading everywhere (no jumps at the piece joints).
  for (double s = 0.0; s < r.length(); s += 0.01)
  {
    EXPECT_LT(cv::norm(r.point(s + 0.01) - r.point(s)), 0.0101);
    EXPECT_LT(std::abs(angleDiff(r.heading(s + 0.01), r.heading(s))), 0.0101 / 1.0 + 1e-9);
  }
  // The left normal points into the loop.
  EXPECT_GT(r.offsetPoint(0.0, 1.0).y, 0.0);
  EXPECT_THROW(Route::roundedRectangle({ 0, 0 }, { 10, 4 }, 2.5), std::invalid_argument);
}

TEST(Route, FromCornersIsClosedSmoothAndCanCrossItself)
{
  // A 10 x 6 rectangle from corners, radius 1: the same length as the rounded rectangle.
  const Route rect = Route::fromCorners({ { 0, 0 }, { 10, 0 }, { 10, 6 }, { 0, 6 } }, 1.0);
  EXPECT_NEAR(rect.length(), Route::roundedRectangle({ 0, 0 }, { 10, 6 }, 1.0).length(), 1e-9);
  EXPECT_NEAR(cv::norm(rect.point(0.0) - cv::Point2d(5, 0)), 0.0, 1e-12);
  // A figure of eight: left turns round the east square, right turns round the west one.
  const std::vector<cv::Point2d> eight = { { -6, 0 }, { 6, 0 }, { 6, 6 }, { 0, 6 }, { 0, -6 }, { -6, -6 } };
  const Route r = Route::fromCorners(eight, 1.0);
  // Six corners of 90 degrees: the polygon's length less (2 - pi / 2) r per corner.
  EXPECT_NEAR(r.length(), 12 + 6 + 6 + 12 + 6 + 6 - 6 * (2.0 - M_PI / 2), 1e-9);
  EXPECT_NEAR(cv::norm(r.point(r.length()) - r.point(0.0)), 0.0, 1e-9);
  int left = 0, right = 0;
  for (double s = 0.0; s < r.length(); s += 0.01)
  {
    EXPECT_LT(cv::norm(r.point(s + 0.01) - r.point(s)), 0.0101);
    EXPECT_LT(std::abs(angleDiff(r.heading(s + 0.01), r.heading(s))), 0.0101 + 1e-9);
    left += r.curvature(s) > 0.0 ? 1 : 0;
    right += r.curvature(s) < 0.0 ? 1 : 0;
  }
  EXPECT_NEAR(left, right, 2);  // three left and three right corners of the same radius
  // It starts at the origin (the middle of side 0) heading east and passes it again heading south.
  EXPECT_NEAR(cv::norm(r.point(0.0)), 0.0, 1e-12);
  EXPECT_NEAR(r.heading(0.0), 0.0, 1e-12);
  constexpr double kAway = 6.0;  // m of arc length on either side of the start
  double second = -1.0;
  for (double s = kAway; s < r.length() - kAway; s += 0.001)
    if (cv::norm(r.point(s)) < 0.002)
      second = s;
  ASSERT_GT(second, 0.0);
  EXPECT_NEAR(r.heading(second), -M_PI / 2, 1e-6);
  EXPECT_THROW(Route::fromCorners({ { 0, 0 }, { 1, 0 } }, 1.0), std::invalid_argument);
  EXPECT_THROW(Route::fromCorners({ { 0, 0 }, { 3, 0 }, { 3, 3 } }, 2.0), std::invalid_argument);     // no room
  EXPECT_THROW(Route::fromCorners({ { 0, 0 }, { 5, 0 }, { 0, 0.01 } }, 0.1), std::invalid_argument);  // U-turn
}

TEST(SensorModel, DefaultChangesNothingOtherwiseVignettesAddsNoiseAndCompresses)
{
  cv::Mat flat(78, 250, CV_8UC3, cv::Scalar(160, 160, 160));
  cv::Mat same = flat.clone();
  applySensorModel(SensorModel{}, same, 3);
  EXPECT_EQ(cv::norm(same, flat, cv::NORM_INF), 0.0);

  // Five cameras: darkest at the seams (columns 25 + 50 k), unchanged at the centres.
  SensorModel v;
  v.cameras = 5;
  v.vignetting = 0.2;
  v.vertical_vignetting = 0.1;
  cv::Mat vig = flat.clone();
  applySensorModel(v, vig, 3);
  const int mid = 39;                                                       // the horizon row
  EXPECT_NEAR(vig.at<cv::Vec3b>(mid, 125)[0], 160, 1);                      // straight ahead: a camera's centre
  EXPECT_NEAR(vig.at<cv::Vec3b>(mid, 150)[0], 160 * 0.8, 1.5);              // a seam
  EXPECT_LT(vig.at<cv::Vec3b>(0, 125)[0], vig.at<cv::Vec3b>(mid, 125)[0]);  // top row darker
  EXPECT_EQ(cv::norm(vig.col(125 - 50), vig.col(125), cv::NORM_INF), 0.0);  // the next camera alike

  // Shot noise: grows with the level (sigma 8 * sqrt(level / 255)), seeded.
  SensorModel n;
  n.shot_noise = 8.0;
  cv::Mat ramp(78, 250, CV_8UC3, cv::Scalar(0, 0, 0));
  ramp.colRange(125, 250).setTo(cv::Scalar(230, 230, 230));
  ramp.colRange(0, 125).setTo(cv::Scalar(30, 30, 30));
  cv::Mat a = ramp.clone(), b = ramp.clone(), c = ramp.clone();
  applySensorModel(n, a, 5);
  applySensorModel(n, b, 5);
  applySensorModel(n, c, 6);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a, c, cv::NORM_L1), 0.0);
  cv::Scalar m_dark, s_dark, m_bright, s_bright;
  cv::meanStdDev(a.colRange(0, 125), m_dark, s_dark);
  cv::meanStdDev(a.colRange(125, 250), m_bright, s_bright);
  EXPECT_NEAR(s_bright[0], 8.0 * std::sqrt(230.0 / 255.0), 0.6);
  EXPECT_NEAR(s_dark[0], 8.0 * std::sqrt(30.0 / 255.0), 0.4);

  // JPEG: a smooth diagonal ramp comes back with steps at the 8 x 8 block borders.
  SensorModel j;
  j.jpeg_quality = 40;
  cv::Mat smooth(80, 256, CV_8UC3);
  for (int y = 0; y < smooth.rows; ++y)
    for (int x = 0; x < smooth.cols; ++x)
      smooth.at<cv::Vec3b>(y, x) = cv::Vec3b::all(cv::saturate_cast<uchar>(40 + 0.5 * x + 0.3 * y));
  cv::Mat jpeg = smooth.clone();
  applySensorModel(j, jpeg, 1);
  cv::Mat err;
  cv::absdiff(jpeg, smooth, err);
  EXPECT_GT(cv::mean(err)[0], 0.2);
  // Column steps across block borders (x = 8k - 1 | 8k) against steps inside blocks.
  double border = 0.0, inside = 0.0;
  int nb = 0, ni = 0;
  cv::Mat g;
  cv::cvtColor(jpeg, g, cv::COLOR_BGR2GRAY);
  cv::Mat gs;
  cv::cvtColor(smooth, gs, cv::COLOR_BGR2GRAY);
  for (int y = 0; y < g.rows; ++y)
    for (int x = 1; x < g.cols; ++x)
    {
      const double step = std::abs(static_cast<double>(g.at<uchar>(y, x)) - g.at<uchar>(y, x - 1) -
                                   (static_cast<double>(gs.at<uchar>(y, x)) - gs.at<uchar>(y, x - 1)));
      if (x % 8 == 0)
        border += step, ++nb;
      else
        inside += step, ++ni;
    }
  EXPECT_GT(border / nb, 1.3 * inside / ni);
  cv::Mat grey(4, 4, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(applySensorModel(j, grey, 1), std::invalid_argument);
}

TEST(Billboard, WalkersPaceBackAndForthAlongTheirPath)
{
  Billboard b;
  b.p0 = { 0.0, 0.0 };
  b.p1 = { 10.0, 0.0 };
  b.speed = 2.0;
  b.phase = 1.0;
  b.moving = true;
  EXPECT_NEAR(b.positionAt(0.0).x, 1.0, 1e-12);
  EXPECT_NEAR(b.positionAt(2.0).x, 5.0, 1e-12);
  EXPECT_NEAR(b.positionAt(6.0).x, 7.0, 1e-12);   // 13 m walked: back 3 m from the end
  EXPECT_NEAR(b.positionAt(10.5).x, 2.0, 1e-12);  // 22 m: one round trip (20) plus 2
  EXPECT_NEAR(b.positionAt(3.0).y, 0.0, 1e-12);
}

TEST(Texture, SamplesBilinearlyWrapsAndBuildsLevels)
{
  cv::Mat img(16, 16, CV_8UC3, cv::Scalar(0, 0, 0));
  img.col(5).setTo(cv::Scalar(100, 100, 100));
  const Texture t(img, 16.0, true, false);  // 1 m x 1 m, 16 texels per metre
  EXPECT_EQ(t.levels(), 3);                 // 16, 8 and 4 texels (levels stop at 4)
  EXPECT_EQ(t.level(2).cols, 4);
  EXPECT_NEAR(t.sample(5.5 / 16, 0.5, 0)[0], 100.0, 1e-4);        // centre of texel column 5
  EXPECT_NEAR(t.sample(5.0 / 16, 0.5, 0)[0], 50.0, 1e-4);         // half way between 4 and 5
  EXPECT_NEAR(t.sample(1.0 + 5.5 / 16, 0.5, 0)[0], 100.0, 1e-4);  // wraps in u
  EXPECT_NEAR(t.sample(5.5 / 16, 7.0, 0)[0], 100.0, 1e-4);        // clamps in v
  EXPECT_NEAR(t.widthMetres(), 1.0, 1e-12);
  EXPECT_EQ(t.levelFor(0.01), 0);   // finer than a texel
  EXPECT_EQ(t.levelFor(0.125), 1);  // 2 texels per pixel
  EXPECT_EQ(t.levelFor(1.0), 2);    // clamped to the last level
  EXPECT_THROW(Texture(cv::Mat(), 1.0, false, false), std::invalid_argument);
  EXPECT_THROW(Texture(img, 0.0, false, false), std::invalid_argument);
}

TEST(PhotoLibrary, MissingFolderNamesTheOption)
{
  try
  {
    PhotoLibrary("/nonexistent/photos", 8);
    FAIL() << "missing folder accepted";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("texture_dir"), std::string::npos) << e.what();
  }
}

TEST(SynthOptions, ValidationNamesTheBadField)
{
  auto expectBad = [](SynthOptions o, const std::string& field) {
    try
    {
      o.validate();
      ADD_FAILURE() << field << " accepted";
    }
    catch (const std::invalid_argument& e)
    {
      EXPECT_EQ(std::string(e.what()).rfind(field + ":", 0), 0u) << e.what();
    }
  };
  SynthOptions o = smallOptions("campus");
  EXPECT_NO_THROW(o.validate());
  SynthOptions bad = o;
  bad.world = "moon";
  expectBad(bad, "world");
  bad = o;
  bad.width = 255;
  expectBad(bad, "width");
  bad = o;
  bad.height = 0;
  expectBad(bad, "height");
  bad = o;
  bad.laps = 0;
  expectBad(bad, "laps");
  bad = o;
  bad.rate_hz = -5;
  expectBad(bad, "rate_hz");
  bad = o;
  bad.max_frames = -1;
  expectBad(bad, "max_frames");
  bad = o;
  bad.noise_sigma = -1;
  expectBad(bad, "noise_sigma");
  bad = o;
  bad.texture_dir = "/nonexistent/photos";
  try
  {
    SyntheticSequence s(bad);
    ADD_FAILURE() << "missing texture_dir accepted";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("texture_dir"), std::string::npos) << e.what();
  }
  EXPECT_EQ(worldNames(), (std::vector<std::string>{ "campus", "corridors", "museum" }));
}

// ---- the worlds and their sequences ----------------------------------------------------------------

TEST_F(SynthWorlds, SameSeedGivesIdenticalFramesOtherSeedsDiffer)
{
  REQUIRE_PHOTOS();
  const SyntheticSequence& a = seq("campus");
  const SyntheticSequence b(smallOptions("campus"));
  for (std::size_t i : { 0u, 333u, 1500u })
  {
    const cv::Mat fa = a.renderFrame(i);
    EXPECT_EQ(cv::norm(fa, a.renderFrame(i), cv::NORM_INF), 0.0) << "frame " << i;
    EXPECT_EQ(cv::norm(fa, b.renderFrame(i), cv::NORM_INF), 0.0) << "frame " << i;
  }
  // Another seed: other details (trees, blinds, walkers, noise) even without noise and walkers.
  SynthOptions o = smallOptions("campus");
  o.seed = 8;
  const SyntheticSequence c(o);
  const Pose2D p = a.frame(40).truth.pose;
  const double diff = cv::norm(a.renderPanorama(p, 0.0, Lighting{}, clean()),
                               c.renderPanorama(p, 0.0, Lighting{}, clean()), cv::NORM_L1) /
                      (kW * kH * 3.0);
  EXPECT_GT(diff, 1.0);  // mean absolute difference in grey levels
  EXPECT_GT(cv::norm(a.renderFrame(40), c.renderFrame(40), cv::NORM_L1), 0.0);
}

TEST_F(SynthWorlds, GroundTruthLapsStampsAndClosure)
{
  REQUIRE_ALL_PHOTOS();
  for (const std::string name : { "campus", "corridors", "museum" })
  {
    SCOPED_TRACE(name);
    const SyntheticSequence& s = seq(name);
    const std::vector<GroundTruthFrame> gt = s.groundTruth();
    ASSERT_EQ(gt.size(), s.size());
    const double dt = 1.0 / s.options().rate_hz;
    const double speed = s.world().nominal_speed;
    const double loop = s.world().route.length();
    // Roughly laps * loop / step frames plus the turn on the spot.
    EXPECT_NEAR(static_cast<double>(gt.size()), 3 * loop / (speed * dt), 0.06 * gt.size());
    EXPECT_DOUBLE_EQ(gt.front().stamp, SyntheticSequence::kFirstStamp);
    int first_of_lap[3] = { -1, -1, -1 };
    int last_of_lap[3] = { -1, -1, -1 };
    for (std::size_t i = 0; i < gt.size(); ++i)
    {
      EXPECT_EQ(gt[i].frame, static_cast<FrameIndex>(i));
      ASSERT_GE(gt[i].lap, 0);
      ASSERT_LE(gt[i].lap, 2);
      if (i > 0)
      {
        EXPECT_NEAR(gt[i].stamp - gt[i - 1].stamp, dt, 1e-6);
        EXPECT_GE(gt[i].lap, gt[i - 1].lap);
        // Moves at about the nominal speed, or turns on the spot.
        const double step = std::hypot(gt[i].pose.x - gt[i - 1].pose.x, gt[i].pose.y - gt[i - 1].pose.y);
        EXPECT_LT(step, 1.12 * speed * dt) << "frame " << i;
        if (step < 0.5 * speed * dt)
        {
          EXPECT_TRUE(s.frame(i).reversed) << "stopped outside the turn, frame " << i;
        }
      }
      if (first_of_lap[gt[i].lap] < 0)
        first_of_lap[gt[i].lap] = static_cast<int>(i);
      last_of_lap[gt[i].lap] = static_cast<int>(i);
    }
    for (int lap = 0; lap < 3; ++lap)
    {
      ASSERT_GE(first_of_lap[lap], 0) << "lap " << lap << " missing";
      const Pose2D& a = gt[static_cast<std::size_t>(first_of_lap[lap])].pose;
      const Pose2D& b = gt[static_cast<std::size_t>(last_of_lap[lap])].pose;
      // Closed: a lap ends where it began, up to a step, the change of lateral offset between
      // laps and the weave.
      const double shift = std::abs(s.lapOffset(lap) - s.lapOffset(lap - 1));
      EXPECT_LT(std::hypot(a.x - b.x, a.y - b.y), 1.1 * speed * dt + shift + 0.2) << "lap " << lap;
    }
    EXPECT_FALSE(s.frame(static_cast<std::size_t>(last_of_lap[1])).reversed);
    EXPECT_TRUE(s.frame(static_cast<std::size_t>(last_of_lap[2])).reversed);

    // Lap 1 drives the same way as lap 0, lap 2 the opposite way, at the nearest positions;
    // lap 1 is offset to the left by about 0.55 m, lap 2 to the right by about 0.45 m.
    const Route& route = s.world().route;
    for (int lap : { 1, 2 })
    {
      double offset_sum = 0.0;
      int n = 0;
      for (int i = first_of_lap[lap] + 60; i < last_of_lap[lap]; i += 37)
      {
        const Pose2D& q = gt[static_cast<std::size_t>(i)].pose;
        // Where the route passes the same spot twice (the museum's crossing) the nearest lap-0
        // frame may belong to the other pass: skip frames near lap-0 frames of both passes.
        double first_near = 1e18, last_near = -1e18;
        for (int j = first_of_lap[0]; j <= last_of_lap[0]; ++j)
        {
          const GroundTruthFrame& p = gt[static_cast<std::size_t>(j)];
          if (std::hypot(p.pose.x - q.x, p.pose.y - q.y) < 2.0)
          {
            first_near = std::min(first_near, p.stamp);
            last_near = std::max(last_near, p.stamp);
          }
        }
        if (last_near - first_near > 20.0)
          continue;
        double best = 1e9;
        double best_yaw = 0.0;
        for (int j = first_of_lap[0]; j <= last_of_lap[0]; ++j)
        {
          const Pose2D& p = gt[static_cast<std::size_t>(j)].pose;
          const double d = std::hypot(p.x - q.x, p.y - q.y);
          if (d < best)
          {
            best = d;
            best_yaw = p.yaw;
          }
        }
        EXPECT_LT(best, 1.0);
        const double turn = std::abs(angleDiff(q.yaw, best_yaw));
        if (lap == 1)
        {
          EXPECT_LT(turn, 0.35) << "frame " << i;
        }
        else
        {
          EXPECT_GT(turn, M_PI - 0.35) << "frame " << i;
        }
        const double s_q = route.nearestArcLength({ q.x, q.y });
        offset_sum += (cv::Point2d(q.x, q.y) - route.point(s_q)).dot(route.leftNormal(s_q));
        ++n;
      }
      ASSERT_GT(n, 5);
      EXPECT_NEAR(offset_sum / n, lap == 1 ? 0.55 : -0.45, 0.12) << "lap " << lap;
    }
  }
}

TEST_F(SynthWorlds, MaxFramesCapsTheSequence)
{
  REQUIRE_PHOTOS();
  SynthOptions o = smallOptions("corridors");
  o.max_frames = 25;
  o.laps = 1;
  const SyntheticSequence s(o);
  EXPECT_EQ(s.size(), 25u);
  const std::vector<GroundTruthFrame> full = seq("corridors").groundTruth();
  // The capped sequence is a prefix of the full one.
  EXPECT_DOUBLE_EQ(s.groundTruth().back().pose.x, full[24].pose.x);
  EXPECT_DOUBLE_EQ(s.groundTruth().back().stamp, full[24].stamp);
}

TEST_F(SynthWorlds, ReverseViewIsAHalfWidthCircularShift)
{
  REQUIRE_ALL_PHOTOS();
  for (const std::string name : { "campus", "corridors", "museum" })
  {
    SCOPED_TRACE(name);
    const SyntheticSequence& s = seq(name);
    for (std::size_t i : { 30u, 120u, 400u })
    {
      const Pose2D p = s.frame(i).truth.pose;
      const Pose2D q{ p.x, p.y, p.yaw + M_PI };
      const cv::Mat fwd = s.renderPanorama(p, 0.0, Lighting{}, clean());
      const cv::Mat back = s.renderPanorama(q, 0.0, Lighting{}, clean());
      const double shifted = ncc(roll(back, kW / 2), fwd);
      const double unshifted = ncc(back, fwd);
      EXPECT_GT(shifted, 0.99) << "frame " << i;
      // Front and back views still share the horizon layout (ground below, sky or ceiling
      // above), so unshifted they correlate somewhat, but far less.
      EXPECT_LT(unshifted, 0.75) << "frame " << i;
      EXPECT_LT(unshifted, shifted - 0.25) << "frame " << i;
    }
  }
}

TEST_F(SynthWorlds, ReverseLapFramesAreShiftedByAboutHalfTheWidth)
{
  REQUIRE_PHOTOS();
  // Real frames (lighting, noise, walkers, lateral offsets) of lap 2 against the nearest lap-0
  // frame: the best circular alignment is near W/2.
  const SyntheticSequence& s = seq("campus");
  const std::vector<GroundTruthFrame> gt = s.groundTruth();
  int checked = 0;
  for (std::size_t i = 0; i < gt.size(); i += 151)
  {
    if (gt[i].lap != 2 || !s.frame(i).reversed || i < 1500)
      continue;
    std::size_t best = 0;
    double best_d = 1e9;
    for (std::size_t j = 0; j < gt.size() && gt[j].lap == 0; ++j)
    {
      const double d = std::hypot(gt[j].pose.x - gt[i].pose.x, gt[j].pose.y - gt[i].pose.y);
      if (d < best_d)
      {
        best_d = d;
        best = j;
      }
    }
    const cv::Mat a = s.renderFrame(best);
    const cv::Mat b = s.renderFrame(i);
    int best_shift = 0;
    double best_c = -2.0;
    for (int shift = 0; shift < kW; ++shift)
    {
      const double c = ncc(roll(b, shift), a);
      if (c > best_c)
      {
        best_c = c;
        best_shift = shift;
      }
    }
    // Heading differences of a few degrees move the optimum by a few columns.
    EXPECT_NEAR(best_shift, kW / 2, kW / 24) << "frames " << best << " and " << i;
    EXPECT_GT(best_c, 0.5) << "frames " << best << " and " << i;
    ++checked;
  }
  EXPECT_GE(checked, 2);
}

TEST_F(SynthWorlds, TunnelIsMuchDarkerThanTheRest)
{
  REQUIRE_ALL_PHOTOS();
  for (const std::string name : { "campus", "corridors", "museum" })
  {
    SCOPED_TRACE(name);
    const SyntheticSequence& s = seq(name);
    const World& w = s.world();
    ASSERT_EQ(w.dark_stretches.size(), 1u);
    const auto [s0, s1] = w.dark_stretches.front();
    ASSERT_GT(s1 - s0, 10.0);  // long enough to matter
    const double mid = 0.5 * (s0 + s1);
    const cv::Point2d pt = w.route.point(mid);
    const double dark = meanGrey(s.renderPanorama({ pt.x, pt.y, w.route.heading(mid) }, 0.0, Lighting{}, clean()));
    double lit = 0.0;
    int n = 0;
    for (double a = s1 + 15.0; a < s0 + w.route.length() - 15.0; a += 20.0, ++n)
    {
      const cv::Point2d q = w.route.point(a);
      lit += meanGrey(s.renderPanorama({ q.x, q.y, w.route.heading(a) }, 0.0, Lighting{}, clean()));
    }
    lit /= n;
    EXPECT_LT(dark, 0.5 * lit) << "dark " << dark << " lit " << lit;
  }
}

TEST_F(SynthWorlds, AliasedFacadesLookAlikeFromCorrespondingPoses)
{
  REQUIRE_ALL_PHOTOS();
  for (const std::string name : { "campus", "corridors", "museum" })
  {
    SCOPED_TRACE(name);
    const SyntheticSequence& s = seq(name);
    ASSERT_FALSE(s.world().alias_pairs.empty());
    const AliasPair& pair = s.world().alias_pairs.front();
    // The right-hand half of the view (azimuth -90 deg +- 40 deg), where the twin facade stands.
    const PanoramaRenderer& r = s.renderer();
    const int c0 = static_cast<int>(r.columnOfAzimuth(-M_PI / 2 + 0.7));
    const int c1 = static_cast<int>(r.columnOfAzimuth(-M_PI / 2 - 0.7));
    auto band = [&](const Pose2D& p) { return s.renderPanorama(p, 0.0, Lighting{}, clean()).colRange(c0, c1).clone(); };
    const cv::Mat a = band(pair.a);
    const double twin = ncc(a, band(pair.b));
    // The same place 15 m further on is a different view.
    const Route& route = s.world().route;
    const double sa = route.nearestArcLength({ pair.a.x, pair.a.y });
    const cv::Point2d other = route.point(sa + 15.0);
    const double unrelated = ncc(a, band({ other.x, other.y, route.heading(sa + 15.0) }));
    EXPECT_GT(twin, 0.85) << "unrelated " << unrelated;
    EXPECT_LT(unrelated, twin - 0.25);
  }
}

TEST_F(SynthWorlds, LapsAreLitDifferently)
{
  REQUIRE_PHOTOS();
  const SyntheticSequence& s = seq("campus");
  const Pose2D p = s.frame(100).truth.pose;
  const double nominal = meanGrey(s.renderPanorama(p, 0.0, s.lapLighting(0), clean()));
  const double evening = meanGrey(s.renderPanorama(p, 0.0, s.lapLighting(1), clean()));
  const double bright = meanGrey(s.renderPanorama(p, 0.0, s.lapLighting(2), clean()));
  EXPECT_LT(evening, nominal - 15.0);
  EXPECT_GT(bright, nominal + 10.0);
  // Lap 0 is the nominal lighting; later laps are seeded, and differ from one another.
  const Lighting l0 = s.lapLighting(0);
  EXPECT_EQ(l0.gain, 1.0);
  EXPECT_EQ(l0.gamma, 1.0);
  EXPECT_NE(s.lapLighting(3).gain, s.lapLighting(4).gain);
  EXPECT_LE(std::abs(s.lapOffset(5)), 0.7);
}

TEST_F(SynthWorlds, WalkersMoveThroughTheViews)
{
  REQUIRE_PHOTOS();
  const SyntheticSequence& s = seq("corridors");
  int moving = 0;
  for (const Billboard& b : s.world().billboards)
    moving += b.moving ? 1 : 0;
  EXPECT_GE(moving, 3);
  // Frame 5 of the corridors looks down the south corridor where people walk: with the same
  // pose and lighting, the images with and without walkers differ, and differ between times.
  const Pose2D p = s.frame(5).truth.pose;
  RenderFlags with = clean();
  with.occluders = true;
  int differing_times = 0;
  cv::Mat prev;
  for (double t : { 0.0, 7.0, 19.0, 31.0 })
  {
    const cv::Mat img = s.renderPanorama(p, t, Lighting{}, with);
    if (!prev.empty() && cv::norm(img, prev, cv::NORM_L1) > 0.0)
      ++differing_times;
    prev = img;
  }
  EXPECT_GE(differing_times, 2);
  const cv::Mat none = s.renderPanorama(p, 0.0, Lighting{}, clean());
  const cv::Mat some = s.renderPanorama(p, 0.0, Lighting{}, with);
  bool any_visible = cv::norm(none, some, cv::NORM_L1) > 0.0;
  for (double t : { 7.0, 19.0, 31.0 })
    any_visible = any_visible || cv::norm(s.renderPanorama(p, t, Lighting{}, clean()),
                                          s.renderPanorama(p, t, Lighting{}, with), cv::NORM_L1) > 0.0;
  EXPECT_TRUE(any_visible);
}

// ---- the museum: what makes it another world ------------------------------------------------------

namespace
{
/// Distance from p to the segment a-b.
double segmentDistance(const cv::Point2d& p, const cv::Point2d& a, const cv::Point2d& b)
{
  const cv::Point2d d = b - a;
  const double t = std::clamp((p - a).dot(d) / std::max(1e-12, d.dot(d)), 0.0, 1.0);
  return cv::norm(p - (a + t * d));
}

/// Mean gradient magnitude (Sobel, grey levels per pixel) of an image.
double gradientEnergy(const cv::Mat& bgr)
{
  cv::Mat g, gx, gy, mag;
  cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
  cv::Sobel(g, gx, CV_32F, 1, 0);
  cv::Sobel(g, gy, CV_32F, 0, 1);
  cv::magnitude(gx, gy, mag);
  return cv::mean(mag)[0];
}

/**
 * The side views (azimuth +-90 deg, +-30 deg around it), rows 15-77 % of the height: for a camera
 * 1.5 m up and walls 1-2 m away, the wall between about 0.6 m and 2.6 m, without the floor,
 * the ceiling and the edges between them.
 */
cv::Mat sideBands(const PanoramaRenderer& r, const cv::Mat& img)
{
  cv::Mat out;
  const cv::Range rows(static_cast<int>(0.15 * img.rows), static_cast<int>(0.77 * img.rows));
  for (double side : { M_PI / 2, -M_PI / 2 })
  {
    const int c0 = static_cast<int>(r.columnOfAzimuth(side + 0.52));
    const int c1 = static_cast<int>(r.columnOfAzimuth(side - 0.52));
    const cv::Mat band = img(rows, cv::Range(c0, c1));
    if (out.empty())
      out = band.clone();
    else
      cv::hconcat(out, band, out);
  }
  return out;
}

Pose2D routePose(const Route& route, double s)
{
  const cv::Point2d p = route.point(s);
  return { p.x, p.y, route.heading(s) };
}
}  // namespace

TEST_F(SynthWorlds, MuseumSameSeedGivesIdenticalFramesOtherSeedsDiffer)
{
  REQUIRE_MUSEUM_PHOTOS();
  const SyntheticSequence& a = seq("museum");
  const SyntheticSequence b(smallOptions("museum"));
  for (std::size_t i : { 0u, 250u, 900u })
    EXPECT_EQ(cv::norm(a.renderFrame(i), b.renderFrame(i), cv::NORM_INF), 0.0) << "frame " << i;
  SynthOptions o = smallOptions("museum");
  o.seed = 8;
  const SyntheticSequence c(o);
  // Another seed hangs other pictures: the same pose looks different even without noise.
  const Pose2D p = a.world().alias_pairs.front().a;
  const double diff = cv::norm(a.renderPanorama(p, 0.0, Lighting{}, clean()),
                               c.renderPanorama(p, 0.0, Lighting{}, clean()), cv::NORM_L1) /
                      (kW * kH * 3.0);
  EXPECT_GT(diff, 2.0);
}

TEST_F(SynthWorlds, MuseumRouteIsAFigureOfEightUnlikeTheOthers)
{
  REQUIRE_ALL_PHOTOS();
  const World& m = seq("museum").world();
  const Route& r = m.route;
  // It passes the same spot twice per lap, far apart in arc length, at right angles.
  constexpr double kApart = 30.0;  // m of arc length either way round the loop
  int crossings = 0;
  for (double s1 = 0.0; s1 < r.length(); s1 += 0.05)
    for (double s2 = s1 + kApart; s2 < s1 + r.length() - kApart; s2 += 0.05)
      if (cv::norm(r.point(s1) - r.point(s2)) < 0.04)
      {
        ++crossings;
        EXPECT_NEAR(std::abs(angleDiff(r.heading(s1), r.heading(s2))), M_PI / 2, 0.05);
      }
  EXPECT_GE(crossings, 1);
  // Left and right turns (the others turn only left), and a camera height and speed of its own.
  double left = 0.0, right = 0.0;
  constexpr double kStep = 0.01;
  for (double s = 0.0; s < r.length(); s += kStep)
  {
    left += std::max(0.0, r.curvature(s)) * kStep;
    right += std::max(0.0, -r.curvature(s)) * kStep;
  }
  EXPECT_NEAR(left, 1.5 * M_PI, 0.05);   // the east loop: two right angles and two half ones
  EXPECT_NEAR(right, 1.5 * M_PI, 0.05);  // the west loop: three right angles
  for (const std::string other : { "campus", "corridors" })
  {
    EXPECT_NE(m.camera_height, seq(other).world().camera_height) << other;
    EXPECT_NE(m.nominal_speed, seq(other).world().nominal_speed) << other;
  }
  // Its photographs come from another package than mate-backgrounds.
  const PhotoPackage photos = worldPhotos("museum");
  EXPECT_EQ(photos.package, "lomiri-wallpapers-16.04");
  EXPECT_NE(photos.dir, kDefaultTextureDir);
  EXPECT_GE(photos.files.size(), 10u);
}

TEST_F(SynthWorlds, MuseumRouteIsCollisionFreeWithWallsNearAndFar)
{
  REQUIRE_MUSEUM_PHOTOS();
  const World& w = seq("museum").world();
  // Every lateral offset a lap may use, plus the weave of the trajectory.
  constexpr double kWeave = 0.08;
  constexpr double kClearance = 0.35;  // m: the robot's half width
  const double reach = w.max_lateral_offset + kWeave;
  double nearest_overall = 1e9;
  std::vector<double> nearest_per_point;
  int collisions = 0;
  std::string first;
  for (double s = 0.0; s < w.route.length(); s += 0.1)
  {
    double nearest = 1e9;
    for (double offset : { -reach, 0.0, reach })
    {
      const cv::Point2d p = w.route.offsetPoint(s, offset);
      double d_min = 1e9;
      for (const WallSegment& wall : w.walls)
      {
        if (wall.z0 > w.camera_height)
          continue;  // lintels pass over the robot
        d_min = std::min(d_min, segmentDistance(p, wall.a, wall.b));
      }
      for (const Billboard& b : w.billboards)
        if (!b.moving)  // plants: their crowns are wider than their pots, so half the width counts
          d_min = std::min(d_min, cv::norm(p - b.p0) - 0.25 * b.width);
      if (d_min < kClearance && collisions++ == 0)
        first = "s " + std::to_string(s) + " offset " + std::to_string(offset) + ": " + std::to_string(d_min) + " m";
      if (offset == 0.0)
        nearest = d_min;
    }
    nearest_per_point.push_back(nearest);
    nearest_overall = std::min(nearest_overall, nearest);
  }
  EXPECT_EQ(collisions, 0) << "first at " << first;
  // Walls 1-2 m away in places (the corridors), nothing within 2.8 m in others (the atrium, where
  // the vitrines are the nearest).
  const auto count = [&](double lo, double hi) {
    return std::count_if(nearest_per_point.begin(), nearest_per_point.end(),
                         [&](double d) { return d >= lo && d <= hi; });
  };
  EXPECT_GT(count(1.0, 2.0), 300);  // > 30 m of the route
  EXPECT_GT(count(2.8, 1e9), 40);   // > 4 m of the route
  EXPECT_GT(nearest_overall, 1.0);
  // The ground truth stays on the route's band.
  for (const GroundTruthFrame& f : seq("museum").groundTruth())
  {
    const double s = w.route.nearestArcLength({ f.pose.x, f.pose.y });
    EXPECT_LT(cv::norm(cv::Point2d(f.pose.x, f.pose.y) - w.route.point(s)), reach + 0.02) << "frame " << f.frame;
  }
}

TEST_F(SynthWorlds, MuseumPlainCorridorsHaveLittleTexture)
{
  REQUIRE_MUSEUM_PHOTOS();
  const SyntheticSequence& s = seq("museum");
  const World& w = s.world();
  ASSERT_EQ(w.plain_stretches.size(), 2u);
  // The side views of the galleries (pictures on coloured walls) as the reference.
  const double gallery =
      gradientEnergy(sideBands(s.renderer(), s.renderPanorama(w.alias_pairs.front().a, 0.0, Lighting{}, clean())));
  for (const auto& [s0, s1] : w.plain_stretches)
  {
    ASSERT_GT(s1 - s0, 6.0);
    for (double f : { 0.25, 0.5, 0.75 })
    {
      const Pose2D p = routePose(w.route, s0 + f * (s1 - s0));
      const double plain = gradientEnergy(sideBands(s.renderer(), s.renderPanorama(p, 0.0, Lighting{}, clean())));
      EXPECT_LT(plain, 0.35 * gallery) << "at " << p.x << ", " << p.y << ": plain " << plain << " gallery " << gallery;
    }
  }
}

TEST_F(SynthWorlds, MuseumFramesCarryItsSensorModelAndTheOthersDoNot)
{
  REQUIRE_ALL_PHOTOS();
  EXPECT_GT(seq("museum").world().sensor.jpeg_quality, 0);
  EXPECT_GT(seq("museum").world().sensor.cameras, 0);
  for (const std::string other : { "campus", "corridors" })
  {
    // The old worlds' frames are what the renderer gives (their sensor model is the identity).
    const SyntheticSequence& o = seq(other);
    const SensorModel& m = o.world().sensor;
    EXPECT_EQ(m.jpeg_quality, 0) << other;
    EXPECT_EQ(m.cameras, 0) << other;
    EXPECT_EQ(m.shot_noise, 0.0) << other;
  }
  // A museum frame against the same view without the sensor model: darker at the seams between
  // the rig's cameras than at their centres.
  const SyntheticSequence& s = seq("museum");
  const std::size_t i = 420;
  RenderFlags flags = clean();
  flags.occluders = true;
  const cv::Mat raw =
      s.renderPanorama(s.frame(i).truth.pose, s.frame(i).time, s.lapLighting(s.frame(i).truth.lap), flags);
  const cv::Mat frame = s.renderFrame(i);
  cv::Mat rf, ff;
  cv::cvtColor(raw, rf, cv::COLOR_BGR2GRAY);
  cv::cvtColor(frame, ff, cv::COLOR_BGR2GRAY);
  const int cameras = s.world().sensor.cameras;
  double centre_ratio = 0.0, seam_ratio = 0.0;
  for (int k = 0; k < cameras; ++k)
  {
    const int centre = (kW / 2 + k * kW / cameras) % kW;
    const int seam = (centre + kW / (2 * cameras)) % kW;
    const auto ratio = [&](int col) { return cv::mean(ff.col(col))[0] / std::max(1.0, cv::mean(rf.col(col))[0]); };
    centre_ratio += ratio(centre) / cameras;
    seam_ratio += ratio(seam) / cameras;
  }
  EXPECT_LT(seam_ratio, centre_ratio - 0.1) << "seams " << seam_ratio << " centres " << centre_ratio;
}

TEST(MuseumPhotos, MissingPhotographsNameThePackage)
{
  PhotoPackage p = worldPhotos("museum");
  p.dir = "/nonexistent/backgrounds";
  for (const PhotoPackage& bad :
       { p, PhotoPackage{ p.package, std::filesystem::temp_directory_path().string(), p.files } })
  {
    try
    {
      PhotoLibrary library(bad, 8);
      ADD_FAILURE() << "missing photographs accepted in " << bad.dir;
    }
    catch (const std::invalid_argument& e)
    {
      EXPECT_NE(std::string(e.what()).find("lomiri-wallpapers-16.04"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("texture_dir"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(worldPhotos("moon"), std::invalid_argument);
}

TEST_F(SynthWorlds, MuseumAcceptsAnotherTextureFolder)
{
  REQUIRE_ALL_PHOTOS();
  // texture_dir set: any folder of photographs, with stand-ins for the museum's own.
  SynthOptions o = smallOptions("museum");
  o.texture_dir = kDefaultTextureDir;
  o.max_frames = 3;
  const SyntheticSequence other(o);
  EXPECT_EQ(other.size(), 3u);
  const Pose2D p = seq("museum").world().alias_pairs.front().a;
  EXPECT_GT(cv::norm(other.renderPanorama(p, 0.0, Lighting{}, clean()),
                     seq("museum").renderPanorama(p, 0.0, Lighting{}, clean()), cv::NORM_L1),
            0.0);
}
