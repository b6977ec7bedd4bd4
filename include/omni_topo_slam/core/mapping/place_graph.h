/**
 * @file place_graph.h
 * @brief The incremental topological map of Valgren, Lilienthal & Duckett (IROS 2006) as used by
 * Romero & Cazorla (2010), section 4.
 *
 * A place (node) is a set of images with a representative R = argmax_i min_j C(i,j) and
 * N_R = max_i min_j C(i,j). For a new image I (c = place of the previous image):
 *   1. s_c = C(I, R(c)); if s_c >= join_threshold, I may stay in c.
 *   2. Otherwise compare I with the representatives of the candidate places (all places, or the
 *      ranked few the caller passes), take the best n*.
 *   3. If s_{n*} >= join_threshold, I joins n* and an edge (c, n*) is added: a loop closure.
 *   4. Otherwise I opens a new place m with the edge (c, m).
 * Beyond the paper:
 *  - Rivals while staying (revisit_candidates > 0): step 2 also runs when c matches, on the first
 *    revisit_candidates places of the caller's ranking, and I joins whichever place has the
 *    largest C (a rival wins only if strictly more similar than c). A traversal that opened
 *    places of its own next to older ones thus merges back as soon as an older place matches.
 *  - Places that do not split (member_checks > 0): when C(I, R(c)) misses the threshold but
 *    reaches member_anchor * join_threshold, I is also compared with the member_checks kept
 *    members that bound c (views()), and stays if one of them matches. Close walls change a
 *    view fast: a frame just past the representative's reach, next to the place's edge,
 *    belongs to it; the anchor on C(I, R) keeps the place from creeping along the route.
 *  - Established places win (established_gap > 0): when the current place and a rival both
 *    match, the rival wins if it was last visited more than established_gap seconds before the
 *    current place was opened, however similar the current place is. On a revisit the place
 *    opened a moment ago always matches best (its representative is a frame just behind), so
 *    "strictly more similar" alone would keep the robot in a chain of new duplicate places.
 *  - Duplicates are absorbed (absorb_duplicates): when a frame matches both the current place
 *    and an established rival and goes to the rival, the current place (opened on this visit,
 *    after the rival was last seen) is a duplicate of it: its members and edges move to the
 *    rival and it disappears (MapDecision::absorbed). Place ids are never reused.
 *  - A new place needs confirming on a revisit (loop_consistency > 1): a place opened from a place
 *    that is being revisited (first seen more than established_gap before this visit to it
 *    began) is young while it holds fewer than loop_consistency frames. Its parent is verified
 *    again on each such frame, whatever the ranking; if the frame matches it, the frame that
 *    opened the young place was a dropout (an occlusion, a glint): the frame goes back and the
 *    young place is absorbed. On a first pass nothing changes (a place that failed has ended).
 *  - Like with like: a neighbour that the ranking found through one of its views must beat a
 *    current place matched at its representative at its own representative; otherwise a view
 *    next to the frame beats a centre, and the next frame the other way round.
 *  - Neighbours first (jump_margin > 1): among the rivals, a neighbour of c that matches is
 *    chosen over a place elsewhere unless that one's C is more than jump_margin times its C.
 *    Along the route the next place is a neighbour; a look-alike (a twin facade) is not.
 *  - Evidence before a loop closure (loop_consistency > 1): a jump to a place that is not a
 *    neighbour of c (or to any place at a session start) is taken only when that many
 *    consecutive frames point at it or at its neighbours; frames before that keep their
 *    ordinary decision (stay in c, or a new place). Moves to a neighbour are taken at once.
 *  - The route confirms a loop closure (loop_audit_time > 0): after a jump, the frames that
 *    follow it through the places known at the jump are its run (a miss along it, followed by a
 *    return near it, continues it). A true closure's route goes on through the known map; a
 *    look-alike section (a twin corridor) is left for new ground while the known map goes
 *    elsewhere. When the route has been out of the known places near the run for
 *    loop_audit_time seconds, the closure is withdrawn: each known place of the run gives the
 *    run's frames in it to a new place (the split), with the run's traversals, so that the next
 *    visit finds two places where there are two. A run of 300 frames is confirmed; a session
 *    start ends the audit with the closure kept.
 * On joining with C(I,R) = s: if s > N_R the representative cannot change (R's minimum is
 * unchanged and I is closer to R than R's farthest member), so nothing is recomputed; if
 * recompute_threshold <= s <= N_R, C(I, j) is computed for the place's kept members j, R and N_R
 * are re-derived (ties keep the old R). Memory stays bounded: a place keeps at most
 * max_member_features members (always including R) for these updates, evicting the one that
 * matters least to R (not the oldest: the members that bound the place stay).
 *
 * The map knows frames only by index: C comes from a caller-supplied function, so the same
 * logic runs on real features (Pipeline) and on a scripted similarity matrix (tests).
 */
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "omni_topo_slam/core/mapping/map_snapshot.h"
#include "omni_topo_slam/core/mapping/place_node.h"

