// dynamic_reconfigure (run by reconfigure.test; the test starts the node, the launch file the
// nodelet): ~set_parameters changes the live parameters of cfg/TopoSlam.cfg between frames, the
// server starts from the node's own values and describes each parameter as the registries
// (include/omni_topo_slam/core/params.h, include/omni_topo_slam/ros/node_params.h) do, a
// combination the registry refuses changes nothing, and the nodelet serves the same.
#include <cmath>
#include <csignal>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <dynamic_reconfigure/ConfigDescription.h>
#include <dynamic_reconfigure/Reconfigure.h>
#include <gtest/gtest.h>
#include <rosgraph_msgs/Log.h>
#include <sensor_msgs/Image.h>

#include "omni_topo_slam/core/params.h"
#include "omni_topo_slam/ros/conversions.h"
#include "omni_topo_slam/ros/node_params.h"
#include "test_support.h"

using namespace omni_topo_slam_test;

namespace
{
constexpr const char* kImageTopic = "/reconfigure_test/image";
constexpr const char* kNodelet = "/reconfigure_nodelet";
constexpr const char* kManager = "/reconfigure_manager";

/// The parameters cfg/TopoSlam.cfg makes live.
const std::set<std::string> kLive = { "map_join_threshold",  "map_recompute_threshold", "map_loop_consistency",
                                      "map_jump_margin",     "map_loop_min_coverage",   "map_member_anchor",
                                      "map_established_gap", "process_every_n",         "max_rate_hz" };

/** @brief A number parameter as the registry declares it. */
struct Registered
{
  std::string doc;
  double min = 0.0;
  double max = 0.0;
  double default_value = 0.0;
  bool integer = false;
};

/// Every number parameter of the core's registry and of the node's, by key.
std::map<std::string, Registered> registry()
{
  std::map<std::string, Registered> out;
  const auto add = [&](const omni_topo_slam::ParamInfo& info, const auto& value) {
    using T = std::decay_t<decltype(value)>;
    if constexpr (std::is_same_v<T, int> || std::is_same_v<T, double>)
      out[info.key] = Registered{ info.doc, info.min, info.max, static_cast<double>(value), std::is_same_v<T, int> };
  };
  const omni_topo_slam::Params params;
  const omni_topo_slam_ros::NodeParams node;
  omni_topo_slam::visitParams(params, add);
  omni_topo_slam_ros::visitParams(node, add);
  return out;
}

/// The value of `name` in a config message (NaN if it holds none).
double valueOf(const dynamic_reconfigure::Config& config, const std::string& name)
{
  for (const auto& d : config.doubles)
    if (d.name == name)
      return d.value;
  for (const auto& i : config.ints)
    if (i.name == name)
      return i.value;
  return std::numeric_limits<double>::quiet_NaN();
}

/// Calls `node`/set_parameters with these values (none: reads the config) and returns the
/// config the node answers with.
dynamic_reconfigure::Config reconfigure(const std::string& node,
                                        const std::vector<std::pair<std::string, double>>& doubles,
                                        const std::vector<std::pair<std::string, int>>& ints = {})
{
  dynamic_reconfigure::Reconfigure srv;
  for (const auto& [name, value] : doubles)
  {
    dynamic_reconfigure::DoubleParameter p;
    p.name = name;
    p.value = value;
    srv.request.config.doubles.push_back(p);
  }
  for (const auto& [name, value] : ints)
  {
    dynamic_reconfigure::IntParameter p;
    p.name = name;
    p.value = value;
    srv.request.config.ints.push_back(p);
  }
  call(node + "/set_parameters", srv);
  return srv.response.config;
}

/// The parameter descriptions the server of `node` publishes (latched), checked against the
/// registry: every live parameter, each with the registry's description, range and default.
void expectRegistryDescriptions(const std::string& node)
{
  ros::NodeHandle nh;
  std::vector<dynamic_reconfigure::ConfigDescription> received;
  ros::Subscriber sub = nh.subscribe<dynamic_reconfigure::ConfigDescription>(
      node + "/parameter_descriptions", 1,
      [&](const dynamic_reconfigure::ConfigDescription::ConstPtr& msg) { received.push_back(*msg); });
  ASSERT_TRUE(spinUntil([&] { return !received.empty(); }, std::chrono::seconds(20)))
      << "no " << node << "/parameter_descriptions";
  const dynamic_reconfigure::ConfigDescription& description = received.back();
  const auto registered = registry();
  std::set<std::string> names;
  for (const auto& group : description.groups)
  {
    for (const auto& p : group.parameters)
    {
      names.insert(p.name);
      const auto it = registered.find(p.name);
      ASSERT_NE(it, registered.end()) << p.name << " is not a number parameter of the registry";
      const Registered& r = it->second;
      EXPECT_EQ(p.description, r.doc) << p.name;
      EXPECT_EQ(p.type, r.integer ? "int" : "double") << p.name;
      EXPECT_EQ(valueOf(description.min, p.name), r.min) << p.name;
      EXPECT_EQ(valueOf(description.max, p.name), r.max) << p.name;
      EXPECT_EQ(valueOf(description.dflt, p.name), r.default_value) << p.name;
    }
  }
  EXPECT_EQ(names, kLive);
}

/// A varied view of one scene: turned by `shift` columns (a heading change), with fresh noise.
cv::Mat view(int shift, unsigned noise_seed)
{
  static const cv::Mat scene = sceneImage(512, 155, 900);
  const int s = ((shift % scene.cols) + scene.cols) % scene.cols;
  cv::Mat turned = scene.clone();
  if (s > 0)
    cv::hconcat(scene.colRange(scene.cols - s, scene.cols), scene.colRange(0, scene.cols - s), turned);
  cv::Mat noise(turned.size(), CV_16SC3);
  cv::RNG(noise_seed).fill(noise, cv::RNG::NORMAL, 0, 4);
  cv::Mat noisy;
  turned.convertTo(noisy, CV_16SC3);
  noisy += noise;
  noisy.convertTo(noisy, CV_8UC3);
  return noisy;
}

/** @brief Publishes images into a node and collects its PlaceEvents. */
class Player
{
public:
  explicit Player(const std::string& node)
    : pub_(nh_.advertise<sensor_msgs::Image>(kImageTopic, 10)), events_(nh_, node + "/place")
  {
    connected_ =
        spinUntil([&] { return pub_.getNumSubscribers() > 0 && events_.publishers() > 0; }, std::chrono::seconds(20));
  }
  bool connected() const { return connected_; }
  /// Publishes the next image (frame index = images published so far); with `expect_event`
  /// returns a copy of its event (none, and a test failure, if it does not come), else none.
  std::optional<omni_topo_slam::PlaceEvent> play(const cv::Mat& image, bool expect_event = true)
  {
    std_msgs::Header header;
    header.frame_id = "camera";
    header.stamp = ros::Time(100.0 + static_cast<double>(next_));
    const omni_topo_slam::FrameIndex frame = next_++;
    pub_.publish(omni_topo_slam_ros::imageFromCv(image, header));
    if (!expect_event)
      return std::nullopt;
    if (!events_.waitFor(frame, 60.0))
    {
      ADD_FAILURE() << "no event for frame " << frame;
      return std::nullopt;
    }
    return *events_.find(frame);
  }
  const EventLog& events() const { return events_; }

private:
  ros::NodeHandle nh_;
  ros::Publisher pub_;
  EventLog events_;
  bool connected_ = false;
  omni_topo_slam::FrameIndex next_ = 0;
};
}  // namespace

