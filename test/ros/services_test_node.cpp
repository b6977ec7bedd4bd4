// Services that cannot be turned against the robot (run by services.test; the test starts the
// nodes): ~save_map and ~load_map stay inside ~map_folder (relative paths are taken in it; `..`
// and symbolic links do not lead out) unless ~allow_any_path; labels are one bounded line; a map
// loaded read-only, or a read-only database, is never overwritten by ~save_map.
#include <csignal>
#include <filesystem>

#include <gtest/gtest.h>

#include "omni_topo_slam/ros/map_files.h"
#include "omni_topo_slam/ros/messages.h"
#include "test_support.h"

using namespace omni_topo_slam_test;
namespace fs = std::filesystem;

namespace
{
constexpr const char* kImageTopic = "/services_test/image";

void stop(NodeProcess& node, const std::string& log)
{
  node.process().signal(SIGINT);
  EXPECT_EQ(node.process().wait(std::chrono::seconds(30)), 0) << readText(log);
}

omni_topo_slam::SaveMap::Response save(NodeProcess& node, const std::string& path)
{
  omni_topo_slam::SaveMap srv;
  srv.request.path = path;
  call(node.service("save_map"), srv);
  return srv.response;
}

omni_topo_slam::LoadMap::Response load(NodeProcess& node, const std::string& path, bool read_only)
{
  omni_topo_slam::LoadMap srv;
  srv.request.path = path;
  srv.request.read_only = read_only;
  call(node.service("load_map"), srv);
  return srv.response;
}

omni_topo_slam::GetMap::Response getMap(NodeProcess& node)
{
  omni_topo_slam::GetMap srv;
  call(node.service("get_map"), srv);
  return srv.response;
}
}  // namespace

TEST(MapPaths, RelativePathsAreTakenInTheFolderAndNothingLeadsOut)
{
  TempDir dir("map_paths");
  const std::string folder = dir.file("maps");
  fs::create_directories(folder);
  fs::create_directories(dir.file("elsewhere"));
  fs::create_directory_symlink(dir.file("elsewhere"), folder + "/link");
  std::string problem;
  using omni_topo_slam_ros::resolveMapPath;
  EXPECT_EQ(resolveMapPath("lab.db", folder, false, problem), folder + "/lab.db");
  EXPECT_EQ(problem, "");
  EXPECT_EQ(resolveMapPath(folder + "/sub/../lab.json", folder, false, problem), folder + "/lab.json");
  for (const std::string& bad : { std::string("../lab.db"), dir.file("lab.db"), std::string("/etc/passwd"),
                                  std::string("link/lab.db"), folder, std::string("") })
  {
    EXPECT_EQ(resolveMapPath(bad, folder, false, problem), "") << bad;
    EXPECT_FALSE(problem.empty()) << bad;
  }
  resolveMapPath("../lab.db", folder, false, problem);
  EXPECT_NE(problem.find("~allow_any_path"), std::string::npos) << problem;
  // With allow_any: any path, still resolved.
  EXPECT_EQ(resolveMapPath(dir.file("lab.db"), folder, true, problem), dir.file("lab.db"));
  EXPECT_EQ(resolveMapPath("link/lab.db", folder, true, problem), dir.file("elsewhere/lab.db"));
}

TEST(MapPaths, LabelsAreOneBoundedLine)
{
  using omni_topo_slam_ros::kMaxLabelBytes;
  using omni_topo_slam_ros::labelProblem;
  EXPECT_EQ(labelProblem(""), "");
  EXPECT_EQ(labelProblem("kitchen, 2nd floor"), "");
  EXPECT_EQ(labelProblem("cuisine \xC3\xA9tage"), "");  // UTF-8 is fine
  EXPECT_EQ(labelProblem(std::string(kMaxLabelBytes, 'a')), "");
  EXPECT_NE(labelProblem(std::string(kMaxLabelBytes + 1, 'a')), "");
  EXPECT_NE(labelProblem("two\nlines"), "");
  EXPECT_NE(labelProblem(std::string("nul\0byte", 8)), "");
}

TEST(Services, SaveAndLoadStayInTheMapFolder)
{
  TempDir home("ros_home");
  const std::string folder = home.file("omni_topo_slam");
  TempDir outside("outside");
  NodeProcess node("services_folder", kImageTopic, { "database:=" }, home.file("folder.log"), home.path());
  ASSERT_TRUE(node.waitUntilUp()) << readText(home.file("folder.log"));
  ASSERT_EQ(playScenes("/services_folder", kImageTopic, { 700, 701 }, 0).size(), 2u);

  // A file name lands in the map folder (created for it).
  auto saved = save(node, "copy.db");
  EXPECT_TRUE(saved.success) << saved.message;
  EXPECT_TRUE(fs::exists(folder + "/copy.db"));
  // Out of it: refused, nothing written.
  for (const std::string& path : { outside.file("x.json"), std::string("../x.json"), std::string("/etc/x.json") })
  {
    saved = save(node, path);
    EXPECT_FALSE(saved.success) << path;
    EXPECT_NE(saved.message.find("outside the map folder"), std::string::npos) << saved.message;
  }
  EXPECT_FALSE(fs::exists(outside.file("x.json")));
  EXPECT_FALSE(fs::exists(home.file("x.json")));
  fs::copy_file(folder + "/copy.db", outside.file("other.db"));
  const auto loaded = load(node, outside.file("other.db"), true);
  EXPECT_FALSE(loaded.success);
  EXPECT_NE(loaded.message.find("outside the map folder"), std::string::npos) << loaded.message;
  // A file name loads from the folder.
  EXPECT_TRUE(load(node, "copy.db", true).success);
  stop(node, home.file("folder.log"));
}

