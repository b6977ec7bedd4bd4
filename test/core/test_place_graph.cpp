// The incremental topological map on a scripted similarity matrix: places, representatives,
// N_R, edges and flags worked out by hand (see the comments at each frame).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>
#include <string>

#include "omni_topo_slam/core/mapping/place_graph.h"

using namespace omni_topo_slam;

namespace
{
/** @brief A symmetric similarity matrix given by its upper triangle; counts the queries. */
class ScriptedSimilarity
{
public:
  void set(FrameIndex a, FrameIndex b, double c) { values_[{ std::min(a, b), std::max(a, b) }] = c; }
  double operator()(FrameIndex query, FrameIndex base)
  {
    ++calls_;
    const auto it = values_.find({ std::min(query, base), std::max(query, base) });
    return it == values_.end() ? 0.0 : it->second;
  }
  int calls() const { return calls_; }
  void resetCalls() { calls_ = 0; }

private:
  std::map<std::pair<FrameIndex, FrameIndex>, double> values_;
  int calls_ = 0;
};

/// The map's batched similarity (PlaceGraph::SimilarityFn) over a function of one pair that
/// returns C or a PairSimilarity.
template <class PairFn>
PlaceGraph::SimilarityFn batched(PairFn pair)
{
  return [pair](FrameIndex query, const std::vector<FrameIndex>& bases) {
    std::vector<PairSimilarity> out;
    for (FrameIndex b : bases)
      out.push_back(PairSimilarity(pair(query, b)));
    return out;
  };
}

MapParams scriptParams()
{
  MapParams p;
  p.join_threshold = 0.3;
  p.recompute_threshold = 0.1;
  p.max_member_features = 12;
  // The paper's map: every jump at once, the representative alone decides (the extensions
  // have tests of their own).
  p.loop_consistency = 1;
  p.member_checks = 0;
  p.established_gap = 0.0;
  p.jump_margin = 1.0;
  p.loop_audit_time = 0.0;
  return p;
}

FrameRecord frame(FrameIndex i)
{
  FrameRecord r;
  r.frame = i;
  r.stamp = 100.0 + i;
  return r;
}

/// C of the scripted sequence of frames 0-6 (the hand-computed map's first frames).
ScriptedSimilarity scriptedSequence()
{
  ScriptedSimilarity s;
  s.set(1, 0, 0.8);
  s.set(2, 0, 0.5);
  s.set(2, 1, 0.9);
  s.set(3, 1, 0.1);
  s.set(4, 3, 0.7);
  s.set(5, 3, 0.05);
  s.set(5, 1, 0.6);
  s.set(5, 0, 0.7);
  s.set(5, 2, 0.4);
  s.set(6, 1, 0.2);
  s.set(6, 3, 0.25);
  return s;
}

std::vector<FrameIndex> members(const PlaceGraph& map, PlaceId id)
{
  auto m = map.place(id)->record.members;
  std::sort(m.begin(), m.end());
  return m;
}
}  // namespace

TEST(PlaceGraph, ScriptedSequenceGivesHandComputedMap)
{
  ScriptedSimilarity s = scriptedSequence();
  s.set(8, 6, 0.9);
  s.set(9, 6, 0.95);
  PlaceGraph map(scriptParams());
  const auto sim = batched([&s](FrameIndex q, FrameIndex b) { return s(q, b); });

  // f0: the first frame opens place 0.
  auto d = map.addFrame(frame(0), false, {}, sim);
  EXPECT_EQ(d.place, 0);
  EXPECT_TRUE(d.new_place);
  // f1: C(1,R=0) = 0.8 >= 0.3 joins; singleton -> R stays 0 (tie), N_R = 0.8.
  d = map.addFrame(frame(1), false, {}, sim);
  EXPECT_EQ(d.place, 0);
  EXPECT_FALSE(d.new_place);
  EXPECT_FALSE(d.loop_closure);
  EXPECT_DOUBLE_EQ(map.place(0)->record.min_similarity, 0.8);
  EXPECT_EQ(map.place(0)->record.representative, 0);
  // f2: C(2,0) = 0.5 <= N_R -> recompute with C(2,1) = 0.9. Row minima: 0 -> 0.5, 1 -> 0.8,
  // 2 -> 0.5, so R = 1 and N_R = 0.8.
  d = map.addFrame(frame(2), false, {}, sim);
  EXPECT_EQ(d.place, 0);
  EXPECT_EQ(d.num_member_updates, 1);
  EXPECT_EQ(map.place(0)->record.representative, 1);
  EXPECT_DOUBLE_EQ(map.place(0)->record.min_similarity, 0.8);
  ASSERT_EQ(d.representative_changes.size(), 1u);
  EXPECT_EQ(d.representative_changes[0], std::make_pair(PlaceId{ 0 }, FrameIndex{ 1 }));
  // f3: C(3,1) = 0.1 and no other place: new place 1, edge (0,1).
  d = map.addFrame(frame(3), false, {}, sim);
  EXPECT_EQ(d.place, 1);
  EXPECT_TRUE(d.new_place);
  // f4: joins place 1 (0.7); N_R = 0.7.
  d = map.addFrame(frame(4), false, {}, sim);
  EXPECT_EQ(d.place, 1);
  // f5: C(5,3) = 0.05 < 0.3, then place 0: C(5,1) = 0.6 -> joins place 0: a loop closure; edge
  // (0,1) traversed a second time. Recompute: C(5,0) = 0.7, C(5,2) = 0.4. Row minima:
  // 0 -> 0.5, 1 -> 0.6, 2 -> 0.4, 5 -> 0.4: R stays 1, N_R = 0.6.
  d = map.addFrame(frame(5), false, {}, sim);
  EXPECT_EQ(d.place, 0);
  EXPECT_TRUE(d.loop_closure);
  EXPECT_EQ(d.num_compared, 2);
  EXPECT_DOUBLE_EQ(d.similarity, 0.6);
  EXPECT_EQ(map.place(0)->record.representative, 1);
  EXPECT_DOUBLE_EQ(map.place(0)->record.min_similarity, 0.6);
  // f6: C(6,1) = 0.2, C(6,3) = 0.25: both below 0.3 -> new place 2, edge (0,2).
  d = map.addFrame(frame(6), false, {}, sim);
  EXPECT_EQ(d.place, 2);
  EXPECT_TRUE(d.new_place);
  // f7: too few features: stays in place 2 without any comparison.
  s.resetCalls();
  d = map.addFrame(frame(7), true, {}, sim);
  EXPECT_EQ(d.place, 2);
  EXPECT_TRUE(d.low_confidence);
  EXPECT_EQ(s.calls(), 0);
  // f8: joins place 2 (0.9), N_R = 0.9.
  d = map.addFrame(frame(8), false, {}, sim);
  EXPECT_EQ(d.place, 2);
  // f9: C(9,6) = 0.95 > N_R: the representative cannot change, one comparison only.
  s.resetCalls();
  d = map.addFrame(frame(9), false, {}, sim);
  EXPECT_EQ(d.place, 2);
  EXPECT_EQ(s.calls(), 1);
  EXPECT_EQ(d.num_member_updates, 0);

  EXPECT_EQ(map.numPlaces(), 3u);
  EXPECT_EQ(members(map, 0), (std::vector<FrameIndex>{ 0, 1, 2, 5 }));
  EXPECT_EQ(members(map, 1), (std::vector<FrameIndex>{ 3, 4 }));
  EXPECT_EQ(members(map, 2), (std::vector<FrameIndex>{ 6, 7, 8, 9 }));
  EXPECT_EQ(map.place(1)->record.representative, 3);
  EXPECT_DOUBLE_EQ(map.place(1)->record.min_similarity, 0.7);
  EXPECT_EQ(map.place(2)->record.representative, 6);
  EXPECT_DOUBLE_EQ(map.place(2)->record.min_similarity, 0.9);
  const auto& edges = map.edges();
  ASSERT_EQ(edges.size(), 2u);
  EXPECT_EQ(edges.at({ 0, 1 }), 2);
  EXPECT_EQ(edges.at({ 0, 2 }), 1);

  const MapSnapshot snap = map.snapshot();
  ASSERT_EQ(snap.frames.size(), 10u);
  EXPECT_TRUE(snap.frames[5].loop_closure);
  EXPECT_TRUE(snap.frames[7].low_confidence);
  EXPECT_TRUE(snap.frames[3].new_place);
  EXPECT_EQ(snap.frames[9].node, 2);
  EXPECT_DOUBLE_EQ(snap.frames[9].similarity, 0.95);
}

