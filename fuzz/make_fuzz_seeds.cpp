/**
 * @file make_fuzz_seeds.cpp
 * @brief Writes the seed corpora of the fuzz targets from valid inputs (scripts/fuzz runs it;
 * nothing it writes is committed).
 *
 * Usage: make_fuzz_seeds OUT_DIR  ->  OUT_DIR/{fuzz_image,fuzz_map_json,fuzz_map_store,fuzz_ros_image}/seed_*
 *   fuzz_image      small photographic strips (Debian's mate-backgrounds, or drawn shapes without
 *                   it) in every accepted pixel type and parameter set, and a few rejected images
 *   fuzz_map_json   the JSON of a map built from such strips, of an empty map and the minimal form
 *   fuzz_map_store  the database of that map and of an empty map, rewritten with 512-byte pages
 *                   (mutations then reach the rows rather than only the page structure)
 *   fuzz_ros_image   sensor_msgs/Image messages of such strips in every supported encoding (with
 *                   row padding, both byte orders of mono16) and refused ones (unsupported or
 *                   unknown encodings, zero sizes, short steps, truncated data); CompressedImage
 *                   messages in every format this OpenCV encodes, headers declaring huge sizes,
 *                   and undecodable data
 */
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <sqlite3.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "fuzz_common.h"
#include "omni_topo_slam/core/pipeline.h"
#include "omni_topo_slam/core/storage/map_json.h"
#include "omni_topo_slam/core/storage/map_store.h"
#include "ros_image_bytes.h"

using namespace omni_topo_slam;
namespace fs = std::filesystem;

namespace
{
const char* const kTargets[] = { "fuzz_image", "fuzz_map_json", "fuzz_map_store", "fuzz_ros_image" };
const char* const kPhotos[] = { "/usr/share/backgrounds/mate/nature/Dune.jpg",
                                "/usr/share/backgrounds/mate/nature/Garden.jpg",
                                "/usr/share/backgrounds/mate/nature/LadyBird.jpg" };

/// A width x height BGR strip of photo k (or of drawn shapes if the photo is missing).
cv::Mat strip(int k, int width, int height, int offset = 0)
{
  const cv::Mat photo = cv::imread(kPhotos[k % 3], cv::IMREAD_COLOR);
  if (photo.empty())
  {
    cv::Mat image(height, width + offset, CV_8UC3, cv::Scalar(60 + 40 * k, 120, 180 - 40 * k));
    cv::RNG rng(static_cast<std::uint64_t>(k) + 1);
    for (int i = 0; i < 30; ++i)
      cv::circle(image, { rng.uniform(0, image.cols), rng.uniform(0, height) }, rng.uniform(3, height / 4),
                 cv::Scalar(rng.uniform(0, 256), rng.uniform(0, 256), rng.uniform(0, 256)), -1);
    return image.colRange(offset, offset + width).clone();
  }
  cv::Mat resized;
  const int big = width + 40;
  cv::resize(photo, resized, cv::Size(big, std::max(height, big * photo.rows / photo.cols)), 0, 0, cv::INTER_AREA);
  return resized(cv::Rect(offset, (resized.rows - height) / 2, width, height)).clone();
}

void writeFile(const fs::path& path, const std::string& bytes)
{
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out)
    throw std::runtime_error("cannot write " + path.string());
}

/// Rewrites a closed database with 512-byte pages (VACUUM), so it is a few kB instead of tens.
void shrinkPages(const fs::path& path)
{
  sqlite3* db = nullptr;
  if (sqlite3_open(path.c_str(), &db) != SQLITE_OK)
    throw std::runtime_error("cannot open " + path.string());
  char* message = nullptr;
  const int rc =
      sqlite3_exec(db, "PRAGMA journal_mode=DELETE; PRAGMA page_size=512; VACUUM;", nullptr, nullptr, &message);
  const std::string error = message ? message : "";
  sqlite3_free(message);
  sqlite3_close(db);
  if (rc != SQLITE_OK)
    throw std::runtime_error("cannot shrink " + path.string() + ": " + error);
}

void imageSeeds(const fs::path& dir)
{
  int n = 0;
  const auto seed = [&](const cv::Mat& image, unsigned flags, int shift) {
    writeFile(dir / ("seed_" + std::to_string(n++)), fuzz::bytesFromImage(image, flags, shift));
  };
  const cv::Mat bgr = strip(0, 96, 64);
  cv::Mat grey, bgra, grey16;
  cv::cvtColor(strip(1, 80, 72), grey, cv::COLOR_BGR2GRAY);
  cv::cvtColor(strip(2, 64, 64), bgra, cv::COLOR_BGR2BGRA);
  grey.convertTo(grey16, CV_16U, 257.0);
  for (unsigned flags = 0; flags < 16; flags += 5)
    seed(bgr, flags, 7 * static_cast<int>(flags));
  seed(grey, 0, 3);
  seed(grey, 2, 40);
  seed(bgra, 0, 0);
  seed(grey16, 0, 0);
  seed(strip(1, 160, 96), 0, 80);
  // Rejected: empty, too small, too wide (tiny bit, see fuzz_common.h).
  writeFile(dir / ("seed_" + std::to_string(n++)), std::string("\0\0\x09\0", 4));
  writeFile(dir / ("seed_" + std::to_string(n++)), std::string("\x20\x20\x09\0\x80\x40", 6));
  writeFile(dir / ("seed_" + std::to_string(n++)), std::string("\xff\x40\x08\0\x10", 5));
}

