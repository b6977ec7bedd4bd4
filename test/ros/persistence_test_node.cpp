// Persistence and start-up failures of topo_slam_node (run by persistence.test), what only the
// node shows: its processes, signals, topics and services. The test starts the node processes
// itself: a node restarted on its database continues the same map, a killed node loses nothing
// it has published (its queue mid-stream included), SIGTERM closes the database cleanly, a full
// database is reported in the events and the log while ~save_map elsewhere holds the map,
// and unusable databases or parameters stop the node with a message naming the problem, the file
// untouched. The session's own policy (continuing a map, what a kill keeps, a bounded database,
// loops closed across sessions) is test/core/test_session.cpp's.
#include <algorithm>
#include <csignal>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <rosgraph_msgs/Log.h>
#include <sensor_msgs/Image.h>

#include "../support/raw_sql.h"
#include "omni_topo_slam/ros/messages.h"
#include "test_support.h"

using namespace omni_topo_slam_test;
using omni_topo_slam::FrameIndex;
using omni_topo_slam::test_support::rawSql;

namespace
{
constexpr int kFrames = 40;
constexpr const char* kImageTopic = "/persistence/image";

std::vector<sensor_msgs::Image> readImages(const std::string& path)
{
  std::vector<sensor_msgs::Image> images;
  rosbag::Bag bag(path, rosbag::bagmode::Read);
  for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery("/camera/image_raw")))
    images.push_back(*m.instantiate<sensor_msgs::Image>());
  return images;
}

/// Renders a 512x155 synthetic bag `name` into `dir` (its ground truth CSV beside it) and reads its images.
std::vector<sensor_msgs::Image> makeBag(const TempDir& dir, const std::string& name, std::vector<std::string> options)
{
  const std::string bag = dir.file(name);
  options.insert(options.end(), { "--width", "512", "--height", "155", "--out", bag });
  if (runTool("make_synthetic_bag", options) != 0)
    return {};
  return readImages(bag);
}

/// One row of make_synthetic_bag's ground truth CSV (frame,stamp_sec,x,y,yaw,lap): its lap.
struct GroundTruth
{
  int lap = 0;
};

/// The ground truth CSV, indexed by the bag's frame index ({} if a row is malformed).
std::vector<GroundTruth> readGroundTruth(const std::string& path)
{
  std::vector<GroundTruth> rows;
  std::istringstream in(readText(path));
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line))
  {
    std::vector<std::string> cells;
    std::istringstream fields(line);
    for (std::string cell; std::getline(fields, cell, ',');)
      cells.push_back(cell);
    if (cells.size() != 6 || std::stoul(cells[0]) != rows.size())
      return {};
    rows.push_back({ std::stoi(cells[5]) });
  }
  return rows;
}

/// Spins until the node subscribes to `pub` and `events` hears the node's ~place; false after 20 s.
bool connect(const ros::Publisher& pub, const EventLog& events)
{
  return spinUntil([&] { return pub.getNumSubscribers() > 0 && events.publishers() > 0; }, std::chrono::seconds(20));
}

/**
 * Publishes every image without waiting (the node's queue, `queue_size:=100` in the callers,
 * drops nothing) and sends `sig` to the node once half the events have arrived, with frames still
 * waiting or not yet published. Returns the events received, in order; fails the test (empty
 * result) if half never arrived. The caller checks the exit status.
 */
std::vector<omni_topo_slam::PlaceEvent> publishAllAndSignalAtHalf(NodeProcess& node,
                                                                  const std::vector<sensor_msgs::Image>& images,
                                                                  int sig)
{
  const int n = static_cast<int>(images.size());
  ros::NodeHandle nh;
  ros::Publisher pub = nh.advertise<sensor_msgs::Image>(kImageTopic, n);
  EventLog events(nh, node.service("place"));
  if (!connect(pub, events))
  {
    ADD_FAILURE() << "the node did not connect";
    return {};
  }
  const auto half_arrived = [&] { return static_cast<int>(events.events().size()) >= n / 2; };
  // A short pause between images keeps the node's subscriber queue (10) from overflowing.
  for (int i = 0; i < n && !half_arrived(); ++i)
  {
    pub.publish(images[i]);
    spinUntil(half_arrived, std::chrono::milliseconds(10));
  }
  if (!spinUntil(half_arrived, std::chrono::seconds(120)))
  {
    ADD_FAILURE() << "half the events never arrived";
    return {};
  }
  node.process().signal(sig);
  spinUntil([] { return false; }, std::chrono::milliseconds(500));  // events sent just before the signal
  return events.events();
}

