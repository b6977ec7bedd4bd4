// End-to-end test of topo_slam_node (run by topo_slam.test): a synthetic bag from
// make_synthetic_bag is published frame by frame (with its tf), waiting for each PlaceEvent, and
// the node's topics and services are checked against the events, the bag's ground truth and the
// map topo_slam_offline builds from the same bag.
//
// The tests pass in any order (--gtest_shuffle): those on the node of topo_slam.test leave its
// map as the bag made it (a label aside); those that change a map (pause, a burst of frames,
// reset, loading) start a node of their own.
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <set>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/Image.h>
#include <std_srvs/Trigger.h>
#include <tf2/utils.h>
#include <tf2_msgs/TFMessage.h>
#include <visualization_msgs/MarkerArray.h>

#include "omni_topo_slam/core/storage/map_json.h"
#include "omni_topo_slam/ros/messages.h"
#include "test_support.h"

using namespace omni_topo_slam_test;
using omni_topo_slam::FrameIndex;

namespace
{
constexpr int kFrames = 120;
constexpr const char* kNode = "/topo_slam";
constexpr const char* kImageTopic = "/camera/image_raw";

std::string service(const std::string& name)
{
  return std::string(kNode) + "/" + name;
}

/** @brief The bag, played once through the node; the tests below read what it left. */
struct PlayedBag
{
  std::unique_ptr<TempDir> dir;
  std::string bag;
  std::string config;
  std::vector<sensor_msgs::Image> images;
  std::vector<nav_msgs::Odometry> odometry;
  std::vector<omni_topo_slam::PlaceEvent> events;
  omni_topo_slam::TopologicalMap map;       ///< get_map after the last frame
  omni_topo_slam::TopologicalMap latched;   ///< the last ~map message
  visualization_msgs::MarkerArray markers;  ///< the last ~markers message
  int debug_images = 0;
  sensor_msgs::Image last_debug;
  std::vector<diagnostic_msgs::DiagnosticStatus> diagnostics;
  std::string error;  ///< set if the run itself failed
};

PlayedBag& run()
{
  static PlayedBag r;
  return r;
}

/// Generates the bag and plays it into the node (once, before the first test).
void playBag()
{
  PlayedBag& r = run();
  r.dir = std::make_unique<TempDir>("topo_slam_test");
  r.bag = r.dir->file("campus.bag");
  ros::NodeHandle pnh("~");
  pnh.param<std::string>("config", r.config, "");
  if (runTool("make_synthetic_bag", { "--world", "campus", "--laps", "2", "--width", "512", "--height", "155",
                                      "--frames", std::to_string(kFrames), "--out", r.bag }) != 0)
  {
    r.error = "make_synthetic_bag failed";
    return;
  }
  std::vector<tf2_msgs::TFMessage> tfs;
  {
    rosbag::Bag bag(r.bag, rosbag::bagmode::Read);
    for (const rosbag::MessageInstance& m : rosbag::View(bag))
    {
      if (m.getTopic() == kImageTopic)
        r.images.push_back(*m.instantiate<sensor_msgs::Image>());
      else if (m.getTopic() == "/tf")
        tfs.push_back(*m.instantiate<tf2_msgs::TFMessage>());
      else if (m.getTopic() == "/ground_truth/odom")
        r.odometry.push_back(*m.instantiate<nav_msgs::Odometry>());
    }
  }
  if (r.images.size() != static_cast<std::size_t>(kFrames))
  {
    r.error = "the bag holds " + std::to_string(r.images.size()) + " images";
    return;
  }

  ros::NodeHandle nh;
  if (!ros::service::waitForService(service("get_map"), ros::Duration(60)))
  {
    r.error = "the node did not come up";
    return;
  }
  ros::Publisher image_pub = nh.advertise<sensor_msgs::Image>(kImageTopic, 10);
  ros::Publisher tf_pub = nh.advertise<tf2_msgs::TFMessage>("/tf", 100);
  EventLog events(nh, service("place"));
  ros::Subscriber map_sub = nh.subscribe<omni_topo_slam::TopologicalMap>(
      service("map"), 10, [&r](const omni_topo_slam::TopologicalMap::ConstPtr& m) { r.latched = *m; });
  ros::Subscriber markers_sub = nh.subscribe<visualization_msgs::MarkerArray>(
      service("markers"), 10, [&r](const visualization_msgs::MarkerArray::ConstPtr& m) { r.markers = *m; });
  ros::Subscriber debug_sub =
      nh.subscribe<sensor_msgs::Image>(service("debug_image"), 10, [&r](const sensor_msgs::Image::ConstPtr& m) {
        ++r.debug_images;
        r.last_debug = *m;
      });
  ros::Subscriber diagnostics_sub = nh.subscribe<diagnostic_msgs::DiagnosticArray>(
      "/diagnostics", 10, [&r](const diagnostic_msgs::DiagnosticArray::ConstPtr& m) {
        for (const auto& s : m->status)
          r.diagnostics.push_back(s);
      });
  if (!spinUntil(
          [&] {
            return image_pub.getNumSubscribers() > 0 && tf_pub.getNumSubscribers() > 0 && events.publishers() > 0 &&
                   markers_sub.getNumPublishers() > 0 && debug_sub.getNumPublishers() > 0;
          },
          std::chrono::seconds(20)))
  {
    r.error = "the node did not connect";
    return;
  }

  // Every transform up to an image's stamp goes out before the image.
  std::size_t next_tf = 0;
  for (int i = 0; i < kFrames; ++i)
  {
    const ros::Time stamp = r.images[i].header.stamp;
    while (next_tf < tfs.size() && !tfs[next_tf].transforms.empty() && tfs[next_tf].transforms[0].header.stamp <= stamp)
      tf_pub.publish(tfs[next_tf++]);
    image_pub.publish(r.images[i]);
    if (!events.waitFor(i, 60.0))
    {
      r.error = "no event for frame " + std::to_string(i);
      return;
    }
  }
  r.events = events.events();
  // The throttled map publisher sends the last change within a timer period.
  spinUntil([&] { return r.latched.frames_processed == kFrames; }, std::chrono::seconds(10));
  spinUntil(
      [&] {
        return std::count_if(r.markers.markers.begin(), r.markers.markers.end(), [](const auto& m) {
                 return m.ns == "places";
               }) == static_cast<long>(r.latched.places.size());
      },
      std::chrono::seconds(5));
  spinUntil([&] { return !r.diagnostics.empty(); }, std::chrono::seconds(5));
  omni_topo_slam::GetMap get_map;
  if (!ros::service::call(service("get_map"), get_map))
  {
    r.error = "get_map failed";
    return;
  }
  r.map = get_map.response.map;
}

class TopoSlamNode : public ::testing::Test
{
protected:
  static void SetUpTestSuite() { playBag(); }
  void SetUp() override { ASSERT_EQ(run().error, ""); }
};

/// The odometry message nearest in time to `stamp`.
const nav_msgs::Odometry& odometryAt(const ros::Time& stamp)
{
  const auto& odometry = run().odometry;
  return *std::min_element(odometry.begin(), odometry.end(), [&](const auto& a, const auto& b) {
    return std::abs((a.header.stamp - stamp).toSec()) < std::abs((b.header.stamp - stamp).toSec());
  });
}

/// A topo_slam_node of the test's own on kOwnImageTopic (no database), up or failing the test.
constexpr const char* kOwnImageTopic = "/own/image_raw";
std::unique_ptr<NodeProcess> ownNode(const std::string& name)
{
  auto node = std::make_unique<NodeProcess>(name, kOwnImageTopic,
                                            std::vector<std::string>{ "database:=", "allow_any_path:=true" },
                                            run().dir->file(name + ".log"));
  if (!node->waitUntilUp())
  {
    ADD_FAILURE() << name << " did not come up: " << readText(run().dir->file(name + ".log"));
    return nullptr;
  }
  return node;
}

/// The map's frame -> place assignment.
std::map<FrameIndex, int> assignment(const omni_topo_slam::TopologicalMap& map)
{
  std::map<FrameIndex, int> out;
  for (const auto& place : map.places)
    for (const auto member : place.members)
      out[member] = place.id;
  return out;
}
}  // namespace