TEST(PlaceGraph, AsksForEachStepsComparisonsInOneBatch)
{
  // The scripted sequence above with rivals while staying: every call of the similarity names
  // frames of the map, none twice, and asks about the frame being added; step 1 and step 2 each
  // take one call, so a frame with rivals to check takes more than one.
  ScriptedSimilarity s = scriptedSequence();
  MapParams p = scriptParams();
  p.revisit_candidates = 1;
  PlaceGraph map(p);
  FrameIndex adding = -1;
  int batches = 0, problems = 0;
  const auto sim = [&](FrameIndex q, const std::vector<FrameIndex>& bases) {
    ++batches;
    const std::set<FrameIndex> distinct(bases.begin(), bases.end());
    problems += (q != adding || bases.empty() || distinct.size() != bases.size()) ? 1 : 0;
    std::vector<PairSimilarity> out;
    for (FrameIndex b : bases)
    {
      problems += b < adding ? 0 : 1;
      out.push_back(s(q, b));
    }
    return out;
  };
  const auto ranked = [] { return std::vector<Candidate>{}; };  // every place
  for (FrameIndex f = 0; f <= 6; ++f)
  {
    adding = f;
    map.addFrame(frame(f), false, ranked, sim);
  }
  EXPECT_EQ(problems, 0);
  EXPECT_GT(batches, 6);
  // The same map as the hand-computed one of the test above.
  EXPECT_EQ(members(map, 0), (std::vector<FrameIndex>{ 0, 1, 2, 5 }));
  EXPECT_EQ(members(map, 1), (std::vector<FrameIndex>{ 3, 4 }));
  EXPECT_EQ(members(map, 2), (std::vector<FrameIndex>{ 6 }));
}

TEST(PlaceGraph, CandidatesRestrictStepTwo)
{
  ScriptedSimilarity s;
  s.set(1, 0, 0.0);
  s.set(2, 0, 0.9);  // frame 2 would join place 0 ...
  PlaceGraph map(scriptParams());
  const auto sim = batched([&s](FrameIndex q, FrameIndex b) { return s(q, b); });
  map.addFrame(frame(0), false, {}, sim);
  map.addFrame(frame(1), false, {}, sim);  // place 1
  map.addFrame(frame(5), false, {}, sim);  // place 2, current
  // ... but only place 1 is a candidate, so it opens a new place instead.
  const auto d = map.addFrame(
      frame(2), false,
      [] {
        return std::vector<Candidate>{ { 1, -1 } };
      },
      sim);
  EXPECT_TRUE(d.new_place);
  EXPECT_EQ(map.numPlaces(), 4u);
}

TEST(PlaceGraph, RevisitCandidatesMergeBackIntoOlderPlace)
{
  // Place 0 = {0}, place 1 = {1} (current). Frame 2 matches place 1 (0.5) and place 0 better
  // (0.7). The paper's rule stays in place 1; with revisit_candidates = 1 the ranked rival is
  // verified and frame 2 joins place 0, closing a loop over the edge (0, 1).
  ScriptedSimilarity s;
  s.set(1, 0, 0.0);
  s.set(2, 1, 0.5);
  s.set(2, 0, 0.7);
  const auto sim = batched([&s](FrameIndex q, FrameIndex b) { return s(q, b); });
  const auto ranked = [] { return std::vector<Candidate>{ { 0, -1 } }; };
  for (int revisit : { 0, 1 })
  {
    MapParams p = scriptParams();
    p.revisit_candidates = revisit;
    PlaceGraph map(p);
    map.addFrame(frame(0), false, {}, sim);
    map.addFrame(frame(1), false, {}, sim);
    const auto d = map.addFrame(frame(2), false, ranked, sim);
    EXPECT_FALSE(d.new_place);
    if (revisit == 0)
    {
      EXPECT_EQ(d.place, 1);
      EXPECT_FALSE(d.loop_closure);
      EXPECT_EQ(d.num_compared, 1);
    }
    else
    {
      EXPECT_EQ(d.place, 0);
      EXPECT_TRUE(d.loop_closure);
      EXPECT_DOUBLE_EQ(d.similarity, 0.7);
      EXPECT_EQ(d.num_compared, 2);
      // Frame 1 opened place 1 from place 0 (one traversal); the loop closure is the second.
      ASSERT_EQ(map.snapshot().edges.size(), 1u);
      EXPECT_EQ(map.snapshot().edges.front().traversals, 2);
    }
  }
  // A rival that is only as similar as the current place does not win.
  s.set(2, 0, 0.5);
  MapParams p = scriptParams();
  p.revisit_candidates = 1;
  PlaceGraph map(p);
  map.addFrame(frame(0), false, {}, sim);
  map.addFrame(frame(1), false, {}, sim);
  EXPECT_EQ(map.addFrame(frame(2), false, ranked, sim).place, 1);
}

