#include "omni_topo_slam/core/mapping/topological_map.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>

namespace omni_topo_slam
{
namespace
{
std::pair<FrameIndex, FrameIndex> ordered(FrameIndex a, FrameIndex b)
{
  return a < b ? std::make_pair(a, b) : std::make_pair(b, a);
}

/**
 * The kept member (other than `keep`) whose eviction changes R = argmax_i min_j C(i, j) least.
 * Removing j changes a row's minimum only where j is that row's unique minimum, and then raises it
 * to the row's second smallest value: the member with the smallest total rise is evicted. Among
 * those (typically every member that bounds no row), the most central one goes (largest sum of C
 * to the others), so the place's outer members stay; then the oldest. Needs two kept members.
 */
FrameIndex redundantMember(const Place& place, FrameIndex keep)
{
  const std::vector<FrameIndex>& kept = place.kept;
  const std::size_t n = kept.size();
  const auto c = [&place](FrameIndex a, FrameIndex b) {
    const auto it = place.sim.find(ordered(a, b));
    return it == place.sim.end() ? 0.0 : it->second;
  };
  std::vector<double> rise(n, 0.0), centrality(n, 0.0);
  for (std::size_t i = 0; i < n; ++i)
  {
    double lowest = std::numeric_limits<double>::infinity(), second = lowest;
    std::size_t argmin = n;
    for (std::size_t j = 0; j < n; ++j)
    {
      if (j == i)
        continue;
      const double v = c(kept[i], kept[j]);
      centrality[i] += v;
      if (v < lowest)
      {
        second = lowest;
        lowest = v;
        argmin = j;
      }
      else if (v < second)
      {
        second = v;
      }
    }
    if (argmin < n && std::isfinite(second))
      rise[argmin] += second - lowest;
  }
  std::size_t victim = n;
  for (std::size_t j = 0; j < n; ++j)
  {
    if (kept[j] == keep)
      continue;
    if (victim == n || rise[j] < rise[victim] || (rise[j] == rise[victim] && centrality[j] > centrality[victim]))
      victim = j;
  }
  return kept[victim];
}
}  // namespace

TopologicalMap::TopologicalMap(const MapParams& params) : params_(params)
{
}

const Place* TopologicalMap::place(PlaceId id) const
{
  const auto it = places_.find(id);
  return it == places_.end() ? nullptr : &it->second;
}

MapDecision TopologicalMap::addFrame(const FrameRecord& record, bool low_confidence, const CandidateFn& candidates,
                                     const SimilarityFn& similarity, const PrefetchFn& prefetch)
{
  MapDecision decision;
  FrameRecord frame = record;

  if (low_confidence && current_ != kNoPlace)
  {
    // Too few features to decide anything: stay where we are, change nothing else.
    Place& here = places_.at(current_);
    here.record.members.push_back(frame.frame);
    decision.place = current_;
    decision.low_confidence = true;
  }
  else if (places_.empty() || (low_confidence && current_ == kNoPlace))
  {
    decision.low_confidence = low_confidence;
    openPlace(frame, decision);
  }
  else
  {
    // Step 1: the current place's representative first (temporal prior).
    PlaceId best = kNoPlace;
    double best_s = -1.0;
    if (current_ != kNoPlace)
    {
      const Place& here = places_.at(current_);
      best = current_;
      if (prefetch)
        prefetch(frame.frame, { here.record.representative });
      best_s = similarity(frame.frame, here.record.representative);
      decision.base_frame = here.record.representative;
      ++decision.num_compared;
    }
    // Step 2: otherwise every candidate place. Beyond the paper: even when the current place
    // matches, its `revisit_candidates` best-voted rivals are verified too, so a robot that
    // opened places of its own on a revisit merges back into the older ones as soon as one of
    // them matches better (otherwise a revisit is seen only when the current place fails).
    const bool current_matches = best_s >= params_.join_threshold;
    if (!current_matches || params_.revisit_candidates > 0)
    {
      const auto consider = [&](PlaceId id) {
        if (id == current_)
          return;
        const auto it = places_.find(id);
        if (it == places_.end())
          return;
        const double s = similarity(frame.frame, it->second.record.representative);
        ++decision.num_compared;
        if (s > best_s)
        {
          best_s = s;
          best = id;
          decision.base_frame = it->second.record.representative;
        }
      };
      std::vector<PlaceId> ranked = candidates ? candidates() : std::vector<PlaceId>{};
      // No ranking means "every place"; the rivals of a matching current place need a ranking.
      std::size_t limit = ranked.empty() && current_matches ? 0 : std::numeric_limits<std::size_t>::max();
      if (ranked.empty())
      {
        for (const auto& entry : places_)
          ranked.push_back(entry.first);
      }
      if (current_matches)
        limit = std::min(limit, static_cast<std::size_t>(params_.revisit_candidates));
      std::vector<PlaceId> to_verify;
      for (std::size_t i = 0; i < ranked.size() && to_verify.size() < limit; ++i)
      {
        if (ranked[i] != current_)
          to_verify.push_back(ranked[i]);
      }
      if (prefetch)
      {
        std::vector<FrameIndex> bases;
        for (PlaceId id : to_verify)
        {
          if (const auto it = places_.find(id); it != places_.end())
            bases.push_back(it->second.record.representative);
        }
        prefetch(frame.frame, bases);
      }
      for (PlaceId id : to_verify)
        consider(id);
    }
    if (best != kNoPlace && best_s >= params_.join_threshold)
    {
      // Step 3: join the best place; a place other than the current one closes a loop.
      join(places_.at(best), frame, best_s, similarity, prefetch, decision);
      decision.place = best;
      decision.similarity = best_s;
      if (best != current_ && current_ != kNoPlace)
      {
        decision.loop_closure = true;
        addEdge(current_, best);
      }
      else if (current_ == kNoPlace)
      {
        decision.loop_closure = true;  // relocalised in a known place at a session start
      }
    }
    else
    {
      // Step 4: a new place, linked to where we came from.
      const PlaceId previous = current_;
      openPlace(frame, decision);
      if (previous != kNoPlace)
        addEdge(previous, decision.place);
    }
  }

  current_ = decision.place;
  frame.node = decision.place;
  frame.similarity = decision.similarity;
  frame.new_place = decision.new_place;
  frame.loop_closure = decision.loop_closure;
  frame.low_confidence = decision.low_confidence;
  frames_.push_back(frame);
  return decision;
}

PlaceId TopologicalMap::openPlace(const FrameRecord& record, MapDecision& decision)
{
  Place place;
  place.record.id = next_id_++;
  place.record.representative = record.frame;
  place.record.members = { record.frame };
  place.record.min_similarity = 1.0;
  place.record.pose = record.pose;
  place.record.session = session_;
  place.kept = { record.frame };
  const PlaceId id = place.record.id;
  places_.emplace(id, std::move(place));
  decision.place = id;
  decision.new_place = true;
  decision.similarity = 1.0;
  decision.base_frame = record.frame;
  decision.representative_changes.emplace_back(id, record.frame);
  return id;
}

void TopologicalMap::join(Place& place, const FrameRecord& record, double s, const SimilarityFn& similarity,
                          const PrefetchFn& prefetch, MapDecision& decision)
{
  place.record.members.push_back(record.frame);
  const bool singleton = place.kept.size() == 1;
  // I is closer to R than R's farthest member: R and N_R stay (Romero & Cazorla's rule).
  if (!singleton && s > place.record.min_similarity)
    return;
  if (s < params_.recompute_threshold)
    return;

  // Valgren's update over the kept members: C(I, j) for each, then R = argmax_i min_j C(i, j).
  const FrameIndex rep = place.record.representative;
  if (prefetch)
  {
    std::vector<FrameIndex> members;
    std::copy_if(place.kept.begin(), place.kept.end(), std::back_inserter(members), [rep](FrameIndex j) { return j != rep; });
    prefetch(record.frame, members);
  }
  for (FrameIndex j : place.kept)
  {
    double c = s;
    if (j != rep)
    {
      c = similarity(record.frame, j);
      ++decision.num_member_updates;
    }
    place.sim[ordered(record.frame, j)] = c;
  }
  place.kept.push_back(record.frame);

  // Bounded memory: evict the kept member that matters least to Valgren's rule (see
  // redundantMember), never R. Evicting the oldest instead let R follow the robot: the members
  // that bound the place were forgotten, and one place crept along the route.
  while (static_cast<int>(place.kept.size()) > params_.max_member_features)
  {
    const auto victim = std::find(place.kept.begin(), place.kept.end(), redundantMember(place, rep));
    const FrameIndex gone = *victim;
    place.kept.erase(victim);
    for (auto it = place.sim.begin(); it != place.sim.end();)
      it = (it->first.first == gone || it->first.second == gone) ? place.sim.erase(it) : std::next(it);
    decision.released.push_back(gone);
  }

  updateRepresentative(place);
  if (place.record.representative != rep)
  {
    // The place sits where its representative was taken.
    const FrameIndex rep_frame = place.record.representative;
    if (rep_frame == record.frame)
    {
      place.record.pose = record.pose;
    }
    else
    {
      const auto it = std::lower_bound(frames_.begin(), frames_.end(), rep_frame,
                                       [](const FrameRecord& f, FrameIndex i) { return f.frame < i; });
      place.record.pose = it != frames_.end() && it->frame == rep_frame ? it->pose : std::nullopt;
    }
    decision.representative_changes.emplace_back(place.record.id, place.record.representative);
  }
  // The new frame's features are needed only if it stays among the kept members.
  if (std::find(place.kept.begin(), place.kept.end(), record.frame) == place.kept.end())
    decision.released.push_back(record.frame);
}

void TopologicalMap::updateRepresentative(Place& place)
{
  if (place.kept.size() < 2)
  {
    place.record.min_similarity = 1.0;
    return;
  }
  const FrameIndex old_rep = place.record.representative;
  double best_min = -1.0;
  FrameIndex best = old_rep;
  double old_min = -1.0;
  for (FrameIndex i : place.kept)
  {
    double row_min = std::numeric_limits<double>::infinity();
    for (FrameIndex j : place.kept)
    {
      if (i == j)
        continue;
      const auto it = place.sim.find(ordered(i, j));
      if (it != place.sim.end())
        row_min = std::min(row_min, it->second);
    }
    if (i == old_rep)
      old_min = row_min;
    if (row_min > best_min)
    {
      best_min = row_min;
      best = i;
    }
  }
  // Ties keep the old representative.
  if (old_min >= best_min)
  {
    best = old_rep;
    best_min = old_min;
  }
  place.record.representative = best;
  place.record.min_similarity = std::isfinite(best_min) ? best_min : 1.0;
}

void TopologicalMap::addEdge(PlaceId a, PlaceId b)
{
  if (a == b)
    return;
  ++edges_[a < b ? std::make_pair(a, b) : std::make_pair(b, a)];
}

std::vector<std::pair<PlaceId, double>> TopologicalMap::rank(FrameIndex query, const std::vector<PlaceId>& candidates,
                                                             const SimilarityFn& similarity) const
{
  std::vector<std::pair<PlaceId, double>> ranked;
  const auto consider = [&](const Place& place) {
    ranked.emplace_back(place.record.id, similarity(query, place.record.representative));
  };
  if (candidates.empty())
  {
    for (const auto& entry : places_)
      consider(entry.second);
  }
  else
  {
    for (PlaceId id : candidates)
    {
      if (const Place* p = place(id))
        consider(*p);
    }
  }
  std::stable_sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  return ranked;
}

std::vector<FrameIndex> TopologicalMap::keptFrames() const
{
  std::vector<FrameIndex> frames;
  for (const auto& entry : places_)
    frames.insert(frames.end(), entry.second.kept.begin(), entry.second.kept.end());
  std::sort(frames.begin(), frames.end());
  return frames;
}

bool TopologicalMap::setLabel(PlaceId id, const std::string& label)
{
  const auto it = places_.find(id);
  if (it == places_.end())
    return false;
  it->second.record.label = label;
  return true;
}

void TopologicalMap::startSession()
{
  ++session_;
  current_ = kNoPlace;
}

MapSnapshot TopologicalMap::snapshot() const
{
  MapSnapshot snap;
  snap.nodes.reserve(places_.size());
  for (const auto& entry : places_)
  {
    PlaceRecord record = entry.second.record;
    std::sort(record.members.begin(), record.members.end());
    snap.nodes.push_back(std::move(record));
  }
  for (const auto& [key, count] : edges_)
    snap.edges.push_back(EdgeRecord{ key.first, key.second, count });
  snap.frames = frames_;
  return snap;
}

void TopologicalMap::restore(const MapSnapshot& snapshot, const std::map<PlaceId, std::vector<FrameIndex>>& kept,
                             const std::map<PlaceId, std::map<std::pair<FrameIndex, FrameIndex>, double>>& sims,
                             int session)
{
  clear();
  session_ = session;
  for (const auto& record : snapshot.nodes)
  {
    Place place;
    place.record = record;
    const auto k = kept.find(record.id);
    place.kept = k != kept.end() ? k->second : std::vector<FrameIndex>{ record.representative };
    const auto s = sims.find(record.id);
    if (s != sims.end())
      place.sim = s->second;
    next_id_ = std::max(next_id_, record.id + 1);
    session_ = std::max(session_, record.session);
    places_.emplace(record.id, std::move(place));
  }
  for (const auto& edge : snapshot.edges)
    edges_[{ std::min(edge.a, edge.b), std::max(edge.a, edge.b) }] = edge.traversals;
  frames_ = snapshot.frames;
  current_ = frames_.empty() ? kNoPlace : frames_.back().node;
}

void TopologicalMap::clear()
{
  places_.clear();
  edges_.clear();
  frames_.clear();
  current_ = kNoPlace;
  next_id_ = 0;
  session_ = 0;
}

}  // namespace omni_topo_slam
