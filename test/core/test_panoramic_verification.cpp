// The panoramic verification on correspondences made from a known planar motion of a
// cylindrical camera (the renderer's model): scene points around the robot, seen from two poses,
// with outliers drawn at random.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include <opencv2/core.hpp>

#include "omni_topo_slam/core/matching/panoramic_verification.h"

using namespace omni_topo_slam;

namespace
{
constexpr double kPi = 3.14159265358979323846;
const cv::Size kSize(1024, 309);

/** @brief A cylindrical panorama at a planar pose (x runs clockwise, the horizon at H/2). */
struct Camera
{
  double x = 0.0, y = 0.0, yaw = 0.0;
  double height = 1.2;

  /// Image point of a scene point (X, Y, Z), as synth/renderer.h projects it.
  cv::Point2f project(const cv::Point3d& p, const cv::Size& size) const
  {
    const double f = size.width / (2.0 * kPi);
    const double d = std::hypot(p.x - x, p.y - y);
    double alpha = std::atan2(p.y - y, p.x - x) - yaw;  // counter-clockwise from the heading
    double u = size.width * (kPi - alpha) / (2.0 * kPi) - 0.5;
    u = std::fmod(std::fmod(u, size.width) + size.width, size.width);
    const double v = size.height / 2.0 - f * (p.z - height) / d - 0.5;
    return cv::Point2f(static_cast<float>(u), static_cast<float>(v));
  }
};

double angleError(double a, double b)
{
  return std::abs(std::remainder(a - b, 2.0 * kPi));
}

/** @brief n true correspondences of scene points 4-30 m away, then `outliers` random ones. */
struct Matches
{
  std::vector<cv::Point2f> p, q;  ///< p: current image, q: base image
  int true_count = 0;
};

Matches simulate(const Camera& current, const Camera& base, int n, int outliers, unsigned seed, double min_depth = 4.0)
{
  cv::RNG rng(seed);
  Matches m;
  while (m.true_count < n)
  {
    const double bearing = rng.uniform(0.0, 2.0 * kPi);
    const double depth = rng.uniform(min_depth, 30.0);
    const cv::Point3d point(depth * std::cos(bearing), depth * std::sin(bearing), rng.uniform(0.3, 4.0));
    const cv::Point2f a = current.project(point, kSize), b = base.project(point, kSize);
    // Only points both cameras see inside the image, like real features.
    if (a.y < 0 || a.y >= kSize.height || b.y < 0 || b.y >= kSize.height)
      continue;
    m.p.push_back(a + cv::Point2f(static_cast<float>(rng.gaussian(0.5)), static_cast<float>(rng.gaussian(0.5))));
    m.q.push_back(b + cv::Point2f(static_cast<float>(rng.gaussian(0.5)), static_cast<float>(rng.gaussian(0.5))));
    ++m.true_count;
  }
  for (int i = 0; i < outliers; ++i)
  {
    m.p.emplace_back(rng.uniform(0.f, static_cast<float>(kSize.width)), rng.uniform(0.f, 0.7f * kSize.height));
    m.q.emplace_back(rng.uniform(0.f, static_cast<float>(kSize.width)), rng.uniform(0.f, 0.7f * kSize.height));
  }
  return m;
}

/// Of the fit's inliers: how many are true (index < true_count) and how many outliers.
std::pair<int, int> split(const PanoramicFit& fit, int true_count)
{
  int good = 0, bad = 0;
  for (int i : fit.inliers)
    (i < true_count ? good : bad)++;
  return { good, bad };
}
}  // namespace

TEST(PanoramicVerification, BinomialTailMatchesClosedForms)
{
  EXPECT_NEAR(log10BinomialTail(10, 10, 0.5), -10.0 * std::log10(2.0), 1e-9);
  EXPECT_NEAR(log10BinomialTail(1, 1, 0.3), std::log10(0.3), 1e-9);
  EXPECT_NEAR(log10BinomialTail(3, 2, 0.5), std::log10(0.5), 1e-9);  // (3 + 1) / 8
  EXPECT_DOUBLE_EQ(log10BinomialTail(20, 0, 0.1), 0.0);
  EXPECT_TRUE(std::isinf(log10BinomialTail(5, 6, 0.5)));
  // Far in the tail it stays finite: 300 of 1000 at p = 0.05 (mean 50).
  const double deep = log10BinomialTail(1000, 300, 0.05);
  EXPECT_TRUE(std::isfinite(deep));
  EXPECT_LT(deep, -100.0);
}