TEST_F(TopoSlamNode, EveryFrameGivesOneEventInOrder)
{
  const PlayedBag& r = run();
  ASSERT_EQ(r.events.size(), static_cast<std::size_t>(kFrames));
  for (int i = 0; i < kFrames; ++i)
  {
    const auto& e = r.events[i];
    EXPECT_EQ(e.frame, i);
    EXPECT_EQ(e.header.stamp, r.images[i].header.stamp) << "frame " << i;
    EXPECT_EQ(e.header.frame_id, r.images[i].header.frame_id);
    EXPECT_GE(e.place, 0);
    EXPECT_FALSE(e.stage_names.empty());
    EXPECT_EQ(e.stage_names.size(), e.stage_ms.size());
    EXPECT_EQ(e.rejected_frames, 0);
    EXPECT_EQ(e.dropped_frames, 0);
  }
  EXPECT_TRUE(r.events.front().new_place);
}

TEST_F(TopoSlamNode, TheMapHoldsSeveralPlacesAndEveryEventsDecision)
{
  const PlayedBag& r = run();
  ASSERT_GT(r.map.places.size(), 1u);
  EXPECT_EQ(r.map.frames_processed, kFrames);
  EXPECT_EQ(r.map.current_place, r.events.back().place);
  const auto places = assignment(r.map);
  ASSERT_EQ(places.size(), static_cast<std::size_t>(kFrames));
  int new_places = 0;
  for (const auto& e : r.events)
  {
    EXPECT_EQ(places.at(e.frame), e.place) << "frame " << e.frame;
    new_places += e.new_place ? 1 : 0;
  }
  EXPECT_EQ(static_cast<std::size_t>(new_places), r.map.places.size());
  EXPECT_FALSE(r.map.edges.empty());
  // Member stamps are the images' stamps.
  for (const auto& place : r.map.places)
  {
    ASSERT_EQ(place.members.size(), place.member_stamps.size());
    for (std::size_t k = 0; k < place.members.size(); ++k)
      EXPECT_EQ(place.member_stamps[k], r.images[place.members[k]].header.stamp);
    EXPECT_EQ(place.representative_stamp, r.images[place.representative].header.stamp);
  }
}

