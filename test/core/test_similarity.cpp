// C(i,j) = verified matches / min(NP_i, NP_j) on hand-made feature sets with known matches.
#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/core.hpp>

#include "omni_topo_slam/core/matching/descriptor_index.h"
#include "omni_topo_slam/core/matching/similarity.h"

using namespace omni_topo_slam;

namespace
{
constexpr int kWidth = 2048;
constexpr int kHeight = 618;

/// A random SIFT-like descriptor (values 0..100: two of them are ~460 apart, far above 250).
cv::Mat randomDescriptor(cv::RNG& rng)
{
  cv::Mat d(1, 128, CV_32F);
  for (int k = 0; k < 128; ++k)
    d.at<float>(k) = static_cast<float>(rng.uniform(0, 101));
  return d;
}

/// A copy of `d` with +-2 of noise per component (distance ~ 15: a certain match).
cv::Mat noisy(const cv::Mat& d, cv::RNG& rng)
{
  cv::Mat n = d.clone();
  for (int k = 0; k < 128; ++k)
    n.at<float>(k) += static_cast<float>(rng.uniform(-2, 3));
  return n;
}

void add(FeatureSet& set, cv::Point2f pt, const cv::Mat& descriptor, int region = 0)
{
  set.keypoints.emplace_back(pt, 10.f);
  set.descriptors.push_back(descriptor);
  set.regions.push_back(region);
}

FeatureSet emptySet()
{
  FeatureSet s;
  s.image_width = kWidth;
  s.image_height = kHeight;
  s.descriptors = cv::Mat(0, 128, CV_32F);
  return s;
}

/** @brief A base image of 40 features and a current image sharing 20 of them (moved rigidly)
 * plus 10 unrelated features and `swapped` features whose descriptors match the base but whose
 * positions are random (geometric outliers). */
struct Scene
{
  FeatureSet base = emptySet();
  FeatureSet current = emptySet();
  std::vector<int> shared_base;  ///< base rows shared with the current image
};

Scene makeScene(int swapped, unsigned seed)
{
  cv::RNG rng(seed);
  Scene s;
  std::vector<cv::Mat> descriptors;
  for (int i = 0; i < 40; ++i)
  {
    descriptors.push_back(randomDescriptor(rng));
    add(s.base, { static_cast<float>(rng.uniform(100, 1900)), static_cast<float>(rng.uniform(50, 560)) },
        descriptors.back());
  }
  // 20 shared features: the same points shifted by 30 px (a small robot motion).
  for (int i = 0; i < 20; ++i)
  {
    const cv::Point2f p = s.base.keypoints[static_cast<std::size_t>(i)].pt + cv::Point2f(30.f, 0.f);
    add(s.current, p, noisy(descriptors[static_cast<std::size_t>(i)], rng));
    s.shared_base.push_back(i);
  }
  for (int i = 0; i < 10; ++i)
    add(s.current, { static_cast<float>(rng.uniform(0, kWidth)), static_cast<float>(rng.uniform(0, kHeight)) },
        randomDescriptor(rng));
  // Geometric outliers: descriptors of base rows 20.. at random positions.
  for (int i = 0; i < swapped; ++i)
    add(s.current, { static_cast<float>(rng.uniform(0, kWidth)), static_cast<float>(rng.uniform(0, kHeight)) },
        noisy(descriptors[static_cast<std::size_t>(20 + i)], rng));
  return s;
}
}  // namespace

TEST(DescriptorIndex, ThresholdRatioAndOneToOne)
{
  cv::RNG rng(3);
  MatchParams params;
  const cv::Mat a = randomDescriptor(rng), b = randomDescriptor(rng);
  cv::Mat base;
  base.push_back(a);
  base.push_back(b);
  DescriptorIndex index(base, params);
  cv::Mat query;
  query.push_back(noisy(a, rng));          // matches row 0
  query.push_back(noisy(a, rng));          // also row 0: one-to-one keeps only the closer one
  query.push_back(randomDescriptor(rng));  // too far from both
  const auto matches = index.match(query);
  ASSERT_EQ(matches.size(), 1u);
  EXPECT_EQ(matches[0].train, 0);
  EXPECT_LT(matches[0].distance, 30.f);

  // Against two near-identical base rows a strict ratio test rejects the query.
  cv::Mat twins;
  twins.push_back(a);
  twins.push_back(noisy(a, rng));
  EXPECT_EQ(DescriptorIndex(twins, params).match(noisy(a, rng)).size(), 1u);
  params.ratio = 0.1;
  DescriptorIndex strict(twins, params);
  EXPECT_TRUE(strict.match(noisy(a, rng)).empty());
}

/// These tests are about matching and GTM: the panoramic verification has tests of its own.
static VerifyParams noVerification()
{
  VerifyParams v;
  v.enabled = false;
  return v;
}

TEST(Similarity, CountsMatchesOverSmallerImageWithoutGtm)
{
  Scene s = makeScene(0, 1);
  GtmParams gtm;
  gtm.enabled = false;
  SimilarityMeasure measure(MatchParams{}, gtm, noVerification(), true);
  const IndexedFeatures current(s.current, MatchParams{});
  const IndexedFeatures base(s.base, MatchParams{});
  const Similarity sim = measure.compare(current, base);
  // 20 true matches; NP = min(30, 40) = 30.
  EXPECT_EQ(sim.tentative, 20);
  EXPECT_EQ(sim.inliers, 20);
  EXPECT_DOUBLE_EQ(sim.value, 20.0 / 30.0);
  for (const auto& m : sim.matches)
    EXPECT_EQ(m.train, m.query);  // current row i was made from base row i
}