TEST(PanoramicVerification, ATurnOnTheSpotIsAShiftAndGivesTheHeading)
{
  // The same position, turned by +50 degrees (counter-clockwise): every true match agrees on
  // one shift, including those that wrap across the seam.
  const Camera base;
  Camera current = base;
  current.yaw = 50.0 * kPi / 180.0;
  const Matches m = simulate(current, base, 80, 80, 1);
  const PanoramicFit fit = verifyPanoramic(m.p, m.q, kSize, kSize, VerifyParams{});
  const auto [good, bad] = split(fit, m.true_count);
  EXPECT_GE(good, 78);
  EXPECT_LE(bad, 6);  // random matches fall in the window at about 6 / 180
  EXPECT_LT(angleError(fit.heading, current.yaw), 0.5 * kPi / 180.0);
  EXPECT_LT(fit.log10_nfa, -30.0);
}

TEST(PanoramicVerification, AReverseTraversalIsHalfATurn)
{
  const Camera base;
  Camera current = base;
  current.x = 0.5;
  current.yaw = kPi;
  const Matches m = simulate(current, base, 60, 40, 2);
  const PanoramicFit fit = verifyPanoramic(m.p, m.q, kSize, kSize, VerifyParams{});
  EXPECT_GE(split(fit, m.true_count).first, 55);
  EXPECT_LT(angleError(fit.heading, kPi), 1.0 * kPi / 180.0);
}

TEST(PanoramicVerification, TheParallaxTermKeepsTrueMatchesOfATranslation)
{
  // 2.5 m sideways and a 20 degree turn, scene points 4-30 m away: bearings change by up to
  // ~30 degrees, more than a shift's tolerance. The sinusoid of the translation keeps most of
  // them; a pure shift model loses many.
  const Camera base;
  Camera current;
  current.y = 2.5;
  current.yaw = -20.0 * kPi / 180.0;
  const Matches m = simulate(current, base, 120, 60, 3);
  VerifyParams with;
  VerifyParams shift_only;
  shift_only.max_parallax = 0.0;
  const PanoramicFit a = verifyPanoramic(m.p, m.q, kSize, kSize, with);
  const PanoramicFit b = verifyPanoramic(m.p, m.q, kSize, kSize, shift_only);
  const int kept_with = split(a, m.true_count).first, kept_without = split(b, m.true_count).first;
  EXPECT_GE(kept_with, 0.7 * m.true_count);
  EXPECT_GT(kept_with, kept_without + 10);
  EXPECT_LE(split(a, m.true_count).second, 8);
  EXPECT_LT(angleError(a.heading, current.yaw), 3.0 * kPi / 180.0);
  EXPECT_GT(a.parallax, 0.0);
}

TEST(PanoramicVerification, RandomMatchesAreNotSignificant)
{
  // Only outliers: the densest window holds a few by chance, which the NFA calls an accident,
  // while a handful of true matches among them is already significant.
  const Camera base;
  for (unsigned seed = 10; seed < 20; ++seed)
  {
    const Matches noise = simulate(base, base, 0, 60, seed);
    const PanoramicFit fit = verifyPanoramic(noise.p, noise.q, kSize, kSize, VerifyParams{});
    EXPECT_GT(fit.log10_nfa, -2.0) << "seed " << seed;
    EXPECT_LE(fit.inliers.size(), 10u) << "seed " << seed;
    const Matches some = simulate(base, base, 15, 60, seed);
    EXPECT_LT(verifyPanoramic(some.p, some.q, kSize, kSize, VerifyParams{}).log10_nfa, -5.0) << "seed " << seed;
  }
}

TEST(PanoramicVerification, RowsThatMoveTooFarAreOutliers)
{
  // The same shift for all, but half the matches also move by a third of the image height.
  const Camera base;
  Matches m = simulate(base, base, 40, 0, 4);
  for (std::size_t i = 0; i < m.q.size(); i += 2)
    m.q[i].y = std::fmod(m.q[i].y + kSize.height / 3.0f, static_cast<float>(kSize.height));
  const PanoramicFit fit = verifyPanoramic(m.p, m.q, kSize, kSize, VerifyParams{});
  EXPECT_EQ(fit.candidates, 20);
  for (int i : fit.inliers)
    EXPECT_EQ(i % 2, 1) << "match " << i;
}

