#include "omni_topo_slam/core/mapping/place_graph.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <optional>

#include "omni_topo_slam/core/params.h"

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
FrameIndex redundantMember(const PlaceNode& place, FrameIndex keep)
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

void PlaceGraph::setParams(const MapParams& params)
{
  Params all;
  all.map = params;
  validate(all);
  params_ = params;
}

PlaceGraph::PlaceGraph(const MapParams& params) : params_(params)
{
}

const PlaceNode* PlaceGraph::place(PlaceId id) const
{
  const auto it = places_.find(id);
  return it == places_.end() ? nullptr : &it->second;
}

MapDecision PlaceGraph::addFrame(const FrameRecord& record, bool low_confidence, const CandidateFn& candidates,
                                 const SimilarityFn& similarity)
{
  MapDecision decision;
  FrameRecord frame = record;
  const PlaceId previous = current_;
  jumped_ = false;
  absorbed_frames_.clear();
  absorbed_edges_.clear();

  if (low_confidence && current_ != kNoPlace)
  {
    // Too few features to decide anything: stay where we are, change nothing else.
    PlaceNode& here = places_.at(current_);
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
    decide(frame, candidates, similarity, decision);
  }

  current_ = decision.place;
  frame.node = decision.place;
  frame.similarity = decision.similarity;
  frame.new_place = decision.new_place;
  frame.loop_closure = decision.loop_closure;
  frame.low_confidence = decision.low_confidence;
  frames_.push_back(frame);
  auditFrame(frames_.back(), previous, decision);
  return decision;
}

