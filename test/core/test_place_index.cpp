// The place index on random descriptors: which place and which of its views a query votes for,
// views that stop voting when a place drops them, a rebuild that ranks as the incremental
// index does, the order and normalisation of the ranking, and the fold of the recent views into
// a full build that drops the rows of views no longer listed; folds built aside that rank as one
// index and give the same rankings for the same updates, and trees built on two threads at once.
#include <gtest/gtest.h>

#include <map>
#include <memory>
#include <thread>
#include <tuple>
#include <vector>

#include <opencv2/core.hpp>

#include "omni_topo_slam/core/matching/place_index.h"

using namespace omni_topo_slam;

namespace
{
constexpr int kFeatures = 60;

/// n random SIFT-like descriptors (values 0..255 scaled to unit length * 512).
cv::Mat randomDescriptors(int n, cv::RNG& rng)
{
  cv::Mat d(n, 128, CV_32F);
  rng.fill(d, cv::RNG::UNIFORM, 0.0, 255.0);
  for (int i = 0; i < n; ++i)
    d.row(i) *= 512.0 / cv::norm(d.row(i));
  return d;
}

std::shared_ptr<const IndexedFeatures> features(const cv::Mat& descriptors)
{
  FeatureSet set;
  set.image_width = 1024;
  set.image_height = 309;
  set.descriptors = descriptors.clone();
  for (int i = 0; i < descriptors.rows; ++i)
  {
    set.keypoints.emplace_back(cv::Point2f(static_cast<float>(i * 10 % 1024), 100.f), 8.f);
    set.regions.push_back(0);
  }
  return std::make_shared<const IndexedFeatures>(std::move(set), MatchParams{});
}

/// A query that shares `shared` descriptors (slightly perturbed) with `of`, the rest new.
FeatureSet queryLike(const cv::Mat& of, int shared, cv::RNG& rng)
{
  cv::Mat d = randomDescriptors(kFeatures, rng);
  for (int i = 0; i < shared; ++i)
  {
    cv::Mat noise(1, 128, CV_32F);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 3.0);
    d.row(i) = of.row(i) + noise;
  }
  return features(d)->features();
}
}  // namespace

TEST(PlaceIndex, NamesThePlaceAndTheViewAQueryResembles)
{
  cv::RNG rng(1);
  const cv::Mat a = randomDescriptors(kFeatures, rng), b = randomDescriptors(kFeatures, rng),
                c = randomDescriptors(kFeatures, rng);
  PlaceIndex index(MatchParams{});
  index.setViews(0, { { 10, features(a) }, { 11, features(b) } });
  index.setViews(1, { { 20, features(c) } });
  EXPECT_EQ(index.numPlaces(), 2u);
  EXPECT_EQ(index.numDescriptors(), 3u * kFeatures);

  const auto ranked = index.rank(queryLike(b, 30, rng), 0);
  ASSERT_FALSE(ranked.empty());
  EXPECT_EQ(ranked.front().place, 0);
  EXPECT_EQ(ranked.front().view, 11);
  EXPECT_NEAR(ranked.front().score, 30.0 / kFeatures, 3.0 / kFeatures);  // about the shared share

  const auto towards_c = index.rank(queryLike(c, 20, rng), 1);
  ASSERT_EQ(towards_c.size(), 1u);
  EXPECT_EQ(towards_c.front().place, 1);
  EXPECT_EQ(towards_c.front().view, 20);
}

TEST(PlaceIndex, ADroppedViewStopsVotingAndANewOneVotesAtOnce)
{
  cv::RNG rng(2);
  const cv::Mat a = randomDescriptors(kFeatures, rng), b = randomDescriptors(kFeatures, rng),
                d = randomDescriptors(kFeatures, rng);
  PlaceIndex index(MatchParams{});
  index.setViews(0, { { 10, features(a) }, { 11, features(b) } });
  const FeatureSet like_b = queryLike(b, 30, rng);
  ASSERT_FALSE(index.rank(like_b, 0).empty());

  // Place 0 now shows only view 10 plus a new view 12: b's rows stay in the index but no longer
  // vote; the new view is found without any rebuild call.
  index.setViews(0, { { 10, features(a) }, { 12, features(d) } });
  for (const RankedView& r : index.rank(like_b, 0))
    EXPECT_NE(r.view, 11);
  const auto towards_d = index.rank(queryLike(d, 25, rng), 0);
  ASSERT_FALSE(towards_d.empty());
  EXPECT_EQ(towards_d.front().view, 12);
}