/// Publishes images[order[0]], images[order[1]], ... into the node, the k-th numbered first_index + k
/// by the node, and waits for each event (left in `received` if given); false on a timeout.
bool play(NodeProcess& node, const std::vector<sensor_msgs::Image>& images, const std::vector<int>& order,
          FrameIndex first_index, std::vector<omni_topo_slam::PlaceEvent>* received = nullptr)
{
  ros::NodeHandle nh;
  ros::Publisher pub = nh.advertise<sensor_msgs::Image>(kImageTopic, 10);
  EventLog events(nh, node.service("place"));
  if (!connect(pub, events))
    return false;
  for (std::size_t k = 0; k < order.size(); ++k)
  {
    pub.publish(images[order[k]]);
    if (!events.waitFor(first_index + static_cast<FrameIndex>(k), 60.0))
      return false;
  }
  if (received)
    *received = events.events();
  return true;
}

/// The indices first, first + 1, ..., last - 1.
std::vector<int> range(int first, int last)
{
  std::vector<int> out;
  for (int i = first; i < last; ++i)
    out.push_back(i);
  return out;
}

/// Publishes images[first, last) into the node and waits for each event; false on a timeout.
bool play(NodeProcess& node, const std::vector<sensor_msgs::Image>& images, int first, int last, FrameIndex first_index)
{
  return play(node, images, range(first, last), first_index);
}

/// Frame -> place of every frame row of a database.
std::map<FrameIndex, int> storedAssignment(const std::string& db)
{
  std::map<FrameIndex, int> out;
  for (const auto& row : rawSql(db, "SELECT frame, place FROM frames ORDER BY position"))
    out[std::stoll(row.at(0))] = std::stoi(row.at(1));
  return out;
}

bool integrityOk(const std::string& db)
{
  return rawSql(db, "PRAGMA integrity_check") == std::vector<std::vector<std::string>>{ { "ok" } };
}

omni_topo_slam::TopologicalMap getMap(NodeProcess& node)
{
  omni_topo_slam::GetMap srv;
  EXPECT_TRUE(ros::service::call(node.service("get_map"), srv));
  return srv.response.map;
}

std::map<FrameIndex, int> assignment(const omni_topo_slam::TopologicalMap& map)
{
  std::map<FrameIndex, int> out;
  for (const auto& place : map.places)
    for (const auto member : place.members)
      out[member] = place.id;
  return out;
}

void expectSameMap(const omni_topo_slam::TopologicalMap& a, const omni_topo_slam::TopologicalMap& b)
{
  EXPECT_EQ(assignment(a), assignment(b));
  ASSERT_EQ(a.places.size(), b.places.size());
  for (std::size_t k = 0; k < a.places.size(); ++k)
  {
    EXPECT_EQ(a.places[k].representative, b.places[k].representative) << "place " << k;
    EXPECT_NEAR(a.places[k].min_similarity, b.places[k].min_similarity, 1e-9) << "place " << k;
  }
  ASSERT_EQ(a.edges.size(), b.edges.size());
  for (std::size_t k = 0; k < a.edges.size(); ++k)
  {
    EXPECT_EQ(a.edges[k].a, b.edges[k].a);
    EXPECT_EQ(a.edges[k].b, b.edges[k].b);
    EXPECT_EQ(a.edges[k].traversals, b.edges[k].traversals);
  }
}
}  // namespace

