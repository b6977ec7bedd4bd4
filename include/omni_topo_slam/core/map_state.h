/**
 * @file map_state.h
 * @brief The persistent state of a map as plain data: the whole of it (MapState, which a
 * Pipeline exports and restores from) and what one processed frame changed in it (FrameChange).
 *
 * The storage layer (storage/map_store.h) knows the map only through these structs: it sits
 * below the pipeline and the session, and includes neither.
 */
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "omni_topo_slam/core/mapping/map_snapshot.h"
#include "omni_topo_slam/core/mapping/place_node.h"
#include "omni_topo_slam/core/matching/similarity.h"

namespace omni_topo_slam
{
/** @brief Features of frames, by frame index (those of the kept members a map matches against). */
using FeatureMap = std::map<FrameIndex, std::shared_ptr<const IndexedFeatures>>;

/**
 * @brief The whole persistent state of a map: enough to go on mapping without the images.
 * What a map database holds and Pipeline::restore takes.
 */
struct MapState
{
  MapSnapshot snapshot;  ///< places (members ascending), edges, frames in processing order, next place id
  /// Per place, the members whose features are kept for representative updates, in the map's
  /// order; always includes the representative.
  std::map<PlaceId, std::vector<FrameIndex>> kept;
  std::map<PlaceId, MemberSimilarities> sims;  ///< per place, C among its kept members
  FeatureMap features;                         ///< the features of every kept member
  int session = 0;                             ///< the last mapping session (a session may have opened no place)
};

/** @brief What the pipeline measured for one frame beyond its record (FrameResult's counts). */
struct FrameCounts
{
  FrameIndex base_frame = -1;  ///< the representative or member that decided; -1: none
  int num_compared = 0;        ///< representatives and members compared
  int num_regions = 0;
  int num_features = 0;
  int num_tentative = 0;  ///< tentative matches with base_frame
  int num_inliers = 0;    ///< verified matches with base_frame
};

/**
 * @brief Everything one processed frame changed in the map's persistent state: what a database
 * commits per frame (MapStore::commitFrame). Built by Pipeline::changeOf right after the frame.
 */
struct FrameChange
{
  FrameRecord record;         ///< the frame as the map holds it (place, similarity, flags)
  std::int64_t position = 0;  ///< its rank in processing order (0: the map's first frame)
  FrameCounts counts;
  /// The places it changed, by id: its own and every one whose representative changed.
  std::vector<PlaceNode> places;
  /// The features of those places' kept members (the frame's own among them if its place keeps it).
  FeatureMap features;
  std::vector<EdgeRecord> edges;  ///< every edge at the frame's place (a new one, or one more traversal)
  bool all_edges = false;         ///< `edges` is every edge of the map (after a split): the others are gone
  /// Earlier frames whose place changed (a withdrawn loop closure's frames, now in its split places).
  std::vector<FrameRecord> moved;
  /// Places absorbed into another by this frame: (absorbed place, the place that took its members).
  std::vector<std::pair<PlaceId, PlaceId>> absorbed;
  /// The frame's C with its place: the frames of an absorbed place keep at most this similarity.
  double similarity = 0.0;
  std::vector<FrameIndex> released;  ///< frames whose features no place keeps any more
  PlaceId next_place_id = 0;         ///< the id the next new place gets
  int session = 0;                   ///< the mapping session of the frame
  /// The robot mapping that session ("" = unknown): recorded with the session if it names none yet.
  std::string robot;
};

}  // namespace omni_topo_slam