TEST(PlaceGraph, KeptMembersAreBoundedAndRepresentativeKept)
{
  MapParams p = scriptParams();
  p.max_member_features = 3;
  PlaceGraph map(p);
  // Frames 0..9 all alike (0.5 each): every join recomputes (0.5 <= N_R = 0.5).
  const auto sim = batched([](FrameIndex, FrameIndex) { return 0.5; });
  std::vector<FrameIndex> released;
  for (FrameIndex i = 0; i < 10; ++i)
  {
    const auto d = map.addFrame(frame(i), false, {}, sim);
    released.insert(released.end(), d.released.begin(), d.released.end());
  }
  ASSERT_EQ(map.numPlaces(), 1u);
  const PlaceNode& place = *map.place(0);
  EXPECT_EQ(place.record.members.size(), 10u);
  EXPECT_EQ(place.kept.size(), 3u);
  EXPECT_NE(std::find(place.kept.begin(), place.kept.end(), place.record.representative), place.kept.end());
  // Every frame ever kept is either still kept or was released: 10 frames, 3 kept.
  EXPECT_EQ(released.size(), 7u);
  EXPECT_EQ(map.keptFrames().size(), 3u);
}

TEST(PlaceGraph, BoundedMembersStillBoundThePlaceSoItCannotCreepAlongTheRoute)
{
  // A robot drives straight on: C(i, j) = 1 - |i - j| / 10, so C >= 0.5 within 5 frames. Valgren's
  // R = argmax_i min_j C(i, j) over a place's members sits in its middle, so a place ends about
  // 5 frames past its R: at most about 11 frames long. With 4 kept members the bound must hold
  // too: the members that bound the place (its first and last frames) must stay kept. Keeping
  // only the newest four instead would let R follow the robot and one place swallow the road.
  MapParams p = scriptParams();
  p.join_threshold = 0.5;
  p.recompute_threshold = 0.05;
  p.max_member_features = 4;
  PlaceGraph map(p);
  const auto sim = batched([](FrameIndex a, FrameIndex b) { return std::max(0.0, 1.0 - std::abs(a - b) / 10.0); });
  for (FrameIndex i = 0; i < 60; ++i)
    map.addFrame(frame(i), false, {}, sim);
  ASSERT_GE(map.numPlaces(), 5u);
  for (const auto& [id, place] : map.places())
  {
    const auto [first, last] = std::minmax_element(place.record.members.begin(), place.record.members.end());
    EXPECT_LE(*last - *first, 11) << "place " << id;
    EXPECT_LE(static_cast<int>(place.kept.size()), 4) << "place " << id;
  }
}

TEST(PlaceGraph, NewSessionClosesLoopWithoutEdgeFromLastPlace)
{
  ScriptedSimilarity s;
  s.set(1, 0, 0.0);
  s.set(2, 0, 0.8);
  PlaceGraph map(scriptParams());
  const auto sim = batched([&s](FrameIndex q, FrameIndex b) { return s(q, b); });
  map.addFrame(frame(0), false, {}, sim);
  map.addFrame(frame(1), false, {}, sim);
  ASSERT_EQ(map.edges().size(), 1u);
  map.startSession();
  const auto d = map.addFrame(frame(2), false, {}, sim);
  EXPECT_EQ(d.place, 0);
  EXPECT_TRUE(d.loop_closure);
  EXPECT_EQ(map.edges().size(), 1u);  // no edge from place 1: the robot was carried, not driven
  EXPECT_EQ(map.session(), 1);
}

TEST(PlaceGraph, RestoreGivesSameSnapshotAndContinues)
{
  ScriptedSimilarity s;
  s.set(1, 0, 0.8);
  s.set(2, 0, 0.1);
  s.set(3, 2, 0.9);
  PlaceGraph map(scriptParams());
  const auto sim = batched([&s](FrameIndex q, FrameIndex b) { return s(q, b); });
  for (FrameIndex i = 0; i < 4; ++i)
    map.addFrame(frame(i), false, {}, sim);
  map.setLabel(1, "kitchen");
  std::map<PlaceId, std::vector<FrameIndex>> kept;
  std::map<PlaceId, std::map<std::pair<FrameIndex, FrameIndex>, double>> sims;
  for (const auto& [id, place] : map.places())
  {
    kept[id] = place.kept;
    sims[id] = place.sim;
  }
  PlaceGraph copy(scriptParams());
  copy.restore(map.snapshot(), kept, sims);
  EXPECT_EQ(copy.numPlaces(), map.numPlaces());
  EXPECT_EQ(copy.place(1)->record.label, "kitchen");
  EXPECT_EQ(copy.currentPlace(), map.currentPlace());
  s.set(4, 2, 0.2);
  s.set(4, 0, 0.7);
  const auto a = map.addFrame(frame(4), false, {}, sim);
  const auto b = copy.addFrame(frame(4), false, {}, sim);
  EXPECT_EQ(a.place, b.place);
  EXPECT_EQ(a.loop_closure, b.loop_closure);
  EXPECT_EQ(copy.place(0)->record.min_similarity, map.place(0)->record.min_similarity);
  // Ids continue after the restored ones.
  s.set(5, 0, 0.0);
  EXPECT_EQ(copy.addFrame(frame(5), false, {}, sim).place, 2);
}

TEST(PlaceGraph, AJumpToANonNeighbourWaitsForConsecutiveFrames)
{
  // Places 0 = {0} and 1 = {1} are joined (frame 1 opened place 1 from place 0); place 2 = {2}
  // comes next (edge 1-2). Frames 10 and 11 both match place 0 (0.8) and nothing else: from
  // place 2, place 0 is no neighbour, a jump. With loop_consistency 2, frame 10 keeps its
  // ordinary decision (a new place, 3) and frame 11, the second frame to agree, closes the loop.
  // With loop_consistency 1 (the paper) frame 10 closes it at once.
  // Frame 11 also matches place 3, which frame 10 opened, better than place 0 (0.9, a frame of a
  // moment ago): that place is the pending frame's ordinary decision, no evidence against the
  // jump, and without a ranking (no revisit candidates) the pending place is verified anyway.
  // Once the jump is taken, place 3, opened while waiting for it, duplicates place 0: it is
  // absorbed (unless absorb_duplicates is off), frame 10 with it.
  ScriptedSimilarity s;
  s.set(10, 0, 0.8);
  s.set(11, 0, 0.8);
  s.set(11, 10, 0.9);
  const auto sim = batched([&s](FrameIndex q, FrameIndex b) { return s(q, b); });
  for (const auto& [consistency, absorb] : { std::pair{ 1, true }, std::pair{ 2, true }, std::pair{ 2, false } })
  {
    MapParams p = scriptParams();
    p.loop_consistency = consistency;
    p.absorb_duplicates = absorb;
    PlaceGraph map(p);
    for (FrameIndex f : { 0, 1, 2 })
      map.addFrame(frame(f), false, {}, sim);
    const auto d10 = map.addFrame(frame(10), false, {}, sim);
    const auto d11 = map.addFrame(frame(11), false, {}, sim);
    if (consistency == 1)
    {
      EXPECT_EQ(d10.place, 0);
      EXPECT_TRUE(d10.loop_closure);
      EXPECT_EQ(d11.place, 0);
      EXPECT_FALSE(d11.loop_closure);  // already there
    }
    else
    {
      EXPECT_TRUE(d10.new_place);
      EXPECT_EQ(d10.place, 3);
      EXPECT_FALSE(d10.loop_closure);
      EXPECT_EQ(d11.place, 0);
      EXPECT_TRUE(d11.loop_closure);
      EXPECT_DOUBLE_EQ(d11.similarity, 0.8);
      if (absorb)
      {
        ASSERT_EQ(d11.absorbed.size(), 1u);
        EXPECT_EQ(d11.absorbed.front(), std::make_pair(PlaceId{ 3 }, PlaceId{ 0 }));
        EXPECT_EQ(map.numPlaces(), 3u);
        EXPECT_EQ(map.frames()[3].node, 0);
        EXPECT_EQ(map.edges().count({ 0, 2 }), 1u);  // the edge 2-3 became 0-2
      }
      else
      {
        EXPECT_TRUE(d11.absorbed.empty());
        EXPECT_EQ(map.numPlaces(), 4u);
      }
    }
  }
}

