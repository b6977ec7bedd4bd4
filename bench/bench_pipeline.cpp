/**
 * @file bench_pipeline.cpp
 * @brief Per-stage speed of the pipeline at 2048 x 618 and 1024 x 309 on generated campus
 * frames, with OpenCV's own MSER on the same full frame as the reference (issue 6).
 *
 * Stages, each with the default parameters (config/default.yaml):
 *   BM_DecodeJpeg      cv::imdecode of the frame as JPEG (quality 90): a compressed camera topic
 *   BM_ConvertRaw      a copy of the BGR frame: what a raw bgr8 message costs
 *   BM_Segmentation    JSEG (one thread; the pipeline runs it beside the features)
 *   BM_Mser            the "mser" stage of FeatureExtractor (grey, resize to feature_width, mask,
 *                      equalise, wrap padding, MSER, ellipses, de-duplication)
 *   BM_Descriptors     the "descriptors" stage (upright SIFT on the padded image)
 *   BM_Extract         Pipeline::extract: segmentation beside the features, region grouping (wall)
 *   BM_Tentative       kNN matching against a frame ~1.5 m away (its index prebuilt)
 *   BM_Gtm             GTM over the region groups of those tentative matches
 *   BM_Compare         the whole C(i, j): tentative + grouping + GTM
 *   BM_Candidates      PlaceIndex::rank over P places (P = 50, 150, 300 representatives)
 *   BM_OpenCvMser      cv::MSER::create()->detectRegions on the full grey frame (OpenCV defaults)
 *
 * Frames are every kFrameStride-th frame of a 3-lap campus (seed 1), cycled. The feature stages
 * use wall time (UseRealTime / manual time of the stage's own timer).
 *
 * Run: bench_pipeline --benchmark_min_time=1 (the 300-place index takes ~1 min to set up).
 *
 * Measured (wall ms, 2-core machine shared with other builds, load average ~8):
 *   stage            2048x618   1024x309
 *   JPEG decode          5.3        1.4
 *   JSEG                31          7.1
 *   MSER stage          22.5       23.4     (features at feature_width 1024 for both)
 *   descriptors          9.1        9.0
 *   extract            103         55       (JSEG beside the features; load-bound)
 *   tentative            5.2        4.8
 *   GTM                  0.29       0.30
 *   C, one pair          6.0        5.6
 *   candidates      17.5 / 15.3 / 28.2 at 50 / 150 / 300 places (before the queries were split
 *                   over the cores; interleaved A/B after: 36-39 -> 26-29 at 50, 28-54 -> 25-32 at 300)
 *   cv::MSER           279         41
 * doc/evaluation.md ("Speed and scale") has the whole-sequence figures (scripts/bench).
 */
#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <tuple>
#include <vector>

#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "omni_topo_slam/core/features/mser_sift.h"
#include "omni_topo_slam/core/matching/gtm.h"
#include "omni_topo_slam/core/matching/place_index.h"
#include "omni_topo_slam/core/matching/similarity.h"
#include "omni_topo_slam/core/params.h"
#include "omni_topo_slam/core/pipeline.h"
#include "omni_topo_slam/core/segmentation/jseg.h"
#include "omni_topo_slam/synth/synthetic_sequence.h"

using namespace omni_topo_slam;
using omni_topo_slam::synth::SyntheticSequence;
using omni_topo_slam::synth::SynthOptions;

