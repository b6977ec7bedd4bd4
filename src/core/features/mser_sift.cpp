#include "omni_topo_slam/core/features/mser_sift.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <unordered_map>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "omni_topo_slam/core/stats.h"

namespace omni_topo_slam
{
namespace
{
/// Measurement region = kSiftSizeFactor x the region's equivalent diameter: the keypoint size SIFT describes.
constexpr double kSiftSizeFactor = 0.5;
/// Regions more elongated than this (major/minor axis) are unstable and dropped.
constexpr double kMaxElongation = 8.0;
/// Two regions are duplicates when their centres are closer than this (px, feature scale) ...
constexpr double kDuplicateCentrePx = 2.0;
/// ... and their sizes differ by less than this in |log ratio|.
constexpr double kDuplicateLogSize = 0.2;
/// SIFT base-image blur (OpenCV's sigma).
constexpr double kSiftSigma = 1.6;

/// Affine-normalised patches: the region's ellipse becomes a circle of this equivalent diameter
/// (px). SIFT's layer-1 blur (1.6 * 2^(1/3) = 2.0 px) then equals the descriptor's scale
/// kSiftSizeFactor * kPatchDiameter / 2, as for a keypoint SIFT would have detected.
constexpr double kPatchDiameter = 8.0;
/// Side of one patch (px): the descriptor's window with interpolation border,
/// 15 x (kSiftSizeFactor * kPatchDiameter / 2) = 30 px, plus a margin of 2.5 blur sigmas.
constexpr int kPatchSide = 40;

/// Noise estimation: square blocks of kNoiseBlock px per kNoiseBlockWidth px of image width (at
/// least kMinNoiseBlock) ... 24 px at 1024: smaller blocks miss noise correlated over 4 px or more
/// (the plane fit takes part of it), larger ones find no plain block between the edges of a
/// textured frame. A narrower image shows the same scene smaller, so its blocks shrink with it.
constexpr int kNoiseBlock = 24;
constexpr int kNoiseBlockWidth = 1024;
constexpr int kMinNoiseBlock = 8;
/// ... of which the flattest kFlatQuantile give the noise level.
constexpr double kFlatQuantile = 0.05;
/// A block whose residual exceeds this (grey levels, before equalisation) has structure: an
/// edge, a print, foliage (see FeatureParams::fine_texture).
constexpr double kTexturedLevels = 10.0;
/// No bound on the equalisation's gain (no noise floor).
constexpr double kUnbounded = std::numeric_limits<double>::infinity();
/// Below this, a step computed from the noise is taken as the step it rounds to.
constexpr double kRoundingTolerance = 1e-6;

/** @brief A detected region summarised by its moment ellipse (padded coordinates). */
struct Blob
{
  cv::Point2d centre;
  double diameter;  ///< equivalent diameter 4 (l1 l2)^(1/4)
  int area;
  cv::Matx22d cov;        ///< second moments of the region (px^2), pixel area included
  double major_variance;  ///< cov's larger eigenvalue l1
};

/// Moment ellipse of an MSER's pixels; false for degenerate regions.
bool blobOf(const std::vector<cv::Point>& pixels, Blob& blob)
{
  const double n = static_cast<double>(pixels.size());
  double sx = 0, sy = 0;
  for (const auto& p : pixels)
  {
    sx += p.x;
    sy += p.y;
  }
  const double mx = sx / n, my = sy / n;
  double cxx = 0, cyy = 0, cxy = 0;
  for (const auto& p : pixels)
  {
    const double dx = p.x - mx, dy = p.y - my;
    cxx += dx * dx;
    cyy += dy * dy;
    cxy += dx * dy;
  }
  // Covariance plus the area of one pixel (uniform square, variance 1/12 per axis).
  cxx = cxx / n + 1.0 / 12.0;
  cyy = cyy / n + 1.0 / 12.0;
  cxy = cxy / n;
  const double half_trace = 0.5 * (cxx + cyy);
  const double disc = std::sqrt(std::max(0.0, 0.25 * (cxx - cyy) * (cxx - cyy) + cxy * cxy));
  const double l1 = half_trace + disc, l2 = half_trace - disc;
  if (l2 <= 1e-6 || std::sqrt(l1 / l2) > kMaxElongation)
    return false;
  blob.centre = { mx, my };
  blob.diameter = 4.0 * std::pow(l1 * l2, 0.25);
  blob.area = static_cast<int>(pixels.size());
  blob.cov = cv::Matx22d(cxx, cxy, cxy, cyy);
  blob.major_variance = l1;
  return true;
}

/// Removes near-identical nested regions (both polarities, consecutive levels); keeps the larger.
std::vector<Blob> deduplicate(std::vector<Blob> blobs)
{
  std::sort(blobs.begin(), blobs.end(), [](const Blob& a, const Blob& b) { return a.area > b.area; });
  // Bucket kept blobs on a grid of kDuplicateCentrePx cells so each test looks at 9 cells.
  const double cell = kDuplicateCentrePx;
  std::unordered_multimap<long long, int> grid;
  // Cell (gx, gy) -> one key. The shift is done unsigned: a cell left of x = 0 (gx = -1, a blob
  // near the padded image's edge) would otherwise be a left shift of a negative value (UB).
  const auto cellKey = [](long long gx, long long gy) {
    return static_cast<long long>((static_cast<std::uint64_t>(gx) << 32) ^ static_cast<std::uint32_t>(gy));
  };
  std::vector<Blob> kept;
  kept.reserve(blobs.size());
  for (const auto& b : blobs)
  {
    bool duplicate = false;
    const long long cx = static_cast<long long>(std::floor(b.centre.x / cell));
    const long long cy = static_cast<long long>(std::floor(b.centre.y / cell));
    for (long long gx = cx - 1; gx <= cx + 1 && !duplicate; ++gx)
    {
      for (long long gy = cy - 1; gy <= cy + 1 && !duplicate; ++gy)
      {
        const auto range = grid.equal_range(cellKey(gx, gy));
        for (auto it = range.first; it != range.second; ++it)
        {
          const Blob& o = kept[static_cast<std::size_t>(it->second)];
          if (cv::norm(o.centre - b.centre) < kDuplicateCentrePx &&
              std::abs(std::log(o.diameter / b.diameter)) < kDuplicateLogSize)
          {
            duplicate = true;
            break;
          }
        }
      }
    }
    if (!duplicate)
    {
      grid.emplace(cellKey(cx, cy), static_cast<int>(kept.size()));
      kept.push_back(b);
    }
  }
  return kept;
}

/// SIFT keypoint for a blob: upright, size from the diameter, octave/layer packed so large
/// regions are sampled on a coarser pyramid level (bounded cost per descriptor).
cv::KeyPoint keypointOf(const Blob& blob)
{
  const float size = static_cast<float>(std::max(2.0, kSiftSizeFactor * blob.diameter));
  // OpenCV samples a descriptor at scale size * 2^-octave / 2 on pyramid level (octave, layer).
  const double level = std::max(0.0, std::log2(size / 2.0 / kSiftSigma));
  const int octave = static_cast<int>(std::floor(level));
  const int layer = std::clamp(static_cast<int>(std::lround((level - octave) * 3.0)), 0, 2);
  cv::KeyPoint kp(cv::Point2f(static_cast<float>(blob.centre.x), static_cast<float>(blob.centre.y)), size, 0.f);
  kp.octave = octave | (layer << 8);
  kp.response = static_cast<float>(blob.area);
  return kp;
}
/// Symmetric square root of a 2x2 covariance: S S = cov, no rotation added, so "up" in the
/// normalised patch is "up" in the image (the panorama is upright).
cv::Matx22d sqrtCovariance(const cv::Matx22d& cov)
{
  const double root_det = std::sqrt(std::max(0.0, cv::determinant(cov)));
  const double norm = std::sqrt(cov(0, 0) + cov(1, 1) + 2.0 * root_det);
  return (cov + cv::Matx22d::eye() * root_det) * (1.0 / norm);
}

/**
 * @brief Upright SIFT on affine-normalised patches (Forssen & Lowe 2007, Mikolajczyk et al. 2005).
 *
 * Each region's measurement ellipse is warped onto a circle of kPatchDiameter px, sampled from
 * the pyramid level where the warp no longer shrinks the image by more than 2 (no aliasing),
 * and the patches are laid out side by side in one mosaic. One SIFT call on the mosaic, with a
 * keypoint at every patch centre, describes them all on a single pyramid octave. A wall seen
 * obliquely (foreshortened in x) gives the same patch as seen head-on, which an upright circle
 * on the image does not.
 * @param padded the grey image the blobs were found in
 * @param blobs the regions, in padded coordinates
 * @return one CV_32F 128-D row per blob
 */
cv::Mat describeAffinePatches(const cv::Mat& padded, const std::vector<Blob>& blobs)
{
  // Image -> patch scale: equivalent diameter D -> kPatchDiameter, so the patch keeps the
  // circle path's window of 3 region diameters.
  std::vector<cv::Matx22d> warps(blobs.size());
  std::vector<int> levels(blobs.size());
  int top_level = 0;
  for (std::size_t i = 0; i < blobs.size(); ++i)
  {
    // x_image = centre + warp * (u - patch centre): the unit-variance circle of the patch scaled
    // to a region of variance (kPatchDiameter / 4)^2 maps onto the region's ellipse.
    warps[i] = sqrtCovariance(blobs[i].cov) * (4.0 / kPatchDiameter);
    const double stretch =
        4.0 / kPatchDiameter * std::sqrt(blobs[i].major_variance);  // the warp's largest singular value
    levels[i] = std::max(0, static_cast<int>(std::floor(std::log2(std::max(1.0, stretch)))));
    top_level = std::max(top_level, levels[i]);
  }
  std::vector<cv::Mat> pyramid;
  cv::buildPyramid(padded, pyramid, top_level);

  const int per_row = std::max(1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(blobs.size())))));
  const int mosaic_rows = static_cast<int>((blobs.size() + per_row - 1) / per_row);
  cv::Mat mosaic(mosaic_rows * kPatchSide, per_row * kPatchSide, CV_8UC1, cv::Scalar(0));
  std::vector<cv::KeyPoint> keypoints;
  keypoints.reserve(blobs.size());
  const double half = 0.5 * (kPatchSide - 1);
  for (std::size_t i = 0; i < blobs.size(); ++i)
  {
    const double level_scale = 1.0 / (1 << levels[i]);
    // pyrDown halves about pixel centres: x_k = (x_0 + 0.5) / 2^k - 0.5.
    const cv::Point2d c((blobs[i].centre.x + 0.5) * level_scale - 0.5, (blobs[i].centre.y + 0.5) * level_scale - 0.5);
    const cv::Matx22d a = warps[i] * level_scale;
    // Patch pixel u -> level pixel c + a (u - half).
    const cv::Matx23d patch_to_image(a(0, 0), a(0, 1), c.x - (a(0, 0) + a(0, 1)) * half,  //
                                     a(1, 0), a(1, 1), c.y - (a(1, 0) + a(1, 1)) * half);
    const int col = static_cast<int>(i) % per_row, row = static_cast<int>(i) / per_row;
    cv::Mat cell = mosaic(cv::Rect(col * kPatchSide, row * kPatchSide, kPatchSide, kPatchSide));
    cv::warpAffine(pyramid[static_cast<std::size_t>(levels[i])], cell, cv::Mat(patch_to_image), cell.size(),
                   cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REPLICATE);
    cv::KeyPoint kp(
        cv::Point2f(static_cast<float>(col * kPatchSide + half), static_cast<float>(row * kPatchSide + half)),
        static_cast<float>(kSiftSizeFactor * kPatchDiameter), 0.f);
    kp.octave = 0 | (1 << 8);  // octave 0, layer 1 (blur 2.0 px)
    keypoints.push_back(kp);
  }
  cv::Mat descriptors;
  cv::SIFT::create()->compute(mosaic, keypoints, descriptors);
  CV_Assert(descriptors.rows == static_cast<int>(blobs.size()));  // SIFT keeps every keypoint it is given
  return descriptors;
}

