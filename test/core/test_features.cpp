// MSER + SIFT features on a photographic panorama: seam handling and invariances.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "omni_topo_slam/core/features/mser_sift.h"

using namespace omni_topo_slam;

namespace
{
/// A 1024x309 "panorama" cut from a photograph of the Debian mate-backgrounds package.
cv::Mat photoPanorama()
{
  const std::string path = "/usr/share/backgrounds/mate/nature/Dune.jpg";
  cv::Mat photo = cv::imread(path, cv::IMREAD_COLOR);
  if (photo.empty())
    ADD_FAILURE() << "missing " << path << " (Debian package mate-backgrounds; scripts/setup installs it)";
  cv::Mat pano;
  if (!photo.empty())
    cv::resize(photo(cv::Rect(0, photo.rows / 4, photo.cols, photo.cols * 309 / 1024)), pano, cv::Size(1024, 309), 0, 0,
               cv::INTER_AREA);
  return pano;
}

/// The defaults without the ground mask: the test photos are not a robot's view.
FeatureParams photoParams()
{
  FeatureParams params;
  params.mask_bottom = 0.0;
  return params;
}

cv::Mat shiftColumns(const cv::Mat& image, int shift)
{
  cv::Mat out(image.size(), image.type());
  const int w = image.cols;
  const int s = ((shift % w) + w) % w;
  image.colRange(0, w - s).copyTo(out.colRange(s, w));
  if (s > 0)
    image.colRange(w - s, w).copyTo(out.colRange(0, s));
  return out;
}

/// Fraction of features of `a`, moved by `shift` columns (circularly), that have a feature of
/// `b` within 1.5 px.
double fractionFound(const FeatureSet& a, const FeatureSet& b, int shift)
{
  if (a.empty())
    return 0.0;
  int found = 0;
  const float w = static_cast<float>(a.image_width);
  for (const auto& kp : a.keypoints)
  {
    const cv::Point2f target(std::fmod(kp.pt.x + shift + w, w), kp.pt.y);
    for (const auto& other : b.keypoints)
    {
      float dx = std::abs(other.pt.x - target.x);
      dx = std::min(dx, w - dx);
      if (dx < 1.5f && std::abs(other.pt.y - target.y) < 1.5f)
      {
        ++found;
        break;
      }
    }
  }
  return static_cast<double>(found) / a.size();
}
}  // namespace

TEST(Features, PhotoGivesHundredsOfFeaturesWithDescriptors)
{
  const cv::Mat pano = photoPanorama();
  ASSERT_FALSE(pano.empty());
  FeatureParams params = photoParams();
  params.width = 0;
  const FeatureSet f = FeatureExtractor(params, true).extract(pano);
  EXPECT_GT(f.size(), 300u);
  ASSERT_EQ(f.descriptors.rows, static_cast<int>(f.size()));
  EXPECT_EQ(f.descriptors.cols, 128);
  for (const auto& kp : f.keypoints)
  {
    ASSERT_GE(kp.pt.x, 0.f);
    ASSERT_LT(kp.pt.x, 1024.f);
    ASSERT_EQ(kp.angle, 0.f);  // upright SIFT
  }
  // SIFT descriptors are normalised: every row has about the same norm (~512 in OpenCV).
  for (int i = 0; i < f.descriptors.rows; ++i)
    ASSERT_NEAR(cv::norm(f.descriptors.row(i)), 512.0, 60.0);
}

TEST(Features, CircularShiftGivesShiftedFeatures)
{
  const cv::Mat pano = photoPanorama();
  ASSERT_FALSE(pano.empty());
  FeatureParams params = photoParams();
  params.width = 0;
  params.max_features = 0;
  const FeatureExtractor extractor(params, true);
  const FeatureSet a = extractor.extract(pano);
  // A shift that moves the seam through the middle of the picture.
  const FeatureSet b = extractor.extract(shiftColumns(pano, 512));
  EXPECT_GT(fractionFound(a, b, 512), 0.95);
  EXPECT_GT(fractionFound(b, a, -512), 0.95);
  // Without wrap handling the seam loses the regions that cross it.
  const FeatureExtractor planar(params, false);
  const FeatureSet pa = planar.extract(pano);
  const FeatureSet pb = planar.extract(shiftColumns(pano, 512));
  EXPECT_LT(fractionFound(pa, pb, 512), fractionFound(a, b, 512));
}

