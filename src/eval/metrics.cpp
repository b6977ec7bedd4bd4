#include "omni_topo_slam/eval/metrics.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <map>
#include <numeric>
#include <stdexcept>
#include <string_view>
#include <unordered_map>
#include <utility>

#include <nlohmann/json.hpp>

#include "omni_topo_slam/core/storage/atomic_file.h"

namespace omni_topo_slam
{
namespace
{
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr int kNoSlot = -1;  ///< lap slot of a frame whose lap is unknown
constexpr int kNoNode = -1;  ///< dense node index of an unassigned frame

double ratio(std::size_t numerator, std::size_t denominator)
{
  return denominator == 0 ? kNaN : static_cast<double>(numerator) / static_cast<double>(denominator);
}

struct Point
{
  double x = 0.0;
  double y = 0.0;
};

double squaredDistance(const Point& a, const Point& b)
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

Scene makeScene(const std::vector<GroundTruthFrame>& truth, const EvalParams& params)
{
  params.validate();
  Scene scene;
  scene.params = params;
  scene.truth = truth;
  std::stable_sort(scene.truth.begin(), scene.truth.end(),
                   [](const GroundTruthFrame& l, const GroundTruthFrame& r) { return l.frame < r.frame; });
  const std::size_t n = scene.truth.size();
  scene.position.resize(n);
  scene.dense.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
  {
    const GroundTruthFrame& f = scene.truth[i];
    if (!std::isfinite(f.stamp) || !std::isfinite(f.pose.x) || !std::isfinite(f.pose.y))
      throw std::invalid_argument("ground truth of frame " + std::to_string(f.frame) + " holds a non-finite value");
    if (!scene.dense.emplace(f.frame, static_cast<int>(i)).second)
      throw std::invalid_argument("ground truth lists frame " + std::to_string(f.frame) + " twice");
    scene.position[i] = { f.pose.x, f.pose.y };
    if (f.lap >= 0)
      scene.laps.push_back(f.lap);
  }
  std::sort(scene.laps.begin(), scene.laps.end());
  scene.laps.erase(std::unique(scene.laps.begin(), scene.laps.end()), scene.laps.end());
  scene.lap_slot.resize(n, kNoSlot);
  for (std::size_t i = 0; i < n; ++i)
    if (scene.truth[i].lap >= 0)
      scene.lap_slot[i] = static_cast<int>(
          std::lower_bound(scene.laps.begin(), scene.laps.end(), scene.truth[i].lap) - scene.laps.begin());
  return scene;
}

/// Per frame: is it a ground-truth revisit (an earlier frame within R, at least T older)?
std::vector<char> groundTruthRevisits(const Scene& scene)
{
  const double r2 = scene.params.radius * scene.params.radius;
  CellGrid grid(scene.params.radius);
  for (std::size_t i = 0; i < scene.size(); ++i)
    grid.insert(static_cast<int>(i), scene.position[i]);
  // Oldest first in every cell, so a scan stops at the first frame that is too recent.
  grid.sortCells([&](int a, int b) { return scene.stamp(a) < scene.stamp(b); });

  std::vector<char> revisit(scene.size(), 0);
  for (std::size_t q = 0; q < scene.size(); ++q)
  {
    const double latest = scene.stamp(q) - scene.params.min_gap;
    grid.forEachNeighbourCell(scene.position[q], [&](const std::vector<int>& cell) {
      for (int m : cell)
      {
        if (revisit[q] || scene.stamp(m) > latest)
          return;
        if (squaredDistance(scene.position[q], scene.position[m]) <= r2)
          revisit[q] = 1;
      }
    });
  }
  return revisit;
}

/** A greedy R-cover: centres in frame order, then every frame joins its nearest centre. */
struct Cover
{
  std::vector<int> centres;  ///< frames (dense) that opened a cell, in opening order
  std::vector<int> cell_of;  ///< per frame of the input list: its nearest centre's cell
};

/// Covers the route of `frames` (dense indices in frame order).
Cover greedyCover(const Scene& scene, const std::vector<int>& frames)
{
  const double radius = scene.params.radius;
  const double r2 = radius * radius;
  Cover cover;
  CellGrid grid(radius);
  for (int f : frames)
  {
    bool covered = false;
    grid.forEachNeighbourCell(scene.position[f], [&](const std::vector<int>& cell) {
      for (int c : cell)
        covered = covered || squaredDistance(scene.position[f], scene.position[cover.centres[c]]) <= r2;
    });
    if (!covered)
    {
      grid.insert(static_cast<int>(cover.centres.size()), scene.position[f]);
      cover.centres.push_back(f);
    }
  }
  // The centre that covered a frame lies within R, so its nearest centre is in the 3x3 block.
  cover.cell_of.reserve(frames.size());
  for (int f : frames)
  {
    int best = -1;
    double best_d2 = kInfinity;
    grid.forEachNeighbourCell(scene.position[f], [&](const std::vector<int>& cell) {
      for (int c : cell)
      {
        const double d2 = squaredDistance(scene.position[f], scene.position[cover.centres[c]]);
        if (d2 < best_d2 || (d2 == best_d2 && c < best))
        {
          best = c;
          best_d2 = d2;
        }
      }
    });
    cover.cell_of.push_back(best);
  }
  return cover;
}

/** The map's nodes restricted to the frames the ground truth knows. */
struct Assignment
{
  std::vector<int> node_of;               ///< per frame: dense node, kNoNode if unassigned
  std::vector<std::vector<int>> members;  ///< per dense node: scored frames, frame order
  std::unordered_map<PlaceId, int> dense_node;
  std::size_t frames_without_truth = 0;
};

Assignment assignFrames(const MapSnapshot& map, const Scene& scene)
{
  Assignment a;
  a.node_of.assign(scene.size(), kNoNode);
  a.members.resize(map.nodes.size());
  std::unordered_map<FrameIndex, PlaceId> owner;
  for (std::size_t n = 0; n < map.nodes.size(); ++n)
  {
    const PlaceRecord& node = map.nodes[n];
    if (!a.dense_node.emplace(node.id, static_cast<int>(n)).second)
      throw std::invalid_argument("the map lists node " + std::to_string(node.id) + " twice");
    for (FrameIndex frame : node.members)
    {
      const auto [previous, inserted] = owner.emplace(frame, node.id);
      if (!inserted)
        throw std::invalid_argument("frame " + std::to_string(frame) + " is a member of node " +
                                    std::to_string(previous->second) + " and of node " + std::to_string(node.id));
      const int f = scene.find(frame);
      if (f < 0)
      {
        ++a.frames_without_truth;
        continue;
      }
      a.node_of[f] = static_cast<int>(n);
      a.members[n].push_back(f);
    }
    std::sort(a.members[n].begin(), a.members[n].end());
  }
  // Frames recorded without a node count too, when the truth lacks them.
  for (const FrameRecord& record : map.frames)
    if (!owner.count(record.frame) && scene.find(record.frame) < 0)
    {
      owner.emplace(record.frame, kNoPlace);
      ++a.frames_without_truth;
    }
  return a;
}

/** Per frame: does the map predict a revisit, and is the prediction correct? */
struct Predictions
{
  std::vector<char> predicted;
  std::vector<char> correct;
};

Predictions predictRevisits(const Scene& scene, const Assignment& a)
{
  const double r2 = scene.params.radius * scene.params.radius;
  Predictions p;
  p.predicted.assign(scene.size(), 0);
  p.correct.assign(scene.size(), 0);
  for (const std::vector<int>& members : a.members)
  {
    std::vector<int> by_stamp = members;
    std::sort(by_stamp.begin(), by_stamp.end(), [&](int l, int r) { return scene.stamp(l) < scene.stamp(r); });
    for (int q : members)
    {
      const double latest = scene.stamp(q) - scene.params.min_gap;
      for (int m : by_stamp)
      {
        if (scene.stamp(m) > latest)
          break;
        p.predicted[q] = 1;
        if (squaredDistance(scene.position[q], scene.position[m]) <= r2)
        {
          p.correct[q] = 1;
          break;
        }
      }
    }
  }
  return p;
}

/** A node's members sorted by x, for sweeps over x windows. */
struct XSorted
{
  std::vector<int> frames;
  std::vector<double> xs;
};

XSorted sortByX(const Scene& scene, const std::vector<int>& members)
{
  XSorted s;
  s.frames = members;
  std::sort(s.frames.begin(), s.frames.end(),
            [&](int l, int r) { return scene.position[l].x < scene.position[r].x; });
  s.xs.reserve(s.frames.size());
  for (int f : s.frames)
    s.xs.push_back(scene.position[f].x);
  return s;
}

/// Do two member sets hold a pair of frames within `limit` of each other?
bool anyPairWithin(const Scene& scene, const XSorted& a, const XSorted& b, double limit)
{
  const XSorted& outer = a.frames.size() <= b.frames.size() ? a : b;
  const XSorted& inner = &outer == &a ? b : a;
  const double limit2 = limit * limit;
  for (int f : outer.frames)
  {
    const Point& p = scene.position[f];
    for (auto it = std::lower_bound(inner.xs.begin(), inner.xs.end(), p.x - limit);
         it != inner.xs.end() && *it <= p.x + limit; ++it)
      if (squaredDistance(p, scene.position[inner.frames[it - inner.xs.begin()]]) <= limit2)
        return true;
  }
  return false;
}

/// The frames of the map in frame order as (frame, node), for walking its sequence.
std::vector<std::pair<FrameIndex, PlaceId>> frameSequence(const MapSnapshot& map)
{
  std::vector<std::pair<FrameIndex, PlaceId>> sequence;
  sequence.reserve(map.frames.size());
  for (const FrameRecord& record : map.frames)
    sequence.emplace_back(record.frame, record.node);
  std::sort(sequence.begin(), sequence.end());
  return sequence;
}

std::pair<PlaceId, PlaceId> edgeKey(PlaceId a, PlaceId b)
{
  return { std::min(a, b), std::max(a, b) };
}

}  // namespace

// --------------------------------------------------------------------------------------------
// Small figures
// --------------------------------------------------------------------------------------------

void EvalParams::validate() const
{
  if (!(radius > 0.0) || !std::isfinite(radius))
    throw std::invalid_argument("radius must be a finite number > 0 m, got " + std::to_string(radius));
  if (!(min_gap >= 0.0) || !std::isfinite(min_gap))
    throw std::invalid_argument("min_gap must be a finite number >= 0 s, got " + std::to_string(min_gap));
}

double RevisitCounts::precision() const
{
  return ratio(correct, predicted);
}

double RevisitCounts::recall() const
{
  return ratio(recalled, ground_truth);
}

double RevisitCounts::f1() const
{
  if (predicted == 0 && ground_truth == 0)
    return kNaN;
  const double p = precision();
  const double r = recall();
  // One side undefined means the other is 0 (no prediction: recall 0; no revisit: nothing correct).
  if (!std::isfinite(p) || !std::isfinite(r) || p + r == 0.0)
    return 0.0;
  return 2.0 * p * r / (p + r);
}

double MapScore::nodePrecision() const
{
  return ratio(shared_pairs_close, shared_pairs);
}

double MapScore::nodeRecall() const
{
  return ratio(near_pairs_shared, near_pairs);
}

double MapScore::edgePrecision() const
{
  return ratio(correct_edges, num_edges);
}

double MapScore::nodesPerPlace() const
{
  return ratio(num_nodes, num_places);
}

double MapScore::loopClosurePrecision() const
{
  return ratio(correct_loop_closures, loop_closures);
}

// --------------------------------------------------------------------------------------------
// Map evaluation
// --------------------------------------------------------------------------------------------

MapEvaluation evaluateMap(const MapSnapshot& map, const std::vector<GroundTruthFrame>& truth,
                          const EvalParams& params)
{
  const Scene scene = makeScene(truth, params);
  const Assignment assignment = assignFrames(map, scene);
  const std::size_t n = scene.size();
  const double radius = params.radius;

  MapEvaluation evaluation;
  evaluation.params = params;
  evaluation.frames_without_ground_truth = assignment.frames_without_truth;
  for (int lap : scene.laps)
  {
    evaluation.per_lap.emplace_back();
    evaluation.per_lap.back().lap = lap;
  }
  // Every count goes to the overall score and to the score of the lap it belongs to.
  auto scopes = [&](int slot, auto&& update) {
    update(evaluation.overall);
    if (slot != kNoSlot)
      update(evaluation.per_lap[slot]);
  };

  // Frames and revisits.
  const std::vector<char> revisit = groundTruthRevisits(scene);
  const Predictions predictions = predictRevisits(scene, assignment);
  for (std::size_t q = 0; q < n; ++q)
    scopes(scene.lap_slot[q], [&](MapScore& s) {
      ++s.num_frames;
      s.num_unassigned += assignment.node_of[q] == kNoNode;
      s.revisits.ground_truth += revisit[q];
      s.revisits.predicted += predictions.predicted[q];
      s.revisits.correct += predictions.correct[q];
      s.revisits.recalled += predictions.correct[q];
    });
  for (const FrameRecord& record : map.frames)
  {
    const int q = scene.find(record.frame);
    if (record.loop_closure && q >= 0 && assignment.node_of[q] != kNoNode)
      scopes(scene.lap_slot[q], [&](MapScore& s) {
        ++s.loop_closures;
        s.correct_loop_closures += predictions.correct[q];
      });
  }

  // Nodes: those holding a scored frame of the scope; new where their earliest member lies.
  for (const std::vector<int>& members : assignment.members)
  {
    if (members.empty())
      continue;
    ++evaluation.overall.num_nodes;
    ++evaluation.overall.new_nodes;
    std::vector<int> slots;
    for (int f : members)
      if (scene.lap_slot[f] != kNoSlot)
        slots.push_back(scene.lap_slot[f]);
    std::sort(slots.begin(), slots.end());
    slots.erase(std::unique(slots.begin(), slots.end()), slots.end());
    for (int slot : slots)
      ++evaluation.per_lap[slot].num_nodes;
    if (scene.lap_slot[members.front()] != kNoSlot)
      ++evaluation.per_lap[scene.lap_slot[members.front()]].new_nodes;
  }

  // Places: a greedy cover of the whole route, and of each lap's route on its own.
  std::vector<int> all(n);
  std::iota(all.begin(), all.end(), 0);
  evaluation.overall.num_places = greedyCover(scene, all).centres.size();
  for (std::size_t slot = 0; slot < scene.laps.size(); ++slot)
  {
    std::vector<int> lap_frames;
    for (std::size_t f = 0; f < n; ++f)
      if (scene.lap_slot[f] == static_cast<int>(slot))
        lap_frames.push_back(static_cast<int>(f));
    evaluation.per_lap[slot].num_places = greedyCover(scene, lap_frames).centres.size();
  }

  // Node recall: every pair within R, found through an R grid; a pair belongs to its later frame.
  {
    const double r2 = radius * radius;
    CellGrid grid(radius);
    for (std::size_t f = 0; f < n; ++f)
      grid.insert(static_cast<int>(f), scene.position[f]);
    for (std::size_t i = 0; i < n; ++i)
      grid.forEachNeighbourCell(scene.position[i], [&](const std::vector<int>& cell) {
        for (int j : cell)
        {
          if (j <= static_cast<int>(i) || squaredDistance(scene.position[i], scene.position[j]) > r2)
            continue;
          const int node = assignment.node_of[i];
          const bool shared = node != kNoNode && node == assignment.node_of[j];
          scopes(scene.lap_slot[j], [&](MapScore& s) {
            ++s.near_pairs;
            s.near_pairs_shared += shared;
          });
        }
      });
  }

  // Node precision: pairs inside each node; the close ones by a sweep over x.
  std::vector<XSorted> by_x(assignment.members.size());
  {
    const double limit = 2.0 * radius;
    const double limit2 = limit * limit;
    for (std::size_t node = 0; node < assignment.members.size(); ++node)
    {
      const std::vector<int>& members = assignment.members[node];
      // The k-th member in frame order closes k pairs with the members before it.
      for (std::size_t k = 0; k < members.size(); ++k)
        scopes(scene.lap_slot[members[k]], [&](MapScore& s) { s.shared_pairs += k; });
      by_x[node] = sortByX(scene, members);
      const XSorted& sorted = by_x[node];
      for (std::size_t a = 0; a < sorted.frames.size(); ++a)
        for (std::size_t b = a + 1; b < sorted.frames.size() && sorted.xs[b] - sorted.xs[a] <= limit; ++b)
        {
          const int i = sorted.frames[a];
          const int j = sorted.frames[b];
          if (squaredDistance(scene.position[i], scene.position[j]) <= limit2)
            scopes(scene.lap_slot[std::max(i, j)], [&](MapScore& s) { ++s.shared_pairs_close; });
        }
    }
  }

  // Edges: judged by their nodes' closest members; each belongs to the lap it was first crossed in.
  {
    std::map<std::pair<PlaceId, PlaceId>, int> first_slot;
    const auto sequence = frameSequence(map);
    PlaceId previous = kNoPlace;
    for (const auto& [frame, node] : sequence)
    {
      if (node == kNoPlace)
        continue;
      if (previous != kNoPlace && node != previous)
      {
        const int f = scene.find(frame);
        first_slot.emplace(edgeKey(previous, node), f >= 0 ? scene.lap_slot[f] : kNoSlot);
      }
      previous = node;
    }
    for (const EdgeRecord& edge : map.edges)
    {
      const auto a = assignment.dense_node.find(edge.a);
      const auto b = assignment.dense_node.find(edge.b);
      if (a == assignment.dense_node.end() || b == assignment.dense_node.end())
        throw std::invalid_argument("edge [" + std::to_string(edge.a) + ", " + std::to_string(edge.b) +
                                    "] names a node that is not in the map");
      if (assignment.members[a->second].empty() || assignment.members[b->second].empty())
        continue;
      const bool correct = anyPairWithin(scene, by_x[a->second], by_x[b->second], 2.0 * radius);
      const auto slot = first_slot.find(edgeKey(edge.a, edge.b));
      scopes(slot == first_slot.end() ? kNoSlot : slot->second, [&](MapScore& s) {
        ++s.num_edges;
        s.correct_edges += correct;
      });
    }
  }
  return evaluation;
}

// --------------------------------------------------------------------------------------------
// Oracle
// --------------------------------------------------------------------------------------------

MapSnapshot oracleMap(const std::vector<GroundTruthFrame>& truth, const EvalParams& params)
{
  const Scene scene = makeScene(truth, params);
  std::vector<int> all(scene.size());
  std::iota(all.begin(), all.end(), 0);
  const Cover cover = greedyCover(scene, all);

  MapSnapshot map;
  map.nodes.resize(cover.centres.size());
  for (std::size_t c = 0; c < cover.centres.size(); ++c)
  {
    PlaceRecord& node = map.nodes[c];
    const GroundTruthFrame& centre = scene.truth[cover.centres[c]];
    node.id = static_cast<PlaceId>(c);
    node.representative = centre.frame;
    node.min_similarity = 1.0;
    node.pose = centre.pose;
  }
  std::map<std::pair<PlaceId, PlaceId>, int> traversals;
  PlaceId previous = kNoPlace;
  for (std::size_t f = 0; f < scene.size(); ++f)
  {
    const PlaceId cell = static_cast<PlaceId>(cover.cell_of[f]);
    PlaceRecord& node = map.nodes[cell];
    FrameRecord record;
    record.frame = scene.truth[f].frame;
    record.stamp = scene.truth[f].stamp;
    record.node = cell;
    record.pose = scene.truth[f].pose;
    record.similarity = 1.0;
    record.new_place = node.members.empty();
    record.loop_closure = !record.new_place && previous != kNoPlace && cell != previous;
    node.members.push_back(record.frame);
    map.frames.push_back(record);
    if (previous != kNoPlace && cell != previous)
      ++traversals[edgeKey(previous, cell)];
    previous = cell;
  }
  for (const auto& [key, count] : traversals)
  {
    EdgeRecord edge;
    edge.a = key.first;
    edge.b = key.second;
    edge.traversals = count;
    map.edges.push_back(edge);
  }
  return map;
}

// --------------------------------------------------------------------------------------------
// Loop-closure detectors
// --------------------------------------------------------------------------------------------

std::vector<LoopClosureLine> parseLoopClosureLines(const std::string& text, const std::string& source)
{
  std::vector<LoopClosureLine> lines;
  std::size_t line_number = 0;
  bool seen_content = false;
  std::size_t pos = 0;
  while (pos < text.size())
  {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    std::string_view line = std::string_view(text).substr(pos, end - pos);
    pos = end + 1;
    ++line_number;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string_view::npos || line[first] == '#')
      continue;
    line = line.substr(first, line.find_last_not_of(" \t\r") - first + 1);
    const bool first_content = !seen_content;
    seen_content = true;
    if (first_content && std::isalpha(static_cast<unsigned char>(line.front())))
      continue;  // a header such as "query_frame,match_frame,score"

    auto error = [&](const std::string& what) {
      return std::runtime_error("loop closures '" + source + "' line " + std::to_string(line_number) + ": " + what);
    };
    std::vector<std::string_view> fields;
    for (std::size_t start = 0;;)
    {
      const std::size_t comma = line.find(',', start);
      std::string_view field = line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
      const auto b = field.find_first_not_of(" \t");
      field = b == std::string_view::npos ? std::string_view() : field.substr(b, field.find_last_not_of(" \t") - b + 1);
      fields.push_back(field);
      if (comma == std::string_view::npos)
        break;
      start = comma + 1;
    }
    if (fields.size() != 2 && fields.size() != 3)
      throw error("expected query_frame,match_frame[,score], got " + std::to_string(fields.size()) + " fields");
    auto frameField = [&](std::string_view field, const char* name) {
      FrameIndex v = 0;
      const auto r = std::from_chars(field.data(), field.data() + field.size(), v);
      if (r.ec != std::errc() || r.ptr != field.data() + field.size() || v < 0)
        throw error(std::string(name) + " \"" + std::string(field) + "\" is not a frame index (an integer >= 0)");
      return v;
    };
    LoopClosureLine lc;
    lc.query = frameField(fields[0], "query_frame");
    lc.match = frameField(fields[1], "match_frame");
    if (fields.size() == 3)
    {
      double score = 0.0;
      const auto r = std::from_chars(fields[2].data(), fields[2].data() + fields[2].size(), score);
      if (r.ec != std::errc() || r.ptr != fields[2].data() + fields[2].size() || std::isnan(score))
        throw error("score \"" + std::string(fields[2]) + "\" is not a number");
      lc.score = score;
    }
    lines.push_back(lc);
  }
  return lines;
}