TEST(PlaceGraph, FramesThatPointAtUnrelatedPlacesNeverCloseALoop)
{
  // Frames 10, 11, 12 each match a different old place (0, 3, 0 with 3 no neighbour of 0):
  // no two consecutive frames agree, so with loop_consistency 2 none of them jumps.
  ScriptedSimilarity s;
  s.set(10, 0, 0.8);
  s.set(11, 3, 0.8);
  s.set(12, 0, 0.8);
  const auto sim = batched([&s](FrameIndex q, FrameIndex b) { return s(q, b); });
  MapParams p = scriptParams();
  p.loop_consistency = 2;
  PlaceGraph map(p);
  for (FrameIndex f : { 0, 1, 2, 3, 4 })
    map.addFrame(frame(f), false, {}, sim);  // a chain of places 0-1-2-3-4
  for (FrameIndex f : { 10, 11, 12 })
  {
    const auto d = map.addFrame(frame(f), false, {}, sim);
    EXPECT_TRUE(d.new_place) << "frame " << f;
    EXPECT_FALSE(d.loop_closure) << "frame " << f;
  }
}

TEST(PlaceGraph, AMoveToANeighbourNeedsNoConsistency)
{
  // Place 0 = {0}, 1 = {1}: neighbours. Back in place 1, frame 2 matches place 0 better (0.9
  // against 0.4, both above 0.3): a move along an edge is taken at once, whatever
  // loop_consistency says.
  ScriptedSimilarity s;
  s.set(2, 1, 0.4);
  s.set(2, 0, 0.9);
  const auto sim = batched([&s](FrameIndex q, FrameIndex b) { return s(q, b); });
  MapParams p = scriptParams();
  p.loop_consistency = 5;
  p.revisit_candidates = 1;
  PlaceGraph map(p);
  map.addFrame(frame(0), false, {}, sim);
  map.addFrame(frame(1), false, {}, sim);
  const auto d = map.addFrame(
      frame(2), false,
      [] {
        return std::vector<Candidate>{ { 0, -1 } };
      },
      sim);
  EXPECT_EQ(d.place, 0);
  EXPECT_TRUE(d.loop_closure);
}

TEST(PlaceGraph, AJumpNeedsMatchesAllAroundTheNeighboursDoNot)
{
  // Places 0 = {0}, 1 = {1}, 2 = {2} in a row (edges 0-1, 1-2). Frame 3 matches place 2 (0.4)
  // and place 0 (0.9), which is not a neighbour of 2: taken only when the matches with frame 0
  // reach loop_min_coverage of the panorama (a look-alike matches in one part of it). Frame 3
  // matching place 1 instead, a neighbour, is taken whatever the coverage.
  for (const double coverage : { 0.25, 0.75 })
  {
    for (const FrameIndex target : { FrameIndex{ 0 }, FrameIndex{ 1 } })
    {
      ScriptedSimilarity s;
      s.set(3, 2, 0.4);
      s.set(3, target, 0.9);
      const auto sim = batched([&s, target, coverage](FrameIndex q, FrameIndex b) {
        return PairSimilarity(s(q, b), b == target ? coverage : 1.0);
      });
      MapParams p = scriptParams();
      p.loop_min_coverage = 0.5;
      p.revisit_candidates = 1;
      PlaceGraph map(p);
      for (FrameIndex f : { 0, 1, 2 })
        ASSERT_TRUE(map.addFrame(frame(f), false, {}, sim).new_place);
      const auto ranked = [target] { return std::vector<Candidate>{ { static_cast<PlaceId>(target), -1 } }; };
      const auto d = map.addFrame(frame(3), false, ranked, sim);
      const bool taken = target == 1 || coverage >= 0.5;
      EXPECT_EQ(d.place, taken ? target : 2) << "target " << target << " coverage " << coverage;
      EXPECT_EQ(d.loop_closure, taken) << "target " << target << " coverage " << coverage;
    }
  }
}

TEST(PlaceGraph, AFrameCloseToAMemberThatBoundsThePlaceJoinsItWithinTheAnchor)
{
  // Place 0 = {0, 1, 2} with R = 1 (C 0.9 between neighbours, 0.5 between 0 and 2): members 0
  // and 2 bound it. Frame 3 is beyond R (C(3, 1) = 0.2 < 0.3) but close to member 2 (0.8). With
  // member_checks 2 and anchor 0.5 (C(3, R) >= 0.15) it joins place 0 on member 2's evidence;
  // with one check only member 0 (the older of the two equally far) is compared; without
  // member checks, or with an anchor it misses (0.8 * 0.3 = 0.24 > 0.2), it opens a new place.
  ScriptedSimilarity s;
  s.set(1, 0, 0.9);
  s.set(2, 1, 0.9);
  s.set(2, 0, 0.5);
  s.set(3, 2, 0.8);
  s.set(3, 1, 0.2);
  s.set(3, 0, 0.1);
  const auto sim = batched([&s](FrameIndex q, FrameIndex b) { return s(q, b); });
  struct Case
  {
    int checks;
    double anchor;
    bool joins;
  };
  for (const Case& c : { Case{ 2, 0.5, true }, Case{ 1, 0.5, false }, Case{ 0, 0.5, false }, Case{ 2, 0.8, false } })
  {
    MapParams p = scriptParams();
    p.member_checks = c.checks;
    p.member_anchor = c.anchor;
    PlaceGraph map(p);
    for (FrameIndex f : { 0, 1, 2 })
      map.addFrame(frame(f), false, {}, sim);
    ASSERT_EQ(map.place(0)->record.representative, 1);
    const auto d = map.addFrame(frame(3), false, {}, sim);
    EXPECT_EQ(d.new_place, !c.joins) << "checks " << c.checks << " anchor " << c.anchor;
    if (c.joins)
    {
      EXPECT_EQ(d.place, 0);
      EXPECT_DOUBLE_EQ(d.similarity, 0.2);  // C(frame, R): the member decided, R is the place
      EXPECT_EQ(d.base_frame, 2);
      EXPECT_FALSE(d.loop_closure);
      // Valgren's update used C(3, R) = 0.2, not the member's 0.8: the row minima are 0: 0.1,
      // 1: 0.2, 2: 0.5, 3: 0.1, so R moves to 2, the middle of the longer place, with N_R 0.5.
      EXPECT_EQ(map.place(0)->record.representative, 2);
      EXPECT_DOUBLE_EQ(map.place(0)->record.min_similarity, 0.5);
    }
  }
}