TEST(Features, GlobalGainAndGammaKeepMostFeatures)
{
  const cv::Mat pano = photoPanorama();
  ASSERT_FALSE(pano.empty());
  FeatureParams params = photoParams();
  params.width = 0;
  params.max_features = 0;
  const FeatureExtractor extractor(params, true);
  const FeatureSet a = extractor.extract(pano);
  cv::Mat darker;
  pano.convertTo(darker, -1, 0.7, 0.0);
  cv::Mat lut(1, 256, CV_8U);
  for (int v = 0; v < 256; ++v)
    lut.at<uchar>(v) = cv::saturate_cast<uchar>(255.0 * std::pow(v / 255.0, 1.3));
  cv::LUT(darker, lut, darker);
  const FeatureSet b = extractor.extract(darker);
  // Plain histogram equalisation undoes any monotonic tone change (up to quantisation) ...
  params.equalize_clip = 0.0;
  const FeatureExtractor plain(params, true);
  EXPECT_GT(fractionFound(plain.extract(pano), plain.extract(darker), 0), 0.6);
  // ... the contrast-limited default only partly, but still keeps most features.
  EXPECT_GT(fractionFound(a, b, 0), 0.5);
  // Without any equalisation fewer survive than with it.
  params.equalize = false;
  const FeatureExtractor none(params, true);
  EXPECT_LT(fractionFound(none.extract(pano), none.extract(darker), 0), fractionFound(a, b, 0));
}

TEST(Features, FlatImageHasNoFeaturesAndEmptyInputIsHandled)
{
  const FeatureExtractor extractor(photoParams(), true);
  EXPECT_TRUE(extractor.extract(cv::Mat(309, 1024, CV_8UC3, cv::Scalar(40, 40, 40))).empty());
  const FeatureSet none = extractor.extract(cv::Mat());
  EXPECT_TRUE(none.empty());
  EXPECT_EQ(none.descriptors.cols, 128);
}

TEST(Features, ScaledExtractionReportsInputCoordinates)
{
  const cv::Mat pano = photoPanorama();
  ASSERT_FALSE(pano.empty());
  FeatureParams params = photoParams();
  params.width = 512;
  const FeatureSet f = FeatureExtractor(params, true).extract(pano);
  ASSERT_GT(f.size(), 50u);
  EXPECT_EQ(f.image_width, 1024);
  float max_x = 0, max_y = 0;
  for (const auto& kp : f.keypoints)
  {
    max_x = std::max(max_x, kp.pt.x);
    max_y = std::max(max_y, kp.pt.y);
  }
  EXPECT_GT(max_x, 700.f);  // not in the 512-wide working image's coordinates
  EXPECT_GT(max_y, 200.f);
}

TEST(Features, BottomMaskLeavesNoFeatureThereAndKeepsTheRest)
{
  const cv::Mat pano = photoPanorama();
  ASSERT_FALSE(pano.empty());
  FeatureParams params = photoParams();
  const FeatureSet full = FeatureExtractor(params, true).extract(pano);
  params.mask_bottom = 0.4;
  const FeatureSet masked = FeatureExtractor(params, true).extract(pano);
  const float limit = 0.6f * static_cast<float>(pano.rows);
  std::size_t above = 0;
  for (const auto& kp : full.keypoints)
    above += kp.pt.y < limit - 10.f ? 1 : 0;  // clear of the cut, where regions are truncated
  ASSERT_GT(above, 30u);
  ASSERT_LT(above, full.size());  // the photo has features below the cut too
  for (const auto& kp : masked.keypoints)
    EXPECT_LT(kp.pt.y, limit);
  // Above the cut the features are much the same (equalisation now ignores the masked rows).
  EXPECT_GT(masked.size(), above / 2);
  EXPECT_LT(masked.size(), full.size());
}

namespace
{
/// Of the features of `squashed` (the photo resized by `sx` in x) whose region is also found in
/// the photo (one centre within 1.5 px after undoing the resize), the fraction whose nearest
/// descriptor among all of the photo's features is that region's.
double foreshortenedNearestNeighbourRate(const FeatureSet& photo, const FeatureSet& squashed, double sx)
{
  int pairs = 0, correct = 0;
  for (std::size_t i = 0; i < squashed.size(); ++i)
  {
    const cv::Point2f target(static_cast<float>(squashed.keypoints[i].pt.x / sx), squashed.keypoints[i].pt.y);
    // Nested regions share a centre: only a region with one candidate within 1.5 px is a pair.
    int counterpart = -1, candidates = 0;
    for (std::size_t j = 0; j < photo.size(); ++j)
      if (cv::norm(photo.keypoints[j].pt - target) < 1.5)
      {
        counterpart = static_cast<int>(j);
        ++candidates;
      }
    if (candidates != 1)
      continue;
    ++pairs;
    int nearest = -1;
    double best = std::numeric_limits<double>::infinity();
    for (int j = 0; j < photo.descriptors.rows; ++j)
    {
      const double d = cv::norm(squashed.descriptors.row(static_cast<int>(i)), photo.descriptors.row(j), cv::NORM_L2);
      if (d < best)
      {
        best = d;
        nearest = j;
      }
    }
    correct += nearest == counterpart ? 1 : 0;
  }
  EXPECT_GT(pairs, 50) << "too few regions found in both images to compare descriptors";
  return pairs > 0 ? static_cast<double>(correct) / pairs : 0.0;
}
}  // namespace

