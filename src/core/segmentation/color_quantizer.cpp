/**
 * @file color_quantizer.cpp
 * @brief Peer group filtering + weighted GLA/LBG colour quantisation (see color_quantizer.h).
 */
#include "omni_topo_slam/core/segmentation/color_quantizer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include "omni_topo_slam/core/log.h"

namespace omni_topo_slam
{
namespace
{
constexpr int kMaxPeerWindow = 7;
constexpr int kMaxPeerPoints = kMaxPeerWindow * kMaxPeerWindow;
/// Low bits of a packed sort key that hold the gather index (kMaxPeerPoints < 64).
constexpr std::int32_t kKeyIndexMask = 63;
/// Lloyd iterations per LBG level; a level also stops once at most 1/kLloydStopDenominator of the
/// training weight changes cluster in an iteration.
constexpr int kMaxLloydIterations = 12;
constexpr std::int64_t kLloydStopDenominator = 1000;
/// A cluster is split at +-(this * standard deviation) along its axis of largest variance.
constexpr double kSplitFraction = 0.5;
/// Smallest split offset (LUV units), for clusters of (nearly) one colour.
constexpr double kMinSplitOffset = 0.5;
/// Pixel weights exp(-(T - T_min)) are stored as integers with this unit.
constexpr double kWeightOne = 4096.0;
/// Means over the image (peer radius, lightness) are summed in fixed point with this unit, so
/// that they are exact and do not depend on the order of the pixels.
constexpr double kMeanFixedOne = 1024.0;
/// Offset that makes u and v non-negative before binning: |u|, |v| < 180 for sRGB input, times
/// at most kMaxExposureGain.
constexpr double kChromaOffset = 512.0;
/// Bits per channel of a colour cell key (cells of kColorCellSize: 2048 LUV units per channel).
constexpr int kCellBits = 10;
/// Initial capacity hint of the cell table (natural images have a few thousand cells).
constexpr std::size_t kExpectedCells = 1 << 14;

// ------------------------------------------------------------------------------------------
// Peer group filter
// ------------------------------------------------------------------------------------------

/// Sorted-distance analysis of one pixel's window: the peer group is sorted[first, last).
struct PeerGroup
{
  int first = 0;
  int last = 0;
};

/**
 * Peer group of sorted distances d[0..k): impulse noise is cut off at both ends, then the cut
 * maximising Fisher's criterion (a1 - a2)^2 / (s1 + s2) (means and scatters of the two sides)
 * separates the peers from the rest.
 */
PeerGroup findPeerGroup(const float* d, int k, int half_window)
{
  int first = 0;
  for (int i = 0; i < half_window && i + 1 < k; ++i)
    if (d[i + 1] - d[i] > kPeerImpulseJump)
      first = i + 1;
  int last = k;
  for (int i = std::max(first, k - 1 - half_window); i + 1 < k; ++i)
    if (d[i + 1] - d[i] > kPeerImpulseJump)
    {
      last = i + 1;
      break;
    }
  const int n = last - first;
  if (n < 2)
    return { first, last };

  static const std::array<float, kMaxPeerPoints + 1> inv = [] {
    std::array<float, kMaxPeerPoints + 1> t{};
    for (int i = 1; i <= kMaxPeerPoints; ++i)
      t[i] = 1.f / static_cast<float>(i);
    return t;
  }();
  float prefix[kMaxPeerPoints + 1];
  float prefix_sq[kMaxPeerPoints + 1];
  prefix[0] = prefix_sq[0] = 0.f;
  for (int i = 0; i < n; ++i)
  {
    prefix[i + 1] = prefix[i] + d[first + i];
    prefix_sq[i + 1] = prefix_sq[i] + d[first + i] * d[first + i];
  }
  // Criterion of every cut (vectorisable; IEEE division gives +inf for a perfect separation and
  // NaN for 0/0, which never compares greater), then the first maximum.
  float criterion[kMaxPeerPoints];
  for (int m = 1; m < n; ++m)
  {
    const float s_left = prefix[m], s_right = prefix[n] - prefix[m];
    const float a1 = s_left * inv[m];
    const float a2 = s_right * inv[n - m];
    const float scatter =
        std::max(0.f, prefix_sq[m] - s_left * a1) + std::max(0.f, prefix_sq[n] - prefix_sq[m] - s_right * a2);
    criterion[m] = (a2 - a1) * (a2 - a1) / scatter;
  }
  float best = 0.f;
  int best_cut = last;  // no separation at all (a flat window): every point is a peer
  for (int m = 1; m < n; ++m)
    if (criterion[m] > best)
    {
      best = criterion[m];
      best_cut = first + m;
    }
  return { first, best_cut };
}

/// CIE lightness L*(Y) (Y relative to white, in [0, 1]), interpolated in a table of
/// kLightnessTableSize + 1 exact values (error < 1e-3 L* units; the cube root is the costliest
/// step of the colour conversion otherwise).
constexpr int kLightnessTableSize = 4096;
inline double lightnessOf(double y)
{
  static const std::array<double, kLightnessTableSize + 2> table = [] {
    constexpr double kLinearLimit = 0.008856;  // (6/29)^3
    constexpr double kLinearSlope = 903.3;     // (29/3)^3
    std::array<double, kLightnessTableSize + 2> t{};
    for (int i = 0; i <= kLightnessTableSize + 1; ++i)
    {
      const double v = static_cast<double>(i) / kLightnessTableSize;
      t[i] = v > kLinearLimit ? 116.0 * std::cbrt(v) - 16.0 : kLinearSlope * v;
    }
    return t;
  }();
  const double pos = std::clamp(y, 0.0, 1.0) * kLightnessTableSize;
  const int i = std::min(static_cast<int>(pos), kLightnessTableSize - 1);
  const double f = pos - i;
  return table[i] + f * (table[i + 1] - table[i]);
}

// ------------------------------------------------------------------------------------------
// Colour histogram (the GLA's training set)
// ------------------------------------------------------------------------------------------

/// Pixels of one colour cell: exact integer sums of colours (fixed point) and weights.
struct ColorCell
{
  std::int32_t key = 0;
  std::int64_t count = 0;
  std::array<std::int64_t, 3> sum{};           ///< sum of fixed-point colours
  std::int64_t weight = 0;                     ///< sum of integer weights
  std::array<std::int64_t, 3> weighted_sum{};  ///< sum of weight * fixed-point colour
  cv::Vec3d mean;                              ///< mean colour of the cell's pixels (LUV)
};

/// Colours are accumulated in fixed point (1/kColorFixedOne LUV units) so that sums are exact.
constexpr double kColorFixedOne = 64.0;

/// Open-addressing map from cell key (>= 0) to cell index; doubles when half full.
class CellTable
{
public:
  explicit CellTable(std::size_t expected) { allocate(std::max<std::size_t>(64, 2 * expected)); }

