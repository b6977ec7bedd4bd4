/**
 * @file bench_synth.cpp
 * @brief Speed of the synthetic panorama renderer (SyntheticSequence::renderFrame: ray casting,
 * lighting curve, sensor noise) at 2048 x 618 and 1024 x 309, and of building a sequence (loading
 * the photos, painting the textures, laying out the world and the trajectory).
 *
 * Frames are taken every 37th along the sequence so that open streets, the tunnel, corridors
 * and lit/relit laps all contribute. Wall-clock time (cv::parallel_for_ over columns uses every
 * core).
 *
 * Measured on the 2-core development machine (Debian 12, -O3) while other builds kept its load
 * average near 6.5, so wall times are pessimistic; ms per frame (wall, 2 threads):
 *   campus    2048x618  150..256    1024x309  60..83
 *   corridors 2048x618  149..166    1024x309  34..42
 * One thread's CPU time per 2048x618 frame: campus 60..100 ms, corridors 47..85 ms, so an idle
 * 2-core machine renders a full-size frame in well under 100 ms. Building a sequence (CPU time,
 * one thread): campus 1.8 s at 2048 wide, 0.6 s at 1024, 0.35 s at 256; corridors 1.5 s, 0.3 s,
 * 0.24 s. The requirement is at most ~500 ms per 2048 x 618 frame.
 */
#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <string>
#include <tuple>

#include "omni_topo_slam/synth/synthetic_sequence.h"

using omni_topo_slam::synth::SyntheticSequence;
using omni_topo_slam::synth::SynthOptions;

namespace
{
constexpr std::size_t kFrameStride = 37;

const char* worldName(int64_t id)
{
  return id == 0 ? "campus" : "corridors";
}

SynthOptions options(int64_t world, int64_t width, int64_t height)
{
  SynthOptions o;
  o.world = worldName(world);
  o.width = static_cast<int>(width);
  o.height = static_cast<int>(height);
  return o;
}

/// Sequences are expensive to build: one per (world, size), kept for the whole run.
const SyntheticSequence& sequence(int64_t world, int64_t width, int64_t height)
{
  static std::map<std::tuple<int64_t, int64_t, int64_t>, std::unique_ptr<SyntheticSequence>> cache;
  auto& slot = cache[{ world, width, height }];
  if (!slot)
    slot = std::make_unique<SyntheticSequence>(options(world, width, height));
  return *slot;
}

void BM_RenderFrame(benchmark::State& state)
{
  const SyntheticSequence& seq = sequence(state.range(0), state.range(1), state.range(2));
  std::size_t i = 0;
  for (auto _ : state)
  {
    cv::Mat img = seq.renderFrame(i % seq.size());
    benchmark::DoNotOptimize(img.data);
    i += kFrameStride;
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(std::string(worldName(state.range(0))) + " " + std::to_string(state.range(1)) + "x" +
                 std::to_string(state.range(2)));
}
BENCHMARK(BM_RenderFrame)
    ->ArgNames({ "world", "width", "height" })
    ->Args({ 0, 2048, 618 })
    ->Args({ 0, 1024, 309 })
    ->Args({ 1, 2048, 618 })
    ->Args({ 1, 1024, 309 })
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_BuildSequence(benchmark::State& state)
{
  for (auto _ : state)
  {
    SyntheticSequence seq(options(state.range(0), state.range(1), state.range(2)));
    benchmark::DoNotOptimize(seq.size());
  }
  state.SetLabel(std::string(worldName(state.range(0))) + " " + std::to_string(state.range(1)) + "x" +
                 std::to_string(state.range(2)));
}
BENCHMARK(BM_BuildSequence)
    ->ArgNames({ "world", "width", "height" })
    ->Args({ 0, 2048, 618 })
    ->Args({ 0, 1024, 309 })
    ->Args({ 1, 2048, 618 })
    ->Args({ 1, 1024, 309 })
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(2);
}  // namespace

BENCHMARK_MAIN();
