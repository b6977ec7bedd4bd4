/**
 * @file region_growing.cpp
 * @brief JSEG valley determination, valley growing and the multiscale loop (see region_growing.h).
 */
#include "omni_topo_slam/core/segmentation/region_growing.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <queue>
#include <stdexcept>

#include "omni_topo_slam/core/segmentation/union_find.h"

namespace omni_topo_slam
{
namespace
{
constexpr int kNumLevels = static_cast<int>(kValleyThresholdFactors.size());
constexpr int kUnassigned = -1;
constexpr int kNoSeed = -1;
constexpr int kManySeeds = -2;

/// The pixel grid with 4-neighbourhoods whose x wraps (panorama) or stops at the borders.
class Grid
{
public:
  Grid(int width, int height, bool wrap)
    : width_(width), height_(height), wrap_(wrap && width > 1), edge_(width * height, 0)
  {
    // Which image borders each pixel touches, so that random-access neighbour visits need no
    // division to recover (x, y).
    for (int y = 0; y < height; ++y)
    {
      const std::uint8_t row_edge = (y == 0 ? kTopEdge : 0) | (y + 1 == height ? kBottomEdge : 0);
      for (int x = 0; x < width; ++x)
        edge_[y * width + x] = row_edge | (x == 0 ? kLeftEdge : 0) | (x + 1 == width ? kRightEdge : 0);
    }
  }

  int width() const { return width_; }
  int height() const { return height_; }
  int size() const { return width_ * height_; }

  /**
   * Calls f(q) for the neighbours of p = (x, y) in the order left, right, up, down, and
   * on_border() once for each missing neighbour (outside the image).
   */
  template <class F, class B>
  void forEachNeighbour(int x, int y, int p, F&& f, B&& on_border) const
  {
    if (x > 0)
      f(p - 1);
    else if (wrap_)
      f(p + width_ - 1);
    else
      on_border();
    if (x + 1 < width_)
      f(p + 1);
    else if (wrap_)
      f(p - width_ + 1);
    else
      on_border();
    if (y > 0)
      f(p - width_);
    else
      on_border();
    if (y + 1 < height_)
      f(p + width_);
    else
      on_border();
  }

  template <class F>
  void forEachNeighbour(int x, int y, int p, F&& f) const
  {
    forEachNeighbour(x, y, p, f, [] {});
  }

  /// The same for a pixel given by its index only.
  template <class F>
  void forEachNeighbour(int p, F&& f) const
  {
    const std::uint8_t e = edge_[p];
    if (!(e & kLeftEdge))
      f(p - 1);
    else if (wrap_)
      f(p + width_ - 1);
    if (!(e & kRightEdge))
      f(p + 1);
    else if (wrap_)
      f(p - width_ + 1);
    if (!(e & kTopEdge))
      f(p - width_);
    if (!(e & kBottomEdge))
      f(p + width_);
  }

  /**
   * Connected components (4-neighbourhood, wrapping) of the pixels with active[p] != 0 that
   * share the same group[p]: one raster pass joining each pixel with its left and upper
   * neighbours and, at the last column, with the first column of its row.
   */
  void components(const std::vector<std::uint8_t>& active, const std::vector<int>& group, UnionFind& uf) const
  {
    uf.reset(size());
    for (int y = 0; y < height_; ++y)
    {
      const int row = y * width_;
      for (int x = 0; x < width_; ++x)
      {
        const int p = row + x;
        if (!active[p])
          continue;
        if (x > 0 && active[p - 1] && group[p - 1] == group[p])
          uf.unite(p, p - 1);
        if (y > 0 && active[p - width_] && group[p - width_] == group[p])
          uf.unite(p, p - width_);
        if (wrap_ && x == width_ - 1 && active[row] && group[row] == group[p])
          uf.unite(p, row);
      }
    }
  }

private:
  enum : std::uint8_t
  {
    kLeftEdge = 1,
    kRightEdge = 2,
    kTopEdge = 4,
    kBottomEdge = 8
  };
  int width_;
  int height_;
  bool wrap_;
  std::vector<std::uint8_t> edge_;
};

/// Exact mean and standard deviation of integer samples (sums kept in 64/128 bits).
struct IntStats
{
  std::int64_t n = 0;
  std::int64_t sum = 0;
  __int128 sum_sq = 0;

