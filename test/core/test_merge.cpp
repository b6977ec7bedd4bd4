// Several robots, one map (core/merge.h, MapSession::merge): two robots drive the same generated
// world with different lateral offsets and lighting, each into its own database; the second
// database is merged into the first. The merged map holds every frame of both with its stamp and
// pose, every session with its robot, every place of the first map, and cross-robot loop closures
// that the ground truth confirms; it is compared with the map of one robot that drives both
// routes (the first database continued with the second robot's frames). A merge of a file that is
// not a map database fails and leaves the first map as it was.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>

#include "../support/raw_sql.h"
#include "../support/temp_folder.h"
#include "omni_topo_slam/core/merge.h"
#include "omni_topo_slam/core/session.h"
#include "omni_topo_slam/eval/metrics.h"
#include "omni_topo_slam/synth/synthetic_sequence.h"

namespace omni_topo_slam
{
namespace
{
namespace fs = std::filesystem;
using test_support::TempFolder;

// 512x155, the quality regression's size; seed 303 as there. Robot A drives the start of lap 0
// (no offset, nominal light), robot B the same stretch on lap 1 (0.55 m to the left, darker and
// warm evening light from the other side): revisits across the robots, none within one.
constexpr int kWidth = 512;
constexpr int kHeight = 155;
constexpr std::size_t kFramesPerRobot = 200;

/// A picture of a robot's own frame i (any bytes do: the store only keeps them).
std::vector<unsigned char> pictureOf(char robot, FrameIndex i)
{
  return { 0xFF,
           0xD8,
           static_cast<unsigned char>(robot),
           static_cast<unsigned char>(i & 0xFF),
           static_cast<unsigned char>((i >> 8) & 0xFF),
           0xFF,
           0xD9 };
}

SessionOptions onDatabase(const std::string& path)
{
  SessionOptions options;
  options.database = path;
  return options;
}

StoredMap loadStored(const std::string& path)
{
  return MapStore(path, true, Params{}.matching).load();
}

/** @brief The two robots' databases, the merge and the one-robot map, built once. */
class MergeTest : public ::testing::Test
{
protected:
  static void SetUpTestSuite()
  {
    folder_ = new TempFolder("omni_topo_merge");
    synth::SynthOptions options;
    options.world = "campus";
    options.seed = 303;
    options.laps = 2;
    options.width = kWidth;
    options.height = kHeight;
    const synth::SyntheticSequence sequence(options);
    std::vector<std::size_t> lap0, lap1;
    const std::vector<GroundTruthFrame> all = sequence.groundTruth();
    for (std::size_t i = 0; i < all.size(); ++i)
    {
      if (all[i].lap == 0 && lap0.size() < kFramesPerRobot)
        lap0.push_back(i);
      if (all[i].lap == 1 && lap1.size() < kFramesPerRobot)
        lap1.push_back(i);
    }
    ASSERT_EQ(lap0.size(), kFramesPerRobot);
    ASSERT_EQ(lap1.size(), kFramesPerRobot);

    // Each robot numbers its own frames from 0; the merged truth numbers B's after A's.
    const std::string a_db = path("robot_a.db");
    const std::string b_db = path("robot_b.db");
    const auto drive = [&](MapSession& session, const std::vector<std::size_t>& frames, char robot,
                           std::vector<GroundTruthFrame>* truth) {
      for (std::size_t k = 0; k < frames.size(); ++k)
      {
        const GroundTruthFrame& t = all[frames[k]];
        const FrameIndex index = session.nextFrameIndex();
        const SessionFrame f = session.process(FrameInput{ sequence.renderFrame(frames[k]), t.stamp, index, t.pose },
                                               pictureOf(robot, static_cast<FrameIndex>(k)));
        ASSERT_TRUE(f.result.accepted) << f.result.error;
        if (truth)
          truth->push_back(GroundTruthFrame{ index, t.stamp, t.pose, t.lap });
      }
    };
    truth_ = new std::vector<GroundTruthFrame>();
    {
      MapSession a(Params{}, onDatabase(a_db));
      drive(a, lap0, 'a', truth_);
    }
    {
      MapSession b(Params{}, onDatabase(b_db));
      drive(b, lap1, 'b', nullptr);
    }
    fs::copy_file(a_db, path("single.db"));
    fs::copy_file(a_db, path("robot_a_before.db"));
    before_next_id_ = loadStored(a_db).snapshot.next_place_id;
    // One robot driving both routes: A's map continued with B's frames.
    {
      SessionOptions single = onDatabase(path("single.db"));
      single.robot = "robot_a";
      MapSession one(Params{}, single);
      drive(one, lap1, 'b', truth_);
    }
    {
      MapSession a(Params{}, onDatabase(a_db));
      report_ = new MergeReport(a.merge(b_db, "", all.back().stamp + 1.0));
    }
  }
  static void TearDownTestSuite()
  {
    delete report_;
    delete truth_;
    delete folder_;
  }
  static std::string path(const std::string& name) { return *folder_ / name; }
  /// The first robot's ground truth, then the second's numbered after it.
  static const std::vector<GroundTruthFrame>& truth() { return *truth_; }

