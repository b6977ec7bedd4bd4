// /diagnostics that warn (run by diagnostics.test; the test starts the nodes): frames dropped
// from a full queue, a backlog, an input slower than ~diagnostics_min_rate_hz and frames processed
// long after their stamp each turn the status WARN with a message naming the cause; the status
// reports the database's size on disk and the node's resident memory.
#include <csignal>
#include <filesystem>

#include <gtest/gtest.h>

#include "omni_topo_slam/ros/messages.h"
#include "test_support.h"

using namespace omni_topo_slam_test;
using diagnostic_msgs::DiagnosticStatus;

namespace
{
void stop(NodeProcess& node, const std::string& log)
{
  node.process().signal(SIGINT);
  EXPECT_EQ(node.process().wait(std::chrono::seconds(30)), 0) << readText(log);
}

/// Spins for `seconds` (lets diagnostics and events arrive).
void pause(double seconds)
{
  spinUntil([] { return false; }, std::chrono::duration<double>(seconds));
}
}  // namespace

TEST(Diagnostics, FramesDroppedFromAFullQueueWarn)
{
  TempDir dir("diagnostics_drops");
  const std::string topic = "/diagnostics_test/burst";
  ros::NodeHandle nh;
  DiagnosticsLog diagnostics(nh);
  NodeProcess node("diag_drops", topic, { "database:=", "queue_size:=2" }, dir.file("drops.log"));
  ASSERT_TRUE(node.waitUntilUp()) << readText(dir.file("drops.log"));
  ros::Publisher pub = nh.advertise<sensor_msgs::Image>(topic, 100);
  ASSERT_TRUE(spinUntil([&] { return pub.getNumSubscribers() > 0; }, std::chrono::seconds(20)));
  // A burst of large frames, far faster than the pipeline (about 100 ms each at this size).
  std_msgs::Header header;
  for (int i = 0; i < 12; ++i)
  {
    header.stamp = ros::Time::now();
    pub.publish(omni_topo_slam_ros::imageFromCv(texturedImage(1024, 309, 200 + i), header));
  }
  EXPECT_TRUE(diagnostics.waitFor("diag_drops", DiagnosticStatus::WARN,
                                  { "frames dropped since the last update (queue full)", "~max_rate_hz" }, 30.0))
      << diagnostics.all();
  const DiagnosticStatus* last = diagnostics.last("diag_drops");
  ASSERT_NE(last, nullptr);
  EXPECT_GT(std::stoi(valuesOf(*last)["frames dropped (queue full)"]), 0);
  stop(node, dir.file("drops.log"));
}

TEST(Diagnostics, ABacklogWarnsWhileFramesWait)
{
  TempDir dir("diagnostics_backlog");
  const std::string topic = "/diagnostics_test/backlog";
  ros::NodeHandle nh;
  DiagnosticsLog diagnostics(nh);
  // A large queue: nothing is dropped, frames wait.
  NodeProcess node("diag_backlog", topic, { "database:=", "queue_size:=4" }, dir.file("backlog.log"));
  ASSERT_TRUE(node.waitUntilUp()) << readText(dir.file("backlog.log"));
  ros::Publisher pub = nh.advertise<sensor_msgs::Image>(topic, 100);
  ASSERT_TRUE(spinUntil([&] { return pub.getNumSubscribers() > 0; }, std::chrono::seconds(20)));
  std_msgs::Header header;
  bool seen = false;
  // Keep the queue filled until a diagnostics update catches it (at most 20 s).
  for (int round = 0; round < 20 && !seen; ++round)
  {
    for (int i = 0; i < 4; ++i)
    {
      header.stamp = ros::Time::now();
      pub.publish(omni_topo_slam_ros::imageFromCv(texturedImage(1024, 309, 300 + 4 * round + i), header));
    }
    seen = diagnostics.waitFor("diag_backlog", DiagnosticStatus::WARN, { "backlog:", "queue places taken" }, 1.0);
  }
  EXPECT_TRUE(seen) << diagnostics.all();
  stop(node, dir.file("backlog.log"));
}

TEST(Diagnostics, ASlowInputAndStaleFramesWarnNamingTheirBounds)
{
  TempDir dir("diagnostics_rate");
  const std::string topic = "/diagnostics_test/slow";
  ros::NodeHandle nh;
  DiagnosticsLog diagnostics(nh);
  NodeProcess node("diag_slow", topic, { "database:=", "diagnostics_min_rate_hz:=20", "diagnostics_max_delay:=2" },
                   dir.file("slow.log"));
  ASSERT_TRUE(node.waitUntilUp()) << readText(dir.file("slow.log"));
  ros::Publisher pub = nh.advertise<sensor_msgs::Image>(topic, 10);
  ASSERT_TRUE(spinUntil([&] { return pub.getNumSubscribers() > 0; }, std::chrono::seconds(20)));
  // About 2 images per second, each stamped 30 s ago: far below 20 Hz, far beyond 2 s of delay.
  std_msgs::Header header;
  bool rate_seen = false;
  bool delay_seen = false;
  for (int i = 0; i < 16 && !(rate_seen && delay_seen); ++i)
  {
    header.stamp = ros::Time::now() - ros::Duration(30.0);
    pub.publish(omni_topo_slam_ros::imageFromCv(texturedImage(256, 78, 400 + i), header));
    pause(0.5);
    rate_seen = rate_seen || diagnostics.waitFor("diag_slow", DiagnosticStatus::WARN,
                                                 { "input rate too low", "diagnostics_min_rate_hz 20" }, 0.0);
    delay_seen = delay_seen || diagnostics.waitFor("diag_slow", DiagnosticStatus::WARN,
                                                   { "frame stamps", "diagnostics_max_delay 2 s", "lags" }, 0.0);
  }
  EXPECT_TRUE(rate_seen) << diagnostics.all();
  EXPECT_TRUE(delay_seen) << diagnostics.all();
  stop(node, dir.file("slow.log"));
}

TEST(Diagnostics, TheDatabaseSizeOnDiskAndTheResidentMemoryAreReported)
{
  TempDir dir("diagnostics_sizes");
  const std::string topic = "/diagnostics_test/sizes";
  const std::string db = dir.file("map.db");
  ros::NodeHandle nh;
  DiagnosticsLog diagnostics(nh);
  NodeProcess node("diag_sizes", topic, { "database:=" + db }, dir.file("sizes.log"));
  ASSERT_TRUE(node.waitUntilUp()) << readText(dir.file("sizes.log"));
  ASSERT_EQ(playScenes("/diag_sizes", topic, { 500, 501, 502 }, 0).size(), 3u);
  // A status issued after the last frame was committed.
  pause(2.5);
  const DiagnosticStatus* last = diagnostics.last("diag_sizes");
  ASSERT_NE(last, nullptr);
  auto values = valuesOf(*last);
  std::error_code ec;
  double bytes = static_cast<double>(std::filesystem::file_size(db, ec));
  if (std::filesystem::exists(db + "-wal"))
    bytes += static_cast<double>(std::filesystem::file_size(db + "-wal", ec));
  ASSERT_GT(bytes, 0.0);
  EXPECT_NEAR(std::stod(values["database size [MB]"]), bytes / 1e6, 0.0011) << values["database size [MB]"];
  // A node with OpenCV and a map in memory holds tens of MB.
  EXPECT_GT(std::stod(values["resident memory [MB]"]), 10.0);
  EXPECT_LT(std::stod(values["resident memory [MB]"]), 4000.0);
  stop(node, dir.file("sizes.log"));
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "diagnostics_test");
  ros::NodeHandle keep_alive;
  return RUN_ALL_TESTS();
}