namespace
{
/// Frames spread along the first lap (open streets, tunnel, car park).
constexpr std::size_t kFrameStride = 41;
constexpr std::size_t kNumFrames = 6;
/// The base frame of a matching pair is this many frames later (~1.5 m at 5 Hz).
constexpr std::size_t kPairOffset = 3;
/// The candidate index holds representatives this many frames apart.
constexpr std::size_t kPlaceStride = 3;
constexpr int kJpegQuality = 90;

const SyntheticSequence& sequence(int width, int height)
{
  static std::map<std::pair<int, int>, std::unique_ptr<SyntheticSequence>> cache;
  auto& slot = cache[{ width, height }];
  if (!slot)
  {
    SynthOptions o;
    o.world = "campus";
    o.width = width;
    o.height = height;
    slot = std::make_unique<SyntheticSequence>(o);
  }
  return *slot;
}

/** @brief Rendered frames and their features at one size, built on first use. */
struct Frames
{
  std::vector<cv::Mat> images;                                  ///< frame k * kFrameStride
  std::vector<std::shared_ptr<IndexedFeatures>> features;       ///< of images[k]
  std::vector<std::shared_ptr<IndexedFeatures>> pair_features;  ///< of frame k * kFrameStride + kPairOffset
};

const Params& params()
{
  static const Params p;
  return p;
}

const Pipeline& pipeline()
{
  static const Pipeline p(params());
  return p;
}

const Frames& frames(int width, int height)
{
  static std::map<std::pair<int, int>, Frames> cache;
  Frames& f = cache[{ width, height }];
  if (f.images.empty())
  {
    const SyntheticSequence& seq = sequence(width, height);
    for (std::size_t k = 0; k < kNumFrames; ++k)
    {
      StageTimes t;
      f.images.push_back(seq.renderFrame(k * kFrameStride));
      f.features.push_back(pipeline().extract(f.images.back(), t).features);
      f.pair_features.push_back(pipeline().extract(seq.renderFrame(k * kFrameStride + kPairOffset), t).features);
      f.pair_features.back()->index();  // built once, as for a stored representative
    }
  }
  return f;
}

std::string sizeLabel(const benchmark::State& state)
{
  return std::to_string(state.range(0)) + "x" + std::to_string(state.range(1));
}

void BM_DecodeJpeg(benchmark::State& state)
{
  const Frames& f = frames(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  std::vector<std::vector<uchar>> jpegs(f.images.size());
  for (std::size_t k = 0; k < f.images.size(); ++k)
    cv::imencode(".jpg", f.images[k], jpegs[k], { cv::IMWRITE_JPEG_QUALITY, kJpegQuality });
  std::size_t k = 0;
  for (auto _ : state)
  {
    cv::Mat img = cv::imdecode(jpegs[k++ % jpegs.size()], cv::IMREAD_COLOR);
    benchmark::DoNotOptimize(img.data);
  }
  state.SetLabel(sizeLabel(state));
}

void BM_ConvertRaw(benchmark::State& state)
{
  const Frames& f = frames(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  std::size_t k = 0;
  for (auto _ : state)
  {
    cv::Mat img = f.images[k++ % f.images.size()].clone();
    benchmark::DoNotOptimize(img.data);
  }
  state.SetLabel(sizeLabel(state));
}

void BM_Segmentation(benchmark::State& state)
{
  const Frames& f = frames(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const JsegSegmenter segmenter(params().segmentation);
  std::size_t k = 0;
  for (auto _ : state)
  {
    Segmentation s = segmenter.segment(f.images[k++ % f.images.size()]);
    benchmark::DoNotOptimize(s.num_regions);
  }
  state.SetLabel(sizeLabel(state));
}

/// One stage of FeatureExtractor::extract, timed by the extractor's own stage timer.
void featureStage(benchmark::State& state, const char* stage)
{
  const Frames& f = frames(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const FeatureExtractor extractor(params().features, params().map.wrap);
  std::size_t k = 0;
  double features = 0;
  for (auto _ : state)
  {
    StageTimes t;
    const FeatureSet set = extractor.extract(f.images[k++ % f.images.size()], &t);
    features += static_cast<double>(set.size());
    state.SetIterationTime(t.get(stage) / 1000.0);
  }
  state.counters["features"] = benchmark::Counter(features, benchmark::Counter::kAvgIterations);
  state.SetLabel(sizeLabel(state));
}

void BM_Mser(benchmark::State& state)
{
  featureStage(state, "mser");
}

void BM_Descriptors(benchmark::State& state)
{
  featureStage(state, "descriptors");
}

void BM_Extract(benchmark::State& state)
{
  const Frames& f = frames(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  std::size_t k = 0;
  for (auto _ : state)
  {
    StageTimes t;
    Pipeline::Extracted ex = pipeline().extract(f.images[k++ % f.images.size()], t);
    benchmark::DoNotOptimize(ex.features->size());
  }
  state.SetLabel(sizeLabel(state));
}

void BM_Tentative(benchmark::State& state)
{
  const Frames& f = frames(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  std::size_t k = 0;
  double tentative = 0;
  for (auto _ : state)
  {
    const std::size_t i = k++ % f.features.size();
    const auto matches = f.pair_features[i]->index().match(f.features[i]->features().descriptors);
    tentative += static_cast<double>(matches.size());
  }
  state.counters["tentative"] = benchmark::Counter(tentative, benchmark::Counter::kAvgIterations);
  state.SetLabel(sizeLabel(state));
}

void BM_Gtm(benchmark::State& state)
{
  const Frames& f = frames(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  // The region groups of each pair's tentative matches, as SimilarityMeasure forms them.
  using Groups = std::vector<std::pair<std::vector<cv::Point2f>, std::vector<cv::Point2f>>>;
  std::vector<Groups> pairs;
  for (std::size_t i = 0; i < f.features.size(); ++i)
  {
    const FeatureSet& cur = f.features[i]->features();
    const FeatureSet& ref = f.pair_features[i]->features();
    std::map<int, std::pair<std::vector<cv::Point2f>, std::vector<cv::Point2f>>> by_region;
    for (const auto& c : f.pair_features[i]->index().match(cur.descriptors))
    {
      auto& g = by_region[cur.regions[static_cast<std::size_t>(c.query)]];
      g.first.push_back(cur.keypoints[static_cast<std::size_t>(c.query)].pt);
      g.second.push_back(ref.keypoints[static_cast<std::size_t>(c.train)].pt);
    }
    Groups groups;
    for (auto& entry : by_region)
      groups.push_back(std::move(entry.second));
    pairs.push_back(std::move(groups));
  }
  const double wrap = state.range(0);
  std::size_t k = 0;
  double inliers = 0;
  for (auto _ : state)
  {
    for (const auto& [p, q] : pairs[k++ % pairs.size()])
      inliers += static_cast<double>(gtmFilter(p, q, params().gtm, wrap, wrap).size());
  }
  state.counters["inliers"] = benchmark::Counter(inliers, benchmark::Counter::kAvgIterations);
  state.SetLabel(sizeLabel(state));
}

void BM_Compare(benchmark::State& state)
{
  const Frames& f = frames(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  std::size_t k = 0;
  double c = 0;
  for (auto _ : state)
  {
    const std::size_t i = k++ % f.features.size();
    c += pipeline().compare(*f.features[i], *f.pair_features[i]).value;
  }
  state.counters["C"] = benchmark::Counter(c, benchmark::Counter::kAvgIterations);
  state.SetLabel(sizeLabel(state));
}

/// An index over `places` representatives taken every kPlaceStride frames of the 1024 x 309
/// sequence (features are extracted at feature_width 1024 whatever the input size).
const PlaceIndex& placeIndex(std::size_t places)
{
  static std::vector<std::shared_ptr<IndexedFeatures>> reps;
  static std::map<std::size_t, std::unique_ptr<PlaceIndex>> cache;
  auto& slot = cache[places];
  if (!slot)
  {
    const SyntheticSequence& seq = sequence(1024, 309);
    for (std::size_t k = reps.size(); k < places; ++k)
    {
      StageTimes t;
      reps.push_back(pipeline().extract(seq.renderFrame((k * kPlaceStride) % seq.size()), t).features);
    }
    slot = std::make_unique<PlaceIndex>(params().matching);
    std::map<PlaceId, std::vector<PlaceIndex::View>> views;
    for (std::size_t k = 0; k < places; ++k)
      views[static_cast<PlaceId>(k)].emplace_back(static_cast<FrameIndex>(k * kPlaceStride), reps[k]);
    slot->rebuild(views);
  }
  return *slot;
}

void BM_Candidates(benchmark::State& state)
{
  const Frames& f = frames(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const PlaceIndex& index = placeIndex(static_cast<std::size_t>(state.range(2)));
  const auto want = static_cast<std::size_t>(params().map.max_candidates + 1);
  std::size_t k = 0;
  for (auto _ : state)
  {
    const auto ranked = index.rank(f.features[k++ % f.features.size()]->features(), want);
    benchmark::DoNotOptimize(ranked.data());
  }
  state.counters["indexed"] = static_cast<double>(index.numDescriptors());
  state.SetLabel(sizeLabel(state) + ", " + std::to_string(state.range(2)) + " places");
}

void BM_OpenCvMser(benchmark::State& state)
{
  const Frames& f = frames(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  std::vector<cv::Mat> greys;
  for (const auto& img : f.images)
  {
    cv::Mat g;
    cv::cvtColor(img, g, cv::COLOR_BGR2GRAY);
    greys.push_back(g);
  }
  const auto mser = cv::MSER::create();
  std::size_t k = 0;
  double regions = 0;
  for (auto _ : state)
  {
    std::vector<std::vector<cv::Point>> msers;
    std::vector<cv::Rect> boxes;
    mser->detectRegions(greys[k++ % greys.size()], msers, boxes);
    regions += static_cast<double>(msers.size());
  }
  state.counters["regions"] = benchmark::Counter(regions, benchmark::Counter::kAvgIterations);
  state.SetLabel(sizeLabel(state));
}

void sizes(benchmark::internal::Benchmark* b)
{
  b->ArgNames({ "width", "height" })->Args({ 2048, 618 })->Args({ 1024, 309 })->Unit(benchmark::kMillisecond);
}
}  // namespace

BENCHMARK(BM_DecodeJpeg)->Apply(sizes);
BENCHMARK(BM_ConvertRaw)->Apply(sizes);
BENCHMARK(BM_Segmentation)->Apply(sizes)->UseRealTime();
BENCHMARK(BM_Mser)->Apply(sizes)->UseManualTime();
BENCHMARK(BM_Descriptors)->Apply(sizes)->UseManualTime();
BENCHMARK(BM_Extract)->Apply(sizes)->UseRealTime();
BENCHMARK(BM_Tentative)->Apply(sizes);
BENCHMARK(BM_Gtm)->Apply(sizes);
BENCHMARK(BM_Compare)->Apply(sizes);
BENCHMARK(BM_Candidates)
    ->ArgNames({ "width", "height", "places" })
    ->Args({ 2048, 618, 50 })
    ->Args({ 2048, 618, 150 })
    ->Args({ 2048, 618, 300 })
    ->Args({ 1024, 309, 300 })
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OpenCvMser)->Apply(sizes)->UseRealTime();

BENCHMARK_MAIN();