  static TempFolder* folder_;
  static std::vector<GroundTruthFrame>* truth_;
  static MergeReport* report_;
  static PlaceId before_next_id_;  ///< A's next place id before the merge
};
PlaceId MergeTest::before_next_id_ = 0;
TempFolder* MergeTest::folder_ = nullptr;
std::vector<GroundTruthFrame>* MergeTest::truth_ = nullptr;
MergeReport* MergeTest::report_ = nullptr;

TEST_F(MergeTest, TheMergedMapHoldsEveryFrameOfBothRobotsWithItsStampPoseAndPlace)
{
  const StoredMap merged = loadStored(path("robot_a.db"));
  const StoredMap b = loadStored(path("robot_b.db"));
  ASSERT_EQ(merged.snapshot.frames.size(), 2 * kFramesPerRobot);
  ASSERT_EQ(b.snapshot.frames.size(), kFramesPerRobot);
  EXPECT_EQ(report_->frames_added, kFramesPerRobot);
  EXPECT_EQ(report_->first_frame, static_cast<FrameIndex>(kFramesPerRobot));  // after A's last frame
  for (std::size_t i = 0; i < kFramesPerRobot; ++i)
  {
    const FrameRecord& m = merged.snapshot.frames[kFramesPerRobot + i];
    const FrameRecord& own = b.snapshot.frames[i];
    const GroundTruthFrame& t = truth()[kFramesPerRobot + i];
    EXPECT_EQ(m.frame, t.frame);
    EXPECT_EQ(m.stamp, t.stamp);
    ASSERT_TRUE(m.pose.has_value());
    EXPECT_EQ(m.pose->x, t.pose.x);
    EXPECT_EQ(m.pose->y, t.pose.y);
    const PlaceRecord* place = merged.snapshot.findPlace(m.node);
    ASSERT_NE(place, nullptr) << "frame " << i << " of robot b";
    EXPECT_TRUE(std::binary_search(place->members.begin(), place->members.end(), m.frame));
    // B's place, or a place of A it joined.
    const PlaceRecord* own_place = b.snapshot.findPlace(own.node);
    if (own.frame == own_place->representative)
    {
      EXPECT_EQ(m.node, report_->place_of.at(own.node));
    }
    const bool joined = std::count(report_->joins.begin(), report_->joins.end(), std::make_pair(own.node, m.node)) > 0;
    EXPECT_TRUE(joined || m.node == report_->place_of.at(own.node) || m.node >= before_next_id_)
        << "frame " << i << " of robot b";
  }
  // Every place of B is joined (some of its frames went to places of A) or added (some stay in
  // a place of their own), or both.
  EXPECT_EQ(report_->place_of.size(), b.snapshot.nodes.size());
  EXPECT_GE(static_cast<std::size_t>(report_->places_joined + report_->places_added), b.snapshot.nodes.size());
  // B's pictures of the merged map's kept members came along, renumbered.
  MapStore store(path("robot_a.db"), true, Params{}.matching);
  int pictures = 0;
  for (const auto& [place, kept] : merged.kept)
    for (FrameIndex f : kept)
    {
      if (f < static_cast<FrameIndex>(kFramesPerRobot))
        continue;
      const auto jpeg = store.thumbnail(f);
      ASSERT_TRUE(jpeg.has_value()) << "kept frame " << f;
      EXPECT_EQ(*jpeg, pictureOf('b', f - static_cast<FrameIndex>(kFramesPerRobot))) << "kept frame " << f;
      ++pictures;
    }
  EXPECT_GT(pictures, 0);
}

TEST_F(MergeTest, EverySessionKeepsItsRobotAndThePlacesOfBTheirSessions)
{
  const StoredMap merged = loadStored(path("robot_a.db"));
  // A's session, B's (its database's name), and the one the merge started for A's robot.
  ASSERT_EQ(merged.sessions.size(), 3u);
  EXPECT_EQ(merged.sessions[0].robot, "robot_a");
  EXPECT_EQ(merged.sessions[1].robot, "robot_b");
  EXPECT_EQ(merged.sessions[2].robot, "robot_a");
  EXPECT_EQ(report_->sessions_added, 1);
  const StoredMap b = loadStored(path("robot_b.db"));
  ASSERT_TRUE(merged.sessions[1].started_stamp.has_value());
  ASSERT_TRUE(b.sessions[0].started_stamp.has_value());
  EXPECT_EQ(*merged.sessions[1].started_stamp, *b.sessions[0].started_stamp);
  for (const PlaceRecord& p : merged.snapshot.nodes)
    EXPECT_EQ(p.session, p.id >= before_next_id_ ? 1 : 0) << "place " << p.id;
}

TEST_F(MergeTest, NothingOfTheFirstMapIsLost)
{
  const StoredMap before = loadStored(path("robot_a_before.db"));
  const StoredMap merged = loadStored(path("robot_a.db"));
  for (std::size_t i = 0; i < before.snapshot.frames.size(); ++i)
  {
    EXPECT_EQ(merged.snapshot.frames[i].frame, before.snapshot.frames[i].frame);
    EXPECT_EQ(merged.snapshot.frames[i].node, before.snapshot.frames[i].node) << "frame " << i;
  }
  for (const PlaceRecord& p : before.snapshot.nodes)
  {
    const PlaceRecord* q = merged.snapshot.findPlace(p.id);
    ASSERT_NE(q, nullptr) << "place " << p.id << " of A is gone";
    for (FrameIndex f : p.members)
      EXPECT_TRUE(std::binary_search(q->members.begin(), q->members.end(), f)) << "place " << p.id << " frame " << f;
    EXPECT_EQ(q->label, p.label);
  }
  for (const EdgeRecord& e : before.snapshot.edges)
  {
    const auto it = std::find_if(merged.snapshot.edges.begin(), merged.snapshot.edges.end(),
                                 [&](const EdgeRecord& m) { return m.a == e.a && m.b == e.b; });
    ASSERT_NE(it, merged.snapshot.edges.end()) << "edge " << e.a << "-" << e.b;
    EXPECT_GE(it->traversals, e.traversals);
  }
}

TEST_F(MergeTest, CrossRobotLoopClosuresExistAndTheGroundTruthConfirmsThem)
{
  const StoredMap merged = loadStored(path("robot_a.db"));
  const FrameIndex first_b = static_cast<FrameIndex>(kFramesPerRobot);
  const RevisitCounts cross = crossRevisits(merged.snapshot, truth(), first_b);
  const int loop_closures =
      static_cast<int>(std::count_if(merged.snapshot.frames.begin() + kFramesPerRobot, merged.snapshot.frames.end(),
                                     [](const FrameRecord& f) { return f.loop_closure; }));
  std::cout << "merge: joined " << report_->places_joined << ", added " << report_->places_added
            << "; cross-robot revisits: " << cross.ground_truth << " true, " << cross.predicted << " predicted, "
            << cross.correct << " correct (precision " << cross.precision() << ", recall " << cross.recall() << ")"
            << std::endl;
  // The robots drive the same stretch: nearly every frame of B is a revisit of A.
  ASSERT_GT(cross.ground_truth, kFramesPerRobot / 2);
  EXPECT_GT(report_->places_joined, 0);
  EXPECT_GT(loop_closures, 0);
  EXPECT_GE(cross.precision(), 0.97);
  EXPECT_GE(cross.recall(), 0.3);
}

TEST_F(MergeTest, TheMergedMapIsTheMapOfOneRobotDrivingBothRoutesWithinTolerances)
{
  const StoredMap merged = loadStored(path("robot_a.db"));
  const StoredMap single = loadStored(path("single.db"));
  const FrameIndex first_b = static_cast<FrameIndex>(kFramesPerRobot);
  const RevisitCounts m = crossRevisits(merged.snapshot, truth(), first_b);
  const RevisitCounts s = crossRevisits(single.snapshot, truth(), first_b);
  const MapEvaluation em = evaluateMap(merged.snapshot, truth());
  const MapEvaluation es = evaluateMap(single.snapshot, truth());
  std::cout << "merged: " << merged.snapshot.nodes.size() << " places, cross precision " << m.precision() << ", recall "
            << m.recall() << ", node precision " << em.overall.nodePrecision()
            << "; one robot: " << single.snapshot.nodes.size() << " places, cross precision " << s.precision()
            << ", recall " << s.recall() << ", node precision " << es.overall.nodePrecision() << "; nodes per place "
            << em.overall.nodesPerPlace() << " and " << es.overall.nodesPerPlace() << std::endl;
  EXPECT_EQ(m.ground_truth, s.ground_truth);  // the same frames, the same truth
  EXPECT_NEAR(m.recall(), s.recall(), 0.05);
  EXPECT_GE(m.precision(), s.precision() - 0.03);
  // Places: the quality regression bounds nodes per place on the campus by 2.0 (the oracle
  // scores 1.0); the merged map stays under it and within a quarter of a node per place of the
  // one-robot map (about three places of the twelve or so of these routes).
  EXPECT_LE(em.overall.nodesPerPlace(), 2.0);
  EXPECT_NEAR(em.overall.nodesPerPlace(), es.overall.nodesPerPlace(), 0.25);
  EXPECT_GE(em.overall.nodePrecision(), es.overall.nodePrecision() - 0.05);
}

TEST_F(MergeTest, AMergeOfAFileThatIsNotAMapFailsAndChangesNothing)
{
  const std::string text = path("notes.db");
  std::ofstream(text) << "not a database\n";
  const std::string foreign = path("foreign.db");
  test_support::rawSql(foreign, "CREATE TABLE t(x); INSERT INTO t VALUES(1)",
                       SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  const std::string truncated = path("truncated.db");
  {
    std::ifstream in(path("robot_b.db"), std::ios::binary);
    std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_GT(bytes.size(), 8192u);
    std::ofstream(truncated, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
  }
  const std::string target = path("robot_a_before.db");
  const StoredMap before = loadStored(target);
  {
    MapSession a(Params{}, onDatabase(target));
    const std::size_t frames = a.map().numFrames();
    for (const std::string& bad : { text, foreign, truncated, path("missing.db"), path("robot_b.json") })
    {
      EXPECT_THROW(a.merge(bad, "", 0.0), std::runtime_error) << bad;
      EXPECT_EQ(a.map().numFrames(), frames) << bad;
    }
    EXPECT_THROW(a.merge(target, "", 0.0), std::runtime_error) << "its own database";
  }
  const StoredMap after = loadStored(target);
  ASSERT_EQ(after.snapshot.frames.size(), before.snapshot.frames.size());
  for (std::size_t i = 0; i < before.snapshot.frames.size(); ++i)
    EXPECT_EQ(after.snapshot.frames[i].node, before.snapshot.frames[i].node);
  ASSERT_EQ(after.snapshot.nodes.size(), before.snapshot.nodes.size());
  for (std::size_t i = 0; i < before.snapshot.nodes.size(); ++i)
  {
    EXPECT_EQ(after.snapshot.nodes[i].id, before.snapshot.nodes[i].id);
    EXPECT_EQ(after.snapshot.nodes[i].representative, before.snapshot.nodes[i].representative);
    EXPECT_EQ(after.snapshot.nodes[i].members, before.snapshot.nodes[i].members);
  }
  EXPECT_EQ(after.snapshot.edges.size(), before.snapshot.edges.size());
  EXPECT_EQ(after.features.size(), before.features.size());
  EXPECT_EQ(after.sessions.size(), before.sessions.size());
}

}  // namespace
}  // namespace omni_topo_slam

namespace omni_topo_slam
{
namespace
{
// The measurement of doc/evaluation.md ("Several robots, one map"), not part of the tests (it
// runs for many minutes): robot A drives laps 0-2 of a 6-lap sequence into its database, robot
// B laps 3-5 (seeded offsets and lights; lap 5 reversed) into its own; B is merged into A. The
// one-robot map is A's database continued with laps 3-5. Prints the figures of both.
//   OMNI_TOPO_MERGE_WORLD=campus OMNI_TOPO_MERGE_WIDTH=512 test_merge
//     --gtest_also_run_disabled_tests --gtest_filter='*DISABLED_Measure*'
TEST(MergeMeasurement, DISABLED_MeasureTwoThreeLapRobots)
{
  const char* world = std::getenv("OMNI_TOPO_MERGE_WORLD");
  const char* width = std::getenv("OMNI_TOPO_MERGE_WIDTH");
  synth::SynthOptions options;
  options.world = world ? world : "campus";
  options.seed = 303;
  options.laps = 6;
  options.width = width ? std::atoi(width) : 512;
  options.height = options.width == 1024 ? 309 : options.width * 155 / 512;
  const synth::SyntheticSequence sequence(options);
  const std::vector<GroundTruthFrame> truth = sequence.groundTruth();
  std::size_t split = 0;
  while (split < truth.size() && truth[split].lap < 3)
    ++split;
  TempFolder folder("omni_topo_merge_measure");
  const std::string a_db = folder / "robot_a.db";
  const std::string b_db = folder / "robot_b.db";
  const std::string one_db = folder / "one_robot.db";
  const auto drive = [&](const std::string& db, std::size_t first, std::size_t last) {
    SessionOptions o;
    o.database = db;
    MapSession session(Params{}, o);
    for (std::size_t i = first; i < last; ++i)
    {
      const SessionFrame f = session.process(FrameInput{ sequence.renderFrame(i), truth[i].stamp,
                                                         static_cast<FrameIndex>(truth[i].frame), truth[i].pose });
      ASSERT_TRUE(f.result.accepted) << f.result.error;
    }
  };
  drive(a_db, 0, split);
  fs::copy_file(a_db, one_db);
  drive(b_db, split, truth.size());
  drive(one_db, split, truth.size());
  const auto start = std::chrono::steady_clock::now();
  MergeReport report;
  {
    SessionOptions o;
    o.database = a_db;
    MapSession a(Params{}, o);
    report = a.merge(b_db, "", truth.back().stamp + 1.0);
  }
  const double merge_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const auto first_b = static_cast<FrameIndex>(truth[split].frame);
  for (const auto& [name, db] : { std::make_pair("merged", a_db), std::make_pair("one robot", one_db) })
  {
    const StoredMap map = loadStored(db);
    const RevisitCounts cross = crossRevisits(map.snapshot, truth, first_b);
    const MapEvaluation e = evaluateMap(map.snapshot, truth);
    std::cout << options.world << " " << options.width << "x" << options.height << " " << name << ": frames "
              << map.snapshot.frames.size() << " (B from " << first_b << "), places " << map.snapshot.nodes.size()
              << ", cross-robot revisits " << cross.ground_truth << ": precision " << cross.precision() << " recall "
              << cross.recall() << "; all revisits precision " << e.overall.revisitPrecision() << " recall "
              << e.overall.revisitRecall() << "; node precision " << e.overall.nodePrecision() << "; nodes per place "
              << e.overall.nodesPerPlace() << std::endl;
  }
  std::cout << options.world << " merge: " << report.summary() << " in " << merge_s << " s" << std::endl;
}
}  // namespace
}  // namespace omni_topo_slam
