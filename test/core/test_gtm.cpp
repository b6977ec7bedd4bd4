/**
 * @file test_gtm.cpp
 * @brief Tests of Graph Transformation Matching: a worked example, agreement with a naive
 * rebuild-everything reference, inlier/outlier rates on synthetic scenes, invariance to circular
 * shifts across the panorama seam, and degenerate inputs.
 *
 * Coordinates are quantised to 1/64 px so that circular shifts by whole pixels are exact in float:
 * shifted and unshifted sets then have bit-identical distances and must give identical results.
 */
#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "omni_topo_slam/core/matching/gtm.h"

namespace omni_topo_slam
{
namespace
{
constexpr float kWidth = 2048.f;  ///< panorama width (px), the x period
constexpr float kHeight = 618.f;  ///< panorama height (px)
constexpr float kQuantum = 1.f / 64.f;
constexpr double kPi = 3.14159265358979323846;

using Points = std::vector<cv::Point2f>;

float quantise(float v)
{
  return std::round(v / kQuantum) * kQuantum;
}

float wrapX(float x, float width)
{
  x = std::fmod(x, width);
  return x < 0.f ? x + width : x;
}

Points shifted(const Points& points, float shift, float width)
{
  Points out = points;
  for (auto& pt : out)
    pt.x = wrapX(pt.x + shift, width);
  return out;
}

/** @brief Correspondences with ground truth: inlier[i] tells whether p[i] <-> q[i] is correct. */
struct Scene
{
  Points p;
  Points q;
  std::vector<bool> inlier;
  int num_inliers = 0;
  int num_outliers = 0;
};

int outlierCount(int num_inliers, double outlier_ratio)
{
  return static_cast<int>(std::lround(num_inliers * outlier_ratio / (1.0 - outlier_ratio)));
}

/// Appends random correspondences over the panorama area and shuffles the scene.
void addOutliersAndShuffle(Scene& scene, int num_outliers, std::mt19937& rng, bool wrap_q)
{
  std::uniform_real_distribution<float> ux(0.f, kWidth);
  std::uniform_real_distribution<float> uy(0.f, kHeight);
  for (int i = 0; i < num_outliers; ++i)
  {
    scene.p.emplace_back(wrapX(quantise(ux(rng)), kWidth), quantise(uy(rng)));
    const float qx = quantise(ux(rng));
    scene.q.emplace_back(wrap_q ? wrapX(qx, kWidth) : qx, quantise(uy(rng)));
    scene.inlier.push_back(false);
  }
  scene.num_outliers = num_outliers;
  // Interleave inliers and outliers so that the lowest-index tie-break favours neither.
  std::vector<int> order(scene.p.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  Scene out;
  for (int i : order)
  {
    out.p.push_back(scene.p[static_cast<std::size_t>(i)]);
    out.q.push_back(scene.q[static_cast<std::size_t>(i)]);
    out.inlier.push_back(scene.inlier[static_cast<std::size_t>(i)]);
  }
  out.num_inliers = scene.num_inliers;
  out.num_outliers = scene.num_outliers;
  scene = std::move(out);
}

/**
 * Planar scene: inliers q = c + s R (p - c) + t + noise (a similarity about the image centre c),
 * outliers uniform; no wrap-around.
 */
Scene similarityScene(int num_inliers, double outlier_ratio, unsigned seed, double noise_px)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> ux(0.f, kWidth);
  std::uniform_real_distribution<float> uy(0.f, kHeight);
  std::uniform_real_distribution<double> scale_dist(0.85, 1.15);
  std::uniform_real_distribution<double> angle_dist(-10.0 * kPi / 180.0, 10.0 * kPi / 180.0);
  std::uniform_real_distribution<double> shift_dist(-50.0, 50.0);
  std::normal_distribution<double> unit_noise(0.0, 1.0);
  const auto noise = [&](std::mt19937& r) { return noise_px * unit_noise(r); };
  const double s = scale_dist(rng);
  const double a = angle_dist(rng);
  const double tx = shift_dist(rng);
  const double ty = shift_dist(rng);
  const double cx = kWidth / 2.0;
  const double cy = kHeight / 2.0;
  Scene scene;
  for (int i = 0; i < num_inliers; ++i)
  {
    const double x = quantise(ux(rng));
    const double y = quantise(uy(rng));
    const double qx = cx + s * (std::cos(a) * (x - cx) - std::sin(a) * (y - cy)) + tx + noise(rng);
    const double qy = cy + s * (std::sin(a) * (x - cx) + std::cos(a) * (y - cy)) + ty + noise(rng);
    scene.p.emplace_back(static_cast<float>(x), static_cast<float>(y));
    scene.q.emplace_back(quantise(static_cast<float>(qx)), quantise(static_cast<float>(qy)));
    scene.inlier.push_back(true);
  }
  scene.num_inliers = num_inliers;
  addOutliersAndShuffle(scene, outlierCount(num_inliers, outlier_ratio), rng, false);
  return scene;
}

/**
 * Panorama scene: the second image is the first rotated in yaw (a circular x shift) and moved
 * slightly in y, plus noise; outliers uniform. Both images wrap at kWidth.
 */
Scene panoramaScene(int num_inliers, double outlier_ratio, unsigned seed, double noise_px)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> ux(0.f, kWidth);
  std::uniform_real_distribution<float> uy(0.f, kHeight);
  std::uniform_int_distribution<int> yaw_shift(0, static_cast<int>(kWidth) - 1);
  std::uniform_int_distribution<int> y_shift(-20, 20);
  std::normal_distribution<double> unit_noise(0.0, 1.0);
  const auto noise = [&](std::mt19937& r) { return noise_px * unit_noise(r); };
  const auto shift = static_cast<float>(yaw_shift(rng));
  const auto dy = static_cast<float>(y_shift(rng));
  Scene scene;
  for (int i = 0; i < num_inliers; ++i)
  {
    const float x = wrapX(quantise(ux(rng)), kWidth);
    const float y = quantise(uy(rng));
    const float qx = wrapX(quantise(x + shift + static_cast<float>(noise(rng))), kWidth);
    const float qy = quantise(y + dy + static_cast<float>(noise(rng)));
    scene.p.emplace_back(x, y);
    scene.q.emplace_back(qx, qy);
    scene.inlier.push_back(true);
  }
  scene.num_inliers = num_inliers;
  addOutliersAndShuffle(scene, outlierCount(num_inliers, outlier_ratio), rng, true);
  return scene;
}

struct Rates
{
  double inliers_kept = 0.0;      ///< fraction of the inliers that survive
  double outliers_removed = 1.0;  ///< fraction of the outliers that do not
};

Rates rates(const Scene& scene, const std::vector<int>& survivors)
{
  int kept_in = 0;
  int kept_out = 0;
  for (int i : survivors)
    (scene.inlier[static_cast<std::size_t>(i)] ? kept_in : kept_out)++;
  Rates r;
  r.inliers_kept = scene.num_inliers > 0 ? static_cast<double>(kept_in) / scene.num_inliers : 1.0;
  r.outliers_removed = scene.num_outliers > 0 ? 1.0 - static_cast<double>(kept_out) / scene.num_outliers : 1.0;
  return r;
}

GtmParams paramsWithK(int k)
{
  GtmParams params;
  params.k = k;
  params.min_matches = 0;
  params.adjacency = GtmAdjacency::Directed;  // the hand-worked examples use the GTM paper's graphs
  return params;
}

// -----------------------------------------------------------------------------------------------
// Naive reference: the algorithm of gtm.h's file comment, rebuilding both graphs from scratch in
// every iteration from full distance matrices. Distances use the signed circular difference
// dx_c = ((a - b + W/2) mod W) - W/2 of a panorama whose x wraps at its width W.
// -----------------------------------------------------------------------------------------------
struct ReferenceResult
{
  std::vector<int> survivors;
  std::vector<int> removal_order;
};

std::vector<std::vector<float>> referenceDistances(const Points& pts, float width)
{
  const std::size_t n = pts.size();
  std::vector<std::vector<float>> d(n, std::vector<float>(n, 0.f));
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j)
    {
      float dx = pts[i].x - pts[j].x;
      if (width > 0.f)
      {
        const float half = width / 2.f;
        dx = dx + half;
        dx = dx - width * std::floor(dx / width) - half;
      }
      const float dy = pts[i].y - pts[j].y;
      d[i][j] = dx * dx + dy * dy;
    }
  return d;
}

