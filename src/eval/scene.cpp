/**
 * @file scene.cpp
 * @brief The evaluation's shared ground work (see scene.h).
 */
#include "scene.h"

#include <stdexcept>
#include <string>

namespace omni_topo_slam
{
namespace scoring
{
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
      scene.lap_slot[i] = static_cast<int>(std::lower_bound(scene.laps.begin(), scene.laps.end(), scene.truth[i].lap) -
                                           scene.laps.begin());
  return scene;
}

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

std::size_t countRevisits(const std::vector<char>& revisit)
{
  return static_cast<std::size_t>(std::count(revisit.begin(), revisit.end(), 1));
}

bool isRevisitPair(const Scene& scene, int query, int match)
{
  const double r = scene.params.radius;
  return scene.stamp(match) <= scene.stamp(query) - scene.params.min_gap &&
         squaredDistance(scene.position[query], scene.position[match]) <= r * r;
}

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

}  // namespace scoring
}  // namespace omni_topo_slam
