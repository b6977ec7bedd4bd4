/**
 * @file test_map_store.cpp
 * @brief The SQLite map store: round trips that continue with the same decisions, lossless
 * features, crash safety, exclusive writing, read-only opens that never write, refusals that
 * leave file and pipeline untouched, and saves that never damage an existing file.
 */
#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>

#include <sqlite3.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <opencv2/imgproc.hpp>

#include "../support/raw_sql.h"
#include "../support/scene_frames.h"
#include "../support/temp_folder.h"
#include "omni_topo_slam/core/features/mser_sift.h"
#include "omni_topo_slam/core/log.h"
#include "omni_topo_slam/core/session.h"
#include "omni_topo_slam/core/storage/map_json.h"
#include "omni_topo_slam/core/storage/map_store.h"

namespace omni_topo_slam
{
namespace
{
namespace fs = std::filesystem;
using namespace test_support;

/// The frames of the stored map: four scenes, revisits (loop closures), a dark frame, and a
/// second session (from kSessionStart) that opens a place of its own.
const std::vector<Step> kStoredSteps = { { 0, 0 },  { 0, 4 },     { 0, 9 },  { 0, 15 }, { 1, 0 }, { 1, 5 },
                                         { 1, 11 }, { 1, 18 },    { 2, 0 },  { 2, 4 },  { 2, 8 }, { 2, 13 },
                                         { 0, -5 }, { kDark, 0 }, { 0, 20 }, { 1, -4 }, { 1, 7 }, { 3, 0 },
                                         { 3, 6 },  { 3, 12 },    { 2, -3 }, { 2, 6 } };
constexpr std::size_t kSessionStart = 17;
constexpr double kSessionStamp = 1000.5;
constexpr PlaceId kLabelledPlace = 1;
const std::string kLabel = "corridor";
/// Frames processed after the map was stored: a new scene, revisits, another dark frame.
const std::vector<Step> kNextSteps = { { 4, 0 }, { 4, 5 }, { 0, 11 }, { 0, -9 }, { kDark, 0 }, { 3, 3 }, { 3, -6 } };

/** @brief A pipeline driven through kStoredSteps, and what it returned. */
struct BuiltMap
{
  std::unique_ptr<Pipeline> pipeline;
  std::vector<FrameResult> results;
};

/// Processes kStoredSteps, committing every frame, the session start and the label to `store`
/// (if any) the way the node does.
BuiltMap buildMap(MapStore* store)
{
  BuiltMap built{ std::make_unique<Pipeline>(testParams()), {} };
  Pipeline& p = *built.pipeline;
  for (std::size_t i = 0; i < kStoredSteps.size(); ++i)
  {
    if (i == kSessionStart)
    {
      p.startSession();
      if (store)
        store->startSession(p.map().session(), kSessionStamp);
    }
    FrameResult r = p.process(frameInput(kStoredSteps[i], static_cast<FrameIndex>(i)));
    EXPECT_TRUE(r.accepted) << r.error;
    if (store)
      store->commitFrame(p.changeOf(r));
    built.results.push_back(std::move(r));
    if (i == kSessionStart - 2)
    {
      EXPECT_TRUE(p.setLabel(kLabelledPlace, kLabel));
      if (store)
        store->setLabel(kLabelledPlace, kLabel);
    }
  }
  return built;
}

/// A frame of `image` at `stamp` (no pose).
FrameInput at(const cv::Mat& image, double stamp, FrameIndex frame)
{
  FrameInput in;
  in.image = image;
  in.stamp = stamp;
  in.frame = frame;
  return in;
}

// ---------------------------------------------------------------------------------------------
// Comparisons (exact: doubles are stored as 8-byte REALs, features losslessly)
// ---------------------------------------------------------------------------------------------
void expectSamePose(const std::optional<Pose2D>& a, const std::optional<Pose2D>& b, const std::string& what)
{
  ASSERT_EQ(a.has_value(), b.has_value()) << what;
  if (a)
  {
    EXPECT_EQ(a->x, b->x) << what;
    EXPECT_EQ(a->y, b->y) << what;
    EXPECT_EQ(a->yaw, b->yaw) << what;
  }
}

void expectSameSnapshot(const MapSnapshot& a, const MapSnapshot& b)
{
  ASSERT_EQ(a.nodes.size(), b.nodes.size());
  for (std::size_t i = 0; i < a.nodes.size(); ++i)
  {
    const PlaceRecord& x = a.nodes[i];
    const PlaceRecord& y = b.nodes[i];
    const std::string what = concat("place ", x.id);
    EXPECT_EQ(x.id, y.id);
    EXPECT_EQ(x.representative, y.representative) << what;
    EXPECT_EQ(x.members, y.members) << what;
    EXPECT_EQ(x.min_similarity, y.min_similarity) << what;
    EXPECT_EQ(x.label, y.label) << what;
    EXPECT_EQ(x.session, y.session) << what;
    expectSamePose(x.pose, y.pose, what);
  }
  ASSERT_EQ(a.edges.size(), b.edges.size());
  for (std::size_t i = 0; i < a.edges.size(); ++i)
  {
    EXPECT_EQ(a.edges[i].a, b.edges[i].a);
    EXPECT_EQ(a.edges[i].b, b.edges[i].b);
    EXPECT_EQ(a.edges[i].traversals, b.edges[i].traversals);
  }
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (std::size_t i = 0; i < a.frames.size(); ++i)
  {
    const FrameRecord& x = a.frames[i];
    const FrameRecord& y = b.frames[i];
    const std::string what = concat("frame ", x.frame);
    EXPECT_EQ(x.frame, y.frame);
    EXPECT_EQ(x.stamp, y.stamp) << what;
    EXPECT_EQ(x.node, y.node) << what;
    EXPECT_EQ(x.similarity, y.similarity) << what;
    EXPECT_EQ(x.new_place, y.new_place) << what;
    EXPECT_EQ(x.loop_closure, y.loop_closure) << what;
    EXPECT_EQ(x.low_confidence, y.low_confidence) << what;
    expectSamePose(x.pose, y.pose, what);
  }
}

void expectSameFeatures(const FeatureSet& a, const FeatureSet& b, const std::string& what)
{
  EXPECT_EQ(a.image_width, b.image_width) << what;
  EXPECT_EQ(a.image_height, b.image_height) << what;
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i)
  {
    ASSERT_EQ(a.keypoints[i].pt, b.keypoints[i].pt) << what << " keypoint " << i;
    ASSERT_EQ(a.keypoints[i].size, b.keypoints[i].size) << what << " keypoint " << i;
  }
  EXPECT_EQ(a.regions, b.regions) << what;
  ASSERT_EQ(b.descriptors.type(), CV_32F) << what;
  ASSERT_EQ(a.descriptors.size(), b.descriptors.size()) << what;
  if (!a.descriptors.empty())
  {
    EXPECT_EQ(cv::norm(a.descriptors, b.descriptors, cv::NORM_INF), 0.0) << what;
  }
}

/// Same snapshot, kept members (in order), similarities and features.
void expectSameMapState(const Pipeline& a, const Pipeline& b)
{
  expectSameSnapshot(a.snapshot(), b.snapshot());
  ASSERT_EQ(a.map().places().size(), b.map().places().size());
  for (const auto& [id, place] : a.map().places())
  {
    const PlaceNode* other = b.map().place(id);
    ASSERT_NE(other, nullptr) << "place " << id;
    EXPECT_EQ(place.kept, other->kept) << "place " << id;
    EXPECT_EQ(place.sim, other->sim) << "place " << id;
  }
  EXPECT_EQ(a.map().session(), b.map().session());
  EXPECT_EQ(a.map().currentPlace(), b.map().currentPlace());
  ASSERT_EQ(a.features().size(), b.features().size());
  for (const auto& [frame, features] : a.features())
  {
    const auto it = b.features().find(frame);
    ASSERT_NE(it, b.features().end()) << "frame " << frame;
    expectSameFeatures(features->features(), it->second->features(), concat("frame ", frame));
  }
}

// ---------------------------------------------------------------------------------------------
// Files
// ---------------------------------------------------------------------------------------------

std::string readBytes(const std::string& path)
{
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void writeBytes(const std::string& path, const std::string& bytes)
{
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
}

/** @brief What a file looks like from outside: existence, bytes and modification time. */
struct FileState
{
  bool exists = false;
  bool directory = false;
  std::string bytes;
  fs::file_time_type mtime;

  static FileState of(const std::string& path)
  {
    FileState s;
    std::error_code ec;
    s.exists = fs::exists(path, ec);
    if (!s.exists)
      return s;
    s.directory = fs::is_directory(path);
    if (!s.directory)
      s.bytes = readBytes(path);
    s.mtime = fs::last_write_time(path);
    return s;
  }
  bool operator==(const FileState& o) const
  {
    return exists == o.exists && directory == o.directory && bytes == o.bytes && mtime == o.mtime;
  }
};

bool hasSideFiles(const std::string& db)
{
  return fs::exists(db + "-wal") || fs::exists(db + "-shm") || fs::exists(db + "-journal");
}

/// Runs SQL on a database with the plain SQLite API (to forge files and inspect content).
std::vector<std::vector<std::string>> rawSql(const std::string& db, const std::string& sql)
{
  return test_support::rawSql(db, sql, SQLITE_OPEN_READWRITE);
}

/// Kills the calling process on the spot, as a crash: no destructor, no close, no flush.
[[noreturn]] void crash()
{
  ::raise(SIGKILL);
  ::_exit(4);
}

/// Runs `body` in a child process; body must end with crash() (while its store is open).
void runAndKill(const std::function<void()>& body)
{
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0)
  {
    ::alarm(60);  // a hang shows up as SIGALRM, not as a stuck test
    try
    {
      body();
    }
    catch (...)
    {
      ::_exit(3);
    }
    ::_exit(5);  // body returned without crashing
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status)) << "child exited with " << WEXITSTATUS(status);
  ASSERT_EQ(WTERMSIG(status), SIGKILL);
}

