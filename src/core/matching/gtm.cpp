/**
 * @file gtm.cpp
 * @brief Graph Transformation Matching with incremental K-NN graphs and column sums.
 *
 * Per image: an O(n^2) pass over the pairwise distances builds a histogram that locates the
 * median (a second pass selects within the one bin that holds it); each vertex's 2K nearest
 * candidates within eta come from a uniform grid (columns wrap with the panorama). GTM then
 * keeps, per vertex, its K-NN list, its in-neighbours and a queue of replacement candidates, and
 * updates the residual column sums edge by edge as vertices are removed.
 */
#include "omni_topo_slam/core/matching/gtm.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "omni_topo_slam/core/log.h"

namespace omni_topo_slam
{
namespace
{
/// Each vertex keeps its kCandidateFactor * K nearest candidates; a vertex that runs out of them
/// is refilled by another grid query (rare: only removals of its neighbours consume candidates).
constexpr int kCandidateFactor = 2;
/// Bins of the distance histogram that locates the median; only the bin holding it is then
/// searched (std::nth_element on all n(n-1)/2 distances is about 3x slower).
constexpr int kHistogramBins = 2048;
constexpr float kLastBin = static_cast<float>(kHistogramBins - 1);
/// A grid cell has the area that holds kCellCandidates * 2K points at the mean density (measured
/// fastest among 0.25, 0.5 and 1).
constexpr double kCellCandidates = 0.25;
/// The grid never has more than this many cells per point.
constexpr int kMaxCellsPerPoint = 4;
/// Cell edges are trusted only up to this fraction of a cell (float rounding of cell indices).
constexpr float kCellEdgeMargin = 1e-3f;
/// Graph indices into the workspace's two-element arrays.
constexpr int kGraphP = 0;
constexpr int kGraphQ = 1;

/// (squared distance, index) packed so that integer order is distance order, ties to the lower
/// index: non-negative IEEE floats order like their bit patterns.
using Key = std::uint64_t;

Key makeKey(float d2, int j)
{
  std::uint32_t bits = 0;
  std::memcpy(&bits, &d2, sizeof bits);
  return (static_cast<Key>(bits) << 32) | static_cast<std::uint32_t>(j);
}

int keyIndex(Key key)
{
  return static_cast<int>(key & 0xffffffffu);
}

float keyDistance(Key key)
{
  const auto bits = static_cast<std::uint32_t>(key >> 32);
  float d2 = 0.f;
  std::memcpy(&d2, &bits, sizeof d2);
  return d2;
}

/// Inserts `key` into the ascending array best[0..len) of capacity cap, dropping the largest.
void insertCandidate(Key* best, int& len, int cap, Key key)
{
  if (len == cap && key >= best[cap - 1])
    return;
  int pos = len < cap ? len++ : cap - 1;
  while (pos > 0 && best[pos - 1] > key)
  {
    best[pos] = best[pos - 1];
    --pos;
  }
  best[pos] = key;
}

/** @brief The points of one image as arrays, x reduced to [0, wrap) when the image wraps. */
struct PointSet
{
  std::vector<float> x;
  std::vector<float> y;
  float wrap = 0.f;  ///< x period (px), 0 = planar

  int size() const { return static_cast<int>(x.size()); }

  void assign(const std::vector<cv::Point2f>& points, const std::vector<int>& subset, double wrap_width)
  {
    wrap = static_cast<float>(wrap_width);
    const int n = static_cast<int>(subset.size());
    x.resize(n);
    y.resize(n);
    for (int s = 0; s < n; ++s)
    {
      const cv::Point2f& pt = points[subset[s]];
      float px = pt.x;
      if (wrap > 0.f)
      {
        px = std::fmod(px, wrap);
        if (px < 0.f)
          px += wrap;
        if (px >= wrap)  // a tiny negative remainder rounds up to the period
          px = 0.f;
      }
      x[s] = px;
      y[s] = pt.y;
    }
  }

  /// Squared (circular in x) distance between points i and j (the arithmetic of squaredDistances).
  float squaredDistance(int i, int j) const
  {
    float dx = std::fabs(x[j] - x[i]);
    if (wrap > 0.f)
      dx = std::min(dx, wrap - dx);
    const float dy = y[j] - y[i];
    return dx * dx + dy * dy;
  }

