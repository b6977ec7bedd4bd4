/**
 * @file place_index.h
 * @brief One descriptor index over the representatives of all places, to rank candidate places
 * for a new frame by votes at a cost that does not grow with the number of places.
 *
 * Each query descriptor votes for the place owning its nearest representative descriptor when
 * that neighbour passes the match distance threshold (the search visits `rank_checks` leaves). Places are ranked by votes normalised as
 * C is, votes / min(NP_query, NP_place).
 *
 * The index is incremental: a large FLANN index over everything seen up to its last build plus a
 * small "recent" index rebuilt when a representative is added. The recent part is folded into the
 * large one only once it exceeds kGrowthFactor times the large one's size, so each descriptor is
 * re-indexed O(log) times overall. When a place's representative changes, its old rows keep
 * voting for the place (they are features of one of its members) until the next full rebuild
 * indexes the new representative instead: a representative change costs nothing per frame.
 */
#pragma once

#include <map>
#include <memory>
#include <utility>
#include <vector>

#include "omni_topo_slam/core/matching/descriptor_index.h"
#include "omni_topo_slam/core/matching/similarity.h"

namespace omni_topo_slam
{
/** @brief Votes for places by nearest representative descriptor. */
class PlaceIndex
{
public:
  explicit PlaceIndex(const MatchParams& params);

  /// Adds a new place (indexed at once).
  void addPlace(PlaceId place, std::shared_ptr<const IndexedFeatures> representative);
  /// Records a place's new representative (indexed at the next full rebuild).
  void updatePlace(PlaceId place, std::shared_ptr<const IndexedFeatures> representative);
  void removePlace(PlaceId place);
  void clear();
  /// Replaces everything by these places with one build (loading a map).
  void rebuild(const std::vector<std::pair<PlaceId, std::shared_ptr<const IndexedFeatures>>>& places);

  /// Places by decreasing normalised votes (at most `max_places`; 0 = all with a vote).
  std::vector<std::pair<PlaceId, double>> rank(const FeatureSet& query, std::size_t max_places) const;

  std::size_t numPlaces() const { return live_.size(); }
  std::size_t numDescriptors() const;

private:
  /** @brief A block of rows in one of the two indices, owned by one place's representative. */
  struct Block
  {
    PlaceId place;
    std::shared_ptr<const IndexedFeatures> features;
  };
  /** @brief A FLANN index over the concatenated descriptors of some blocks. */
  struct Part
  {
    std::vector<Block> blocks;
    std::vector<int> row_block;  ///< block of each row
    cv::Mat descriptors;
    std::unique_ptr<DescriptorIndex> index;
    void build(const MatchParams& params);
  };

  void vote(const Part& part, const cv::Mat& query, std::vector<float>& best_distance,
            std::vector<PlaceId>& best_place) const;

  MatchParams params_;
  Part large_;
  Part recent_;
  /// Current representative of each place (what the next full rebuild indexes).
  std::map<PlaceId, std::shared_ptr<const IndexedFeatures>> live_;
};

}  // namespace omni_topo_slam