std::vector<LoopClosureLine> readLoopClosureCsv(const std::string& path)
{
  return parseLoopClosureLines(readFile(path), path);
}

namespace
{
/// One scored prediction for a threshold sweep.
struct ScoredPrediction
{
  double score = 0.0;
  int query = -1;  ///< dense frame
  bool correct = false;
};

/// Is `match` a correct revisit partner of `query` (within R, at least T older)?
bool isRevisitPair(const Scene& scene, int query, int match)
{
  const double r = scene.params.radius;
  return scene.stamp(match) <= scene.stamp(query) - scene.params.min_gap &&
         squaredDistance(scene.position[query], scene.position[match]) <= r * r;
}

PrCurve sweep(std::vector<ScoredPrediction> predictions, std::size_t num_frames, std::size_t ground_truth,
              std::string name)
{
  PrCurve curve;
  curve.name = std::move(name);
  curve.ground_truth = ground_truth;
  std::sort(predictions.begin(), predictions.end(),
            [](const ScoredPrediction& l, const ScoredPrediction& r) { return l.score > r.score; });
  std::vector<char> recalled(num_frames, 0);
  RevisitCounts counts;
  counts.ground_truth = ground_truth;
  // Predictions with equal scores enter together: a threshold cannot separate them.
  for (std::size_t i = 0; i < predictions.size();)
  {
    const double threshold = predictions[i].score;
    for (; i < predictions.size() && predictions[i].score == threshold; ++i)
    {
      ++counts.predicted;
      if (predictions[i].correct)
      {
        ++counts.correct;
        if (!recalled[predictions[i].query])
        {
          recalled[predictions[i].query] = 1;
          ++counts.recalled;
        }
      }
    }
    curve.points.push_back({ threshold, counts });
  }
  curve.recall_at_full_precision = ground_truth == 0 ? kNaN : 0.0;
  for (const PrPoint& point : curve.points)
  {
    // Once a wrong prediction is in, precision stays below 1 for every lower threshold.
    if (point.counts.correct != point.counts.predicted)
      break;
    curve.recall_at_full_precision = point.counts.recall();
    curve.threshold_at_full_precision = point.threshold;
  }
  for (const PrPoint& point : curve.points)
  {
    const double f1 = point.counts.f1();
    if (std::isfinite(f1) && (std::isnan(curve.threshold_at_max_f1) || f1 > curve.max_f1))
    {
      curve.max_f1 = f1;
      curve.threshold_at_max_f1 = point.threshold;
    }
  }
  return curve;
}

std::size_t countRevisits(const std::vector<char>& revisit)
{
  return static_cast<std::size_t>(std::count(revisit.begin(), revisit.end(), 1));
}
}  // namespace