TEST(Services, AllowAnyPathOpensEveryPath)
{
  TempDir home("ros_home");
  TempDir outside("outside");
  NodeProcess node("services_any", kImageTopic, { "database:=", "allow_any_path:=true" }, home.file("any.log"),
                   home.path());
  ASSERT_TRUE(node.waitUntilUp()) << readText(home.file("any.log"));
  ASSERT_EQ(playScenes("/services_any", kImageTopic, { 710 }, 0).size(), 1u);
  const auto saved = save(node, outside.file("anywhere.json"));
  EXPECT_TRUE(saved.success) << saved.message;
  EXPECT_TRUE(fs::exists(outside.file("anywhere.json")));
  stop(node, home.file("any.log"));
}

TEST(Services, LabelsOverTheBoundOrWithControlCharactersAreRefusedAndChangeNothing)
{
  TempDir home("ros_home");
  NodeProcess node("services_labels", kImageTopic, {}, home.file("labels.log"), home.path());
  ASSERT_TRUE(node.waitUntilUp()) << readText(home.file("labels.log"));
  ASSERT_EQ(playScenes("/services_labels", kImageTopic, { 720 }, 0).size(), 1u);
  omni_topo_slam::SetLabel label;
  label.request.place = 0;
  label.request.label = "hall";
  ASSERT_TRUE(call(node.service("set_label"), label));
  ASSERT_TRUE(label.response.success) << label.response.message;
  for (const std::string& bad : { std::string(omni_topo_slam_ros::kMaxLabelBytes + 1, 'x'), std::string("a\nb") })
  {
    label.request.label = bad;
    ASSERT_TRUE(call(node.service("set_label"), label));
    EXPECT_FALSE(label.response.success);
    EXPECT_NE(label.response.message.find("nothing changed"), std::string::npos) << label.response.message;
  }
  EXPECT_EQ(getMap(node).map.places.at(0).label, "hall");
  stop(node, home.file("labels.log"));
}

TEST(Services, AMapLoadedReadOnlyIsNeverOverwritten)
{
  TempDir home("ros_home");
  const std::string folder = home.file("omni_topo_slam");
  {
    NodeProcess node("services_ro", kImageTopic, { "database:=" }, home.file("ro.log"), home.path());
    ASSERT_TRUE(node.waitUntilUp()) << readText(home.file("ro.log"));
    ASSERT_EQ(playScenes("/services_ro", kImageTopic, { 730, 731 }, 0).size(), 2u);
    ASSERT_TRUE(save(node, "survey.db").success);
    const std::string before = readText(folder + "/survey.db");
    ASSERT_TRUE(load(node, "survey.db", true).success);
    const auto map = getMap(node);
    EXPECT_TRUE(map.read_only);
    EXPECT_EQ(map.source, folder + "/survey.db");
    // The same file, by another name too: refused, the file as it was.
    for (const std::string& path : { std::string("survey.db"), folder + "/./survey.db" })
    {
      const auto saved = save(node, path);
      EXPECT_FALSE(saved.success) << path;
      EXPECT_NE(saved.message.find("loaded read-only"), std::string::npos) << saved.message;
    }
    EXPECT_EQ(readText(folder + "/survey.db"), before);
    // Even after another map replaced it in memory.
    ASSERT_TRUE(save(node, "other.db").success);
    ASSERT_TRUE(load(node, "other.db", false).success);
    EXPECT_FALSE(save(node, "survey.db").success);
    EXPECT_EQ(readText(folder + "/survey.db"), before);
    stop(node, home.file("ro.log"));
  }
  // A read-only database: never written, nor saved over.
  {
    const std::string db = folder + "/survey.db";
    NodeProcess node("services_ro_db", kImageTopic, { "database:=" + db, "read_only:=true" }, home.file("ro_db.log"),
                     home.path());
    ASSERT_TRUE(node.waitUntilUp()) << readText(home.file("ro_db.log"));
    const std::string before = readText(db);
    const auto saved = save(node, "survey.db");
    EXPECT_FALSE(saved.success);
    EXPECT_NE(saved.message.find("read-only"), std::string::npos) << saved.message;
    EXPECT_TRUE(getMap(node).read_only);
    stop(node, home.file("ro_db.log"));
    EXPECT_EQ(readText(db), before);
  }
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "services_test");
  ros::NodeHandle keep_alive;
  return RUN_ALL_TESTS();
}
