// Localisation mode (run by localization.test; the test starts the nodes): after ~set_mode
// localization, or when started with ~mode localization on a database, each frame publishes the
// place it is recognised as (or "unknown", -1, below ~map_join_threshold) and nothing is added to the
// map or the database; ~set_mode mapping extends the map again, in a new session.
#include <csignal>

#include <gtest/gtest.h>

#include "../support/raw_sql.h"
#include "omni_topo_slam/ros/messages.h"
#include "test_support.h"

using namespace omni_topo_slam_test;
using omni_topo_slam::test_support::rawSql;

namespace
{
constexpr const char* kImageTopic = "/localization_test/image";
/// Five scenes mapped in a row, and one never mapped.
const std::vector<unsigned> kMapped = { 901, 902, 903, 904, 905 };
constexpr unsigned kUnseen = 977;

void stop(NodeProcess& node, const std::string& log)
{
  node.process().signal(SIGINT);
  EXPECT_EQ(node.process().wait(std::chrono::seconds(30)), 0) << readText(log);
}

omni_topo_slam::GetMap::Response getMap(NodeProcess& node)
{
  omni_topo_slam::GetMap srv;
  call(node.service("get_map"), srv);
  return srv.response;
}

omni_topo_slam::SetMode::Response setMode(NodeProcess& node, const std::string& mode)
{
  omni_topo_slam::SetMode srv;
  srv.request.mode = mode;
  call(node.service("set_mode"), srv);
  return srv.response;
}

int storedFrames(const std::string& db)
{
  const auto rows = rawSql(db, "SELECT COUNT(*) FROM frames");
  return rows.empty() ? -1 : std::stoi(rows.at(0).at(0));
}

/// The place holding frame `frame`, from a map message.
int placeOfFrameIn(const omni_topo_slam::TopologicalMap& map, omni_topo_slam::FrameIndex frame)
{
  return placeOfFrame(map, frame);
}
}  // namespace

TEST(Localization, SwitchedOnItRecognisesFramesAddsNothingAndMappingResumesInANewSession)
{
  TempDir home("ros_home");
  const std::string db = home.file("omni_topo_slam/map.db");
  {
    NodeProcess node("loc_switch", kImageTopic, {}, home.file("switch.log"), home.path());
    ASSERT_TRUE(node.waitUntilUp()) << readText(home.file("switch.log"));
    ASSERT_EQ(playScenes("/loc_switch", kImageTopic, kMapped, 0).size(), kMapped.size());
    const auto mapped = getMap(node);
    ASSERT_EQ(mapped.map.places.size(), kMapped.size());

    const auto switched = setMode(node, "localization");
    ASSERT_TRUE(switched.success) << switched.message;
    EXPECT_EQ(switched.mode, "localization");
    // Scene 2 again, then a scene never mapped.
    const auto events = playScenes("/loc_switch", kImageTopic, { kMapped[2], kUnseen }, 5, 300.0);
    ASSERT_EQ(events.size(), 2u);
    EXPECT_TRUE(events[0].localization);
    EXPECT_EQ(events[0].place, placeOfFrameIn(mapped.map, 2));
    EXPECT_GT(events[0].similarity, 0.5);
    EXPECT_FALSE(events[0].new_place);
    EXPECT_TRUE(events[1].localization);
    EXPECT_EQ(events[1].place, -1) << "an unseen scene is unknown";
    EXPECT_LT(events[1].similarity, 0.12);
    // get_current_place says the same.
    omni_topo_slam::GetCurrentPlace current;
    ASSERT_TRUE(call(node.service("get_current_place"), current));
    EXPECT_FALSE(current.response.success);
    EXPECT_NE(current.response.message.find("unknown"), std::string::npos) << current.response.message;
    // Nothing was added.
    const auto after = getMap(node);
    EXPECT_EQ(after.map.frames_processed, mapped.map.frames_processed);
    EXPECT_EQ(after.map.places.size(), mapped.map.places.size());
    EXPECT_EQ(after.map.edges.size(), mapped.map.edges.size());

    // Mapping again: the unseen scene becomes a place, with no edge from the place mapped last.
    const auto back = setMode(node, "mapping");
    ASSERT_TRUE(back.success) << back.message;
    const auto mapping = playScenes("/loc_switch", kImageTopic, { kUnseen }, 7, 400.0);
    ASSERT_EQ(mapping.size(), 1u);
    EXPECT_FALSE(mapping[0].localization);
    EXPECT_TRUE(mapping[0].new_place);
    const auto extended = getMap(node);
    EXPECT_EQ(extended.map.places.size(), kMapped.size() + 1);
    for (const auto& e : extended.map.edges)
      EXPECT_TRUE(e.a != mapping[0].place && e.b != mapping[0].place) << "edge " << e.a << "-" << e.b;
    EXPECT_FALSE(setMode(node, "explore").success);
    stop(node, home.file("switch.log"));
  }
  // The database holds the mapped frames and the one mapped after, none of the two localised.
  EXPECT_EQ(storedFrames(db), static_cast<int>(kMapped.size()) + 1);
  EXPECT_EQ(rawSql(db, "SELECT COUNT(*) FROM frames WHERE frame IN (5, 6)").at(0).at(0), "0");
}