DetectorEvaluation evaluateLoopClosures(const std::vector<LoopClosureLine>& lines,
                                        const std::vector<GroundTruthFrame>& truth, const EvalParams& params)
{
  const Scene scene = makeScene(truth, params);
  DetectorEvaluation evaluation;
  evaluation.params = params;
  for (int lap : scene.laps)
  {
    evaluation.per_lap.emplace_back();
    evaluation.per_lap.back().lap = lap;
  }
  auto scopes = [&](int slot, auto&& update) {
    update(evaluation.overall);
    if (slot != kNoSlot)
      update(evaluation.per_lap[slot].revisits);
  };

  const std::vector<char> revisit = groundTruthRevisits(scene);
  std::vector<char> recalled(scene.size(), 0);
  for (const LoopClosureLine& line : lines)
  {
    const int q = scene.find(line.query);
    const int m = scene.find(line.match);
    if (q < 0 || m < 0)
    {
      ++evaluation.lines_without_ground_truth;
      continue;
    }
    const bool correct = isRevisitPair(scene, q, m);
    recalled[q] = recalled[q] || correct;
    scopes(scene.lap_slot[q], [&](RevisitCounts& c) {
      ++c.predicted;
      c.correct += correct;
    });
  }
  for (std::size_t q = 0; q < scene.size(); ++q)
    scopes(scene.lap_slot[q], [&](RevisitCounts& c) {
      c.ground_truth += revisit[q];
      c.recalled += recalled[q];
    });
  return evaluation;
}

