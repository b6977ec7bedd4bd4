// Metrics on hand-made ground truth: every expected figure is worked out by hand in comments.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include <nlohmann/json.hpp>

#include "omni_topo_slam/eval/loop_closures.h"
#include "omni_topo_slam/eval/map_plot.h"
#include "omni_topo_slam/eval/metrics.h"
#include "omni_topo_slam/eval/report.h"
#include "omni_topo_slam/eval/sweeps.h"

namespace omni_topo_slam
{
namespace
{
constexpr double kTolerance = 1e-12;

GroundTruthFrame gt(FrameIndex frame, double stamp, double x, double y = 0.0, int lap = -1)
{
  GroundTruthFrame f;
  f.frame = frame;
  f.stamp = stamp;
  f.pose = Pose2D{ x, y, 0.0 };
  f.lap = lap;
  return f;
}

/**
 * A map from a per-frame assignment (kNoPlace: the frame is left out of the map). Members are
 * ascending, the representative is the first member; edges are given, or else derived from
 * consecutive frames' places.
 */
MapSnapshot makeMap(const std::vector<GroundTruthFrame>& truth, const std::vector<PlaceId>& place_of,
                    std::optional<std::vector<std::pair<PlaceId, PlaceId>>> edges = std::nullopt,
                    const std::vector<double>& similarity = {})
{
  MapSnapshot map;
  std::map<PlaceId, PlaceRecord> nodes;
  std::map<std::pair<PlaceId, PlaceId>, int> crossed;
  PlaceId previous = kNoPlace;
  for (std::size_t i = 0; i < truth.size(); ++i)
  {
    const PlaceId p = place_of[i];
    if (p == kNoPlace)
      continue;
    PlaceRecord& node = nodes[p];
    node.id = p;
    if (node.members.empty())
      node.representative = truth[i].frame;
    node.members.push_back(truth[i].frame);
    FrameRecord record;
    record.frame = truth[i].frame;
    record.stamp = truth[i].stamp;
    record.node = p;
    record.similarity = similarity.empty() ? 1.0 : similarity[i];
    record.loop_closure = previous != kNoPlace && previous != p && node.members.size() > 1;
    map.frames.push_back(record);
    if (previous != kNoPlace && previous != p)
      ++crossed[{ std::min(previous, p), std::max(previous, p) }];
    previous = p;
  }
  for (auto& [id, node] : nodes)
    map.nodes.push_back(node);
  if (edges)
    for (const auto& [a, b] : *edges)
      map.edges.push_back(EdgeRecord{ std::min(a, b), std::max(a, b), 1 });
  else
    for (const auto& [key, n] : crossed)
      map.edges.push_back(EdgeRecord{ key.first, key.second, n });
  return map;
}

/// `laps` laps of a circle of radius 20 m, `per_lap` frames a lap, one frame a second.
std::vector<GroundTruthFrame> circleLaps(int laps, int per_lap, double lateral_offset = 0.0)
{
  constexpr double kRadius = 20.0;
  std::vector<GroundTruthFrame> truth;
  for (int lap = 0; lap < laps; ++lap)
    for (int k = 0; k < per_lap; ++k)
    {
      const double angle = 2.0 * M_PI * k / per_lap;
      const double r = kRadius + lateral_offset * lap;
      const FrameIndex frame = static_cast<FrameIndex>(lap) * per_lap + k;
      truth.push_back(gt(frame, static_cast<double>(frame), r * std::cos(angle), r * std::sin(angle), lap));
    }
  return truth;
}

/**
 * The hand case, R = 5 m, T = 30 s, positions on the x axis:
 *
 *   frame  t(s)  x(m)  lap  place
 *     0      0     0    0    A=0
 *     1     10    20    0    B=1
 *     2     40     1    1    A
 *     3     50    21    1    B
 *     4     55     2    1    C=2
 *     5     60   100    1    B
 *     6     70   0.5    1    (not in the map)
 */
std::vector<GroundTruthFrame> handTruth()
{
  return { gt(0, 0, 0, 0, 0),  gt(1, 10, 20, 0, 0),  gt(2, 40, 1, 0, 1),  gt(3, 50, 21, 0, 1),
           gt(4, 55, 2, 0, 1), gt(5, 60, 100, 0, 1), gt(6, 70, 0.5, 0, 1) };
}

MapSnapshot handMap()
{
  // Edges A-B and B-C are crossed by the sequence; A-C is listed though never crossed.
  return makeMap(handTruth(), { 0, 1, 0, 1, 2, 1, kNoPlace },
                 std::vector<std::pair<PlaceId, PlaceId>>{ { 0, 1 }, { 1, 2 }, { 0, 2 } },
                 { 1.0, 1.0, 0.5, 0.4, 1.0, 0.3, 0.0 });
}

TEST(Metrics, HandCaseRevisits)
{
  const MapEvaluation e = evaluateMap(handMap(), handTruth());
  // Ground-truth revisits: 2 (frame 0 is 1 m / 40 s away), 3 (frame 1: 1 m / 40 s),
  // 4 (frame 0: 2 m / 55 s), 6 (frame 0: 0.5 m / 70 s); 5 has nothing within 5 m -> 4.
  EXPECT_EQ(4u, e.overall.revisits.ground_truth);
  // Predicted: 2 (A holds 0, 40 s older: correct, 1 m), 3 (B holds 1, 40 s older: correct, 1 m),
  // 5 (B holds 1, 50 s older, but 80 m away: wrong). 4 is alone in C, 6 is not in the map.
  EXPECT_EQ(3u, e.overall.revisits.predicted);
  EXPECT_EQ(2u, e.overall.revisits.correct);
  EXPECT_NEAR(2.0 / 3.0, e.overall.revisitPrecision(), kTolerance);
  EXPECT_NEAR(0.5, e.overall.revisitRecall(), kTolerance);
  // F1 = 2 (2/3)(1/2) / (2/3 + 1/2) = 4/7.
  EXPECT_NEAR(4.0 / 7.0, e.overall.revisitF1(), kTolerance);
  EXPECT_EQ(7u, e.overall.num_frames);
  EXPECT_EQ(1u, e.overall.num_unassigned);
}

TEST(Metrics, HandCasePairsEdgesAndPlaces)
{
  const MapEvaluation e = evaluateMap(handMap(), handTruth());
  // Pairs sharing a node: A {0,2}: 1 m; B {1,3}: 1 m, {1,5}: 80 m, {3,5}: 79 m -> 4 pairs,
  // 2 within 2R = 10 m.
  EXPECT_EQ(4u, e.overall.shared_pairs);
  EXPECT_EQ(2u, e.overall.shared_pairs_close);
  EXPECT_NEAR(0.5, e.overall.nodePrecision(), kTolerance);
  // Pairs within R: {0,2} {0,4} {2,4} {1,3} {0,6} {2,6} {4,6} -> 7; sharing a node: {0,2} {1,3}.
  EXPECT_EQ(7u, e.overall.near_pairs);
  EXPECT_EQ(2u, e.overall.near_pairs_shared);
  EXPECT_NEAR(2.0 / 7.0, e.overall.nodeRecall(), kTolerance);
  // Edges, by the closest members (A at x = {0, 1}, B at {20, 21, 100}, C at {2}):
  // A-B 19 m -> false; B-C 18 m -> false; A-C 1 m -> correct. 1 of 3.
  EXPECT_EQ(3u, e.overall.num_edges);
  EXPECT_EQ(1u, e.overall.correct_edges);
  EXPECT_NEAR(1.0 / 3.0, e.overall.edgePrecision(), kTolerance);
  // Greedy cover: 0 opens a cell; 20 opens; 1, 21, 2, 0.5 are covered; 100 opens -> 3 places.
  EXPECT_EQ(3u, e.overall.num_nodes);
  EXPECT_EQ(3u, e.overall.num_places);
  EXPECT_NEAR(1.0, e.overall.nodesPerPlace(), kTolerance);
  // Loop closures flagged by makeMap: 2 (into A from B), 3 (into B from A), 5 (into B from C).
  EXPECT_EQ(3u, e.overall.loop_closures);
  EXPECT_EQ(2u, e.overall.correct_loop_closures);
}

TEST(Metrics, HandCasePerLap)
{
  const MapEvaluation e = evaluateMap(handMap(), handTruth());
  ASSERT_EQ(2u, e.per_lap.size());
  const MapScore& lap0 = e.per_lap[0];
  const MapScore& lap1 = e.per_lap[1];
  EXPECT_EQ(0, lap0.lap);
  EXPECT_EQ(1, lap1.lap);
  // Lap 0 (frames 0, 1): no revisit, nothing predicted, no pair, edge A-B first crossed at 1.
  EXPECT_EQ(2u, lap0.num_frames);
  EXPECT_EQ(0u, lap0.revisits.ground_truth);
  EXPECT_TRUE(std::isnan(lap0.revisitPrecision()));
  EXPECT_TRUE(std::isnan(lap0.revisitRecall()));
  EXPECT_TRUE(std::isnan(lap0.nodePrecision()));
  EXPECT_EQ(1u, lap0.num_edges);
  EXPECT_EQ(0u, lap0.correct_edges);
  EXPECT_EQ(2u, lap0.num_nodes);  // A, B
  EXPECT_EQ(2u, lap0.new_nodes);
  EXPECT_EQ(2u, lap0.num_places);  // 0 and 20 m
  // Lap 1: every revisit and every pair (their later frame is in lap 1); edge B-C first
  // crossed at frame 4; A-C never crossed counts overall only.
  EXPECT_EQ(5u, lap1.num_frames);
  EXPECT_EQ(4u, lap1.revisits.ground_truth);
  EXPECT_EQ(3u, lap1.revisits.predicted);
  EXPECT_EQ(2u, lap1.revisits.correct);
  EXPECT_EQ(7u, lap1.near_pairs);
  EXPECT_EQ(4u, lap1.shared_pairs);
  EXPECT_EQ(1u, lap1.num_edges);
  EXPECT_EQ(0u, lap1.correct_edges);
  EXPECT_EQ(3u, lap1.num_nodes);  // A, B, C
  EXPECT_EQ(1u, lap1.new_nodes);  // C
  // Lap 1's route alone: 1 opens, 21 opens, 2 covered, 100 opens, 0.5 covered -> 3.
  EXPECT_EQ(3u, lap1.num_places);
  EXPECT_EQ(1u, lap1.num_unassigned);
}

TEST(Metrics, EdgesAndNodePairsUseTwiceTheRadius)
{
  // Places on the x axis: A = {0, 3}, B = {11}, C = {21.5}; edges A-B (closest 8 m: within
  // 2R = 10 m, beyond R) and B-C (10.5 m: beyond 2R). Node A's one pair is 3 m apart; moving
  // its second member to 9 m (9 m apart: beyond R, within 2R) keeps node precision at 1.
  const std::vector<GroundTruthFrame> truth = { gt(0, 0, 0), gt(1, 1, 3), gt(2, 2, 11), gt(3, 3, 21.5) };
  const MapEvaluation e = evaluateMap(makeMap(truth, { 0, 0, 1, 2 }), truth);
  EXPECT_EQ(2u, e.overall.num_edges);
  EXPECT_EQ(1u, e.overall.correct_edges);
  const std::vector<GroundTruthFrame> wide = { gt(0, 0, 0), gt(1, 1, 9), gt(2, 2, 30) };
  const MapEvaluation w = evaluateMap(makeMap(wide, { 0, 0, 1 }), wide);
  EXPECT_DOUBLE_EQ(1.0, w.overall.nodePrecision());
  EXPECT_EQ(0u, w.overall.near_pairs);  // 9 m is not within R
}

TEST(Metrics, RadiusAndGapBoundsAreInclusive)
{
  // 5 m and 30 s apart exactly: a revisit ("within R", "at least T"); a hair more is not.
  EXPECT_EQ(1u, evaluateMap(MapSnapshot{}, { gt(0, 0, 0), gt(1, 30, 5) }).overall.revisits.ground_truth);
  EXPECT_EQ(0u, evaluateMap(MapSnapshot{}, { gt(0, 0, 0), gt(1, 30, 5.001) }).overall.revisits.ground_truth);
  EXPECT_EQ(0u, evaluateMap(MapSnapshot{}, { gt(0, 0, 0), gt(1, 29.999, 5) }).overall.revisits.ground_truth);
  // Settable: with R = 10 m and T = 60 s the same pair is not a revisit, then is.
  EvalParams params;
  params.min_gap = 60.0;
  EXPECT_EQ(0u, evaluateMap(MapSnapshot{}, { gt(0, 0, 0), gt(1, 30, 5) }, params).overall.revisits.ground_truth);
  params.min_gap = 20.0;
  params.radius = 10.0;
  EXPECT_EQ(1u, evaluateMap(MapSnapshot{}, { gt(0, 0, 0), gt(1, 30, 9) }, params).overall.revisits.ground_truth);
}

TEST(Metrics, RejectsBadParametersAndGroundTruth)
{
  EvalParams params;
  params.radius = 0.0;
  EXPECT_THROW(evaluateMap(MapSnapshot{}, handTruth(), params), std::invalid_argument);
  params.radius = 5.0;
  params.min_gap = -1.0;
  EXPECT_THROW(evaluateMap(MapSnapshot{}, handTruth(), params), std::invalid_argument);
  EXPECT_THROW(evaluateMap(MapSnapshot{}, { gt(0, 0, 0), gt(0, 1, 1) }), std::invalid_argument);
  try
  {
    params.min_gap = -1.0;
    params.validate();
    ADD_FAILURE();
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string::npos, std::string(e.what()).find("min_gap")) << e.what();
  }
}

TEST(Metrics, NodesPerPlaceCountsGreedyCells)
{
  // x = 0..20 m every metre: centres at 0, 6, 12, 18 (each the first frame > 5 m from all
  // earlier centres) -> 4 places.
  std::vector<GroundTruthFrame> truth;
  for (int i = 0; i <= 20; ++i)
    truth.push_back(gt(i, i, i));
  std::vector<PlaceId> singletons, halves;
  for (int i = 0; i <= 20; ++i)
  {
    singletons.push_back(i);
    halves.push_back(i < 10 ? 0 : 1);
  }
  const MapEvaluation fragmented = evaluateMap(makeMap(truth, singletons), truth);
  EXPECT_EQ(4u, fragmented.overall.num_places);
  EXPECT_NEAR(21.0 / 4.0, fragmented.overall.nodesPerPlace(), kTolerance);
  EXPECT_NEAR(2.0 / 4.0, evaluateMap(makeMap(truth, halves), truth).overall.nodesPerPlace(), kTolerance);
}

TEST(Metrics, OracleIsPerfectOnRepeatedLaps)
{
  // Three identical laps of 60 s: each revisit has a frame at the same spot one lap earlier,
  // which sits in the same cell (same nearest centre), so every prediction is correct.
  const std::vector<GroundTruthFrame> truth = circleLaps(3, 60);
  const MapSnapshot oracle = oracleMap(truth);
  const MapEvaluation e = evaluateMap(oracle, truth);
  EXPECT_GT(e.overall.revisits.predicted, 100u);
  EXPECT_DOUBLE_EQ(1.0, e.overall.revisitPrecision());
  EXPECT_DOUBLE_EQ(1.0, e.overall.nodePrecision());  // members within R of a centre: pairs within 2R
  EXPECT_DOUBLE_EQ(1.0, e.overall.nodesPerPlace());
  EXPECT_DOUBLE_EQ(1.0, e.overall.edgePrecision());
  EXPECT_GT(e.overall.revisitRecall(), 0.9);
  for (const MapScore& lap : e.per_lap)
    EXPECT_DOUBLE_EQ(1.0, lap.nodePrecision()) << "lap " << lap.lap;
}

TEST(Metrics, OracleNodePrecisionHoldsWithLateralOffsets)
{
  // Laps 1.5 m apart: cells still hold only frames within R of their centre.
  const std::vector<GroundTruthFrame> truth = circleLaps(3, 80, 1.5);
  const MapEvaluation e = evaluateMap(oracleMap(truth), truth);
  EXPECT_DOUBLE_EQ(1.0, e.overall.nodePrecision());
  EXPECT_DOUBLE_EQ(1.0, e.overall.nodesPerPlace());
  EXPECT_GT(e.overall.revisitPrecision(), 0.9);
}

TEST(Metrics, OracleStructureByHand)
{
  // Out along x = 0, 3, 6, 9, 12 (t = 0..4 s), back at t = 100..102 s over x = 10, 4, 1.
  // Centres: 0 (frame 0), 6 (frame 2: 6 m from 0), 12 (frame 4: 6 m from 6). Nearest centre:
  // 3 -> tie 0/6 -> older cell 0; 9 -> tie 6/12 -> cell 1; 10 -> 12 (2 m) cell 2; 4 -> 6 (2 m)
  // cell 1; 1 -> cell 0.
  const std::vector<GroundTruthFrame> truth = { gt(0, 0, 0),  gt(1, 1, 3),    gt(2, 2, 6),   gt(3, 3, 9),
                                                gt(4, 4, 12), gt(5, 100, 10), gt(6, 101, 4), gt(7, 102, 1) };
  const MapSnapshot oracle = oracleMap(truth);
  ASSERT_EQ(3u, oracle.nodes.size());
  EXPECT_EQ((std::vector<FrameIndex>{ 0, 1, 7 }), oracle.nodes[0].members);
  EXPECT_EQ((std::vector<FrameIndex>{ 2, 3, 6 }), oracle.nodes[1].members);
  EXPECT_EQ((std::vector<FrameIndex>{ 4, 5 }), oracle.nodes[2].members);
  EXPECT_EQ(0, oracle.nodes[0].representative);
  EXPECT_EQ(2, oracle.nodes[1].representative);
  EXPECT_EQ(4, oracle.nodes[2].representative);
  ASSERT_TRUE(oracle.nodes[1].pose.has_value());
  EXPECT_EQ(6.0, oracle.nodes[1].pose->x);
  // Crossings 0-1 (frames 2, 7) and 1-2 (frames 4, 6): twice each.
  ASSERT_EQ(2u, oracle.edges.size());
  EXPECT_EQ(0, oracle.edges[0].a);
  EXPECT_EQ(1, oracle.edges[0].b);
  EXPECT_EQ(2, oracle.edges[0].traversals);
  EXPECT_EQ(1, oracle.edges[1].a);
  EXPECT_EQ(2, oracle.edges[1].b);
  EXPECT_EQ(2, oracle.edges[1].traversals);
  // Frames 6 and 7 enter older cells other than their predecessor's; frame 5 stays in cell 2.
  ASSERT_EQ(8u, oracle.frames.size());
  for (const FrameRecord& f : oracle.frames)
  {
    EXPECT_EQ(f.frame == 6 || f.frame == 7, f.loop_closure) << "frame " << f.frame;
    EXPECT_EQ(f.frame == 0 || f.frame == 2 || f.frame == 4, f.new_place) << "frame " << f.frame;
  }
}

TEST(Metrics, OnePlaceMapHasLowNodePrecision)
{
  // Back and forth along a 100 m line, 2 m a second, 3 passes of 50 s: everything in one node.
  std::vector<GroundTruthFrame> truth;
  for (int i = 0; i < 150; ++i)
  {
    const int pass = i / 50;
    const int k = i % 50;
    truth.push_back(gt(i, i, pass % 2 == 0 ? 2.0 * k : 98.0 - 2.0 * k, 0.0, pass));
  }
  const MapEvaluation lumped = evaluateMap(makeMap(truth, std::vector<PlaceId>(truth.size(), 0)), truth);
  const MapEvaluation oracle = evaluateMap(oracleMap(truth), truth);
  // Lumping wins the revisit recall outright (every revisit's older neighbour is in the node)...
  EXPECT_DOUBLE_EQ(1.0, lumped.overall.revisitRecall());
  EXPECT_DOUBLE_EQ(1.0, lumped.overall.nodeRecall());
  // ...and is caught by node precision (a pair 10 m apart out of a 100 m line: about 20%) and
  // by nodes per place.
  EXPECT_LT(lumped.overall.nodePrecision(), 0.3);
  EXPECT_DOUBLE_EQ(1.0, oracle.overall.nodePrecision());
  EXPECT_LT(lumped.overall.nodesPerPlace(), 0.2);
  EXPECT_TRUE(std::isnan(lumped.overall.edgePrecision()));  // no edge at all
}

TEST(Metrics, SingletonsRecallNothing)
{
  const std::vector<GroundTruthFrame> truth = circleLaps(2, 50);
  std::vector<PlaceId> singletons(truth.size());
  for (std::size_t i = 0; i < truth.size(); ++i)
    singletons[i] = static_cast<PlaceId>(i);
  const MapEvaluation e = evaluateMap(makeMap(truth, singletons), truth);
  EXPECT_GT(e.overall.revisits.ground_truth, 40u);
  EXPECT_EQ(0u, e.overall.revisits.predicted);
  EXPECT_DOUBLE_EQ(0.0, e.overall.revisitRecall());
  EXPECT_DOUBLE_EQ(0.0, e.overall.revisitF1());
  EXPECT_TRUE(std::isnan(e.overall.revisitPrecision()));
  EXPECT_GT(e.overall.near_pairs, 0u);
  EXPECT_DOUBLE_EQ(0.0, e.overall.nodeRecall());
  EXPECT_TRUE(std::isnan(e.overall.nodePrecision()));  // no pair shares a node
  EXPECT_GT(e.overall.nodesPerPlace(), 2.0);
}

TEST(Metrics, EmptyMapLeavesEveryFrameUnassigned)
{
  const std::vector<GroundTruthFrame> truth = circleLaps(2, 50);
  const MapEvaluation e = evaluateMap(MapSnapshot{}, truth);
  EXPECT_EQ(truth.size(), e.overall.num_unassigned);
  EXPECT_EQ(0u, e.overall.num_nodes);
  EXPECT_DOUBLE_EQ(0.0, e.overall.revisitRecall());
  EXPECT_DOUBLE_EQ(0.0, e.overall.nodeRecall());
}

TEST(Metrics, MapFramesWithoutGroundTruthAreDropped)
{
  // The hand map plus a frame 9 that the ground truth lacks, in node A: it changes nothing
  // but the count of unscored frames.
  MapSnapshot map = handMap();
  map.nodes[0].members.push_back(9);
  FrameRecord extra;
  extra.frame = 9;
  extra.stamp = 200.0;
  extra.node = 0;
  map.frames.push_back(extra);
  const MapEvaluation e = evaluateMap(map, handTruth());
  EXPECT_EQ(1u, e.frames_without_ground_truth);
  EXPECT_EQ(4u, e.overall.shared_pairs);
  EXPECT_EQ(3u, e.overall.revisits.predicted);
}

// ---------------------------------------------------------------------------------------------
// Loop-closure detector lines
// ---------------------------------------------------------------------------------------------

TEST(LoopClosures, HandCase)
{
  // On the hand ground truth: 2->0 correct (1 m, 40 s); 3->1 correct; 5->1 wrong (80 m);
  // 4->2 wrong (1 m but only 15 s older); 3->1 again correct; 99->0 has no ground truth.
  const std::vector<LoopClosureLine> lines = parseLoopClosureLines(
      "query_frame,match_frame,score\n2,0,0.9\n3,1,0.8\n5,1,0.7\n# a comment\n\n4,2,0.65\n3,1,0.6\n99,0,0.5\n", "test");
  ASSERT_EQ(6u, lines.size());
  const DetectorEvaluation e = evaluateLoopClosures(lines, handTruth());
  EXPECT_EQ(1u, e.lines_without_ground_truth);
  EXPECT_EQ(5u, e.overall.predicted);
  EXPECT_EQ(3u, e.overall.correct);
  EXPECT_EQ(4u, e.overall.ground_truth);
  EXPECT_EQ(2u, e.overall.recalled);  // queries 2 and 3
  EXPECT_NEAR(0.6, e.overall.precision(), kTolerance);
  EXPECT_NEAR(0.5, e.overall.recall(), kTolerance);
  // Every query is in lap 1.
  ASSERT_EQ(2u, e.per_lap.size());
  EXPECT_EQ(0u, e.per_lap[0].revisits.predicted);
  EXPECT_EQ(5u, e.per_lap[1].revisits.predicted);
  EXPECT_EQ(4u, e.per_lap[1].revisits.ground_truth);
}

TEST(LoopClosures, ScoreSweepByHand)
{
  // Scores descending: 0.9 C(q2), 0.8 C(q3), 0.7 W, 0.65 W, 0.6 C(q3 again); 4 revisits.
  // Points: (P, R) = (1, 1/4), (1, 2/4), (2/3, 2/4), (2/4, 2/4), (3/5, 2/4).
  const std::vector<LoopClosureLine> lines =
      parseLoopClosureLines("2,0,0.9\n3,1,0.8\n5,1,0.7\n4,2,0.65\n3,1,0.6\n", "test");
  const PrCurve curve = sweepLoopClosureScores(lines, handTruth());
  ASSERT_EQ(5u, curve.points.size());
  EXPECT_EQ(0.9, curve.points[0].threshold);
  EXPECT_NEAR(0.25, curve.points[0].counts.recall(), kTolerance);
  EXPECT_NEAR(2.0 / 3.0, curve.points[2].counts.precision(), kTolerance);
  EXPECT_NEAR(0.6, curve.points[4].counts.precision(), kTolerance);
  EXPECT_NEAR(0.5, curve.points[4].counts.recall(), kTolerance);
  EXPECT_NEAR(0.5, curve.recall_at_full_precision, kTolerance);
  EXPECT_EQ(0.8, curve.threshold_at_full_precision);
  // F1 at 0.8: 2 * 1 * 0.5 / 1.5 = 2/3, the best.
  EXPECT_NEAR(2.0 / 3.0, curve.max_f1, kTolerance);
  EXPECT_EQ(0.8, curve.threshold_at_max_f1);
}

TEST(LoopClosures, ParserErrorsNameTheLine)
{
  EXPECT_TRUE(parseLoopClosureLines("", "x").empty());
  const std::vector<LoopClosureLine> no_score = parseLoopClosureLines("4, 2\n", "x");
  ASSERT_EQ(1u, no_score.size());
  EXPECT_EQ(4, no_score[0].query);
  EXPECT_EQ(2, no_score[0].match);
  EXPECT_FALSE(no_score[0].score.has_value());
  try
  {
    parseLoopClosureLines("1,0\n2,0\n3,zero\n", "lc.csv");
    ADD_FAILURE();
  }
  catch (const std::runtime_error& e)
  {
    EXPECT_NE(std::string::npos, std::string(e.what()).find("lc.csv' line 3")) << e.what();
  }
  EXPECT_THROW(parseLoopClosureLines("1,0\n1,2,3,4\n", "x"), std::runtime_error);
  EXPECT_THROW(parseLoopClosureLines("1,0\nquery,match\n", "x"), std::runtime_error);  // header only first
}

// ---------------------------------------------------------------------------------------------
// Similarity sweep
// ---------------------------------------------------------------------------------------------

TEST(Sweep, MapSimilarityByHand)
{
  // The hand map's predicted revisits: 2 (correct, similarity 0.5), 3 (correct, 0.4),
  // 5 (wrong, 0.3); 4 revisits. Points: t 0.5 (1/1, R 1/4), 0.4 (2/2, R 2/4), 0.3 (2/3, R 2/4).
  const PrCurve curve = sweepMapSimilarity(handMap(), handTruth());
  ASSERT_EQ(3u, curve.points.size());
  EXPECT_EQ(0.5, curve.points[0].threshold);
  EXPECT_EQ(0.4, curve.points[1].threshold);
  EXPECT_EQ(0.3, curve.points[2].threshold);
  EXPECT_NEAR(0.5, curve.recall_at_full_precision, kTolerance);
  EXPECT_EQ(0.4, curve.threshold_at_full_precision);
  EXPECT_EQ(4u, curve.ground_truth);
}

TEST(Sweep, IsMonotoneAndEndsAtTheMapsOwnFigures)
{
  // A noisy map of three laps: frame i joins place (i mod 60) / 4, except every seventh frame,
  // which joins a wrong place; similarities vary pseudo-randomly.
  const std::vector<GroundTruthFrame> truth = circleLaps(3, 60);
  std::vector<PlaceId> place(truth.size());
  std::vector<double> similarity(truth.size());
  for (std::size_t i = 0; i < truth.size(); ++i)
  {
    place[i] = static_cast<PlaceId>((i % 60) / 4);
    if (i % 7 == 0)
      place[i] = (place[i] + 7) % 15;
    similarity[i] = std::fmod(0.37 * static_cast<double>(i * i % 101), 1.0);
  }
  const MapSnapshot map = makeMap(truth, place, std::nullopt, similarity);
  const PrCurve curve = sweepMapSimilarity(map, truth);
  ASSERT_GT(curve.points.size(), 10u);
  for (std::size_t i = 1; i < curve.points.size(); ++i)
  {
    const RevisitCounts& previous = curve.points[i - 1].counts;
    const RevisitCounts& current = curve.points[i].counts;
    EXPECT_LT(curve.points[i].threshold, curve.points[i - 1].threshold);
    EXPECT_GT(current.predicted, previous.predicted);  // a lower threshold keeps more
    EXPECT_GE(current.correct, previous.correct);
    EXPECT_GE(current.recall(), previous.recall());
    EXPECT_GE(current.predicted - current.correct, previous.predicted - previous.correct);
  }
  // The lowest threshold keeps every prediction: the map's own revisit figures.
  const MapEvaluation e = evaluateMap(map, truth);
  EXPECT_EQ(e.overall.revisits.predicted, curve.points.back().counts.predicted);
  EXPECT_EQ(e.overall.revisits.correct, curve.points.back().counts.correct);
  EXPECT_EQ(e.overall.revisits.ground_truth, curve.ground_truth);
  // Recall at 100% precision is one of the curve's precision-1 points and at most the full recall.
  EXPECT_LE(curve.recall_at_full_precision, e.overall.revisitRecall());
}

// ---------------------------------------------------------------------------------------------
// Report and pictures
// ---------------------------------------------------------------------------------------------

TEST(Report, JsonHasStableKeysAndNullForUndefined)
{
  MetricsReport report;
  report.map = evaluateMap(handMap(), handTruth());
  report.oracle = evaluateMap(oracleMap(handTruth()), handTruth());
  report.sweep = sweepMapSimilarity(handMap(), handTruth());
  const nlohmann::json j = nlohmann::json::parse(metricsToJson(report));
  for (const char* key : { "revisit_precision", "revisit_recall", "revisit_f1", "node_precision", "node_recall",
                           "edge_precision", "nodes_per_place", "num_nodes", "num_frames", "per_lap", "oracle" })
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_NEAR(2.0 / 3.0, j["revisit_precision"].get<double>(), kTolerance);
  EXPECT_EQ(7, j["num_frames"].get<int>());
  ASSERT_EQ(2u, j["per_lap"].size());
  EXPECT_TRUE(j["per_lap"][0]["revisit_precision"].is_null());  // nothing predicted in lap 0
  EXPECT_EQ(1, j["per_lap"][1]["lap"].get<int>());
  EXPECT_TRUE(j["oracle"].contains("node_precision"));
  EXPECT_NEAR(0.5, j["sweep"]["recall_at_full_precision"].get<double>(), kTolerance);
  EXPECT_FALSE(j.contains("loop_closures"));
}

TEST(Report, TableListsEveryLap)
{
  std::ostringstream os;
  printEvaluationTable(os, evaluateMap(handMap(), handTruth()), "map");
  const std::string table = os.str();
  EXPECT_NE(std::string::npos, table.find("overall"));
  EXPECT_NE(std::string::npos, table.find("lap 0"));
  EXPECT_NE(std::string::npos, table.find("lap 1"));
  EXPECT_NE(std::string::npos, table.find("0.667"));  // the overall revisit precision
}

TEST(Pictures, MapAndCurveDrawings)
{
  const std::vector<GroundTruthFrame> truth = circleLaps(2, 40);
  MapPlotOptions options;
  options.plot_width = 400;
  options.plot_height = 300;
  const cv::Mat image = drawMapOverTrajectory(oracleMap(truth), truth, options);
  ASSERT_EQ(CV_8UC3, image.type());
  EXPECT_GT(image.cols, options.plot_width);
  EXPECT_GT(image.rows, options.plot_height);
  // Something was drawn inside the plot area: not every pixel is white.
  cv::Mat gray;
  cv::cvtColor(image(cv::Rect(0, 0, options.plot_width, options.plot_height)), gray, cv::COLOR_BGR2GRAY);
  EXPECT_LT(cv::countNonZero(gray == 255), gray.rows * gray.cols);
  const cv::Mat curve = drawPrecisionRecall({ sweepMapSimilarity(handMap(), handTruth()) });
  EXPECT_FALSE(curve.empty());
  options.plot_width = 0;
  EXPECT_THROW(drawMapOverTrajectory(MapSnapshot{}, truth, options), std::invalid_argument);
}

}  // namespace
}  // namespace omni_topo_slam
