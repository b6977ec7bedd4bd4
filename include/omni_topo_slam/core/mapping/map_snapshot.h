/**
 * @file map_snapshot.h
 * @brief A plain, self-contained copy of a topological map: what the JSON file, the ROS map
 * message, the evaluation and the pictures all read. It holds no features.
 */
#pragma once

#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "omni_topo_slam/core/types.h"

namespace omni_topo_slam
{
/** @brief One place (node) of the map. */
struct PlaceRecord
{
  PlaceId id = kNoPlace;
  FrameIndex representative = -1;   ///< frame index of the representative image
  std::vector<FrameIndex> members;  ///< frame indices, ascending
  double min_similarity = 1.0;      ///< N_R: similarity of R to its least similar member
  std::string label;                ///< user label, empty if none
  std::optional<Pose2D> pose;       ///< the representative's pose, if known
  int session = 0;                  ///< mapping session that created the place
};

/** @brief One undirected edge between two places; `a < b`. */
struct EdgeRecord
{
  PlaceId a = kNoPlace;
  PlaceId b = kNoPlace;
  int traversals = 1;  ///< how often the robot moved between the two places
};

/** @brief One processed frame. */
struct FrameRecord
{
  FrameIndex frame = -1;
  double stamp = 0.0;          ///< header stamp (s)
  PlaceId node = kNoPlace;     ///< place the frame was assigned to
  std::optional<Pose2D> pose;  ///< pose at the stamp, if known
  double similarity = 0.0;     ///< similarity to the chosen representative
  bool new_place = false;
  bool loop_closure = false;
  bool low_confidence = false;  ///< too few features: kept in the current place
};

/** @brief The whole map: places ordered by id, edges ordered by (a, b), frames by index. */
struct MapSnapshot
{
  std::vector<PlaceRecord> nodes;
  std::vector<EdgeRecord> edges;
  std::vector<FrameRecord> frames;
  /// The id the next new place gets; 0 = one more than the largest id in `nodes` (a place that
  /// was absorbed into another may have held a larger one, and ids are never reused).
  PlaceId next_place_id = 0;

  /// The place with this id, or nullptr.
  const PlaceRecord* findPlace(PlaceId id) const;
};

}  // namespace omni_topo_slam