float referenceThreshold(const std::vector<std::vector<float>>& d, GtmThreshold mode)
{
  std::vector<float> pairs;
  double sum = 0.0;
  for (std::size_t i = 0; i < d.size(); ++i)
    for (std::size_t j = i + 1; j < d.size(); ++j)
    {
      pairs.push_back(d[i][j]);
      sum += std::sqrt(static_cast<double>(d[i][j]));
    }
  if (mode == GtmThreshold::Mean)
  {
    const double mean = sum / static_cast<double>(pairs.size());
    return static_cast<float>(mean * mean);
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs[pairs.size() / 2];
}

using Matrix = std::vector<std::vector<char>>;

Matrix referenceGraph(const std::vector<std::vector<float>>& d, float eta2, int k, const std::vector<char>& alive,
                      bool undirected)
{
  const std::size_t n = d.size();
  Matrix a(n, std::vector<char>(n, 0));
  for (std::size_t i = 0; i < n; ++i)
  {
    if (!alive[i])
      continue;
    std::vector<std::pair<float, std::size_t>> near;
    for (std::size_t j = 0; j < n; ++j)
      if (j != i && alive[j] && d[i][j] <= eta2)
        near.emplace_back(d[i][j], j);
    if (near.size() < static_cast<std::size_t>(k))
      continue;
    std::sort(near.begin(), near.end());
    for (int s = 0; s < k; ++s)
      a[i][near[static_cast<std::size_t>(s)].second] = 1;
  }
  if (undirected)
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j)
        if (a[i][j])
          a[j][i] = 1;
  return a;
}