/** @brief What the 24-px blocks of a grey image tell about it (see flatNoiseLevel()). */
struct BlockStatistics
{
  double noise = 0.0;           ///< residual standard deviation of the flattest blocks (grey levels)
  double textured_share = 0.0;  ///< share of the blocks whose residual exceeds kTexturedLevels
};

BlockStatistics blockStatistics(const cv::Mat& grey)
{
  CV_Assert(grey.type() == CV_8UC1);
  const int side = std::max(
      kMinNoiseBlock, static_cast<int>(std::lround(static_cast<double>(kNoiseBlock) * grey.cols / kNoiseBlockWidth)));
  const int bw = grey.cols / side, bh = grey.rows / side;
  std::vector<double> sigmas;
  sigmas.reserve(static_cast<std::size_t>(bw) * static_cast<std::size_t>(bh));
  // Block coordinates centred on the block: u, v in [-(side-1)/2, (side-1)/2].
  const double half = 0.5 * (side - 1);
  double suu = 0.0;
  for (int i = 0; i < side; ++i)
    suu += (i - half) * (i - half);
  suu *= side;  // sum of u^2 over the block (= sum of v^2)
  const double n = static_cast<double>(side) * side;
  int textured = 0;
  for (int by = 0; by < bh; ++by)
  {
    for (int bx = 0; bx < bw; ++bx)
    {
      double s = 0.0, ss = 0.0, su = 0.0, sv = 0.0;
      int clipped = 0;
      for (int y = 0; y < side; ++y)
      {
        const uchar* row = grey.ptr<uchar>(by * side + y) + bx * side;
        const double v = y - half;
        for (int x = 0; x < side; ++x)
        {
          const double g = row[x];
          clipped += row[x] == 0 || row[x] == 255 ? 1 : 0;
          s += g;
          ss += g * g;
          su += (x - half) * g;
          sv += v * g;
        }
      }
      // Residual of the best plane a + b u + c v: the block's variance less what the slope explains.
      const double mean = s / n;
      const double sigma = std::sqrt(std::max(0.0, ss / n - mean * mean - (su * su + sv * sv) / (suu * n)));
      textured += sigma > kTexturedLevels ? 1 : 0;
      // A block at the limit of the range shows no noise however noisy the camera.
      if (clipped == 0)
        sigmas.push_back(sigma);
    }
  }
  BlockStatistics out;
  if (bw * bh > 0)
    out.textured_share = static_cast<double>(textured) / (bw * bh);
  if (!sigmas.empty())
  {
    const auto k = static_cast<std::size_t>(kFlatQuantile * static_cast<double>(sigmas.size() - 1));
    std::nth_element(sigmas.begin(), sigmas.begin() + static_cast<std::ptrdiff_t>(k), sigmas.end());
    out.noise = sigmas[k];
  }
  return out;
}