void PlaceGraph::decide(const FrameRecord& frame, const CandidateFn& candidates, const SimilarityFn& similarity,
                        MapDecision& decision)
{
  const double tau = params_.join_threshold;
  // C of this frame with one frame of the map (a batch of one).
  const auto compareWith = [&](FrameIndex base) { return similarity(frame.frame, { base }).front(); };

  // Step 1: the current place (temporal prior): its representative, then, when that fails but
  // is not far off, the kept members that bound the place (its views). A frame close to the
  // place's edge but beyond R's reach joins; the anchor on C(I, R) bounds how far the place can
  // stretch.
  double here_rep = -1.0;   // C(I, R(c))
  double here_best = -1.0;  // the evidence for staying: C(I, R(c)) or a member's C
  FrameIndex here_base = -1;
  if (current_ != kNoPlace)
  {
    const PlaceNode& here = places_.at(current_);
    here_rep = compareWith(here.record.representative).value;
    here_best = here_rep;
    here_base = here.record.representative;
    ++decision.num_compared;
    if (here_rep < tau && params_.member_checks > 0 && here_rep >= params_.member_anchor * tau)
    {
      std::vector<FrameIndex> bounds = views(current_, static_cast<std::size_t>(params_.member_checks) + 1);
      bounds.erase(bounds.begin());  // R, compared already
      const std::vector<PairSimilarity> cs =
          bounds.empty() ? std::vector<PairSimilarity>{} : similarity(frame.frame, bounds);
      for (std::size_t i = 0; i < bounds.size(); ++i)
      {
        const double c = cs[i].value;
        ++decision.num_compared;
        if (c > here_best)
        {
          here_best = c;
          here_base = bounds[i];
        }
      }
    }
  }
  const bool here_matches = here_best >= tau;

  // Step 2: rival places: every candidate when the current place fails; beyond the paper, its
  // `revisit_candidates` best-voted rivals even when it matches, so a robot that opened places
  // of its own on a revisit merges back into the older ones as soon as one matches better.
  // A pending jump (step 3) is verified again whatever the ranking says: consecutive frames can
  // only agree on it if each of them is compared with it.
  const bool pending = pending_count_ > 0 && places_.count(pending_place_) > 0;
  // A place opened a moment ago (fewer than loop_consistency frames) is not yet confirmed: the
  // place it was opened from is verified again whatever the ranking says.
  const bool young = current_ != kNoPlace && current_ == child_ && places_.count(parent_) > 0 &&
                     adjacent(current_, parent_) &&
                     places_.at(current_).record.members.size() < static_cast<std::size_t>(params_.loop_consistency);
  PlaceId rival = kNoPlace;
  double rival_s = -1.0;
  FrameIndex rival_base = -1;
  if (!here_matches || params_.revisit_candidates > 0 || pending || young)
  {
    std::vector<Candidate> ranked = candidates ? candidates() : std::vector<Candidate>{};
    // No ranking means "every place"; the rivals of a matching current place need a ranking.
    std::size_t limit = ranked.empty() && here_matches ? 0 : std::numeric_limits<std::size_t>::max();
    if (ranked.empty())
    {
      for (const auto& entry : places_)
        ranked.push_back(Candidate{ entry.first, -1 });
    }
    if (here_matches)
      limit = std::min(limit, static_cast<std::size_t>(params_.revisit_candidates));
    std::vector<PlaceId> to_verify;
    std::vector<FrameIndex> bases;
    // A place to verify with its view if that is a kept member, else with its representative.
    const auto verify = [&](PlaceId id, FrameIndex view) {
      const PlaceNode& p = places_.at(id);
      const bool view_kept = std::find(p.kept.begin(), p.kept.end(), view) != p.kept.end();
      to_verify.push_back(id);
      bases.push_back(view_kept ? view : p.record.representative);
    };
    // A place verified whatever the ranking says, beyond the limit: out of the ranking, and the
    // view the ranking named for it (-1: its representative).
    const auto verifyFirst = [&](PlaceId id, bool named_view) {
      const auto named = std::find_if(ranked.begin(), ranked.end(), [id](const Candidate& c) { return c.place == id; });
      verify(id, named_view && named != ranked.end() ? named->view : -1);
      ranked.erase(std::remove_if(ranked.begin(), ranked.end(), [id](const Candidate& c) { return c.place == id; }),
                   ranked.end());
      limit += limit < std::numeric_limits<std::size_t>::max() ? 1 : 0;
    };
    if (pending && pending_place_ != current_)
      verifyFirst(pending_place_, false);
    if (young && parent_ != pending_place_)
      verifyFirst(parent_, true);
    for (std::size_t i = 0; i < ranked.size() && to_verify.size() < limit; ++i)
    {
      if (ranked[i].place == current_ || places_.count(ranked[i].place) == 0 ||
          std::find(to_verify.begin(), to_verify.end(), ranked[i].place) != to_verify.end())
        continue;
      verify(ranked[i].place, ranked[i].view);
    }
    const std::vector<PairSimilarity> rs =
        bases.empty() ? std::vector<PairSimilarity>{} : similarity(frame.frame, bases);
    // The best rival, and the best neighbour of the current place among them: a neighbour that
    // matches is kept unless a jump beats it by more than jump_margin (a graph prior: along the
    // route the next place is a neighbour; a look-alike elsewhere is not).
    PlaceId neighbour = kNoPlace;
    double neighbour_s = -1.0;
    FrameIndex neighbour_base = -1;
    for (std::size_t i = 0; i < to_verify.size(); ++i)
    {
      // A jump needs matches all around the panorama: a look-alike elsewhere matches only where
      // it looks alike. Along the graph the sequence is the evidence.
      const PairSimilarity& r = rs[i];
      const double c = adjacent(current_, to_verify[i]) || r.coverage >= params_.loop_min_coverage ? r.value : 0.0;
      ++decision.num_compared;
      if (c > rival_s)
      {
        rival_s = c;
        rival = to_verify[i];
        rival_base = bases[i];
      }
      if (adjacent(current_, to_verify[i]) && c > neighbour_s)
      {
        neighbour_s = c;
        neighbour = to_verify[i];
        neighbour_base = bases[i];
      }
    }
    if (neighbour != kNoPlace && neighbour != rival && neighbour_s >= tau &&
        rival_s <= params_.jump_margin * neighbour_s)
    {
      rival = neighbour;
      rival_s = neighbour_s;
      rival_base = neighbour_base;
    }
  }
  // A rival wins only if it matches and is strictly more similar than the current place. A place
  // opened while a jump was pending is the pending frames' ordinary decision, not evidence
  // against the jump: its representative is a frame of a moment ago, which any frame matches.
  const bool detour = pending && current_ != kNoPlace &&
                      places_.at(current_).record.members.front() >= pending_since_ &&
                      (rival == pending_place_ || adjacent(pending_place_, rival));
  // On a revisit, the place the robot opened a moment ago is always the most similar (its
  // representative was taken just behind), so "strictly more similar" would lock the robot
  // into a chain of duplicates of the places it drives through. A matching rival last visited
  // well before the current place was opened is the established place: it wins.
  const bool established = rival != kNoPlace && current_ != kNoPlace && params_.established_gap > 0.0 &&
                           lastVisit(rival) < firstStamp(current_) - params_.established_gap;
  // A young place whose next frame goes back to the place it was opened from: the frame that
  // opened it was a dropout (an occlusion, a glint, a lighting change), and the young place,
  // whose representative was taken a moment ago, would outmatch its parent on every frame.
  // Only on a revisit of the parent (first seen well before this visit to it began): on a first
  // pass a place that fails for a frame has reached its end, and taking the robot back would
  // let it creep along the route.
  const bool returned = young && rival == parent_ && params_.established_gap > 0.0 &&
                        firstStamp(parent_) < visitStart(parent_) - params_.established_gap;
  bool take_rival = rival != kNoPlace && rival_s >= tau && (rival_s > here_best || detour || established || returned);
  // Like with like: a neighbour found through one of its views (the member nearest the frame)
  // would beat a current place measured at its representative, and the next frame the other way
  // round; the robot would flip between two places every frame. When the current place matched
  // at its representative, a neighbour must beat it at its representative too.
  std::optional<double> rival_rep;  // C(I, R(rival))
  if (rival != kNoPlace && rival_base == places_.at(rival).record.representative)
    rival_rep = rival_s;
  if (take_rival && !rival_rep && here_matches && here_base == places_.at(current_).record.representative &&
      adjacent(current_, rival) && !(detour || established || returned))
  {
    rival_rep = compareWith(places_.at(rival).record.representative).value;
    ++decision.num_compared;
    take_rival = *rival_rep > here_rep;
  }

  // Step 3: evidence before a loop closure. A jump to a place that is not a neighbour of the
  // current one (or any place at a session start) is taken only once `loop_consistency`
  // consecutive frames have pointed at it or at its neighbours; until then each frame keeps its
  // ordinary decision (stay, or a new place). A neighbour is an ordinary move along the graph.
  const bool jump = take_rival && !adjacent(current_, rival);
  if (jump)
  {
    const bool agrees = pending_count_ > 0 && (pending_place_ == rival || adjacent(pending_place_, rival));
    if (!agrees)
      pending_since_ = frame.frame;
    pending_count_ = agrees ? pending_count_ + 1 : 1;
    pending_place_ = rival;
    if (pending_count_ < params_.loop_consistency)
      take_rival = false;
    else
      pending_count_ = 0;
  }
  else
  {
    pending_count_ = 0;
    pending_place_ = kNoPlace;
  }

  if (take_rival)
  {
    // Step 3': join the rival; a place other than the current one closes a loop. Valgren's
    // update needs C(I, R) itself (rival_rep) when a member of the rival decided.
    PlaceNode& target = places_.at(rival);
    if (!rival_rep)
    {
      rival_rep = compareWith(target.record.representative).value;
      ++decision.num_compared;
    }
    decision.base_frame = rival_base;
    jumped_ = jump;
    join(target, frame, *rival_rep, similarity, decision);
    decision.place = rival;
    decision.similarity = *rival_rep;
    decision.loop_closure = true;  // (at a session start: relocalised in a known place)
    if (current_ != kNoPlace)
      addEdge(current_, rival);
    // The place opened on this visit duplicates the one joined now: the frame matched both and
    // the rival is the established place, or the place was opened by frames that were waiting
    // for this jump (a detour; after a restart, the first frame's place).
    if (params_.absorb_duplicates && ((established && here_matches) || detour || returned) &&
        places_.at(current_).record.label.empty())
      absorb(current_, rival, decision);
  }
  else if (here_matches)
  {
    // Step 1': stay. Valgren's update needs C(I, R) itself, whichever member decided.
    decision.base_frame = here_base;
    join(places_.at(current_), frame, here_rep, similarity, decision);
    decision.place = current_;
    decision.similarity = here_rep;
  }
  else
  {
    // Step 4: a new place, linked to where we came from.
    const PlaceId previous = current_;
    openPlace(frame, decision);
    if (previous != kNoPlace)
      addEdge(previous, decision.place);
    parent_ = previous;
    child_ = decision.place;
  }
}