ReferenceResult referenceGtm(const Points& p, const Points& q, const GtmParams& params, float wrap_p, float wrap_q)
{
  const auto dp = referenceDistances(p, wrap_p);
  const auto dq = referenceDistances(q, wrap_q);
  const float eta_p = referenceThreshold(dp, params.threshold);
  const float eta_q = referenceThreshold(dq, params.threshold);
  const bool undirected = params.adjacency == GtmAdjacency::Undirected;
  const std::size_t n = p.size();
  std::vector<char> alive(n, 1);
  ReferenceResult result;
  Matrix ap;
  for (;;)
  {
    ap = referenceGraph(dp, eta_p, params.k, alive, undirected);
    const Matrix aq = referenceGraph(dq, eta_q, params.k, alive, undirected);
    int worst = -1;
    int worst_sum = 0;
    for (std::size_t j = 0; j < n; ++j)
    {
      int sum = 0;
      for (std::size_t i = 0; i < n; ++i)
        sum += ap[i][j] != aq[i][j] ? 1 : 0;
      if (alive[j] && sum > worst_sum)
      {
        worst = static_cast<int>(j);
        worst_sum = sum;
      }
    }
    if (worst < 0)
      break;
    alive[static_cast<std::size_t>(worst)] = 0;
    result.removal_order.push_back(worst);
  }
  for (std::size_t i = 0; i < n; ++i)
  {
    bool has_edge = false;
    for (std::size_t j = 0; j < n; ++j)
      has_edge = has_edge || ap[i][j] || ap[j][i];
    if (alive[i] && has_edge)
      result.survivors.push_back(static_cast<int>(i));
  }
  return result;
}

// -----------------------------------------------------------------------------------------------
// Worked example, K = 2, planar. Correspondence 3 is the outlier: p3 = (8,9) but q3 = (5,3).
//
//   i     0      1      2      3      4      5
//   p   (8,3)  (7,1)  (0,0)  (8,9)  (3,3)  (0,9)
//   q   (8,3)  (7,1)  (0,0)  (5,3)  (3,3)  (0,9)
//
// Squared distances in p, sorted (15 pairs):
//   0-1:5 2-4:18 1-4:20 0-4:25 0-3:36 4-5:45 1-2:50 [3-4:61] 3-5:64 1-3:65 0-2:73 2-5:81 0-5:100
//   1-5:113 2-3:145                     -> median (rank 7) eta_p^2 = 61
// in q:
//   3-4:4 0-1:5 1-3:8 0-3:9 2-4:18 1-4:20 0-4:25 [2-3:34] 4-5:45 1-2:50 3-5:61 0-2:73 2-5:81
//   0-5:100 1-5:113                     -> eta_q^2 = 34
//
// Initial 2-NN within eta (row i: its two nearest, both must be within eta):
//   p: 0->{1,4} 1->{0,4} 2->{4,1} 3->{0,4} 4->{2,1} 5->{} (4 at 45, then 3 at 64 > 61)
//   q: 0->{1,3} 1->{0,3} 2->{4,3} 3->{4,1} 4->{3,2} 5->{} (4 at 45 > 34)
// |A_p - A_q| entries: (0,4)(0,3) (1,4)(1,3) (2,1)(2,3) (3,0)(3,1) (4,1)(4,3)
// Column sums: col0 = 1, col1 = 3, col2 = 0, col3 = 4, col4 = 2, col5 = 0  -> remove 3 (4).
//
// Iteration 2 (3 gone): p: every list that held 3 is unchanged (3 was in no p list), 3's own
// edges vanish: 0->{1,4} 1->{0,4} 2->{4,1} 4->{2,1}.
//   q: 0 replaces 3 by 4 (25 <= 34) -> {1,4}; 1 replaces 3 by 4 (20) -> {0,4};
//      2 had {4,3}: next is 1 at 50 > 34 -> 2 is disconnected; 4 replaces 3 by 1 (20) -> {2,1}.
// |A_p - A_q|: (2,4)(2,1) -> col1 = 1, col4 = 1: a tie, the lowest index goes -> remove 1 (1).
//
// Iteration 3 (1, 3 gone): p: 0 -> 4 (25), next 2 at 73 > 61: disconnected; 2 -> 4 (18), next
//   0 at 73: disconnected; 4 -> {2,0} (18, 25); 5 -> {}.  q: 0 -> 4 (25), next 2 at 73 > 34:
//   disconnected; 2 disconnected; 4 -> {2,0}; 5 -> {}.  Identical: the residual is zero.
// Consensus: 4 -> {2, 0}; 0 and 2 keep in-edges; 5 has no edge -> isolated.
// Result {0, 2, 4}, removal order [3, 1] with residuals [4, 1], isolated [5].
// -----------------------------------------------------------------------------------------------
const Points kHandP = { { 8, 3 }, { 7, 1 }, { 0, 0 }, { 8, 9 }, { 3, 3 }, { 0, 9 } };
const Points kHandQ = { { 8, 3 }, { 7, 1 }, { 0, 0 }, { 5, 3 }, { 3, 3 }, { 0, 9 } };