TEST(Persistence, ARestartedNodeContinuesItsDatabaseAndAKilledOneLosesNothingPublished)
{
  TempDir dir("persistence_test");
  const std::vector<sensor_msgs::Image> images =
      makeBag(dir, "corridors.bag", { "--world", "corridors", "--laps", "2", "--frames", std::to_string(kFrames) });
  ASSERT_EQ(images.size(), static_cast<std::size_t>(kFrames));
  const std::string db = dir.file("map.db");
  const int half = kFrames / 2;

  // First run: half the frames, then a clean shutdown.
  omni_topo_slam::TopologicalMap first_map;
  {
    NodeProcess node("persist_a", kImageTopic, { "database:=" + db }, dir.file("a.log"));
    ASSERT_TRUE(node.waitUntilUp()) << readText(dir.file("a.log"));
    ASSERT_TRUE(play(node, images, 0, half, 0));
    first_map = getMap(node);
    ASSERT_EQ(first_map.frames_processed, half);
    node.process().signal(SIGINT);
    EXPECT_EQ(node.process().wait(std::chrono::seconds(30)), 0) << readText(dir.file("a.log"));
  }

  // Second run on the same database: the same map, then the rest, numbered after it; then killed.
  omni_topo_slam::TopologicalMap second_map;
  {
    NodeProcess node("persist_b", kImageTopic, { "database:=" + db }, dir.file("b.log"));
    ASSERT_TRUE(node.waitUntilUp()) << readText(dir.file("b.log"));
    expectSameMap(getMap(node), first_map);
    ASSERT_TRUE(play(node, images, half, kFrames, half));
    second_map = getMap(node);
    EXPECT_EQ(second_map.frames_processed, kFrames);
    // The first session's frames keep their places.
    const auto before = assignment(first_map);
    const auto after = assignment(second_map);
    for (const auto& [frame, place] : before)
      EXPECT_EQ(after.at(frame), place) << "frame " << frame;
    node.process().signal(SIGKILL);
    node.process().wait(std::chrono::seconds(10));
  }

  // Third run: every frame whose event was published survived the kill.
  {
    NodeProcess node("persist_c", kImageTopic, { "database:=" + db, "read_only:=true" }, dir.file("c.log"));
    ASSERT_TRUE(node.waitUntilUp()) << readText(dir.file("c.log"));
    expectSameMap(getMap(node), second_map);
    node.process().signal(SIGINT);
    EXPECT_EQ(node.process().wait(std::chrono::seconds(30)), 0);
  }
}

TEST(Persistence, AKillMidStreamLosesAtMostTheFrameInFlight)
{
  TempDir dir("persistence_kill");
  const std::vector<sensor_msgs::Image> images =
      makeBag(dir, "corridors.bag", { "--world", "corridors", "--frames", "60" });
  const int n = static_cast<int>(images.size());
  ASSERT_EQ(n, 60);
  const std::string db = dir.file("map.db");

  // First run: every frame published without waiting (a queue that drops nothing), SIGKILL once
  // half the events have arrived, with frames still waiting in the queue or not yet published.
  std::vector<omni_topo_slam::PlaceEvent> received;
  {
    NodeProcess node("persist_kill", kImageTopic, { "database:=" + db, "queue_size:=100" }, dir.file("kill.log"));
    ASSERT_TRUE(node.waitUntilUp()) << readText(dir.file("kill.log"));
    received = publishAllAndSignalAtHalf(node, images, SIGKILL);
    ASSERT_FALSE(received.empty());
    EXPECT_EQ(node.process().wait(std::chrono::seconds(10)), -1);
  }
  ASSERT_LT(static_cast<int>(received.size()), n) << "the node had processed every frame before the kill";
  for (std::size_t k = 0; k < received.size(); ++k)
  {
    // Numbered in order, nothing dropped: event k is image k.
    ASSERT_EQ(received[k].frame, static_cast<FrameIndex>(k));
    ASSERT_EQ(received[k].header.stamp, images[k].header.stamp) << "an image was lost on the way to frame " << k;
    ASSERT_EQ(received[k].dropped_frames, 0);
  }

  // Restart on the database: every frame whose event arrived is there, in the same place; at most
  // the frame in flight (committed, then killed before its event) is there without an event.
  {
    NodeProcess node("persist_resume", kImageTopic, { "database:=" + db }, dir.file("resume.log"));
    ASSERT_TRUE(node.waitUntilUp()) << readText(dir.file("resume.log"));
    const omni_topo_slam::TopologicalMap restored = getMap(node);
    for (const auto& event : received)
      EXPECT_EQ(placeOfFrame(restored, event.frame), event.place) << "frame " << event.frame;
    const std::vector<FrameIndex> stored = framesOf(restored);
    EXPECT_GE(stored.size(), received.size());
    EXPECT_LE(stored.size(), received.size() + 1);
    for (std::size_t k = 0; k < stored.size(); ++k)
      ASSERT_EQ(stored[k], static_cast<FrameIndex>(k)) << "the database misses a frame";
    ASSERT_EQ(restored.frames_processed, static_cast<std::int64_t>(stored.size()));
    const int next = static_cast<int>(restored.frames_processed);
    ASSERT_TRUE(play(node, images, next, n, next)) << readText(dir.file("resume.log"));
    EXPECT_EQ(getMap(node).frames_processed, n);
    node.process().signal(SIGINT);
    EXPECT_EQ(node.process().wait(std::chrono::seconds(30)), 0) << readText(dir.file("resume.log"));
  }
}

