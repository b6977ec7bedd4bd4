/**
 * @file photo_mosaics.h
 * @brief Segmentation fixtures shared by test/core/test_jseg.cpp and bench/bench_jseg.cpp:
 * mosaics of real photographic textures (Debian's mate-backgrounds) with known regions, and the
 * boundary precision/recall they are scored with. Header-only: the test and the benchmark
 * include it by relative path.
 */
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace omni_topo_slam
{
namespace test_support
{
/// A texture: a photo of mate-backgrounds resized by `factor` (x mosaic magnification), cut at
/// (x, y). The crops were chosen to be roughly stationary at the size of a mosaic cell.
struct TextureSpec
{
  const char* file;
  double factor;
  int x;
  int y;
};
inline const std::string kPhotoDir = "/usr/share/backgrounds/mate/";
inline const std::vector<TextureSpec> kTextures = {
  { "nature/GreenMeadow.jpg", 0.16, 0, 5 },    // green grass blades
  { "nature/Wood.jpg", 0.2, 0, 150 },          // pale wood grain
  { "abstract/Elephants.jpg", 0.1, 0, 0 },     // blue-white painting
  { "nature/Storm.jpg", 0.3, 30, 20 },         // dark storm clouds
  { "nature/Dune.jpg", 0.3, 0, 180 },          // golden dune grass
  { "nature/FreshFlower.jpg", 0.35, 350, 0 },  // red-orange petals
};
/// Base mosaic size (magnification 1): the default working resolution of a 2048x620 panorama.
inline const cv::Size kBaseSize(512, 155);

/// The textures at magnification m; empty (and `missing` set to the path) if a photo is missing.
inline std::vector<cv::Mat> loadTextures(double m, std::string* missing = nullptr)
{
  std::vector<cv::Mat> loaded;
  for (const TextureSpec& t : kTextures)
  {
    const std::string path = kPhotoDir + t.file;
    cv::Mat photo = cv::imread(path, cv::IMREAD_COLOR);
    if (photo.empty())
    {
      if (missing)
        *missing = path;
      return {};
    }
    cv::resize(photo, photo, cv::Size(), t.factor * m, t.factor * m, cv::INTER_AREA);
    loaded.push_back(photo);
  }
  return loaded;
}

/// A mosaic: planar Voronoi cells (seeds in relative coordinates), cell k filled with texture
/// order[k]; the truth is the cell index.
struct Mosaic
{
  cv::Mat image;
  cv::Mat1i truth;
};

/// The mosaic of `seeds` at magnification m (kBaseSize * m) from textures loaded at m.
inline Mosaic makeMosaic(const std::vector<cv::Point2d>& seeds, const std::vector<int>& order, double m,
                         const std::vector<cv::Mat>& textures)
{
  const cv::Size size(static_cast<int>(kBaseSize.width * m), static_cast<int>(kBaseSize.height * m));
  Mosaic mosaic;
  if (textures.empty())
    return mosaic;
  mosaic.truth.create(size);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
    {
      int best = 0;
      double best_d = 1e300;
      for (std::size_t k = 0; k < seeds.size(); ++k)
      {
        const double dx = x - seeds[k].x * size.width, dy = y - seeds[k].y * size.height;
        if (dx * dx + dy * dy < best_d)
        {
          best_d = dx * dx + dy * dy;
          best = static_cast<int>(k);
        }
      }
      mosaic.truth(y, x) = best;
    }
  mosaic.image.create(size, CV_8UC3);
  for (std::size_t k = 0; k < seeds.size(); ++k)
  {
    const cv::Mat1b mask = mosaic.truth == static_cast<int>(k);
    const cv::Rect box = cv::boundingRect(mask);
    const TextureSpec& spec = kTextures[order[k]];
    const cv::Mat& photo = textures[order[k]];
    const int ox = std::min(static_cast<int>(spec.x * m), photo.cols - 1);
    const int oy = std::min(static_cast<int>(spec.y * m), photo.rows - 1);
    cv::Mat t = photo(cv::Rect(ox, oy, photo.cols - ox, photo.rows - oy));
    // Mirror the crop where it is smaller than the cell.
    while (t.cols < box.width || t.rows < box.height)
      cv::copyMakeBorder(t, t, 0, std::min(t.rows - 1, std::max(0, box.height - t.rows)), 0,
                         std::min(t.cols - 1, std::max(0, box.width - t.cols)), cv::BORDER_REFLECT_101);
    t(cv::Rect(0, 0, box.width, box.height)).copyTo(mosaic.image(box), mask(box));
  }
  return mosaic;
}

/// Three layouts of six cells, each with its own assignment of the six textures (empty if a
/// texture is missing).
inline std::vector<Mosaic> sixCellMosaics(double m, const std::vector<cv::Mat>& textures)
{
  const std::vector<std::vector<cv::Point2d>> layouts = {
    { { 0.12, 0.3 }, { 0.45, 0.25 }, { 0.8, 0.3 }, { 0.25, 0.78 }, { 0.6, 0.75 }, { 0.92, 0.8 } },
    { { 0.08, 0.7 }, { 0.3, 0.3 }, { 0.5, 0.8 }, { 0.7, 0.3 }, { 0.9, 0.6 }, { 0.55, 0.2 } },
    { { 0.1, 0.2 }, { 0.3, 0.75 }, { 0.45, 0.3 }, { 0.65, 0.7 }, { 0.8, 0.25 }, { 0.95, 0.75 } },
  };
  const std::vector<std::vector<int>> orders = { { 0, 1, 2, 3, 4, 5 }, { 3, 5, 0, 4, 1, 2 }, { 4, 2, 5, 1, 0, 3 } };
  std::vector<Mosaic> mosaics;
  if (textures.empty())
    return mosaics;
  for (std::size_t l = 0; l < layouts.size(); ++l)
    mosaics.push_back(makeMosaic(layouts[l], orders[l], m, textures));
  return mosaics;
}

/// The boundary pixels of a label map: where the right (x wraps) or lower neighbour differs.
inline cv::Mat1b boundaries(const cv::Mat1i& labels)
{
  cv::Mat1b mask = cv::Mat1b::zeros(labels.size());
  for (int y = 0; y < labels.rows; ++y)
    for (int x = 0; x < labels.cols; ++x)
    {
      const int l = labels(y, x);
      if (labels(y, (x + 1) % labels.cols) != l || (y + 1 < labels.rows && labels(y + 1, x) != l))
        mask(y, x) = 255;
    }
  return mask;
}

/// Fraction of the set pixels of `a` within `tolerance` px of a set pixel of `b` (x wraps).
inline double fractionNear(const cv::Mat1b& a, const cv::Mat1b& b, double tolerance)
{
  const int pad = static_cast<int>(std::ceil(tolerance)) + 1;
  cv::Mat1b padded;
  cv::copyMakeBorder(b, padded, 0, 0, pad, pad, cv::BORDER_WRAP);
  cv::Mat1f distance;
  cv::distanceTransform(padded == 0, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  long total = 0, near = 0;
  for (int y = 0; y < a.rows; ++y)
    for (int x = 0; x < a.cols; ++x)
      if (a(y, x))
      {
        ++total;
        near += distance(y, x + pad) <= tolerance;
      }
  return total > 0 ? static_cast<double>(near) / total : 1.0;
}

}  // namespace test_support
}  // namespace omni_topo_slam