TEST(PlaceGraph, AnEstablishedPlaceWinsOverTheDuplicateOpenedAMomentAgo)
{
  // Frame i is stamped 100 + i s. Place 0 = {0}; frame 50 opens place 1 (edge 0-1). Frame 51
  // matches place 1 best (0.9: its representative is the frame just before) and place 0 too
  // (0.5). Place 0 was last visited 50 s before place 1 opened: with established_gap 15 s frame
  // 51 goes back to it; without, it stays in the more similar place 1.
  ScriptedSimilarity s;
  s.set(51, 50, 0.9);
  s.set(51, 0, 0.5);
  const auto sim = batched([&s](FrameIndex q, FrameIndex b) { return s(q, b); });
  const auto ranked = [] { return std::vector<Candidate>{ { 0, -1 } }; };
  for (double gap : { 0.0, 15.0 })
  {
    MapParams p = scriptParams();
    p.established_gap = gap;
    PlaceGraph map(p);
    map.addFrame(frame(0), false, {}, sim);
    map.addFrame(frame(50), false, {}, sim);
    const auto d = map.addFrame(frame(51), false, ranked, sim);
    EXPECT_EQ(d.place, gap > 0.0 ? 0 : 1) << "gap " << gap;
    EXPECT_DOUBLE_EQ(d.similarity, gap > 0.0 ? 0.5 : 0.9);  // C(51, R) of the place it joined
  }
}

TEST(PlaceGraph, ThePlaceJustLeftIsNotEstablished)
{
  // Driving on: place 0 = {0, 1, 2}, frame 3 opens place 1. Frame 4 matches place 1 (0.9) and
  // still place 0 (0.5), last visited 1 s before place 1 opened: it stays in place 1.
  ScriptedSimilarity s;
  s.set(1, 0, 0.9);
  s.set(2, 0, 0.8);
  s.set(2, 1, 0.9);
  s.set(4, 3, 0.9);
  s.set(4, 0, 0.5);
  const auto sim = batched([&s](FrameIndex q, FrameIndex b) { return s(q, b); });
  MapParams p = scriptParams();
  p.established_gap = 15.0;
  PlaceGraph map(p);
  for (FrameIndex f : { 0, 1, 2, 3 })
    map.addFrame(frame(f), false, {}, sim);
  ASSERT_EQ(map.numPlaces(), 2u);
  const auto d = map.addFrame(
      frame(4), false,
      [] {
        return std::vector<Candidate>{ { 0, -1 } };
      },
      sim);
  EXPECT_EQ(d.place, 1);
}

/// A revisit: place 0 = {0, 1, 2} (100-102 s; frame 1 is its representative), place 1 = {3, 4, 5}
/// (edge 0-1), then frame 40 (140 s) is back in place 0, a move to a neighbour.
ScriptedSimilarity revisitOfPlaceZero()
{
  ScriptedSimilarity s;
  s.set(1, 0, 0.9);
  s.set(2, 0, 0.8);
  s.set(2, 1, 0.9);
  s.set(4, 3, 0.9);
  s.set(5, 3, 0.9);
  s.set(5, 4, 0.9);
  s.set(40, 0, 0.8);
  s.set(40, 1, 0.8);
  return s;
}

TEST(PlaceGraph, APlaceOpenedByADropoutOnARevisitIsAbsorbedWhenTheNextFrameGoesBack)
{
  // On the revisit of place 0 (its visit began at 140 s, it was first seen at 100 s), frame 41
  // matches nothing (an occlusion) and opens place 2 (edge 0-2). Frame 42 matches place 2 best
  // (0.9: its representative is the frame just before) and place 0 well (0.5). With
  // loop_consistency 2 one frame does not confirm a new place: place 0 is verified again
  // although the ranking does not name it, frame 42 goes back to it and place 2 is absorbed.
  // With loop_consistency 1 (the paper's map) frame 42 stays in place 2.
  ScriptedSimilarity s = revisitOfPlaceZero();
  s.set(42, 41, 0.9);
  s.set(42, 1, 0.5);
  const auto sim = batched([&s](FrameIndex q, FrameIndex b) { return s(q, b); });
  const auto none = [] { return std::vector<Candidate>{ { 7, -1 } }; };  // names no place there is
  for (int consistency : { 1, 2 })
  {
    MapParams p = scriptParams();
    p.loop_consistency = consistency;
    p.established_gap = 15.0;
    PlaceGraph map(p);
    for (FrameIndex f : { 0, 1, 2, 3, 4, 5 })
      map.addFrame(frame(f), false, {}, sim);
    ASSERT_EQ(map.addFrame(frame(40), false, {}, sim).place, 0);
    ASSERT_TRUE(map.addFrame(frame(41), false, none, sim).new_place);
    const auto d = map.addFrame(frame(42), false, none, sim);
    if (consistency == 1)
    {
      EXPECT_EQ(d.place, 2);
      EXPECT_EQ(map.numPlaces(), 3u);
      continue;
    }
    EXPECT_EQ(d.place, 0);
    EXPECT_DOUBLE_EQ(d.similarity, 0.5);
    ASSERT_EQ(d.absorbed.size(), 1u);
    EXPECT_EQ(d.absorbed.front(), std::make_pair(PlaceId{ 2 }, PlaceId{ 0 }));
    EXPECT_EQ(map.numPlaces(), 2u);
    EXPECT_EQ(members(map, 0), (std::vector<FrameIndex>{ 0, 1, 2, 40, 41, 42 }));
    EXPECT_EQ(map.edges().size(), 1u);  // 0-1 only
  }
}