void PlaceGraph::absorb(PlaceId from, PlaceId into, MapDecision& decision)
{
  PlaceNode& gone = places_.at(from);
  PlaceNode& keeper = places_.at(into);
  keeper.record.members.insert(keeper.record.members.end(), gone.record.members.begin(), gone.record.members.end());
  // The absorbed place is young: its frames are among the last ones. As revisits of the keeper
  // they are no surer than the frame that found it (its C with the keeper's representative).
  const FrameIndex first = *std::min_element(gone.record.members.begin(), gone.record.members.end());
  for (auto it = frames_.rbegin(); it != frames_.rend() && it->frame >= first; ++it)
  {
    if (it->node != from)
      continue;
    it->node = into;
    it->similarity = std::min(it->similarity, decision.similarity);
    absorbed_frames_.insert(absorbed_frames_.begin(), it->frame);
  }
  decision.released.insert(decision.released.end(), gone.kept.begin(), gone.kept.end());
  for (auto it = edges_.begin(); it != edges_.end();)
  {
    const auto [a, b] = it->first;
    if (a != from && b != from)
    {
      ++it;
      continue;
    }
    const PlaceId other = a == from ? b : a;
    if (other != into)
    {
      edges_[other < into ? std::make_pair(other, into) : std::make_pair(into, other)] += it->second;
      absorbed_edges_.emplace_back(other, it->second);
      if (audit_.active)
        for (int i = 0; i < it->second; ++i)
          audit_.edges.emplace_back(other, into);
    }
    it = edges_.erase(it);
  }
  if (pending_place_ == from)
    pending_place_ = into;
  places_.erase(from);
  decision.absorbed.emplace_back(from, into);
}