/// A small map of 7 frames of 3 scenes (a revisit, poses, a label), with few features per frame.
/// (On the heap: a pipeline is neither copied nor moved; its place index owns a thread.)
std::unique_ptr<Pipeline> smallMap()
{
  Params params = fuzz::smallImageParams(0);
  params.features.max_features = 40;
  params.map.min_features = 10;
  params.map.max_member_features = 2;
  auto built = std::make_unique<Pipeline>(params);
  Pipeline& pipeline = *built;
  const int scenes[] = { 0, 0, 1, 1, 2, 0, 0 };
  for (int i = 0; i < 7; ++i)
  {
    const cv::Mat image = strip(scenes[i], 128, 64, 3 * i);
    const Pose2D pose{ 1.5 * i, 0.25 * i, 0.1 * i };
    const FrameResult r = pipeline.process(FrameInput{ image, 100.0 + 0.2 * i, i, pose });
    if (!r.accepted)
      throw std::runtime_error("seed frame rejected: " + r.error);
  }
  pipeline.setLabel(pipeline.snapshot().nodes.front().id, "kitchen");
  return built;
}

void mapSeeds(const fs::path& json_dir, const fs::path& db_dir)
{
  const std::unique_ptr<Pipeline> built = smallMap();
  const Pipeline& map = *built;
  const Pipeline empty(fuzz::smallImageParams(0));
  writeFile(json_dir / "seed_map", mapToJson(map.snapshot()));
  writeFile(json_dir / "seed_empty", mapToJson(empty.snapshot()));
  writeFile(json_dir / "seed_minimal",
            R"({"format": "omni_topo_slam/map", "version": 1,
 "nodes":  [{"id": 0, "representative": 7, "members": [0, 1, 2, 7], "min_similarity": 0.31}],
 "edges":  [],
 "frames": [{"frame": 0, "stamp": 1290000000.2, "node": 0}, {"frame": 1, "stamp": 1290000000.4, "node": 0},
            {"frame": 2, "stamp": 1290000000.6, "node": 0}, {"frame": 7, "stamp": 1290000001.6, "node": 0}]})");

  for (const auto& [name, pipeline] : { std::pair<const char*, const Pipeline*>{ "seed_map", &map },
                                        std::pair<const char*, const Pipeline*>{ "seed_empty", &empty } })
  {
    const fs::path db = db_dir / (std::string(name) + ".db");
    saveMapFile(pipeline->state(), db.string());
    shrinkPages(db);
    fs::rename(db, db_dir / name);  // no extension: libFuzzer names its own finds by hash
  }
}

/// A raw message of `image` (8UC1, 16UC1, 8UC3 or 8UC4) as `encoding`, rows padded by `padding` bytes.
sensor_msgs::Image rawMessage(const cv::Mat& image, const std::string& encoding, int padding = 0,
                              bool big_endian = false)
{
  sensor_msgs::Image msg;
  msg.encoding = encoding;
  msg.width = static_cast<std::uint32_t>(image.cols);
  msg.height = static_cast<std::uint32_t>(image.rows);
  const std::size_t row = image.cols * image.elemSize();
  msg.step = static_cast<std::uint32_t>(row + padding);
  msg.is_bigendian = big_endian ? 1 : 0;
  msg.data.assign(static_cast<std::size_t>(msg.step) * image.rows, 0xa5);
  for (int y = 0; y < image.rows; ++y)
    std::memcpy(&msg.data[static_cast<std::size_t>(y) * msg.step], image.ptr(y), row);
  if (big_endian && image.elemSize1() == 2)
  {
    for (int y = 0; y < image.rows; ++y)
      for (std::size_t x = 0; x + 1 < row; x += 2)
        std::swap(msg.data[y * msg.step + x], msg.data[y * msg.step + x + 1]);
  }
  return msg;
}

