// The whole per-frame method on photographic "panoramas": revisits, new places, queries, bad input.
#include <malloc.h>

#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "omni_topo_slam/core/pipeline.h"

using namespace omni_topo_slam;

namespace
{
const char* const kPhotos[] = { "/usr/share/backgrounds/mate/nature/Dune.jpg",
                                "/usr/share/backgrounds/mate/nature/Garden.jpg",
                                "/usr/share/backgrounds/mate/nature/LadyBird.jpg" };

/// A 1024x309 strip of photo `k`, starting `offset` columns in (a small robot motion).
cv::Mat strip(int k, int offset = 0)
{
  cv::Mat photo = cv::imread(kPhotos[k], cv::IMREAD_COLOR);
  if (photo.empty())
  {
    ADD_FAILURE() << "missing " << kPhotos[k] << " (Debian package mate-backgrounds)";
    return cv::Mat(309, 1024, CV_8UC3, cv::Scalar::all(0));
  }
  cv::Mat resized;
  cv::resize(photo, resized, cv::Size(1100, 1100 * photo.rows / photo.cols), 0, 0, cv::INTER_AREA);
  return resized(cv::Rect(offset, (resized.rows - 309) / 2, 1024, 309)).clone();
}

cv::Mat rotated(const cv::Mat& image, int shift)
{
  cv::Mat out;
  cv::hconcat(image.colRange(image.cols - shift, image.cols), image.colRange(0, image.cols - shift), out);
  return out;
}

Params testParams()
{
  Params p;
  p.segmentation.enabled = false;  // this test is about matching and mapping
  p.map.loop_consistency = 1;      // a loop closes on the first frame that sees it (see below)
  return p;
}

FrameResult feed(Pipeline& pipeline, const cv::Mat& image, FrameIndex frame)
{
  return pipeline.process(FrameInput{ image, 10.0 + 0.2 * static_cast<double>(frame), frame, std::nullopt });
}
}  // namespace

TEST(Pipeline, RevisitJoinsPlaceAndNewSceneOpensOne)
{
  Pipeline pipeline(testParams());
  const auto a0 = feed(pipeline, strip(0, 0), 0);
  ASSERT_TRUE(a0.accepted) << a0.error;
  EXPECT_TRUE(a0.record.new_place);
  const auto a1 = feed(pipeline, strip(0, 20), 1);
  EXPECT_EQ(a1.record.node, a0.record.node) << "similarity " << a1.record.similarity;
  EXPECT_GT(a1.num_inliers, 20);
  const auto b = feed(pipeline, strip(1, 0), 2);
  EXPECT_TRUE(b.record.new_place) << "similarity " << b.record.similarity;
  // Back at the first scene, turned by 90 degrees (a quarter circular shift): a loop closure.
  const auto a2 = feed(pipeline, rotated(strip(0, 10), 256), 3);
  EXPECT_EQ(a2.record.node, a0.record.node) << "similarity " << a2.record.similarity;
  EXPECT_TRUE(a2.record.loop_closure);
  EXPECT_EQ(pipeline.map().numPlaces(), 2u);
  EXPECT_EQ(pipeline.map().edges().size(), 1u);
  // Every stage is timed.
  for (const char* stage : { "mser", "descriptors", "matching" })
    EXPECT_GT(a2.times.get(stage), 0.0) << stage;
}

TEST(Pipeline, QueryRanksPlacesWithoutChangingTheMap)
{
  Pipeline pipeline(testParams());
  feed(pipeline, strip(0), 0);
  feed(pipeline, strip(1), 1);
  feed(pipeline, strip(2), 2);
  ASSERT_EQ(pipeline.map().numPlaces(), 3u);
  const auto frames_before = pipeline.map().numFrames();
  const QueryResult q = pipeline.query(strip(1, 30), 5);
  ASSERT_TRUE(q.ok) << q.error;
  ASSERT_FALSE(q.ranked.empty());
  EXPECT_EQ(q.ranked.front().place, pipeline.map().frames()[1].node);
  EXPECT_EQ(pipeline.map().numFrames(), frames_before);
}

TEST(Pipeline, MalformedFramesAreRejectedAndMapUntouched)
{
  Pipeline pipeline(testParams());
  feed(pipeline, strip(0), 0);
  const auto snapshot_frames = pipeline.map().numFrames();
  EXPECT_FALSE(feed(pipeline, cv::Mat(), 1).accepted);
  EXPECT_FALSE(feed(pipeline, cv::Mat(309, 1024, CV_32FC1, cv::Scalar(0.5)), 2).accepted);
  const auto resized = feed(pipeline, cv::Mat(200, 640, CV_8UC3, cv::Scalar::all(0)), 3);
  EXPECT_FALSE(resized.accepted);
  EXPECT_NE(resized.error.find("size"), std::string::npos) << resized.error;
  EXPECT_EQ(pipeline.map().numFrames(), snapshot_frames);
  EXPECT_EQ(pipeline.map().numPlaces(), 1u);
}

TEST(Pipeline, DarkFrameStaysInCurrentPlaceAsLowConfidence)
{
  Pipeline pipeline(testParams());
  const auto a = feed(pipeline, strip(0), 0);
  cv::Mat dark(309, 1024, CV_8UC3, cv::Scalar::all(3));
  const auto d = feed(pipeline, dark, 1);
  ASSERT_TRUE(d.accepted);
  EXPECT_TRUE(d.record.low_confidence);
  EXPECT_FALSE(d.record.new_place);
  EXPECT_EQ(d.record.node, a.record.node);
}