PrCurve sweepMapSimilarity(const MapSnapshot& map, const std::vector<GroundTruthFrame>& truth,
                           const EvalParams& params)
{
  const Scene scene = makeScene(truth, params);
  const Assignment assignment = assignFrames(map, scene);
  const Predictions predictions = predictRevisits(scene, assignment);
  std::unordered_map<FrameIndex, double> similarity;
  similarity.reserve(map.frames.size());
  for (const FrameRecord& record : map.frames)
    similarity.emplace(record.frame, record.similarity);

  std::vector<ScoredPrediction> scored;
  for (std::size_t q = 0; q < scene.size(); ++q)
  {
    if (!predictions.predicted[q])
      continue;
    const auto s = similarity.find(scene.truth[q].frame);
    scored.push_back({ s == similarity.end() ? kInfinity : s->second, static_cast<int>(q),
                       predictions.correct[q] != 0 });
  }
  return sweep(std::move(scored), scene.size(), countRevisits(groundTruthRevisits(scene)), "map similarity");
}

PrCurve sweepLoopClosureScores(const std::vector<LoopClosureLine>& lines,
                               const std::vector<GroundTruthFrame>& truth, const EvalParams& params)
{
  const Scene scene = makeScene(truth, params);
  std::vector<ScoredPrediction> scored;
  scored.reserve(lines.size());
  for (const LoopClosureLine& line : lines)
  {
    const int q = scene.find(line.query);
    const int m = scene.find(line.match);
    if (q < 0 || m < 0)
      continue;
    scored.push_back({ line.score.value_or(kInfinity), q, isRevisitPair(scene, q, m) });
  }
  return sweep(std::move(scored), scene.size(), countRevisits(groundTruthRevisits(scene)), "detector score");
}