TEST(GtmHandExample, ExactGraphsResidualsAndRemovalOrder)
{
  GraphTransformationMatcher matcher(paramsWithK(2));
  const std::vector<int> survivors = matcher.filter(kHandP, kHandQ, 0.0, 0.0);
  const GtmTrace& trace = matcher.trace();

  EXPECT_DOUBLE_EQ(trace.eta_p, std::sqrt(61.0));
  EXPECT_DOUBLE_EQ(trace.eta_q, std::sqrt(34.0));
  const int x = kGtmNoNeighbour;
  EXPECT_EQ(trace.initial_neighbours_p, (std::vector<int>{ 1, 4, 0, 4, 4, 1, 0, 4, 2, 1, x, x }));
  EXPECT_EQ(trace.initial_neighbours_q, (std::vector<int>{ 1, 3, 0, 3, 4, 3, 4, 1, 3, 2, x, x }));
  EXPECT_EQ(trace.initial_residuals, (std::vector<int>{ 1, 3, 0, 4, 2, 0 }));
  EXPECT_EQ(trace.removal_order, (std::vector<int>{ 3, 1 }));
  EXPECT_EQ(matcher.removalOrder(), trace.removal_order);
  EXPECT_EQ(trace.removal_residuals, (std::vector<int>{ 4, 1 }));
  EXPECT_EQ(trace.isolated, (std::vector<int>{ 5 }));
  EXPECT_TRUE(trace.invalid.empty());
  EXPECT_EQ(survivors, (std::vector<int>{ 0, 2, 4 }));
  EXPECT_EQ(gtmFilter(kHandP, kHandQ, paramsWithK(2), 0.0, 0.0), survivors);
}

TEST(GtmHandExample, SameResultAcrossTheSeam)
{
  // With a 100 px period every |dx| <= 8 stays below W/2, so circular distances equal the planar
  // ones; shifting by 95 px puts x = 5..8 past the seam (x -> 0..3), which a planar distance
  // would see as ~95 px apart.
  constexpr float kPeriod = 100.f;
  const Points p = shifted(kHandP, 95.f, kPeriod);
  const Points q = shifted(kHandQ, 97.f, kPeriod);
  GraphTransformationMatcher matcher(paramsWithK(2));
  EXPECT_EQ(matcher.filter(p, q, kPeriod, kPeriod), (std::vector<int>{ 0, 2, 4 }));
  EXPECT_EQ(matcher.removalOrder(), (std::vector<int>{ 3, 1 }));
  EXPECT_NE(matcher.filter(p, q, 0.0, 0.0), (std::vector<int>{ 0, 2, 4 }));
}

TEST(GtmHandExample, CoordinatesBeyondThePeriodAreReduced)
{
  // x + 2W and x - W describe the same panorama column as x.
  constexpr float kPeriod = 100.f;
  Points p = kHandP;
  Points q = kHandQ;
  for (auto& pt : p)
    pt.x += 2.f * kPeriod;
  for (auto& pt : q)
    pt.x -= kPeriod;
  EXPECT_EQ(gtmFilter(p, q, paramsWithK(2), kPeriod, kPeriod), (std::vector<int>{ 0, 2, 4 }));
}

// -----------------------------------------------------------------------------------------------
// The incremental implementation against the naive reference.
// -----------------------------------------------------------------------------------------------
TEST(GtmReference, IncrementalUpdatesEqualFullRebuilds)
{
  struct Case
  {
    int inliers;
    double outlier_ratio;
    int k;
    GtmThreshold threshold;
    GtmAdjacency adjacency;
    bool panorama;
  };
  const std::vector<Case> cases = {
    { 40, 0.3, 5, GtmThreshold::Median, GtmAdjacency::Directed, false },
    { 40, 0.6, 2, GtmThreshold::Median, GtmAdjacency::Directed, true },
    { 60, 0.5, 1, GtmThreshold::Median, GtmAdjacency::Directed, false },
    { 60, 0.45, 3, GtmThreshold::Mean, GtmAdjacency::Directed, true },
    { 50, 0.3, 4, GtmThreshold::Median, GtmAdjacency::Undirected, true },
    { 50, 0.6, 2, GtmThreshold::Mean, GtmAdjacency::Undirected, false },
    { 80, 0.2, 6, GtmThreshold::Median, GtmAdjacency::Directed, true },
    { 30, 0.7, 3, GtmThreshold::Median, GtmAdjacency::Undirected, true },
  };
  GraphTransformationMatcher reused(paramsWithK(1));  // buffers reused across sizes
  int total_removals = 0;
  for (std::size_t c = 0; c < cases.size(); ++c)
    for (unsigned seed = 1; seed <= 3; ++seed)
    {
      const Case& tc = cases[c];
      const Scene scene = tc.panorama ? panoramaScene(tc.inliers, tc.outlier_ratio, seed, 1.0)
                                      : similarityScene(tc.inliers, tc.outlier_ratio, seed, 1.0);
      GtmParams params = paramsWithK(tc.k);
      params.threshold = tc.threshold;
      params.adjacency = tc.adjacency;
      const float wrap = tc.panorama ? kWidth : 0.f;
      const ReferenceResult expected = referenceGtm(scene.p, scene.q, params, wrap, wrap);

      GraphTransformationMatcher matcher(params);
      const std::vector<int> survivors = matcher.filter(scene.p, scene.q, wrap, wrap);
      EXPECT_EQ(survivors, expected.survivors) << "case " << c << " seed " << seed;
      EXPECT_EQ(matcher.removalOrder(), expected.removal_order) << "case " << c << " seed " << seed;

      reused = GraphTransformationMatcher(params);
      EXPECT_EQ(reused.filter(scene.p, scene.q, wrap, wrap), expected.survivors);
      total_removals += static_cast<int>(expected.removal_order.size());
    }
  EXPECT_GT(total_removals, 100);  // the comparison exercised many incremental updates
}