  /// Index of `key`, inserting `next` if absent (returns the stored index).
  int findOrInsert(std::int32_t key, int next)
  {
    std::size_t h = slot(key);
    while (keys_[h] != -1)
    {
      if (keys_[h] == key)
        return values_[h];
      h = (h + 1) & mask_;
    }
    keys_[h] = key;
    values_[h] = next;
    if (2 * ++size_ > keys_.size())
      grow();
    return next;
  }

private:
  void allocate(std::size_t minimum)
  {
    std::size_t capacity = 64;
    while (capacity < minimum)
      capacity <<= 1;
    keys_.assign(capacity, -1);
    values_.assign(capacity, -1);
    mask_ = capacity - 1;
  }
  std::size_t slot(std::int32_t key) const { return (static_cast<std::uint32_t>(key) * 2654435761u) & mask_; }
  void grow()
  {
    std::vector<std::int32_t> keys;
    std::vector<int> values;
    keys.swap(keys_);
    values.swap(values_);
    allocate(2 * keys.size());
    for (std::size_t i = 0; i < keys.size(); ++i)
      if (keys[i] != -1)
      {
        std::size_t h = slot(keys[i]);
        while (keys_[h] != -1)
          h = (h + 1) & mask_;
        keys_[h] = keys[i];
        values_[h] = values[i];
      }
  }

