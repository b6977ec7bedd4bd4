/**
 * @file scene.h
 * @brief The evaluation's shared ground work (private to src/eval): the ground truth in dense
 * form, the revisit relation, the greedy R-cover and the map's frames as scored. metrics.cpp,
 * loop_closures.cpp and sweeps.cpp build their figures on it; the definitions are metrics.h's.
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>
#include <vector>

#include "omni_topo_slam/core/mapping/map_snapshot.h"
#include "omni_topo_slam/eval/ground_truth.h"
#include "omni_topo_slam/eval/metrics.h"

namespace omni_topo_slam
{
namespace scoring
{
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr int kNoSlot = -1;  ///< lap slot of a frame whose lap is unknown
constexpr int kNoNode = -1;  ///< dense node index of an unassigned frame

inline double ratio(std::size_t numerator, std::size_t denominator)
{
  return denominator == 0 ? kNaN : static_cast<double>(numerator) / static_cast<double>(denominator);
}

/** A position in the plane (m), the map frame's x and y. */
struct Point
{
  double x = 0.0;
  double y = 0.0;
};

inline double squaredDistance(const Point& a, const Point& b)
{
  const double dx = a.x - b.x;
  const double dy = a.y - b.y;
  return dx * dx + dy * dy;
}

/**
 * Buckets items by square cells of side `cell`: every item within `cell` of a point lies in the
 * 3x3 block of cells around the point's cell.
 */
class CellGrid
{
public:
  explicit CellGrid(double cell) : cell_(cell) {}

  void insert(int item, const Point& p) { cells_[key(p)].push_back(item); }

  /// Calls `visit(items)` for each non-empty cell of the 3x3 block around `p`.
  template <class Visit>
  void forEachNeighbourCell(const Point& p, Visit&& visit) const
  {
    const std::int64_t cx = cellIndex(p.x);
    const std::int64_t cy = cellIndex(p.y);
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
      {
        const auto it = cells_.find(pack(cx + dx, cy + dy));
        if (it != cells_.end())
          visit(it->second);
      }
  }

  /// Orders the items inside every cell.
  template <class Less>
  void sortCells(Less&& less)
  {
    for (auto& cell : cells_)
      std::sort(cell.second.begin(), cell.second.end(), less);
  }

private:
  std::int64_t cellIndex(double v) const { return static_cast<std::int64_t>(std::floor(v / cell_)); }
  std::uint64_t key(const Point& p) const { return pack(cellIndex(p.x), cellIndex(p.y)); }
  static std::uint64_t pack(std::int64_t cx, std::int64_t cy)
  {
    return (static_cast<std::uint64_t>(cx) << 32) ^ static_cast<std::uint32_t>(cy);
  }

  double cell_;
  std::unordered_map<std::uint64_t, std::vector<int>> cells_;
};

/** The ground truth in dense form: frame i of every vector is the i-th frame in frame order. */
struct Scene
{
  EvalParams params;
  std::vector<GroundTruthFrame> truth;
  std::vector<Point> position;
  std::vector<int> lap_slot;  ///< index into `laps`, kNoSlot if unknown
  std::vector<int> laps;      ///< distinct known laps, ascending
  std::unordered_map<FrameIndex, int> dense;

  std::size_t size() const { return truth.size(); }
  double stamp(int i) const { return truth[i].stamp; }
  int find(FrameIndex frame) const
  {
    const auto it = dense.find(frame);
    return it == dense.end() ? -1 : it->second;
  }
};

/// The ground truth sorted by frame, checked (finite values, no frame twice), with its laps.
/// @throws std::invalid_argument for bad params or a bad ground truth.
Scene makeScene(const std::vector<GroundTruthFrame>& truth, const EvalParams& params);

/// Per frame: is it a ground-truth revisit (an earlier frame within R, at least T older)?
std::vector<char> groundTruthRevisits(const Scene& scene);

/// How many frames `revisit` (groundTruthRevisits's result) marks as revisits.
std::size_t countRevisits(const std::vector<char>& revisit);

/// Is `match` a correct revisit partner of `query` (within R, at least T older)?
bool isRevisitPair(const Scene& scene, int query, int match);

/** A greedy R-cover: centres in frame order, then every frame joins its nearest centre. */
struct Cover
{
  std::vector<int> centres;  ///< frames (dense) that opened a cell, in opening order
  std::vector<int> cell_of;  ///< per frame of the input list: its nearest centre's cell
};

/// Covers the route of `frames` (dense indices in frame order).
Cover greedyCover(const Scene& scene, const std::vector<int>& frames);

/** The map's nodes restricted to the frames the ground truth knows. */
struct Assignment
{
  std::vector<int> node_of;               ///< per frame: dense node, kNoNode if unassigned
  std::vector<std::vector<int>> members;  ///< per dense node: scored frames, frame order
  std::unordered_map<PlaceId, int> dense_node;
  std::size_t frames_without_truth = 0;
};

/// The map's members restricted to the frames the ground truth knows.
/// @throws std::invalid_argument if the map lists a node twice or a frame in two nodes.
Assignment assignFrames(const MapSnapshot& map, const Scene& scene);

/** Per frame: does the map predict a revisit, and is the prediction correct? */
struct Predictions
{
  std::vector<char> predicted;
  std::vector<char> correct;
};

/// Each scored frame's prediction: an older member at least T before it, correct within R.
Predictions predictRevisits(const Scene& scene, const Assignment& a);

}  // namespace scoring
}  // namespace omni_topo_slam