const FrameRecord* PlaceGraph::frameRecord(FrameIndex frame) const
{
  const auto it = std::lower_bound(frames_.begin(), frames_.end(), frame,
                                   [](const FrameRecord& f, FrameIndex i) { return f.frame < i; });
  return it != frames_.end() && it->frame == frame ? &*it : nullptr;
}

double PlaceGraph::stampOf(FrameIndex frame) const
{
  const FrameRecord* record = frameRecord(frame);
  return record ? record->stamp : std::numeric_limits<double>::quiet_NaN();
}

double PlaceGraph::lastVisit(PlaceId id) const
{
  const PlaceNode& p = places_.at(id);
  return stampOf(*std::max_element(p.record.members.begin(), p.record.members.end()));
}

double PlaceGraph::firstStamp(PlaceId id) const
{
  const PlaceNode& p = places_.at(id);
  return stampOf(*std::min_element(p.record.members.begin(), p.record.members.end()));
}

double PlaceGraph::visitStart(PlaceId id) const
{
  auto it = std::find_if(frames_.rbegin(), frames_.rend(), [id](const FrameRecord& f) { return f.node == id; });
  double start = std::numeric_limits<double>::quiet_NaN();
  for (; it != frames_.rend() && it->node == id; ++it)
    start = it->stamp;
  return start;
}

bool PlaceGraph::adjacent(PlaceId a, PlaceId b) const
{
  if (a == kNoPlace || b == kNoPlace)
    return false;
  return a == b || edges_.count(a < b ? std::make_pair(a, b) : std::make_pair(b, a)) > 0;
}

PlaceId PlaceGraph::openPlace(const FrameRecord& record, MapDecision& decision)
{
  PlaceNode place;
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

void PlaceGraph::join(PlaceNode& place, const FrameRecord& record, double s, const SimilarityFn& similarity,
                      MapDecision& decision)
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
  std::vector<FrameIndex> members;
  std::copy_if(place.kept.begin(), place.kept.end(), std::back_inserter(members),
               [rep](FrameIndex j) { return j != rep; });
  const std::vector<PairSimilarity> cs =
      members.empty() ? std::vector<PairSimilarity>{} : similarity(record.frame, members);
  place.sim[ordered(record.frame, rep)] = s;
  for (std::size_t i = 0; i < members.size(); ++i)
    place.sim[ordered(record.frame, members[i])] = cs[i].value;
  decision.num_member_updates += static_cast<int>(members.size());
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
      const FrameRecord* rep_record = frameRecord(rep_frame);
      place.record.pose = rep_record ? rep_record->pose : std::nullopt;
    }
    decision.representative_changes.emplace_back(place.record.id, place.record.representative);
  }
  // The new frame's features are needed only if it stays among the kept members.
  if (std::find(place.kept.begin(), place.kept.end(), record.frame) == place.kept.end())
    decision.released.push_back(record.frame);
}