TEST_F(TopoSlamNode, TheLatchedMapTopicEqualsGetMap)
{
  const PlayedBag& r = run();
  EXPECT_EQ(r.latched.frames_processed, r.map.frames_processed);
  EXPECT_EQ(assignment(r.latched), assignment(r.map));
  EXPECT_EQ(r.latched.edges.size(), r.map.edges.size());
}

TEST_F(TopoSlamNode, PlacesTakeTheirRepresentativesPoseFromTf)
{
  const PlayedBag& r = run();
  constexpr double kTolerance = 1e-4;  // m, rad: the same transform, only float round-trips
  std::string wrong;
  for (const auto& place : r.map.places)
  {
    if (!place.has_pose)
    {
      wrong += "\n  place " + std::to_string(place.id) + ": no pose";
      continue;
    }
    const auto& odom = odometryAt(r.images[place.representative].header.stamp);
    const double dx = place.pose.position.x - odom.pose.pose.position.x;
    const double dy = place.pose.position.y - odom.pose.pose.position.y;
    const double dyaw =
        std::remainder(tf2::getYaw(place.pose.orientation) - tf2::getYaw(odom.pose.pose.orientation), 2 * M_PI);
    if (std::abs(dx) > kTolerance || std::abs(dy) > kTolerance || std::abs(dyaw) > kTolerance)
      wrong += "\n  place " + std::to_string(place.id) + " (representative " + std::to_string(place.representative) +
               "): pose off by (" + std::to_string(dx) + ", " + std::to_string(dy) + ") m, " + std::to_string(dyaw) +
               " rad";
  }
  EXPECT_TRUE(wrong.empty()) << "places whose pose is not their representative's:" << wrong;
}

TEST_F(TopoSlamNode, MarkersShowEveryPlaceAndEdge)
{
  const PlayedBag& r = run();
  std::set<int> spheres;
  std::size_t edge_points = 0;
  for (const auto& m : r.markers.markers)
  {
    if (m.ns == "places")
      spheres.insert(m.id);
    if (m.ns == "edges")
      edge_points += m.points.size();
  }
  EXPECT_EQ(spheres.size(), r.map.places.size());
  EXPECT_EQ(edge_points, 2 * r.map.edges.size());
}