/// Correspondences whose points come from `draw` (one call per point), 40 % with unrelated q.
template <class Draw>
Scene layoutScene(int n, unsigned seed, Draw draw)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> coin(0.f, 1.f);
  std::uniform_int_distribution<int> shift(0, static_cast<int>(kWidth) - 1);
  const auto s = static_cast<float>(shift(rng));
  Scene scene;
  for (int i = 0; i < n; ++i)
  {
    const cv::Point2f a = draw(rng);
    const bool inlier = coin(rng) >= 0.4f;
    scene.p.push_back(a);
    scene.q.push_back(inlier ? cv::Point2f(wrapX(a.x + s, kWidth), a.y) : draw(rng));
    scene.inlier.push_back(inlier);
  }
  return scene;
}

TEST(GtmReference, UnevenLayoutsEqualFullRebuilds)
{
  // Clusters, a single line (a degenerate grid) and a coarse lattice full of duplicate points
  // and equal distances (every tie must go to the lower index, as in the reference).
  const auto clusters = [](std::mt19937& rng) {
    std::uniform_int_distribution<int> which(0, 3);
    std::normal_distribution<float> spread(0.f, 25.f);
    const float cx[] = { 100.f, 700.f, 1500.f, 2000.f };
    const float cy[] = { 100.f, 500.f, 300.f, 50.f };
    const int c = which(rng);
    return cv::Point2f(wrapX(quantise(cx[c] + spread(rng)), kWidth), quantise(cy[c] + spread(rng)));
  };
  const auto line = [](std::mt19937& rng) {
    std::uniform_real_distribution<float> ux(0.f, kWidth);
    return cv::Point2f(wrapX(quantise(ux(rng)), kWidth), 300.f);
  };
  const auto lattice = [](std::mt19937& rng) {
    std::uniform_int_distribution<int> cell(0, 7);
    return cv::Point2f(256.f * static_cast<float>(cell(rng)), 80.f * static_cast<float>(cell(rng)));
  };
  for (unsigned seed = 1; seed <= 3; ++seed)
    for (GtmAdjacency adjacency : { GtmAdjacency::Directed, GtmAdjacency::Undirected })
    {
      GtmParams params = paramsWithK(4);
      params.adjacency = adjacency;
      const std::vector<Scene> scenes = { layoutScene(90, seed, clusters), layoutScene(70, seed, line),
                                          layoutScene(80, seed, lattice) };
      for (std::size_t s = 0; s < scenes.size(); ++s)
        for (float wrap : { 0.f, kWidth })
        {
          const ReferenceResult expected = referenceGtm(scenes[s].p, scenes[s].q, params, wrap, wrap);
          GraphTransformationMatcher matcher(params);
          EXPECT_EQ(matcher.filter(scenes[s].p, scenes[s].q, wrap, wrap), expected.survivors)
              << "layout " << s << " seed " << seed << " wrap " << wrap;
          EXPECT_EQ(matcher.removalOrder(), expected.removal_order);
        }
    }
}

TEST(GtmReference, MatcherReuseGivesFreshResults)
{
  GraphTransformationMatcher matcher(paramsWithK(4));
  const Scene big = panoramaScene(120, 0.4, 11, 1.0);
  const Scene small = panoramaScene(25, 0.3, 12, 1.0);
  const std::vector<int> big_first = matcher.filter(big.p, big.q, kWidth, kWidth);
  const std::vector<int> small_after_big = matcher.filter(small.p, small.q, kWidth, kWidth);
  EXPECT_EQ(small_after_big, gtmFilter(small.p, small.q, paramsWithK(4), kWidth, kWidth));
  EXPECT_EQ(matcher.filter(big.p, big.q, kWidth, kWidth), big_first);
}

// -----------------------------------------------------------------------------------------------
// Inlier / outlier rates on synthetic scenes.
// -----------------------------------------------------------------------------------------------
constexpr int kSceneInliers = 100;
constexpr unsigned kSeeds = 8;
constexpr double kMinInliersKept = 0.90;
constexpr double kMinOutliersRemoved = 0.95;
constexpr double kNoisePx = 0.5;  ///< standard deviation of the inlier position noise