TEST(Persistence, ASigtermMidStreamClosesTheDatabaseCleanlyWithEveryPublishedFrame)
{
  TempDir dir("persistence_term");
  const std::vector<sensor_msgs::Image> images =
      makeBag(dir, "corridors.bag", { "--world", "corridors", "--frames", "60" });
  const int n = static_cast<int>(images.size());
  ASSERT_EQ(n, 60);
  const std::string db = dir.file("map.db");

  // As the kill test: every frame published without waiting, SIGTERM once half the events came.
  std::vector<omni_topo_slam::PlaceEvent> received;
  {
    NodeProcess node("persist_term", kImageTopic, { "database:=" + db, "queue_size:=100" }, dir.file("term.log"));
    ASSERT_TRUE(node.waitUntilUp()) << readText(dir.file("term.log"));
    received = publishAllAndSignalAtHalf(node, images, SIGTERM);
    ASSERT_FALSE(received.empty());
    EXPECT_EQ(node.process().wait(std::chrono::seconds(30)), 0) << readText(dir.file("term.log"));
  }
  ASSERT_LT(static_cast<int>(received.size()), n) << "the node had processed every frame before SIGTERM";

  // A clean close: one self-contained file (the log folded back), intact, holding every frame whose
  // event was published, in its place, and no gap (later frames were discarded, not skipped).
  EXPECT_FALSE(fs::exists(db + "-wal"));
  EXPECT_TRUE(integrityOk(db));
  const std::map<FrameIndex, int> stored = storedAssignment(db);
  for (const auto& event : received)
  {
    ASSERT_TRUE(stored.count(event.frame)) << "frame " << event.frame << " was published but not stored";
    EXPECT_EQ(stored.at(event.frame), event.place) << "frame " << event.frame;
  }
  FrameIndex expected = 0;
  for (const auto& entry : stored)
    ASSERT_EQ(entry.first, expected++) << "the database misses a frame";
  const int kept = static_cast<int>(stored.size());
  ASSERT_LT(kept, n);

  // A restart continues the map with the frames that were not processed.
  {
    NodeProcess node("persist_term_resume", kImageTopic, { "database:=" + db }, dir.file("resume.log"));
    ASSERT_TRUE(node.waitUntilUp()) << readText(dir.file("resume.log"));
    EXPECT_EQ(getMap(node).frames_processed, kept);
    ASSERT_TRUE(play(node, images, kept, n, kept)) << readText(dir.file("resume.log"));
    EXPECT_EQ(getMap(node).frames_processed, n);
    node.process().signal(SIGTERM);
    EXPECT_EQ(node.process().wait(std::chrono::seconds(30)), 0) << readText(dir.file("resume.log"));
  }
  EXPECT_TRUE(integrityOk(db));
  EXPECT_EQ(static_cast<int>(storedAssignment(db).size()), n);
}