void PlaceGraph::updateRepresentative(PlaceNode& place)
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

void PlaceGraph::addEdge(PlaceId a, PlaceId b)
{
  if (a == b)
    return;
  ++edges_[a < b ? std::make_pair(a, b) : std::make_pair(b, a)];
  if (audit_.active)
    audit_.edges.emplace_back(a, b);
}

bool PlaceGraph::holdsFeatures(FrameIndex frame) const
{
  return audit_.active &&
         std::any_of(audit_.run.begin(), audit_.run.end(), [frame](const auto& entry) { return entry.first == frame; });
}

void PlaceGraph::auditFrame(const FrameRecord& frame, PlaceId previous, MapDecision& decision)
{
  // A run this long is a closure the route has confirmed; it also bounds the features held.
  constexpr std::size_t kMaxRunFrames = 300;
  const PlaceId p = decision.place;
  if (!audit_.active)
  {
    // (A relocalisation at a session start came from nowhere: there is no route to audit.)
    if (!jumped_ || params_.loop_audit_time <= 0.0 || previous == kNoPlace)
      return;
    audit_.active = true;
    audit_.known_below = next_id_;
    for (FrameIndex f : absorbed_frames_)
      audit_.run.emplace_back(f, p);
    audit_.run.emplace_back(frame.frame, p);
    audit_.places = { p };
    // The jump's edge: from the place left, or from the neighbours of the place the waiting
    // frames had opened, which the jump absorbed (absorb() recorded those).
    if (absorbed_frames_.empty())
    {
      audit_.edges.emplace_back(previous, p);
      audit_.entry.insert(previous);
    }
    for (const auto& [other, traversals] : absorbed_edges_)
    {
      audit_.entry.insert(other);
      for (int i = 0; i < traversals; ++i)
        audit_.edges.emplace_back(other, p);
    }
    return;
  }
  if (params_.loop_audit_time <= 0.0)
  {
    endAudit(decision);
    return;
  }
  // A place opened on a miss along the run and absorbed into a known one now: its frames too.
  for (const auto& absorbed : decision.absorbed)
  {
    if (absorbed.second < audit_.known_below)
      for (FrameIndex f : absorbed_frames_)
        audit_.run.emplace_back(f, absorbed.second);
  }
  if (p < audit_.known_below && (!audit_.out || audit_.near.count(p)))
  {
    // Along the run (moves and further jumps between known places alike), or back to it after
    // a miss: the route still follows the known map.
    audit_.run.emplace_back(frame.frame, p);
    if (std::find(audit_.places.begin(), audit_.places.end(), p) == audit_.places.end())
      audit_.places.push_back(p);
    audit_.out = false;
    if (audit_.run.size() >= kMaxRunFrames)
      endAudit(decision);
    return;
  }
  if (!audit_.out && p >= audit_.known_below)
  {
    // The route left the known places. A return near the run counts as going on along it: to
    // its places or those within kNearHops edges of them, not through the way the robot came.
    constexpr int kNearHops = 3;
    audit_.out = true;
    audit_.left_at = frame.stamp;
    audit_.near.clear();
    std::vector<PlaceId> frontier = audit_.places;
    audit_.near.insert(frontier.begin(), frontier.end());
    for (int hop = 0; hop < kNearHops && !frontier.empty(); ++hop)
    {
      std::vector<PlaceId> next;
      for (const auto& [edge, traversals] : edges_)
      {
        for (const auto& [x, y] : { edge, std::make_pair(edge.second, edge.first) })
        {
          if (y >= audit_.known_below || audit_.near.count(y) || audit_.entry.count(y) ||
              std::find(frontier.begin(), frontier.end(), x) == frontier.end())
            continue;
          audit_.near.insert(y);
          next.push_back(y);
        }
      }
      frontier = std::move(next);
    }
  }
  // Out of the known map (or somewhere else in it) for loop_audit_time: the closure was a
  // look-alike's.
  if (audit_.out && frame.stamp - audit_.left_at >= params_.loop_audit_time)
  {
    splitRun(decision);
    endAudit(decision);
  }
}

