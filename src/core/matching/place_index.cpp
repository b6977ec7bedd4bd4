#include "omni_topo_slam/core/matching/place_index.h"

#include <algorithm>
#include <limits>

namespace omni_topo_slam
{
namespace
{
/// The recent part is folded into the large one when it exceeds this fraction of it.
constexpr double kGrowthFactor = 0.25;
/// ... or, while the large part is small, this many descriptors.
constexpr int kMinRecentRows = 4000;
}  // namespace

void PlaceIndex::Part::build(const MatchParams& params)
{
  int rows = 0;
  for (const auto& b : blocks)
    rows += b.features->size();
  descriptors.create(rows, 128, CV_32F);
  row_block.resize(static_cast<std::size_t>(rows));
  int row = 0;
  for (std::size_t k = 0; k < blocks.size(); ++k)
  {
    const cv::Mat& d = blocks[k].features->features().descriptors;
    if (d.rows == 0)
      continue;
    d.copyTo(descriptors.rowRange(row, row + d.rows));
    std::fill(row_block.begin() + row, row_block.begin() + row + d.rows, static_cast<int>(k));
    row += d.rows;
  }
  index = std::make_unique<DescriptorIndex>(descriptors, params);
}

PlaceIndex::PlaceIndex(const MatchParams& params) : params_(params)
{
  params_.kdtree_checks = params.rank_checks;  // votes need the nearest neighbour less exactly than C does
}

void PlaceIndex::addPlace(PlaceId place, std::shared_ptr<const IndexedFeatures> representative)
{
  live_[place] = representative;
  recent_.blocks.push_back(Block{ place, std::move(representative) });
  int recent_rows = 0;
  for (const auto& b : recent_.blocks)
    recent_rows += b.features->size();
  if (recent_rows > std::max<double>(kMinRecentRows, kGrowthFactor * large_.descriptors.rows))
  {
    // Fold: one full rebuild over every place's current representative.
    large_.blocks.clear();
    for (const auto& [id, features] : live_)
      large_.blocks.push_back(Block{ id, features });
    large_.build(params_);
    recent_ = Part{};
    return;
  }
  recent_.build(params_);
}

void PlaceIndex::updatePlace(PlaceId place, std::shared_ptr<const IndexedFeatures> representative)
{
  const auto it = live_.find(place);
  if (it != live_.end())
    it->second = std::move(representative);
}

void PlaceIndex::rebuild(const std::vector<std::pair<PlaceId, std::shared_ptr<const IndexedFeatures>>>& places)
{
  clear();
  for (const auto& [place, features] : places)
  {
    live_[place] = features;
    large_.blocks.push_back(Block{ place, features });
  }
  large_.build(params_);
}

void PlaceIndex::removePlace(PlaceId place)
{
  live_.erase(place);
}

void PlaceIndex::clear()
{
  large_ = Part{};
  recent_ = Part{};
  live_.clear();
}

std::size_t PlaceIndex::numDescriptors() const
{
  return static_cast<std::size_t>(large_.descriptors.rows + recent_.descriptors.rows);
}

void PlaceIndex::vote(const Part& part, const cv::Mat& query, std::vector<float>& best_distance,
                      std::vector<PlaceId>& best_place) const
{
  if (!part.index || part.descriptors.rows == 0)
    return;
  std::vector<int> idx;
  std::vector<float> dist;
  part.index->nearest(query, idx, dist);
  for (std::size_t i = 0; i < idx.size(); ++i)
  {
    if (idx[i] < 0 || dist[i] >= best_distance[i])
      continue;
    const Block& block = part.blocks[static_cast<std::size_t>(part.row_block[static_cast<std::size_t>(idx[i])])];
    if (live_.find(block.place) == live_.end())
      continue;  // the place was removed
    best_distance[i] = dist[i];
    best_place[i] = block.place;
  }
}

std::vector<std::pair<PlaceId, double>> PlaceIndex::rank(const FeatureSet& query, std::size_t max_places) const
{
  std::vector<std::pair<PlaceId, double>> ranked;
  if (query.empty() || live_.empty())
    return ranked;
  const auto n = static_cast<std::size_t>(query.descriptors.rows);
  std::vector<float> best_distance(n, static_cast<float>(params_.max_distance));
  std::vector<PlaceId> best_place(n, kNoPlace);
  vote(large_, query.descriptors, best_distance, best_place);
  vote(recent_, query.descriptors, best_distance, best_place);

  std::map<PlaceId, int> votes;
  for (PlaceId p : best_place)
  {
    if (p != kNoPlace)
      ++votes[p];
  }
  for (const auto& [place, count] : votes)
  {
    const int np = std::max(1, std::min(static_cast<int>(query.size()), live_.at(place)->size()));
    ranked.emplace_back(place, static_cast<double>(count) / np);
  }
  std::stable_sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  if (max_places > 0 && ranked.size() > max_places)
    ranked.resize(max_places);
  return ranked;
}

}  // namespace omni_topo_slam