  void add(std::int64_t v)
  {
    ++n;
    sum += v;
    sum_sq += static_cast<__int128>(v) * v;
  }
  double mean() const { return n > 0 ? static_cast<double>(sum) / static_cast<double>(n) : 0.0; }
  double stddev() const
  {
    if (n <= 1)
      return 0.0;
    const __int128 n2_var = static_cast<__int128>(n) * sum_sq - static_cast<__int128>(sum) * sum;
    return std::sqrt(static_cast<double>(n2_var)) / static_cast<double>(n);
  }
};

/// Priority-flood entry, ordered by J, then the distance in steps from the seeds, then pixel index.
struct FloodEntry
{
  std::uint64_t key;  ///< J (fixed point, >= 0) in the high 32 bits, steps in the low 32
  std::int32_t pixel;
  bool operator>(const FloodEntry& o) const { return key != o.key ? key > o.key : pixel > o.pixel; }
};

inline FloodEntry floodEntry(std::int32_t j, std::uint32_t steps, int pixel)
{
  return { (static_cast<std::uint64_t>(static_cast<std::uint32_t>(j)) << 32) | steps, pixel };
}

/// One scale of refinement of all current regions; buffers are reused across scales.
class ScaleRefiner
{
public:
  explicit ScaleRefiner(const Grid& grid) : grid_(grid), uf_(grid.size())
  {
    const int n = grid.size();
    level_.resize(n);
    active_.resize(n);
    new_label_.resize(n);
    seed_of_.resize(n);
    border_.resize(n);
  }

  /**
   * Refines the regions `labels` (0..num_regions-1) at one scale. Returns the new number of
   * regions; `labels` is overwritten.
   */
  int refine(std::vector<int>& labels, int num_regions, const int* j_scale, const int* j_next, const int* j_finest,
             int min_valley)
  {
    const int n = grid_.size();
    const std::vector<int>& parent = labels;

    // --- Valley determination: per region the threshold level of each pixel --------------
    std::vector<IntStats> stats(num_regions);
    for (int p = 0; p < n; ++p)
      stats[parent[p]].add(j_scale[p]);
    std::vector<std::array<double, kNumLevels>> threshold(num_regions);
    for (int r = 0; r < num_regions; ++r)
    {
      const double mu = stats[r].mean();
      const double sigma = stats[r].stddev();
      for (int k = 0; k < kNumLevels; ++k)
        threshold[r][k] = mu + kValleyThresholdFactors[k] * sigma;
    }
    std::array<int, kNumLevels + 2> bucket_start{};
    for (int p = 0; p < n; ++p)
    {
      const auto& t = threshold[parent[p]];
      int k = 0;
      while (k < kNumLevels && !(j_scale[p] <= t[k]))
        ++k;
      level_[p] = static_cast<std::uint8_t>(k);
      ++bucket_start[k + 1];
    }
    for (int k = 0; k <= kNumLevels; ++k)
      bucket_start[k + 1] += bucket_start[k];
    std::vector<int> by_level(bucket_start[kNumLevels]);
    {
      std::array<int, kNumLevels + 1> fill{};
      std::copy(bucket_start.begin(), bucket_start.begin() + kNumLevels + 1, fill.begin());
      for (int p = 0; p < n; ++p)
        if (level_[p] < kNumLevels)
          by_level[fill[level_[p]]++] = p;
    }

    // Valley counts for all six thresholds at once: pixels are activated level by level and
    // joined to active neighbours of the same region; big[r] counts components >= min_valley.
    std::vector<std::array<int, kNumLevels>> valleys(num_regions);
    std::vector<int> big(num_regions, 0);
    std::fill(active_.begin(), active_.end(), 0);
    for (int k = 0; k < kNumLevels; ++k)
    {
      for (int i = bucket_start[k]; i < bucket_start[k + 1]; ++i)
      {
        const int p = by_level[i];
        const int r = parent[p];
        uf_.makeSet(p);
        active_[p] = 1;
        big[r] += (1 >= min_valley);
        grid_.forEachNeighbour(p, [&](int q) {
          if (!active_[q] || parent[q] != r)
            return;
          const int a = uf_.find(p);
          const int b = uf_.find(q);
          if (a == b)
            return;
          const int sa = uf_.rootSize(a);
          const int sb = uf_.rootSize(b);
          big[r] += (sa + sb >= min_valley) - (sa >= min_valley) - (sb >= min_valley);
          uf_.unite(a, b);
        });
      }
      for (int r = 0; r < num_regions; ++r)
        valleys[r][k] = big[r];
    }
    std::vector<int> best_level(num_regions, 0);
    std::vector<int> num_seeds(num_regions, 0);
    bool any_split = false;
    for (int r = 0; r < num_regions; ++r)
    {
      const auto& v = valleys[r];
      best_level[r] = static_cast<int>(std::max_element(v.begin(), v.end()) - v.begin());
      num_seeds[r] = v[best_level[r]];
      any_split |= num_seeds[r] >= 2;
    }
    if (!any_split)
      return num_regions;

    // --- Seeds: valleys at each region's best level; regions with < 2 valleys stay whole ---
    for (int p = 0; p < n; ++p)
      active_[p] = num_seeds[parent[p]] >= 2 && level_[p] <= best_level[parent[p]];
    grid_.components(active_, parent, uf_);
    std::vector<int> kept_label(num_regions, kUnassigned);
    std::fill(seed_of_.begin(), seed_of_.end(), kUnassigned);  // label of each component root
    int next = 0;
    for (int p = 0; p < n; ++p)
    {
      const int r = parent[p];
      int& out = new_label_[p];
      out = kUnassigned;
      if (num_seeds[r] < 2)
      {
        if (kept_label[r] == kUnassigned)
          kept_label[r] = next++;
        out = kept_label[r];
      }
      else if (active_[p])
      {
        const int root = uf_.find(p);
        if (uf_.rootSize(root) >= min_valley)
        {
          if (seed_of_[root] == kUnassigned)
            seed_of_[root] = next++;
          out = seed_of_[root];
        }
      }
    }

    // --- Growing -------------------------------------------------------------------------
    // a. Holes: unassigned components enclosed by a single seed.
    for (int p = 0; p < n; ++p)
      active_[p] = new_label_[p] == kUnassigned;
    absorbComponents(parent, /*enclosed_only=*/true);
    // b, c. Growing areas below the mean J of the unassigned pixels, at this and the next scale.
    absorbBelowMean(parent, num_regions, j_scale);
    absorbBelowMean(parent, num_regions, j_next);
    // d. Pixel-wise growth at the finest scale.
    flood(parent, j_finest);
    next = labelLeftovers(parent, next);

    labels.swap(new_label_);
    new_label_.resize(n);
    return next;
  }

private:
  /**
   * Components of the active pixels (within one parent region each) that touch exactly one
   * seed join it; with `enclosed_only` a component touching the image's top/bottom border (or the
   * left/right one without wrap) or another region is left alone (it is not a hole).
   */
  void absorbComponents(const std::vector<int>& parent, bool enclosed_only)
  {
    const int n = grid_.size();
    const int width = grid_.width();
    grid_.components(active_, parent, uf_);
    for (int p = 0; p < n; ++p)
      if (active_[p] && uf_.find(p) == p)
      {
        seed_of_[p] = kNoSeed;
        border_[p] = 0;
      }
    for (int y = 0; y < grid_.height(); ++y)
      for (int x = 0; x < width; ++x)
      {
        const int p = y * width + x;
        if (!active_[p])
          continue;
        const int root = uf_.find(p);
        grid_.forEachNeighbour(
            x, y, p,
            [&](int q) {
              if (parent[q] != parent[p])
              {
                border_[root] = 1;
                return;
              }
              const int s = new_label_[q];
              if (s == kUnassigned || active_[q])
                return;
              int& seed = seed_of_[root];
              seed = (seed == kNoSeed || seed == s) ? s : kManySeeds;
            },
            [&] { border_[root] = 1; });
      }
    for (int p = 0; p < n; ++p)
    {
      if (!active_[p])
        continue;
      const int root = uf_.find(p);
      const int seed = seed_of_[root];
      if (seed >= 0 && !(enclosed_only && border_[root]))
        new_label_[p] = seed;
    }
  }