void PlaceGraph::endAudit(MapDecision& decision)
{
  for (const auto& [f, unused] : audit_.run)
  {
    const FrameRecord* record = frameRecord(f);
    const PlaceNode* owner = record ? place(record->node) : nullptr;
    if (!owner || std::find(owner->kept.begin(), owner->kept.end(), f) == owner->kept.end())
      decision.released.push_back(f);
  }
  audit_ = Audit{};
}

void PlaceGraph::splitRun(MapDecision& decision)
{
  // The run's frames that are still where the closure put them, per known place.
  std::map<PlaceId, std::vector<FrameIndex>> taken;
  for (const auto& [f, a] : audit_.run)
  {
    const FrameRecord* record = frameRecord(f);
    if (record && record->node == a && places_.count(a))
      taken[a].push_back(f);
  }
  // Each known place keeps its own past: one of its kept members (with features) must stay.
  for (const auto& entry : taken)
  {
    const PlaceNode& known = places_.at(entry.first);
    const std::vector<FrameIndex>& frames = entry.second;  // (a structured binding cannot be captured in C++17)
    const bool keeps = std::any_of(known.kept.begin(), known.kept.end(), [&frames](FrameIndex k) {
      return std::find(frames.begin(), frames.end(), k) == frames.end();
    });
    if (!keeps)
      return;
  }
  std::map<PlaceId, PlaceId> to;
  for (PlaceId a : audit_.places)
  {
    const auto t = taken.find(a);
    if (t == taken.end())
      continue;
    std::vector<FrameIndex>& frames = t->second;
    std::sort(frames.begin(), frames.end());
    PlaceNode& known = places_.at(a);
    const auto isTaken = [&frames](FrameIndex f) { return std::binary_search(frames.begin(), frames.end(), f); };
    auto& members = known.record.members;
    members.erase(std::remove_if(members.begin(), members.end(), isTaken), members.end());
    known.kept.erase(std::remove_if(known.kept.begin(), known.kept.end(), isTaken), known.kept.end());
    for (auto it = known.sim.begin(); it != known.sim.end();)
      it = isTaken(it->first.first) || isTaken(it->first.second) ? known.sim.erase(it) : std::next(it);
    const FrameIndex old_rep = known.record.representative;
    if (isTaken(old_rep))
    {
      known.record.representative = known.kept.front();
      updateRepresentative(known);
      known.record.pose = frameRecord(known.record.representative)->pose;
      decision.representative_changes.emplace_back(a, known.record.representative);
    }
    else
    {
      updateRepresentative(known);  // N_R over the members that stay
    }

    // The new place: the run's frames in `known`, represented by the middle one.
    PlaceNode split;
    split.record.id = next_id_++;
    split.record.members = frames;
    split.record.representative = frames[frames.size() / 2];
    split.record.min_similarity = 1.0;
    split.record.pose = frameRecord(split.record.representative)->pose;
    split.record.session = session_;
    split.kept = { split.record.representative };
    // As revisits, the frames of a withdrawn closure have no evidence left: similarity 0.
    for (FrameIndex f : frames)
    {
      FrameRecord& r = *frameRecord(f);
      r.node = split.record.id;
      r.loop_closure = false;
      r.similarity = 0.0;
      decision.moved.push_back(f);
    }
    decision.representative_changes.emplace_back(split.record.id, split.record.representative);
    decision.split.emplace_back(a, split.record.id);
    to[a] = split.record.id;
    places_.emplace(split.record.id, std::move(split));
  }
  // The run's traversals move with its frames: into the known place becomes into its split.
  const auto mapped = [&to](PlaceId x) {
    const auto it = to.find(x);
    return it == to.end() ? x : it->second;
  };
  for (const auto& [a, b] : audit_.edges)
  {
    const auto key = a < b ? std::make_pair(a, b) : std::make_pair(b, a);
    const auto it = edges_.find(key);
    if (it == edges_.end() || !places_.count(a) || !places_.count(b))
      continue;
    if (--it->second <= 0)
      edges_.erase(it);
    const PlaceId ma = mapped(a), mb = mapped(b);
    if (ma != mb)
      ++edges_[ma < mb ? std::make_pair(ma, mb) : std::make_pair(mb, ma)];
  }
  pending_place_ = kNoPlace;
  pending_count_ = 0;
}

