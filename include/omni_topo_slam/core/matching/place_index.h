/**
 * @file place_index.h
 * @brief One descriptor index over a few views of every place (its representative and the kept
 * members that bound it), to rank candidate places for a new frame by votes at a cost that does
 * not grow with the number of places.
 *
 * Each query descriptor votes for the view owning its nearest indexed descriptor when that
 * neighbour passes the match distance threshold (the search visits `rank_checks` leaves). A view
 * scores its votes normalised as C is, votes / min(NP_query, NP_view); a place scores its best
 * view, and the ranking names that view, so the caller verifies the frame against the member of
 * the place it is closest to instead of a representative a few metres away.
 *
 * The index is incremental: a large FLANN index over everything seen up to its last build plus a
 * small "recent" index of the views added since, rebuilt when views are added. The recent part
 * is folded into the large one only once it exceeds kGrowthFactor times the large one's size, so
 * each descriptor is re-indexed O(log) times overall. A view that a place no longer lists stops
 * voting at once (its rows stay in the index until the next full build, when they are dropped).
 *
 * The fold (a full build over every live view, hundreds of milliseconds once the map is large)
 * runs on a thread of the index's own, from a snapshot of the live views, while the old large
 * part and the growing recent part go on voting. It replaces the large part a fixed number of
 * updates later (kFoldDelay), waiting for the build if it is late: where the swap happens does
 * not depend on timing, and builds seed the generator of their own thread, so the same updates
 * always give the same index.
 */
#pragma once

#include <map>
#include <memory>
#include <utility>
#include <vector>

#include <cstdint>
#include <future>

#include "omni_topo_slam/core/matching/descriptor_index.h"
#include "omni_topo_slam/core/matching/similarity.h"
#include "omni_topo_slam/core/task_thread.h"

namespace omni_topo_slam
{
/** @brief A place found by the index, with the view of it that got the most votes. */
struct RankedView
{
  PlaceId place = kNoPlace;
  FrameIndex view = -1;  ///< the frame (representative or kept member) to verify against
  double score = 0.0;    ///< votes / min(NP_query, NP_view)
};

/** @brief Votes for places by nearest view descriptor. */
class PlaceIndex
{
public:
  /// A view: a frame of a place and its features.
  using View = std::pair<FrameIndex, std::shared_ptr<const IndexedFeatures>>;

  explicit PlaceIndex(const MatchParams& params);
  /// Waits for a fold still being built.
  ~PlaceIndex();
  PlaceIndex(const PlaceIndex&) = delete;
  PlaceIndex& operator=(const PlaceIndex&) = delete;

  /// Sets the views of a place (a new place, or a changed set); views not listed stop voting.
  /// No views: the place is gone (absorbed into another).
  void setViews(PlaceId place, const std::vector<View>& views);
  void clear();
  /// Replaces everything by these places' views with one build (loading a map).
  void rebuild(const std::map<PlaceId, std::vector<View>>& places);

  /// Places by decreasing score (at most `max_places`; 0 = all with a vote).
  std::vector<RankedView> rank(const FeatureSet& query, std::size_t max_places) const;

  std::size_t numPlaces() const { return live_.size(); }
  /// Descriptors in the index (live or not).
  std::size_t numDescriptors() const;

private:
  /** @brief A block of rows in one of the two indices: one view of one place. */
  struct Block
  {
    PlaceId place;
    FrameIndex frame;
    std::shared_ptr<const IndexedFeatures> features;
    std::uint64_t seq;  ///< order of creation (what the recent part keeps after a fold)
  };
  /** @brief A FLANN index over the concatenated descriptors of some blocks. */
  struct Part
  {
    std::vector<Block> blocks;
    std::vector<int> row_block;  ///< block of each row
    int rows = 0;                ///< descriptors (held by the index)
    std::unique_ptr<DescriptorIndex> index;
    void build(const MatchParams& params);
  };

  bool isLive(const Block& block) const;
  void indexWaiting();
  /// Starts the fold: a full build over the live views, on the builder thread.
  void startFold();
  /// Waits for the fold being built, if any, and discards it.
  void dropFold();
  void vote(const Part& part, const cv::Mat& query, std::vector<float>& best_distance,
            std::vector<const Block*>& best_block) const;

  MatchParams params_;
  Part large_;
  Part recent_;
  /// Views added by the last setViews, to be indexed.
  std::vector<Block> waiting_;
  /// The current views of each place (what votes, and what the next full build indexes).
  std::map<PlaceId, std::map<FrameIndex, std::shared_ptr<const IndexedFeatures>>> live_;
  std::uint64_t next_seq_ = 0;  ///< seq of the next block
  /// The fold being built (valid while it is), the last seq its snapshot holds, and the index
  /// updates since it started.
  std::future<Part> fold_;
  std::uint64_t fold_seq_ = 0;
  int fold_calls_ = 0;
  std::unique_ptr<TaskThread> builder_;  ///< the thread that builds folds (started at the first)
};

}  // namespace omni_topo_slam