namespace omni_topo_slam
{
/**
 * @brief The incremental topological map (Valgren et al., Romero & Cazorla section 4). Each field
 * is one parameter of the registry; its key (in the comment), unit, meaning and range are in
 * visitParams() (params.h).
 */
struct MapParams
{
  double join_threshold = 0.08;       ///< map_join_threshold
  double recompute_threshold = 0.05;  ///< map_recompute_threshold
  int min_features = 40;              ///< map_min_features
  int max_member_features = 12;       ///< map_max_member_features
  int max_candidates = 8;             ///< map_max_candidates
  int revisit_candidates = 2;         ///< map_revisit_candidates
  int loop_consistency = 2;           ///< map_loop_consistency
  int member_checks = 3;              ///< map_member_checks
  double member_anchor = 0.5;         ///< map_member_anchor
  double established_gap = 15.0;      ///< map_established_gap
  double jump_margin = 1.25;          ///< map_jump_margin
  double loop_min_coverage = 0.5;     ///< map_loop_min_coverage
  bool absorb_duplicates = true;      ///< map_absorb_duplicates
  double loop_audit_time = 0.0;       ///< map_loop_audit_time
  bool wrap = true;                   ///< panorama_wrap (every stage reads it)
};

/** @brief What the map decided for one frame. */
struct MapDecision
{
  PlaceId place = kNoPlace;
  bool new_place = false;
  bool loop_closure = false;
  bool low_confidence = false;
  /// C(frame, R(place)), whichever frame of the place decided (1 for a new place, 0 if low
  /// confidence): how well the frame matches the place's centre, its confidence as a revisit.
  double similarity = 0.0;
  FrameIndex base_frame = -1;  ///< the representative (or member) compared to reach the decision
  int num_compared = 0;        ///< representatives and members compared in steps 1-2
  int num_member_updates = 0;  ///< extra comparisons for the representative update
  /// Representatives that changed: (place, new representative frame). New places included.
  std::vector<std::pair<PlaceId, FrameIndex>> representative_changes;
  /// Frames whose features the map no longer needs (evicted or superseded).
  std::vector<FrameIndex> released;
  /// Places absorbed into another: (absorbed place, the place that took its members and edges).
  std::vector<std::pair<PlaceId, PlaceId>> absorbed;
  /// A loop closure withdrawn by the audit: (known place, the new place that took the frames the
  /// closure had put in it). Their members, views and edges changed.
  std::vector<std::pair<PlaceId, PlaceId>> split;
  /// Earlier frames whose place changed with the split (FrameRecord::node in frames()).
  std::vector<FrameIndex> moved;
};

/** @brief A place to compare a frame with in step 2, and which of its frames. */
struct Candidate
{
  PlaceId place = kNoPlace;
  FrameIndex view = -1;  ///< a kept member of the place to compare with; -1 (or not kept): its representative
};

/** @brief C of a frame with a frame of the map, and how much of the panorama its matches span. */
struct PairSimilarity
{
  double value = 0.0;     ///< C(query, base)
  double coverage = 1.0;  ///< share of the query's textured azimuth sectors its verified matches reach (1: unknown)
  /// Implicit on purpose: a plain C (coverage unknown) is a PairSimilarity.
  PairSimilarity(double c = 0.0, double share = 1.0) : value(c), coverage(share) {}
};

/** @brief The incremental topological map. Not thread-safe: one writer. */
class PlaceGraph
{
public:
  /// C of frame `query` (always the frame being added) with each of `bases`, frames the map
  /// holds, in their order, with the coverage of its matches. The map asks once per step with
  /// every comparison of that step (step 1's representative, then the current place's bounding
  /// members, step 2's candidates, a representative update's members), so a caller can compute a
  /// batch in parallel; `bases` is never empty and holds no frame twice.
  using SimilarityFn =
      std::function<std::vector<PairSimilarity>(FrameIndex query, const std::vector<FrameIndex>& bases)>;
  /// The places to compare in step 2, best first, each with the view to compare; called when
  /// step 2 runs. An empty function (or an empty result) means every place, by representative.
  using CandidateFn = std::function<std::vector<Candidate>()>;

