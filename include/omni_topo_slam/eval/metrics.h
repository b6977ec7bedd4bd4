/**
 * @file metrics.h
 * @brief Scores a topological map against ground-truth poses, with the definitions below (also
 * in doc/evaluation.md, "The metrics"). A loop-closure detector's output is scored by the same
 * definitions in loop_closures.h, threshold sweeps are in sweeps.h, the JSON and the tables of
 * evaluate_map in report.h.
 *
 * With R = EvalParams::radius and T = EvalParams::min_gap, distances planar (x, y) and times the
 * ground-truth stamps:
 * - q is a ground-truth revisit if an earlier frame m has |p_m - p_q| <= R and t_m <= t_q - T.
 * - q is a predicted revisit if q's node holds a member m with t_m <= t_q - T; it is correct if
 *   one of those members lies within R of q. Revisit precision = correct / predicted, recall =
 *   correct / ground-truth revisits, F1 their harmonic mean.
 * - node precision: of all frame pairs sharing a node, the fraction within 2R. node recall: of all
 *   frame pairs within R, the fraction sharing a node.
 * - edge precision: the fraction of edges whose two nodes have members within 2R of each other.
 * - nodes per place: nodes / number of cells of a greedy R-cover of the route in frame order (a
 *   frame opens a cell when no earlier centre lies within R of it).
 *
 * Which frames are scored. The ground truth is the universe: every figure is over its frames.
 * - A ground-truth frame the map does not hold is *unassigned*: it is never a predicted revisit
 *   and shares a node with no frame, but it still counts as a ground-truth revisit and in the
 *   pairs within R, so it lowers both recalls (a map that drops frames is not rewarded for it).
 *   It also counts in the route's greedy cover.
 * - A map frame the ground truth lacks cannot be placed: it is removed from its node before
 *   scoring (counted in MapEvaluation::frames_without_ground_truth). A node left with no scored
 *   member is not counted, and an edge touching such a node is not judged.
 *
 * Per lap (when the ground truth names laps, lap >= 0): revisits count the queries q of the lap;
 * pairs count where the later frame (higher index) is in the lap, so an overall pair count is
 * the sum of the laps' counts; an edge belongs to the lap in which the map's frame sequence first
 * crosses it; nodes are those holding a frame of the lap, places the greedy cover of the lap's
 * route alone, new nodes those whose earliest member is in the lap.
 *
 * Ratios with a zero denominator (nothing predicted, no pair, no edge) are NaN: "undefined",
 * written as null in JSON and "-" in tables, never a flattering 1 or a misleading 0.
 */
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "omni_topo_slam/core/mapping/map_snapshot.h"
#include "omni_topo_slam/eval/ground_truth.h"

namespace omni_topo_slam
{
/// MapScore::lap of the figures over all frames.
constexpr int kAllLaps = -1;

/** @brief The two scales of the metrics. */
struct EvalParams
{
  double radius = 5.0;    ///< R (m): frames closer than this show the same place; > 0
  double min_gap = 30.0;  ///< T (s): a revisit comes at least this long after the earlier visit; >= 0

  /// @throws std::invalid_argument naming the parameter and its allowed range.
  void validate() const;
};

/** @brief Revisit detection counts of one scope (a map or a detector, overall or one lap). */
struct RevisitCounts
{
  std::size_t ground_truth = 0;  ///< queries that are ground-truth revisits
  std::size_t predicted = 0;     ///< predictions (frames for a map, lines for a detector)
  std::size_t correct = 0;       ///< correct predictions
  std::size_t recalled = 0;      ///< ground-truth revisits with at least one correct prediction