  std::vector<std::int32_t> keys_;
  std::vector<int> values_;
  std::size_t mask_ = 0;
  std::size_t size_ = 0;
};

// ------------------------------------------------------------------------------------------
// Weighted GLA with LBG splitting on the cells
// ------------------------------------------------------------------------------------------

struct Cluster
{
  std::int64_t weight = 0;
  std::array<std::int64_t, 3> weighted_sum{};
  cv::Vec3d centroid;

  void updateCentroid()
  {
    for (int a = 0; a < 3; ++a)
      centroid[a] = static_cast<double>(weighted_sum[a]) / (kColorFixedOne * static_cast<double>(weight));
  }
};

/// Round half away from zero (inline; std::llround is a library call).
inline std::int64_t roundToInt(double v)
{
  return v >= 0.0 ? static_cast<std::int64_t>(v + 0.5) : -static_cast<std::int64_t>(-v + 0.5);
}

inline double squaredDistance(const cv::Vec3d& a, const cv::Vec3d& b)
{
  const double d0 = a[0] - b[0], d1 = a[1] - b[1], d2 = a[2] - b[2];
  return d0 * d0 + d1 * d1 + d2 * d2;
}

/// Index of the nearest centroid (ties -> lowest index).
inline int nearest(const cv::Vec3d& colour, const std::vector<cv::Vec3d>& centroids)
{
  int best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (int k = 0; k < static_cast<int>(centroids.size()); ++k)
  {
    const double d = squaredDistance(colour, centroids[k]);
    if (d < best_d)
    {
      best_d = d;
      best = k;
    }
  }
  return best;
}

class WeightedGla
{
public:
  explicit WeightedGla(const std::vector<ColorCell>& cells) : cells_(cells)
  {
    // Training cells: the ones with non-zero weight.
    for (int i = 0; i < static_cast<int>(cells_.size()); ++i)
      if (cells_[i].weight > 0)
      {
        train_.push_back(i);
        total_weight_ += cells_[i].weight;
      }
    assignment_.assign(train_.size(), -1);
  }

  /// Runs LBG splitting up to `target` clusters; returns the clusters (non-empty, positive weight).
  std::vector<Cluster> run(int target)
  {
    std::vector<cv::Vec3d> centroids;
    Cluster all;
    for (const int i : train_)
      accumulate(all, cells_[i]);
    all.updateCentroid();
    centroids.push_back(all.centroid);
    std::vector<Cluster> clusters = lloyd(centroids);
    while (static_cast<int>(clusters.size()) < target)
    {
      const int before = static_cast<int>(clusters.size());
      centroids = split(clusters, target - before);
      clusters = lloyd(centroids);
      if (static_cast<int>(clusters.size()) <= before)
        break;  // the data does not support more clusters
    }
    return clusters;
  }

private:
  static void accumulate(Cluster& c, const ColorCell& cell)
  {
    c.weight += cell.weight;
    for (int a = 0; a < 3; ++a)
      c.weighted_sum[a] += cell.weighted_sum[a];
  }

  /// Lloyd iterations from the given centroids; empty clusters are dropped.
  std::vector<Cluster> lloyd(std::vector<cv::Vec3d> centroids)
  {
    std::vector<Cluster> clusters;
    std::fill(assignment_.begin(), assignment_.end(), -1);
    for (int iteration = 0; iteration < kMaxLloydIterations; ++iteration)
    {
      // Weight of the cells that change cluster (exact integer: the stop is order free).
      std::int64_t moved = 0;
      for (std::size_t t = 0; t < train_.size(); ++t)
      {
        const int k = nearest(cells_[train_[t]].mean, centroids);
        if (k != assignment_[t])
          moved += cells_[train_[t]].weight;
        assignment_[t] = k;
      }
      clusters.assign(centroids.size(), Cluster{});
      for (std::size_t t = 0; t < train_.size(); ++t)
        accumulate(clusters[assignment_[t]], cells_[train_[t]]);
      // Drop empty clusters (keeping order) and recompute the centroids.
      std::vector<int> remap(clusters.size(), -1);
      std::vector<Cluster> kept;
      for (std::size_t k = 0; k < clusters.size(); ++k)
        if (clusters[k].weight > 0)
        {
          remap[k] = static_cast<int>(kept.size());
          kept.push_back(clusters[k]);
          kept.back().updateCentroid();
        }
      for (int& a : assignment_)
        a = remap[a];
      clusters.swap(kept);
      centroids.resize(clusters.size());
      for (std::size_t k = 0; k < clusters.size(); ++k)
        centroids[k] = clusters[k].centroid;
      if (moved * kLloydStopDenominator <= total_weight_)
        break;  // (almost) converged: at most 1/kLloydStopDenominator of the weight moved
    }
    return clusters;
  }

