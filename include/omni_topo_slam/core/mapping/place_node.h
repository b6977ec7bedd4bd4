/**
 * @file place_node.h
 * @brief A place as the topological map holds it: its record and what Valgren's representative
 * update needs (the kept members and the similarities among them).
 */
#pragma once

#include <map>
#include <utility>
#include <vector>

#include "omni_topo_slam/core/mapping/map_snapshot.h"

namespace omni_topo_slam
{
/** @brief C among the kept members of one place: sim[{a, b}] with a < b. */
using MemberSimilarities = std::map<std::pair<FrameIndex, FrameIndex>, double>;

/** @brief One place with the state Valgren's update needs. */
struct PlaceNode
{
  PlaceRecord record;            ///< id, members, representative, N_R, label, pose, session
  std::vector<FrameIndex> kept;  ///< members whose features are kept (includes R)
  MemberSimilarities sim;        ///< C among kept members
};

}  // namespace omni_topo_slam