TEST(Persistence, AFullDatabaseKeepsTheMapInMemoryReportsItAndASaveElsewhereHoldsIt)
{
  TempDir dir("persistence_full");
  const std::vector<sensor_msgs::Image> images =
      makeBag(dir, "corridors.bag", { "--world", "corridors", "--laps", "2", "--frames", std::to_string(kFrames) });
  ASSERT_EQ(images.size(), static_cast<std::size_t>(kFrames));
  const std::string db = dir.file("map.db");
  const std::string elsewhere = dir.file("elsewhere.db");
  const std::string name = "persist_full";

  // ~database_max_mb bounds the file the way a full disk does (SQLITE_FULL). The 40 frames need
  // about 32 pages of 4 KB: a bound of 19 pages fills up part way (measured: at frame 21).
  std::vector<omni_topo_slam::PlaceEvent> events;
  omni_topo_slam::TopologicalMap map;
  ros::NodeHandle nh;
  RosoutLog rosout(nh);
  {
    NodeProcess node(name, kImageTopic, { "database:=" + db, "database_max_mb:=0.08", "allow_any_path:=true" },
                     dir.file("full.log"));
    ASSERT_TRUE(node.waitUntilUp()) << readText(dir.file("full.log"));
    ASSERT_TRUE(play(node, images, range(0, kFrames), 0, &events)) << readText(dir.file("full.log"));
    ASSERT_EQ(events.size(), static_cast<std::size_t>(kFrames));
    map = getMap(node);
    EXPECT_EQ(map.frames_processed, kFrames);  // every frame mapped in memory

    // The events say from which frame on the database lacks frames, and how many.
    const auto fault = std::find_if(events.begin(), events.end(), [](const auto& e) { return e.unsaved_frames > 0; });
    ASSERT_NE(fault, events.end()) << "the database never filled up: lower database_max_mb";
    const FrameIndex first_unsaved = fault->frame;
    ASSERT_GT(first_unsaved, 0) << "the database filled up at once: raise database_max_mb";
    std::cout << "the database filled up at frame " << first_unsaved << " of " << kFrames << std::endl;
    for (const auto& e : events)
      EXPECT_EQ(e.unsaved_frames, e.frame < first_unsaved ? 0 : e.frame - first_unsaved + 1) << "frame " << e.frame;

    // A clear error naming the database, the frame and the cause.
    EXPECT_TRUE(rosout.waitFor("/" + name, rosgraph_msgs::Log::ERROR,
                               { db, "frame " + std::to_string(first_unsaved) + " is not stored", "disk is full" },
                               10.0))
        << rosout.all();

    // A save to another path holds the whole map in memory.
    omni_topo_slam::SaveMap save;
    save.request.path = elsewhere;
    ASSERT_TRUE(call(node.service("save_map"), save));
    EXPECT_TRUE(save.response.success) << save.response.message;
    node.process().signal(SIGTERM);
    EXPECT_EQ(node.process().wait(std::chrono::seconds(30)), 0) << readText(dir.file("full.log"));

    // The database: intact, with exactly the frames before the fault, in their places.
    EXPECT_TRUE(integrityOk(db));
    std::map<FrameIndex, int> before_fault;
    for (const auto& e : events)
      if (e.frame < first_unsaved)
        before_fault[e.frame] = e.place;
    EXPECT_EQ(storedAssignment(db), before_fault);
  }
  EXPECT_TRUE(integrityOk(elsewhere));
  EXPECT_EQ(storedAssignment(elsewhere), assignment(map));
  // Every place's picture too, those of the places the full database lacks included.
  EXPECT_EQ(
      rawSql(elsewhere, "SELECT COUNT(*) FROM places JOIN thumbnails ON thumbnails.frame = places.representative"),
      rawSql(elsewhere, "SELECT COUNT(*) FROM places"));

  // Both files load as maps: a node continues the database (no bound now) where it stopped.
  const std::size_t stored_frames = storedAssignment(db).size();
  {
    NodeProcess node("persist_full_resume", kImageTopic, { "database:=" + db, "allow_any_path:=true" },
                     dir.file("resume.log"));
    ASSERT_TRUE(node.waitUntilUp()) << readText(dir.file("resume.log"));
    EXPECT_EQ(framesOf(getMap(node)).size(), stored_frames);
    omni_topo_slam::LoadMap load;
    load.request.path = elsewhere;
    load.request.read_only = true;
    ASSERT_TRUE(call(node.service("load_map"), load));
    EXPECT_TRUE(load.response.success) << load.response.message;
    expectSameMap(getMap(node), map);
    node.process().signal(SIGINT);
    EXPECT_EQ(node.process().wait(std::chrono::seconds(30)), 0) << readText(dir.file("resume.log"));
  }
}

