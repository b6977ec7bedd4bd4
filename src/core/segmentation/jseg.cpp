/**
 * @file jseg.cpp
 * @brief The JSEG pipeline: resize, quantise, J-images, grow, merge, upsample (see jseg.h).
 */
#include "omni_topo_slam/core/segmentation/jseg.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "omni_topo_slam/core/log.h"
#include "omni_topo_slam/core/segmentation/color_quantizer.h"
#include "omni_topo_slam/core/segmentation/jimage.h"
#include "omni_topo_slam/core/segmentation/region_growing.h"
#include "omni_topo_slam/core/segmentation/region_merge.h"
#include "omni_topo_slam/core/stats.h"

namespace omni_topo_slam
{
namespace
{
QuantizerParams quantizerParams(const JsegParams& p)
{
  QuantizerParams q;
  q.threshold = p.quantize_threshold;
  q.max_classes = p.max_classes;
  q.peer_group_window = p.peer_group_window;
  q.wrap = p.wrap;
  return q;
}

/// J-images (only the scales growing reads), growing and merging; times go into `times`.
RegionMap spatialSegmentation(const cv::Mat1b& class_map, const GrowthParams& growth, double merge_threshold,
                              StageTimes& times)
{
  std::vector<cv::Mat1i> jimages(growth.start_scale);
  {
    StageTimer timer(times, "jimage");
    for (const int s : requiredJImageScales(growth))
      jimages[s - 1] = computeJImageFixed(class_map, jImageStep(s), growth.wrap);
  }
  RegionMap regions;
  {
    StageTimer timer(times, "grow");
    regions = growRegions(jimages, growth);
  }
  StageTimer timer(times, "merge");
  return mergeRegions(regions, class_map, merge_threshold, growth.wrap);
}

}  // namespace

JsegSegmenter::JsegSegmenter(const JsegParams& params) : params_(params)
{
  if (params_.reference_width < 0)
    throw std::invalid_argument(concat("jseg reference_width must be >= 0, got ", params_.reference_width));
  if (!(params_.scale > 0.0 && params_.scale <= 1.0))
    throw std::invalid_argument(concat("jseg scale must be in (0, 1], got ", params_.scale));
  if (params_.num_scales < 0 || params_.num_scales > kMaxJsegScales)
    throw std::invalid_argument(
        concat("jseg num_scales must be in [0, ", kMaxJsegScales, "] (0 = automatic), got ", params_.num_scales));
  if (!(params_.merge_threshold >= 0.0 && params_.merge_threshold <= kMaxMergeThreshold))
    throw std::invalid_argument(
        concat("jseg merge_threshold must be in [0, ", kMaxMergeThreshold, "], got ", params_.merge_threshold));
  // The quantiser checks quantize_threshold, max_classes and peer_group_window.
  ColorQuantizer check(quantizerParams(params_));
  (void)check;
}

double JsegSegmenter::workingScale(const cv::Size& image_size) const
{
  if (params_.reference_width > 0 && image_size.width > params_.reference_width)
    return params_.scale * params_.reference_width / image_size.width;
  return params_.scale;
}

cv::Size JsegSegmenter::workingSize(const cv::Size& image_size) const
{
  // Rounded as cv::resize rounds a size given by factors (cvRound).
  const double scale = workingScale(image_size);
  return cv::Size(std::max(1, cvRound(image_size.width * scale)), std::max(1, cvRound(image_size.height * scale)));
}

GrowthParams JsegSegmenter::growthParams(const cv::Size& working_size) const
{
  GrowthParams growth;
  growth.wrap = params_.wrap;
  // Starting scale: the largest whose region size 64 * 2^(s-1) fits the shorter side.
  const int side = std::min(working_size.width, working_size.height);
  growth.start_scale = 1;
  while (growth.start_scale < kMaxAutoJsegScales && (kJsegRegionSizeScale1 << growth.start_scale) <= side)
    ++growth.start_scale;
  const int requested = params_.num_scales > 0 ? params_.num_scales : kAutoJsegNumScales;
  growth.num_scales = std::min(requested, growth.start_scale);
  // The valley table is for square images of the starting scale's region size; a wider image
  // (a panorama) gets proportionally larger valleys.
  const double region_side = static_cast<double>(kJsegRegionSizeScale1 << (growth.start_scale - 1));
  growth.valley_size_factor = std::max(1.0, static_cast<double>(working_size.area()) / (region_side * region_side));
  return growth;
}

Segmentation JsegSegmenter::segmentClassMap(const cv::Mat1b& class_map) const
{
  Segmentation result;
  if (class_map.empty())
    return result;
  const RegionMap regions =
      spatialSegmentation(class_map, growthParams(class_map.size()), params_.merge_threshold, result.times);
  result.labels = regions.labels;
  result.num_regions = regions.num_regions;
  return result;
}

Segmentation JsegSegmenter::segment(const cv::Mat& image) const
{
  Segmentation result;
  if (image.empty())
  {
    log(LogLevel::Warn, "JSEG: empty image, no segmentation");
    return result;
  }
  cv::Mat bgr;
  switch (image.type())
  {
    case CV_8UC3:
      bgr = image;
      break;
    case CV_8UC1:
      cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
      break;
    case CV_8UC4:
      cv::cvtColor(image, bgr, cv::COLOR_BGRA2BGR);
      break;
    default:
      log(LogLevel::Warn, concat("JSEG: unsupported image type ", image.type(),
                                 " (expected CV_8UC1, CV_8UC3 or CV_8UC4), no segmentation"));
      return result;
  }
  if (!params_.enabled)
  {
    result.labels = cv::Mat1i::zeros(image.size());
    result.num_regions = 1;
    return result;
  }

  cv::Mat working;
  {
    StageTimer timer(result.times, "resize");
    const double scale = workingScale(bgr.size());
    const cv::Size size = workingSize(bgr.size());
    if (size == bgr.size())
      working = bgr;
    else if (size == cv::Size(cvRound(bgr.cols * scale), cvRound(bgr.rows * scale)))
      // By factors, so that OpenCV takes its exact block-average path when 1/scale is an integer.
      cv::resize(bgr, working, cv::Size(), scale, scale, cv::INTER_AREA);
    else
      cv::resize(bgr, working, size, 0.0, 0.0, cv::INTER_AREA);  // tiny images (clamped to 1 px)
  }
  ColorQuantization quantization;
  {
    StageTimer timer(result.times, "quantize");
    quantization = ColorQuantizer(quantizerParams(params_)).quantize(working);
  }
  const RegionMap regions =
      spatialSegmentation(quantization.class_map, growthParams(working.size()), params_.merge_threshold, result.times);
  {
    StageTimer timer(result.times, "upsample");
    if (regions.labels.size() == image.size())
      result.labels = regions.labels;
    else
      cv::resize(regions.labels, result.labels, image.size(), 0.0, 0.0, cv::INTER_NEAREST_EXACT);
  }
  result.num_regions = regions.num_regions;
  return result;
}

}  // namespace omni_topo_slam