TEST(Pipeline, IndexedCandidatesGiveTheSameDecisionsAsExhaustiveComparison)
{
  Params ranked = testParams();
  Params exhaustive = testParams();
  exhaustive.map.max_candidates = 0;
  Pipeline a(ranked), b(exhaustive);
  const int order[][2] = { { 0, 0 }, { 0, 15 }, { 1, 0 }, { 1, 20 }, { 2, 0 }, { 0, 30 }, { 2, 25 }, { 1, 40 } };
  FrameIndex i = 0;
  for (const auto& [photo, offset] : order)
  {
    const cv::Mat image = strip(photo, offset);
    const auto ra = feed(a, image, i);
    const auto rb = feed(b, image, i);
    EXPECT_EQ(ra.record.node, rb.record.node) << "frame " << i;
    EXPECT_EQ(ra.record.new_place, rb.record.new_place) << "frame " << i;
    ++i;
  }
}

TEST(Pipeline, PanoramaWrapSwitchesTheSegmentationSeamToo)
{
  // A band of one photo texture in a frame of another, turned half a revolution so that the band
  // crosses the seam: with the circular geometry its two halves are one region, without it two.
  cv::Mat scene = strip(0);
  strip(1).colRange(362, 662).copyTo(scene.colRange(362, 662));
  const cv::Mat image = rotated(scene, 512);
  const auto labelsWith = [&](bool wrap) {
    Params p;
    p.map.wrap = wrap;
    StageTimes t;
    return Pipeline(p).extract(image, t).labels;
  };
  const cv::Mat1i wrapped = labelsWith(true);
  const cv::Mat1i cut = labelsWith(false);
  ASSERT_FALSE(wrapped.empty());
  ASSERT_FALSE(cut.empty());
  const int y = wrapped.rows / 2;
  EXPECT_EQ(wrapped(y, 0), wrapped(y, wrapped.cols - 1));
  EXPECT_NE(cut(y, 0), cut(y, cut.cols - 1));
}

// The soak run grew by ~1.4 KB per frame once the map stopped growing; heaptrack put half of it
// in OpenCV's thread-local data: the segmentation and the candidate ranking ran on a new
// std::async thread per frame, and OpenCV keeps the thread-local data of every thread that called
// cv::parallel_for_ (cv::resize, cv::cvtColor) until the process exits (opencv/opencv#23252).
// The same frame again and again joins the one place without changing anything, so once the
// frame records have room (capacity 256 after 130 frames), 120 more frames may add no heap.
TEST(Pipeline, RepeatedFramesLeaveNoHeapBehind)
{
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "mallinfo2 does not see AddressSanitizer's heap";
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
  GTEST_SKIP() << "mallinfo2 does not see AddressSanitizer's heap";
#endif
#endif
  Params p;
  p.features.width = 0;  // features on the 256x96 frame itself: a few ms per frame
  Pipeline pipeline(p);
  cv::Mat image;
  cv::resize(strip(0), image, cv::Size(256, 96), 0, 0, cv::INTER_AREA);
  const auto heapInUse = [] {
    const struct mallinfo2 info = mallinfo2();
    return static_cast<double>(info.uordblks + info.hblkhd);
  };
  FrameIndex frame = 0;
  for (; frame < 130; ++frame)
    ASSERT_TRUE(feed(pipeline, image, frame).accepted);
  const double before = heapInUse();
  for (; frame < 250; ++frame)
    ASSERT_TRUE(feed(pipeline, image, frame).accepted);
  const double per_frame = (heapInUse() - before) / 120.0;
  EXPECT_EQ(pipeline.map().numPlaces(), 1u);
  EXPECT_LT(per_frame, 64.0) << "bytes of heap left per frame";
}

// join_threshold tuned between frames (what ~set_parameters does on the node): the next frame
// is decided with it; a value the registry refuses changes nothing, and neither does panorama_wrap.
TEST(Pipeline, MapParamsChangeBetweenFramesAndRefusedValuesChangeNothing)
{
  Pipeline pipeline(testParams());
  ASSERT_TRUE(feed(pipeline, strip(0, 0), 0).accepted);
  const auto a1 = feed(pipeline, strip(0, 20), 1);
  ASSERT_FALSE(a1.record.new_place) << "similarity " << a1.record.similarity;
  ASSERT_LT(a1.record.similarity, 1.0);

  MapParams map = pipeline.params().map;
  map.join_threshold = 1.0;  // no frame of another pose is that similar
  pipeline.setMapParams(map);
  EXPECT_EQ(pipeline.params().map.join_threshold, 1.0);
  EXPECT_EQ(pipeline.map().params().join_threshold, 1.0);
  const auto a2 = feed(pipeline, strip(0, 10), 2);
  EXPECT_TRUE(a2.record.new_place) << "similarity " << a2.record.similarity;

  MapParams bad = map;
  bad.join_threshold = -0.1;
  EXPECT_THROW(pipeline.setMapParams(bad), std::invalid_argument);
  bad = map;
  bad.wrap = !map.wrap;
  bad.join_threshold = 0.12;
  try
  {
    pipeline.setMapParams(bad);
    ADD_FAILURE() << "panorama_wrap changed on a running pipeline";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("panorama_wrap"), std::string::npos) << e.what();
  }
  EXPECT_EQ(pipeline.params().map.join_threshold, 1.0);
  EXPECT_EQ(pipeline.map().params().join_threshold, 1.0);
  EXPECT_EQ(pipeline.params().map.wrap, map.wrap);
}