  /// New centroids: the `budget` clusters with the largest distortion split in two.
  std::vector<cv::Vec3d> split(const std::vector<Cluster>& clusters, int budget)
  {
    const std::size_t k = clusters.size();
    std::vector<double> distortion(k, 0.0);
    std::vector<cv::Vec3d> axis_variance(k, cv::Vec3d(0, 0, 0));
    for (std::size_t t = 0; t < train_.size(); ++t)
    {
      const ColorCell& cell = cells_[train_[t]];
      const int c = assignment_[t];
      const cv::Vec3d d = cell.mean - clusters[c].centroid;
      const double w = static_cast<double>(cell.weight);
      for (int a = 0; a < 3; ++a)
        axis_variance[c][a] += w * d[a] * d[a];
      distortion[c] += w * d.dot(d);
    }
    std::vector<int> order(k);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return distortion[a] > distortion[b]; });
    std::vector<char> do_split(k, 0);
    for (int i = 0; i < std::min<int>(budget, static_cast<int>(k)); ++i)
      do_split[order[i]] = 1;

    std::vector<cv::Vec3d> centroids;
    for (std::size_t c = 0; c < k; ++c)
    {
      const cv::Vec3d centre = clusters[c].centroid;
      if (!do_split[c])
      {
        centroids.push_back(centre);
        continue;
      }
      const cv::Vec3d var = axis_variance[c] / static_cast<double>(clusters[c].weight);
      const int axis = (var[0] >= var[1] && var[0] >= var[2]) ? 0 : (var[1] >= var[2] ? 1 : 2);
      cv::Vec3d offset(0, 0, 0);
      offset[axis] = std::max(kSplitFraction * std::sqrt(var[axis]), kMinSplitOffset);
      centroids.push_back(centre - offset);
      centroids.push_back(centre + offset);
    }
    return centroids;
  }

  const std::vector<ColorCell>& cells_;
  std::vector<int> train_;
  std::int64_t total_weight_ = 0;
  std::vector<int> assignment_;
};

/// Agglomerative merging of clusters closer than `threshold` (squared distance), closest first.
void mergeCloseClusters(std::vector<Cluster>& clusters, double threshold)
{
  while (clusters.size() > 1)
  {
    double best = std::numeric_limits<double>::infinity();
    std::size_t bi = 0, bj = 0;
    for (std::size_t i = 0; i < clusters.size(); ++i)
      for (std::size_t j = i + 1; j < clusters.size(); ++j)
      {
        const double d = squaredDistance(clusters[i].centroid, clusters[j].centroid);
        if (d < best)
        {
          best = d;
          bi = i;
          bj = j;
        }
      }
    if (!(best < threshold))
      break;
    clusters[bi].weight += clusters[bj].weight;
    for (int a = 0; a < 3; ++a)
      clusters[bi].weighted_sum[a] += clusters[bj].weighted_sum[a];
    clusters[bi].updateCentroid();
    clusters.erase(clusters.begin() + static_cast<std::ptrdiff_t>(bj));
  }
}

}  // namespace

