/**
 * @file merge.h
 * @brief Several robots, one map: bringing a second map (B) into a first one (A) as new
 * sessions, ROS-free. The tool merge_maps, MapSession::merge and the node's ~merge_map run it.
 *
 * The rule, place by place of B (in id order):
 * - Each kept view of the place (its representative and kept members: B holds their features)
 *   asks A's map "where am I", as a QueryPlace does (Pipeline::queryFeatures: the place index
 *   ranks A's places, the best map_max_candidates are verified, a place whose matches miss
 *   map_loop_min_coverage scores 0). A view points at the A place it matches best if that C
 *   reaches map_join_threshold: the acceptance of a loop closure (a jump) within one map.
 * - Evidence before a join, as before a jump (map_loop_consistency): a view's A place counts only
 *   when at least min(map_loop_consistency, views) of the place's views point at it or at a
 *   neighbour of it.
 * - Each frame of the B place goes where the nearest of the place's views (in frame order) goes:
 *   into that A place, or, for a view that points nowhere, into the rest of the place, which
 *   stays a place of its own (a new id; its representative re-derived among the views it keeps).
 *   A place of B that spans two places of A is thus shared between them, as the frames of one
 *   robot driving there would be (joining it whole into one put half of its frames 5 m or more
 *   from that place: cross-robot precision 0.85 instead of 1.00 in test_merge).
 * - A join makes those B frames members of the A place and the views kept members (so they can
 *   be views of the place index: the other robot's light and offset), with C computed to its
 *   kept members; then, as after a join within one map, the kept members are bounded by
 *   map_max_member_features and R and N_R re-derived (PlaceGraph::settleMembers). The A place
 *   keeps its id, session and label (B's label if it has none).
 * - Nothing of A is lost: every A place, frame, edge and session stays (only a joined place's
 *   kept members, representative and N_R may change). B's frames follow A's, renumbered after
 *   A's last frame (as a continued session numbers them) in their order, with their stamps,
 *   poses and flags (a B frame entering a place of A from elsewhere is a loop closure); B's
 *   edges follow its frames (consecutive frames of B along an edge of B, or within one place,
 *   that went to two places make an edge between them, one traversal each; an edge inside one
 *   place goes); B's sessions follow A's last session, each with its robot; B's pictures of kept
 *   members come along.
 *
 * Poses are copied as they are: the two robots' poses are assumed to be in one frame (a place's
 * pose is that of its representative, which may now be a frame of B).
 */
#pragma once

#include <cstddef>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "omni_topo_slam/core/pipeline.h"
#include "omni_topo_slam/core/storage/map_store.h"

namespace omni_topo_slam
{
/** @brief Who mapped what. */
struct MergeOptions
{
  /// The robot of every session of B; "" = the robot each session of B records, else
  /// `other_default_robot`.
  std::string robot;
  std::string other_default_robot;  ///< B's robot where B records none and `robot` is ""
  std::string base_robot;           ///< the robot of A's sessions that record none
};

/** @brief What a merge did. */
struct MergeReport
{
  int places_joined = 0;         ///< places of B whose frames (some or all) joined places of A
  int places_added = 0;          ///< places of B that stay (some or all of their frames) a place of their own
  int sessions_added = 0;        ///< sessions of B, now sessions of the merged map
  std::size_t frames_added = 0;  ///< frames of B
  FrameIndex first_frame = -1;   ///< B's first frame in the merged map (-1: none)
  /// B's place id -> the merged place of its representative's frame
  std::map<PlaceId, PlaceId> place_of;
  std::vector<std::pair<PlaceId, PlaceId>> joins;  ///< (B's place, an A place some of its frames joined)
  /// A sentence for people: "joined 12 places, added 30, 3 sessions of robot 'b' (900 frames)".
  std::string summary() const;
};

/** @brief The merged map: what a database is rewritten with (MapStore::writeAll). */
struct MergedMap
{
  MapState state;                       ///< the whole merged map (Pipeline::restore takes it)
  std::vector<SessionRecord> sessions;  ///< A's sessions then B's, each with its robot
  Thumbnails thumbnails;                ///< B's pictures of the merged map's kept members, renumbered
  std::vector<FrameIndex> released;     ///< frames whose features the merged map no longer keeps
  MergeReport report;
};

/// Called after each place of B with (places done, places of B).
using MergeProgress = std::function<void(std::size_t, std::size_t)>;

/**
 * @brief Merges `other` (B) into the map of `base` (A), see the file comment. Reads only: the
 * caller writes the result (in one transaction, MapStore::writeAll with the sessions) and
 * restores its pipeline from it.
 * @param base a pipeline holding A's map (its place index answers B's queries); its parameters
 * decide (join threshold, coverage, consistency, bounds)
 * @param base_sessions A's session records (MapStore::load; may be empty: A's sessions are then
 * 0 .. its last without stamps)
 * @param other B as its database holds it (MapStore::load)
 * @param other_thumbnails B's pictures (MapStore::thumbnails)
 * @throws std::invalid_argument if B's features come from images of another size than A's
 */
MergedMap mergeMaps(const Pipeline& base, const std::vector<SessionRecord>& base_sessions, const StoredMap& other,
                    const Thumbnails& other_thumbnails, const MergeOptions& options,
                    const MergeProgress& progress = {});

}  // namespace omni_topo_slam
