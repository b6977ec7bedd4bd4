// Persistence and start-up failures of topo_slam_node (run by persistence.test). The test starts
// the node processes itself: a node restarted on its database continues the same map, a killed
// node loses nothing it has published, and unusable databases or parameters stop the node with a
// message naming the problem, the file untouched.
#include <csignal>
#include <map>
#include <memory>

#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/Image.h>

#include "omni_topo_slam/ros/messages.h"
#include "test_support.h"

using namespace omni_topo_slam_test;
using omni_topo_slam::FrameIndex;

namespace
{
constexpr int kFrames = 40;
constexpr const char* kImageTopic = "/persistence/image";

/** @brief A topo_slam_node process named `name` reading kImageTopic. */
class NodeProcess
{
public:
  NodeProcess(const std::string& name, const std::vector<std::string>& params, const std::string& log_file)
    : name_(name)
  {
    std::vector<std::string> args = { "__name:=" + name, "image:=" + std::string(kImageTopic) };
    for (const auto& p : params)
      args.push_back("_" + p);
    process_ = std::make_unique<Process>("topo_slam_node", args, log_file);
  }
  std::string service(const std::string& s) const { return "/" + name_ + "/" + s; }
  bool waitUntilUp() { return ros::service::waitForService(service("get_map"), ros::Duration(60)); }
  Process& process() { return *process_; }

private:
  std::string name_;
  std::unique_ptr<Process> process_;
};

std::vector<sensor_msgs::Image> readImages(const std::string& path)
{
  std::vector<sensor_msgs::Image> images;
  rosbag::Bag bag(path, rosbag::bagmode::Read);
  for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery("/camera/image_raw")))
    images.push_back(*m.instantiate<sensor_msgs::Image>());
  return images;
}

/// Publishes images[first, last) into the node and waits for each event; false on a timeout.
bool play(NodeProcess& node, const std::vector<sensor_msgs::Image>& images, int first, int last, FrameIndex first_index)
{
  ros::NodeHandle nh;
  ros::Publisher pub = nh.advertise<sensor_msgs::Image>(kImageTopic, 10);
  EventLog events(nh, node.service("place"));
  if (!spinUntil([&] { return pub.getNumSubscribers() > 0 && events.publishers() > 0; }, std::chrono::seconds(20)))
    return false;
  for (int i = first; i < last; ++i)
  {
    pub.publish(images[i]);
    if (!events.waitFor(first_index + (i - first), 60.0))
      return false;
  }
  return true;
}

omni_topo_slam::TopologicalMapMsg getMap(NodeProcess& node)
{
  omni_topo_slam::GetMap srv;
  EXPECT_TRUE(ros::service::call(node.service("get_map"), srv));
  return srv.response.map;
}

std::map<FrameIndex, int> assignment(const omni_topo_slam::TopologicalMapMsg& map)
{
  std::map<FrameIndex, int> out;
  for (const auto& place : map.places)
    for (const auto member : place.members)
      out[member] = place.id;
  return out;
}

void expectSameMap(const omni_topo_slam::TopologicalMapMsg& a, const omni_topo_slam::TopologicalMapMsg& b)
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
  const std::string bag = dir.file("corridors.bag");
  ASSERT_EQ(runTool("make_synthetic_bag", { "--world", "corridors", "--laps", "2", "--width", "512", "--height", "155",
                                            "--frames", std::to_string(kFrames), "--out", bag }),
            0);
  const std::vector<sensor_msgs::Image> images = readImages(bag);
  ASSERT_EQ(images.size(), static_cast<std::size_t>(kFrames));
  const std::string db = dir.file("map.db");
  const int half = kFrames / 2;

  // First run: half the frames, then a clean shutdown.
  omni_topo_slam::TopologicalMapMsg first_map;
  {
    NodeProcess node("persist_a", { "database:=" + db }, dir.file("a.log"));
    ASSERT_TRUE(node.waitUntilUp()) << readText(dir.file("a.log"));
    ASSERT_TRUE(play(node, images, 0, half, 0));
    first_map = getMap(node);
    ASSERT_EQ(first_map.frames_processed, half);
    node.process().signal(SIGINT);
    EXPECT_EQ(node.process().wait(std::chrono::seconds(30)), 0) << readText(dir.file("a.log"));
  }

  // Second run on the same database: the same map, then the rest, numbered after it; then killed.
  omni_topo_slam::TopologicalMapMsg second_map;
  {
    NodeProcess node("persist_b", { "database:=" + db }, dir.file("b.log"));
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
    NodeProcess node("persist_c", { "database:=" + db, "read_only:=true" }, dir.file("c.log"));
    ASSERT_TRUE(node.waitUntilUp()) << readText(dir.file("c.log"));
    expectSameMap(getMap(node), second_map);
    node.process().signal(SIGINT);
    EXPECT_EQ(node.process().wait(std::chrono::seconds(30)), 0);
  }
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