cv::Mat3f bgrToLuv(const cv::Mat& bgr)
{
  if (bgr.type() != CV_8UC3)
    throw std::invalid_argument("bgrToLuv expects a CV_8UC3 image");
  // sRGB (D65) -> CIE L*u*v*, as cv::COLOR_BGR2Luv on float input in [0, 1]. Computed here, one
  // pixel at a time, because OpenCV's vectorised path and its scalar tail round differently, so
  // a pixel's value would depend on its column and a shifted panorama would not quantise the same.
  static const std::array<double, 256> linear = [] {
    std::array<double, 256> t{};
    for (int i = 0; i < 256; ++i)
    {
      const double c = i / 255.0;
      t[i] = c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
    }
    return t;
  }();
  constexpr double kWhiteX = 0.950456, kWhiteZ = 1.088754;
  constexpr double kWhiteU = 4.0 * kWhiteX / (kWhiteX + 15.0 + 3.0 * kWhiteZ);
  constexpr double kWhiteV = 9.0 / (kWhiteX + 15.0 + 3.0 * kWhiteZ);
  cv::Mat3f luv(bgr.size());
  cv::parallel_for_(cv::Range(0, bgr.rows), [&](const cv::Range& range) {
    for (int y = range.start; y < range.end; ++y)
    {
      const cv::Vec3b* in = bgr.ptr<cv::Vec3b>(y);
      cv::Vec3f* out = luv.ptr<cv::Vec3f>(y);
      for (int x = 0; x < bgr.cols; ++x)
      {
        const double b = linear[in[x][0]], g = linear[in[x][1]], r = linear[in[x][2]];
        const double cx = 0.412453 * r + 0.357580 * g + 0.180423 * b;
        const double cy = 0.212671 * r + 0.715160 * g + 0.072169 * b;
        const double cz = 0.019334 * r + 0.119193 * g + 0.950227 * b;
        const double lightness = lightnessOf(cy);
        const double denominator = cx + 15.0 * cy + 3.0 * cz;
        double u = 0.0, v = 0.0;
        if (denominator > 0.0)
        {
          u = 13.0 * lightness * (4.0 * cx / denominator - kWhiteU);
          v = 13.0 * lightness * (9.0 * cy / denominator - kWhiteV);
        }
        out[x] = cv::Vec3f(static_cast<float>(lightness), static_cast<float>(u), static_cast<float>(v));
      }
    }
  });
  return luv;
}