  /// out[j - begin] = squared (circular in x) distance from point i to point j, j in [begin, end).
  void squaredDistances(int i, int begin, int end, float* out) const
  {
    const float xi = x[i];
    const float yi = y[i];
    const float* xs = x.data();
    const float* ys = y.data();
    if (wrap > 0.f)
    {
      const float w = wrap;
      for (int j = begin; j < end; ++j)
      {
        float dx = std::fabs(xs[j] - xi);
        dx = std::min(dx, w - dx);
        const float dy = ys[j] - yi;
        out[j - begin] = dx * dx + dy * dy;
      }
    }
    else
    {
      for (int j = begin; j < end; ++j)
      {
        const float dx = std::fabs(xs[j] - xi);
        const float dy = ys[j] - yi;
        out[j - begin] = dx * dx + dy * dy;
      }
    }
  }

  /// An upper bound of every squared distance between the points.
  float maxSquaredDistance() const
  {
    if (x.empty())
      return 0.f;
    const auto [x_min, x_max] = std::minmax_element(x.begin(), x.end());
    const auto [y_min, y_max] = std::minmax_element(y.begin(), y.end());
    float dx = *x_max - *x_min;
    if (wrap > 0.f)
      dx = std::min(dx, wrap / 2.f);
    const float dy = *y_max - *y_min;
    return dx * dx + dy * dy;
  }
};

/**
 * @brief A uniform grid of cells over the points of one image, for nearest-neighbour queries.
 *
 * Columns tile [0, wrap) when the image wraps (column indices then wrap too), otherwise the
 * points' x range. A query visits rings of cells around the query point's cell, nearest first,
 * until the distance to the unvisited cells exceeds the worst candidate kept.
 */
struct CellGrid
{
  int cols = 1;
  int rows = 1;
  float x0 = 0.f;
  float y0 = 0.f;
  float cell_w = 1.f;
  float cell_h = 1.f;
  bool wrap = false;
  std::vector<int> cell_x;  ///< column of each vertex
  std::vector<int> cell_y;  ///< row of each vertex
  std::vector<int> start;   ///< items of cell c are items[start[c] .. start[c + 1])
  std::vector<int> items;   ///< vertices ordered by cell

  /// Builds the grid with cells of about `candidates` points each at the mean density.
  void build(const PointSet& pts, int candidates)
  {
    const int n = pts.size();
    const auto [x_min, x_max] = std::minmax_element(pts.x.begin(), pts.x.end());
    const auto [y_min, y_max] = std::minmax_element(pts.y.begin(), pts.y.end());
    wrap = pts.wrap > 0.f;
    x0 = wrap ? 0.f : *x_min;
    y0 = *y_min;
    const double extent_x = wrap ? pts.wrap : *x_max - *x_min;
    const double extent_y = *y_max - *y_min;
    // Side of a cell holding `candidates` points at the mean density (1-D if the points are).
    const double spread_x = *x_max - *x_min;
    double side = 1.0;
    if (spread_x > 0.0 && extent_y > 0.0)
      side = std::sqrt(kCellCandidates * candidates * spread_x * extent_y / n);
    else if (std::max(spread_x, extent_y) > 0.0)
      side = kCellCandidates * candidates * std::max(spread_x, extent_y) / n;
    cols = static_cast<int>(std::clamp(extent_x / side, 1.0, static_cast<double>(n)));
    const double max_rows = static_cast<double>(kMaxCellsPerPoint) * n / cols;
    rows = static_cast<int>(std::clamp(extent_y / side, 1.0, max_rows));
    cell_w = extent_x > 0.0 ? static_cast<float>(extent_x / cols) : 1.f;
    cell_h = extent_y > 0.0 ? static_cast<float>(extent_y / rows) : 1.f;

    // Counting sort of the vertices by cell.
    cell_x.resize(n);
    cell_y.resize(n);
    start.assign(static_cast<std::size_t>(cols) * rows + 1, 0);
    for (int i = 0; i < n; ++i)
    {
      cell_x[i] = std::min(cols - 1, static_cast<int>((pts.x[i] - x0) / cell_w));
      cell_y[i] = std::min(rows - 1, static_cast<int>((pts.y[i] - y0) / cell_h));
      ++start[cell_y[i] * cols + cell_x[i] + 1];
    }
    std::partial_sum(start.begin(), start.end(), start.begin());
    items.resize(n);
    std::vector<int>& fill = cell_fill;
    fill.assign(start.begin(), start.end() - 1);
    for (int i = 0; i < n; ++i)
      items[fill[cell_y[i] * cols + cell_x[i]]++] = i;
  }