  double precision() const;  ///< correct / predicted; NaN if nothing was predicted
  double recall() const;     ///< recalled / ground_truth; NaN if there is no revisit
  double f1() const;         ///< harmonic mean; 0 when either is 0 or undefined, NaN if both
};

/** @brief Every map figure of one scope: the whole sequence (lap == kAllLaps) or one lap. */
struct MapScore
{
  int lap = kAllLaps;
  std::size_t num_frames = 0;      ///< ground-truth frames in scope
  std::size_t num_unassigned = 0;  ///< of those, frames the map does not hold
  std::size_t num_nodes = 0;       ///< nodes holding at least one scored frame in scope
  std::size_t new_nodes = 0;       ///< nodes whose earliest scored member is in scope
  std::size_t num_places = 0;      ///< cells of the greedy R-cover of the scope's route
  RevisitCounts revisits;
  std::size_t shared_pairs = 0;           ///< frame pairs sharing a node
  std::size_t shared_pairs_close = 0;     ///< of those, pairs within 2R
  std::size_t near_pairs = 0;             ///< frame pairs within R
  std::size_t near_pairs_shared = 0;      ///< of those, pairs sharing a node
  std::size_t num_edges = 0;              ///< judged edges
  std::size_t correct_edges = 0;          ///< of those, edges whose nodes have members within 2R
  std::size_t loop_closures = 0;          ///< frames the map flagged loop_closure
  std::size_t correct_loop_closures = 0;  ///< of those, correct predicted revisits

  double revisitPrecision() const { return revisits.precision(); }
  double revisitRecall() const { return revisits.recall(); }
  double revisitF1() const { return revisits.f1(); }
  double nodePrecision() const;         ///< shared_pairs_close / shared_pairs
  double nodeRecall() const;            ///< near_pairs_shared / near_pairs
  double edgePrecision() const;         ///< correct_edges / num_edges
  double nodesPerPlace() const;         ///< num_nodes / num_places
  double loopClosurePrecision() const;  ///< correct_loop_closures / loop_closures
};

/** @brief A map's figures overall and per lap. */
struct MapEvaluation
{
  EvalParams params;
  MapScore overall;
  std::vector<MapScore> per_lap;                ///< ascending lap; empty when no lap is known
  std::size_t frames_without_ground_truth = 0;  ///< map frames that could not be scored
};

/**
 * @brief Scores `map` against `truth` (see the file comment for every definition).
 *
 * Cost: within-R pairs through a grid of R-sized cells, pairs inside a node by a sweep over x;
 * output-sensitive, O(n^2) only when the route or a node really holds O(n^2) close pairs.
 * @throws std::invalid_argument for bad params, a ground truth with a repeated frame or a
 * non-finite value, or a map whose members or edges contradict each other.
 */
MapEvaluation evaluateMap(const MapSnapshot& map, const std::vector<GroundTruthFrame>& truth,
                          const EvalParams& params = {});

/**
 * @brief The ground-truth partition as a map: the best map the metrics can describe.
 *
 * Centres: frames in frame order, each opening a cell when no earlier centre lies within R.
 * Every frame then joins its nearest centre (ties: the older cell); node i is cell i, its
 * representative and pose the centre's. Edges join the cells of consecutive frames, with
 * traversal counts. Frames get similarity 1, new_place on a cell's first frame in time order,
 * loop_closure when a frame enters an older cell other than its predecessor's.
 * @throws std::invalid_argument as evaluateMap does.
 */
MapSnapshot oracleMap(const std::vector<GroundTruthFrame>& truth, const EvalParams& params = {});

/**
 * @brief Revisits across two parts of a map (a merge of two robots' maps, see core/merge.h):
 * the frames before `first` are the first robot's, those from `first` on the second's.
 * - q (a frame of the second part) is a ground-truth cross revisit if a frame of the first part
 *   lies within R of it (times are not compared: the robots may drive at the same time).
 * - q is a predicted cross revisit if its node holds a frame of the first part; it is correct if
 *   one of those lies within R of q.
 * Unassigned frames and map frames without ground truth are treated as in evaluateMap.
 * @throws std::invalid_argument as evaluateMap does for bad params or a repeated frame
 */
RevisitCounts crossRevisits(const MapSnapshot& map, const std::vector<GroundTruthFrame>& truth, FrameIndex first,
                            const EvalParams& params = {});

}  // namespace omni_topo_slam
