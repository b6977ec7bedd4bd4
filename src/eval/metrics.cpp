/**
 * @file metrics.cpp
 * @brief A map's figures against ground truth, and the oracle map (see metrics.h).
 */
#include "omni_topo_slam/eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

#include "omni_topo_slam/core/log.h"
#include "scene.h"

namespace omni_topo_slam
{
using namespace scoring;

namespace
{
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
  std::sort(s.frames.begin(), s.frames.end(), [&](int l, int r) { return scene.position[l].x < scene.position[r].x; });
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

MapEvaluation evaluateMap(const MapSnapshot& map, const std::vector<GroundTruthFrame>& truth, const EvalParams& params)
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

RevisitCounts crossRevisits(const MapSnapshot& map, const std::vector<GroundTruthFrame>& truth, FrameIndex first,
                            const EvalParams& params)
{
  params.validate();
  std::map<FrameIndex, const GroundTruthFrame*> by_frame;
  for (const GroundTruthFrame& t : truth)
  {
    if (!std::isfinite(t.pose.x) || !std::isfinite(t.pose.y))
      throw std::invalid_argument(concat("crossRevisits: ground truth frame ", t.frame, " has a non-finite pose"));
    if (!by_frame.emplace(t.frame, &t).second)
      throw std::invalid_argument(concat("crossRevisits: ground truth frame ", t.frame, " is repeated"));
  }
  const double r2 = params.radius * params.radius;
  const auto close = [r2](const GroundTruthFrame& a, const GroundTruthFrame& b) {
    const double dx = a.pose.x - b.pose.x;
    const double dy = a.pose.y - b.pose.y;
    return dx * dx + dy * dy <= r2;
  };
  // The first part's ground truth on a grid of R-sized cells.
  std::map<std::pair<long, long>, std::vector<const GroundTruthFrame*>> grid;
  const auto cell = [&params](const Pose2D& p) {
    return std::make_pair(static_cast<long>(std::floor(p.x / params.radius)),
                          static_cast<long>(std::floor(p.y / params.radius)));
  };
  for (const GroundTruthFrame& t : truth)
  {
    if (t.frame < first)
      grid[cell(t.pose)].push_back(&t);
  }
  // The first part's scored members of each node.
  std::map<PlaceId, std::vector<const GroundTruthFrame*>> earlier_members;
  for (const FrameRecord& f : map.frames)
  {
    const auto it = by_frame.find(f.frame);
    if (f.frame < first && it != by_frame.end())
      earlier_members[f.node].push_back(it->second);
  }
  std::map<FrameIndex, PlaceId> node_of;
  for (const FrameRecord& f : map.frames)
    node_of[f.frame] = f.node;

  RevisitCounts out;
  for (const GroundTruthFrame& q : truth)
  {
    if (q.frame < first)
      continue;
    bool revisit = false;
    const auto [cx, cy] = cell(q.pose);
    for (long dx = -1; dx <= 1 && !revisit; ++dx)
      for (long dy = -1; dy <= 1 && !revisit; ++dy)
      {
        const auto it = grid.find({ cx + dx, cy + dy });
        if (it == grid.end())
          continue;
        revisit =
            std::any_of(it->second.begin(), it->second.end(), [&](const GroundTruthFrame* m) { return close(*m, q); });
      }
    out.ground_truth += revisit ? 1 : 0;
    const auto node = node_of.find(q.frame);
    if (node == node_of.end())
      continue;
    const auto members = earlier_members.find(node->second);
    if (members == earlier_members.end() || members->second.empty())
      continue;
    ++out.predicted;
    const bool correct = std::any_of(members->second.begin(), members->second.end(),
                                     [&](const GroundTruthFrame* m) { return close(*m, q); });
    if (correct)
    {
      ++out.correct;
      ++out.recalled;
    }
  }
  return out;
}

}  // namespace omni_topo_slam