template <class F>
std::string errorOf(F&& f)
{
  try
  {
    f();
  }
  catch (const std::runtime_error& e)
  {
    return e.what();
  }
  return "";
}

/** @brief One map built (and committed frame by frame) for all tests that only read it. */
class MapStoreTest : public ::testing::Test
{
protected:
  static void SetUpTestSuite()
  {
    folder_ = new TempFolder();
    db_ = *folder_ / "built.db";
    MapStore store(db_, false, testParams().matching);
    built_ = new BuiltMap(buildMap(&store));
  }
  static void TearDownTestSuite()
  {
    delete built_;
    delete folder_;
  }
  static const Pipeline& built() { return *built_->pipeline; }
  /// A pipeline holding the built map (restored: cheap, and free to be modified).
  static std::unique_ptr<Pipeline> copyOfBuilt()
  {
    auto p = std::make_unique<Pipeline>(testParams());
    loadMapFile(db_, true, *p);
    return p;
  }

  static TempFolder* folder_;
  static std::string db_;
  static BuiltMap* built_;
};
TempFolder* MapStoreTest::folder_ = nullptr;
std::string MapStoreTest::db_;
BuiltMap* MapStoreTest::built_ = nullptr;

// ---------------------------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------------------------
TEST(SiftDescriptors, AreIntegersInByteRangeSoUint8StorageIsLossless)
{
  // OpenCV's SIFT scales by 512 and saturate_casts to uchar before writing floats.
  FeatureParams params = testParams().features;
  // The scenes' background is a faint random field under noise of kNoiseSigma, which the noise
  // floor rightly takes for noise; here only the descriptors' values matter, of many regions.
  params.noise_floor = 0.0;
  FeatureExtractor extractor(params, true);
  const FeatureSet set = extractor.extract(view(0, 0, 1), nullptr);
  ASSERT_GT(set.size(), 100u);
  ASSERT_EQ(set.descriptors.type(), CV_32F);
  double lo = 0, hi = 0;
  cv::minMaxLoc(set.descriptors, &lo, &hi);
  EXPECT_GE(lo, 0.0);
  EXPECT_LE(hi, 255.0);
  EXPECT_GT(hi, 1.0);  // not normalised to [0, 1]
  for (int r = 0; r < set.descriptors.rows; ++r)
  {
    for (int c = 0; c < set.descriptors.cols; ++c)
    {
      const float v = set.descriptors.at<float>(r, c);
      ASSERT_EQ(v, std::round(v)) << "descriptor " << r << " value " << c;
    }
  }
}