  /**
   * Calls visit(j) for every vertex j of the cells around vertex i (at x = xi, y = yi), ring by
   * ring, until every unvisited cell is farther than sqrt(bound()) — bound() may shrink as
   * vertices are visited.
   */
  template <class Visit, class Bound>
  void forNeighbourhood(int i, float xi, float yi, Visit visit, Bound bound) const
  {
    const int cx = cell_x[i];
    const int cy = cell_y[i];
    // Column offsets that reach every column exactly once (wrap) or stay inside the grid.
    const int ox_min = wrap ? -((cols - 1) / 2) : -cx;
    const int ox_max = wrap ? cols / 2 : cols - 1 - cx;
    const int oy_min = -cy;
    const int oy_max = rows - 1 - cy;
    const int r_max = std::max(std::max(-ox_min, ox_max), std::max(-oy_min, oy_max));
    const float inf = std::numeric_limits<float>::infinity();
    const float margin = kCellEdgeMargin * std::max(cell_w, cell_h);
    const auto visit_cell = [&](int ox, int oy) {
      int col = cx + ox;  // |ox| < cols, so one correction wraps it
      if (col < 0)
        col += cols;
      else if (col >= cols)
        col -= cols;
      const int cell = (cy + oy) * cols + col;
      for (int s = start[cell]; s < start[cell + 1]; ++s)
        visit(items[s]);
    };
    for (int r = 0; r <= r_max; ++r)
    {
      for (int oy = std::max(-r, oy_min); oy <= std::min(r, oy_max); ++oy)
      {
        if (oy == -r || oy == r)
        {
          for (int ox = std::max(-r, ox_min); ox <= std::min(r, ox_max); ++ox)
            visit_cell(ox, oy);
        }
        else
        {
          if (-r >= ox_min)
            visit_cell(-r, oy);
          if (r <= ox_max)
            visit_cell(r, oy);
        }
      }
      // Every unvisited cell lies beyond one edge of the visited block; with wrap, the far side
      // of the circle is also reachable the other way round.
      float gap = inf;
      if (-r - 1 >= ox_min)
        gap = std::min(gap, xi - (x0 + static_cast<float>(cx - r) * cell_w));
      if (r + 1 <= ox_max)
        gap = std::min(gap, x0 + static_cast<float>(cx + r + 1) * cell_w - xi);
      if (wrap && (-r - 1 >= ox_min || r + 1 <= ox_max))
        gap = std::min({ gap, x0 + static_cast<float>(cx + ox_max + 1) * cell_w - xi,
                         xi - (x0 + static_cast<float>(cx + ox_min) * cell_w) });
      if (-r - 1 >= oy_min)
        gap = std::min(gap, yi - (y0 + static_cast<float>(cy - r) * cell_h));
      if (r + 1 <= oy_max)
        gap = std::min(gap, y0 + static_cast<float>(cy + r + 1) * cell_h - yi);
      gap -= margin;
      if (gap > 0.f && gap * gap > bound())
        return;
    }
  }

private:
  std::vector<int> cell_fill;
};

/** @brief The K-NN graph of one image and each vertex's queue of replacement candidates. */
struct KnnGraph
{
  int k = 0;
  int cap = 0;                       ///< candidate slots per vertex
  float eta2 = 0.f;                  ///< squared distance threshold
  std::vector<Key> cand;             ///< n x cap: nearest candidates, nearest first
  std::vector<int> cand_len;         ///< filled slots per vertex
  std::vector<int> cand_pos;         ///< next slot to consider per vertex
  std::vector<char> cand_more;       ///< more candidates within eta may lie beyond the slots
  std::vector<int> out;              ///< n x k out-neighbours (unordered once edited)
  std::vector<int> out_deg;          ///< 0 (disconnected) .. k
  std::vector<std::vector<int>> in;  ///< in-neighbours per vertex