TEST_F(TopoSlamNode, DebugImagesArePublishedWhileSubscribed)
{
  const PlayedBag& r = run();
  EXPECT_GT(r.debug_images, 0);
  EXPECT_EQ(r.last_debug.encoding, "bgr8");
  EXPECT_EQ(r.last_debug.width, r.images[0].width);
  EXPECT_EQ(r.last_debug.height, r.images[0].height);
}

TEST_F(TopoSlamNode, DiagnosticsReportTheCounters)
{
  const PlayedBag& r = run();
  const diagnostic_msgs::DiagnosticStatus* last = nullptr;
  for (const auto& s : r.diagnostics)
    if (s.name.find("topological SLAM") != std::string::npos)
      last = &s;
  ASSERT_NE(last, nullptr);
  std::map<std::string, std::string> values;
  for (const auto& kv : last->values)
    values[kv.key] = kv.value;
  EXPECT_EQ(values["input topic"], kImageTopic);
  EXPECT_EQ(values["frames rejected"], "0");
  EXPECT_TRUE(values.count("input rate [Hz]"));
  EXPECT_TRUE(values.count("latency mean [ms]"));
  EXPECT_GT(std::stoi(values["frames processed"]), 0);
}

TEST_F(TopoSlamNode, CurrentPlaceIsTheLastEventsPlace)
{
  const PlayedBag& r = run();
  omni_topo_slam::GetCurrentPlace srv;
  ASSERT_TRUE(call(service("get_current_place"), srv));
  EXPECT_TRUE(srv.response.success) << srv.response.message;
  EXPECT_EQ(srv.response.place, r.events.back().place);
  EXPECT_DOUBLE_EQ(srv.response.similarity, r.events.back().similarity);
  for (const auto& place : r.map.places)
    if (place.id == srv.response.place)
    {
      EXPECT_EQ(srv.response.member_count, static_cast<int>(place.members.size()));
      EXPECT_EQ(srv.response.representative, place.representative);
    }
  EXPECT_TRUE(srv.response.has_pose);
}

TEST_F(TopoSlamNode, QueryWithABagFrameReturnsItsPlaceAndLeavesTheMap)
{
  const PlayedBag& r = run();
  // The representatives of the three largest places.
  std::vector<omni_topo_slam::Place> places = r.map.places;
  std::sort(places.begin(), places.end(),
            [](const auto& a, const auto& b) { return a.members.size() > b.members.size(); });
  places.resize(std::min<std::size_t>(3, places.size()));
  for (const auto& place : places)
  {
    omni_topo_slam::QueryPlace srv;
    srv.request.image = r.images[place.representative];
    srv.request.max_results = 3;
    ASSERT_TRUE(call(service("query_place"), srv));
    EXPECT_TRUE(srv.response.success) << srv.response.message;
    EXPECT_EQ(srv.response.best_place, place.id) << srv.response.message;
    ASSERT_FALSE(srv.response.ranked.empty());
    EXPECT_LE(srv.response.ranked.size(), 3u);
    EXPECT_EQ(srv.response.ranked[0].place, place.id);
    for (std::size_t k = 1; k < srv.response.ranked.size(); ++k)
      EXPECT_LE(srv.response.ranked[k].similarity, srv.response.ranked[k - 1].similarity);
  }
  omni_topo_slam::GetMap after;
  ASSERT_TRUE(call(service("get_map"), after));
  EXPECT_EQ(after.response.map.frames_processed, kFrames);
  EXPECT_EQ(assignment(after.response.map), assignment(r.map));
}

TEST_F(TopoSlamNode, TheOfflineToolBuildsTheSameMapFromTheBag)
{
  const PlayedBag& r = run();
  ASSERT_FALSE(r.config.empty());
  const std::string json = r.dir->file("offline.json");
  ASSERT_EQ(runTool("topo_slam_offline",
                    { "--bag", r.bag, "--topic", kImageTopic, "--config", r.config, "--out-map", json, "--quiet" }),
            0);
  const omni_topo_slam::MapSnapshot offline = omni_topo_slam::readMapJson(json);
  ASSERT_EQ(offline.frames.size(), static_cast<std::size_t>(kFrames));
  const auto online = assignment(r.map);
  for (const auto& frame : offline.frames)
    EXPECT_EQ(online.at(frame.frame), frame.node) << "frame " << frame.frame;
  EXPECT_EQ(offline.nodes.size(), r.map.places.size());
  ASSERT_EQ(offline.edges.size(), r.map.edges.size());
  for (std::size_t k = 0; k < offline.edges.size(); ++k)
  {
    EXPECT_EQ(offline.edges[k].a, r.map.edges[k].a);
    EXPECT_EQ(offline.edges[k].b, r.map.edges[k].b);
  }
  for (std::size_t k = 0; k < offline.nodes.size(); ++k)
    EXPECT_EQ(offline.nodes[k].representative, r.map.places[k].representative) << "place " << k;
}