TEST(PlaceIndex, ARebuildRanksAsTheIncrementalIndex)
{
  cv::RNG rng(3);
  std::map<PlaceId, std::vector<PlaceIndex::View>> places;
  PlaceIndex incremental(MatchParams{});
  std::vector<cv::Mat> all;
  for (PlaceId p = 0; p < 40; ++p)
  {
    for (FrameIndex v = 0; v < 3; ++v)
    {
      all.push_back(randomDescriptors(kFeatures, rng));
      places[p].emplace_back(100 * p + v, features(all.back()));
    }
    incremental.setViews(p, places[p]);  // one place at a time, as a map grows
  }
  PlaceIndex rebuilt(MatchParams{});
  rebuilt.rebuild(places);
  for (int k = 0; k < 20; ++k)
  {
    const std::size_t which = static_cast<std::size_t>(rng.uniform(0, static_cast<int>(all.size())));
    const FeatureSet q = queryLike(all[which], 25, rng);
    const auto a = incremental.rank(q, 1), b = rebuilt.rank(q, 1);
    ASSERT_EQ(a.size(), 1u);
    ASSERT_EQ(b.size(), 1u);
    EXPECT_EQ(a.front().place, static_cast<PlaceId>(which / 3));
    EXPECT_EQ(a.front().view, 100 * static_cast<FrameIndex>(which / 3) + static_cast<FrameIndex>(which % 3));
    EXPECT_EQ(b.front().place, a.front().place);
    EXPECT_EQ(b.front().view, a.front().view);
  }
  rebuilt.clear();
  EXPECT_EQ(rebuilt.numPlaces(), 0u);
  EXPECT_TRUE(rebuilt.rank(queryLike(all[0], 25, rng), 0).empty());
}

namespace
{
/// A query of kFeatures descriptors: the first shares[0] copied (perturbed) from sources[0],
/// the next shares[1] from sources[1], and so on; the rest new.
FeatureSet queryMixing(const std::vector<cv::Mat>& sources, const std::vector<int>& shares, cv::RNG& rng)
{
  cv::Mat d = randomDescriptors(kFeatures, rng);
  int row = 0;
  for (std::size_t s = 0; s < sources.size(); ++s)
    for (int i = 0; i < shares[s]; ++i, ++row)
    {
      cv::Mat noise(1, 128, CV_32F);
      rng.fill(noise, cv::RNG::NORMAL, 0.0, 3.0);
      d.row(row) = sources[s].row(i) + noise;
    }
  return features(d)->features();
}
}  // namespace

TEST(PlaceIndex, RanksByDecreasingScoreAndKeepsAtMostTheNumberAsked)
{
  cv::RNG rng(4);
  std::vector<cv::Mat> views;
  PlaceIndex index(MatchParams{});
  for (PlaceId p = 0; p < 5; ++p)
  {
    views.push_back(randomDescriptors(kFeatures, rng));
    index.setViews(p, { { 10 * p, features(views.back()) } });
  }
  // Places 3, 1, 0, 4 in that order of shared descriptors; place 2 shares none.
  const FeatureSet q = queryMixing({ views[3], views[1], views[0], views[4] }, { 25, 15, 10, 5 }, rng);
  const auto all = index.rank(q, 0);
  ASSERT_EQ(all.size(), 4u);  // place 2 got no vote
  const PlaceId expected[] = { 3, 1, 0, 4 };
  for (std::size_t k = 0; k < all.size(); ++k)
  {
    EXPECT_EQ(all[k].place, expected[k]) << "rank " << k;
    EXPECT_EQ(all[k].view, 10 * expected[k]);
    if (k > 0)
    {
      EXPECT_GT(all[k - 1].score, all[k].score);
    }
  }
  const auto two = index.rank(q, 2);
  ASSERT_EQ(two.size(), 2u);
  EXPECT_EQ(two[0].place, 3);
  EXPECT_EQ(two[1].place, 1);
}