TEST(PlaceGraph, APlaceOpenedOnTheFirstPassOrConfirmedByConsecutiveFramesKeepsThem)
{
  // First pass: place 0 = {0, 1, 2}; frame 3 opens place 1, frame 4 matches it (0.9) and place 0
  // again (0.5): place 0 is not being revisited, so its end stays where it was (no creeping),
  // and frame 4 stays in place 1.
  // Revisit: as in the test above, but frame 42 also misses place 0 (0.2) and stays in place 2,
  // which then holds two frames, confirmed with loop_consistency 2. Frame 43 matches place 0
  // again (0.5) and place 2 better (0.9): it stays in place 2.
  ScriptedSimilarity s = revisitOfPlaceZero();
  s.set(4, 1, 0.5);
  s.set(42, 41, 0.9);
  s.set(42, 1, 0.2);
  s.set(43, 41, 0.9);
  s.set(43, 42, 0.9);
  s.set(43, 1, 0.5);
  const auto sim = batched([&s](FrameIndex q, FrameIndex b) { return s(q, b); });
  const auto ranked = [] { return std::vector<Candidate>{ { 0, -1 } }; };
  MapParams p = scriptParams();
  p.loop_consistency = 2;
  p.established_gap = 15.0;
  PlaceGraph map(p);
  for (FrameIndex f : { 0, 1, 2, 3 })
    map.addFrame(frame(f), false, {}, sim);
  EXPECT_EQ(map.addFrame(frame(4), false, ranked, sim).place, 1);
  map.addFrame(frame(5), false, {}, sim);
  ASSERT_EQ(map.addFrame(frame(40), false, {}, sim).place, 0);
  ASSERT_TRUE(map.addFrame(frame(41), false, {}, sim).new_place);
  EXPECT_EQ(map.addFrame(frame(42), false, ranked, sim).place, 2);
  const auto d = map.addFrame(frame(43), false, ranked, sim);
  EXPECT_EQ(d.place, 2);
  EXPECT_TRUE(d.absorbed.empty());
  EXPECT_EQ(map.numPlaces(), 3u);
}

TEST(PlaceGraph, ANeighbourMustBeatTheCurrentPlaceLikeWithLike)
{
  // Place 0 = {0, 1, 2} (R = 1), place 1 = {3, 4, 5} (R = 4, edge 0-1). Frame 6 matches place 1's
  // representative (0.5); the ranking names place 0 through its member 2, which frame 6 matches
  // better (0.7) than place 1's representative, while place 0's representative matches less
  // (0.3). Compared at their representatives, place 1 is the nearer centre: frame 6 stays (a
  // member against a representative would send it to place 0, and the next frame back).
  ScriptedSimilarity s;
  s.set(1, 0, 0.9);
  s.set(2, 0, 0.8);
  s.set(2, 1, 0.9);
  s.set(4, 3, 0.9);
  s.set(5, 3, 0.8);
  s.set(5, 4, 0.9);
  s.set(6, 4, 0.5);
  s.set(6, 2, 0.7);
  s.set(6, 1, 0.3);
  const auto sim = batched([&s](FrameIndex q, FrameIndex b) { return s(q, b); });
  PlaceGraph map(scriptParams());
  for (FrameIndex f : { 0, 1, 2, 3, 4, 5 })
    map.addFrame(frame(f), false, {}, sim);
  ASSERT_EQ(map.place(0)->record.representative, 1);
  ASSERT_EQ(map.place(1)->record.representative, 4);
  const auto d = map.addFrame(
      frame(6), false,
      [] {
        return std::vector<Candidate>{ { 0, 2 } };
      },
      sim);
  EXPECT_EQ(d.place, 1);
  EXPECT_FALSE(d.loop_closure);
  EXPECT_DOUBLE_EQ(d.similarity, 0.5);
}

TEST(PlaceGraph, AMatchingNeighbourIsPreferredToALookAlikeElsewhere)
{
  // A chain of places 0-1-2-3, the robot in place 3. Frame 10 matches neither 3 nor its
  // neighbour 2 well enough (0.35 for 2 is a match at 0.3), and place 0 (no neighbour) a bit
  // better (0.4): with jump_margin 1.25 it moves on to place 2 (0.4 <= 1.25 * 0.35); with 1.0
  // (the most similar wins, and loop_consistency 1) it jumps to place 0.
  ScriptedSimilarity s;
  s.set(10, 2, 0.35);
  s.set(10, 0, 0.4);
  const auto sim = batched([&s](FrameIndex q, FrameIndex b) { return s(q, b); });
  const auto ranked = [] { return std::vector<Candidate>{ { 0, -1 }, { 2, -1 } }; };
  for (double margin : { 1.0, 1.25 })
  {
    MapParams p = scriptParams();
    p.jump_margin = margin;
    PlaceGraph map(p);
    for (FrameIndex f : { 0, 1, 2, 3 })
      map.addFrame(frame(f), false, {}, sim);
    ASSERT_EQ(map.currentPlace(), 3);
    const auto d = map.addFrame(frame(10), false, ranked, sim);
    EXPECT_EQ(d.place, margin > 1.0 ? 2 : 0) << "margin " << margin;
  }
}

TEST(PlaceGraph, ADuplicateOpenedOnARevisitIsAbsorbedByTheEstablishedPlace)
{
  // Places 0 = {0} and 1 = {1} (edge 0-1), seen at 100-101 s. At 150 s frame 50 fails place 1
  // and opens place 2 (edge 1-2); frame 51 matches place 2 (0.9) and place 0 (0.5), last seen
  // 49 s before place 2 opened. It goes to place 0, and place 2, a duplicate, is absorbed: its
  // frames move to place 0, its edge 1-2 becomes a second traversal of 0-1, its kept features
  // are released, and its id is not given to the next place.
  ScriptedSimilarity s;
  s.set(51, 50, 0.9);
  s.set(51, 0, 0.5);
  const auto sim = batched([&s](FrameIndex q, FrameIndex b) { return s(q, b); });
  const auto ranked = [] { return std::vector<Candidate>{ { 0, -1 } }; };
  for (bool absorb : { false, true })
  {
    MapParams p = scriptParams();
    p.established_gap = 15.0;
    p.absorb_duplicates = absorb;
    PlaceGraph map(p);
    map.addFrame(frame(0), false, {}, sim);
    map.addFrame(frame(1), false, {}, sim);
    ASSERT_TRUE(map.addFrame(frame(50), false, {}, sim).new_place);
    const auto d = map.addFrame(frame(51), false, ranked, sim);
    EXPECT_EQ(d.place, 0);
    EXPECT_TRUE(d.loop_closure);
    if (!absorb)
    {
      EXPECT_TRUE(d.absorbed.empty());
      EXPECT_EQ(map.numPlaces(), 3u);
      continue;
    }
    ASSERT_EQ(d.absorbed.size(), 1u);
    EXPECT_EQ(d.absorbed.front(), std::make_pair(PlaceId{ 2 }, PlaceId{ 0 }));
    EXPECT_EQ(map.numPlaces(), 2u);
    EXPECT_EQ(map.place(2), nullptr);
    EXPECT_EQ(members(map, 0), (std::vector<FrameIndex>{ 0, 50, 51 }));
    for (const FrameRecord& f : map.frames())
      EXPECT_EQ(f.node, f.frame == 1 ? 1 : 0) << "frame " << f.frame;
    // Frame 50 opened place 2 (similarity 1); as a revisit of place 0 it is as sure as frame 51.
    EXPECT_DOUBLE_EQ(map.frames()[2].similarity, 0.5);
    EXPECT_DOUBLE_EQ(map.frames()[3].similarity, 0.5);
    ASSERT_EQ(map.edges().size(), 1u);
    EXPECT_EQ(map.edges().begin()->first, std::make_pair(PlaceId{ 0 }, PlaceId{ 1 }));
    EXPECT_EQ(map.edges().begin()->second, 2);
    EXPECT_NE(std::find(d.released.begin(), d.released.end(), 50), d.released.end());
    EXPECT_EQ(map.currentPlace(), 0);
    EXPECT_EQ(map.nextPlaceId(), 3);
    EXPECT_EQ(map.snapshot().next_place_id, 3);
    // A restored map keeps counting from 3 as well.
    PlaceGraph restored(p);
    restored.restore(map.snapshot(), {}, {});
    EXPECT_EQ(restored.nextPlaceId(), 3);
  }
}