TEST_F(TopoSlamNode, SavedJsonEqualsGetMap)
{
  const PlayedBag& r = run();
  omni_topo_slam::SaveMap save;
  save.request.path = r.dir->file("node.json");
  ASSERT_TRUE(call(service("save_map"), save));
  ASSERT_TRUE(save.response.success) << save.response.message;
  const omni_topo_slam::MapSnapshot saved = omni_topo_slam::readMapJson(save.request.path);
  const auto online = assignment(r.map);
  ASSERT_EQ(saved.frames.size(), online.size());
  for (const auto& frame : saved.frames)
    EXPECT_EQ(online.at(frame.frame), frame.node);
}

TEST_F(TopoSlamNode, BadServiceArgumentsFailWithAReasonAndChangeNothing)
{
  const PlayedBag& r = run();
  omni_topo_slam::SetLabel label;
  label.request.place = 9999;
  label.request.label = "nowhere";
  ASSERT_TRUE(call(service("set_label"), label));
  EXPECT_FALSE(label.response.success);
  EXPECT_NE(label.response.message.find("9999"), std::string::npos) << label.response.message;

  for (const std::string& path :
       { std::string(), r.dir->path(), r.dir->file("missing/map.json"), r.dir->file("map.txt") })
  {
    omni_topo_slam::SaveMap save;
    save.request.path = path;
    ASSERT_TRUE(call(service("save_map"), save));
    EXPECT_FALSE(save.response.success) << "save to '" << path << "'";
    EXPECT_FALSE(save.response.message.empty());
  }
  // A JSON map holds no features: it cannot be loaded to continue. Nor can a missing file.
  omni_topo_slam::SaveMap save_json;
  save_json.request.path = r.dir->file("for_loading.json");
  ASSERT_TRUE(call(service("save_map"), save_json));
  ASSERT_TRUE(save_json.response.success);
  for (const std::string& path : { std::string(), r.dir->path(), r.dir->file("none.db"), save_json.request.path })
  {
    omni_topo_slam::LoadMap load;
    load.request.path = path;
    ASSERT_TRUE(call(service("load_map"), load));
    EXPECT_FALSE(load.response.success) << "load '" << path << "'";
    EXPECT_NE(load.response.message.find("kept"), std::string::npos) << load.response.message;
    EXPECT_EQ(load.response.places, static_cast<int>(r.map.places.size()));
  }
  omni_topo_slam::QueryPlace query;
  query.request.image = r.images[0];
  query.request.image.encoding = "32FC1";
  ASSERT_TRUE(call(service("query_place"), query));
  EXPECT_FALSE(query.response.success);
  EXPECT_NE(query.response.message.find("32FC1"), std::string::npos) << query.response.message;
  query.request.image = r.images[0];
  query.request.max_results = -2;
  ASSERT_TRUE(call(service("query_place"), query));
  EXPECT_FALSE(query.response.success);

  omni_topo_slam::GetMap after;
  ASSERT_TRUE(call(service("get_map"), after));
  EXPECT_EQ(assignment(after.response.map), assignment(r.map));
  omni_topo_slam::GetCurrentPlace current;
  ASSERT_TRUE(call(service("get_current_place"), current));
  EXPECT_TRUE(current.response.success);
}

TEST_F(TopoSlamNode, LabelsShowInTheMap)
{
  omni_topo_slam::SetLabel label;
  label.request.place = 0;
  label.request.label = "entrance";
  ASSERT_TRUE(call(service("set_label"), label));
  EXPECT_TRUE(label.response.success) << label.response.message;
  omni_topo_slam::GetMap map;
  ASSERT_TRUE(call(service("get_map"), map));
  ASSERT_FALSE(map.response.map.places.empty());
  EXPECT_EQ(map.response.map.places[0].label, "entrance");
}