// --------------------------------------------------------------------------------------------
// Reports
// --------------------------------------------------------------------------------------------

namespace
{
using OrderedJson = nlohmann::ordered_json;

/// JSON has no NaN: undefined figures are null.
OrderedJson number(double v)
{
  return std::isfinite(v) ? OrderedJson(v) : OrderedJson(nullptr);
}

OrderedJson scoreToJson(const MapScore& s)
{
  OrderedJson j;
  if (s.lap != kAllLaps)
    j["lap"] = s.lap;
  j["revisit_precision"] = number(s.revisitPrecision());
  j["revisit_recall"] = number(s.revisitRecall());
  j["revisit_f1"] = number(s.revisitF1());
  j["node_precision"] = number(s.nodePrecision());
  j["node_recall"] = number(s.nodeRecall());
  j["edge_precision"] = number(s.edgePrecision());
  j["nodes_per_place"] = number(s.nodesPerPlace());
  j["num_nodes"] = s.num_nodes;
  j["num_frames"] = s.num_frames;
  j["num_places"] = s.num_places;
  j["new_nodes"] = s.new_nodes;
  j["num_unassigned"] = s.num_unassigned;
  j["num_edges"] = s.num_edges;
  j["loop_closure_precision"] = number(s.loopClosurePrecision());
  j["counts"] = { { "revisits_ground_truth", s.revisits.ground_truth },
                  { "revisits_predicted", s.revisits.predicted },
                  { "revisits_correct", s.revisits.correct },
                  { "shared_pairs", s.shared_pairs },
                  { "shared_pairs_within_2r", s.shared_pairs_close },
                  { "pairs_within_r", s.near_pairs },
                  { "pairs_within_r_shared", s.near_pairs_shared },
                  { "edges_correct", s.correct_edges },
                  { "loop_closures", s.loop_closures },
                  { "loop_closures_correct", s.correct_loop_closures } };
  return j;
}

OrderedJson evaluationToJson(const MapEvaluation& e)
{
  OrderedJson j = scoreToJson(e.overall);
  j["frames_without_ground_truth"] = e.frames_without_ground_truth;
  j["per_lap"] = OrderedJson::array();
  for (const MapScore& lap : e.per_lap)
    j["per_lap"].push_back(scoreToJson(lap));
  return j;
}

OrderedJson revisitsToJson(const RevisitCounts& c)
{
  OrderedJson j;
  j["revisit_precision"] = number(c.precision());
  j["revisit_recall"] = number(c.recall());
  j["revisit_f1"] = number(c.f1());
  j["revisits_ground_truth"] = c.ground_truth;
  j["predictions"] = c.predicted;
  j["predictions_correct"] = c.correct;
  j["revisits_recalled"] = c.recalled;
  return j;
}

OrderedJson curveToJson(const PrCurve& curve)
{
  OrderedJson j;
  j["name"] = curve.name;
  j["recall_at_full_precision"] = number(curve.recall_at_full_precision);
  j["threshold_at_full_precision"] = number(curve.threshold_at_full_precision);
  j["max_f1"] = number(curve.max_f1);
  j["threshold_at_max_f1"] = number(curve.threshold_at_max_f1);
  j["revisits_ground_truth"] = curve.ground_truth;
  j["points_columns"] = { "threshold", "precision", "recall", "predicted", "correct" };
  j["points"] = OrderedJson::array();
  for (const PrPoint& p : curve.points)
    j["points"].push_back({ number(p.threshold), number(p.counts.precision()), number(p.counts.recall()),
                            p.counts.predicted, p.counts.correct });
  return j;
}

/// Indented JSON whose arrays of plain values stay on one line (PR points, counts).
void appendPretty(const OrderedJson& j, std::string& out, int indent)
{
  const std::string pad(static_cast<std::size_t>(indent) + 2, ' ');
  auto flat = [](const OrderedJson& a) {
    return std::none_of(a.begin(), a.end(), [](const OrderedJson& e) { return e.is_structured(); });
  };
  if (j.is_object() && !j.empty())
  {
    out += "{\n";
    std::size_t i = 0;
    for (auto it = j.begin(); it != j.end(); ++it, ++i)
    {
      out += pad + OrderedJson(it.key()).dump() + ": ";
      appendPretty(it.value(), out, indent + 2);
      out += i + 1 < j.size() ? ",\n" : "\n";
    }
    out += std::string(static_cast<std::size_t>(indent), ' ') + "}";
  }
  else if (j.is_array() && !j.empty() && !flat(j))
  {
    out += "[\n";
    for (std::size_t i = 0; i < j.size(); ++i)
    {
      out += pad;
      appendPretty(j[i], out, indent + 2);
      out += i + 1 < j.size() ? ",\n" : "\n";
    }
    out += std::string(static_cast<std::size_t>(indent), ' ') + "]";
  }
  else
  {
    out += j.dump(-1, ' ', false, OrderedJson::error_handler_t::replace);
  }
}

std::string cell(double v, int width, int precision)
{
  char buffer[64];
  if (std::isfinite(v))
    std::snprintf(buffer, sizeof(buffer), "%*.*f", width, precision, v);
  else
    std::snprintf(buffer, sizeof(buffer), "%*s", width, "-");
  return buffer;
}

std::string cell(std::size_t v, int width)
{
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%*zu", width, v);
  return buffer;
}

std::string pad(const std::string& s, std::size_t width)
{
  return s.size() >= width ? s : s + std::string(width - s.size(), ' ');
}

constexpr int kFigureWidth = 8;
constexpr int kCountWidth = 7;
constexpr int kDigits = 3;
constexpr std::size_t kScopeWidth = 9;

void printScoreRow(std::ostream& os, const std::string& scope, const MapScore& s)
{
  os << pad(scope, kScopeWidth) << cell(s.num_frames, kCountWidth) << cell(s.num_nodes, kCountWidth)
     << cell(s.num_places, kCountWidth) << cell(s.nodesPerPlace(), kFigureWidth, 2)
     << cell(s.revisitPrecision(), kFigureWidth, kDigits) << cell(s.revisitRecall(), kFigureWidth, kDigits)
     << cell(s.revisitF1(), kFigureWidth, kDigits) << cell(s.nodePrecision(), kFigureWidth, kDigits)
     << cell(s.nodeRecall(), kFigureWidth, kDigits) << cell(s.edgePrecision(), kFigureWidth, kDigits)
     << cell(s.num_unassigned, kCountWidth) << "\n";
}

void printRevisitRow(std::ostream& os, const std::string& scope, const RevisitCounts& c)
{
  os << pad(scope, kScopeWidth) << cell(c.predicted, kCountWidth) << cell(c.ground_truth, kCountWidth)
     << cell(c.precision(), kFigureWidth, kDigits) << cell(c.recall(), kFigureWidth, kDigits)
     << cell(c.f1(), kFigureWidth, kDigits) << "\n";
}

void printCurve(std::ostream& os, const PrCurve& curve)
{
  os << "sweep over " << curve.name << ": " << curve.points.size() << " thresholds, recall at 100% precision "
     << cell(curve.recall_at_full_precision, 0, kDigits) << " (threshold "
     << cell(curve.threshold_at_full_precision, 0, kDigits) << "), max F1 " << cell(curve.max_f1, 0, kDigits)
     << " (threshold " << cell(curve.threshold_at_max_f1, 0, kDigits) << ")\n";
}
}  // namespace

