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
/// The fold is built on the builder thread and replaces the large part this many index updates
/// (indexWaiting calls) after it started, waiting for the build if it is late.
constexpr int kFoldDelay = 8;
}  // namespace

void PlaceIndex::Part::build(const MatchParams& params)
{
  rows = 0;
  for (const auto& b : blocks)
    rows += b.features->size();
  cv::Mat descriptors(rows, 128, CV_32F);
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
  index = std::make_unique<DescriptorIndex>(std::move(descriptors), params);  // the one copy
}

PlaceIndex::PlaceIndex(const MatchParams& params) : params_(params)
{
  params_.kdtree_checks = params.rank_checks;  // votes need the nearest neighbour less exactly than C does
}

PlaceIndex::~PlaceIndex()
{
  dropFold();
}

bool PlaceIndex::isLive(const Block& block) const
{
  const auto it = live_.find(block.place);
  return it != live_.end() && it->second.count(block.frame) > 0;
}

void PlaceIndex::setViews(PlaceId place, const std::vector<View>& views)
{
  if (views.empty())
  {
    live_.erase(place);  // its rows stop voting; they go at the next full build
    return;
  }
  auto& live = live_[place];
  std::map<FrameIndex, std::shared_ptr<const IndexedFeatures>> next;
  for (const auto& [frame, features] : views)
  {
    next[frame] = features;
    if (live.count(frame) == 0)
      waiting_.push_back(Block{ place, frame, features, next_seq_++ });
  }
  live = std::move(next);
  if (!waiting_.empty())
    indexWaiting();
}

void PlaceIndex::indexWaiting()
{
  std::vector<Block> batch;
  for (auto& b : waiting_)
  {
    if (isLive(b))
      batch.push_back(std::move(b));
  }
  waiting_.clear();
  if (batch.empty())
    return;
  // Dead blocks are dropped from the recent part whenever it is rebuilt anyway.
  std::vector<Block> recent;
  for (auto& b : recent_.blocks)
  {
    if (isLive(b))
      recent.push_back(std::move(b));
  }
  recent.insert(recent.end(), std::make_move_iterator(batch.begin()), std::make_move_iterator(batch.end()));
  if (fold_.valid() && ++fold_calls_ >= kFoldDelay)
  {
    // The fold is due: the new large part replaces the old one, and the recent part keeps only
    // the views added since the fold's snapshot (the others are in the new large part).
    large_ = fold_.get();
    recent.erase(std::remove_if(recent.begin(), recent.end(), [this](const Block& b) { return b.seq <= fold_seq_; }),
                 recent.end());
  }
  else if (!fold_.valid())
  {
    int recent_rows = 0;
    for (const auto& b : recent)
      recent_rows += b.features->size();
    if (recent_rows > std::max<double>(kMinRecentRows, kGrowthFactor * large_.rows))
      startFold();
  }
  recent_ = Part{};
  recent_.blocks = std::move(recent);
  recent_.build(params_);
}

void PlaceIndex::startFold()
{
  // The snapshot: every place's live views, each the block created last for it.
  std::vector<Block> snapshot;
  for (const auto& [id, views] : live_)
  {
    for (const auto& [frame, features] : views)
      snapshot.push_back(Block{ id, frame, features, 0 });
  }
  fold_seq_ = next_seq_ - 1;
  fold_calls_ = 0;
  if (!builder_)
    builder_ = std::make_unique<TaskThread>();
  fold_ = builder_->run([blocks = std::move(snapshot), params = params_]() mutable {
    Part part;
    part.blocks = std::move(blocks);
    part.build(params);
    return part;
  });
}

void PlaceIndex::dropFold()
{
  if (fold_.valid())
    fold_.wait();
  fold_ = {};
}

void PlaceIndex::rebuild(const std::map<PlaceId, std::vector<View>>& places)
{
  clear();
  for (const auto& [place, views] : places)
  {
    for (const auto& [frame, features] : views)
    {
      live_[place][frame] = features;
      large_.blocks.push_back(Block{ place, frame, features, next_seq_++ });
    }
  }
  large_.build(params_);
}

void PlaceIndex::clear()
{
  dropFold();
  large_ = Part{};
  recent_ = Part{};
  waiting_.clear();
  live_.clear();
}

std::size_t PlaceIndex::numDescriptors() const
{
  return static_cast<std::size_t>(large_.rows + recent_.rows);
}

void PlaceIndex::vote(const Part& part, const cv::Mat& query, std::vector<float>& best_distance,
                      std::vector<const Block*>& best_block) const
{
  if (!part.index || part.rows == 0)
    return;
  std::vector<int> idx;
  std::vector<float> dist;
  part.index->nearest(query, idx, dist);
  for (std::size_t i = 0; i < idx.size(); ++i)
  {
    if (idx[i] < 0 || dist[i] >= best_distance[i])
      continue;
    const Block& block = part.blocks[static_cast<std::size_t>(part.row_block[static_cast<std::size_t>(idx[i])])];
    if (!isLive(block))
      continue;  // a view the place no longer lists
    best_distance[i] = dist[i];
    best_block[i] = &block;
  }
}

std::vector<RankedView> PlaceIndex::rank(const FeatureSet& query, std::size_t max_places) const
{
  std::vector<RankedView> ranked;
  if (query.empty() || live_.empty())
    return ranked;
  const auto n = static_cast<std::size_t>(query.descriptors.rows);
  std::vector<float> best_distance(n, static_cast<float>(params_.max_distance));
  std::vector<const Block*> best_block(n, nullptr);
  vote(large_, query.descriptors, best_distance, best_block);
  vote(recent_, query.descriptors, best_distance, best_block);

  // Votes per view; a place is as good as its best view (ties to the lower frame index).
  std::map<std::pair<PlaceId, FrameIndex>, std::pair<int, int>> votes;  // -> (votes, NP of the view)
  for (const Block* b : best_block)
  {
    if (b)
    {
      auto& v = votes[{ b->place, b->frame }];
      ++v.first;
      v.second = b->features->size();
    }
  }
  std::map<PlaceId, RankedView> best;
  for (const auto& [key, v] : votes)
  {
    const int np = std::max(1, std::min(static_cast<int>(query.size()), v.second));
    const double score = static_cast<double>(v.first) / np;
    auto [it, inserted] = best.emplace(key.first, RankedView{ key.first, key.second, score });
    if (!inserted && score > it->second.score)
      it->second = RankedView{ key.first, key.second, score };
  }
  for (const auto& entry : best)
    ranked.push_back(entry.second);
  std::stable_sort(ranked.begin(), ranked.end(),
                   [](const RankedView& a, const RankedView& b) { return a.score > b.score; });
  if (max_places > 0 && ranked.size() > max_places)
    ranked.resize(max_places);
  return ranked;
}

}  // namespace omni_topo_slam