  /// Growing areas: unassigned pixels with J below their region's unassigned mean.
  void absorbBelowMean(const std::vector<int>& parent, int num_regions, const int* jimage)
  {
    const int n = grid_.size();
    std::vector<std::int64_t> count(num_regions, 0), sum(num_regions, 0);
    for (int p = 0; p < n; ++p)
      if (new_label_[p] == kUnassigned)
      {
        ++count[parent[p]];
        sum[parent[p]] += jimage[p];
      }
    // J < sum / count, compared exactly as J * count < sum.
    for (int p = 0; p < n; ++p)
      active_[p] =
          new_label_[p] == kUnassigned && static_cast<std::int64_t>(jimage[p]) * count[parent[p]] < sum[parent[p]];
    absorbComponents(parent, /*enclosed_only=*/false);
  }

  /// Priority flood of the unassigned pixels from the assigned ones, within each parent region.
  void flood(const std::vector<int>& parent, const int* jimage)
  {
    const int width = grid_.width();
    std::vector<FloodEntry> heap_storage;
    heap_storage.reserve(grid_.size() / 8);
    std::priority_queue<FloodEntry, std::vector<FloodEntry>, std::greater<FloodEntry>> queue(std::greater<FloodEntry>(),
                                                                                             std::move(heap_storage));
    std::fill(active_.begin(), active_.end(), 0);  // here: "queued"
    for (int y = 0; y < grid_.height(); ++y)
      for (int x = 0; x < width; ++x)
      {
        const int p = y * width + x;
        if (new_label_[p] != kUnassigned)
          continue;
        bool touches = false;
        grid_.forEachNeighbour(x, y, p,
                               [&](int q) { touches |= parent[q] == parent[p] && new_label_[q] != kUnassigned; });
        if (touches)
        {
          queue.push(floodEntry(jimage[p], 1, p));
          active_[p] = 1;
        }
      }
    while (!queue.empty())
    {
      const FloodEntry e = queue.top();
      queue.pop();
      const int p = e.pixel;
      const int region = parent[p];
      // Join the neighbouring region whose pixel has the lowest J (ties: first direction).
      int best = -1;
      grid_.forEachNeighbour(p, [&](int q) {
        if (parent[q] == region && new_label_[q] != kUnassigned && (best < 0 || jimage[q] < jimage[best]))
          best = q;
      });
      new_label_[p] = new_label_[best];
      const std::uint32_t steps = static_cast<std::uint32_t>(e.key & 0xffffffffu) + 1;
      grid_.forEachNeighbour(p, [&](int q) {
        if (parent[q] == region && new_label_[q] == kUnassigned && !active_[q])
        {
          active_[q] = 1;
          queue.push(floodEntry(jimage[q], steps, q));
        }
      });
    }
  }