// A wall seen obliquely is foreshortened across the view. MSER regions follow the distortion
// (their ellipses flatten), so a descriptor taken on the affine-normalised patch sees the same
// texture in both views, while an upright circle on the image sees a squashed one.
TEST(Features, AffinePatchesMatchAForeshortenedViewBetterThanCircles)
{
  const cv::Mat pano = photoPanorama();
  ASSERT_FALSE(pano.empty());
  const double sx = 0.5;
  cv::Mat squashed;
  cv::resize(pano, squashed, cv::Size(static_cast<int>(std::lround(pano.cols * sx)), pano.rows), 0, 0, cv::INTER_AREA);
  FeatureParams params = photoParams();
  params.width = 0;
  params.max_features = 0;
  // One detector for both images: the squashed one is plain enough for the finer pass, whose
  // smallest regions this comparison of descriptors is not about.
  params.fine_delta = 0;
  params.affine_patches = false;
  const FeatureExtractor circles(params, false);
  params.affine_patches = true;
  const FeatureExtractor affine(params, false);
  const FeatureSet affine_photo = affine.extract(pano);
  ASSERT_EQ(affine_photo.descriptors.rows, static_cast<int>(affine_photo.size()));
  const double circle_rate = foreshortenedNearestNeighbourRate(circles.extract(pano), circles.extract(squashed), sx);
  const double affine_rate = foreshortenedNearestNeighbourRate(affine_photo, affine.extract(squashed), sx);
  EXPECT_GT(affine_rate, 0.8);  // most regions still find their own descriptor ...
  // ... where upright circles lose a large share of them.
  EXPECT_GT(affine_rate, circle_rate + 0.1) << "circles " << circle_rate << ", affine patches " << affine_rate;
}

namespace
{
/// A flat grey 1024x309 frame with zero-mean noise of `sigma` grey levels, blurred by `blur` px
/// before scaling (correlated noise, as a camera's noise reduction leaves it), optionally JPEG
/// compressed: a bare painted wall as a noisy camera sees it.
cv::Mat noisyFlatFrame(double sigma, double blur, int jpeg_quality, std::uint64_t seed)
{
  cv::Mat noise(309, 1024, CV_32FC1);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
  if (blur > 0.0)
    cv::GaussianBlur(noise, noise, cv::Size(), blur);
  cv::Scalar mean, sd;
  cv::meanStdDev(noise, mean, sd);
  cv::Mat grey;
  noise.convertTo(grey, CV_8UC1, sigma / sd[0], 128.0);
  cv::Mat bgr;
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  if (jpeg_quality > 0)
  {
    std::vector<uchar> bytes;
    cv::imencode(".jpg", bgr, bytes, { cv::IMWRITE_JPEG_QUALITY, jpeg_quality });
    bgr = cv::imdecode(bytes, cv::IMREAD_COLOR);
  }
  return bgr;
}

/// `image` with correlated noise of `sigma` grey levels added (see noisyFlatFrame).
cv::Mat withNoise(const cv::Mat& image, double sigma, double blur, std::uint64_t seed)
{
  cv::Mat noise(image.size(), CV_32FC3);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
  cv::GaussianBlur(noise, noise, cv::Size(), blur);
  cv::Scalar mean, sd;
  cv::meanStdDev(noise.reshape(1), mean, sd);
  cv::Mat f;
  image.convertTo(f, CV_32FC3);
  f += noise * (sigma / sd[0]);
  cv::Mat out;
  f.convertTo(out, CV_8UC3);
  return out;
}
}  // namespace

TEST(Features, NoiseLevelIsThatOfTheFlatAreasNotOfShadingOrTexture)
{
  const cv::Mat pano = photoPanorama();
  ASSERT_FALSE(pano.empty());
  // Left half the photo, right half a plain wall shaded from 60 to 200 grey levels.
  cv::Mat grey;
  cv::cvtColor(pano, grey, cv::COLOR_BGR2GRAY);
  for (int y = 0; y < grey.rows; ++y)
    for (int x = grey.cols / 2; x < grey.cols; ++x)
      grey.at<uchar>(y, x) = cv::saturate_cast<uchar>(60.0 + 140.0 * (x - grey.cols / 2) / (grey.cols / 2) + 0.05 * y);
  EXPECT_LT(flatNoiseLevel(grey), 0.6);  // a ramp is no noise (only its rounding to whole levels is)
  constexpr double kSigma = 3.0;
  cv::Mat noise(grey.size(), CV_32FC1), noisy;
  cv::RNG rng(5);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, kSigma);
  cv::Mat f;
  grey.convertTo(f, CV_32FC1);
  f += noise;
  f.convertTo(noisy, CV_8UC1);
  EXPECT_NEAR(flatNoiseLevel(noisy), kSigma, 0.2 * kSigma);
}