TEST_F(TopoSlamNode, ADatabaseSavedByTheNodeLoadsBackTheSameMap)
{
  const PlayedBag& r = run();
  omni_topo_slam::SetLabel label;  // the label LabelsShowInTheMap sets, whichever runs first
  label.request.place = 0;
  label.request.label = "entrance";
  ASSERT_TRUE(call(service("set_label"), label));
  ASSERT_TRUE(label.response.success) << label.response.message;
  omni_topo_slam::SaveMap save;
  save.request.path = r.dir->file("node.db");
  ASSERT_TRUE(call(service("save_map"), save));
  ASSERT_TRUE(save.response.success) << save.response.message;
  // Loaded into another node, so that this one keeps its session and current place.
  const auto loader = ownNode("topo_slam_loader");
  ASSERT_TRUE(loader);
  omni_topo_slam::LoadMap load;
  load.request.path = save.request.path;
  load.request.read_only = true;
  ASSERT_TRUE(call(loader->service("load_map"), load));
  ASSERT_TRUE(load.response.success) << load.response.message;
  EXPECT_EQ(load.response.places, static_cast<int>(r.map.places.size()));
  omni_topo_slam::GetMap after;
  ASSERT_TRUE(call(loader->service("get_map"), after));
  EXPECT_EQ(assignment(after.response.map), assignment(r.map));
  ASSERT_FALSE(after.response.map.places.empty());
  EXPECT_EQ(after.response.map.places[0].label, "entrance");
}

TEST_F(TopoSlamNode, PausedFramesAreCountedButNotProcessed)
{
  const PlayedBag& r = run();
  const auto node = ownNode("topo_slam_paused");
  ASSERT_TRUE(node);
  ros::NodeHandle nh;
  ros::Publisher image_pub = nh.advertise<sensor_msgs::Image>(kOwnImageTopic, 10);
  EventLog events(nh, node->service("place"));
  ASSERT_TRUE(spinUntil([&] { return image_pub.getNumSubscribers() > 0 && events.publishers() > 0; },
                        std::chrono::seconds(10)));
  std_srvs::Trigger pause;
  ASSERT_TRUE(call(node->service("pause"), pause));
  EXPECT_TRUE(pause.response.success);
  image_pub.publish(r.images[10]);  // frame 0 of this node: counted, not processed
  // Resume only once the node has counted that frame (its diagnostics say so).
  std::string received;
  const std::string status = node->name() + ": topological SLAM";
  ros::Subscriber diagnostics_sub = nh.subscribe<diagnostic_msgs::DiagnosticArray>(
      "/diagnostics", 10, [&received, &status](const diagnostic_msgs::DiagnosticArray::ConstPtr& m) {
        for (const auto& s : m->status)
          for (const auto& kv : s.values)
            if (s.name.find(status) != std::string::npos && kv.key == "frames received")
              received = kv.value;
      });
  ASSERT_TRUE(spinUntil([&] { return received == "1"; }, std::chrono::seconds(15))) << "frames received: " << received;
  std_srvs::Trigger resume;
  ASSERT_TRUE(call(node->service("resume"), resume));
  EXPECT_TRUE(resume.response.success);
  image_pub.publish(r.images[11]);  // frame 1
  ASSERT_TRUE(events.waitFor(1));
  EXPECT_EQ(events.find(0), nullptr);
  omni_topo_slam::GetMap map;
  ASSERT_TRUE(call(node->service("get_map"), map));
  EXPECT_EQ(map.response.map.frames_processed, 1);
  EXPECT_EQ(placeOfFrame(map.response.map, 0), -1);
  EXPECT_EQ(placeOfFrame(map.response.map, 1), events.find(1)->place);
}