TEST(Reconfigure, JoinThresholdSetLiveDecidesTheNextFramesAndRefusedValuesChangeNothing)
{
  TempDir home("ros_home");
  const std::string log = home.file("node.log");
  NodeProcess node("reconfigure_node", kImageTopic, { "database:=", "map_join_threshold:=0.2" }, log, home.path());
  ASSERT_TRUE(node.waitUntilUp()) << readText(log);
  ASSERT_TRUE(ros::service::waitForService(node.service("set_parameters"), ros::Duration(20))) << readText(log);
  ros::NodeHandle nh;
  RosoutLog rosout(nh);
  expectRegistryDescriptions("/reconfigure_node");

  // The server starts from the node's values (join_threshold given at start, the rest defaults).
  dynamic_reconfigure::Config config = reconfigure("/reconfigure_node", {});
  EXPECT_EQ(valueOf(config, "map_join_threshold"), 0.2);
  EXPECT_EQ(valueOf(config, "map_recompute_threshold"), omni_topo_slam::MapParams{}.recompute_threshold);
  EXPECT_EQ(valueOf(config, "process_every_n"), 1);

  // A varied scene: at 0.2 the turned, noisy views join the place the first opened.
  Player player("/reconfigure_node");
  ASSERT_TRUE(player.connected()) << readText(log);
  int shift = 0;
  unsigned noise = 1;
  const auto first = player.play(view(shift, noise++));
  ASSERT_TRUE(first);
  EXPECT_TRUE(first->new_place);
  for (int k = 0; k < 2; ++k)
  {
    const auto e = player.play(view(shift += 6, noise++));
    ASSERT_TRUE(e);
    EXPECT_FALSE(e->new_place) << "frame " << e->frame << " similarity " << e->similarity;
    EXPECT_EQ(e->place, first->place);
  }

  // join_threshold 1: every further view of the same scene opens a place of its own.
  config = reconfigure("/reconfigure_node", { { "map_join_threshold", 1.0 } });
  EXPECT_EQ(valueOf(config, "map_join_threshold"), 1.0);
  double stored = 0.0;
  EXPECT_TRUE(nh.getParam("/reconfigure_node/map_join_threshold", stored));
  EXPECT_EQ(stored, 1.0);
  EXPECT_TRUE(rosout.waitFor("/reconfigure_node", rosgraph_msgs::Log::INFO,
                             { "dynamic_reconfigure", "map_join_threshold 0.2 -> 1" }, 10.0))
      << rosout.all();
  for (int k = 0; k < 3; ++k)
  {
    const auto e = player.play(view(shift += 6, noise++));
    ASSERT_TRUE(e);
    EXPECT_TRUE(e->new_place) << "frame " << e->frame << " similarity " << e->similarity;
  }

  // Refused: recompute_threshold above join_threshold (the registry's cross-check). Neither
  // value is taken, the answer holds the values in force, and a warning says why.
  config = reconfigure("/reconfigure_node", { { "map_join_threshold", 0.3 }, { "map_recompute_threshold", 0.5 } });
  EXPECT_EQ(valueOf(config, "map_join_threshold"), 1.0);
  EXPECT_EQ(valueOf(config, "map_recompute_threshold"), omni_topo_slam::MapParams{}.recompute_threshold);
  EXPECT_TRUE(
      rosout.waitFor("/reconfigure_node", rosgraph_msgs::Log::WARN, { "refused", "map_recompute_threshold" }, 10.0))
      << rosout.all();
  // Out of its range: the server holds it to the range's end before the node sees it.
  config = reconfigure("/reconfigure_node", { { "map_join_threshold", 1.5 } });
  EXPECT_EQ(valueOf(config, "map_join_threshold"), 1.0);
  const auto still = player.play(view(shift += 6, noise++));
  ASSERT_TRUE(still);
  EXPECT_TRUE(still->new_place) << "similarity " << still->similarity;

  // Back to 0.2: the next view joins again.
  config = reconfigure("/reconfigure_node", { { "map_join_threshold", 0.2 } });
  EXPECT_EQ(valueOf(config, "map_join_threshold"), 0.2);
  const auto again = player.play(view(shift += 6, noise++));
  ASSERT_TRUE(again);
  EXPECT_FALSE(again->new_place) << "similarity " << again->similarity;

  // process_every_n 2 applies to the next images: the odd frame indices are skipped.
  config = reconfigure("/reconfigure_node", {}, { { "process_every_n", 2 } });
  EXPECT_EQ(valueOf(config, "process_every_n"), 2);
  const omni_topo_slam::FrameIndex next = again->frame + 1;
  for (omni_topo_slam::FrameIndex f = next; f < next + 4; ++f)
    player.play(view(shift += 6, noise++), f % 2 == 0);
  for (omni_topo_slam::FrameIndex f = next; f < next + 4; ++f)
    EXPECT_EQ(player.events().find(f) != nullptr, f % 2 == 0) << "frame " << f;

  node.process().signal(SIGINT);
  EXPECT_EQ(node.process().wait(std::chrono::seconds(30)), 0) << readText(log);
}