void rosImageSeeds(const fs::path& dir)
{
  int n = 0;
  const auto seed = [&](const std::string& bytes) { writeFile(dir / ("seed_" + std::to_string(n++)), bytes); };
  const auto raw = [&](const sensor_msgs::Image& msg, unsigned flags = 0) { seed(fuzz::bytesFromMessage(msg, flags)); };
  const cv::Mat bgr = strip(0, 96, 64);
  cv::Mat rgb, grey, bgra, rgba, grey16;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  cv::cvtColor(strip(1, 80, 64), grey, cv::COLOR_BGR2GRAY);
  cv::cvtColor(strip(2, 64, 64), bgra, cv::COLOR_BGR2BGRA);
  cv::cvtColor(strip(2, 64, 64), rgba, cv::COLOR_BGR2RGBA);
  grey.convertTo(grey16, CV_16U, 257.0);

  // Accepted by the conversion (and all but the last by the pipeline).
  raw(rawMessage(bgr, "bgr8"));
  raw(rawMessage(rgb, "rgb8", 5), 2);
  raw(rawMessage(grey, "mono8"), 4);
  raw(rawMessage(grey16, "mono16"));
  raw(rawMessage(grey16, "mono16", 2, true));
  raw(rawMessage(bgra, "bgra8"));
  raw(rawMessage(rgba, "rgba8", 3), 8);
  raw(rawMessage(bgr(cv::Rect(0, 0, 8, 8)).clone(), "bgr8"));
  // Refused: truncated data, a step shorter than a row, zero sizes, encodings not taken.
  sensor_msgs::Image msg = rawMessage(bgr, "bgr8");
  msg.data.pop_back();
  raw(msg);
  msg = rawMessage(grey, "mono8");
  msg.step -= 1;
  raw(msg);
  msg = rawMessage(grey, "mono8");
  msg.width = 0;
  raw(msg);
  msg = rawMessage(grey, "32FC1");
  raw(msg);
  msg = rawMessage(grey, "yuv420p_custom");
  raw(msg);
  msg = rawMessage(grey(cv::Rect(0, 0, 4, 4)).clone(), "mono8");
  msg.width = 100000;
  msg.height = 100000;
  msg.step = 100000;
  raw(msg);

  // Compressed: every format this OpenCV writes (the node decodes whatever the data is).
  const auto packed = [&](const cv::Mat& image, const char* extension, const std::string& format) {
    sensor_msgs::CompressedImage c;
    c.format = format;
    try
    {
      if (!cv::imencode(extension, image, c.data))
        return;
    }
    catch (const cv::Exception&)
    {
      return;  // not built into this OpenCV
    }
    seed(fuzz::bytesFromMessage(c, 0));
  };
  packed(bgr, ".png", "png");
  packed(grey, ".png", "png");
  packed(grey16, ".png", "png");
  packed(bgra, ".png", "png");
  packed(bgr, ".jpg", "jpeg");
  packed(grey, ".jpg", "jpeg");
  packed(bgr, ".bmp", "bmp");
  packed(bgr, ".tiff", "tiff");
  packed(grey16, ".tiff", "tiff");
  packed(bgr, ".webp", "webp");
  packed(bgr, ".ppm", "ppm");
  packed(grey, ".pgm", "pgm");
  packed(bgr, ".ras", "ras");
  packed(bgr, ".jp2", "jp2");
  cv::Mat bgr_float;
  bgr.convertTo(bgr_float, CV_32F, 1.0 / 255.0);
  packed(bgr_float, ".pfm", "pfm");
  packed(bgr_float, ".hdr", "hdr");
  // Headers declaring far more pixels than the data holds (refused before decoding).
  sensor_msgs::CompressedImage huge;
  huge.format = "jpeg";
  cv::imencode(".jpg", bgr, huge.data);
  for (std::size_t i = 2; i + 8 < huge.data.size(); ++i)
  {
    if (huge.data[i] == 0xff && huge.data[i + 1] == 0xc0)  // SOF0: height, width at +5
    {
      huge.data[i + 5] = huge.data[i + 7] = 0x75;  // 30000 = 0x7530
      huge.data[i + 6] = huge.data[i + 8] = 0x30;
      break;
    }
  }
  seed(fuzz::bytesFromMessage(huge, 0));
  huge.format = "png";
  cv::imencode(".png", bgr, huge.data);
  huge.data[18] = huge.data[22] = 0x4e;  // IHDR: 20000x20000
  huge.data[19] = huge.data[23] = 0x20;
  seed(fuzz::bytesFromMessage(huge, 0));
  sensor_msgs::CompressedImage garbage;
  garbage.format = "jpeg";
  garbage.data = { 0xff, 0xd8, 0xff, 0xe0, 1, 2, 3, 4, 5, 6 };
  seed(fuzz::bytesFromMessage(garbage, 0));
  garbage.data.clear();
  seed(fuzz::bytesFromMessage(garbage, 0));
}
}  // namespace

int main(int argc, char** argv)
{
  if (argc != 2)
  {
    std::cerr << "usage: make_fuzz_seeds OUT_DIR\n";
    return 2;
  }
  fuzz::initialise();
  const fs::path out = argv[1];
  try
  {
    for (const char* target : kTargets)
    {
      fs::remove_all(out / target);
      fs::create_directories(out / target);
    }
    imageSeeds(out / "fuzz_image");
    mapSeeds(out / "fuzz_map_json", out / "fuzz_map_store");
    rosImageSeeds(out / "fuzz_ros_image");
  }
  catch (const std::exception& e)
  {
    std::cerr << "make_fuzz_seeds: " << e.what() << "\n";
    return 1;
  }
  for (const char* target : kTargets)
  {
    std::size_t files = 0, bytes = 0;
    for (const auto& entry : fs::directory_iterator(out / target))
    {
      ++files;
      bytes += entry.file_size();
    }
    std::cout << "make_fuzz_seeds: " << target << ": " << files << " seeds, " << bytes << " bytes\n";
  }
  return 0;
}