/// Mean inlier-kept and outlier-removed fractions over kSeeds scenes at each outlier ratio.
void expectRates(bool panorama, GtmAdjacency adjacency, const std::vector<double>& ratios)
{
  GtmParams params = paramsWithK(5);
  params.adjacency = adjacency;
  const float wrap = panorama ? kWidth : 0.f;
  for (double ratio : ratios)
  {
    double kept = 0.0;
    double removed = 0.0;
    for (unsigned seed = 1; seed <= kSeeds; ++seed)
    {
      const Scene scene = panorama ? panoramaScene(kSceneInliers, ratio, seed, kNoisePx)
                                   : similarityScene(kSceneInliers, ratio, seed, kNoisePx);
      const Rates r = rates(scene, gtmFilter(scene.p, scene.q, params, wrap, wrap));
      kept += r.inliers_kept / kSeeds;
      removed += r.outliers_removed / kSeeds;
    }
    std::cout << (panorama ? "panorama" : "similarity")
              << (adjacency == GtmAdjacency::Directed ? " directed" : " undirected") << " outliers " << ratio * 100
              << " %: inliers kept " << kept * 100 << " %, outliers removed " << removed * 100 << " %\n";
    EXPECT_GE(kept, kMinInliersKept) << "outlier ratio " << ratio;
    EXPECT_GE(removed, kMinOutliersRemoved) << "outlier ratio " << ratio;
  }
}

// Directed GTM (the default) up to 45 % outliers; at 60 % it keeps only about 85 % of the inliers
// (greedy removal cascades), so the 60 % case is checked with the undirected variant, whose
// residual also counts a vertex's own out-edges and singles outliers out more clearly.
const std::vector<double> kDirectedRatios = { 0.1, 0.2, 0.3, 0.45 };
const std::vector<double> kUndirectedRatios = { 0.1, 0.2, 0.3, 0.45, 0.6 };

TEST(GtmRates, SimilarityTransformWithOutliers)
{
  expectRates(false, GtmAdjacency::Directed, kDirectedRatios);
  expectRates(false, GtmAdjacency::Undirected, kUndirectedRatios);
}

TEST(GtmRates, PanoramaRotationWithOutliers)
{
  expectRates(true, GtmAdjacency::Directed, kDirectedRatios);
  expectRates(true, GtmAdjacency::Undirected, kUndirectedRatios);
}

TEST(GtmRates, ExactSimilarityWithoutOutliersRemovesNothing)
{
  // Scale 2, rotation 90 degrees and an integer translation are exact in float, so every
  // neighbourhood order is preserved and GTM must keep every correspondence.
  for (unsigned seed = 1; seed <= 4; ++seed)
  {
    const Scene scene = similarityScene(150, 0.0, seed, 0.0);
    Points q;
    for (const auto& pt : scene.p)
      q.emplace_back(-2.f * pt.y + 700.f, 2.f * pt.x - 300.f);
    GraphTransformationMatcher matcher(paramsWithK(5));
    const std::vector<int> survivors = matcher.filter(scene.p, q, 0.0, 0.0);
    EXPECT_EQ(survivors.size(), scene.p.size()) << "seed " << seed;
    EXPECT_TRUE(matcher.removalOrder().empty());
  }
}

TEST(GtmRates, PanoramaRotationWithoutOutliersRemovesNothing)
{
  for (unsigned seed = 1; seed <= 4; ++seed)
  {
    const Scene scene = panoramaScene(150, 0.0, seed, 0.0);
    GraphTransformationMatcher matcher(paramsWithK(5));
    EXPECT_EQ(matcher.filter(scene.p, scene.q, kWidth, kWidth).size(), scene.p.size());
    EXPECT_TRUE(matcher.removalOrder().empty());
  }
}

// -----------------------------------------------------------------------------------------------
// Circular geometry: shifting either image across the seam changes nothing.
// -----------------------------------------------------------------------------------------------
TEST(GtmPanorama, CircularShiftGivesIdenticalMatches)
{
  const GtmParams params = paramsWithK(5);
  for (unsigned seed = 1; seed <= 4; ++seed)
  {
    const Scene scene = panoramaScene(100, 0.3, seed, 0.5);
    GraphTransformationMatcher matcher(params);
    const std::vector<int> base = matcher.filter(scene.p, scene.q, kWidth, kWidth);
    const std::vector<int> base_order = matcher.removalOrder();
    ASSERT_GT(base.size(), 50u);
    for (float s : { 1.f, 300.f, 1024.f, 2047.f })
    {
      const Points ps = shifted(scene.p, s, kWidth);
      const Points qs = shifted(scene.q, kWidth - s / 2.f, kWidth);
      EXPECT_EQ(matcher.filter(ps, scene.q, kWidth, kWidth), base) << "shift p " << s;
      EXPECT_EQ(matcher.removalOrder(), base_order);
      EXPECT_EQ(matcher.filter(scene.p, qs, kWidth, kWidth), base) << "shift q " << s;
      EXPECT_EQ(matcher.filter(ps, qs, kWidth, kWidth), base) << "shift both " << s;
      EXPECT_EQ(matcher.removalOrder(), base_order);
    }
  }
}

