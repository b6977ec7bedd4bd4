/**
 * @file region_merge.cpp
 * @brief Histogram-distance region merging on a region adjacency graph (see region_merge.h).
 */
#include "omni_topo_slam/core/segmentation/region_merge.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <queue>
#include <stdexcept>
#include <vector>

#include "omni_topo_slam/core/segmentation/union_find.h"

namespace omni_topo_slam
{
namespace
{
/// A candidate merge, valid while both regions still have the versions it was computed with.
struct MergeCandidate
{
  double distance;
  int a;
  int b;
  int version_a;
  int version_b;
  bool operator>(const MergeCandidate& o) const
  {
    if (distance != o.distance)
      return distance > o.distance;
    if (a != o.a)
      return a > o.a;
    return b > o.b;
  }
};

class RegionGraph
{
public:
  RegionGraph(const RegionMap& regions, const cv::Mat1b& class_map, bool wrap)
  {
    const int num_regions = regions.num_regions;
    double max_class = 0.0;
    cv::minMaxLoc(class_map, nullptr, &max_class);
    num_classes_ = static_cast<int>(max_class) + 1;
    histogram_.assign(static_cast<std::size_t>(num_regions) * num_classes_, 0);
    size_.assign(num_regions, 0);
    version_.assign(num_regions, 0);
    alive_.assign(num_regions, 1);
    neighbours_.resize(num_regions);

    const int width = regions.labels.cols;
    const int height = regions.labels.rows;
    std::vector<std::uint64_t> pairs;
    auto addPair = [&](int a, int b) {
      if (a == b)
        return;
      if (a > b)
        std::swap(a, b);
      pairs.push_back((static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b));
    };
    for (int y = 0; y < height; ++y)
    {
      const int* row = regions.labels.ptr<int>(y);
      const int* below = y + 1 < height ? regions.labels.ptr<int>(y + 1) : nullptr;
      const std::uint8_t* cls = class_map.ptr<std::uint8_t>(y);
      for (int x = 0; x < width; ++x)
      {
        const int r = row[x];
        ++histogram_[static_cast<std::size_t>(r) * num_classes_ + cls[x]];
        ++size_[r];
        if (x + 1 < width)
          addPair(r, row[x + 1]);
        else if (wrap && width > 1)
          addPair(r, row[0]);
        if (below)
          addPair(r, below[x]);
      }
    }
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    for (const std::uint64_t pr : pairs)
    {
      const int a = static_cast<int>(pr >> 32);
      const int b = static_cast<int>(pr & 0xffffffffu);
      neighbours_[a].push_back(b);
      neighbours_[b].push_back(a);
    }
    for (auto& list : neighbours_)
      std::sort(list.begin(), list.end());
    pairs_ = std::move(pairs);
  }

  /// Merges closest adjacent pairs while their distance is below `threshold`; returns the sets.
  UnionFind merge(double threshold)
  {
    const int num_regions = static_cast<int>(size_.size());
    UnionFind uf(num_regions);
    std::priority_queue<MergeCandidate, std::vector<MergeCandidate>, std::greater<MergeCandidate>> heap;
    for (const std::uint64_t pr : pairs_)
    {
      const int a = static_cast<int>(pr >> 32);
      const int b = static_cast<int>(pr & 0xffffffffu);
      push(heap, a, b, threshold);
    }
    while (!heap.empty())
    {
      const MergeCandidate c = heap.top();
      heap.pop();
      if (!alive_[c.a] || !alive_[c.b] || version_[c.a] != c.version_a || version_[c.b] != c.version_b)
        continue;  // stale: one of the regions changed since
      // Merge b into a (a < b keeps the surviving index deterministic).
      const int a = c.a;
      const int b = c.b;
      uf.unite(a, b);
      alive_[b] = 0;
      ++version_[a];
      size_[a] += size_[b];
      for (int k = 0; k < num_classes_; ++k)
        histogram_[static_cast<std::size_t>(a) * num_classes_ + k] +=
            histogram_[static_cast<std::size_t>(b) * num_classes_ + k];
      std::vector<int> merged;
      std::set_union(neighbours_[a].begin(), neighbours_[a].end(), neighbours_[b].begin(), neighbours_[b].end(),
                     std::back_inserter(merged));
      merged.erase(std::remove_if(merged.begin(), merged.end(), [&](int v) { return v == a || v == b; }), merged.end());
      neighbours_[a] = std::move(merged);
      neighbours_[b].clear();
      for (const int v : neighbours_[a])
      {
        // v's list: drop b, make sure a is present (kept sorted).
        auto& list = neighbours_[v];
        list.erase(std::remove(list.begin(), list.end(), b), list.end());
        const auto it = std::lower_bound(list.begin(), list.end(), a);
        if (it == list.end() || *it != a)
          list.insert(it, a);
        push(heap, std::min(a, v), std::max(a, v), threshold);
      }
    }
    return uf;
  }

private:
  double distance(int a, int b) const
  {
    const std::int32_t* ha = &histogram_[static_cast<std::size_t>(a) * num_classes_];
    const std::int32_t* hb = &histogram_[static_cast<std::size_t>(b) * num_classes_];
    const double ia = 1.0 / size_[a];
    const double ib = 1.0 / size_[b];
    double sum = 0.0;
    for (int k = 0; k < num_classes_; ++k)
    {
      const double d = ha[k] * ia - hb[k] * ib;
      sum += d * d;
    }
    return std::sqrt(sum);
  }

  template <class Heap>
  void push(Heap& heap, int a, int b, double threshold) const
  {
    const double d = distance(a, b);
    if (d < threshold)
      heap.push({ d, a, b, version_[a], version_[b] });
  }

  int num_classes_ = 0;
  std::vector<std::int32_t> histogram_;
  std::vector<std::int64_t> size_;
  std::vector<int> version_;
  std::vector<std::uint8_t> alive_;
  std::vector<std::vector<int>> neighbours_;
  std::vector<std::uint64_t> pairs_;
};

}  // namespace

RegionMap mergeRegions(const RegionMap& regions, const cv::Mat1b& class_map, double threshold, bool wrap)
{
  if (regions.labels.size() != class_map.size())
    throw std::invalid_argument("mergeRegions: label map and class map differ in size");
  RegionMap result;
  if (regions.labels.empty() || regions.num_regions <= 0)
    return result;

  RegionGraph graph(regions, class_map, wrap);
  UnionFind uf = graph.merge(threshold);

  std::vector<int> remap(regions.num_regions, -1);
  result.labels.create(regions.labels.size());
  int next = 0;
  for (int y = 0; y < regions.labels.rows; ++y)
  {
    const int* in = regions.labels.ptr<int>(y);
    int* out = result.labels.ptr<int>(y);
    for (int x = 0; x < regions.labels.cols; ++x)
    {
      int& m = remap[uf.find(in[x])];
      if (m < 0)
        m = next++;
      out[x] = m;
    }
  }
  result.num_regions = next;
  return result;
}

}  // namespace omni_topo_slam