TEST_F(MapStoreTest, TheBuiltMapExercisesWhatIsStored)
{
  // The scenario must contain every kind of change commitFrame records, or the round trip
  // below proves little.
  const MapSnapshot map = built().snapshot();
  int loops = 0, low = 0, rep_moves = 0, released = 0, sessions = 0;
  for (const auto& r : built_->results)
  {
    loops += r.decision.loop_closure && !r.decision.new_place;
    low += r.decision.low_confidence;
    released += static_cast<int>(r.decision.released.size());
    for (const auto& change : r.decision.representative_changes)
    {
      const PlaceRecord* p = map.findPlace(change.first);
      rep_moves += p && change.second != p->members.front();
    }
  }
  for (const auto& node : map.nodes)
    sessions = std::max(sessions, node.session);
  EXPECT_GE(map.nodes.size(), 4u);
  EXPECT_GE(loops, 2);
  EXPECT_GE(low, 1);
  EXPECT_GE(rep_moves, 1);
  EXPECT_GE(released, 1);
  EXPECT_EQ(sessions, 1);
  bool traversed_twice = false;
  for (const auto& e : map.edges)
    traversed_twice |= e.traversals > 1;
  EXPECT_TRUE(traversed_twice);
}

TEST_F(MapStoreTest, RoundTripRestoresTheMapAndContinuesWithTheSameDecisions)
{
  TempFolder folder;
  const std::string db = folder / "map.db";
  std::unique_ptr<MapStore> store = std::make_unique<MapStore>(db, false, testParams().matching);
  BuiltMap original = buildMap(store.get());
  store.reset();  // closed: the file is complete

  Pipeline restored(testParams());
  std::unique_ptr<MapStore> continued = loadMapFile(db, false, restored);
  ASSERT_NE(continued, nullptr);
  expectSameMapState(*original.pipeline, restored);
  EXPECT_EQ(restored.snapshot().findPlace(kLabelledPlace)->label, kLabel);
  EXPECT_EQ(restored.imageSize(), cv::Size(kWidth, kHeight));

  const StoredMap stored = continued->load();
  ASSERT_EQ(stored.sessions.size(), 2u);
  EXPECT_EQ(stored.sessions[0].id, 0);
  EXPECT_EQ(stored.sessions[0].started_stamp, std::optional<double>(kFirstStamp));  // from its first frame
  EXPECT_EQ(stored.sessions[1].id, 1);
  EXPECT_EQ(stored.sessions[1].started_stamp, std::optional<double>(kSessionStamp));

  // The same next frames on both: the same decisions; the restored one commits them.
  for (std::size_t i = 0; i < kNextSteps.size(); ++i)
  {
    const auto frame = static_cast<FrameIndex>(kStoredSteps.size() + i);
    const FrameResult a = original.pipeline->process(frameInput(kNextSteps[i], frame));
    const FrameResult b = restored.process(frameInput(kNextSteps[i], frame));
    ASSERT_TRUE(a.accepted && b.accepted);
    EXPECT_EQ(a.decision.place, b.decision.place) << "frame " << frame;
    EXPECT_EQ(a.decision.new_place, b.decision.new_place) << "frame " << frame;
    EXPECT_EQ(a.decision.loop_closure, b.decision.loop_closure) << "frame " << frame;
    EXPECT_EQ(a.decision.low_confidence, b.decision.low_confidence) << "frame " << frame;
    EXPECT_NEAR(a.decision.similarity, b.decision.similarity, 1e-6) << "frame " << frame;
    EXPECT_EQ(a.decision.base_frame, b.decision.base_frame) << "frame " << frame;
    EXPECT_EQ(a.decision.released, b.decision.released) << "frame " << frame;
    continued->commitFrame(restored.changeOf(b));
  }
  expectSameMapState(*original.pipeline, restored);

  // The frames committed after loading are there too.
  continued.reset();
  Pipeline reloaded(testParams());
  loadMapFile(db, true, reloaded);
  expectSameMapState(restored, reloaded);

  // SIFT descriptors went in as bytes, and no features of released frames were left behind.
  EXPECT_EQ(rawSql(db, "SELECT DISTINCT descriptor_bytes FROM features"),
            (std::vector<std::vector<std::string>>{ { "1" } }));
  EXPECT_EQ(rawSql(db, "SELECT count(*) FROM features")[0][0], std::to_string(restored.features().size()));
}