TEST(GtmPanorama, PlanarDistancesAreNotShiftInvariant)
{
  // The same check with planar distances: shifting q by half a turn splits neighbourhoods at the
  // seam, which planar GTM reads as inconsistent structure.
  const GtmParams params = paramsWithK(5);
  int planar_changed = 0;
  std::size_t circular_total = 0;
  std::size_t planar_shifted_total = 0;
  for (unsigned seed = 1; seed <= 4; ++seed)
  {
    const Scene scene = panoramaScene(100, 0.3, seed, 0.5);
    const Points qs = shifted(scene.q, kWidth / 2.f, kWidth);
    const std::vector<int> circular = gtmFilter(scene.p, qs, params, kWidth, kWidth);
    const std::vector<int> planar = gtmFilter(scene.p, scene.q, params, 0.0, 0.0);
    const std::vector<int> planar_shifted = gtmFilter(scene.p, qs, params, 0.0, 0.0);
    planar_changed += planar != planar_shifted ? 1 : 0;
    circular_total += circular.size();
    planar_shifted_total += planar_shifted.size();
  }
  EXPECT_EQ(planar_changed, 4);
  EXPECT_LT(planar_shifted_total, circular_total);
}

// -----------------------------------------------------------------------------------------------
// Degenerate inputs and configuration.
// -----------------------------------------------------------------------------------------------
TEST(GtmDegenerate, TooFewCorrespondencesGiveNothing)
{
  const int k = 3;
  GraphTransformationMatcher matcher(paramsWithK(k));
  const Scene scene = panoramaScene(20, 0.0, 5, 0.0);
  for (int n : { 0, 1, k })
  {
    const Points p(scene.p.begin(), scene.p.begin() + n);
    const Points q(scene.q.begin(), scene.q.begin() + n);
    EXPECT_TRUE(matcher.filter(p, q, kWidth, kWidth).empty()) << "n = " << n;
    EXPECT_EQ(matcher.trace().isolated.size(), static_cast<std::size_t>(n));
    EXPECT_TRUE(matcher.removalOrder().empty());
  }
}

TEST(GtmDegenerate, KPlusOneKeepsOnlyAConsistentCentre)
{
  // K = 2, three points. Triangle (0,0) (4,0) (1,1): squared distances 16, 2, 10, median 10.
  // Only vertex 2 has both others within eta (2 and 10), so the graph is 2 -> {0, 1}; with q = p
  // the graphs agree and 0, 1 keep in-edges: all three survive.
  const Points tri = { { 0, 0 }, { 4, 0 }, { 1, 1 } };
  EXPECT_EQ(gtmFilter(tri, tri, paramsWithK(2), 0.0, 0.0), (std::vector<int>{ 0, 1, 2 }));
  // Collinear p = 0, 1, 3 (centre 1 -> {0, 2}); q = 0, 3, 1 (centre 2 -> {0, 1}). Column sums:
  // col0 = 2, col1 = 1, col2 = 1 -> 0 is removed; two points cannot have 2 neighbours: nothing.
  const Points p = { { 0, 0 }, { 1, 0 }, { 3, 0 } };
  const Points q = { { 0, 0 }, { 3, 0 }, { 1, 0 } };
  GraphTransformationMatcher matcher(paramsWithK(2));
  EXPECT_TRUE(matcher.filter(p, q, 0.0, 0.0).empty());
  EXPECT_EQ(matcher.removalOrder(), (std::vector<int>{ 0 }));
  EXPECT_EQ(matcher.trace().isolated, (std::vector<int>{ 1, 2 }));
}

TEST(GtmDegenerate, DuplicatePoints)
{
  // All points identical in both images: eta = 0, every vertex links to the lowest other indices,
  // identically in p and q, so everything survives.
  const Points same(12, cv::Point2f(100.f, 200.f));
  EXPECT_EQ(gtmFilter(same, same, paramsWithK(5), kWidth, kWidth).size(), same.size());

  // A correspondence duplicated exactly (same p, same q) is consistent and survives with its twin.
  Scene scene = panoramaScene(60, 0.0, 21, 0.0);
  scene.p.push_back(scene.p[7]);
  scene.q.push_back(scene.q[7]);
  const std::vector<int> with_twin = gtmFilter(scene.p, scene.q, paramsWithK(5), kWidth, kWidth);
  EXPECT_EQ(with_twin.size(), scene.p.size());

  // A one-to-many match: p duplicates p[7] but q lies 700 px away. In p it is everyone's tie
  // with 7 (and 7's nearest), in q it sits among strangers, so its column sum is the largest; once
  // it is gone the rest is an exact rotation and every original match survives.
  scene.q.back() = cv::Point2f(wrapX(scene.q[7].x + 700.f, kWidth), scene.q[7].y);
  GraphTransformationMatcher matcher(paramsWithK(5));
  const std::vector<int> survivors = matcher.filter(scene.p, scene.q, kWidth, kWidth);
  const int extra = static_cast<int>(scene.p.size()) - 1;
  EXPECT_EQ(matcher.removalOrder(), std::vector<int>{ extra });
  std::vector<int> originals(static_cast<std::size_t>(extra));
  std::iota(originals.begin(), originals.end(), 0);
  EXPECT_EQ(survivors, originals);
}