TEST(PlaceIndex, AViewScoresItsVotesOverTheSmallerFeatureCount)
{
  cv::RNG rng(5);
  const cv::Mat small = randomDescriptors(20, rng);
  const cv::Mat large = randomDescriptors(kFeatures, rng);
  PlaceIndex index(MatchParams{});
  index.setViews(0, { { 1, features(small) } });
  index.setViews(1, { { 2, features(large) } });
  // Every descriptor of the small view is in the query: 20 votes / min(60, 20) = 1.
  const auto towards_small = index.rank(queryMixing({ small }, { 20 }, rng), 1);
  ASSERT_EQ(towards_small.size(), 1u);
  EXPECT_EQ(towards_small.front().place, 0);
  EXPECT_NEAR(towards_small.front().score, 1.0, 0.1);
  // 20 of the large view's 60: 20 / min(60, 60) = 1/3.
  const auto towards_large = index.rank(queryMixing({ large }, { 20 }, rng), 1);
  ASSERT_EQ(towards_large.size(), 1u);
  EXPECT_EQ(towards_large.front().place, 1);
  EXPECT_NEAR(towards_large.front().score, 20.0 / kFeatures, 0.1);
}

TEST(PlaceIndex, NothingToRankGivesNoPlace)
{
  cv::RNG rng(6);
  const cv::Mat a = randomDescriptors(kFeatures, rng);
  PlaceIndex index(MatchParams{});
  EXPECT_TRUE(index.rank(queryLike(a, 30, rng), 0).empty());  // an empty index
  index.setViews(0, { { 1, features(a) } });
  EXPECT_TRUE(index.rank(FeatureSet{}, 0).empty());  // an empty query
  EXPECT_FALSE(index.rank(queryLike(a, 30, rng), 0).empty());
}

TEST(PlaceIndex, ListingTheSameViewsAgainIndexesNothingNew)
{
  cv::RNG rng(7);
  const cv::Mat a = randomDescriptors(kFeatures, rng), b = randomDescriptors(kFeatures, rng);
  PlaceIndex index(MatchParams{});
  index.setViews(0, { { 10, features(a) }, { 11, features(b) } });
  ASSERT_EQ(index.numDescriptors(), 2u * kFeatures);
  index.setViews(0, { { 10, features(a) }, { 11, features(b) } });
  EXPECT_EQ(index.numDescriptors(), 2u * kFeatures);
  EXPECT_EQ(index.numPlaces(), 1u);
}

TEST(PlaceIndex, AGonePlaceStopsVotingAndItsRowsGoAtTheNextFullBuild)
{
  cv::RNG rng(8);
  const cv::Mat a = randomDescriptors(kFeatures, rng), b = randomDescriptors(kFeatures, rng);
  PlaceIndex index(MatchParams{});
  index.rebuild({ { 0, { { 1, features(a) } } }, { 1, { { 2, features(b) } } } });
  ASSERT_EQ(index.numDescriptors(), 2u * kFeatures);

  index.setViews(0, {});  // place 0 absorbed into another: gone
  EXPECT_EQ(index.numPlaces(), 1u);
  EXPECT_EQ(index.numDescriptors(), 2u * kFeatures);  // its rows are still there...
  for (const RankedView& r : index.rank(queryLike(a, 40, rng), 0))
    EXPECT_NE(r.place, 0);  // ...but do not vote

  // New places, until the recent views are folded into one full build over the live views:
  // then the index holds exactly the live descriptors.
  std::size_t live = kFeatures;  // place 1
  bool folded = false;
  std::vector<cv::Mat> added;
  for (PlaceId p = 2; p < 400 && !folded; ++p)
  {
    added.push_back(randomDescriptors(kFeatures, rng));
    index.setViews(p, { { 10 * p, features(added.back()) } });
    live += kFeatures;
    EXPECT_GE(index.numDescriptors(), live);
    folded = index.numDescriptors() == live;
  }
  ASSERT_TRUE(folded) << "400 places of " << kFeatures << " descriptors and still no full build";
  // The fold keeps every live view: the first, the last added and place 1 are found.
  const auto top = [&index](const FeatureSet& q) {
    const auto ranked = index.rank(q, 1);
    return ranked.empty() ? kNoPlace : ranked.front().place;
  };
  const PlaceId last = static_cast<PlaceId>(added.size()) + 1;
  EXPECT_EQ(top(queryLike(b, 30, rng)), 1);
  EXPECT_EQ(top(queryLike(added.front(), 30, rng)), 2);
  EXPECT_EQ(top(queryLike(added.back(), 30, rng)), last);
}