TEST(Localization, StartedOnADatabaseItNeverWritesIt)
{
  TempDir home("ros_home");
  const std::string db = home.file("omni_topo_slam/map.db");
  {
    NodeProcess node("loc_mapper", kImageTopic, {}, home.file("mapper.log"), home.path());
    ASSERT_TRUE(node.waitUntilUp()) << readText(home.file("mapper.log"));
    ASSERT_EQ(playScenes("/loc_mapper", kImageTopic, kMapped, 0).size(), kMapped.size());
    stop(node, home.file("mapper.log"));
  }
  const std::string before = readText(db);
  ASSERT_FALSE(before.empty());
  {
    NodeProcess node("loc_start", kImageTopic, { "mode:=localization" }, home.file("start.log"), home.path());
    ASSERT_TRUE(node.waitUntilUp()) << readText(home.file("start.log"));
    const auto map = getMap(node);
    EXPECT_EQ(map.map.places.size(), kMapped.size());
    EXPECT_TRUE(map.read_only);
    const auto events = playScenes("/loc_start", kImageTopic, { kMapped[4], kMapped[0], kUnseen }, 5, 500.0);
    ASSERT_EQ(events.size(), 3u);
    EXPECT_EQ(events[0].place, placeOfFrameIn(map.map, 4));
    EXPECT_EQ(events[1].place, placeOfFrameIn(map.map, 0));
    EXPECT_EQ(events[2].place, -1);
    for (const auto& e : events)
      EXPECT_TRUE(e.localization);
    // The place frame and the current place follow the recognition.
    omni_topo_slam::GetCurrentPlace current;
    ASSERT_TRUE(call(node.service("get_current_place"), current));
    EXPECT_FALSE(current.response.success);  // the last one was unknown
    EXPECT_EQ(getMap(node).map.frames_processed, static_cast<int>(kMapped.size()));
    stop(node, home.file("start.log"));
  }
  EXPECT_EQ(readText(db), before) << "the database changed in localisation mode";
  EXPECT_FALSE(std::filesystem::exists(db + "-wal"));
}

TEST(Localization, WithoutADatabaseToLocaliseOnTheNodeStopsNamingTheProblem)
{
  TempDir home("ros_home");
  Process node("topo_slam_node", { "__name:=loc_nothing", "_mode:=localization" }, home.file("nothing.log"),
               { "ROS_HOME=" + home.path() });
  EXPECT_EQ(node.wait(std::chrono::seconds(60)), 1);
  const std::string log = readText(home.file("nothing.log"));
  EXPECT_NE(log.find("localization"), std::string::npos) << log;
  EXPECT_NE(log.find("existing database"), std::string::npos) << log;
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "localization_test");
  ros::NodeHandle keep_alive;
  return RUN_ALL_TESTS();
}
