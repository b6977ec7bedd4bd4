// The tools (run by tools.test): every tool parses one kind of command line (`--opt=value`, typed
// values, no abbreviations) and prints one kind of --help; topo_slam_offline --bag takes poses
// from the bag's tf and draws no progress bar into a file; evaluate_map scores a map database as
// it scores the same map's JSON; query_place reads raw and compressed bags and image files.
#include <cmath>
#include <csignal>
#include <cstdlib>

#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CompressedImage.h>
#include <tf2/utils.h>
#include <opencv2/imgcodecs.hpp>

#include "../support/raw_sql.h"
#include "omni_topo_slam/core/storage/map_json.h"
#include "omni_topo_slam/ros/conversions.h"
#include "omni_topo_slam/ros/messages.h"
#include "test_support.h"

using namespace omni_topo_slam_test;
using omni_topo_slam::test_support::rawSql;

namespace
{
constexpr int kFrames = 40;

/** @brief What a tool wrote and returned. */
struct ToolRun
{
  int status = -1;
  std::string out;
  std::string err;
};

/// Runs `rosrun omni_topo_slam <tool> args...` with stdout and stderr captured in files.
ToolRun runCaptured(const TempDir& dir, const std::string& tool, const std::vector<std::string>& args)
{
  static int n = 0;
  const std::string out = dir.file(tool + "_" + std::to_string(++n) + ".out");
  const std::string err = dir.file(tool + "_" + std::to_string(n) + ".err");
  std::string command = "PATH='" + systemPathFirst() + "' rosrun omni_topo_slam " + tool;
  for (const auto& a : args)
    command += " '" + a + "'";
  command += " > '" + out + "' 2> '" + err + "' < /dev/null";
  const int status = std::system(command.c_str());
  return { WIFEXITED(status) ? WEXITSTATUS(status) : -1, readText(out), readText(err) };
}

/** @brief A small campus bag, made once for the whole test. */
struct Bag
{
  std::unique_ptr<TempDir> dir;
  std::string path;
  std::string gt_csv;
  std::vector<sensor_msgs::Image> images;
  std::vector<nav_msgs::Odometry> odometry;
  std::string error;
};

const Bag& bag()
{
  static Bag b;
  if (b.dir)
    return b;
  b.dir = std::make_unique<TempDir>("tools_test");
  b.path = b.dir->file("campus.bag");
  b.gt_csv = b.dir->file("gt.csv");
  // The `--opt=value` form on purpose.
  const ToolRun made =
      runCaptured(*b.dir, "make_synthetic_bag",
                  { "--world=campus", "--laps=1", "--width=512", "--height=155", "--frames=" + std::to_string(kFrames),
                    "--out=" + b.path, "--gt-csv=" + b.gt_csv });
  if (made.status != 0)
  {
    b.error = "make_synthetic_bag failed: " + made.err;
    return b;
  }
  rosbag::Bag in(b.path, rosbag::bagmode::Read);
  for (const rosbag::MessageInstance& m : rosbag::View(in))
  {
    if (m.getTopic() == "/camera/image_raw")
      b.images.push_back(*m.instantiate<sensor_msgs::Image>());
    else if (m.getTopic() == "/ground_truth/odom")
      b.odometry.push_back(*m.instantiate<nav_msgs::Odometry>());
  }
  if (b.images.size() != static_cast<std::size_t>(kFrames))
    b.error = "the bag holds " + std::to_string(b.images.size()) + " images";
  return b;
}

const nav_msgs::Odometry* odometryAt(double stamp)
{
  for (const auto& o : bag().odometry)
    if (std::abs(o.header.stamp.toSec() - stamp) < 1e-6)
      return &o;
  return nullptr;
}
}  // namespace

