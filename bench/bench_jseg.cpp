/**
 * @file bench_jseg.cpp
 * @brief Speed of JSEG per stage and quality versus working scale.
 *
 * Input: a 2048x618 panorama-like crop of a mate-backgrounds photo (Dune.jpg: sky, sea, dune
 * grass), and 1024x309 (the same image halved). Benchmarks (wall time, all cores via
 * cv::parallel_for_ unless the name says threads:1):
 *  - BM_Segment/WxH/scale:s       the whole segmentation (stage times as counters, in ms)
 *  - BM_Quantize/WxH              colour quantisation of a working image of that size
 *  - BM_JImage/WxH/scale:s        one J-image (scale s, lattice step 2^(s-1))
 *  - BM_Grow/WxH, BM_Merge/WxH    valley growing and region merging with the default parameters
 *  - BM_MosaicQuality/scale:s     not a speed figure: boundary precision/recall (3 px at full
 *                                 resolution and 3 working px) of three 2048x620 photo mosaics
 *                                 with known regions segmented at that scale, as counters.
 * Run: bench_jseg [--benchmark_filter=...].
 *
 * Measured on the 2-core development machine (AMD EPYC 2.1 GHz VM) while other builds ran (load
 * average about 3; a reference kernel ran 1.9x slower than on the quieter machine), medians:
 *   BM_Segment/2048x618/scale:0.25  34.9 ms wall (quantize 12.4, jimage 9.9 [2 scales], grow 9.7,
 *                                   merge 0.3, resize 2.0, upsample 0.8)         <- the default
 *   BM_Segment/2048x618/scale:0.5   185 ms;  BM_Segment/2048x618/scale:1.0  932 ms
 *   BM_Segment/1024x309/scale:0.5   31.2 ms; BM_Segment/1024x309/scale:1.0  127 ms
 *   BM_JImage/512x155/scale:1..4    5.3 / 5.5 / 6.7 / 6.5 ms (4.8 ms single-threaded, scale 1)
 *   BM_JImage/2048x618/scale:1..4   67 / 80 / 85 / 93 ms
 *   BM_Quantize 512x155 13.3 ms, 1024x309 45 ms, 2048x618 305 ms
 *   BM_Grow 512x155 7.7 ms, 1024x309 33 ms, 2048x618 155 ms; BM_Merge <= 3.3 ms
 * Quality (BM_MosaicQuality, three 2048x620 mosaics of six photo textures, 6 true regions;
 * in brackets the 24-cell mosaics of the development sweep, boundary F within 3 working px):
 *   scale  P/R within 3 px   P/R within 3 working px   regions   (24 cells: F)
 *   1.0    0.77 / 1.00       0.77 / 1.00                7.0       (0.92)
 *   0.5    0.82 / 1.00       0.83 / 1.00                7.0       (0.92)
 *   0.25   0.95 / 0.97       1.00 / 1.00                6.0       (0.95)
 *   0.125  0.72 / 0.84       1.00 / 1.00                6.0       (0.95)
 * 0.25 localises boundaries best at full resolution and costs 1/5 of scale 0.5: the default.
 */
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "../test/support/photo_mosaics.h"
#include "omni_topo_slam/core/segmentation/color_quantizer.h"
#include "omni_topo_slam/core/segmentation/jimage.h"
#include "omni_topo_slam/core/segmentation/jseg.h"
#include "omni_topo_slam/core/segmentation/region_growing.h"
#include "omni_topo_slam/core/segmentation/region_merge.h"