TEST(PanoramicVerification, ImagesOfDifferentWidthsCompareAsAngles)
{
  // A base image twice as wide: coordinates are angles, so the fit is the same.
  const Camera base;
  Camera current;
  current.yaw = -1.0;
  Matches m = simulate(current, base, 50, 20, 5);
  const cv::Size wide(2 * kSize.width, 2 * kSize.height);
  for (auto& q : m.q)
    q *= 2.0f;
  const PanoramicFit fit = verifyPanoramic(m.p, m.q, kSize, wide, VerifyParams{});
  EXPECT_GE(split(fit, m.true_count).first, 48);
  EXPECT_LT(angleError(fit.heading, -1.0), 0.5 * kPi / 180.0);
}

TEST(PanoramicVerification, DisabledKeepsEverythingAndDegenerateInputIsHandled)
{
  VerifyParams off;
  off.enabled = false;
  const Matches m = simulate(Camera{}, Camera{}, 5, 5, 6);
  const PanoramicFit all = verifyPanoramic(m.p, m.q, kSize, kSize, off);
  EXPECT_EQ(all.inliers.size(), 10u);
  EXPECT_TRUE(std::isnan(all.heading));

  const PanoramicFit none = verifyPanoramic({}, {}, kSize, kSize, VerifyParams{});
  EXPECT_TRUE(none.inliers.empty());
  EXPECT_TRUE(std::isnan(none.heading));
  EXPECT_DOUBLE_EQ(none.log10_nfa, 0.0);

  const std::vector<cv::Point2f> one{ { 10.f, 10.f } };
  const PanoramicFit single = verifyPanoramic(one, one, kSize, kSize, VerifyParams{});
  EXPECT_EQ(single.inliers.size(), 1u);
  EXPECT_NEAR(single.heading, 0.0, 1e-9);

  EXPECT_THROW(verifyPanoramic(one, {}, kSize, kSize, VerifyParams{}), std::invalid_argument);
  EXPECT_THROW(verifyPanoramic(one, one, cv::Size(), kSize, VerifyParams{}), std::invalid_argument);
}

TEST(AzimuthCoverage, CountsTheTexturedSectorsThatHoldAMatch)
{
  // 12 sectors of 100 px in a 1200 px panorama; four features in each of sectors 0..5, one in
  // sector 6 (too few to count as textured), none beyond.
  const int width = 1200;
  std::vector<cv::Point2f> features;
  for (int s = 0; s < 6; ++s)
    for (int i = 0; i < 4; ++i)
      features.emplace_back(100.0f * s + 10.0f + 20.0f * i, 50.0f);
  features.emplace_back(650.0f, 50.0f);
  EXPECT_DOUBLE_EQ(azimuthCoverage(features, {}, width), 0.0);
  // Matches in sectors 0 and 3 (two in 3): 2 of the 6 textured sectors.
  EXPECT_DOUBLE_EQ(azimuthCoverage(features, { { 15, 5 }, { 310, 5 }, { 330, 5 } }, width), 2.0 / 6.0);
  // A match in the untextured sector 6 or beyond does not count; every textured one does.
  std::vector<cv::Point2f> all = { { 650, 5 }, { 1100, 5 } };
  for (int s = 0; s < 6; ++s)
    all.emplace_back(100.0f * s + 50.0f, 5.0f);
  EXPECT_DOUBLE_EQ(azimuthCoverage(features, all, width), 1.0);
}

TEST(AzimuthCoverage, WrapsColumnsAndHandlesNothingTextured)
{
  const int width = 1200;
  // The last sector, reached by x = 1199 and by x = -1 (the seam wraps); x = 1200 is sector 0.
  const std::vector<cv::Point2f> last = { { 1150, 0 }, { 1160, 0 }, { 1199, 0 } };
  EXPECT_DOUBLE_EQ(azimuthCoverage(last, { { -1, 0 } }, width), 1.0);
  EXPECT_DOUBLE_EQ(azimuthCoverage(last, { { 1200, 0 } }, width), 0.0);
  EXPECT_DOUBLE_EQ(azimuthCoverage({}, { { 10, 0 } }, width), 0.0);
  EXPECT_DOUBLE_EQ(azimuthCoverage(last, last, 0), 0.0);
  const std::vector<cv::Point2f> nan = { { std::nanf(""), 0 } };
  EXPECT_DOUBLE_EQ(azimuthCoverage(last, nan, width), 0.0);
}