  void reset(int n, int k_nn)
  {
    k = k_nn;
    cap = kCandidateFactor * k_nn;
    cand.resize(static_cast<std::size_t>(n) * cap);
    cand_len.assign(n, 0);
    cand_pos.assign(n, 0);
    cand_more.assign(n, 0);
    out.resize(static_cast<std::size_t>(n) * k);
    out_deg.assign(n, 0);
    if (static_cast<int>(in.size()) < n)
      in.resize(n);
    for (int i = 0; i < n; ++i)
      in[i].clear();
  }

  const int* outBegin(int i) const { return out.data() + static_cast<std::size_t>(i) * k; }
  int* outBegin(int i) { return out.data() + static_cast<std::size_t>(i) * k; }
  Key* candBegin(int i) { return cand.data() + static_cast<std::size_t>(i) * cap; }

  bool hasEdge(int i, int j) const
  {
    const int* o = outBegin(i);
    const int* o_end = o + out_deg[i];
    return std::find(o, o_end, j) != o_end;
  }
};

void throwIfBadParams(const GtmParams& params)
{
  if (params.k < 1 || params.k > kGtmMaxK)
    throw std::invalid_argument(concat("GtmParams.k = ", params.k, " must be in [1, ", kGtmMaxK, "]"));
  if (params.min_matches < 0)
    throw std::invalid_argument(concat("GtmParams.min_matches = ", params.min_matches, " must be >= 0"));
}

void throwIfBadWrap(double wrap_width, const char* name)
{
  if (!std::isfinite(wrap_width) || wrap_width < 0.0)
    throw std::invalid_argument(
        concat("gtmFilter: ", name, " = ", wrap_width, " must be finite and >= 0 (0 = planar)"));
}

}  // namespace

void GtmTrace::clear()
{
  eta_p = 0.0;
  eta_q = 0.0;
  initial_neighbours_p.clear();
  initial_neighbours_q.clear();
  initial_residuals.clear();
  removal_order.clear();
  removal_residuals.clear();
  isolated.clear();
  invalid.clear();
}

/** @brief Both graphs, the residual column sums and scratch buffers of one matcher. */
struct GraphTransformationMatcher::Workspace
{
  bool undirected = false;
  int n = 0;  ///< vertices (valid correspondences)
  std::array<PointSet, 2> points;
  std::array<KnnGraph, 2> graphs;
  std::vector<int> original;  ///< vertex -> caller's index
  std::vector<char> alive;
  std::vector<int> col;                ///< residual column sums
  std::vector<float> row;              ///< one row of distances
  std::vector<int> row_bins;           ///< their histogram bins
  std::vector<std::size_t> histogram;  ///< pairwise squared distances per bin
  std::vector<float> in_bin;           ///< the distances in the median's bin
  std::array<CellGrid, 2> grids;       ///< nearest-neighbour grids per image

  // ---- eta -------------------------------------------------------------------------------------

  /// The squared distance of rank floor(m/2) among the m pairs of image g (the median of squared
  /// distances is the squared median): histogram pass, then nth_element within one bin.
  float medianSquared(int g)
  {
    const PointSet& pts = points[g];
    const float max_d2 = pts.maxSquaredDistance();
    const float bin_scale = max_d2 > 0.f ? static_cast<float>(kHistogramBins) / max_d2 : 0.f;
    const auto bin_of = [bin_scale](float d2) { return static_cast<int>(std::min(d2 * bin_scale, kLastBin)); };
    histogram.assign(kHistogramBins, 0);
    float* d = row.data();
    int* bins = row_bins.data();
    for (int i = 0; i + 1 < n; ++i)
    {
      const int len = n - 1 - i;
      pts.squaredDistances(i, i + 1, n, d);
      for (int j = 0; j < len; ++j)
        bins[j] = bin_of(d[j]);
      for (int j = 0; j < len; ++j)
        ++histogram[bins[j]];
    }
    const std::size_t num_pairs = static_cast<std::size_t>(n) * (n - 1) / 2;
    std::size_t rank = num_pairs / 2;
    int bin = 0;
    while (rank >= histogram[bin])
      rank -= histogram[bin++];

    in_bin.clear();
    for (int i = 0; i + 1 < n; ++i)
    {
      const int len = n - 1 - i;
      pts.squaredDistances(i, i + 1, n, d);
      for (int j = 0; j < len; ++j)
        bins[j] = bin_of(d[j]);
      for (int j = 0; j < len; ++j)
        if (bins[j] == bin)
          in_bin.push_back(d[j]);
    }
    const auto nth = in_bin.begin() + static_cast<std::ptrdiff_t>(rank);
    std::nth_element(in_bin.begin(), nth, in_bin.end());
    return *nth;
  }