// A bare wall seen by a noisy camera: the equalisation raises the noise where the histogram
// peaks, and a fine MSER step turns it into regions that match nothing. The noise floor keeps
// both the gain and the steps above it, for white, correlated and JPEG-compressed noise.
TEST(Features, FlatNoisyWallGivesNoFeatures)
{
  FeatureParams params = photoParams();
  params.fine_below = std::numeric_limits<int>::max();  // the finer second pass runs as well
  FeatureParams no_floor = params;
  no_floor.noise_floor = 0.0;
  struct Case
  {
    double sigma, blur;
    int jpeg;
    bool many_without_floor;  ///< without the floor, many regions (the smoothest noise gives a few dozen)
  };
  for (const Case& c : { Case{ 6.0, 0.0, 0, true }, Case{ 4.0, 0.7, 0, true }, Case{ 6.0, 1.2, 0, true },
                         Case{ 8.0, 2.5, 0, true }, Case{ 5.0, 4.0, 0, false }, Case{ 6.0, 1.0, 75, true } })
  {
    const cv::Mat wall = noisyFlatFrame(c.sigma, c.blur, c.jpeg, 11);
    EXPECT_LE(FeatureExtractor(params, true).extract(wall).size(), 2u)
        << "sigma " << c.sigma << " blur " << c.blur << " jpeg " << c.jpeg;
    if (c.many_without_floor)
    {
      EXPECT_GT(FeatureExtractor(no_floor, true).extract(wall).size(), 20u)
          << "sigma " << c.sigma << " blur " << c.blur << " jpeg " << c.jpeg;
    }
  }
}

// Real texture keeps its features under the same noise: the floor limits the gain only on the
// levels of the flat areas.
TEST(Features, NoisyPhotoKeepsItsFeatures)
{
  const cv::Mat pano = photoPanorama();
  ASSERT_FALSE(pano.empty());
  FeatureParams params = photoParams();
  params.width = 0;
  params.max_features = 0;
  params.fine_delta = 0;  // the floor alone
  const FeatureSet clean = FeatureExtractor(params, true).extract(pano);
  const FeatureSet noisy = FeatureExtractor(params, true).extract(withNoise(pano, 3.0, 1.2, 3));
  ASSERT_GT(clean.size(), 300u);
  EXPECT_GT(fractionFound(clean, noisy, 0), 0.5);
  EXPECT_GT(noisy.size(), clean.size() * 2 / 3);
}

// A frame with few features gets a second, finer pass that adds regions and keeps the first
// pass's; a frame with enough does not. A frame that is plain at a glance gets only the finer
// pass, which finds nearly all that the first would have.
TEST(Features, FewFeaturesGetASecondFinerPass)
{
  const cv::Mat pano = photoPanorama();
  ASSERT_FALSE(pano.empty());
  FeatureParams params = photoParams();
  params.width = 0;
  params.max_features = 0;
  params.fine_texture = 0.0;  // the first pass always runs: the second one only by its count
  FeatureParams single = params;
  single.fine_delta = 0;
  // The photo at 30 % of its contrast, which the contrast-limited equalisation restores only in
  // part: a dim, low-texture scene.
  cv::Mat faint;
  pano.convertTo(faint, -1, 0.3, 0.7 * 128.0);
  const FeatureSet one = FeatureExtractor(single, true).extract(faint);
  const FeatureSet two = FeatureExtractor(params, true).extract(faint);
  ASSERT_LT(static_cast<int>(one.size()), params.fine_below);
  EXPECT_GT(two.size(), one.size() * 3 / 2);
  EXPECT_GT(fractionFound(one, two, 0), 0.95);
  // The photo itself has enough features: the second pass does not run.
  const FeatureSet rich_one = FeatureExtractor(single, true).extract(pano);
  const FeatureSet rich_two = FeatureExtractor(params, true).extract(pano);
  ASSERT_GE(static_cast<int>(rich_one.size()), params.fine_below);
  EXPECT_EQ(rich_two.size(), rich_one.size());
  // Every frame counted as plain: only the finer pass, about as many features as both passes,
  // most of the first pass's among them.
  FeatureParams plain = params;
  plain.fine_texture = 1.0;
  const FeatureSet fine_only = FeatureExtractor(plain, true).extract(faint);
  EXPECT_GT(fine_only.size(), two.size() * 3 / 4);
  EXPECT_GT(fractionFound(one, fine_only, 0), 0.85);
}