TEST_F(TopoSlamNode, DiagnosticsReportTheFramesDroppedWhenTheInputIsTooFast)
{
  // 40 frames at 100 Hz, as a bag played far too fast: the node (tens of ms per frame, a queue of
  // a few frames) must drop some, count every one, and never both drop and process a frame.
  constexpr int kBurst = 40;
  const PlayedBag& r = run();
  const auto node = ownNode("topo_slam_burst");
  ASSERT_TRUE(node);
  ros::NodeHandle nh;
  ros::Publisher image_pub = nh.advertise<sensor_msgs::Image>(kOwnImageTopic, 100);
  EventLog events(nh, node->service("place"));
  std::map<std::string, long> counters;
  const std::string status = node->name() + ": topological SLAM";
  ros::Subscriber diagnostics_sub = nh.subscribe<diagnostic_msgs::DiagnosticArray>(
      "/diagnostics", 10, [&counters, &status](const diagnostic_msgs::DiagnosticArray::ConstPtr& m) {
        for (const auto& s : m->status)
          if (s.name.find(status) != std::string::npos)
            for (const auto& kv : s.values)
              if (kv.key.rfind("frames ", 0) == 0)
                counters[kv.key] = std::stol(kv.value);
      });
  ASSERT_TRUE(
      spinUntil([&] { return image_pub.getNumSubscribers() > 0 && events.publishers() > 0 && !counters.empty(); },
                std::chrono::seconds(15)));
  const auto before = counters;
  for (int i = 0; i < kBurst; ++i)
  {
    image_pub.publish(r.images[20 + i]);
    ros::WallDuration(0.01).sleep();
  }
  const auto handled = [&] {
    return counters["frames processed"] - before.at("frames processed") + counters["frames dropped (queue full)"] -
           before.at("frames dropped (queue full)");
  };
  ASSERT_TRUE(spinUntil([&] { return handled() == kBurst; }, std::chrono::seconds(60))) << "handled " << handled();
  const long received = counters["frames received"] - before.at("frames received");
  const long processed = counters["frames processed"] - before.at("frames processed");
  const long dropped = counters["frames dropped (queue full)"] - before.at("frames dropped (queue full)");
  EXPECT_EQ(received, kBurst);
  EXPECT_GT(dropped, 0);
  EXPECT_GT(processed, 0);
  spinUntil([&] { return static_cast<long>(events.events().size()) == processed; }, std::chrono::seconds(5));
  ASSERT_EQ(static_cast<long>(events.events().size()), processed);
  // The events carry the same running count.
  EXPECT_EQ(events.events().back().dropped_frames, counters["frames dropped (queue full)"]);
}

TEST_F(TopoSlamNode, ResetClearsTheMap)
{
  const auto node = ownNode("topo_slam_reset");
  ASSERT_TRUE(node);
  const auto service = [&node](const std::string& name) { return node->service(name); };
  ros::NodeHandle nh;
  ros::Publisher image_pub = nh.advertise<sensor_msgs::Image>(kOwnImageTopic, 10);
  EventLog events(nh, node->service("place"));
  ASSERT_TRUE(spinUntil([&] { return image_pub.getNumSubscribers() > 0 && events.publishers() > 0; },
                        std::chrono::seconds(10)));
  for (int i = 0; i < 3; ++i)
  {
    image_pub.publish(run().images[static_cast<std::size_t>(40 * i)]);
    ASSERT_TRUE(events.waitFor(i));
  }
  omni_topo_slam::GetMap before;
  ASSERT_TRUE(call(service("get_map"), before));
  ASSERT_FALSE(before.response.map.places.empty());
  std_srvs::Trigger reset;
  ASSERT_TRUE(call(service("reset"), reset));
  EXPECT_TRUE(reset.response.success) << reset.response.message;
  omni_topo_slam::GetMap map;
  ASSERT_TRUE(call(service("get_map"), map));
  EXPECT_TRUE(map.response.map.places.empty());
  EXPECT_EQ(map.response.map.frames_processed, 0);
  omni_topo_slam::GetCurrentPlace current;
  ASSERT_TRUE(call(service("get_current_place"), current));
  EXPECT_FALSE(current.response.success);
  omni_topo_slam::QueryPlace query;
  query.request.image = run().images[0];
  ASSERT_TRUE(call(service("query_place"), query));
  EXPECT_FALSE(query.response.success);
  EXPECT_EQ(query.response.best_place, -1);
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "topo_slam_test");
  ros::NodeHandle keep_alive;
  const int result = RUN_ALL_TESTS();
  run().dir.reset();
  return result;
}