  /// Squared eta of image g; `eta` receives eta itself (px).
  float thresholdSquared(int g, GtmThreshold mode, double& eta)
  {
    if (mode == GtmThreshold::Median)
    {
      const float eta2 = medianSquared(g);
      eta = std::sqrt(static_cast<double>(eta2));
      return eta2;
    }
    double sum = 0.0;
    float* d = row.data();
    for (int i = 0; i + 1 < n; ++i)
    {
      points[g].squaredDistances(i, i + 1, n, d);
      for (int j = 0; j < n - 1 - i; ++j)
        sum += std::sqrt(static_cast<double>(d[j]));
    }
    eta = sum / (static_cast<double>(n) * (n - 1) / 2.0);
    return static_cast<float>(eta * eta);
  }

  // ---- candidates ------------------------------------------------------------------------------

  /**
   * Fills vertex i's candidate slots in graph g with its nearest alive vertices whose key is at
   * least `from` (earlier candidates are used up) and whose squared distance is at most eta2.
   */
  void selectCandidates(int g, int i, Key from)
  {
    const PointSet& pts = points[g];
    KnnGraph& graph = graphs[g];
    Key* best = graph.candBegin(i);
    const int cap = graph.cap;
    float bound = graph.eta2;
    int len = 0;
    const auto visit = [&](int j) {
      if (j == i || !alive[j])
        return;
      const float d2 = pts.squaredDistance(i, j);
      if (!(d2 <= bound))
        return;
      const Key key = makeKey(d2, j);
      if (key < from)
        return;
      insertCandidate(best, len, cap, key);
      if (len == cap)
        bound = keyDistance(best[cap - 1]);
    };
    grids[g].forNeighbourhood(i, pts.x[i], pts.y[i], visit, [&bound] { return bound; });
    graph.cand_len[i] = len;
    graph.cand_pos[i] = 0;
    // Full slots: more candidates within eta may lie beyond; the next selection will tell.
    graph.cand_more[i] = len == cap ? 1 : 0;
  }

  /// The next nearest alive vertex within eta that i does not link to yet, or -1 if none is left.
  int nextCandidate(int g, int i)
  {
    KnnGraph& graph = graphs[g];
    for (;;)
    {
      const Key* slots = graph.candBegin(i);
      while (graph.cand_pos[i] < graph.cand_len[i])
      {
        const int j = keyIndex(slots[graph.cand_pos[i]++]);
        if (alive[j])
          return j;
      }
      if (!graph.cand_more[i])
        return -1;
      selectCandidates(g, i, slots[graph.cand_len[i] - 1] + 1);
    }
  }

  // ---- edges and residuals ---------------------------------------------------------------------

  /// A(i, j) of graph g under the configured adjacency.
  bool adjacent(int g, int i, int j) const
  {
    return graphs[g].hasEdge(i, j) || (undirected && graphs[g].hasEdge(j, i));
  }

  /// Updates the column sums after edge i -> j of graph g changed; `before` = A_g(i, j) before.
  void updateResidual(int g, int i, int j, bool before)
  {
    const bool after = adjacent(g, i, j);
    if (after == before)
      return;
    const bool other = adjacent(1 - g, i, j);
    const int delta = after != other ? 1 : -1;
    col[j] += delta;
    if (undirected)  // A(j, i) flipped together with A(i, j)
      col[i] += delta;
  }