std::string metricsToJson(const MetricsReport& report)
{
  OrderedJson j;
  j["radius"] = report.map.params.radius;
  j["min_gap"] = report.map.params.min_gap;
  const OrderedJson map_figures = evaluationToJson(report.map);
  for (const auto& [key, value] : map_figures.items())
    j[key] = value;
  if (report.oracle)
    j["oracle"] = evaluationToJson(*report.oracle);
  if (report.sweep)
    j["sweep"] = curveToJson(*report.sweep);
  if (report.detector)
  {
    OrderedJson d = revisitsToJson(report.detector->overall);
    d["lines_without_ground_truth"] = report.detector->lines_without_ground_truth;
    d["per_lap"] = OrderedJson::array();
    for (const LapRevisits& lap : report.detector->per_lap)
    {
      OrderedJson l;
      l["lap"] = lap.lap;
      const OrderedJson figures = revisitsToJson(lap.revisits);
      for (const auto& [key, value] : figures.items())
        l[key] = value;
      d["per_lap"].push_back(l);
    }
    if (report.detector_sweep)
      d["sweep"] = curveToJson(*report.detector_sweep);
    j["loop_closures"] = d;
  }
  std::string out;
  appendPretty(j, out, 0);
  return out + "\n";
}

void printEvaluationTable(std::ostream& os, const MapEvaluation& evaluation, const std::string& title)
{
  os << title << " (R = " << evaluation.params.radius << " m, T = " << evaluation.params.min_gap << " s)\n";
  os << pad("scope", kScopeWidth) << "  frames  nodes places nodes/pl   rev-P   rev-R  rev-F1  node-P  node-R  edge-P"
        " unassig\n";
  printScoreRow(os, "overall", evaluation.overall);
  for (const MapScore& lap : evaluation.per_lap)
    printScoreRow(os, "lap " + std::to_string(lap.lap), lap);
  if (evaluation.frames_without_ground_truth > 0)
    os << "(" << evaluation.frames_without_ground_truth << " map frames have no ground truth and were not scored)\n";
}