TEST(Similarity, GtmRemovesGeometricOutliers)
{
  int kept_inliers = 0, kept_outliers = 0;
  for (unsigned seed = 1; seed <= 5; ++seed)
  {
    Scene s = makeScene(6, seed);
    SimilarityMeasure measure(MatchParams{}, GtmParams{}, noVerification(), true);
    const Similarity sim =
        measure.compare(IndexedFeatures(s.current, MatchParams{}), IndexedFeatures(s.base, MatchParams{}));
    EXPECT_EQ(sim.tentative, 26);
    for (const auto& m : sim.matches)
      (m.query < 20 ? kept_inliers : kept_outliers)++;
    EXPECT_DOUBLE_EQ(sim.value, static_cast<double>(sim.inliers) / 36.0);
  }
  EXPECT_GE(kept_inliers, static_cast<int>(0.9 * 5 * 20));
  EXPECT_LE(kept_outliers, 2);
}

TEST(Similarity, GroupsByRegionOfCurrentImageOrAll)
{
  // The same scene with the current image split in two regions of 10 shared features each:
  // with gtm_min_matches = 12 both region groups are too small, so nothing survives; with 5 they
  // pass; one graph over all 20 matches passes 12.
  Scene s = makeScene(0, 2);
  for (std::size_t i = 0; i < s.current.size(); ++i)
    s.current.regions[i] = static_cast<int>(i % 2);
  const auto compare = [&s](GtmGrouping grouping, int min_matches) {
    GtmParams gtm;
    gtm.grouping = grouping;
    gtm.min_matches = min_matches;
    const SimilarityMeasure measure(MatchParams{}, gtm, noVerification(), true);
    return measure.compare(IndexedFeatures(s.current, MatchParams{}), IndexedFeatures(s.base, MatchParams{}));
  };
  const Similarity split = compare(GtmGrouping::Region, 12);
  EXPECT_EQ(split.tentative, 20);
  EXPECT_EQ(split.inliers, 0);
  EXPECT_GT(compare(GtmGrouping::Region, 5).inliers, 10);
  const Similarity all = compare(GtmGrouping::All, 12);
  EXPECT_EQ(all.tentative, 20);
  EXPECT_GT(all.inliers, 10);
}

TEST(Similarity, EmptyImagesHaveZeroSimilarity)
{
  Scene s = makeScene(0, 3);
  SimilarityMeasure measure(MatchParams{}, GtmParams{}, noVerification(), true);
  EXPECT_DOUBLE_EQ(
      measure.compare(IndexedFeatures(emptySet(), MatchParams{}), IndexedFeatures(s.base, MatchParams{})).value, 0.0);
  EXPECT_DOUBLE_EQ(
      measure.compare(IndexedFeatures(s.current, MatchParams{}), IndexedFeatures(emptySet(), MatchParams{})).value,
      0.0);
}

TEST(Similarity, FeatureWithoutRegionIsRefusedUntilDropped)
{
  Scene s = makeScene(0, 4);
  s.current.regions[0] = kNoRegion;
  EXPECT_THROW(IndexedFeatures(s.current, MatchParams{}), std::invalid_argument);
  dropUnassigned(s.current);
  EXPECT_EQ(s.current.size(), 29u);
  EXPECT_NO_THROW(IndexedFeatures(s.current, MatchParams{}));
}

TEST(Similarity, MatchesConfinedToOnePartOfThePanoramaFailTheCoverage)
{
  // The current image has 8 features in each of the 12 azimuth sectors. Against base A it
  // shares all 8 of sectors 0-2 only (a look-alike facade: 24 matches, one shift); against base B
  // 2 per sector all around (a revisit: 24 matches as well). Both are the same count and C.
  cv::RNG rng(11);
  FeatureSet current = emptySet(), facade = emptySet(), revisit = emptySet();
  const float sector = kWidth / 12.0f;
  for (int s = 0; s < 12; ++s)
  {
    for (int i = 0; i < 8; ++i)
    {
      const cv::Point2f pt(s * sector + 10.0f + 20.0f * i, 100.0f + 40.0f * i);
      const cv::Mat d = randomDescriptor(rng);
      add(current, pt, d);
      // Unrelated base features keep both bases as large as the current image.
      add(facade, s < 3 ? pt : cv::Point2f(pt.x, pt.y + 5.0f), s < 3 ? noisy(d, rng) : randomDescriptor(rng));
      add(revisit, pt, i < 2 ? noisy(d, rng) : randomDescriptor(rng));
    }
  }
  GtmParams gtm;
  gtm.enabled = false;
  VerifyParams verify;
  const IndexedFeatures cur(current, MatchParams{});
  const IndexedFeatures a(facade, MatchParams{}), b(revisit, MatchParams{});
  const Similarity off_a = SimilarityMeasure(MatchParams{}, gtm, verify, true).compare(cur, a);
  const Similarity off_b = SimilarityMeasure(MatchParams{}, gtm, verify, true).compare(cur, b);
  EXPECT_EQ(off_a.inliers, 24);
  EXPECT_EQ(off_b.inliers, 24);
  EXPECT_DOUBLE_EQ(off_a.coverage, 3.0 / 12.0);
  EXPECT_DOUBLE_EQ(off_b.coverage, 1.0);

  verify.min_coverage = 0.5;
  const SimilarityMeasure gated(MatchParams{}, gtm, verify, true);
  const Similarity on_a = gated.compare(cur, a), on_b = gated.compare(cur, b);
  EXPECT_EQ(on_a.inliers, 0);
  EXPECT_DOUBLE_EQ(on_a.value, 0.0);
  EXPECT_TRUE(std::isnan(on_a.heading));
  EXPECT_EQ(on_b.inliers, 24);
  EXPECT_DOUBLE_EQ(on_b.value, 24.0 / 96.0);
  EXPECT_NEAR(on_b.heading, 0.0, 1e-6);
}