  void addEdge(int g, int i, int j)
  {
    const bool before = adjacent(g, i, j);
    KnnGraph& graph = graphs[g];
    graph.outBegin(i)[graph.out_deg[i]++] = j;
    graph.in[j].push_back(i);
    updateResidual(g, i, j, before);
  }

  void removeEdge(int g, int i, int j)
  {
    const bool before = adjacent(g, i, j);
    KnnGraph& graph = graphs[g];
    int* o = graph.outBegin(i);
    int& deg = graph.out_deg[i];
    *std::find(o, o + deg, j) = o[deg - 1];
    --deg;
    std::vector<int>& in_j = graph.in[j];
    *std::find(in_j.rbegin(), in_j.rend(), i) = in_j.back();
    in_j.pop_back();
    updateResidual(g, i, j, before);
  }

  /// All-or-nothing: i lost its K-th neighbour within eta, so it loses every edge, for good.
  void disconnect(int g, int i)
  {
    KnnGraph& graph = graphs[g];
    while (graph.out_deg[i] > 0)
      removeEdge(g, i, graph.outBegin(i)[graph.out_deg[i] - 1]);
    graph.cand_len[i] = 0;
    graph.cand_pos[i] = 0;
    graph.cand_more[i] = 0;
  }

  /// Builds graph g with every vertex alive (eta2 must be set); the other graph may exist.
  void buildGraph(int g)
  {
    KnnGraph& graph = graphs[g];
    for (int i = 0; i < n; ++i)
    {
      selectCandidates(g, i, 0);
      if (graph.cand_len[i] < graph.k)
      {
        disconnect(g, i);  // fewer than K points within eta: no edges at all
        continue;
      }
      const Key* slots = graph.candBegin(i);
      for (int s = 0; s < graph.k; ++s)
        addEdge(g, i, keyIndex(slots[s]));
      graph.cand_pos[i] = graph.k;
    }
  }

  /// Removes vertex j from both graphs; its in-neighbours take their next candidates.
  void removeVertex(int j)
  {
    alive[j] = 0;
    for (int g = kGraphP; g <= kGraphQ; ++g)
    {
      KnnGraph& graph = graphs[g];
      while (graph.out_deg[j] > 0)
        removeEdge(g, j, graph.outBegin(j)[graph.out_deg[j] - 1]);
      std::vector<int>& in_j = graph.in[j];
      while (!in_j.empty())
      {
        const int i = in_j.back();
        removeEdge(g, i, j);
        const int replacement = nextCandidate(g, i);
        if (replacement >= 0)
          addEdge(g, i, replacement);
        else
          disconnect(g, i);
      }
    }
  }

  /// The alive vertex with the largest column sum (lowest index on ties), -1 if all are zero.
  int largestResidual() const
  {
    int best = -1;
    int best_value = 0;
    for (int j = 0; j < n; ++j)
      if (col[j] > best_value && alive[j])
      {
        best = j;
        best_value = col[j];
      }
    return best;
  }

