// Quality regression: a fixed-seed generated sequence through the whole pipeline with the
// defaults, scored against its ground truth. A change that lowers place-recognition quality
// below the floors fails CI. The floors are the test's parameters: each is the figure measured
// when it was set, minus a tolerance for harmless drift (another FLANN build, a refactoring that
// reorders floating-point sums). Raise them when the quality improves; never lower them to make
// a change pass without saying so in the commit.
#include <gtest/gtest.h>

#include <iostream>

#include "omni_topo_slam/core/eval/metrics.h"
#include "omni_topo_slam/core/pipeline.h"
#include "omni_topo_slam/core/synth/synthetic_sequence.h"

using namespace omni_topo_slam;

namespace
{
/// The sequence: campus seed 303 (neither a tuning nor a held-out seed), 512x155, lap 0 and the
/// first third of the relit, offset lap 1: 1,040 frames, about 40 s on a 2-core machine.
constexpr std::uint64_t kSeed = 303;
constexpr int kWidth = 512;
constexpr int kHeight = 155;
constexpr long kFrames = 1040;

/** @brief A floor on one figure: measured value and tolerance. */
struct Floor
{
  const char* figure;
  double measured;   ///< with the defaults of 2026-12-14, second choice (affine patches, join_threshold 0.12)
  double tolerance;  ///< allowed drop
};
// Raised on 2026-12-14 (from 0.597 / 0.142 / 0.778): a place keeps the members that bound it, and
// the procedure then chose join_threshold 0.12 under its precision floor (doc/evaluation.md,
// "Choosing the defaults").
const Floor kRevisitPrecision{ "revisit precision", 0.908, 0.10 };
const Floor kRevisitRecall{ "revisit recall", 0.212, 0.06 };
const Floor kNodePrecision{ "node precision", 0.802, 0.10 };
/// Nodes per place must stay below this (the old defaults scored 7; the oracle 1.0).
constexpr double kMaxNodesPerPlace = 2.0;

void expectAtLeast(double value, const Floor& floor)
{
  EXPECT_GE(value, floor.measured - floor.tolerance)
      << floor.figure << " " << value << " fell below " << floor.measured << " - " << floor.tolerance;
}
}  // namespace

TEST(QualityRegression, CampusSequenceKeepsItsFigures)
{
  synth::SynthOptions options;
  options.world = "campus";
  options.seed = kSeed;
  options.laps = 3;
  options.width = kWidth;
  options.height = kHeight;
  options.max_frames = kFrames;
  const synth::SyntheticSequence sequence(options);
  const std::vector<GroundTruthFrame> truth = sequence.groundTruth();
  ASSERT_EQ(truth.size(), static_cast<std::size_t>(kFrames));

  Pipeline pipeline{ Params{} };
  for (std::size_t i = 0; i < truth.size(); ++i)
  {
    const FrameResult r = pipeline.process(FrameInput{ sequence.renderFrame(i), truth[i].stamp, truth[i].frame, truth[i].pose });
    ASSERT_TRUE(r.accepted) << r.error;
  }
  const MapEvaluation e = evaluateMap(pipeline.snapshot(), truth);
  ASSERT_GT(e.overall.revisits.ground_truth, 100u) << "the sequence must hold revisits to score";
  std::cout << "quality: revisit precision " << e.overall.revisitPrecision() << ", recall " << e.overall.revisitRecall()
            << ", node precision " << e.overall.nodePrecision() << ", nodes per place " << e.overall.nodesPerPlace()
            << std::endl;
  expectAtLeast(e.overall.revisitPrecision(), kRevisitPrecision);
  expectAtLeast(e.overall.revisitRecall(), kRevisitRecall);
  expectAtLeast(e.overall.nodePrecision(), kNodePrecision);
  EXPECT_LE(e.overall.nodesPerPlace(), kMaxNodesPerPlace);
  EXPECT_GE(e.overall.nodesPerPlace(), 0.5);  // and not lumped into a few huge places
}