TEST(MapStore, HandMadeFeaturesRoundTripLosslessly)
{
  // Regions, fractional descriptors (stored as float32), byte descriptors, an empty feature set.
  const MatchParams match;
  cv::RNG rng(7);
  const auto makeSet = [&](int n, bool fractional) {
    FeatureSet s;
    s.image_width = 640;
    s.image_height = 200;
    s.descriptors = cv::Mat(n, 128, CV_32F);
    for (int i = 0; i < n; ++i)
    {
      s.keypoints.emplace_back(rng.uniform(0.f, 640.f), rng.uniform(0.f, 200.f), rng.uniform(2.f, 40.f));
      s.regions.push_back(rng.uniform(0, 9));
    }
    if (n == 0)
      return s;
    rng.fill(s.descriptors, cv::RNG::UNIFORM, 0, 256);
    if (!fractional)
    {
      cv::Mat bytes;
      s.descriptors.convertTo(bytes, CV_8U);
      bytes.convertTo(s.descriptors, CV_32F);
    }
    return s;
  };
  MapSnapshot snap;
  PlaceRecord p0;
  p0.id = 0;
  p0.representative = 1;
  p0.members = { 0, 1, 2 };
  p0.min_similarity = 0.3125;
  p0.label = "l'atelier \"quoted\"";
  p0.pose = Pose2D{ 1.5, -2.25, 3.0 };
  PlaceRecord p1;
  p1.id = 1;
  p1.representative = 3;
  p1.members = { 3 };
  snap.nodes = { p0, p1 };
  snap.edges = { EdgeRecord{ 0, 1, 3 } };
  for (FrameIndex f = 0; f < 4; ++f)
  {
    FrameRecord r;
    r.frame = f;
    r.stamp = 10.0 + 0.1 * static_cast<double>(f);
    r.node = f < 3 ? 0 : 1;
    r.similarity = f == 3 ? 1.0 : 0.2;
    r.new_place = f == 0 || f == 3;
    snap.frames.push_back(r);
  }
  const std::map<PlaceId, std::vector<FrameIndex>> kept = { { 0, { 2, 0, 1 } }, { 1, { 3 } } };
  const std::map<PlaceId, std::map<std::pair<FrameIndex, FrameIndex>, double>> sims = {
    { 0, { { { 0, 1 }, 0.4 }, { { 0, 2 }, 0.3125 }, { { 1, 2 }, 0.5 } } }
  };
  std::map<FrameIndex, std::shared_ptr<const IndexedFeatures>> features;
  features[0] = std::make_shared<const IndexedFeatures>(makeSet(50, true), match);
  features[1] = std::make_shared<const IndexedFeatures>(makeSet(40, false), match);
  features[2] = std::make_shared<const IndexedFeatures>(makeSet(30, true), match);
  features[3] = std::make_shared<const IndexedFeatures>(makeSet(0, false), match);
  Pipeline original(testParams());
  original.restore(MapState{ snap, kept, sims, features, 0 });

  TempFolder folder;
  const std::string db = folder / "hand.db";
  {
    MapStore store(db, false, match);
    store.writeAll(original.state());
  }
  Pipeline restored(testParams());
  loadMapFile(db, true, restored);
  expectSameMapState(original, restored);
  EXPECT_EQ(rawSql(db, "SELECT frame, descriptor_bytes FROM features ORDER BY frame"),
            (std::vector<std::vector<std::string>>{ { "0", "4" }, { "1", "1" }, { "2", "4" }, { "3", "1" } }));
}

TEST_F(MapStoreTest, CommittedFramesSurviveAKilledWriter)
{
  TempFolder folder;
  const std::string db = folder / "killed.db";
  runAndKill([&] {
    MapStore store(db, false, testParams().matching);
    store.writeAll(built().state());
    crash();
  });
  ASSERT_TRUE(fs::exists(db + "-wal")) << "the kill should have left the log unfolded";
  Pipeline p(testParams());
  EXPECT_EQ(loadMapFile(db, true, p), nullptr);
  expectSameMapState(built(), p);
  // A writer recovers the log and folds it back on close.
  {
    MapStore store(db, false, testParams().matching);
    EXPECT_FALSE(store.empty());
  }
  EXPECT_FALSE(hasSideFiles(db));
  Pipeline again(testParams());
  loadMapFile(db, true, again);
  expectSameMapState(built(), again);
}

TEST_F(MapStoreTest, AWriterHoldsTheDatabaseExclusively)
{
  TempFolder folder;
  const std::string db = folder / "busy.db";
  saveMapFile(built().state(), db);
  auto writer = std::make_unique<MapStore>(db, false, testParams().matching);
  EXPECT_NE(errorOf([&] { MapStore second(db, false, testParams().matching); }).find("locked"), std::string::npos);
  EXPECT_NE(errorOf([&] { MapStore reader(db, true, testParams().matching); }).find("locked"), std::string::npos);
  Pipeline p(testParams());
  EXPECT_NE(errorOf([&] { loadMapFile(db, false, p); }).find("locked"), std::string::npos);
  EXPECT_EQ(p.map().numFrames(), 0u);
  EXPECT_THROW(built().changeOf(FrameResult{}), std::invalid_argument);  // a rejected frame changed nothing
  writer.reset();
  MapStore second(db, false, testParams().matching);
  EXPECT_FALSE(second.empty());
}

TEST_F(MapStoreTest, ReadOnlyOpenNeverWrites)
{
  TempFolder folder;
  const std::string db = folder / "ro.db";
  saveMapFile(built().state(), db);
  ASSERT_FALSE(hasSideFiles(db));
  const FileState before = FileState::of(db);
  {
    Pipeline p(testParams());
    EXPECT_EQ(loadMapFile(db, true, p), nullptr);
    expectSameMapState(built(), p);
    MapStore store(db, true, testParams().matching);
    EXPECT_TRUE(store.readOnly());
    EXPECT_FALSE(store.empty());
    const auto refusedAsReadOnly = [](const std::string& message) {
      return message.find("read-only") != std::string::npos;
    };
    EXPECT_TRUE(refusedAsReadOnly(errorOf([&] { store.commitFrame(built().changeOf(built_->results.back())); })));
    EXPECT_TRUE(refusedAsReadOnly(errorOf([&] { store.writeAll(built().state()); })));
    EXPECT_TRUE(refusedAsReadOnly(errorOf([&] { store.setLabel(0, "x"); })));
    EXPECT_TRUE(refusedAsReadOnly(errorOf([&] { store.startSession(5, 1.0); })));
    EXPECT_FALSE(hasSideFiles(db));
  }
  EXPECT_TRUE(FileState::of(db) == before);
  EXPECT_FALSE(hasSideFiles(db));
}