  /// Writes graph g's current K-NN lists into `table` (caller indices, n_caller x K).
  void recordNeighbours(int g, std::vector<int>& table) const
  {
    const KnnGraph& graph = graphs[g];
    for (int i = 0; i < n; ++i)
    {
      if (graph.out_deg[i] == 0)
        continue;
      const int* o = graph.outBegin(i);
      int* dst = table.data() + static_cast<std::size_t>(original[i]) * graph.k;
      for (int s = 0; s < graph.k; ++s)
        dst[s] = original[o[s]];
    }
  }
};

GraphTransformationMatcher::GraphTransformationMatcher(const GtmParams& params)
  : params_(params), ws_(std::make_unique<Workspace>())
{
  throwIfBadParams(params_);
}

GraphTransformationMatcher::~GraphTransformationMatcher() = default;
GraphTransformationMatcher::GraphTransformationMatcher(GraphTransformationMatcher&&) noexcept = default;
GraphTransformationMatcher& GraphTransformationMatcher::operator=(GraphTransformationMatcher&&) noexcept = default;

std::vector<int> GraphTransformationMatcher::filter(const std::vector<cv::Point2f>& p,
                                                    const std::vector<cv::Point2f>& q, double wrap_width_p,
                                                    double wrap_width_q)
{
  if (p.size() != q.size())
    throw std::invalid_argument(concat("gtmFilter: p.size() = ", p.size(), " != q.size() = ", q.size()));
  throwIfBadWrap(wrap_width_p, "wrap_width_p");
  throwIfBadWrap(wrap_width_q, "wrap_width_q");
  trace_.clear();

  const int total = static_cast<int>(p.size());
  std::vector<int> survivors;
  if (!params_.enabled)
  {
    survivors.resize(total);
    std::iota(survivors.begin(), survivors.end(), 0);
    return survivors;
  }
  if (total < params_.min_matches)
    return survivors;

  const int k = params_.k;
  trace_.initial_neighbours_p.assign(static_cast<std::size_t>(total) * k, kGtmNoNeighbour);
  trace_.initial_neighbours_q.assign(static_cast<std::size_t>(total) * k, kGtmNoNeighbour);
  trace_.initial_residuals.assign(total, 0);

  // Correspondences with a non-finite coordinate take no part (they would poison eta).
  Workspace& ws = *ws_;
  ws.original.clear();
  for (int i = 0; i < total; ++i)
  {
    const cv::Point2f& a = p[i];
    const cv::Point2f& b = q[i];
    if (std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(b.x) && std::isfinite(b.y))
      ws.original.push_back(i);
    else
      trace_.invalid.push_back(i);
  }
  ws.n = static_cast<int>(ws.original.size());
  if (ws.n <= k)  // no vertex can have K neighbours
  {
    trace_.isolated = ws.original;
    return survivors;
  }

  ws.undirected = params_.adjacency == GtmAdjacency::Undirected;
  ws.points[kGraphP].assign(p, ws.original, wrap_width_p);
  ws.points[kGraphQ].assign(q, ws.original, wrap_width_q);
  ws.row.resize(ws.n);
  ws.row_bins.resize(ws.n);
  ws.alive.assign(ws.n, 1);
  ws.col.assign(ws.n, 0);
  ws.graphs[kGraphP].reset(ws.n, k);
  ws.graphs[kGraphQ].reset(ws.n, k);
  ws.graphs[kGraphP].eta2 = ws.thresholdSquared(kGraphP, params_.threshold, trace_.eta_p);
  ws.graphs[kGraphQ].eta2 = ws.thresholdSquared(kGraphQ, params_.threshold, trace_.eta_q);
  ws.grids[kGraphP].build(ws.points[kGraphP], ws.graphs[kGraphP].cap);
  ws.grids[kGraphQ].build(ws.points[kGraphQ], ws.graphs[kGraphQ].cap);
  ws.buildGraph(kGraphP);
  ws.buildGraph(kGraphQ);

  ws.recordNeighbours(kGraphP, trace_.initial_neighbours_p);
  ws.recordNeighbours(kGraphQ, trace_.initial_neighbours_q);
  for (int v = 0; v < ws.n; ++v)
    trace_.initial_residuals[ws.original[v]] = ws.col[v];

  // Remove the worst correspondence until both graphs are identical.
  for (int worst = ws.largestResidual(); worst >= 0; worst = ws.largestResidual())
  {
    trace_.removal_order.push_back(ws.original[worst]);
    trace_.removal_residuals.push_back(ws.col[worst]);
    ws.removeVertex(worst);
  }

  // The consensus graph is the same in p and q: keep its vertices that have an edge.
  const KnnGraph& consensus = ws.graphs[kGraphP];
  for (int v = 0; v < ws.n; ++v)
  {
    if (!ws.alive[v])
      continue;
    const bool has_edge = consensus.out_deg[v] > 0 || !consensus.in[v].empty();
    (has_edge ? survivors : trace_.isolated).push_back(ws.original[v]);
  }
  return survivors;
}

std::vector<int> gtmFilter(const std::vector<cv::Point2f>& p, const std::vector<cv::Point2f>& q,
                           const GtmParams& params, double wrap_width_p, double wrap_width_q)
{
  GraphTransformationMatcher matcher(params);
  return matcher.filter(p, q, wrap_width_p, wrap_width_q);
}

}  // namespace omni_topo_slam