TEST(PlaceGraph, ChangedParamsDecideTheNextFrameAndOutOfRangeValuesChangeNothing)
{
  // Place 0 = {0, 1} (R = 0). Frame 2 is as similar to both members as frame 1 was to frame 0.
  ScriptedSimilarity s;
  s.set(1, 0, 0.4);
  s.set(2, 0, 0.4);
  s.set(2, 1, 0.4);
  s.set(3, 2, 0.4);
  const auto sim = batched([&s](FrameIndex q, FrameIndex b) { return s(q, b); });
  PlaceGraph kept(scriptParams());  // join_threshold 0.3 throughout
  kept.addFrame(frame(0), false, {}, sim);
  ASSERT_FALSE(kept.addFrame(frame(1), false, {}, sim).new_place);
  PlaceGraph tuned = kept;

  // At 0.3 frame 2 joins place 0; at 0.5, set between frames 1 and 2, it opens place 1.
  MapParams p = scriptParams();
  p.join_threshold = 0.5;
  tuned.setParams(p);
  EXPECT_DOUBLE_EQ(tuned.params().join_threshold, 0.5);
  const auto joined = kept.addFrame(frame(2), false, {}, sim);
  EXPECT_FALSE(joined.new_place);
  EXPECT_EQ(joined.place, 0);
  const auto opened = tuned.addFrame(frame(2), false, {}, sim);
  EXPECT_TRUE(opened.new_place);
  EXPECT_EQ(opened.place, 1);

  // Out of the registry's range, or against its cross-check: refused, naming the parameter and
  // its range, and nothing changes (not even the valid join_threshold given beside).
  MapParams bad = p;
  bad.join_threshold = 1.5;
  try
  {
    tuned.setParams(bad);
    ADD_FAILURE() << "map_join_threshold 1.5 was accepted";
  }
  catch (const std::invalid_argument& e)
  {
    const std::string what = e.what();
    EXPECT_NE(what.find("'map_join_threshold' = 1.5 is out of range [0, 1]"), std::string::npos) << what;
  }
  bad = p;
  bad.join_threshold = 0.3;
  bad.recompute_threshold = 0.6;  // above join_threshold
  try
  {
    tuned.setParams(bad);
    ADD_FAILURE() << "map_recompute_threshold above map_join_threshold was accepted";
  }
  catch (const std::invalid_argument& e)
  {
    const std::string what = e.what();
    EXPECT_NE(what.find("'map_recompute_threshold'"), std::string::npos) << what;
    EXPECT_NE(what.find("must not exceed 'map_join_threshold'"), std::string::npos) << what;
  }
  EXPECT_DOUBLE_EQ(tuned.params().join_threshold, 0.5);
  EXPECT_DOUBLE_EQ(tuned.params().recompute_threshold, 0.1);
  // Still 0.5: frame 3 (0.4 to frame 2) opens a place, where 0.3 would have joined it.
  EXPECT_TRUE(tuned.addFrame(frame(3), false, {}, sim).new_place);
  EXPECT_EQ(tuned.numPlaces(), 3u);
}

namespace
{
/// A chain of known places 0-1-2-3 (frames 0-3), then new ground: frame 10 opens place 4 (edge
/// 3-4). Frames 11 and 12 look like place 1 (a twin section): a jump from place 4, a loop
/// closure. Frame 13 looks like place 2, the next known place along the chain (a move to a
/// neighbour). From frame 14 on nothing known matches: the route left the known places, and
/// frames 15-30 stay in the place frame 14 opened (place 5). Frames are 1 s apart.
ScriptedSimilarity twinExcursion()
{
  ScriptedSimilarity s;
  s.set(11, 1, 0.8);
  s.set(12, 1, 0.8);
  s.set(12, 11, 0.8);
  s.set(13, 2, 0.8);
  for (FrameIndex f = 15; f <= 30; ++f)
    s.set(f, 14, 0.9);
  return s;
}

MapParams auditParams(double audit_time)
{
  MapParams p = scriptParams();
  p.loop_audit_time = audit_time;
  return p;
}
}  // namespace

