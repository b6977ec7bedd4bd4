/**
 * @file metrics.h
 * @brief Scores a topological map (or a loop-closure detector's output) against ground-truth
 * poses, with the definitions below (also in doc/evaluation.md, "The metrics").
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
#include <limits>
#include <optional>
#include <ostream>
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
  double radius = 5.0;   ///< R (m): frames closer than this show the same place; > 0
  double min_gap = 30.0; ///< T (s): a revisit comes at least this long after the earlier visit; >= 0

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
  std::size_t shared_pairs = 0;        ///< frame pairs sharing a node
  std::size_t shared_pairs_close = 0;  ///< of those, pairs within 2R
  std::size_t near_pairs = 0;          ///< frame pairs within R
  std::size_t near_pairs_shared = 0;   ///< of those, pairs sharing a node
  std::size_t num_edges = 0;           ///< judged edges
  std::size_t correct_edges = 0;       ///< of those, edges whose nodes have members within 2R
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
  std::vector<MapScore> per_lap;              ///< ascending lap; empty when no lap is known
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

/** @brief One line of a loop-closure detector's output: `query_frame,match_frame[,score]`. */
struct LoopClosureLine
{
  FrameIndex query = -1;
  FrameIndex match = -1;
  std::optional<double> score;  ///< higher = more confident
};

/**
 * @brief Parses detector lines. Blank lines and lines starting with '#' are skipped; so is a
 * first line that is a header (starts with a letter).
 * @param source named in error messages (a file name)
 * @throws std::runtime_error naming the source and line.
 */
std::vector<LoopClosureLine> parseLoopClosureLines(const std::string& text, const std::string& source);

/// Reads a detector's output file. @throws std::runtime_error naming the file and line.
std::vector<LoopClosureLine> readLoopClosureCsv(const std::string& path);

/** @brief Revisit counts of one lap. */
struct LapRevisits
{
  int lap = kAllLaps;
  RevisitCounts revisits;
};

/** @brief A detector's revisit figures. */
struct DetectorEvaluation
{
  EvalParams params;
  RevisitCounts overall;
  std::vector<LapRevisits> per_lap;            ///< by the query's lap; empty when no lap is known
  std::size_t lines_without_ground_truth = 0;  ///< lines whose query or match the truth lacks
};

/**
 * @brief Revisit precision and recall of a loop-closure detector.
 *
 * Every line is a prediction for its query; it is correct if the match lies within R of the
 * query and was taken at least T before it (the ground-truth revisit relation). A query with
 * several lines makes several predictions; it is recalled once if any of them is correct.
 * Ground-truth revisits are counted over all ground-truth frames, as for maps. Lines naming a
 * frame the ground truth lacks are not scored (counted apart).
 */
DetectorEvaluation evaluateLoopClosures(const std::vector<LoopClosureLine>& lines,
                                        const std::vector<GroundTruthFrame>& truth,
                                        const EvalParams& params = {});

/** @brief One point of a threshold sweep: the counts with every prediction scoring >= threshold. */
struct PrPoint
{
  double threshold = 0.0;
  RevisitCounts counts;
};

/** @brief A precision-recall curve from a threshold sweep. */
struct PrCurve
{
  std::string name;                  ///< what was swept, for legends
  std::size_t ground_truth = 0;      ///< ground-truth revisits (the recall denominator)
  std::vector<PrPoint> points;       ///< one per distinct score, thresholds descending
  /// Best recall of a point with precision 1: 0 if the first point already holds a wrong
  /// prediction, NaN if there is no ground-truth revisit.
  double recall_at_full_precision = 0.0;
  double threshold_at_full_precision = std::numeric_limits<double>::quiet_NaN();  ///< NaN if none
  double max_f1 = 0.0;                                                     ///< best F1 of a point
  double threshold_at_max_f1 = std::numeric_limits<double>::quiet_NaN();  ///< NaN if no point
};

/**
 * @brief Replays the map's revisit decisions against a stricter similarity threshold.
 *
 * What is replayed: the map's node assignments stay as they are; a frame that evaluateMap counts
 * as a predicted revisit stays one at threshold t only if its FrameRecord::similarity (to the
 * representative it joined) is >= t; correctness is unchanged. A frame with no FrameRecord keeps
 * its prediction at every threshold. This APPROXIMATES re-running the mapper with acceptance
 * threshold t: a real re-run would open a new place for each rejected frame, and those places
 * would attract later frames, changing later assignments and similarities; that cascade is not
 * replayed. Thresholds below the run's own acceptance threshold cannot be explored (frames
 * refused then are not revisits here), so the curve starts at the run's operating point.
 */
PrCurve sweepMapSimilarity(const MapSnapshot& map, const std::vector<GroundTruthFrame>& truth,
                           const EvalParams& params = {});

/**
 * @brief The detector's precision-recall curve over its score: at threshold t only lines with
 * score >= t count. Lines without a score are kept at every threshold.
 */
PrCurve sweepLoopClosureScores(const std::vector<LoopClosureLine>& lines,
                               const std::vector<GroundTruthFrame>& truth, const EvalParams& params = {});

/** @brief Everything evaluate_map reports. */
struct MetricsReport
{
  MapEvaluation map;
  std::optional<MapEvaluation> oracle;
  std::optional<PrCurve> sweep;
  std::optional<DetectorEvaluation> detector;
  std::optional<PrCurve> detector_sweep;
};

/**
 * @brief The report as JSON with stable keys: revisit_precision, revisit_recall, revisit_f1,
 * node_precision, node_recall, edge_precision, nodes_per_place, num_nodes, num_frames, the counts
 * behind them, per_lap: [...], oracle: {...}, sweep: {...}, loop_closures: {...}. NaN -> null.
 */
std::string metricsToJson(const MetricsReport& report);

/// Prints a table (overall, then one row per lap) of a map's figures; NaN prints as "-".
void printEvaluationTable(std::ostream& os, const MapEvaluation& evaluation, const std::string& title);

/// Prints the whole report: map, oracle, sweep and detector figures, for humans.
void printReport(std::ostream& os, const MetricsReport& report);

}  // namespace omni_topo_slam