TEST(Persistence, MergeMapBringsAnotherRobotsDatabaseInAsANewSession)
{
  // Two robots on the campus: the first 40 frames of lap 0 for the one, of lap 1 for the other.
  TempDir dir("persistence_merge");
  const std::vector<sensor_msgs::Image> images = makeBag(dir, "campus.bag", { "--world", "campus", "--laps", "2" });
  const std::vector<GroundTruth> truth = readGroundTruth(dir.file("campus_groundtruth.csv"));
  ASSERT_EQ(truth.size(), images.size());
  std::vector<int> lap[2];
  for (std::size_t i = 0; i < images.size(); ++i)
    if (truth[i].lap < 2 && lap[truth[i].lap].size() < static_cast<std::size_t>(kFrames))
      lap[truth[i].lap].push_back(static_cast<int>(i));
  ASSERT_EQ(lap[1].size(), static_cast<std::size_t>(kFrames));
  const std::string a_db = dir.file("robot_a.db");
  const std::string b_db = dir.file("robot_b.db");
  {
    NodeProcess node("persist_merge_b", kImageTopic, { "database:=" + b_db }, dir.file("b.log"));
    ASSERT_TRUE(node.waitUntilUp()) << readText(dir.file("b.log"));
    ASSERT_TRUE(play(node, images, lap[1], 0)) << readText(dir.file("b.log"));
    node.process().signal(SIGINT);
    ASSERT_EQ(node.process().wait(std::chrono::seconds(30)), 0) << readText(dir.file("b.log"));
  }
  NodeProcess node("persist_merge_a", kImageTopic, { "database:=" + a_db, "allow_any_path:=true" }, dir.file("a.log"));
  ASSERT_TRUE(node.waitUntilUp()) << readText(dir.file("a.log"));
  ASSERT_TRUE(play(node, images, lap[0], 0)) << readText(dir.file("a.log"));
  const std::size_t places_before = getMap(node).places.size();

  // Something that is not a map database: refused, the map kept.
  const std::string junk = dir.file("junk.db");
  std::ofstream(junk) << "not a map";
  omni_topo_slam::MergeMap bad;
  bad.request.path = junk;
  ASSERT_TRUE(call(node.service("merge_map"), bad));
  EXPECT_FALSE(bad.response.success);
  EXPECT_NE(bad.response.message.find("not an SQLite database"), std::string::npos) << bad.response.message;
  EXPECT_EQ(getMap(node).frames_processed, kFrames);

  omni_topo_slam::MergeMap merge;
  merge.request.path = b_db;
  merge.request.robot = "rover b";
  ASSERT_TRUE(call(node.service("merge_map"), merge));
  ASSERT_TRUE(merge.response.success) << merge.response.message;
  EXPECT_EQ(merge.response.sessions_added, 1);
  EXPECT_GT(merge.response.places_joined, 0) << merge.response.message;  // the same stretch of the campus
  const omni_topo_slam::TopologicalMap map = getMap(node);
  EXPECT_EQ(map.frames_processed, 2 * kFrames);
  EXPECT_EQ(static_cast<std::int32_t>(map.places.size()), merge.response.places);
  EXPECT_GE(map.places.size(), places_before);  // nothing of A is lost
  node.process().signal(SIGINT);
  EXPECT_EQ(node.process().wait(std::chrono::seconds(30)), 0) << readText(dir.file("a.log"));
  EXPECT_EQ(rawSql(a_db, "SELECT id, robot FROM sessions WHERE id <= 1 ORDER BY id"),
            (std::vector<std::vector<std::string>>{ { "0", "robot_a" }, { "1", "rover b" } }));
  EXPECT_EQ(rawSql(a_db, "SELECT COUNT(*) FROM frames"), (std::vector<std::vector<std::string>>{ { "80" } }));
}

TEST(Persistence, AForeignDatabaseStopsTheNodeAndIsNotTouched)
{
  TempDir dir("persistence_foreign");
  const std::string path = dir.file("notes.db");
  const std::string content = "these are my notes, not a map\n";
  {
    std::ofstream out(path);
    out << content;
  }
  Process node("topo_slam_node", { "__name:=persist_foreign", "_database:=" + path }, dir.file("log"));
  EXPECT_EQ(node.wait(std::chrono::seconds(60)), 1);
  const std::string log = readText(dir.file("log"));
  EXPECT_NE(log.find("notes.db"), std::string::npos) << log;
  EXPECT_EQ(readText(path), content);
}

TEST(Persistence, ReadOnlyNeedsAnExistingDatabase)
{
  TempDir dir("persistence_read_only");
  const std::string path = dir.file("absent.db");
  Process node("topo_slam_node", { "__name:=persist_absent", "_database:=" + path, "_read_only:=true" },
               dir.file("log"));
  EXPECT_EQ(node.wait(std::chrono::seconds(60)), 1);
  const std::string log = readText(dir.file("log"));
  EXPECT_NE(log.find("absent.db"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(path));
}

TEST(Persistence, AnInvalidParameterStopsTheNodeNamingItsRange)
{
  TempDir dir("persistence_param");
  Process node("topo_slam_node", { "__name:=persist_param", "_queue_size:=0" }, dir.file("log"));
  EXPECT_EQ(node.wait(std::chrono::seconds(60)), 1);
  const std::string log = readText(dir.file("log"));
  EXPECT_NE(log.find("queue_size"), std::string::npos) << log;
  EXPECT_NE(log.find("[1, 1000]"), std::string::npos) << log;
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "persistence_test");
  ros::NodeHandle keep_alive;
  return RUN_ALL_TESTS();
}