TEST(Tools, EveryToolPrintsTheSameHelpAndRefusesABadCommandLineWithExitStatus2)
{
  TempDir dir("tools_help");
  for (const std::string tool : { "topo_slam_offline", "evaluate_map", "make_synthetic_bag", "query_place" })
  {
    const ToolRun help = runCaptured(dir, tool, { "--help" });
    EXPECT_EQ(help.status, 0) << tool << ": " << help.err;
    EXPECT_EQ(help.out.rfind("usage: " + tool + " ", 0), 0u) << help.out;
    EXPECT_NE(help.out.find("\noptions:\n"), std::string::npos) << help.out;
    EXPECT_NE(help.out.find("--help"), std::string::npos) << help.out;
    EXPECT_NE(help.out.find("Exit status: 0"), std::string::npos) << help.out;
    // Unknown options, and abbreviations of known ones, are refused the same way.
    for (const std::string bad : { "--no-such-option", "--he" })
    {
      const ToolRun run = runCaptured(dir, tool, { bad });
      EXPECT_EQ(run.status, 2) << tool << " " << bad;
      EXPECT_NE(run.err.find("(run " + tool + " --help for the usage)"), std::string::npos) << run.err;
    }
  }
  // Integers are integers.
  for (const auto& [tool, option] :
       std::vector<std::pair<std::string, std::string>>{ { "make_synthetic_bag", "--laps=2.5" },
                                                         { "topo_slam_offline", "--max-frames=1e3" },
                                                         { "query_place", "--frame=x" } })
  {
    const ToolRun run = runCaptured(dir, tool, { option });
    EXPECT_EQ(run.status, 2) << tool << " " << option;
    EXPECT_NE(run.err.find(option.substr(0, option.find('='))), std::string::npos) << run.err;
  }
  EXPECT_EQ(runCaptured(dir, "make_synthetic_bag", { "--seed=-1", "--out=" + dir.file("x.bag") }).status, 2);
}

TEST(Tools, TheOfflineMapOfABagTakesItsPosesFromTheBagsTf)
{
  const Bag& b = bag();
  ASSERT_EQ(b.error, "");
  const std::string map = b.dir->file("offline.json");
  const ToolRun run = runCaptured(*b.dir, "topo_slam_offline",
                                  { "--bag=" + b.path, "--map-frame=map", "--base-frame=base_link", "--out-map=" + map,
                                    "--db=" + b.dir->file("offline.db") });
  ASSERT_EQ(run.status, 0) << run.err;
  // stderr is a file here: no progress bar redraws in it.
  EXPECT_EQ(run.err.find('\r'), std::string::npos) << run.err;
  const omni_topo_slam::MapSnapshot snapshot = omni_topo_slam::readMapJson(map);
  ASSERT_EQ(snapshot.frames.size(), static_cast<std::size_t>(kFrames));
  for (const auto& f : snapshot.frames)
  {
    ASSERT_TRUE(f.pose) << "frame " << f.frame << " has no pose";
    const nav_msgs::Odometry* truth = odometryAt(f.stamp);
    ASSERT_NE(truth, nullptr) << "frame " << f.frame;
    EXPECT_NEAR(f.pose->x, truth->pose.pose.position.x, 1e-6) << "frame " << f.frame;
    EXPECT_NEAR(f.pose->y, truth->pose.pose.position.y, 1e-6) << "frame " << f.frame;
    EXPECT_NEAR(std::remainder(f.pose->yaw - tf2::getYaw(truth->pose.pose.orientation), 2 * M_PI), 0.0, 1e-6);
  }
  for (const auto& place : snapshot.nodes)
    EXPECT_TRUE(place.pose) << "place " << place.id;
  // The database holds a picture of every representative, as the node's does.
  const std::string db = b.dir->file("offline.db");
  EXPECT_EQ(rawSql(db, "SELECT COUNT(*) FROM places JOIN thumbnails ON thumbnails.frame = places.representative"),
            rawSql(db, "SELECT COUNT(*) FROM places"));

  // Without the frames: no poses, and a hint that the bag has tf.
  const ToolRun plain =
      runCaptured(*b.dir, "topo_slam_offline", { "--bag", b.path, "--out-map", b.dir->file("plain.json") });
  ASSERT_EQ(plain.status, 0) << plain.err;
  EXPECT_NE(plain.err.find("give --map-frame and --base-frame"), std::string::npos) << plain.err;
  for (const auto& f : omni_topo_slam::readMapJson(b.dir->file("plain.json")).frames)
    EXPECT_FALSE(f.pose);
}

TEST(Tools, EvaluateMapScoresADatabaseAsItScoresTheSameMapsJson)
{
  const Bag& b = bag();
  ASSERT_EQ(b.error, "");
  const ToolRun offline =
      runCaptured(*b.dir, "topo_slam_offline",
                  { "--bag=" + b.path, "--out-map=" + b.dir->file("eval.json"), "--db=" + b.dir->file("eval.db") });
  ASSERT_EQ(offline.status, 0) << offline.err;
  const ToolRun from_json = runCaptured(
      *b.dir, "evaluate_map",
      { "--map=" + b.dir->file("eval.json"), "--gt=" + b.gt_csv, "--out=" + b.dir->file("from_json.json") });
  ASSERT_EQ(from_json.status, 0) << from_json.err;
  const ToolRun from_db =
      runCaptured(*b.dir, "evaluate_map",
                  { "--map=" + b.dir->file("eval.db"), "--gt=" + b.gt_csv, "--out=" + b.dir->file("from_db.json") });
  ASSERT_EQ(from_db.status, 0) << from_db.err;
  const std::string metrics = readText(b.dir->file("from_json.json"));
  EXPECT_NE(metrics.find("revisit_precision"), std::string::npos) << metrics;
  EXPECT_EQ(readText(b.dir->file("from_db.json")), metrics);
}

