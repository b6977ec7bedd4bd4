// The debug picture (debug_image.h): boundaries, features and matched features where they
// belong, and across the panorama's seam when the image wraps.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "omni_topo_slam/core/debug_image.h"

using namespace omni_topo_slam;

namespace
{
const cv::Vec3b kGrey(128, 128, 128);

/// Pixels of `canvas` inside the square of half-side `half` around `centre` that satisfy `is`.
template <typename Predicate>
int countAround(const cv::Mat3b& canvas, cv::Point centre, int half, Predicate is)
{
  int n = 0;
  for (int y = std::max(0, centre.y - half); y <= std::min(canvas.rows - 1, centre.y + half); ++y)
    for (int x = std::max(0, centre.x - half); x <= std::min(canvas.cols - 1, centre.x + half); ++x)
      n += is(canvas(y, x)) ? 1 : 0;
  return n;
}

FrameDetails greyFrame(int width, int height)
{
  FrameDetails details;
  details.image = cv::Mat(height, width, CV_8UC1, cv::Scalar(128));
  details.features.image_width = width;
  details.features.image_height = height;
  return details;
}
}  // namespace

TEST(DebugImage, EmptyDetailsGiveAnEmptyPicture)
{
  EXPECT_TRUE(drawFrameDetails(FrameDetails()).empty());
}

TEST(DebugImage, BoundariesIncludeTheSeamOnlyWhenTheImageWraps)
{
  FrameDetails details = greyFrame(40, 20);
  details.labels = cv::Mat1i(20, 40, 0);
  details.labels.colRange(10, 40).setTo(1);
  const DebugStyle style;
  const cv::Mat3b wrapped = drawFrameDetails(details, style);
  ASSERT_EQ(wrapped.size(), cv::Size(40, 20));
  for (int x = 0; x < 40; ++x)
  {
    // x = 9: the right neighbour differs; x = 39: the first column, across the seam, differs.
    const bool boundary = x == 9 || x == 39;
    EXPECT_EQ(wrapped(10, x), boundary ? cv::Vec3b(255, 0, 255) : kGrey) << "x = " << x;
  }
  DebugStyle flat;
  flat.wrap = false;
  const cv::Mat3b cut = drawFrameDetails(details, flat);
  EXPECT_EQ(cut(10, 9), cv::Vec3b(255, 0, 255));
  EXPECT_EQ(cut(10, 39), kGrey);
}

TEST(DebugImage, SmallerLabelsAreScaledToTheImage)
{
  FrameDetails details = greyFrame(80, 40);
  details.labels = cv::Mat1i(20, 40, 0);  // half size: the boundary at 19|20 becomes 39|40
  details.labels.colRange(20, 40).setTo(1);
  DebugStyle style;
  style.wrap = false;
  const cv::Mat3b canvas = drawFrameDetails(details, style);
  ASSERT_EQ(canvas.size(), cv::Size(80, 40));
  EXPECT_EQ(canvas(20, 39), cv::Vec3b(255, 0, 255));
  EXPECT_EQ(canvas(20, 38), kGrey);
  EXPECT_EQ(canvas(20, 41), kGrey);
}

TEST(DebugImage, MatchedFeaturesStandOutFromTheOthers)
{
  FrameDetails details = greyFrame(200, 100);
  details.features.keypoints = { cv::KeyPoint(50.f, 50.f, 16.f), cv::KeyPoint(150.f, 50.f, 16.f) };
  details.match.matches = { { 1, 0, 5.f } };  // feature 1 matched
  const DebugStyle style;
  const cv::Mat3b canvas = drawFrameDetails(details, style);
  const auto like = [](const cv::Scalar& colour) {
    return [colour](const cv::Vec3b& c) {
      for (int k = 0; k < 3; ++k)
        if (std::abs(c[k] - colour[k]) > 40)
          return false;
      return true;
    };
  };
  EXPECT_GT(countAround(canvas, { 50, 50 }, 10, like(style.feature)), 0);
  EXPECT_EQ(countAround(canvas, { 50, 50 }, 10, like(style.inlier)), 0);
  EXPECT_GT(countAround(canvas, { 150, 50 }, 10, like(style.inlier)), 0);
  EXPECT_EQ(countAround(canvas, { 150, 50 }, 10, like(style.feature)), 0);
  EXPECT_EQ(canvas(50, 50), kGrey);  // a circle, not a disc
}

TEST(DebugImage, FeatureCoordinatesAreScaledToTheImage)
{
  FrameDetails details = greyFrame(200, 100);
  details.features.image_width = 100;  // features of a half-size copy: (30, 25) is (60, 50) here
  details.features.image_height = 50;
  details.features.keypoints = { cv::KeyPoint(30.f, 25.f, 8.f) };
  const cv::Mat3b canvas = drawFrameDetails(details);
  const auto drawn = [](const cv::Vec3b& c) { return c != kGrey; };
  EXPECT_GT(countAround(canvas, { 60, 50 }, 10, drawn), 0);
  EXPECT_EQ(countAround(canvas, { 30, 25 }, 10, drawn), 0);
}

TEST(DebugImage, ACircleCrossingTheSeamContinuesOnTheOtherSide)
{
  FrameDetails details = greyFrame(200, 100);
  details.features.keypoints = { cv::KeyPoint(3.f, 50.f, 20.f) };  // radius 10 reaches x = -7
  const auto drawn = [](const cv::Vec3b& c) { return c != kGrey; };
  const cv::Mat3b wrapped = drawFrameDetails(details);
  // The part left of x = 0 appears at the right edge, around x = 200 - 7.
  EXPECT_GT(countAround(wrapped, { 195, 50 }, 4, drawn), 0);
  EXPECT_EQ(countAround(wrapped, { 100, 50 }, 60, drawn), 0);  // nothing drawn across the image

  DebugStyle flat;
  flat.wrap = false;
  const cv::Mat3b cut = drawFrameDetails(details, flat);
  EXPECT_EQ(countAround(cut, { 195, 50 }, 4, drawn), 0);
  EXPECT_GT(countAround(cut, { 3, 50 }, 12, drawn), 0);
}

TEST(DebugImage, TheSeamWorksBothWays)
{
  cv::Mat3b canvas(40, 100, cv::Vec3b(0, 0, 0));
  drawWrappedCircle(canvas, { 97, 20 }, 8, cv::Scalar(255, 255, 255), 1, true);  // reaches x = 105
  const auto drawn = [](const cv::Vec3b& c) { return c != cv::Vec3b(0, 0, 0); };
  EXPECT_GT(countAround(canvas, { 2, 20 }, 4, drawn), 0);
  EXPECT_EQ(countAround(canvas, { 50, 20 }, 30, drawn), 0);
}
