/**
 * @file fuzz_image.cpp
 * @brief libFuzzer target: the frame entry path of the core on arbitrary small images.
 *
 * The bytes become an image (fuzz_common.h: size, pixel type, parameters, pixels). A fresh
 * Pipeline checks it (Pipeline::checkImage) and processes it: a rejected image must be rejected
 * by process() with the same reason and leave the map empty; an accepted one goes through
 * segmentation, MSER + SIFT, region grouping and the map, then the same image turned by a few
 * columns is processed against it (matching, GTM, the map's decision) and queried ("where am
 * I"). Besides crashes, sanitizer reports and uncaught exceptions, the target checks that every
 * feature lies in the image and is described, and that a size change is refused.
 */
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "fuzz_common.h"
#include "omni_topo_slam/core/pipeline.h"

using namespace omni_topo_slam;
using omni_topo_slam::fuzz::require;

namespace
{
cv::Mat turned(const cv::Mat& image, int shift)
{
  shift %= image.cols;
  if (shift == 0)
    return image.clone();
  cv::Mat out;
  cv::hconcat(image.colRange(image.cols - shift, image.cols), image.colRange(0, image.cols - shift), out);
  return out;
}

void checkFeatures(const FeatureSet& f, const cv::Size& size, bool wrap)
{
  require(f.descriptors.rows == static_cast<int>(f.size()), "one descriptor per feature");
  require(f.regions.size() == f.size(), "one region per feature");
  require(f.size() == 0 || f.descriptors.cols == 128, "SIFT descriptors have 128 values");
  for (const cv::KeyPoint& kp : f.keypoints)
  {
    require(std::isfinite(kp.pt.x) && std::isfinite(kp.pt.y) && std::isfinite(kp.size), "finite keypoints");
    if (wrap)
      require(kp.pt.x >= 0.f && kp.pt.x < static_cast<float>(size.width), "x in [0, width) on a panorama");
  }
}
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***)
{
  fuzz::initialise();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  const fuzz::FuzzImage in = fuzz::imageFromBytes(data, size);
  const Params params = fuzz::smallImageParams(in.param_flags);
  Pipeline pipeline(params);
  pipeline.setKeepDetails(true);

  const std::optional<std::string> problem = pipeline.checkImage(in.image);
  const FrameResult first = fuzz::processFirst(pipeline, in.image, problem);
  if (problem)
  {
    require(pipeline.map().numPlaces() == 0 && pipeline.map().numFrames() == 0,
            "a rejected frame leaves the map empty");
    return 0;
  }
  require(first.record.new_place && pipeline.map().numPlaces() == 1, "the first frame opens a place");
  checkFeatures(pipeline.lastDetails().features, in.image.size(), params.map.wrap);

  // A turned copy; the query does not touch the details of the last processed frame.
  fuzz::processSecondAndQuery(pipeline, turned(in.image, in.shift), in.image);
  checkFeatures(pipeline.lastDetails().features, in.image.size(), params.map.wrap);

  cv::Mat other_size(in.image.rows, in.image.cols + 1, in.image.type(), cv::Scalar::all(0));
  require(pipeline.checkImage(other_size).has_value(), "a size change is refused");
  return 0;
}