namespace
{
/**
 * Peer group filter of rows [row_begin, row_end) with a compile-time window, so that the sort of
 * a complete window (the common case) has a fixed trip count.
 */
template <int Window>
void peerGroupFilterRows(const cv::Mat3f& luv, bool wrap, int row_begin, int row_end, const std::vector<float>& gauss,
                         cv::Mat3f& smoothed, cv::Mat1f& radius)
{
  constexpr int kHalf = Window / 2;
  constexpr int kFull = Window * Window;
  constexpr int kPadded = (kFull + 3) / 4 * 4;
  const int width = luv.cols;
  const int height = luv.rows;
  // Column of x + dx for every x and dx (-1 outside a non-wrapping border).
  std::vector<int> column((width + 2 * kHalf));
  for (int i = 0; i < width + 2 * kHalf; ++i)
  {
    const int x = i - kHalf;
    column[i] = (x >= 0 && x < width) ? x : (wrap ? (x + width) % width : -1);
  }
  std::array<float, kFull> dist2{};
  std::array<std::int32_t, kPadded> key{};
  std::array<int, kFull> offset_of{};
  std::array<const cv::Vec3f*, kFull> colour_of{};
  std::array<int, kFull> sorted{};
  std::array<float, kFull> dist{};
  for (int y = row_begin; y < row_end; ++y)
  {
    // Window rows (nullptr beyond the top/bottom border).
    std::array<const cv::Vec3f*, Window> rows{};
    for (int dy = -kHalf; dy <= kHalf; ++dy)
      rows[dy + kHalf] = (y + dy >= 0 && y + dy < height) ? luv.ptr<cv::Vec3f>(y + dy) : nullptr;
    for (int x = 0; x < width; ++x)
    {
      const cv::Vec3f centre = rows[kHalf][x];
      // Gather the window, the centre first (it heads the sorted list among equal distances).
      int k = 0;
      for (int o = 0; o < kFull; ++o)
      {
        // Offset o in the order centre, then row-major without the centre.
        const int idx = o == 0 ? kFull / 2 : (o <= kFull / 2 ? o - 1 : o);
        const cv::Vec3f* row = rows[idx / Window];
        const int xx = column[x + idx % Window];
        if (!row || xx < 0)
          continue;
        const cv::Vec3f* c = row + xx;
        const float d0 = (*c)[0] - centre[0], d1 = (*c)[1] - centre[1], d2 = (*c)[2] - centre[2];
        dist2[k] = d0 * d0 + d1 * d1 + d2 * d2;
        offset_of[k] = idx;
        colour_of[k] = c;
        ++k;
      }
      // Sort by distance: the bits of a non-negative float order like the float; the low bits
      // carry the gather index, which makes keys unique (centre first) and the rank branch-free.
      for (int i = 0; i < k; ++i)
      {
        std::int32_t bits;
        std::memcpy(&bits, &dist2[i], sizeof bits);
        key[i] = (bits & ~kKeyIndexMask) | i;
      }
      // Rank of each key among all (padding keys are larger than any real one): a fixed trip
      // count that vectorises.
      for (int i = k; i < kPadded; ++i)
        key[i] = std::numeric_limits<std::int32_t>::max();
#if CV_SIMD128
      std::array<cv::v_int32x4, kPadded / 4> blocks;
      for (int b = 0; b < kPadded / 4; ++b)
        blocks[b] = cv::v_load(key.data() + 4 * b);
      for (int i = 0; i < k; ++i)
      {
        const cv::v_int32x4 ki = cv::v_setall_s32(key[i]);
        cv::v_int32x4 below = cv::v_setzero_s32();
        for (int b = 0; b < kPadded / 4; ++b)
          below += cv::v_reinterpret_as_s32(blocks[b] < ki);  // -1 per smaller key
        sorted[-cv::v_reduce_sum(below)] = i;
      }
#else
      for (int i = 0; i < k; ++i)
      {
        int rank = 0;
        for (int j = 0; j < kPadded; ++j)
          rank += key[j] < key[i];
        sorted[rank] = i;
      }
#endif
      for (int r = 0; r < k; ++r)
        dist[r] = std::sqrt(dist2[sorted[r]]);

      const PeerGroup peers = findPeerGroup(dist.data(), k, kHalf);
      float m0 = 0.f, m1 = 0.f, m2 = 0.f, weight = 0.f;
      for (int r = peers.first; r < peers.last; ++r)
      {
        const int i = sorted[r];
        const float g = gauss[offset_of[i]];
        const cv::Vec3f& c = *colour_of[i];
        m0 += g * c[0];
        m1 += g * c[1];
        m2 += g * c[2];
        weight += g;
      }
      smoothed(y, x) = weight > 0.f ? cv::Vec3f(m0 / weight, m1 / weight, m2 / weight) : centre;
      radius(y, x) = dist[std::max(peers.last - 1, 0)];
    }
  }
}

}  // namespace

void peerGroupFilter(const cv::Mat3f& luv, int window, bool wrap, cv::Mat3f& smoothed, cv::Mat1f& radius)
{
  if (window < 3 || window > kMaxPeerWindow || window % 2 == 0)
    throw std::invalid_argument("peerGroupFilter: window must be 3, 5 or 7, got " + std::to_string(window));
  smoothed.create(luv.size());
  radius.create(luv.size());
  // Spatial Gaussian weight of each window position (row-major).
  const int half = window / 2;
  std::vector<float> gauss;
  for (int dy = -half; dy <= half; ++dy)
    for (int dx = -half; dx <= half; ++dx)
      gauss.push_back(static_cast<float>(std::exp(-(dx * dx + dy * dy) / (2.0 * kPeerGaussSigma * kPeerGaussSigma))));
  cv::parallel_for_(cv::Range(0, luv.rows), [&](const cv::Range& range) {
    switch (window)
    {
      case 3:
        peerGroupFilterRows<3>(luv, wrap, range.start, range.end, gauss, smoothed, radius);
        break;
      case 5:
        peerGroupFilterRows<5>(luv, wrap, range.start, range.end, gauss, smoothed, radius);
        break;
      default:
        peerGroupFilterRows<7>(luv, wrap, range.start, range.end, gauss, smoothed, radius);
        break;
    }
  });
}