TEST(GtmDegenerate, NonFiniteCoordinatesAreDropped)
{
  Scene scene = panoramaScene(50, 0.2, 31, 0.5);
  const std::vector<int> clean = gtmFilter(scene.p, scene.q, paramsWithK(5), kWidth, kWidth);
  // Insert NaN / inf correspondences at the front: the others shift by two indices.
  scene.p.insert(scene.p.begin(), { cv::Point2f(std::nanf(""), 10.f), cv::Point2f(5.f, 5.f) });
  scene.q.insert(scene.q.begin(), { cv::Point2f(5.f, 5.f), cv::Point2f(std::numeric_limits<float>::infinity(), 1.f) });
  GraphTransformationMatcher matcher(paramsWithK(5));
  const std::vector<int> survivors = matcher.filter(scene.p, scene.q, kWidth, kWidth);
  std::vector<int> expected;
  for (int i : clean)
    expected.push_back(i + 2);
  EXPECT_EQ(survivors, expected);
  EXPECT_EQ(matcher.trace().invalid, (std::vector<int>{ 0, 1 }));
}

TEST(GtmDegenerate, EverythingDisconnectedGivesNothing)
{
  // Octagon (+-2, +-1), (+-1, +-2) scaled by 100, K = 5. Squared distances (/1e4) of its 28 pairs:
  // sides 4 x 2 and 4 x 4, short diagonals 8 x 10, longer ones 4 x 16, 4 x 18, 4 x 20. The median
  // (rank 14) is 10, so every vertex has exactly 4 points within eta (2 sides, 2 short
  // diagonals): fewer than K, no vertex has edges, the residual is zero from the start and
  // nothing survives.
  const Points p = { { 700, 400 }, { 600, 500 }, { 400, 500 }, { 300, 400 },
                     { 300, 200 }, { 400, 100 }, { 600, 100 }, { 700, 200 } };
  GraphTransformationMatcher matcher(paramsWithK(5));
  EXPECT_TRUE(matcher.filter(p, p, 0.0, 0.0).empty());
  EXPECT_TRUE(matcher.removalOrder().empty());
  EXPECT_EQ(matcher.trace().isolated.size(), p.size());
  EXPECT_EQ(matcher.trace().initial_neighbours_p, std::vector<int>(8 * 5, kGtmNoNeighbour));
  // With K = 4 every vertex links to its 2 sides and 2 short diagonals, and all survive.
  GraphTransformationMatcher four(paramsWithK(4));
  EXPECT_EQ(four.filter(p, p, 0.0, 0.0).size(), p.size());
  const std::vector<int>& vertex0 = four.trace().initial_neighbours_p;
  EXPECT_EQ(std::vector<int>(vertex0.begin(), vertex0.begin() + 4), (std::vector<int>{ 1, 7, 2, 6 }));
}

TEST(GtmConfig, DisabledReturnsEverything)
{
  GtmParams params = paramsWithK(5);
  params.enabled = false;
  params.min_matches = 100;
  const Points p = { { 0, 0 }, { 1, 1 }, { 2, 2 } };
  const Points q = { { 9, 9 }, { 0, 7 }, { 3, 1 } };
  EXPECT_EQ(gtmFilter(p, q, params, 0.0, 0.0), (std::vector<int>{ 0, 1, 2 }));
}

TEST(GtmConfig, GroupsBelowMinMatchesAreDropped)
{
  const Scene scene = panoramaScene(30, 0.0, 41, 0.0);
  GtmParams params = paramsWithK(5);
  params.min_matches = 31;
  EXPECT_TRUE(gtmFilter(scene.p, scene.q, params, kWidth, kWidth).empty());
  params.min_matches = 30;
  EXPECT_EQ(gtmFilter(scene.p, scene.q, params, kWidth, kWidth).size(), 30u);
}

TEST(GtmConfig, InvalidArgumentsThrow)
{
  const Points two = { { 0, 0 }, { 1, 1 } };
  const Points three = { { 0, 0 }, { 1, 1 }, { 2, 2 } };
  EXPECT_THROW(gtmFilter(two, three, paramsWithK(5), 0.0, 0.0), std::invalid_argument);
  EXPECT_THROW(gtmFilter(two, two, paramsWithK(5), -1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(gtmFilter(two, two, paramsWithK(5), 0.0, std::nan("")), std::invalid_argument);
  EXPECT_THROW(GraphTransformationMatcher{ paramsWithK(0) }, std::invalid_argument);
  EXPECT_THROW(GraphTransformationMatcher{ paramsWithK(kGtmMaxK + 1) }, std::invalid_argument);
  GtmParams params = paramsWithK(5);
  params.min_matches = -1;
  EXPECT_THROW(GraphTransformationMatcher{ params }, std::invalid_argument);
  try
  {
    GraphTransformationMatcher matcher(paramsWithK(0));
    FAIL() << "k = 0 accepted";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("GtmParams.k"), std::string::npos);
  }
  // A size mismatch is reported even when GTM is disabled.
  params = paramsWithK(5);
  params.enabled = false;
  EXPECT_THROW(gtmFilter(two, three, params, 0.0, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace omni_topo_slam
