/**
 * @file test_thumbnails.cpp
 * @brief Thumbnails in the map database: every kept member (so every representative) keeps the
 * picture it was committed with, a released member loses it with its features, whole rewrites
 * and catch-ups keep and add them, and files without the table still load.
 */
#include <gtest/gtest.h>

#include <filesystem>
#include <set>
#include <stdexcept>

#include <sqlite3.h>
#include <unistd.h>

#include <opencv2/imgproc.hpp>

#include "../support/raw_sql.h"
#include "../support/temp_folder.h"
#include "omni_topo_slam/core/session.h"
#include "omni_topo_slam/core/storage/map_store.h"

namespace omni_topo_slam
{
namespace
{
namespace fs = std::filesystem;
using test_support::rawSql;
using test_support::TempFolder;

constexpr int kWidth = 512;
constexpr int kHeight = 155;

cv::Mat scene(unsigned seed, int dx)
{
  cv::RNG rng(seed);
  cv::Mat img(kHeight, kWidth, CV_8UC3);
  rng.fill(img, cv::RNG::UNIFORM, cv::Scalar::all(70), cv::Scalar::all(110));
  cv::GaussianBlur(img, img, cv::Size(7, 7), 0);
  for (int i = 0; i < 70; ++i)
  {
    const int w = rng.uniform(6, 40);
    const int h = rng.uniform(6, 40);
    const cv::Rect r(rng.uniform(0, kWidth - w), rng.uniform(0, kHeight - h), w, h);
    cv::rectangle(img, r, cv::Scalar(rng.uniform(0, 256), rng.uniform(0, 256), rng.uniform(0, 256)), cv::FILLED);
  }
  cv::Mat shifted;
  cv::hconcat(img.colRange(kWidth - dx, kWidth), img.colRange(0, kWidth - dx), shifted);
  return shifted;
}

Params testParams()
{
  Params p;
  p.features.width = 0;
  p.segmentation.enabled = false;
  p.features.max_features = 150;
  p.features.mask_bottom = 0.0;
  p.features.equalize_clip = 0.0;
  p.map.max_member_features = 3;  // members are released within a few frames
  return p;
}

/// A picture's stand-in: bytes that name the frame (the store keeps bytes, it decodes nothing).
std::vector<unsigned char> pictureOf(FrameIndex frame)
{
  return { 0xFF, 0xD8, static_cast<unsigned char>(frame), static_cast<unsigned char>(frame >> 8), 0xFF, 0xD9 };
}

/// Two scenes of eight frames each, turned a little from frame to frame.
std::vector<FrameInput> frames()
{
  std::vector<FrameInput> out;
  for (int k = 0; k < 16; ++k)
  {
    FrameInput in;
    in.image = scene(k < 8 ? 11u : 12u, 1 + 3 * (k % 8));
    in.stamp = 10.0 + 0.2 * k;
    in.frame = k;
    out.push_back(in);
  }
  return out;
}

std::set<FrameIndex> keptFrames(const Pipeline& pipeline)
{
  std::set<FrameIndex> kept;
  for (const auto& entry : pipeline.features())
    kept.insert(entry.first);
  return kept;
}
}  // namespace

TEST(Thumbnails, EveryKeptMemberKeepsItsPictureAndAReleasedOneLosesIt)
{
  TempFolder dir;
  Pipeline pipeline(testParams());
  MapStore store(dir / "map.db", false, pipeline.params().matching);
  std::set<FrameIndex> released;
  for (const FrameInput& in : frames())
  {
    const FrameResult r = pipeline.process(in);
    ASSERT_TRUE(r.accepted) << r.error;
    const auto picture = pictureOf(in.frame);
    store.commitFrame(pipeline.changeOf(r), &picture);
    released.insert(r.decision.released.begin(), r.decision.released.end());
  }
  ASSERT_FALSE(released.empty()) << "no member was released: the test does not test release";
  const std::set<FrameIndex> kept = keptFrames(pipeline);
  for (FrameIndex f = 0; f < 16; ++f)
  {
    const auto stored = store.thumbnail(f);
    if (kept.count(f))
    {
      ASSERT_TRUE(stored) << "kept frame " << f;
      EXPECT_EQ(*stored, pictureOf(f));
    }
    else
    {
      EXPECT_FALSE(stored) << "frame " << f << " is not kept";
    }
  }
  for (const auto& entry : pipeline.map().places())
    EXPECT_TRUE(store.thumbnail(entry.second.record.representative)) << "place " << entry.first;
  EXPECT_EQ(store.thumbnails().size(), kept.size());
}

TEST(Thumbnails, AWholeRewriteKeepsStoredPicturesAndAddsGivenOnes)
{
  TempFolder dir;
  Pipeline pipeline(testParams());
  Thumbnails given;
  {
    MapStore store(dir / "live.db", false, pipeline.params().matching);
    for (const FrameInput& in : frames())
    {
      const FrameResult r = pipeline.process(in);
      ASSERT_TRUE(r.accepted);
      // Pictures for the first scene only; the second scene's come with the rewrite.
      const auto picture = pictureOf(in.frame);
      store.commitFrame(pipeline.changeOf(r), in.frame < 8 ? &picture : nullptr);
      if (in.frame >= 8)
        given[in.frame] = picture;
    }
    store.writeAll(pipeline.state(), &given);
    const std::set<FrameIndex> kept = keptFrames(pipeline);
    for (FrameIndex f : kept)
      EXPECT_EQ(store.thumbnail(f), std::optional<std::vector<unsigned char>>(pictureOf(f))) << "frame " << f;
  }
  // A copy saved from memory with the pictures holds the same ones.
  Thumbnails all;
  for (FrameIndex f : keptFrames(pipeline))
    all[f] = pictureOf(f);
  all[999] = pictureOf(999);  // not a kept member: not stored
  saveMapFile(pipeline.state(), dir / "copy.db", &all);
  MapStore copy(dir / "copy.db", true, pipeline.params().matching);
  all.erase(999);
  EXPECT_EQ(copy.thumbnails(), all);
}

TEST(Thumbnails, ACatchUpStoresThePicturesItIsGiven)
{
  TempFolder dir;
  Pipeline pipeline(testParams());
  MapStore store(dir / "map.db", false, pipeline.params().matching);
  Thumbnails missed;
  const auto inputs = frames();
  for (std::size_t k = 0; k < inputs.size(); ++k)
  {
    const FrameResult r = pipeline.process(inputs[k]);
    ASSERT_TRUE(r.accepted);
    if (k < 4)
    {
      const auto picture = pictureOf(inputs[k].frame);
      store.commitFrame(pipeline.changeOf(r), &picture);
    }
    else
    {
      missed[inputs[k].frame] = pictureOf(inputs[k].frame);  // as if the disk were full
    }
  }
  store.catchUp(pipeline.state(), &missed);
  for (FrameIndex f : keptFrames(pipeline))
    EXPECT_EQ(store.thumbnail(f), std::optional<std::vector<unsigned char>>(pictureOf(f))) << "frame " << f;
}

TEST(Thumbnails, AFileWithoutTheTableLoadsWithNoPicturesAndGetsTheTableWhenWritten)
{
  TempFolder dir;
  const std::string path = dir / "old.db";
  Pipeline pipeline(testParams());
  {
    MapStore store(path, false, pipeline.params().matching);
    for (const FrameInput& in : frames())
    {
      const FrameResult r = pipeline.process(in);
      ASSERT_TRUE(r.accepted);
      store.commitFrame(pipeline.changeOf(r));
    }
  }
  // As a file of a build before thumbnails.
  rawSql(path, "DROP TABLE thumbnails", SQLITE_OPEN_READWRITE);
  {
    MapStore old(path, true, pipeline.params().matching);
    EXPECT_TRUE(old.thumbnails().empty());
    EXPECT_FALSE(old.thumbnail(0));
    Pipeline loaded(testParams());
    restoreFrom(old, loaded);
    EXPECT_EQ(loaded.map().numFrames(), pipeline.map().numFrames());
  }
  {
    Pipeline continued(testParams());
    MapStore store(path, false, continued.params().matching);
    restoreFrom(store, continued);
    continued.startSession();
    // A scene of its own: a new place, whose representative is this frame.
    FrameInput in;
    in.image = scene(13u, 1);
    in.frame = 100;
    in.stamp = 100.0;
    const FrameResult r = continued.process(in);
    ASSERT_TRUE(r.accepted);
    ASSERT_TRUE(r.decision.new_place);
    const auto picture = pictureOf(100);
    store.commitFrame(continued.changeOf(r), &picture);
    EXPECT_EQ(store.thumbnail(100), std::optional<std::vector<unsigned char>>(picture));
  }
  EXPECT_EQ(rawSql(path, "SELECT COUNT(*) FROM sqlite_master WHERE name = 'thumbnails'").at(0).at(0), "1");
}

}  // namespace omni_topo_slam
