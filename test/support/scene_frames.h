/**
 * @file scene_frames.h
 * @brief Synthetic panoramas for the storage and session tests (test_map_store, test_session,
 * test_thumbnails may use them): a few random "scenes" of coloured shapes; a frame is a scene
 * turned by a few pixels with sensor noise, so frames of one scene share a place. Header-only,
 * included by relative path.
 */
#pragma once

#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "omni_topo_slam/core/params.h"
#include "omni_topo_slam/core/pipeline.h"

namespace omni_topo_slam
{
namespace test_support
{
constexpr int kWidth = 512;
constexpr int kHeight = 155;
constexpr int kShapesPerScene = 70;
constexpr int kNumScenes = 5;
constexpr double kNoiseSigma = 4.0;
/// Scene index of a dark, featureless frame (low confidence).
constexpr int kDark = -1;

inline cv::Mat makeScene(unsigned seed)
{
  cv::RNG rng(seed);
  cv::Mat img(kHeight, kWidth, CV_8UC3);
  rng.fill(img, cv::RNG::UNIFORM, cv::Scalar::all(70), cv::Scalar::all(110));
  cv::GaussianBlur(img, img, cv::Size(7, 7), 0);
  for (int i = 0; i < kShapesPerScene; ++i)
  {
    const int w = rng.uniform(6, 40);
    const int h = rng.uniform(6, 40);
    const cv::Rect r(rng.uniform(0, kWidth - w), rng.uniform(0, kHeight - h), w, h);
    const cv::Scalar colour(rng.uniform(0, 256), rng.uniform(0, 256), rng.uniform(0, 256));
    if (rng.uniform(0, 2) == 0)
      cv::rectangle(img, r, colour, cv::FILLED);
    else
      cv::ellipse(img,
                  cv::RotatedRect(cv::Point2f(r.x + w / 2.f, r.y + h / 2.f), cv::Size2f(w, h), rng.uniform(0.f, 180.f)),
                  colour, cv::FILLED);
  }
  return img;
}

inline const std::vector<cv::Mat>& scenes()
{
  static const std::vector<cv::Mat> all = [] {
    std::vector<cv::Mat> v;
    for (int k = 0; k < kNumScenes; ++k)
      v.push_back(makeScene(100 + static_cast<unsigned>(k)));
    return v;
  }();
  return all;
}

/// Scene `scene` turned by `dx` pixels, with noise seeded by `seed`.
inline cv::Mat view(int scene, int dx, unsigned seed)
{
  if (scene == kDark)
    return cv::Mat(kHeight, kWidth, CV_8UC3, cv::Scalar::all(12));
  const cv::Mat& src = scenes()[static_cast<std::size_t>(scene)];
  const int s = ((dx % kWidth) + kWidth) % kWidth;
  cv::Mat shifted;
  if (s == 0)
    shifted = src.clone();
  else
    cv::hconcat(src.colRange(kWidth - s, kWidth), src.colRange(0, kWidth - s), shifted);
  cv::Mat noise(src.size(), CV_16SC3);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0, kNoiseSigma);
  cv::Mat wide;
  shifted.convertTo(wide, CV_16SC3);
  wide += noise;
  cv::Mat out;
  wide.convertTo(out, CV_8UC3);
  return out;
}

struct Step
{
  int scene;
  int dx;
};

constexpr double kFirstStamp = 100.0;
constexpr double kFramePeriod = 0.2;

inline FrameInput frameInput(const Step& step, FrameIndex frame)
{
  FrameInput in;
  in.image = view(step.scene, step.dx, 1000u + static_cast<unsigned>(frame));
  in.stamp = kFirstStamp + kFramePeriod * static_cast<double>(frame);
  in.frame = frame;
  // Every fifth frame has no pose (no tf): both cases must survive storage.
  if (frame % 5 != 4)
    in.pose = Pose2D{ 0.5 * static_cast<double>(frame), -0.25 * static_cast<double>(frame),
                      0.01 * static_cast<double>(frame) };
  return in;
}

inline Params testParams()
{
  Params p;
  p.features.width = 0;            // small images: features at full resolution
  p.segmentation.enabled = false;  // one region per image (regions are tested on hand-made features)
  p.features.max_features = 150;   // quick matching; still clear places (C of 0.2-0.35 within one)
  p.features.mask_bottom = 0.0;    // the scenes are photos, not a robot's view with ground below
  p.features.equalize_clip = 0.0;  // plain equalisation, as the scenes were designed with
  p.map.max_member_features = 3;   // members are evicted (released) within a few frames
  // Loops close on the first frame that sees them: the evidence streak of a pending jump is not
  // stored, so only then does a restored pipeline decide every next frame as the original.
  p.map.loop_consistency = 1;
  // Nor is a loop closure's audit: none here (a test that needs one sets it).
  p.map.loop_audit_time = 0.0;
  // Exhaustive KD-tree search. Debian's FLANN 1.9.2 shuffles each tree with std::random_device,
  // so two indexes over the same descriptors answer approximate queries differently; only an
  // exhaustive search (checks >= descriptors) makes the original and the restored pipeline
  // comparable frame by frame. One tree: the exhaustive search walks it once.
  p.matching.kdtree_trees = 1;
  p.matching.kdtree_checks = 4096;
  return p;
}

}  // namespace test_support
}  // namespace omni_topo_slam
