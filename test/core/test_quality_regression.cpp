// Quality regression: a fixed-seed generated sequence through the whole pipeline with the
// defaults, scored against its ground truth. A change that lowers place-recognition quality
// below the floors fails CI. The floors are the test's parameters: each is the figure measured
// when it was set, minus a tolerance for harmless drift (another FLANN build, a refactoring that
// reorders floating-point sums). Raise them when the quality improves; never lower them to make
// a change pass without saying so in the commit.
#include <gtest/gtest.h>

#include <iostream>

#include "omni_topo_slam/core/pipeline.h"
#include "omni_topo_slam/eval/metrics.h"
#include "omni_topo_slam/synth/synthetic_sequence.h"

using namespace omni_topo_slam;

namespace
{
/** @brief A floor on one figure: measured value and tolerance. */
struct Floor
{
  double measured;   ///< with the defaults when the floor was set
  double tolerance;  ///< allowed drop
};

/** @brief One regression sequence: a world, its seed and size, its floors. */
struct Case
{
  const char* world;
  std::uint64_t seed;
  long frames;
  Floor revisit_precision;
  Floor revisit_recall;
  Floor node_precision;
  double max_nodes_per_place;  ///< the oracle scores 1.0
};

// Seed 303 is neither a tuning seed (101) nor the held-out one (202). 512x155: lap 0 and the
// first part of the relit, offset lap 1 (about 40 s per world on a 2-core machine).
constexpr int kWidth = 512;
constexpr int kHeight = 155;
// Set on 2026-12-18 with the defaults the procedure chose then (join_threshold 0.08 and
// loop_min_coverage 0.5 with the panoramic verification, loop consistency, member checks, views
// and absorbed duplicates; doc/evaluation.md, "Current figures"). Every campus floor was raised:
// recall from 0.152 (0.212 measured at join_threshold 0.12) to 0.48, precision from 0.808 to
// 0.95, node precision from 0.702 to 0.917. The museum, the third world, is new.
// Raised on 2026-12-22 with the map's dropout rule and like-with-like neighbours: campus recall
// 0.560 -> 0.760 (node precision 0.967 -> 0.974), museum precision 0.831 -> 0.863 and recall
// 0.703 -> 0.796 (node precision 0.904 -> 0.891, kept at its old floor).
const Case kCases[] = {
  { "campus", 303, 1040, { 1.000, 0.05 }, { 0.760, 0.08 }, { 0.974, 0.05 }, 2.0 },
  { "museum", 303, 1040, { 0.863, 0.08 }, { 0.796, 0.08 }, { 0.904, 0.08 }, 3.5 },
};

void expectAtLeast(const char* world, const char* figure, double value, const Floor& floor)
{
  EXPECT_GE(value, floor.measured - floor.tolerance)
      << world << ": " << figure << " " << value << " fell below " << floor.measured << " - " << floor.tolerance;
}

class QualityRegression : public ::testing::TestWithParam<Case>
{};
}  // namespace

TEST_P(QualityRegression, SequenceKeepsItsFigures)
{
  const Case& c = GetParam();
  synth::SynthOptions options;
  options.world = c.world;
  options.seed = c.seed;
  options.laps = 3;
  options.width = kWidth;
  options.height = kHeight;
  options.max_frames = c.frames;
  const synth::SyntheticSequence sequence(options);
  const std::vector<GroundTruthFrame> truth = sequence.groundTruth();
  ASSERT_EQ(truth.size(), static_cast<std::size_t>(c.frames));

  Pipeline pipeline{ Params{} };
  for (std::size_t i = 0; i < truth.size(); ++i)
  {
    const FrameResult r =
        pipeline.process(FrameInput{ sequence.renderFrame(i), truth[i].stamp, truth[i].frame, truth[i].pose });
    ASSERT_TRUE(r.accepted) << r.error;
  }
  const MapEvaluation e = evaluateMap(pipeline.snapshot(), truth);
  ASSERT_GT(e.overall.revisits.ground_truth, 100u) << "the sequence must hold revisits to score";
  std::cout << "quality " << c.world << ": revisit precision " << e.overall.revisitPrecision() << ", recall "
            << e.overall.revisitRecall() << ", node precision " << e.overall.nodePrecision() << ", nodes per place "
            << e.overall.nodesPerPlace() << std::endl;
  expectAtLeast(c.world, "revisit precision", e.overall.revisitPrecision(), c.revisit_precision);
  expectAtLeast(c.world, "revisit recall", e.overall.revisitRecall(), c.revisit_recall);
  expectAtLeast(c.world, "node precision", e.overall.nodePrecision(), c.node_precision);
  EXPECT_LE(e.overall.nodesPerPlace(), c.max_nodes_per_place) << c.world;
  EXPECT_GE(e.overall.nodesPerPlace(), 0.4) << c.world << ": not lumped into a few huge places";
}

INSTANTIATE_TEST_SUITE_P(Worlds, QualityRegression, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<Case>& info) { return std::string(info.param.world); });