TEST(Reconfigure, TheNodeletServesTheRegistrysParametersFromItsOwnValues)
{
  const std::string node = kNodelet;
  ros::NodeHandle nh;
  RosoutLog rosout(nh);  // subscribed early: the manager's /rosout connects in the meantime
  ASSERT_TRUE(ros::service::waitForService(node + "/set_parameters", ros::Duration(60)))
      << "the nodelet did not come up in " << kManager;
  expectRegistryDescriptions(node);
  spinUntil([] { return false; }, std::chrono::seconds(1));
  // reconfigure.test loads config/default.yaml and join_threshold 0.25.
  dynamic_reconfigure::Config config = reconfigure(node, {});
  EXPECT_EQ(valueOf(config, "map_join_threshold"), 0.25);
  EXPECT_EQ(valueOf(config, "map_established_gap"), omni_topo_slam::MapParams{}.established_gap);

  config = reconfigure(node, { { "map_join_threshold", 0.3 }, { "map_jump_margin", 2.0 } },
                       { { "map_loop_consistency", 3 } });
  EXPECT_EQ(valueOf(config, "map_join_threshold"), 0.3);
  EXPECT_EQ(valueOf(config, "map_jump_margin"), 2.0);
  EXPECT_EQ(valueOf(config, "map_loop_consistency"), 3);
  double stored = 0.0;
  EXPECT_TRUE(nh.getParam(node + "/map_join_threshold", stored));
  EXPECT_EQ(stored, 0.3);
  // A nodelet logs under its manager's name.
  EXPECT_TRUE(rosout.waitFor(kManager, rosgraph_msgs::Log::INFO,
                             { "map_join_threshold 0.25 -> 0.3", "map_loop_consistency 2 -> 3" }, 10.0))
      << rosout.all();
  // Read back: the values stay.
  config = reconfigure(node, {});
  EXPECT_EQ(valueOf(config, "map_join_threshold"), 0.3);
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "reconfigure_test");
  ros::NodeHandle keep_alive;
  return RUN_ALL_TESTS();
}