TEST(PlaceGraph, ALoopClosureWhoseRouteLeavesTheKnownPlacesIsWithdrawn)
{
  // With loop_audit_time 8 s the route has been out of the known places from frame 14 (114 s):
  // at frame 22 (122 s) the closure is withdrawn. Place 1 gives frames 11 and 12 to a new place
  // 6 (represented by the middle one, 12), place 2 gives frame 13 to place 7; the known places
  // keep only their own frames. The run's traversals move with it: the jump's edge 4-1 becomes
  // 4-6, the second traversal of 1-2 becomes 6-7, the exit 2-5 becomes 7-5.
  ScriptedSimilarity s = twinExcursion();
  const auto sim = batched([&s](FrameIndex q, FrameIndex b) { return s(q, b); });
  PlaceGraph map(auditParams(8.0));
  for (FrameIndex f : { 0, 1, 2, 3, 10 })
    EXPECT_TRUE(map.addFrame(frame(f), false, {}, sim).new_place);
  const MapDecision d11 = map.addFrame(frame(11), false, {}, sim);
  EXPECT_EQ(d11.place, 1);
  EXPECT_TRUE(d11.loop_closure);
  EXPECT_EQ(map.addFrame(frame(12), false, {}, sim).place, 1);
  EXPECT_EQ(map.addFrame(frame(13), false, {}, sim).place, 2);
  EXPECT_EQ(map.edges().at({ 1, 2 }), 2);
  EXPECT_TRUE(map.holdsFeatures(11));
  EXPECT_TRUE(map.holdsFeatures(13));
  EXPECT_FALSE(map.holdsFeatures(3));
  for (FrameIndex f = 14; f <= 21; ++f)
  {
    const MapDecision d = map.addFrame(frame(f), false, {}, sim);
    EXPECT_EQ(d.place, 5) << "frame " << f;
    EXPECT_TRUE(d.split.empty()) << "frame " << f;
  }
  const MapDecision d22 = map.addFrame(frame(22), false, {}, sim);
  EXPECT_EQ(d22.place, 5);
  ASSERT_EQ(d22.split.size(), 2u);
  EXPECT_EQ(d22.split[0], std::make_pair(PlaceId{ 1 }, PlaceId{ 6 }));
  EXPECT_EQ(d22.split[1], std::make_pair(PlaceId{ 2 }, PlaceId{ 7 }));
  EXPECT_EQ(d22.moved, (std::vector<FrameIndex>{ 11, 12, 13 }));
  EXPECT_EQ(members(map, 1), (std::vector<FrameIndex>{ 1 }));
  EXPECT_EQ(members(map, 2), (std::vector<FrameIndex>{ 2 }));
  EXPECT_EQ(members(map, 6), (std::vector<FrameIndex>{ 11, 12 }));
  EXPECT_EQ(members(map, 7), (std::vector<FrameIndex>{ 13 }));
  EXPECT_EQ(map.place(6)->record.representative, 12);
  EXPECT_EQ(map.place(6)->kept, (std::vector<FrameIndex>{ 12 }));
  EXPECT_EQ(map.place(1)->kept, (std::vector<FrameIndex>{ 1 }));
  EXPECT_EQ(map.place(1)->record.representative, 1);
  const std::map<std::pair<PlaceId, PlaceId>, int> edges = { { { 0, 1 }, 1 }, { { 1, 2 }, 1 }, { { 2, 3 }, 1 },
                                                             { { 3, 4 }, 1 }, { { 4, 6 }, 1 }, { { 6, 7 }, 1 },
                                                             { { 5, 7 }, 1 } };
  EXPECT_EQ(map.edges(), edges);
  for (FrameIndex f : { 11, 12, 13 })
  {
    const FrameRecord& r = map.frames()[static_cast<std::size_t>(f - 6)];
    ASSERT_EQ(r.frame, f);
    EXPECT_EQ(r.node, f == 13 ? 7 : 6);
    EXPECT_FALSE(r.loop_closure);
    EXPECT_EQ(r.similarity, 0.0);  // no evidence left as a revisit
  }
  // The audit is over: the run's frames that no place keeps are released, the others held no more.
  EXPECT_FALSE(map.holdsFeatures(11));
  EXPECT_NE(std::find(d22.released.begin(), d22.released.end(), 11), d22.released.end());
  EXPECT_EQ(std::find(d22.released.begin(), d22.released.end(), 12), d22.released.end());
  EXPECT_EQ(map.nextPlaceId(), 8);
}

TEST(PlaceGraph, ALoopClosureTheRouteConfirmsStays)
{
  // The same excursion, but after the exit the route goes on through the known map: frame 15
  // looks like place 3, the known place after place 2 (a jump from place 5), or frame 15 comes
  // back to place 2 itself (a neighbour of place 5). Either ends the audit with the closure
  // kept: nothing is split however long the route stays afterwards.
  for (const FrameIndex back_to : { 3, 2 })
  {
    ScriptedSimilarity s = twinExcursion();
    for (FrameIndex f = 15; f <= 30; ++f)
    {
      s.set(f, 14, 0.0);
      s.set(f, back_to, 0.9);
    }
    const auto sim = batched([&s](FrameIndex q, FrameIndex b) { return s(q, b); });
    PlaceGraph map(auditParams(8.0));
    for (FrameIndex f : { 0, 1, 2, 3, 10, 11, 12, 13, 14 })
      map.addFrame(frame(f), false, {}, sim);
    for (FrameIndex f = 15; f <= 30; ++f)
    {
      const MapDecision d = map.addFrame(frame(f), false, {}, sim);
      EXPECT_EQ(d.place, back_to) << "frame " << f;
      EXPECT_TRUE(d.split.empty()) << "frame " << f;
    }
    EXPECT_EQ(members(map, 1), (std::vector<FrameIndex>{ 1, 11, 12 }));
    EXPECT_EQ(members(map, 2).size(), back_to == 2 ? 18u : 2u);
    EXPECT_EQ(map.numPlaces(), 6u);
  }
}

TEST(PlaceGraph, WithoutTheAuditAClosureIsNeverWithdrawn)
{
  ScriptedSimilarity s = twinExcursion();
  const auto sim = batched([&s](FrameIndex q, FrameIndex b) { return s(q, b); });
  PlaceGraph map(auditParams(0.0));
  for (FrameIndex f : { 0, 1, 2, 3, 10 })
    map.addFrame(frame(f), false, {}, sim);
  for (FrameIndex f = 11; f <= 30; ++f)
  {
    EXPECT_TRUE(map.addFrame(frame(f), false, {}, sim).split.empty());
    EXPECT_FALSE(map.holdsFeatures(f));
  }
  EXPECT_EQ(members(map, 1), (std::vector<FrameIndex>{ 1, 11, 12 }));
  EXPECT_EQ(map.numPlaces(), 6u);
}

TEST(PlaceGraph, AMissAlongTheRunDoesNotEndItsAudit)
{
  // As in the excursion above, frames 11 and 12 close a loop to place 1, but frame 13 matches
  // nothing (a miss: it opens place 5) and frame 14 finds place 2, next to place 1 along the
  // known chain: the route came back to the run, which goes on. From frame 15 the route leaves
  // for good (place 6, opened by frame 15): at frame 23, 8 s later, the whole run is withdrawn,
  // frame 14 included.
  ScriptedSimilarity s;
  s.set(11, 1, 0.8);
  s.set(12, 1, 0.8);
  s.set(12, 11, 0.8);
  s.set(14, 2, 0.8);
  for (FrameIndex f = 16; f <= 30; ++f)
    s.set(f, 15, 0.9);
  const auto sim = batched([&s](FrameIndex q, FrameIndex b) { return s(q, b); });
  PlaceGraph map(auditParams(8.0));
  for (FrameIndex f : { 0, 1, 2, 3, 10, 11, 12 })
    map.addFrame(frame(f), false, {}, sim);
  EXPECT_TRUE(map.addFrame(frame(13), false, {}, sim).new_place);
  EXPECT_EQ(map.addFrame(frame(14), false, {}, sim).place, 2);
  EXPECT_TRUE(map.holdsFeatures(14));
  for (FrameIndex f = 15; f <= 22; ++f)
    EXPECT_TRUE(map.addFrame(frame(f), false, {}, sim).split.empty()) << "frame " << f;
  const MapDecision d23 = map.addFrame(frame(23), false, {}, sim);
  EXPECT_EQ(d23.place, 6);
  ASSERT_EQ(d23.split.size(), 2u);
  EXPECT_EQ(d23.moved, (std::vector<FrameIndex>{ 11, 12, 14 }));
  EXPECT_EQ(members(map, 1), (std::vector<FrameIndex>{ 1 }));
  EXPECT_EQ(members(map, 2), (std::vector<FrameIndex>{ 2 }));
  EXPECT_EQ(members(map, 5), (std::vector<FrameIndex>{ 13 }));
}