namespace
{
/// The full ranking of `q` (every place with a vote), for comparing two indices exactly.
std::vector<std::tuple<PlaceId, FrameIndex, double>> fullRanking(const PlaceIndex& index, const FeatureSet& q)
{
  std::vector<std::tuple<PlaceId, FrameIndex, double>> out;
  for (const RankedView& r : index.rank(q, 0))
    out.emplace_back(r.place, r.view, r.score);
  return out;
}
}  // namespace

// Many places, so that several folds are built aside and swapped in while views keep coming
// and going: at every step the index ranks as one index over the live views would (the top place
// and view), and the same updates fed to a second index give exactly the same rankings.
TEST(PlaceIndex, FoldsBuiltAsideRankAsOneIndexAndTheSameUpdatesGiveTheSameRankings)
{
  cv::RNG rng(9);
  MatchParams params;
  PlaceIndex a(params), b(params);
  std::map<PlaceId, std::vector<PlaceIndex::View>> places;
  std::map<PlaceId, std::vector<cv::Mat>> descriptors;
  std::size_t last_rows = 0;
  int shrinks = 0;  // updates after which the index held fewer rows: a fold swapped in
  for (PlaceId p = 0; p < 150; ++p)
  {
    descriptors[p] = { randomDescriptors(kFeatures, rng), randomDescriptors(kFeatures, rng) };
    places[p] = { { 10 * p, features(descriptors[p][0]) }, { 10 * p + 1, features(descriptors[p][1]) } };
    a.setViews(p, places[p]);
    b.setViews(p, places[p]);
    // Every third place an older place swaps its second view for a new one (its old rows stop
    // voting, and go at the next fold).
    if (p % 3 == 2)
    {
      const PlaceId old = static_cast<PlaceId>(rng.uniform(0, static_cast<int>(p)));
      descriptors[old][1] = randomDescriptors(kFeatures, rng);
      places[old][1] = { places[old][1].first + 2, features(descriptors[old][1]) };
      a.setViews(old, places[old]);
      b.setViews(old, places[old]);
    }
    shrinks += a.numDescriptors() < last_rows ? 1 : 0;
    last_rows = a.numDescriptors();
    if (p % 30 != 29)
      continue;
    PlaceIndex one(params);
    one.rebuild(places);
    for (int k = 0; k < 4; ++k)
    {
      const PlaceId which = static_cast<PlaceId>(rng.uniform(0, static_cast<int>(p) + 1));
      const std::size_t view = static_cast<std::size_t>(rng.uniform(0, 2));
      const FeatureSet q = queryLike(descriptors[which][view], 25, rng);
      const auto ra = a.rank(q, 1), ro = one.rank(q, 1);
      ASSERT_EQ(ra.size(), 1u);
      ASSERT_EQ(ro.size(), 1u);
      EXPECT_EQ(ra.front().place, which) << "after place " << p;
      EXPECT_EQ(ra.front().view, places[which][view].first) << "after place " << p;
      EXPECT_EQ(ro.front().place, ra.front().place);
      EXPECT_EQ(ro.front().view, ra.front().view);
      EXPECT_EQ(fullRanking(a, q), fullRanking(b, q)) << "after place " << p;
    }
  }
  EXPECT_GE(shrinks, 2) << "too few folds swapped in to test them";  // 3 when written
}

// Trees built on two threads at once are the trees built alone: the builds seed a generator of
// their own thread (what lets the place index build its folds aside and stay reproducible).
TEST(PlaceIndex, DescriptorIndicesBuiltOnTwoThreadsAtOnceAreTheSame)
{
  cv::RNG rng(10);
  const cv::Mat data = randomDescriptors(20000, rng), queries = randomDescriptors(500, rng);
  MatchParams params;
  params.kdtree_checks = 16;  // few checks: answers that depend on the trees
  const auto answers = [&] {
    std::vector<int> idx;
    std::vector<float> dist;
    DescriptorIndex(data, params).nearest(queries, idx, dist);
    return idx;
  };
  const std::vector<int> alone = answers();
  std::vector<int> first, second;
  std::thread t1([&] { first = answers(); });
  std::thread t2([&] { second = answers(); });
  t1.join();
  t2.join();
  EXPECT_EQ(first, alone);
  EXPECT_EQ(second, alone);
}
