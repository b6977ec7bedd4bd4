/**
 * @file draw.cpp
 * @brief Region boundaries drawn over an image (see draw.h).
 */
#include "omni_topo_slam/core/segmentation/draw.h"

#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace omni_topo_slam
{
cv::Mat1b boundaryMask(const cv::Mat1i& labels, bool wrap)
{
  cv::Mat1b mask = cv::Mat1b::zeros(labels.size());
  const int width = labels.cols;
  for (int y = 0; y < labels.rows; ++y)
  {
    const int* row = labels.ptr<int>(y);
    const int* below = y + 1 < labels.rows ? labels.ptr<int>(y + 1) : nullptr;
    std::uint8_t* out = mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < width; ++x)
    {
      const bool right_differs = x + 1 < width ? row[x + 1] != row[x] : (wrap && width > 1 && row[0] != row[x]);
      if (right_differs || (below && below[x] != row[x]))
        out[x] = 255;
    }
  }
  return mask;
}

cv::Mat drawSegmentation(const cv::Mat& image, const cv::Mat1i& labels, const cv::Scalar& colour, int thickness,
                         bool wrap)
{
  if (image.size() != labels.size())
    throw std::invalid_argument("drawSegmentation: image and labels differ in size");
  if (thickness < 1)
    throw std::invalid_argument("drawSegmentation: thickness must be >= 1");
  cv::Mat canvas;
  switch (image.type())
  {
    case CV_8UC1:
      cv::cvtColor(image, canvas, cv::COLOR_GRAY2BGR);
      break;
    case CV_8UC3:
      canvas = image.clone();
      break;
    case CV_8UC4:
      cv::cvtColor(image, canvas, cv::COLOR_BGRA2BGR);
      break;
    default:
      throw std::invalid_argument("drawSegmentation: image must be CV_8UC1, CV_8UC3 or CV_8UC4");
  }
  cv::Mat1b mask = boundaryMask(labels, wrap);
  if (thickness > 1)
    cv::dilate(mask, mask, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(thickness, thickness)));
  canvas.setTo(colour, mask);
  return canvas;
}

}  // namespace omni_topo_slam