constexpr int kLevels = 256;

/**
 * @brief The global contrast-limited equalisation as a LUT: OpenCV's CLAHE on a single tile
 * (the same clipping, even redistribution of the excess, residual steps and rounding), with the
 * clip limit given in counts per bin.
 */
struct ClippedEqualisation
{
  std::array<int, kLevels> hist{};
  int total = 0;

  explicit ClippedEqualisation(const cv::Mat& grey)
  {
    for (int y = 0; y < grey.rows; ++y)
    {
      const uchar* row = grey.ptr<uchar>(y);
      for (int x = 0; x < grey.cols; ++x)
        ++hist[row[x]];
    }
    total = static_cast<int>(grey.total());
  }

  /// The histogram after clipping at `limit` and spreading the excess, as OpenCV does.
  std::array<int, kLevels> clipped(int limit) const
  {
    std::array<int, kLevels> h = hist;
    int excess = 0;
    for (int& c : h)
    {
      if (c > limit)
      {
        excess += c - limit;
        c = limit;
      }
    }
    const int batch = excess / kLevels;
    int residual = excess - batch * kLevels;
    for (int& c : h)
      c += batch;
    if (residual > 0)
    {
      const int step = std::max(kLevels / residual, 1);
      for (int i = 0; i < kLevels && residual > 0; i += step, --residual)
        ++h[static_cast<std::size_t>(i)];
    }
    return h;
  }