namespace omni_topo_slam
{
namespace
{
using test_support::kPhotoDir;

/// The 2048x618 panorama (empty if the photo package is missing).
const cv::Mat& panorama()
{
  static const cv::Mat pano = [] {
    cv::Mat photo = cv::imread(kPhotoDir + "nature/Dune.jpg", cv::IMREAD_COLOR);
    if (photo.empty())
      return cv::Mat();
    const double f = 2048.0 / photo.cols;
    cv::resize(photo, photo, cv::Size(), f, f, cv::INTER_AREA);
    return cv::Mat(photo(cv::Rect(0, (photo.rows - 618) / 2, 2048, 618)).clone());
  }();
  return pano;
}

/// The panorama at a given size (INTER_AREA), cached.
const cv::Mat& panoramaAt(const cv::Size& size)
{
  static std::map<std::pair<int, int>, cv::Mat> cache;
  auto& m = cache[{ size.width, size.height }];
  if (m.empty() && !panorama().empty())
  {
    if (size == panorama().size())
      m = panorama();
    else
      cv::resize(panorama(), m, size, 0, 0, cv::INTER_AREA);
  }
  return m;
}

std::string sizeName(const cv::Size& s)
{
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

/// Working image, its class map and J-images with the default parameters, cached per size.
struct Stages
{
  cv::Mat working;
  ColorQuantization quantization;
  GrowthParams growth;
  std::vector<cv::Mat1i> jimages;
  RegionMap grown;
};

const Stages& stagesAt(const cv::Size& working_size)
{
  static std::map<std::pair<int, int>, Stages> cache;
  Stages& st = cache[{ working_size.width, working_size.height }];
  if (st.working.empty() && !panorama().empty())
  {
    JsegParams p;
    const JsegSegmenter segmenter(p);
    st.working = panoramaAt(working_size);
    QuantizerParams q;
    q.threshold = p.quantize_threshold;
    q.max_classes = p.max_classes;
    q.peer_group_window = p.peer_group_window;
    q.wrap = p.wrap;
    st.quantization = ColorQuantizer(q).quantize(st.working);
    st.growth = segmenter.growthParams(working_size);
    st.jimages.resize(st.growth.start_scale);
    for (const int s : requiredJImageScales(st.growth))
      st.jimages[s - 1] = computeJImageFixed(st.quantization.class_map, jImageStep(s), st.growth.wrap);
    st.grown = growRegions(st.jimages, st.growth);
  }
  return st;
}

bool needPhoto(benchmark::State& state)
{
  if (panorama().empty())
  {
    state.SkipWithError("photo missing: install the Debian package mate-backgrounds");
    return false;
  }
  return true;
}

void segmentBench(benchmark::State& state, cv::Size size, double scale)
{
  if (!needPhoto(state))
    return;
  JsegParams p;
  p.scale = scale;
  const JsegSegmenter segmenter(p);
  const cv::Mat& image = panoramaAt(size);
  std::map<std::string, double> stage_ms;
  int regions = 0;
  for (auto _ : state)
  {
    const Segmentation s = segmenter.segment(image);
    for (const auto& [name, ms] : s.times.stages)
      stage_ms[name] += ms;
    regions = s.num_regions;
    benchmark::DoNotOptimize(s.labels.data);
  }
  for (const auto& [name, ms] : stage_ms)
    state.counters[name + "_ms"] = ms / static_cast<double>(state.iterations());
  state.counters["regions"] = regions;
}

void quantizeBench(benchmark::State& state, cv::Size working_size)
{
  if (!needPhoto(state))
    return;
  const cv::Mat& working = panoramaAt(working_size);
  const ColorQuantizer quantizer{ QuantizerParams{} };
  int classes = 0;
  for (auto _ : state)
  {
    const ColorQuantization q = quantizer.quantize(working);
    classes = q.num_classes;
    benchmark::DoNotOptimize(q.class_map.data);
  }
  state.counters["classes"] = classes;
}

void jimageBench(benchmark::State& state, cv::Size working_size, int scale, int threads)
{
  if (!needPhoto(state))
    return;
  const cv::Mat1b& classes = stagesAt(working_size).quantization.class_map;
  const int saved = cv::getNumThreads();
  if (threads > 0)
    cv::setNumThreads(threads);
  for (auto _ : state)
  {
    const cv::Mat1i j = computeJImageFixed(classes, jImageStep(scale), true);
    benchmark::DoNotOptimize(j.data);
  }
  cv::setNumThreads(saved);
}

void growBench(benchmark::State& state, cv::Size working_size)
{
  if (!needPhoto(state))
    return;
  const Stages& st = stagesAt(working_size);
  int regions = 0;
  for (auto _ : state)
  {
    const RegionMap r = growRegions(st.jimages, st.growth);
    regions = r.num_regions;
    benchmark::DoNotOptimize(r.labels.data);
  }
  state.counters["regions"] = regions;
}

void mergeBench(benchmark::State& state, cv::Size working_size)
{
  if (!needPhoto(state))
    return;
  const Stages& st = stagesAt(working_size);
  int regions = 0;
  for (auto _ : state)
  {
    const RegionMap r = mergeRegions(st.grown, st.quantization.class_map, JsegParams{}.merge_threshold, true);
    regions = r.num_regions;
    benchmark::DoNotOptimize(r.labels.data);
  }
  state.counters["regions_in"] = st.grown.num_regions;
  state.counters["regions_out"] = regions;
}

// ---------------------------------------------------------------------------------------------
// Quality versus scale (the same mosaics as test/core/test_jseg.cpp, at 2048x620)
// ---------------------------------------------------------------------------------------------

using test_support::boundaries;
using test_support::fractionNear;
using test_support::Mosaic;

/// The three six-cell mosaics of test/core/test_jseg.cpp at magnification 4 (2048x620); empty
/// if a photo is missing.
const std::vector<Mosaic>& mosaics()
{
  static const std::vector<Mosaic> all = test_support::sixCellMosaics(4.0, test_support::loadTextures(4.0));
  return all;
}

void qualityBench(benchmark::State& state, double scale)
{
  if (mosaics().empty())
  {
    state.SkipWithError("photos missing: install the Debian package mate-backgrounds");
    return;
  }
  JsegParams p;
  p.scale = scale;
  const JsegSegmenter segmenter(p);
  double p3 = 0, r3 = 0, pw = 0, rw = 0, regions = 0;
  for (auto _ : state)
  {
    p3 = r3 = pw = rw = regions = 0;
    for (const Mosaic& m : mosaics())
    {
      const Segmentation s = segmenter.segment(m.image);
      const cv::Mat1b bt = boundaries(m.truth), bp = boundaries(s.labels);
      p3 += fractionNear(bp, bt, 3.0);
      r3 += fractionNear(bt, bp, 3.0);
      pw += fractionNear(bp, bt, 3.0 / scale);
      rw += fractionNear(bt, bp, 3.0 / scale);
      regions += s.num_regions;
    }
  }
  const double n = static_cast<double>(mosaics().size());
  state.counters["P_3px"] = p3 / n;
  state.counters["R_3px"] = r3 / n;
  state.counters["P_3workpx"] = pw / n;
  state.counters["R_3workpx"] = rw / n;
  state.counters["regions"] = regions / n;  // truth: 6
}

void registerAll()
{
  const cv::Size full(2048, 618), half(1024, 309), quarter(512, 155);
  for (const double s : { 1.0, 0.5, 0.25 })
    benchmark::RegisterBenchmark(("BM_Segment/" + sizeName(full) + "/scale:" + std::to_string(s).substr(0, 4)).c_str(),
                                 segmentBench, full, s)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  for (const double s : { 1.0, 0.5 })
    benchmark::RegisterBenchmark(("BM_Segment/" + sizeName(half) + "/scale:" + std::to_string(s).substr(0, 4)).c_str(),
                                 segmentBench, half, s)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  for (const cv::Size& w : { full, half, quarter })
  {
    benchmark::RegisterBenchmark(("BM_Quantize/" + sizeName(w)).c_str(), quantizeBench, w)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    for (int s = 1; s <= 4; ++s)
      benchmark::RegisterBenchmark(("BM_JImage/" + sizeName(w) + "/scale:" + std::to_string(s)).c_str(), jimageBench, w,
                                   s, 0)
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
    benchmark::RegisterBenchmark(("BM_JImage/" + sizeName(w) + "/scale:1/threads:1").c_str(), jimageBench, w, 1, 1)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark(("BM_Grow/" + sizeName(w)).c_str(), growBench, w)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark(("BM_Merge/" + sizeName(w)).c_str(), mergeBench, w)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
  for (const double s : { 1.0, 0.5, 0.25, 0.125 })
    benchmark::RegisterBenchmark(("BM_MosaicQuality/scale:" + std::to_string(s).substr(0, 5)).c_str(), qualityBench, s)
        ->Unit(benchmark::kMillisecond)
        ->Iterations(1);
}

}  // namespace
}  // namespace omni_topo_slam

int main(int argc, char** argv)
{
  omni_topo_slam::registerAll();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv))
    return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