TEST(Tools, QueryPlaceReadsRawAndCompressedBagsAndImageFiles)
{
  const Bag& b = bag();
  ASSERT_EQ(b.error, "");
  const std::string topic = "/tools_test/image";
  NodeProcess node("tools_slam", topic, { "database:=" }, b.dir->file("node.log"));
  ASSERT_TRUE(node.waitUntilUp()) << readText(b.dir->file("node.log"));
  {
    ros::NodeHandle nh;
    ros::Publisher pub = nh.advertise<sensor_msgs::Image>(topic, 10);
    EventLog events(nh, node.service("place"));
    ASSERT_TRUE(
        spinUntil([&] { return pub.getNumSubscribers() > 0 && events.publishers() > 0; }, std::chrono::seconds(20)));
    for (int i = 0; i < kFrames; ++i)
    {
      pub.publish(b.images[i]);
      ASSERT_TRUE(events.waitFor(i, 60.0)) << "frame " << i;
    }
  }
  constexpr int kQueried = 25;
  // What the node answers for that image, asked directly.
  omni_topo_slam::QueryPlace direct;
  direct.request.image = b.images[kQueried];
  direct.request.max_results = 3;
  ASSERT_TRUE(call(node.service("query_place"), direct));
  ASSERT_TRUE(direct.response.success) << direct.response.message;
  ASSERT_FALSE(direct.response.ranked.empty());
  ASSERT_GT(direct.response.ranked[0].similarity, 0.0);
  std::ostringstream expected;
  expected << "  place " << std::setw(4) << direct.response.ranked[0].place << "  similarity " << std::fixed
           << std::setprecision(3) << direct.response.ranked[0].similarity;

  // The same image in a compressed bag (PNG: lossless) and in a file.
  const std::string compressed_bag = b.dir->file("compressed.bag");
  {
    rosbag::Bag out(compressed_bag, rosbag::bagmode::Write);
    for (int i = 0; i <= kQueried; ++i)
    {
      sensor_msgs::CompressedImage c;
      c.header = b.images[i].header;
      c.format = "bgr8; png compressed bgr8";
      cv::imencode(".png", omni_topo_slam_ros::imageToCv(b.images[i]).image, c.data);
      out.write("/camera/image_raw/compressed", c.header.stamp, c);
    }
  }
  const std::string file = b.dir->file("frame.png");
  cv::imwrite(file, omni_topo_slam_ros::imageToCv(b.images[kQueried]).image);

  const std::string node_arg = "--node=/tools_slam";
  for (const std::vector<std::string>& args :
       { std::vector<std::string>{ "--bag=" + b.path, "--frame=" + std::to_string(kQueried), node_arg,
                                   "--max-results=3" },
         std::vector<std::string>{ "--bag=" + compressed_bag, "--topic=/camera/image_raw/compressed",
                                   "--frame=" + std::to_string(kQueried), node_arg, "--max-results=3" },
         std::vector<std::string>{ "--image=" + file, node_arg, "--max-results=3" } })
  {
    const ToolRun run = runCaptured(*b.dir, "query_place", args);
    EXPECT_EQ(run.status, 0) << args[0] << ": " << run.err;
    EXPECT_NE(run.out.find(expected.str()), std::string::npos) << args[0] << ":\n"
                                                               << run.out << "expected\n"
                                                               << expected.str();
  }
  // A frame the bag does not have: a runtime error naming it.
  const ToolRun missing = runCaptured(*b.dir, "query_place", { "--bag=" + b.path, "--frame=999", node_arg });
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.err.find("no image 999"), std::string::npos) << missing.err;
  node.process().signal(SIGINT);
  EXPECT_EQ(node.process().wait(std::chrono::seconds(30)), 0);
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "tools_test");
  ros::NodeHandle keep_alive;
  return RUN_ALL_TESTS();
}
