/**
 * @file texture.h
 * @brief Textures of the synthetic worlds: a mip-mapped image with a metric size, sampled
 * bilinearly, and the library of photographs the textures are made from.
 *
 * A texture is addressed in metres: (u, v) = (0, 0) is the top-left corner of the image, u grows
 * to the right and v downwards, and `pxPerMetre()` texels cover one metre on level 0. Level L of
 * the pyramid is level 0 low-pass filtered and halved L times (cv::pyrDown); the renderer picks
 * the level whose texel matches the pixel footprint, which is what keeps distant facades from
 * shimmering. Textures may repeat (wrap) in u and/or v; otherwise coordinates are clamped.
 */
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace omni_topo_slam
{
namespace synth
{
/** @brief A mip-mapped BGR texture (optionally with a binary alpha mask) of known metric size. */
class Texture
{
public:
  Texture() = default;

  /**
   * @brief Builds the pyramid.
   * @param image CV_8UC3 (BGR) or CV_8UC4 (BGRA: texels with alpha < 128 are transparent).
   * @param px_per_metre texels per metre on level 0 (> 0).
   * @param wrap_u repeat in u instead of clamping; @param wrap_v likewise in v.
   * @throws std::invalid_argument for an empty image, a wrong type or px_per_metre <= 0.
   */
  Texture(const cv::Mat& image, double px_per_metre, bool wrap_u, bool wrap_v);

  bool empty() const { return levels_.empty(); }
  int levels() const { return static_cast<int>(levels_.size()); }
  double pxPerMetre() const { return px_per_metre_; }
  double widthMetres() const { return width_m_; }
  double heightMetres() const { return height_m_; }
  bool hasAlpha() const { return !alpha_.empty(); }
  const cv::Mat& level(int l) const { return levels_[static_cast<std::size_t>(l)]; }

  /** @brief Pyramid level whose texel best matches a footprint of `metres_per_pixel`. */
  int levelFor(double metres_per_pixel) const
  {
    const double texels = metres_per_pixel * px_per_metre_;
    if (!(texels > 1.0))
      return 0;
    const int l = static_cast<int>(std::lround(std::log2(texels)));
    return l < levels() ? l : levels() - 1;
  }

  /** @brief Bilinear BGR sample (0..255 floats) at (u, v) metres on pyramid level `l`. */
  cv::Vec3f sample(double u_m, double v_m, int l) const
  {
    const std::size_t li = static_cast<std::size_t>(l);
    const cv::Mat& img = levels_[li];
    const double fx = u_m * scale_x_[li] - 0.5;
    const double fy = v_m * scale_y_[li] - 0.5;
    const double x0f = std::floor(fx);
    const double y0f = std::floor(fy);
    const float ax = static_cast<float>(fx - x0f);
    const float ay = static_cast<float>(fy - y0f);
    const int x0 = wrapOrClamp(static_cast<long>(x0f), img.cols, wrap_u_);
    const int x1 = next(x0, img.cols, wrap_u_);
    const int y0 = wrapOrClamp(static_cast<long>(y0f), img.rows, wrap_v_);
    const int y1 = next(y0, img.rows, wrap_v_);
    const uchar* r0 = img.ptr<uchar>(y0);
    const uchar* r1 = img.ptr<uchar>(y1);
    cv::Vec3f out;
    for (int c = 0; c < 3; ++c)
    {
      const float top = r0[3 * x0 + c] + ax * (r0[3 * x1 + c] - r0[3 * x0 + c]);
      const float bottom = r1[3 * x0 + c] + ax * (r1[3 * x1 + c] - r1[3 * x0 + c]);
      out[c] = top + ay * (bottom - top);
    }
    return out;
  }

  /** @brief Whether the texel of level 0 at (u, v) metres is opaque (always true without alpha). */
  bool opaque(double u_m, double v_m) const
  {
    if (alpha_.empty())
      return true;
    const int x = wrapOrClamp(static_cast<long>(std::floor(u_m * px_per_metre_)), alpha_.cols, wrap_u_);
    const int y = wrapOrClamp(static_cast<long>(std::floor(v_m * px_per_metre_)), alpha_.rows, wrap_v_);
    return alpha_.at<uchar>(y, x) != 0;
  }

private:
  /// The texel after i (i already wrapped or clamped), wrapping or clamping.
  static int next(int i, int n, bool wrap)
  {
    if (i + 1 < n)
      return i + 1;
    return wrap ? 0 : n - 1;
  }
  static int wrapOrClamp(long i, int n, bool wrap)
  {
    if (wrap)
    {
      long m = i % n;
      return static_cast<int>(m < 0 ? m + n : m);
    }
    return static_cast<int>(i < 0 ? 0 : (i >= n ? n - 1 : i));
  }

  std::vector<cv::Mat> levels_;  ///< CV_8UC3, level 0 first
  std::vector<double> scale_x_;  ///< texels per metre along u, per level
  std::vector<double> scale_y_;  ///< texels per metre along v, per level
  cv::Mat alpha_;                ///< CV_8U 0/1 on level 0, empty if opaque
  double px_per_metre_ = 1.0;
  double width_m_ = 1.0;
  double height_m_ = 1.0;
  bool wrap_u_ = false;
  bool wrap_v_ = false;
};

/**
 * @brief Where a world's photographs come from by default: files that a Debian package installs.
 */
struct PhotoPackage
{
  std::string package;             ///< the Debian package, named when its photos are missing
  std::string dir;                 ///< the folder it installs them in
  std::vector<std::string> files;  ///< the files used (names in dir); empty: every photo under dir
};

/**
 * @brief The photographs the worlds are textured with: a folder of photographs, or the files of
 * a Debian package (mate-backgrounds for campus and corridors, lomiri-wallpapers-16.04 for the
 * museum; see worldPhotos() in world.h).
 *
 * From a folder, every JPEG under it (recursively) is a candidate; PNGs are used only when there
 * is no JPEG (in mate-backgrounds the PNGs are abstract renderings, the JPEGs photographs). Files
 * are taken in sorted path order, so the set is deterministic. A photo is requested by the stem
 * of its file name (e.g. "Wood"); when that file is absent (another directory), a stand-in is
 * chosen deterministically from the stem, so any folder of photographs works.
 */
class PhotoLibrary
{
public:
  /**
   * @param dir the folder to scan.
   * @param reduction decode at 1/reduction of full size: 1, 2, 4 or 8 (faster, less memory).
   * @throws std::invalid_argument naming `texture_dir` when the folder is missing or holds no
   * readable image; for a bad `reduction`.
   */
  PhotoLibrary(const std::string& dir, int reduction);

  /**
   * @brief A package's photographs: its listed files (all must be there), or with no list every
   * photo under its folder, as above.
   * @throws std::invalid_argument naming `texture_dir` and the package when a file or the folder
   * is missing; for a bad `reduction`.
   */
  PhotoLibrary(const PhotoPackage& package, int reduction);

  /** @brief The photo with this file stem, or its deterministic stand-in (CV_8UC3). */
  const cv::Mat& get(const std::string& stem) const;
  /** @brief Whether a file with this stem was found (no stand-in needed). */
  bool has(const std::string& stem) const;
  std::size_t size() const { return photos_.size(); }
  const std::string& directory() const { return dir_; }

private:
  std::string dir_;
  std::vector<std::string> stems_;
  std::vector<cv::Mat> photos_;
};

}  // namespace synth
}  // namespace omni_topo_slam
