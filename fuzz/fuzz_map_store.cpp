/**
 * @file fuzz_map_store.cpp
 * @brief libFuzzer target: the SQLite map loader (storage/map_store.h) on arbitrary files.
 *
 * The bytes are written to a temporary "map.db" and loaded read-only into a fresh Pipeline
 * (loadMapFile). A refusal must be a std::runtime_error that leaves the pipeline empty; any
 * other exception escapes and is reported as a crash. A database that loads must hold a map the
 * JSON writer accepts (the loader checks what the writer insists on), and the map must keep
 * working: the file is opened for writing and loaded again, a frame of the map's image size is
 * processed against it, and its commit is taken (or refused with a runtime_error).
 */
#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include <unistd.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "fuzz_common.h"
#include "omni_topo_slam/core/session.h"
#include "omni_topo_slam/core/storage/map_json.h"
#include "omni_topo_slam/core/storage/map_store.h"

using namespace omni_topo_slam;
using omni_topo_slam::fuzz::require;
namespace fs = std::filesystem;

namespace
{
/// Frames are only processed against maps of at most this many pixels (time per execution).
constexpr std::int64_t kMaxProcessedArea = 1024 * 320;

fs::path g_dir;

std::string dbPath()
{
  return (g_dir / "map.db").string();
}

void removeDatabase()
{
  for (const char* suffix : { "", "-wal", "-shm", "-journal" })
    ::unlink((dbPath() + suffix).c_str());
}

/// A textured BGR image of `size`: the frame processed against a loaded map.
cv::Mat frameOfSize(const cv::Size& size)
{
  cv::Mat image(size, CV_8UC3, cv::Scalar(90, 110, 130));
  cv::RNG rng(7);
  for (int i = 0; i < 40; ++i)
  {
    const cv::Point centre(rng.uniform(0, size.width), rng.uniform(0, size.height));
    const int radius = rng.uniform(3, std::max(4, size.height / 6));
    cv::circle(image, centre, radius, cv::Scalar(rng.uniform(0, 256), rng.uniform(0, 256), rng.uniform(0, 256)), -1);
  }
  return image;
}

/// Processes a frame against the loaded map and commits it.
void useLoadedMap(Pipeline& pipeline, MapStore& store)
{
  const cv::Size size = pipeline.imageSize();
  if (size.width <= 0 || size.height <= 0 || static_cast<std::int64_t>(size.width) * size.height > kMaxProcessedArea)
    return;
  FrameIndex last = -1;
  for (const FrameRecord& f : pipeline.snapshot().frames)
    last = std::max(last, f.frame);
  if (last == std::numeric_limits<FrameIndex>::max())
    return;
  const FrameIndex next = last + 1;
  const FrameResult result = pipeline.process(FrameInput{ frameOfSize(size), 1e9, next, std::nullopt });
  if (!result.accepted)
    return;
  try
  {
    store.commitFrame(pipeline.changeOf(result));
  }
  catch (const std::runtime_error&)
  {
    // A database that reads but cannot be written (e.g. a damaged free page) may refuse.
  }
}
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***)
{
  fuzz::initialise();
  std::string pattern = (fs::temp_directory_path() / "fuzz_map_store.XXXXXX").string();
  require(::mkdtemp(pattern.data()) != nullptr, "a temporary folder");
  g_dir = pattern;
  std::atexit([] {
    removeDatabase();
    std::error_code ignored;
    fs::remove(g_dir, ignored);
  });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  removeDatabase();
  {
    std::ofstream out(dbPath(), std::ios::binary);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    require(static_cast<bool>(out.flush()), "the input written to the temporary file");
  }
  const Params params = fuzz::smallImageParams(0);
  Pipeline pipeline(params);
  try
  {
    require(loadMapFile(dbPath(), true, pipeline) == nullptr, "a read-only load returns no store");
  }
  catch (const std::runtime_error&)
  {
    require(pipeline.map().numPlaces() == 0 && pipeline.map().numFrames() == 0 && pipeline.features().empty(),
            "a refused load leaves the pipeline as it was");
    removeDatabase();
    return 0;
  }
  mapToJson(pipeline.snapshot());  // throws (a finding) if the loader let through what the writer refuses

  // The same file opened for writing continues the map.
  Pipeline writer(params);
  std::unique_ptr<MapStore> store;
  try
  {
    store = loadMapFile(dbPath(), false, writer);
  }
  catch (const std::runtime_error&)
  {
  }
  if (store)
  {
    useLoadedMap(writer, *store);
    try
    {
      store->close();
    }
    catch (const std::runtime_error&)
    {
    }
  }
  removeDatabase();
  return 0;
}