  /// The largest gain of the equalisation clipped at `limit`: output levels per input level.
  double gain(int limit) const
  {
    const auto h = clipped(limit);
    return *std::max_element(h.begin(), h.end()) * static_cast<double>(kLevels - 1) / total;
  }

  /// The LUT of the equalisation clipped at `limit` (CV_8U, 1 x 256).
  cv::Mat lut(int limit) const
  {
    const auto h = clipped(limit);
    cv::Mat out(1, kLevels, CV_8U);
    const float scale = static_cast<float>(kLevels - 1) / static_cast<float>(total);
    int sum = 0;
    for (int i = 0; i < kLevels; ++i)
    {
      sum += h[static_cast<std::size_t>(i)];
      out.at<uchar>(i) = cv::saturate_cast<uchar>(static_cast<float>(sum) * scale);
    }
    return out;
  }
};
}  // namespace

double flatNoiseLevel(const cv::Mat& grey)
{
  return blockStatistics(grey).noise;
}

cv::Mat FeatureExtractor::equalise(const cv::Mat& grey, double max_gain, double& gain) const
{
  gain = 1.0;
  if (!params_.equalize)
    return grey;
  const ClippedEqualisation eq(grey);
  // OpenCV's clip limit in counts per bin (at least 1); without a clip limit no bin is clipped.
  const int user_limit = params_.equalize_clip > 0.0
                             ? std::max(static_cast<int>(params_.equalize_clip * eq.total / kLevels), 1)
                             : eq.total;
  gain = eq.gain(user_limit);
  cv::Mat out;
  if (gain <= max_gain)
  {
    // The noise allows the configured equalisation: OpenCV's own, as without a noise floor.
    if (params_.equalize_clip > 0.0)
      cv::createCLAHE(params_.equalize_clip, cv::Size(1, 1))->apply(grey, out);  // one tile: global
    else
      cv::equalizeHist(grey, out);
    return out;
  }
  // Lower the clip limit until the gain is within bounds. The gain grows with the limit (a bin
  // at the limit gains one count per count while the spread excess loses one per 256), so the
  // largest admissible limit is found by bisection. At limit 1 every bin holds about the same
  // count and the LUT is about the identity (gain 1).
  int lo = 1, hi = user_limit;
  while (lo < hi)
  {
    const int mid = lo + (hi - lo + 1) / 2;
    if (eq.gain(mid) <= max_gain)
      lo = mid;
    else
      hi = mid - 1;
  }
  gain = eq.gain(lo);
  cv::LUT(grey, eq.lut(lo), out);
  return out;
}