ColorQuantizer::ColorQuantizer(const QuantizerParams& params) : params_(params)
{
  if (!(params_.threshold >= 0.0 && params_.threshold <= kMaxQuantizeThreshold))
    throw std::invalid_argument(concat("quantize_threshold must be 0 (automatic) or in (0, ", kMaxQuantizeThreshold,
                                       "], got ", params_.threshold));
  if (params_.max_classes < kMinClassesLimit || params_.max_classes > kMaxClassesLimit)
    throw std::invalid_argument(
        concat("max_classes must be in [", kMinClassesLimit, ", ", kMaxClassesLimit, "], got ", params_.max_classes));
  const int w = params_.peer_group_window;
  if (!(w == 0 || w == 3 || w == 5 || w == 7))
    throw std::invalid_argument(concat("peer_group_window must be 0 (off), 3, 5 or 7, got ", w));
}

ColorQuantization ColorQuantizer::quantize(const cv::Mat& bgr) const
{
  ColorQuantization result;
  if (bgr.empty())
    return result;
  if (bgr.type() != CV_8UC3)
    throw std::invalid_argument("ColorQuantizer::quantize expects a CV_8UC3 image");
  const int width = bgr.cols;
  const int height = bgr.rows;
  const std::size_t num_pixels = static_cast<std::size_t>(width) * height;

  cv::Mat3f luv = bgrToLuv(bgr);
  {
    // Exposure normalisation: scale L*, u*, v* (all proportional to L* for a given chromaticity)
    // so that the mean lightness is kReferenceLightness; the mean is an exact integer sum.
    std::int64_t lightness_sum = 0;
    for (int y = 0; y < height; ++y)
    {
      const cv::Vec3f* row = luv.ptr<cv::Vec3f>(y);
      for (int x = 0; x < width; ++x)
        lightness_sum += roundToInt(row[x][0] * kMeanFixedOne);
    }
    const double mean_lightness = static_cast<double>(lightness_sum) / kMeanFixedOne / static_cast<double>(num_pixels);
    result.exposure_gain =
        std::clamp(kReferenceLightness / std::max(mean_lightness, 1e-3), kMinExposureGain, kMaxExposureGain);
    const float g = static_cast<float>(result.exposure_gain);
    for (int y = 0; y < height; ++y)
    {
      float* row = luv.ptr<float>(y);
      for (int i = 0; i < 3 * width; ++i)
        row[i] *= g;  // one float multiply per value: identical wherever the pixel is
    }
  }
  cv::Mat3f smoothed;
  cv::Mat1f peer_radius;
  if (params_.peer_group_window >= 3)
    peerGroupFilter(luv, params_.peer_group_window, params_.wrap, smoothed, peer_radius);
  else
  {
    smoothed = luv;
    peer_radius = cv::Mat1f::zeros(height, width);
  }

  // Mean and minimum peer radius, summed in fixed point so that the result is order free.
  std::int64_t radius_sum = 0;
  float radius_min = std::numeric_limits<float>::infinity();
  for (int y = 0; y < height; ++y)
  {
    const float* r = peer_radius.ptr<float>(y);
    for (int x = 0; x < width; ++x)
    {
      radius_sum += roundToInt(r[x] * kMeanFixedOne);
      radius_min = std::min(radius_min, r[x]);
    }
  }
  result.mean_peer_radius = static_cast<double>(radius_sum) / kMeanFixedOne / static_cast<double>(num_pixels);
  // N0 = beta * T_avg, but at least kMinInitialClusters: a smooth image of a few flat colours has
  // T_avg ~ 0 and still needs one cluster per colour (the merge step removes the surplus).
  result.initial_clusters = std::clamp(
      std::max(static_cast<int>(std::lround(kClustersPerPeerRadius * result.mean_peer_radius)), kMinInitialClusters),
      kMinClassesLimit, params_.max_classes);
  result.threshold = params_.threshold > 0.0 ? params_.threshold
                                             : std::clamp(std::pow(kAutoThresholdRadii * result.mean_peer_radius, 2.0),
                                                          kAutoThresholdMin, kAutoThresholdMax);

  // Colour histogram: every pixel falls into a cell; the cells carry exact integer sums.
  std::vector<ColorCell> cells;
  std::vector<int> pixel_cell(num_pixels);
  {
    CellTable table(std::min<std::size_t>(num_pixels, kExpectedCells));
    const double inv_cell = 1.0 / kColorCellSize;
    const int cell_mask = (1 << kCellBits) - 1;
    for (int y = 0; y < height; ++y)
    {
      const cv::Vec3f* s = smoothed.ptr<cv::Vec3f>(y);
      const float* r = peer_radius.ptr<float>(y);
      for (int x = 0; x < width; ++x)
      {
        const cv::Vec3f& c = s[x];
        const int lb = std::clamp(static_cast<int>(c[0] * inv_cell), 0, cell_mask);
        const int ub = std::clamp(static_cast<int>((c[1] + kChromaOffset) * inv_cell), 0, cell_mask);
        const int vb = std::clamp(static_cast<int>((c[2] + kChromaOffset) * inv_cell), 0, cell_mask);
        const std::int32_t key = (lb << (2 * kCellBits)) | (ub << kCellBits) | vb;
        const int id = table.findOrInsert(key, static_cast<int>(cells.size()));
        if (id == static_cast<int>(cells.size()))
        {
          cells.emplace_back();
          cells.back().key = key;
        }
        ColorCell& cell = cells[id];
        const std::int64_t w = roundToInt(kWeightOne * std::exp(-(r[x] - radius_min)));
        ++cell.count;
        cell.weight += w;
        for (int a = 0; a < 3; ++a)
        {
          const std::int64_t v = roundToInt(c[a] * kColorFixedOne);
          cell.sum[a] += v;
          cell.weighted_sum[a] += w * v;
        }
        pixel_cell[static_cast<std::size_t>(y) * width + x] = id;
      }
    }
  }
  // Canonical (key) order, so that nothing downstream depends on the order pixels were seen in.
  std::vector<int> order(cells.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return cells[a].key < cells[b].key; });
  std::vector<int> rank(cells.size());
  std::vector<ColorCell> sorted(cells.size());
  for (std::size_t i = 0; i < order.size(); ++i)
  {
    rank[order[i]] = static_cast<int>(i);
    sorted[i] = cells[order[i]];
    for (int a = 0; a < 3; ++a)
      sorted[i].mean[a] =
          static_cast<double>(sorted[i].sum[a]) / (kColorFixedOne * static_cast<double>(sorted[i].count));
  }
  cells.swap(sorted);

  WeightedGla gla(cells);
  std::vector<Cluster> clusters = gla.run(result.initial_clusters);
  mergeCloseClusters(clusters, result.threshold);

  std::vector<cv::Vec3d> palette(clusters.size());
  for (std::size_t k = 0; k < clusters.size(); ++k)
    palette[k] = clusters[k].centroid;
  std::vector<std::uint8_t> cell_class(cells.size());
  for (std::size_t i = 0; i < cells.size(); ++i)
    cell_class[i] = static_cast<std::uint8_t>(nearest(cells[i].mean, palette));

  result.class_map.create(height, width);
  for (int y = 0; y < height; ++y)
  {
    std::uint8_t* out = result.class_map.ptr<std::uint8_t>(y);
    const int* cell = pixel_cell.data() + static_cast<std::size_t>(y) * width;
    for (int x = 0; x < width; ++x)
      out[x] = cell_class[rank[cell[x]]];
  }
  result.num_classes = static_cast<int>(palette.size());
  result.palette = std::move(palette);
  return result;
}

}  // namespace omni_topo_slam