/** @brief A file that must be refused, and the words the refusal must use. */
struct Refusal
{
  std::string name;
  std::function<std::string(const TempFolder&, const std::string& good_db)> make;  ///< returns the path
  std::string message;
};

TEST_F(MapStoreTest, RefusalsLeaveFileAndPipelineUntouched)
{
  const std::vector<Refusal> refusals = {
    { "text file",
      [](const TempFolder& f, const std::string&) {
        writeBytes(f / "notes.db", "these are not the maps you are looking for\n");
        return f / "notes.db";
      },
      "not an SQLite database" },
    { "truncated database",
      [](const TempFolder& f, const std::string& good) {
        writeBytes(f / "cut.db", readBytes(good).substr(0, 4096));
        return f / "cut.db";
      },
      "truncated" },
    { "newer schema version",
      [](const TempFolder& f, const std::string& good) {
        fs::copy_file(good, f / "v2.db");
        rawSql(f / "v2.db", "PRAGMA user_version = 2; UPDATE meta SET value = '2' WHERE key = 'schema_version'");
        return f / "v2.db";
      },
      "was written by schema version 2; this build reads version 1" },
    { "another application's database",
      [](const TempFolder& f, const std::string&) { return f / "other.db"; },  // made below
      "not an omni_topo_slam map" },
    { "missing folder", [](const TempFolder& f, const std::string&) { return f / "no_such_folder/map.db"; },
      "does not exist" },
    { "directory", [](const TempFolder& f, const std::string&) { return f.path().string(); }, "directory" },
    { "empty path", [](const TempFolder&, const std::string&) { return std::string(); }, "empty" },
    { "JSON map",
      [](const TempFolder& f, const std::string&) {
        writeMapJson(built().snapshot(), f / "map.json");
        return f / "map.json";
      },
      "JSON map" },
  };

  TempFolder folder;
  const std::string good = folder / "good.db";
  saveMapFile(built().state(), good);
  // "Another application": a real SQLite file with tables of its own.
  {
    sqlite3* handle = nullptr;
    ASSERT_EQ(
        sqlite3_open_v2((folder / "other.db").c_str(), &handle, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr),
        SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(handle, "CREATE TABLE recipes(name TEXT); INSERT INTO recipes VALUES('soup')", nullptr,
                           nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(handle);
  }

  std::unique_ptr<Pipeline> pipeline = copyOfBuilt();
  const auto features_before = pipeline->features();  // the very same shared pointers
  for (const Refusal& refusal : refusals)
  {
    SCOPED_TRACE(refusal.name);
    const std::string path = refusal.make(folder, good);
    const FileState before = FileState::of(path);
    const std::set<std::string> entries_before = folder.entries();

    const std::string load_error = errorOf([&] { loadMapFile(path, false, *pipeline); });
    EXPECT_NE(load_error.find(refusal.message), std::string::npos) << load_error;
    const std::string ro_error = errorOf([&] { loadMapFile(path, true, *pipeline); });
    EXPECT_NE(ro_error.find(refusal.message), std::string::npos) << ro_error;
    if (refusal.name != "JSON map")  // a JSON path is refused by loadMapFile, not by the store
    {
      const std::string open_error = errorOf([&] { MapStore store(path, false, testParams().matching); });
      EXPECT_NE(open_error.find(refusal.message), std::string::npos) << open_error;
    }

    EXPECT_TRUE(FileState::of(path) == before);
    EXPECT_EQ(folder.entries(), entries_before);  // no side file, no folder created
    expectSameSnapshot(built().snapshot(), pipeline->snapshot());
    EXPECT_EQ(pipeline->features(), features_before);
  }
}

// Found while writing fuzz/fuzz_map_store: features stored for a 70000 x 70000 image overflowed
// cv::Size::area() (an int) while the loader compared the rows' sizes: undefined behaviour, and a
// map no pipeline could have made. Such a size is now refused as inconsistent.
TEST_F(MapStoreTest, RefusesFeaturesOfImagesLargerThanAPipelineTakes)
{
  TempFolder folder;
  const std::string path = folder / "huge.db";
  saveMapFile(built().state(), path);
  ASSERT_GE(std::stoi(rawSql(path, "SELECT count(*) FROM features")[0][0]), 2);  // two rows are compared
  rawSql(path, "UPDATE features SET width = 70000, height = 70000");
  Pipeline pipeline(testParams());
  const std::string error = errorOf([&] { loadMapFile(path, true, pipeline); });
  EXPECT_NE(error.find("come from a 70000x70000 image (each side must be 1 to 16384 px)"), std::string::npos) << error;
  EXPECT_EQ(pipeline.map().numFrames(), 0u);
}

// Ids, sessions and counts are 64-bit integers in the file but 32-bit in the map. Narrowed
// without a check, a foreign or damaged file whose values lie 2^32 away from valid ones would wrap
// round to them and load as a plausible map; every such value is refused, naming the column.
TEST_F(MapStoreTest, RefusesStoredIntegersBeyondTheirTypesRange)
{
  const std::string shift = "4294967296";  // 2^32: wraps round to the same 32-bit value
  const std::vector<std::pair<std::string, std::string>> damages = {
    { "UPDATE places SET id = id + " + shift + "; UPDATE frames SET place = place + " + shift +
          "; UPDATE edges SET a = a + " + shift + ", b = b + " + shift + "; UPDATE kept SET place = place + " + shift +
          "; UPDATE sims SET place = place + " + shift,
      "places.id = 4294967296 is out of range" },
    { "UPDATE places SET session = session + " + shift, "places.session = 4294967296 is out of range" },
    { "UPDATE sessions SET id = id - " + shift, "sessions.id = -4294967296 is out of range" },
    { "UPDATE edges SET traversals = traversals + " + shift, "edges.traversals = 429496729" },
    { "UPDATE features SET descriptor_bytes = descriptor_bytes + " + shift, "have the wrong size" },
  };
  TempFolder folder;
  for (std::size_t k = 0; k < damages.size(); ++k)
  {
    SCOPED_TRACE(damages[k].first);
    const std::string path = folder / concat("wide_", k, ".db");
    saveMapFile(built().state(), path);
    rawSql(path, damages[k].first);
    Pipeline pipeline(testParams());
    const std::string error = errorOf([&] { loadMapFile(path, true, pipeline); });
    EXPECT_NE(error.find(damages[k].second), std::string::npos) << error;
    EXPECT_EQ(pipeline.map().numFrames(), 0u);
  }
}

// A full disk mid-run, for real: SQLite's page bound fails writes with SQLITE_FULL, as a full
// file system does. The node's policy (commitFrame, catchUp once a write failed) keeps the
// database a consistent copy of the map's first frames; a save elsewhere holds everything, and so
// does the database once it takes writes again.
TEST_F(MapStoreTest, AFullDiskKeepsWhatWasStoredAndCatchingUpStoresTheRest)
{
  TempFolder folder;
  const std::string full_size_db = folder / "whole.db";
  saveMapFile(built().state(), full_size_db);
  const auto whole_size = static_cast<std::int64_t>(fs::file_size(full_size_db));

  const std::string db = folder / "full.db";
  Pipeline p(testParams());
  std::vector<Step> steps = kStoredSteps;
  steps.insert(steps.end(), kNextSteps.begin(), kNextSteps.end());
  std::size_t first_failure = steps.size();
  std::string error;
  {
    MapStore store(db, false, testParams().matching);
    store.setSizeLimit(whole_size / 2);  // fills up about half way
    bool behind = false;
    for (std::size_t i = 0; i < steps.size(); ++i)
    {
      const FrameResult r = p.process(frameInput(steps[i], static_cast<FrameIndex>(i)));
      ASSERT_TRUE(r.accepted) << r.error;
      try
      {
        if (behind)
          store.catchUp(p.state());
        else
          store.commitFrame(p.changeOf(r));
      }
      catch (const std::runtime_error& e)
      {
        if (!behind)
        {
          first_failure = i;
          error = e.what();
        }
        behind = true;
      }
    }
    ASSERT_TRUE(behind) << "the bound of " << whole_size / 2 << " bytes was never reached";
    ASSERT_GT(first_failure, 0u);
    EXPECT_NE(error.find("the disk is full"), std::string::npos) << error;
    EXPECT_NE(error.find(db), std::string::npos) << error;
    EXPECT_EQ(p.map().numFrames(), steps.size());  // the map went on in memory

    // What the database holds: exactly the frames before the fault, consistent (it loads).
    Pipeline stored(testParams());
    restoreFrom(store, stored);
    ASSERT_EQ(stored.map().numFrames(), first_failure);
    for (std::size_t i = 0; i < first_failure; ++i)
      EXPECT_EQ(stored.map().frames()[i].frame, p.map().frames()[i].frame);

    // A save to another place holds the whole map.
    saveMapFile(p.state(), folder / "elsewhere.db");
    Pipeline saved(testParams());
    loadMapFile(folder / "elsewhere.db", true, saved);
    expectSameMapState(p, saved);

    // Room again: one catch-up stores everything.
    store.setSizeLimit(0);
    store.catchUp(p.state());
  }
  EXPECT_EQ(rawSql(db, "PRAGMA integrity_check"), (std::vector<std::vector<std::string>>{ { "ok" } }));
  Pipeline caught_up(testParams());
  loadMapFile(db, true, caught_up);
  expectSameMapState(p, caught_up);

  // A map reset since the fault: the stored frames are no prefix of it, so it replaces them.
  {
    MapStore store(db, false, testParams().matching);
    p.reset();
    p.process(frameInput({ 2, 0 }, 100));
    store.catchUp(p.state());
  }
  Pipeline after_reset(testParams());
  loadMapFile(db, true, after_reset);
  expectSameMapState(p, after_reset);
}

TEST_F(MapStoreTest, SaveAndLoadThroughBothFormats)
{
  TempFolder folder;
  saveMapFile(built().state(), folder / "map.db");
  EXPECT_FALSE(hasSideFiles(folder / "map.db"));
  Pipeline p(testParams());
  loadMapFile(folder / "map.db", true, p);
  expectSameMapState(built(), p);

  saveMapFile(built().state(), folder / "map.json");
  const MapSnapshot json = readMapJson(folder / "map.json");
  EXPECT_EQ(json.nodes.size(), built().snapshot().nodes.size());
  EXPECT_EQ(json.frames.size(), built().snapshot().frames.size());

  // Saving again replaces the file with the current map (here: an empty one).
  Pipeline empty(testParams());
  saveMapFile(empty.state(), folder / "map.db");
  Pipeline q(testParams());
  loadMapFile(folder / "map.db", true, q);
  EXPECT_EQ(q.map().numFrames(), 0u);
  EXPECT_EQ(folder.entries(), (std::set<std::string>{ "map.db", "map.json" }));
}

TEST_F(MapStoreTest, SaveRefusesUnknownExtensions)
{
  TempFolder folder;
  for (const std::string name : { "map.txt", "map", "map.sqlite" })
  {
    const std::string message = errorOf([&] { saveMapFile(built().state(), folder / name); });
    EXPECT_NE(message.find(".db"), std::string::npos) << message;
    EXPECT_NE(message.find(".json"), std::string::npos) << message;
  }
  EXPECT_TRUE(folder.entries().empty());
}

TEST_F(MapStoreTest, AFailedSaveLeavesTheExistingFileIntact)
{
  TempFolder folder;
  const std::string target = folder / "map.db";
  saveMapFile(built().state(), target);
  const FileState before = FileState::of(target);
  Pipeline other(testParams());  // a different (empty) map

  // A missing folder.
  EXPECT_NE(errorOf([&] { saveMapFile(other.state(), folder / "missing/map.db"); }).find("does not exist"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(folder / "missing"));

  // The disk fills up while the new file is written (file size limit; works for root too).
  {
    struct rlimit old_limit
    {};
    ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old_limit), 0);
    const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
    struct rlimit small = old_limit;
    small.rlim_cur = 64 * 1024;
    ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
    const std::string message = errorOf([&] { saveMapFile(built().state(), target); });
    ::setrlimit(RLIMIT_FSIZE, &old_limit);
    std::signal(SIGXFSZ, old_handler);
    EXPECT_FALSE(message.empty());
  }
  EXPECT_TRUE(FileState::of(target) == before);
  EXPECT_EQ(folder.entries(), std::set<std::string>{ "map.db" });  // the temporary file is gone

  // A target that a store has open for writing (the live database) is not replaced.
  {
    MapStore live(target, false, testParams().matching);
    const std::string message = errorOf([&] { saveMapFile(other.state(), target); });
    EXPECT_NE(message.find("locked"), std::string::npos) << message;
  }
  Pipeline check(testParams());
  loadMapFile(target, true, check);
  expectSameSnapshot(built().snapshot(), check.snapshot());

  // A read-only folder (meaningless for root, who may write anywhere).
  if (::geteuid() != 0)
  {
    const FileState now = FileState::of(target);
    fs::permissions(folder.path(), fs::perms::owner_read | fs::perms::owner_exec);
    const std::string message = errorOf([&] { saveMapFile(other.state(), target); });
    fs::permissions(folder.path(), fs::perms::owner_all);
    EXPECT_NE(message.find("not writable"), std::string::npos) << message;
    EXPECT_TRUE(FileState::of(target) == now);
  }
}

TEST_F(MapStoreTest, SavingOverACrashedWritersDatabaseDropsItsLog)
{
  TempFolder folder;
  const std::string db = folder / "crashed.db";
  runAndKill([&] {
    MapStore store(db, false, testParams().matching);
    store.writeAll(built().state());
    crash();
  });
  ASSERT_TRUE(fs::exists(db + "-wal"));
  Pipeline empty(testParams());
  saveMapFile(empty.state(), db);
  EXPECT_FALSE(hasSideFiles(db));
  // Had the old log survived beside the new file, SQLite would replay the old map into it.
  Pipeline p(testParams());
  loadMapFile(db, true, p);
  EXPECT_EQ(p.map().numFrames(), 0u);
  EXPECT_EQ(p.map().numPlaces(), 0u);
}

TEST_F(MapStoreTest, CommitRejectsAResultThatIsNotThePipelinesLastFrame)
{
  TempFolder folder;
  MapStore store(folder / "stale.db", false, testParams().matching);
  EXPECT_THROW(store.commitFrame(built().changeOf(built_->results.front())), std::invalid_argument);
  EXPECT_TRUE(store.empty());
  // A frame index that is already stored is refused with the reason, leaving the map as it was.
  store.writeAll(built().state());
  const std::string message = errorOf([&] { store.commitFrame(built().changeOf(built_->results.back())); });
  EXPECT_NE(message.find("already stored"), std::string::npos) << message;
  Pipeline p(testParams());
  restoreFrom(store, p);
  expectSameMapState(built(), p);
}

TEST_F(MapStoreTest, WriteAllOfAResetPipelineEmptiesTheDatabase)
{
  TempFolder folder;
  const std::string db = folder / "reset.db";
  MapStore store(db, false, testParams().matching);
  store.writeAll(built().state());
  EXPECT_FALSE(store.empty());
  EXPECT_EQ(store.load().sessions.size(), 2u);
  Pipeline empty(testParams());
  store.writeAll(empty.state());
  EXPECT_TRUE(store.empty());
  const StoredMap stored = store.load();
  EXPECT_TRUE(stored.snapshot.nodes.empty());
  EXPECT_TRUE(stored.features.empty());
  EXPECT_TRUE(stored.sessions.empty());
  EXPECT_NE(errorOf([&] { store.setLabel(0, "gone"); }).find("no place 0"), std::string::npos);
}

TEST_F(MapStoreTest, LoadIntoAPipelineWithAnotherMapReplacesIt)
{
  TempFolder folder;
  const std::string db = folder / "small.db";
  // A one-place map of another pipeline replaces the built map completely.
  Pipeline small(testParams());
  small.process(frameInput({ 2, 0 }, 0));
  saveMapFile(small.state(), db);
  std::unique_ptr<Pipeline> p = copyOfBuilt();
  loadMapFile(db, true, *p);
  expectSameMapState(small, *p);
}

TEST_F(MapStoreTest, APlaceAbsorbedIntoAnEstablishedOneLeavesNoRowsAndItsIdIsNotReused)
{
  // Scene 0 is seen at 100 s (place 0). 40 s later scene 3 opens a place of its own (1), and
  // then a frame made of half of each matches both: place 0 is established (last seen well
  // before place 1 opened), so the frame goes back to it and place 1, a duplicate opened on
  // this visit, is absorbed. The store must follow: no row of place 1, its frames in place 0,
  // and the next new place, after a reload, must not get id 1 again.
  cv::Mat both;
  cv::hconcat(view(0, 0, 7).colRange(0, kWidth / 2), view(3, 0, 8).colRange(kWidth / 2, kWidth), both);
  TempFolder folder;
  const std::string db = folder / "map.db";
  Pipeline pipeline(testParams());
  {
    MapStore store(db, false, testParams().matching);
    const std::vector<FrameInput> inputs = { at(view(0, 0, 1), 100.0, 0), at(view(0, 3, 2), 100.2, 1),
                                             at(view(3, 0, 3), 140.0, 2), at(view(3, 4, 4), 140.2, 3),
                                             at(both, 140.4, 4) };
    FrameResult last;
    for (const FrameInput& in : inputs)
    {
      last = pipeline.process(in);
      ASSERT_TRUE(last.accepted) << last.error;
      store.commitFrame(pipeline.changeOf(last));
    }
    ASSERT_EQ(last.decision.absorbed.size(), 1u) << "similarity " << last.decision.similarity;
    EXPECT_EQ(last.decision.absorbed.front(), std::make_pair(PlaceId{ 1 }, PlaceId{ 0 }));
    EXPECT_EQ(last.decision.place, 0);
  }
  const MapSnapshot snapshot = pipeline.snapshot();
  ASSERT_EQ(snapshot.nodes.size(), 1u);
  for (const FrameRecord& f : snapshot.frames)
    EXPECT_EQ(f.node, 0) << "frame " << f.frame;
  EXPECT_EQ(snapshot.nodes.front().members.size(), 5u);
  EXPECT_EQ(snapshot.next_place_id, 2);

  Pipeline restored(testParams());
  std::unique_ptr<MapStore> store = loadMapFile(db, false, restored);
  ASSERT_NE(store, nullptr);
  expectSameMapState(pipeline, restored);
  EXPECT_EQ(restored.map().nextPlaceId(), 2);
  // A new scene opens place 2, not 1.
  const FrameResult next = restored.process(at(view(4, 0, 9), 141.0, 5));
  ASSERT_TRUE(next.accepted);
  EXPECT_TRUE(next.decision.new_place);
  EXPECT_EQ(next.decision.place, 2);
}

TEST_F(MapStoreTest, AWithdrawnLoopClosureIsStoredAsItsSplitPlaces)
{
  // Scenes 0, 1 and 2 are seen at 100 s (places 0-2, a chain). 40 s later scene 3 opens place 3,
  // two frames of scene 1 close a loop to place 1, and then scene 4 opens place 4 and the route
  // stays there. With loop_audit_time 1 s the closure is withdrawn one second later: its two
  // frames go to a new place (5), the edges 1-3 and 1-4 become 3-5 and 4-5. The store must
  // follow frame by frame: after a reload the map is the same, and the next place is 6.
  Params params = testParams();
  params.map.loop_audit_time = 1.0;
  TempFolder folder;
  const std::string db = folder / "map.db";
  Pipeline pipeline(params);
  std::vector<FrameResult> results;
  {
    MapStore store(db, false, params.matching);
    std::vector<FrameInput> inputs = { at(view(0, 0, 1), 100.0, 0), at(view(0, 3, 2), 100.2, 1),
                                       at(view(1, 0, 3), 100.4, 2), at(view(1, 4, 4), 100.6, 3),
                                       at(view(2, 0, 5), 100.8, 4), at(view(2, 3, 6), 101.0, 5),
                                       at(view(3, 0, 7), 140.0, 6), at(view(1, 2, 8), 140.2, 7),
                                       at(view(1, 5, 9), 140.4, 8) };
    for (int i = 0; i <= 5; ++i)
      inputs.push_back(at(view(4, 2 * i, 10 + static_cast<unsigned>(i)), 140.6 + 0.2 * i, 9 + i));
    // Each frame with a picture of its own; the pictures of the frames the audit holds are
    // given again with every later frame (as MapSession does).
    Thumbnails held;
    for (const FrameInput& in : inputs)
    {
      results.push_back(pipeline.process(in));
      ASSERT_TRUE(results.back().accepted) << results.back().error;
      const std::vector<unsigned char> picture = { 0xff, 0xd8, static_cast<unsigned char>(in.frame) };
      if (pipeline.map().holdsFeatures(in.frame))
        held[in.frame] = picture;
      store.commitFrame(pipeline.changeOf(results.back()), &picture, &held);
    }
    // The split place's representative has its picture, the known place's too.
    for (PlaceId id : { 1, 5 })
    {
      const FrameIndex rep = pipeline.map().place(id)->record.representative;
      const auto stored = store.thumbnail(rep);
      ASSERT_TRUE(stored.has_value()) << "place " << id;
      EXPECT_EQ(stored->back(), static_cast<unsigned char>(rep)) << "place " << id;
    }
  }
  ASSERT_EQ(results[7].decision.place, 1);
  ASSERT_TRUE(results[7].decision.loop_closure);
  ASSERT_EQ(results[9].decision.place, 4);
  for (std::size_t i = 9; i < 14; ++i)
    EXPECT_TRUE(results[i].decision.split.empty()) << "frame " << i;
  const MapDecision& last = results.back().decision;
  ASSERT_EQ(last.split.size(), 1u);
  EXPECT_EQ(last.split.front(), std::make_pair(PlaceId{ 1 }, PlaceId{ 5 }));
  EXPECT_EQ(last.moved, (std::vector<FrameIndex>{ 7, 8 }));
  const MapSnapshot snapshot = pipeline.snapshot();
  EXPECT_EQ(snapshot.findPlace(1)->members, (std::vector<FrameIndex>{ 2, 3 }));
  EXPECT_EQ(snapshot.findPlace(5)->members, (std::vector<FrameIndex>{ 7, 8 }));
  std::set<std::pair<PlaceId, PlaceId>> edges;
  for (const EdgeRecord& e : snapshot.edges)
    edges.insert({ e.a, e.b });
  EXPECT_EQ(edges, (std::set<std::pair<PlaceId, PlaceId>>{ { 0, 1 }, { 1, 2 }, { 2, 3 }, { 3, 5 }, { 4, 5 } }));

  Pipeline restored(params);
  std::unique_ptr<MapStore> store = loadMapFile(db, false, restored);
  ASSERT_NE(store, nullptr);
  expectSameMapState(pipeline, restored);
  EXPECT_EQ(restored.map().nextPlaceId(), 6);
}

}  // namespace
}  // namespace omni_topo_slam