  explicit PlaceGraph(const MapParams& params);

  /**
   * @brief Assigns a frame to a place (steps 1-4 above) and updates representatives.
   * @param record stamp, pose and index of the frame (other fields are filled in)
   * @param low_confidence the frame has too few features: it stays in the current place
   * @param candidates places to compare in step 2 (see CandidateFn)
   * @param similarity C of the frame with frames the map holds, a batch at a time (see SimilarityFn)
   */
  MapDecision addFrame(const FrameRecord& record, bool low_confidence, const CandidateFn& candidates,
                       const SimilarityFn& similarity);

  std::size_t numPlaces() const { return places_.size(); }
  std::size_t numFrames() const { return frames_.size(); }
  PlaceId currentPlace() const { return current_; }
  const PlaceNode* place(PlaceId id) const;
  const std::map<PlaceId, PlaceNode>& places() const { return places_; }
  const std::vector<FrameRecord>& frames() const { return frames_; }
  /// Edges (a < b) and their traversal counts.
  const std::map<std::pair<PlaceId, PlaceId>, int>& edges() const { return edges_; }
  /// Every frame whose features some place still keeps.
  std::vector<FrameIndex> keptFrames() const;
  /**
   * @brief Up to `count` kept members that show a place best: the representative first, then
   * each time the member least similar to those already chosen (farthest-point sampling on C),
   * so a place's extremes are among its views. Ties go to the older member.
   */
  std::vector<FrameIndex> views(PlaceId id, std::size_t count) const;

  /// Sets or clears a place's label; false if there is no such place.
  bool setLabel(PlaceId id, const std::string& label);
  /// Whether a frame's features may still be needed: a frame of a loop closure under audit can
  /// become the representative of a place of its own (see loop_audit_time).
  bool holdsFeatures(FrameIndex frame) const;
  /// Starts a new mapping session: the next frame has no previous place (no edge to it).
  void startSession();
  int session() const { return session_; }

  /// A plain copy for JSON, messages and evaluation.
  MapSnapshot snapshot() const;
  /// The id the next new place gets (ids are never reused, even of absorbed places).
  PlaceId nextPlaceId() const { return next_id_; }
  /// Replaces the whole state (used when loading). `kept` lists per place the kept members;
  /// `session` is the last session recorded (a session may have opened no place).
  void restore(const MapSnapshot& snapshot, const std::map<PlaceId, std::vector<FrameIndex>>& kept,
               const std::map<PlaceId, std::map<std::pair<FrameIndex, FrameIndex>, double>>& sims, int session = 0);
  void clear();

  /**
   * @brief The end of a join as addFrame does it, for members added outside addFrame (a merge
   * of maps, core/merge.h): evicts kept members beyond `max_kept` (map_max_member_features) by
   * the same rule (never R), then re-derives R and N_R from `place.sim` (ties keep R). The
   * record's pose is the caller's to update when R changes.
   * @return the evicted members (their features are no longer needed by the place)
   */
  static std::vector<FrameIndex> settleMembers(PlaceNode& place, int max_kept);

