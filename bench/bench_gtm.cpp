/**
 * @file bench_gtm.cpp
 * @brief Speed of GTM on panorama-like correspondence sets: n = 100 / 500 / 1000 / 2000
 * correspondences over a 2048 x 618 panorama, 30 % random outliers, inliers rotated in yaw (a
 * circular shift) with 0.5 px noise, circular x distances, K = 5.
 *
 * BM_GtmFilter times the one-shot free function (buffers allocated per call);
 * BM_GtmMatcherReused a GraphTransformationMatcher kept across calls (as a per-thread pipeline
 * would use it); the Undirected / Mean variants run at the same sizes. Counters: surviving
 * correspondences and residual removals per call.
 *
 * Run with --benchmark_repetitions=10 --benchmark_report_aggregates_only=true and read the
 * "_min" rows. Measured (min of 10, CPU time, 2-core machine shared with other builds, load ~7):
 *   n              100     500    1000    2000
 *   filter        0.10    1.60    4.17    12.6  ms   (directed, median)
 *   reused        0.09    1.55    4.14    12.8  ms
 *   undirected    0.09    1.58    4.08    12.0  ms
 *   mean          0.10    1.73    4.69    15.0  ms
 * (a quieter standalone timing of n = 1000 gave 3.1 ms wall).
 */
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "omni_topo_slam/core/matching/gtm.h"

namespace
{
using omni_topo_slam::GraphTransformationMatcher;
using omni_topo_slam::GtmAdjacency;
using omni_topo_slam::GtmParams;
using omni_topo_slam::GtmThreshold;

constexpr float kWidth = 2048.f;
constexpr float kHeight = 618.f;
constexpr double kOutlierRatio = 0.3;
constexpr double kNoisePx = 0.5;
constexpr unsigned kSeed = 7;

struct Scene
{
  std::vector<cv::Point2f> p;
  std::vector<cv::Point2f> q;
};

float wrapX(float x)
{
  x = std::fmod(x, kWidth);
  return x < 0.f ? x + kWidth : x;
}

/// n correspondences, kOutlierRatio of them random, the rest shifted circularly by one yaw.
Scene makeScene(int n)
{
  std::mt19937 rng(kSeed);
  std::uniform_real_distribution<float> ux(0.f, kWidth);
  std::uniform_real_distribution<float> uy(0.f, kHeight);
  std::uniform_real_distribution<float> outlier(0.f, 1.f);
  std::normal_distribution<float> noise(0.f, static_cast<float>(kNoisePx));
  const float shift = ux(rng);
  Scene scene;
  for (int i = 0; i < n; ++i)
  {
    const cv::Point2f a(ux(rng), uy(rng));
    scene.p.push_back(a);
    if (outlier(rng) < kOutlierRatio)
      scene.q.emplace_back(ux(rng), uy(rng));
    else
      scene.q.emplace_back(wrapX(a.x + shift + noise(rng)), a.y + 10.f + noise(rng));
  }
  return scene;
}

GtmParams benchParams(GtmAdjacency adjacency, GtmThreshold threshold)
{
  GtmParams params;
  params.adjacency = adjacency;
  params.threshold = threshold;
  return params;
}

void runMatcher(benchmark::State& state, const GtmParams& params)
{
  const Scene scene = makeScene(static_cast<int>(state.range(0)));
  GraphTransformationMatcher matcher(params);
  std::size_t survivors = 0;
  for (auto _ : state)
  {
    const std::vector<int> kept = matcher.filter(scene.p, scene.q, kWidth, kWidth);
    survivors = kept.size();
    benchmark::DoNotOptimize(kept.data());
  }
  state.counters["survivors"] = static_cast<double>(survivors);
  state.counters["removals"] = static_cast<double>(matcher.removalOrder().size());
}

void BM_GtmFilter(benchmark::State& state)
{
  const Scene scene = makeScene(static_cast<int>(state.range(0)));
  const GtmParams params;
  std::size_t survivors = 0;
  for (auto _ : state)
  {
    const std::vector<int> kept = omni_topo_slam::gtmFilter(scene.p, scene.q, params, kWidth, kWidth);
    survivors = kept.size();
    benchmark::DoNotOptimize(kept.data());
  }
  state.counters["survivors"] = static_cast<double>(survivors);
}

void BM_GtmMatcherReused(benchmark::State& state)
{
  runMatcher(state, benchParams(GtmAdjacency::Directed, GtmThreshold::Median));
}

void BM_GtmUndirected(benchmark::State& state)
{
  runMatcher(state, benchParams(GtmAdjacency::Undirected, GtmThreshold::Median));
}

void BM_GtmMeanThreshold(benchmark::State& state)
{
  runMatcher(state, benchParams(GtmAdjacency::Directed, GtmThreshold::Mean));
}

}  // namespace

/// Sizes and a "min" statistic: with --benchmark_repetitions=N on a shared machine the minimum
/// over repetitions is the least disturbed figure.
void gtmSizes(benchmark::internal::Benchmark* bench)
{
  for (int n : { 100, 500, 1000, 2000 })
    bench->Arg(n);
  bench->Unit(benchmark::kMillisecond);
  bench->ComputeStatistics("min", [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); });
}

BENCHMARK(BM_GtmFilter)->Apply(gtmSizes);
BENCHMARK(BM_GtmMatcherReused)->Apply(gtmSizes);
BENCHMARK(BM_GtmUndirected)->Apply(gtmSizes);
BENCHMARK(BM_GtmMeanThreshold)->Apply(gtmSizes);

BENCHMARK_MAIN();