std::vector<FrameIndex> PlaceGraph::views(PlaceId id, std::size_t count) const
{
  const PlaceNode* p = place(id);
  if (!p || count == 0)
    return {};
  std::vector<FrameIndex> chosen{ p->record.representative };
  // closest[j]: the largest C of kept member j to a chosen view (unknown C counts as 0).
  std::vector<double> closest(p->kept.size(), -1.0);
  const auto c = [p](FrameIndex a, FrameIndex b) {
    const auto it = p->sim.find(ordered(a, b));
    return it == p->sim.end() ? 0.0 : it->second;
  };
  while (chosen.size() < std::min(count, p->kept.size()))
  {
    std::size_t next = p->kept.size();
    for (std::size_t j = 0; j < p->kept.size(); ++j)
    {
      const FrameIndex m = p->kept[j];
      if (std::find(chosen.begin(), chosen.end(), m) != chosen.end())
        continue;
      closest[j] = std::max(closest[j], c(m, chosen.back()));
      if (next == p->kept.size() || closest[j] < closest[next] || (closest[j] == closest[next] && m < p->kept[next]))
        next = j;
    }
    if (next == p->kept.size())
      break;
    chosen.push_back(p->kept[next]);
  }
  return chosen;
}

std::vector<FrameIndex> PlaceGraph::keptFrames() const
{
  std::vector<FrameIndex> frames;
  for (const auto& entry : places_)
    frames.insert(frames.end(), entry.second.kept.begin(), entry.second.kept.end());
  std::sort(frames.begin(), frames.end());
  return frames;
}

bool PlaceGraph::setLabel(PlaceId id, const std::string& label)
{
  const auto it = places_.find(id);
  if (it == places_.end())
    return false;
  it->second.record.label = label;
  return true;
}

void PlaceGraph::startSession()
{
  ++session_;
  current_ = kNoPlace;
  pending_place_ = kNoPlace;
  pending_count_ = 0;
  pending_since_ = -1;
  parent_ = kNoPlace;
  child_ = kNoPlace;
  audit_ = Audit{};
}

MapSnapshot PlaceGraph::snapshot() const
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
  snap.next_place_id = next_id_;
  return snap;
}

void PlaceGraph::restore(const MapSnapshot& snapshot, const std::map<PlaceId, std::vector<FrameIndex>>& kept,
                         const std::map<PlaceId, std::map<std::pair<FrameIndex, FrameIndex>, double>>& sims,
                         int session)
{
  clear();
  session_ = session;
  for (const auto& record : snapshot.nodes)
  {
    PlaceNode place;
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
  next_id_ = std::max(next_id_, snapshot.next_place_id);
  current_ = frames_.empty() ? kNoPlace : frames_.back().node;
}

void PlaceGraph::clear()
{
  places_.clear();
  edges_.clear();
  frames_.clear();
  current_ = kNoPlace;
  next_id_ = 0;
  session_ = 0;
  pending_place_ = kNoPlace;
  pending_count_ = 0;
  pending_since_ = -1;
  parent_ = kNoPlace;
  child_ = kNoPlace;
  audit_ = Audit{};
}

std::vector<FrameIndex> PlaceGraph::settleMembers(PlaceNode& place, int max_kept)
{
  std::vector<FrameIndex> released;
  const FrameIndex rep = place.record.representative;
  while (place.kept.size() > 1 && static_cast<int>(place.kept.size()) > max_kept)
  {
    const auto victim = std::find(place.kept.begin(), place.kept.end(), redundantMember(place, rep));
    const FrameIndex gone = *victim;
    place.kept.erase(victim);
    for (auto it = place.sim.begin(); it != place.sim.end();)
      it = (it->first.first == gone || it->first.second == gone) ? place.sim.erase(it) : std::next(it);
    released.push_back(gone);
  }
  updateRepresentative(place);
  return released;
}

}  // namespace omni_topo_slam
