// The defaults that keep a map (run by defaults.test; the test starts the nodes): a node started
// with no parameter writes its map to $ROS_HOME/omni_topo_slam/map.db, says so, and continues it
// after a restart; new_map sets the old database aside instead of deleting it; a node without a
// database warns that its map is lost at exit.
#include <csignal>
#include <cstdlib>
#include <ctime>
#include <filesystem>

#include <gtest/gtest.h>

#include "../support/raw_sql.h"
#include "omni_topo_slam/ros/map_files.h"
#include "omni_topo_slam/ros/messages.h"
#include "test_support.h"

using namespace omni_topo_slam_test;
using omni_topo_slam::test_support::rawSql;
namespace fs = std::filesystem;

namespace
{
constexpr const char* kImageTopic = "/defaults_test/image";

omni_topo_slam::GetMap::Response getMap(NodeProcess& node)
{
  omni_topo_slam::GetMap srv;
  call(node.service("get_map"), srv);
  return srv.response;
}

int storedFrames(const std::string& db)
{
  const auto rows = rawSql(db, "SELECT COUNT(*) FROM frames");
  return rows.empty() ? -1 : std::stoi(rows.at(0).at(0));
}

/// Files of `dir` whose name starts with `prefix` and ends with `suffix`.
std::vector<std::string> filesLike(const std::string& dir, const std::string& prefix, const std::string& suffix)
{
  std::vector<std::string> out;
  for (const auto& entry : fs::directory_iterator(dir))
  {
    const std::string name = entry.path().filename().string();
    if (name.size() >= prefix.size() + suffix.size() && name.compare(0, prefix.size(), prefix) == 0 &&
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
      out.push_back(entry.path().string());
  }
  return out;
}

void stop(NodeProcess& node, const std::string& log)
{
  node.process().signal(SIGINT);
  EXPECT_EQ(node.process().wait(std::chrono::seconds(30)), 0) << readText(log);
}
}  // namespace

TEST(MapFiles, RosHomeAndTildeAreExpandedAtTheStartOnly)
{
  // The environment of the node processes started below is this process's: put it back after.
  const std::string saved_home = std::getenv("HOME") ? std::getenv("HOME") : "";
  const char* saved_ros_home = std::getenv("ROS_HOME");
  const std::string saved_ros_home_value = saved_ros_home ? saved_ros_home : "";
  ::setenv("ROS_HOME", "/srv/ros_home", 1);
  ::setenv("HOME", "/home/robot", 1);
  using omni_topo_slam_ros::expandPath;
  EXPECT_EQ(expandPath("$ROS_HOME/omni_topo_slam/map.db"), "/srv/ros_home/omni_topo_slam/map.db");
  EXPECT_EQ(expandPath("${ROS_HOME}/x.db"), "/srv/ros_home/x.db");
  EXPECT_EQ(expandPath("~/maps/lab.db"), "/home/robot/maps/lab.db");
  EXPECT_EQ(expandPath("/data/$ROS_HOME/x.db"), "/data/$ROS_HOME/x.db");
  EXPECT_EQ(expandPath("$ROS_HOMEX/x.db"), "$ROS_HOMEX/x.db");
  EXPECT_EQ(expandPath("~robot/x.db"), "~robot/x.db");
  EXPECT_EQ(expandPath(""), "");
  ::unsetenv("ROS_HOME");
  EXPECT_EQ(omni_topo_slam_ros::rosHome(), "/home/robot/.ros");
  ::setenv("HOME", saved_home.c_str(), 1);
  if (saved_ros_home)
    ::setenv("ROS_HOME", saved_ros_home_value.c_str(), 1);
}

TEST(MapFiles, SettingADatabaseAsideRenamesItWithItsSideFilesAndNeverOverwrites)
{
  TempDir dir("set_aside");
  const std::string db = dir.file("map.db");
  const auto write = [](const std::string& path, const std::string& text) { std::ofstream(path) << text; };
  write(db, "first");
  write(db + "-wal", "first log");
  const std::time_t when = 1700000000;  // 2023-11-14 22:13:20 UTC
  const std::string first = omni_topo_slam_ros::setDatabaseAside(db, when);
  EXPECT_EQ(first, dir.file("map-20231114-221320.db"));
  EXPECT_EQ(readText(first), "first");
  EXPECT_EQ(readText(first + "-wal"), "first log");
  EXPECT_FALSE(fs::exists(db));
  EXPECT_FALSE(fs::exists(db + "-wal"));
  // The same second again: a new name, the first one untouched.
  write(db, "second");
  const std::string second = omni_topo_slam_ros::setDatabaseAside(db, when);
  EXPECT_EQ(second, dir.file("map-20231114-221320-1.db"));
  EXPECT_EQ(readText(second), "second");
  EXPECT_EQ(readText(first), "first");
  EXPECT_THROW(omni_topo_slam_ros::setDatabaseAside(db, when), std::runtime_error);  // nothing left to move
}

TEST(Defaults, WithoutParametersTheMapIsKeptUnderRosHomeAndARestartContinuesIt)
{
  TempDir home("ros_home");
  const std::string db = home.file("omni_topo_slam/map.db");
  {
    NodeProcess node("defaults_a", kImageTopic, {}, home.file("a.log"), home.path());
    ASSERT_TRUE(node.waitUntilUp()) << readText(home.file("a.log"));
    ASSERT_EQ(playScenes("/defaults_a", kImageTopic, { 1, 2, 3 }, 0).size(), 3u);
    // ... and returned by get_map.
    const auto map = getMap(node);
    EXPECT_EQ(map.database, db);
    EXPECT_FALSE(map.read_only);
    EXPECT_EQ(map.map.frames_processed, 3);
    stop(node, home.file("a.log"));
  }
  // The path was printed at start (read once the node has exited and flushed its output).
  EXPECT_NE(readText(home.file("a.log")).find("map database '" + db + "'"), std::string::npos)
      << readText(home.file("a.log"));
  ASSERT_TRUE(fs::exists(db));
  EXPECT_EQ(storedFrames(db), 3);
  {
    NodeProcess node("defaults_b", kImageTopic, {}, home.file("b.log"), home.path());
    ASSERT_TRUE(node.waitUntilUp()) << readText(home.file("b.log"));
    const auto map = getMap(node);
    EXPECT_EQ(map.database, db);
    EXPECT_EQ(map.source, db);
    EXPECT_EQ(map.map.frames_processed, 3);
    stop(node, home.file("b.log"));
  }
}

TEST(Defaults, NewMapSetsTheOldDatabaseAsideAndStartsAnEmptyOne)
{
  TempDir home("ros_home");
  const std::string folder = home.file("omni_topo_slam");
  const std::string db = folder + "/map.db";
  {
    NodeProcess node("defaults_old", kImageTopic, {}, home.file("old.log"), home.path());
    ASSERT_TRUE(node.waitUntilUp()) << readText(home.file("old.log"));
    ASSERT_EQ(playScenes("/defaults_old", kImageTopic, { 4, 5 }, 0).size(), 2u);
    stop(node, home.file("old.log"));
  }
  {
    NodeProcess node("defaults_new", kImageTopic, { "new_map:=true" }, home.file("new.log"), home.path());
    ASSERT_TRUE(node.waitUntilUp()) << readText(home.file("new.log"));
    const auto map = getMap(node);
    EXPECT_EQ(map.database, db);
    EXPECT_EQ(map.map.frames_processed, 0);
    EXPECT_TRUE(map.map.places.empty());
    ASSERT_EQ(playScenes("/defaults_new", kImageTopic, { 6 }, 0).size(), 1u);
    stop(node, home.file("new.log"));
  }
  const std::vector<std::string> aside = filesLike(folder, "map-", ".db");
  ASSERT_EQ(aside.size(), 1u);
  EXPECT_EQ(storedFrames(aside.front()), 2);  // the old map, whole
  EXPECT_EQ(storedFrames(db), 1);             // the new one
}

TEST(Defaults, AnEmptyDatabaseParameterWarnsThatTheMapIsLostAtExit)
{
  TempDir home("ros_home");
  {
    NodeProcess node("defaults_memory", kImageTopic, { "database:=" }, home.file("memory.log"), home.path());
    ASSERT_TRUE(node.waitUntilUp()) << readText(home.file("memory.log"));
    EXPECT_EQ(getMap(node).database, "");
    stop(node, home.file("memory.log"));
  }
  const std::string log = readText(home.file("memory.log"));
  EXPECT_NE(log.find("WARN"), std::string::npos) << log;
  EXPECT_NE(log.find("in memory only and lost when the node stops"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(home.file("omni_topo_slam")));
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "defaults_test");
  ros::NodeHandle keep_alive;
  return RUN_ALL_TESTS();
}
