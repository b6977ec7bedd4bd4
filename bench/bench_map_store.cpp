/**
 * @file bench_map_store.cpp
 * @brief Cost of the persistent map: commitFrame per frame (the node commits every frame
 * before publishing it), database size per 1,000 frames, and the whole-map save and load.
 *
 * Frames are 2048x618 panoramas (the New College size) cut from a long strip of photographs
 * (Debian's mate-backgrounds; coloured shapes if it is not installed), moving 48 px per frame
 * over 1.5 laps, so the map grows, revisits places and keeps/evicts members as on a robot.
 * Only the store's work is timed: the pipeline runs outside the timed region. Segmentation is
 * off (it does not change what is stored, only the region labels).
 *
 *   bench_map_store [--benchmark_filter=...]    environment OMNI_TOPO_BENCH_FRAMES (default 300)
 */
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include <unistd.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "omni_topo_slam/core/session.h"
#include "omni_topo_slam/core/storage/map_store.h"

namespace omni_topo_slam
{
namespace
{
namespace fs = std::filesystem;

constexpr int kFrameWidth = 2048;
constexpr int kFrameHeight = 618;
constexpr int kStepPx = 48;  ///< strip pixels the robot moves per frame
constexpr int kMaxPhotos = 8;
constexpr int kDefaultFrames = 300;
constexpr double kNoiseSigma = 3.0;
constexpr const char* kPhotoFolder = "/usr/share/backgrounds/mate";

int numFrames()
{
  const char* env = std::getenv("OMNI_TOPO_BENCH_FRAMES");
  const int n = env ? std::atoi(env) : kDefaultFrames;
  return n > 0 ? n : kDefaultFrames;
}

/// A long panorama strip: photographs side by side, or random shapes without them.
cv::Mat makeStrip()
{
  std::vector<fs::path> files;
  std::error_code ec;
  if (fs::is_directory(kPhotoFolder, ec))
  {
    for (const auto& e : fs::recursive_directory_iterator(kPhotoFolder, ec))
    {
      if (e.path().extension() == ".jpg")
        files.push_back(e.path());
    }
  }
  std::sort(files.begin(), files.end());
  std::vector<cv::Mat> parts;
  for (const auto& f : files)
  {
    if (static_cast<int>(parts.size()) == kMaxPhotos)
      break;
    cv::Mat photo = cv::imread(f.string(), cv::IMREAD_REDUCED_COLOR_2);
    if (photo.empty())
      continue;
    cv::resize(photo, photo, cv::Size(photo.cols * kFrameHeight / photo.rows, kFrameHeight), 0, 0, cv::INTER_AREA);
    parts.push_back(photo);
  }
  if (parts.empty())
  {
    cv::RNG rng(1);
    cv::Mat strip(kFrameHeight, kMaxPhotos * kFrameWidth / 2, CV_8UC3, cv::Scalar::all(90));
    for (int i = 0; i < 3000; ++i)
    {
      const cv::Point c(rng.uniform(0, strip.cols), rng.uniform(0, strip.rows));
      cv::circle(strip, c, rng.uniform(3, 40),
                 cv::Scalar(rng.uniform(0, 256), rng.uniform(0, 256), rng.uniform(0, 256)), cv::FILLED);
    }
    parts.push_back(strip);
  }
  cv::Mat strip;
  cv::hconcat(parts, strip);
  std::cerr << "strip: " << parts.size() << (files.empty() ? " synthetic part(s), " : " photos, ") << strip.cols
            << " px (one lap = " << strip.cols / kStepPx << " frames)\n";
  return strip;
}

/// Frame i: the 2048 px window at the robot's position on the (circular) strip, with noise.
cv::Mat frameAt(const cv::Mat& strip, int i)
{
  const int start = (i * kStepPx) % strip.cols;
  cv::Mat frame(kFrameHeight, kFrameWidth, CV_8UC3);
  for (int x = 0; x < kFrameWidth;)
  {
    const int sx = (start + x) % strip.cols;
    const int n = std::min(kFrameWidth - x, strip.cols - sx);
    strip.colRange(sx, sx + n).copyTo(frame.colRange(x, x + n));
    x += n;
  }
  cv::Mat noise(frame.size(), CV_16SC3);
  cv::RNG rng(static_cast<std::uint64_t>(i) + 7);
  rng.fill(noise, cv::RNG::NORMAL, 0, kNoiseSigma);
  cv::Mat wide;
  frame.convertTo(wide, CV_16SC3);
  wide += noise;
  wide.convertTo(frame, CV_8UC3);
  return frame;
}

Params benchParams()
{
  Params p;
  p.segmentation.enabled = false;
  return p;
}

/** @brief A scratch folder for the databases, removed at exit. */
struct Scratch
{
  fs::path dir = fs::temp_directory_path() / ("bench_map_store_" + std::to_string(::getpid()));
  Scratch() { fs::create_directories(dir); }
  ~Scratch()
  {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

Scratch& scratch()
{
  static Scratch s;
  return s;
}

/// The pipeline after the whole run (for the save/load benchmarks).
std::unique_ptr<Pipeline>& finalPipeline()
{
  static std::unique_ptr<Pipeline> p;
  return p;
}

std::uintmax_t databaseBytes(const fs::path& db)
{
  std::uintmax_t total = 0;
  std::error_code ec;
  for (const char* suffix : { "", "-wal" })
  {
    const auto size = fs::file_size(db.string() + suffix, ec);
    if (!ec)
      total += size;
  }
  return total;
}

/// One iteration = one frame: process (untimed), commitFrame (timed).
void BM_CommitFrame(benchmark::State& state)
{
  const cv::Mat strip = makeStrip();
  auto pipeline = std::make_unique<Pipeline>(benchParams());
  const fs::path db = scratch().dir / "commit.db";
  fs::remove(db);
  auto store = std::make_unique<MapStore>(db.string(), false, pipeline->params().matching);
  std::vector<double> ms;
  int frame = 0;
  int with_features = 0;
  for (auto _ : state)
  {
    const FrameResult r = pipeline->process(FrameInput{ frameAt(strip, frame), 0.2 * frame, frame, std::nullopt });
    if (!r.accepted)
    {
      state.SkipWithError(r.error.c_str());
      break;
    }
    const auto start = std::chrono::steady_clock::now();
    store->commitFrame(pipeline->changeOf(r));
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    state.SetIterationTime(seconds);
    ms.push_back(1e3 * seconds);
    const PlaceNode* place = pipeline->map().place(r.decision.place);
    with_features += place && std::find(place->kept.begin(), place->kept.end(), frame) != place->kept.end();
    ++frame;
  }
  const std::uintmax_t open_bytes = databaseBytes(db);
  store.reset();  // folds the log back: the size of the closed file
  const std::uintmax_t closed_bytes = databaseBytes(db);
  std::sort(ms.begin(), ms.end());
  const auto pct = [&](double q) { return ms.empty() ? 0.0 : ms[static_cast<std::size_t>(q * (ms.size() - 1))]; };
  state.counters["frames"] = frame;
  state.counters["places"] = static_cast<double>(pipeline->map().numPlaces());
  state.counters["kept_frames"] = static_cast<double>(pipeline->features().size());
  state.counters["commits_with_features"] = with_features;
  state.counters["ms_median"] = pct(0.5);
  state.counters["ms_p95"] = pct(0.95);
  state.counters["ms_max"] = pct(1.0);
  state.counters["MB_per_1000_frames"] = frame ? 1e-6 * static_cast<double>(closed_bytes) * 1000.0 / frame : 0.0;
  state.counters["MB_open_with_log"] = 1e-6 * static_cast<double>(open_bytes);
  finalPipeline() = std::move(pipeline);
}
BENCHMARK(BM_CommitFrame)->Iterations(numFrames())->UseManualTime()->Unit(benchmark::kMillisecond);

/// The whole map to a new .db (saveMapFile: write beside, close, rename).
void BM_SaveMapFile(benchmark::State& state)
{
  if (!finalPipeline())
  {
    state.SkipWithError("run BM_CommitFrame first");
    return;
  }
  const fs::path db = scratch().dir / "saved.db";
  for (auto _ : state)
    saveMapFile(finalPipeline()->state(), db.string());
  state.counters["MB"] = 1e-6 * static_cast<double>(fs::file_size(db));
}
BENCHMARK(BM_SaveMapFile)->Unit(benchmark::kMillisecond)->Iterations(3);

/// Reading alone: open, read and check everything, decode the features (no pipeline).
void BM_ReadStoredMap(benchmark::State& state)
{
  const fs::path db = scratch().dir / "saved.db";
  if (!fs::exists(db))
  {
    state.SkipWithError("run BM_SaveMapFile first");
    return;
  }
  for (auto _ : state)
  {
    MapStore store(db.string(), true, benchParams().matching);
    benchmark::DoNotOptimize(store.load().features.size());
  }
}
BENCHMARK(BM_ReadStoredMap)->Unit(benchmark::kMillisecond)->Iterations(3);

/// Restarting on the database: open, read and check everything, restore the pipeline.
void BM_LoadMapFile(benchmark::State& state)
{
  const fs::path db = scratch().dir / "saved.db";
  if (!fs::exists(db))
  {
    state.SkipWithError("run BM_SaveMapFile first");
    return;
  }
  for (auto _ : state)
  {
    Pipeline p(benchParams());
    loadMapFile(db.string(), true, p);
    benchmark::DoNotOptimize(p.map().numPlaces());
  }
}
BENCHMARK(BM_LoadMapFile)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
}  // namespace omni_topo_slam

BENCHMARK_MAIN();
