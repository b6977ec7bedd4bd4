/**
 * @file sweeps.h
 * @brief Precision-recall curves from threshold sweeps: the map's revisit decisions replayed
 * against stricter similarity thresholds, and a detector's lines against its scores.
 */
#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "omni_topo_slam/core/mapping/map_snapshot.h"
#include "omni_topo_slam/eval/ground_truth.h"
#include "omni_topo_slam/eval/loop_closures.h"
#include "omni_topo_slam/eval/metrics.h"

namespace omni_topo_slam
{
/** @brief One point of a threshold sweep: the counts with every prediction scoring >= threshold. */
struct PrPoint
{
  double threshold = 0.0;
  RevisitCounts counts;
};

/** @brief A precision-recall curve from a threshold sweep. */
struct PrCurve
{
  std::string name;              ///< what was swept, for legends
  std::size_t ground_truth = 0;  ///< ground-truth revisits (the recall denominator)
  std::vector<PrPoint> points;   ///< one per distinct score, thresholds descending
  /// Best recall of a point with precision 1: 0 if the first point already holds a wrong
  /// prediction, NaN if there is no ground-truth revisit.
  double recall_at_full_precision = 0.0;
  double threshold_at_full_precision = std::numeric_limits<double>::quiet_NaN();  ///< NaN if none
  double max_f1 = 0.0;                                                            ///< best F1 of a point
  double threshold_at_max_f1 = std::numeric_limits<double>::quiet_NaN();          ///< NaN if no point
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
PrCurve sweepLoopClosureScores(const std::vector<LoopClosureLine>& lines, const std::vector<GroundTruthFrame>& truth,
                               const EvalParams& params = {});

}  // namespace omni_topo_slam