void printReport(std::ostream& os, const MetricsReport& report)
{
  printEvaluationTable(os, report.map, "map");
  const MapScore& s = report.map.overall;
  os << "revisits: " << s.revisits.correct << " correct of " << s.revisits.predicted << " predicted, "
     << s.revisits.ground_truth << " in the ground truth; edges: " << s.correct_edges << " correct of "
     << s.num_edges << "; loop closures flagged: " << s.loop_closures << " (" << s.correct_loop_closures
     << " correct)\n";
  if (report.oracle)
  {
    os << "\n";
    printEvaluationTable(os, *report.oracle, "oracle (ground-truth partition; read every figure against it)");
  }
  if (report.sweep)
  {
    os << "\n";
    printCurve(os, *report.sweep);
  }
  if (report.detector)
  {
    os << "\nloop-closure detector\n" << pad("scope", kScopeWidth) << "  lines revisit   rev-P   rev-R  rev-F1\n";
    printRevisitRow(os, "overall", report.detector->overall);
    for (const LapRevisits& lap : report.detector->per_lap)
      printRevisitRow(os, "lap " + std::to_string(lap.lap), lap.revisits);
    if (report.detector->lines_without_ground_truth > 0)
      os << "(" << report.detector->lines_without_ground_truth << " lines name frames without ground truth)\n";
    if (report.detector_sweep)
      printCurve(os, *report.detector_sweep);
  }
}

}  // namespace omni_topo_slam