FeatureExtractor::FeatureExtractor(const FeatureParams& params, bool wrap) : params_(params), wrap_(wrap)
{
}

FeatureSet FeatureExtractor::extract(const cv::Mat& image, StageTimes* times) const
{
  StageTimes local;
  StageTimes& t = times ? *times : local;
  FeatureSet out;
  out.image_width = image.cols;
  out.image_height = image.rows;
  out.descriptors = cv::Mat(0, 128, CV_32F);
  if (image.empty())
    return out;

  StageTimer mser_timer(t, "mser");
  cv::Mat grey;
  if (image.channels() == 3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else
    grey = image;
  // Work at params_.width (never upscaled); coordinates are mapped back at the end.
  const double scale =
      params_.width > 0 && params_.width < image.cols ? static_cast<double>(params_.width) / image.cols : 1.0;
  if (scale < 1.0)
    cv::resize(grey, grey, cv::Size(params_.width, std::max(1, static_cast<int>(std::lround(image.rows * scale)))), 0,
               0, cv::INTER_AREA);
  // The masked bottom rows (ground, robot body) are cut off: no feature there, and they take no
  // part in the equalisation either.
  const int rows = std::max(1, static_cast<int>(std::lround(grey.rows * (1.0 - params_.mask_bottom))));
  if (rows < grey.rows)
    grey = grey.rowRange(0, rows).clone();
  const int width = grey.cols;
  const int max_area = std::max(params_.mser_min_area + 1, static_cast<int>(params_.mser_max_area * grey.total()));
  // Pad so that any region up to max_area that crosses the seam is whole in the padded image.
  const int pad = wrap_ ? std::min(width, static_cast<int>(std::ceil(std::sqrt(max_area))) + 8) : 0;

  // The noise floor (see the header): each pass gets an equalisation whose gain keeps the noise of
  // the flat areas, measured before any gain, below its step / noise_floor, and where even no
  // gain is too much, a larger step.
  const bool fine_pass = params_.fine_delta > 0 && params_.fine_below > 0;
  const BlockStatistics blocks = params_.noise_floor > 0.0 || fine_pass ? blockStatistics(grey) : BlockStatistics{};
  const double noise = params_.noise_floor > 0.0 ? blocks.noise : 0.0;
  const double floor_levels = params_.noise_floor * noise;  // the noise as MSER must see it, at gain 1
  struct Pass
  {
    cv::Mat padded;
    int delta = 0;
  };
  const auto prepare = [&](int delta) {
    double gain = 1.0;
    const cv::Mat eq = equalise(grey, floor_levels > 0.0 ? delta / floor_levels : kUnbounded, gain);
    Pass pass;
    // A small tolerance: at the bound, gain * floor_levels is delta up to rounding.
    pass.delta = std::max(delta, static_cast<int>(std::ceil(gain * floor_levels - kRoundingTolerance)));
    if (pad > 0)
      cv::copyMakeBorder(eq, pass.padded, 0, 0, pad, pad, cv::BORDER_WRAP);
    else
      pass.padded = eq;
    return pass;
  };
  const auto detect = [&](const Pass& pass, int min_area, std::vector<Blob>& blobs) {
    auto mser = cv::MSER::create(pass.delta, min_area, std::max(min_area + 1, max_area), params_.mser_max_variation);
    std::vector<std::vector<cv::Point>> regions;
    std::vector<cv::Rect> boxes;
    mser->detectRegions(pass.padded, regions, boxes);
    for (const auto& region : regions)
    {
      Blob blob;
      // Each seam-crossing region appears twice in the padded image: keep the copy centred inside.
      if (blobOf(region, blob) && blob.centre.x >= pad && blob.centre.x < pad + width)
        blobs.push_back(blob);
    }
  };
  std::vector<Blob> blobs;
  cv::Mat padded;  // the image the descriptors are taken on: the first pass's
  // A frame with little structure will have few features: it goes straight to the finer pass,
  // whose regions include nearly all of the first pass's (96 % on the generated worlds), so it
  // pays for one MSER pass, not two. Any other frame gets the first pass, and the finer one too
  // if it keeps fewer than fine_below features after all.
  const bool plain = fine_pass && blocks.textured_share < params_.fine_texture;
  const Pass first = prepare(plain ? params_.fine_delta : params_.mser_delta);
  detect(first, plain ? params_.fine_min_area : params_.mser_min_area, blobs);
  blobs = deduplicate(std::move(blobs));
  padded = first.padded;
  if (!plain && fine_pass && static_cast<int>(blobs.size()) < params_.fine_below)
  {
    const Pass fine = prepare(params_.fine_delta);
    if (fine.delta < first.delta || params_.fine_min_area < params_.mser_min_area)
    {
      detect(fine, params_.fine_min_area, blobs);
      blobs = deduplicate(std::move(blobs));
    }
  }
  if (params_.max_features > 0 && static_cast<int>(blobs.size()) > params_.max_features)
    blobs.resize(static_cast<std::size_t>(params_.max_features));  // largest first
  mser_timer.stop();

  StageTimer sift_timer(t, "descriptors");
  std::vector<cv::KeyPoint> keypoints;
  keypoints.reserve(blobs.size());
  for (const auto& blob : blobs)
    keypoints.push_back(keypointOf(blob));
  cv::Mat descriptors;
  if (!keypoints.empty() && params_.affine_patches)
    descriptors = describeAffinePatches(padded, blobs);
  else if (!keypoints.empty())
    cv::SIFT::create()->compute(padded, keypoints, descriptors);
  // Back to input-image coordinates, x in [0, width).
  const double to_input = static_cast<double>(image.cols) / grey.cols;
  const double input_width = image.cols;
  for (auto& kp : keypoints)
  {
    double x = (kp.pt.x - pad) * to_input;
    x = std::fmod(x + input_width, input_width);
    kp.pt = cv::Point2f(static_cast<float>(x), static_cast<float>(kp.pt.y * to_input));
    kp.size = static_cast<float>(kp.size * to_input);
  }
  out.keypoints = std::move(keypoints);
  out.descriptors = descriptors.empty() ? cv::Mat(0, 128, CV_32F) : descriptors;
  out.regions.assign(out.keypoints.size(), kNoRegion);
  return out;
}

}  // namespace omni_topo_slam
