#include "omni_topo_slam/synth/sensor.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <opencv2/imgcodecs.hpp>

namespace omni_topo_slam
{
namespace synth
{
namespace
{
/// Per-column gain of the stitched rig: 1 at each camera's centre, 1 - strength at its seams.
std::vector<float> columnGains(int width, int cameras, double strength)
{
  std::vector<float> gains(static_cast<std::size_t>(width), 1.f);
  if (cameras <= 0 || strength <= 0.0)
    return gains;
  const double span = static_cast<double>(width) / cameras;
  for (int x = 0; x < width; ++x)
  {
    // Columns relative to the image centre (straight ahead), where camera 0 is centred.
    const double rel = (x + 0.5 - 0.5 * width) / span;
    const double e = 2.0 * (rel - std::round(rel));  // -1 .. 1 across one camera
    gains[static_cast<std::size_t>(x)] = static_cast<float>(1.0 - strength * e * e);
  }
  return gains;
}

/// Per-row gain: 1 at the horizon, 1 - strength at the top and bottom rows.
std::vector<float> rowGains(int height, double strength)
{
  std::vector<float> gains(static_cast<std::size_t>(height), 1.f);
  if (strength <= 0.0 || height < 2)
    return gains;
  for (int y = 0; y < height; ++y)
  {
    const double v = (y + 0.5 - 0.5 * height) / (0.5 * height);
    gains[static_cast<std::size_t>(y)] = static_cast<float>(1.0 - strength * v * v);
  }
  return gains;
}
}  // namespace

void applySensorModel(const SensorModel& sensor, cv::Mat& image, std::uint64_t seed)
{
  if (image.type() != CV_8UC3)
    throw std::invalid_argument("applySensorModel: image must be CV_8UC3");
  const bool vignette = (sensor.cameras > 0 && sensor.vignetting > 0.0) || sensor.vertical_vignetting > 0.0;
  if (vignette || sensor.shot_noise > 0.0)
  {
    const std::vector<float> cols = columnGains(image.cols, sensor.cameras, sensor.vignetting);
    const std::vector<float> rows = rowGains(image.rows, sensor.vertical_vignetting);
    cv::Mat noise;
    if (sensor.shot_noise > 0.0)
    {
      cv::RNG rng(seed == 0 ? 1 : seed);
      noise.create(image.rows, image.cols, CV_32FC3);
      rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
    }
    const float shot = static_cast<float>(sensor.shot_noise);
    for (int y = 0; y < image.rows; ++y)
    {
      uchar* px = image.ptr<uchar>(y);
      const float* n = noise.empty() ? nullptr : noise.ptr<float>(y);
      const float row_gain = rows[static_cast<std::size_t>(y)];
      for (int x = 0; x < image.cols; ++x)
      {
        const float gain = row_gain * cols[static_cast<std::size_t>(x)];
        for (int c = 0; c < 3; ++c)
        {
          float v = gain * px[3 * x + c];
          if (n)
            v += shot * std::sqrt(v / 255.f) * n[3 * x + c];
          px[3 * x + c] = cv::saturate_cast<uchar>(v);
        }
      }
    }
  }
  if (sensor.jpeg_quality > 0)
  {
    std::vector<uchar> bytes;
    cv::imencode(".jpg", image, bytes, { cv::IMWRITE_JPEG_QUALITY, std::min(sensor.jpeg_quality, 100) });
    image = cv::imdecode(bytes, cv::IMREAD_COLOR);
  }
}

}  // namespace synth
}  // namespace omni_topo_slam