  /// Pixels no seed could reach (only possible in a disconnected region) become regions of their own.
  int labelLeftovers(const std::vector<int>& parent, int next)
  {
    const int n = grid_.size();
    bool any = false;
    for (int p = 0; p < n; ++p)
    {
      active_[p] = new_label_[p] == kUnassigned;
      any |= active_[p] != 0;
    }
    if (!any)
      return next;
    grid_.components(active_, parent, uf_);
    std::fill(seed_of_.begin(), seed_of_.end(), kUnassigned);
    for (int p = 0; p < n; ++p)
      if (active_[p])
      {
        const int root = uf_.find(p);
        if (seed_of_[root] == kUnassigned)
          seed_of_[root] = next++;
        new_label_[p] = seed_of_[root];
      }
    return next;
  }

  const Grid& grid_;
  UnionFind uf_;
  std::vector<std::uint8_t> level_;
  std::vector<std::uint8_t> active_;
  std::vector<int> new_label_;
  std::vector<int> seed_of_;
  std::vector<std::uint8_t> border_;
};

}  // namespace

std::vector<int> requiredJImageScales(const GrowthParams& params)
{
  const int finest = params.start_scale - params.num_scales + 1;
  std::vector<int> scales;
  for (int s = 1; s <= params.start_scale; ++s)
    if (s == 1 || s >= finest - 1)
      scales.push_back(s);  // the valley scales, the next smaller one (step c) and scale 1 (step d)
  return scales;
}

RegionMap growRegions(const std::vector<cv::Mat1i>& jimages, const GrowthParams& params)
{
  if (params.start_scale < 1 || params.num_scales < 1 || params.num_scales > params.start_scale)
    throw std::invalid_argument(
        "growRegions: need 1 <= num_scales <= start_scale (scales run from start_scale down to 1)");
  if (!(params.valley_size_factor > 0.0))
    throw std::invalid_argument("growRegions: valley_size_factor must be > 0");
  const std::vector<int> needed = requiredJImageScales(params);
  if (static_cast<int>(jimages.size()) < params.start_scale)
    throw std::invalid_argument("growRegions: jimages must hold the J-images up to start_scale");
  const cv::Size size = jimages[0].size();
  for (const int s : needed)
    if (jimages[s - 1].size() != size || !jimages[s - 1].isContinuous())
      throw std::invalid_argument("growRegions: the J-images must be continuous and of one size");
  RegionMap result;
  if (size.area() == 0)
    return result;

  const Grid grid(size.width, size.height, params.wrap);
  ScaleRefiner refiner(grid);
  std::vector<int> labels(grid.size(), 0);
  int num_regions = 1;
  const int finest = params.start_scale - params.num_scales + 1;
  for (int s = params.start_scale; s >= finest; --s)
  {
    const int* j_scale = jimages[s - 1].ptr<int>();
    const int* j_next = jimages[std::max(s - 2, 0)].ptr<int>();
    const int min_valley = std::max(1, static_cast<int>(std::lround(minValleySize(s) * params.valley_size_factor)));
    num_regions = refiner.refine(labels, num_regions, j_scale, j_next, jimages[0].ptr<int>(), min_valley);
  }

  // Number the labels in raster order of first appearance.
  std::vector<int> remap(num_regions, kUnassigned);
  result.labels.create(size);
  int* out = result.labels.ptr<int>();
  int next = 0;
  for (int p = 0; p < grid.size(); ++p)
  {
    int& m = remap[labels[p]];
    if (m == kUnassigned)
      m = next++;
    out[p] = m;
  }
  result.num_regions = next;
  return result;
}

}  // namespace omni_topo_slam