  const MapParams& params() const { return params_; }
  /// Replaces the decision parameters between two frames: the next addFrame uses
  /// them; the places, members and a pending jump's count stay as they are.
  /// @throws std::invalid_argument naming the parameter and its allowed range (validate() of
  /// params.h) for a value out of range; nothing changes then
  void setParams(const MapParams& params);

private:
  /// Steps 1-4 for a frame with enough features and a non-empty map.
  void decide(const FrameRecord& frame, const CandidateFn& candidates, const SimilarityFn& similarity,
              MapDecision& decision);
  /// The record of a frame the map holds (frames_ is in frame order), or nullptr.
  const FrameRecord* frameRecord(FrameIndex frame) const;
  FrameRecord* frameRecord(FrameIndex frame)
  {
    return const_cast<FrameRecord*>(static_cast<const PlaceGraph*>(this)->frameRecord(frame));
  }
  /// Stamp of a frame the map holds (NaN if unknown), and a place's last and first visit.
  double stampOf(FrameIndex frame) const;
  double lastVisit(PlaceId id) const;
  double firstStamp(PlaceId id) const;
  /// Stamp of the first frame of the last visit to a place (its last run of consecutive frames).
  double visitStart(PlaceId id) const;
  /// Moves the members and edges of place `from` to `into` and removes `from`.
  void absorb(PlaceId from, PlaceId into, MapDecision& decision);
  /// Whether a and b are the same place or joined by an edge (false if either is kNoPlace).
  bool adjacent(PlaceId a, PlaceId b) const;
  PlaceId openPlace(const FrameRecord& record, MapDecision& decision);
  void join(PlaceNode& place, const FrameRecord& record, double s, const SimilarityFn& similarity,
            MapDecision& decision);
  void addEdge(PlaceId a, PlaceId b);
  /// Re-derives R and N_R from the kept members' similarities.
  static void updateRepresentative(PlaceNode& place);
  /// The audit of the last loop closure (see loop_audit_time), after the frame's decision;
  /// `previous` is the place of the frame before.
  void auditFrame(const FrameRecord& frame, PlaceId previous, MapDecision& decision);
  /// Ends the audit; the run's frames no place keeps are released.
  void endAudit(MapDecision& decision);
  /// Withdraws the audited closure (the split); changes nothing if a known place would keep
  /// none of its kept members.
  void splitRun(MapDecision& decision);

  MapParams params_;
  std::map<PlaceId, PlaceNode> places_;
  std::map<std::pair<PlaceId, PlaceId>, int> edges_;
  std::vector<FrameRecord> frames_;
  PlaceId current_ = kNoPlace;
  PlaceId next_id_ = 0;
  int session_ = 0;
  /// The jump the last frames pointed at (step 3) and for how many consecutive frames.
  PlaceId pending_place_ = kNoPlace;
  int pending_count_ = 0;
  FrameIndex pending_since_ = -1;  ///< the first frame of the pending streak
  /// The place opened last in step 4 (child_) and the place it was opened from (parent_).
  PlaceId parent_ = kNoPlace;
  PlaceId child_ = kNoPlace;

  /// The loop closure under audit.
  struct Audit
  {
    bool active = false;
    PlaceId known_below = kNoPlace;                   ///< places with smaller ids existed at the jump
    std::vector<std::pair<FrameIndex, PlaceId>> run;  ///< frames in known places since the jump
    std::vector<PlaceId> places;                      ///< the known places of the run, first visit first
    bool out = false;                                 ///< the route is out of the known places (since left_at)
    double left_at = 0.0;                             ///< stamp of the first frame out
    std::vector<std::pair<PlaceId, PlaceId>> edges;   ///< traversals added since the jump, in order
    std::set<PlaceId> entry;                          ///< the places the jump came from
    std::set<PlaceId> near;  ///< once left: the known places near the run (a return there confirms it)
  };
  Audit audit_;
  bool jumped_ = false;  ///< this frame's decision was a jump to a place that was not a neighbour
  /// The place absorbed by this frame's jump: its frames (now the rival's) and edges to others.
  std::vector<FrameIndex> absorbed_frames_;
  std::vector<std::pair<PlaceId, int>> absorbed_edges_;
};

}  // namespace omni_topo_slam
