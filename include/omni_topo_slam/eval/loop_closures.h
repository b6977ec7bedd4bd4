/**
 * @file loop_closures.h
 * @brief A loop-closure detector's output (lines `query_frame,match_frame[,score]`) scored
 * against ground-truth poses with the revisit definitions of metrics.h.
 */
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "omni_topo_slam/eval/ground_truth.h"
#include "omni_topo_slam/eval/metrics.h"

namespace omni_topo_slam
{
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
                                        const std::vector<GroundTruthFrame>& truth, const EvalParams& params = {});

}  // namespace omni_topo_slam
