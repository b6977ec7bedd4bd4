/**
 * @file sweeps.cpp
 * @brief Precision-recall curves of threshold sweeps (see sweeps.h).
 */
#include "omni_topo_slam/eval/sweeps.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <utility>

#include "scene.h"

namespace omni_topo_slam
{
using namespace scoring;

namespace
{
/// One scored prediction for a threshold sweep.
struct ScoredPrediction
{
  double score = 0.0;
  int query = -1;  ///< dense frame
  bool correct = false;
};

PrCurve sweep(std::vector<ScoredPrediction> predictions, std::size_t num_frames, std::size_t ground_truth,
              std::string name)
{
  PrCurve curve;
  curve.name = std::move(name);
  curve.ground_truth = ground_truth;
  std::sort(predictions.begin(), predictions.end(),
            [](const ScoredPrediction& l, const ScoredPrediction& r) { return l.score > r.score; });
  std::vector<char> recalled(num_frames, 0);
  RevisitCounts counts;
  counts.ground_truth = ground_truth;
  // Predictions with equal scores enter together: a threshold cannot separate them.
  for (std::size_t i = 0; i < predictions.size();)
  {
    const double threshold = predictions[i].score;
    for (; i < predictions.size() && predictions[i].score == threshold; ++i)
    {
      ++counts.predicted;
      if (predictions[i].correct)
      {
        ++counts.correct;
        if (!recalled[predictions[i].query])
        {
          recalled[predictions[i].query] = 1;
          ++counts.recalled;
        }
      }
    }
    curve.points.push_back({ threshold, counts });
  }
  curve.recall_at_full_precision = ground_truth == 0 ? kNaN : 0.0;
  for (const PrPoint& point : curve.points)
  {
    // Once a wrong prediction is in, precision stays below 1 for every lower threshold.
    if (point.counts.correct != point.counts.predicted)
      break;
    curve.recall_at_full_precision = point.counts.recall();
    curve.threshold_at_full_precision = point.threshold;
  }
  for (const PrPoint& point : curve.points)
  {
    const double f1 = point.counts.f1();
    if (std::isfinite(f1) && (std::isnan(curve.threshold_at_max_f1) || f1 > curve.max_f1))
    {
      curve.max_f1 = f1;
      curve.threshold_at_max_f1 = point.threshold;
    }
  }
  return curve;
}

}  // namespace

PrCurve sweepMapSimilarity(const MapSnapshot& map, const std::vector<GroundTruthFrame>& truth, const EvalParams& params)
{
  const Scene scene = makeScene(truth, params);
  const Assignment assignment = assignFrames(map, scene);
  const Predictions predictions = predictRevisits(scene, assignment);
  std::unordered_map<FrameIndex, double> similarity;
  similarity.reserve(map.frames.size());
  for (const FrameRecord& record : map.frames)
    similarity.emplace(record.frame, record.similarity);

  std::vector<ScoredPrediction> scored;
  for (std::size_t q = 0; q < scene.size(); ++q)
  {
    if (!predictions.predicted[q])
      continue;
    const auto s = similarity.find(scene.truth[q].frame);
    scored.push_back(
        { s == similarity.end() ? kInfinity : s->second, static_cast<int>(q), predictions.correct[q] != 0 });
  }
  return sweep(std::move(scored), scene.size(), countRevisits(groundTruthRevisits(scene)), "map similarity");
}

PrCurve sweepLoopClosureScores(const std::vector<LoopClosureLine>& lines, const std::vector<GroundTruthFrame>& truth,
                               const EvalParams& params)
{
  const Scene scene = makeScene(truth, params);
  std::vector<ScoredPrediction> scored;
  scored.reserve(lines.size());
  for (const LoopClosureLine& line : lines)
  {
    const int q = scene.find(line.query);
    const int m = scene.find(line.match);
    if (q < 0 || m < 0)
      continue;
    scored.push_back({ line.score.value_or(kInfinity), q, isRevisitPair(scene, q, m) });
  }
  return sweep(std::move(scored), scene.size(), countRevisits(groundTruthRevisits(scene)), "detector score");
}

}  // namespace omni_topo_slam
