// The node's parameter registry (ros/node_params.h): its validation, its keys beside the core's
// and a node configuration file of both (the default file itself: test_params.cpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "omni_topo_slam/core/log.h"
#include "omni_topo_slam/core/params.h"
#include "omni_topo_slam/ros/node_params.h"

using namespace omni_topo_slam;
using omni_topo_slam_ros::NodeConfig;
using omni_topo_slam_ros::NodeParams;

namespace
{
std::string printed(const NodeConfig& config)
{
  std::ostringstream os;
  omni_topo_slam_ros::printConfig(config, os);
  return os.str();
}

std::string writeTemp(const std::string& name, const std::string& text)
{
  const std::string path = testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

/// The message of the std::invalid_argument validate() throws for `node`, or "" if it accepts it.
std::string validationError(const NodeParams& node)
{
  try
  {
    omni_topo_slam_ros::validate(node);
  }
  catch (const std::invalid_argument& e)
  {
    return e.what();
  }
  return "";
}

bool contains(const std::string& text, const std::string& part)
{
  return text.find(part) != std::string::npos;
}
}  // namespace

TEST(NodeParams, DefaultsAreValid)
{
  EXPECT_EQ(validationError(NodeParams{}), "");
  EXPECT_NO_THROW(omni_topo_slam_ros::validate(NodeConfig{}));
}

TEST(NodeParams, OutOfRangeValuesNameTheParameterAndItsRange)
{
  NodeParams node;
  node.queue_size = 0;
  std::string error = validationError(node);
  EXPECT_TRUE(contains(error, "'queue_size'")) << error;
  EXPECT_TRUE(contains(error, "[1, 1000]")) << error;

  node = NodeParams{};
  node.tf_timeout = 11.0;
  error = validationError(node);
  EXPECT_TRUE(contains(error, "'tf_timeout'")) << error;
  EXPECT_TRUE(contains(error, "[0, 10]")) << error;

  node = NodeParams{};
  node.max_rate_hz = -1.0;
  error = validationError(node);
  EXPECT_TRUE(contains(error, "'max_rate_hz'")) << error;
  EXPECT_TRUE(contains(error, "[0, 1000]")) << error;

  node = NodeParams{};
  node.image_transport = "theora";
  error = validationError(node);
  EXPECT_TRUE(contains(error, "'image_transport'")) << error;
  EXPECT_TRUE(contains(error, "raw, compressed")) << error;
}

TEST(NodeParams, FramesAndDiagnosticsRatesAreCheckedTogether)
{
  NodeParams node;
  node.map_frame = "map";  // without base_frame
  std::string error = validationError(node);
  EXPECT_TRUE(contains(error, "'map_frame' and 'base_frame' must be set together")) << error;
  node.base_frame = "base_link";
  EXPECT_EQ(validationError(node), "");
  node = NodeParams{};
  node.base_frame = "base_link";  // without map_frame
  EXPECT_NE(validationError(node), "");

  node = NodeParams{};
  node.diagnostics_min_rate_hz = 5.0;
  node.diagnostics_max_rate_hz = 2.0;
  error = validationError(node);
  EXPECT_TRUE(contains(error, "'diagnostics_max_rate_hz'")) << error;
  EXPECT_TRUE(contains(error, "'diagnostics_min_rate_hz'")) << error;
  node.diagnostics_max_rate_hz = 0.0;  // no upper bound
  EXPECT_EQ(validationError(node), "");
}

TEST(NodeParams, NoKeyIsInBothRegistriesAndNoOldKeyIsAKey)
{
  const auto core = paramKeys<Params>();
  const auto node = paramKeys<NodeParams>();
  ASSERT_FALSE(node.empty());
  for (const auto& key : node)
    EXPECT_EQ(std::count(core.begin(), core.end(), key), 0) << key << " is in both registries";
  const auto keys = omni_topo_slam_ros::configKeys();
  EXPECT_EQ(keys.size(), core.size() + node.size());
  for (const RenamedParam& r : omni_topo_slam_ros::renamedConfigParams())
  {
    EXPECT_EQ(std::count(keys.begin(), keys.end(), r.old_key), 0) << r.old_key;
    EXPECT_EQ(std::count(keys.begin(), keys.end(), r.new_key), 1) << r.new_key;
  }
}

TEST(NodeParams, TheCoreLoaderRefusesTheNodesKeys)
{
  Params p;
  EXPECT_THROW(loadParamsYaml(writeTemp("node_key.yaml", "map_join_threshold: 0.2\nqueue_size: 3\n"), p),
               std::invalid_argument);
  EXPECT_THROW(loadParamsYaml(writeTemp("node_old_key.yaml", "transport: compressed\n"), p), std::invalid_argument);
}

TEST(NodeConfig, AFileOfBothRegistriesIsReadIntoEach)
{
  NodeConfig config;
  omni_topo_slam_ros::loadConfigYaml(
      writeTemp("both.yaml", "map_join_threshold: 0.2\nqueue_size: 3\nmap_frame: odom\nbase_frame: base\n"), config);
  EXPECT_DOUBLE_EQ(config.params.map.join_threshold, 0.2);
  EXPECT_EQ(config.node.queue_size, 3);
  EXPECT_EQ(config.node.map_frame, "odom");
  EXPECT_EQ(config.node.base_frame, "base");
  // Untouched keys keep their values.
  EXPECT_EQ(config.node.tf_timeout, NodeParams{}.tf_timeout);
  EXPECT_EQ(config.params.gtm.k, Params{}.gtm.k);
}

TEST(NodeConfig, UnknownKeysAndBadValuesAreRefusedAndLeaveTheConfigUnchanged)
{
  NodeConfig config;
  const std::string before = printed(config);
  try
  {
    omni_topo_slam_ros::loadConfigYaml(writeTemp("typo.yaml", "queue_size: 3\nqueue_sise: 4\n"), config);
    ADD_FAILURE() << "an unknown key was accepted";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_TRUE(contains(e.what(), "unknown parameter 'queue_sise'")) << e.what();
  }
  try
  {
    omni_topo_slam_ros::loadConfigYaml(writeTemp("bad.yaml", "map_join_threshold: 0.2\ntf_timeout: soon\n"), config);
    ADD_FAILURE() << "a text for a number was accepted";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_TRUE(contains(e.what(), "tf_timeout")) << e.what();
  }
  EXPECT_EQ(printed(config), before);
}

TEST(NodeConfig, TheOldTransportKeyIsReadAsImageTransportWithAWarning)
{
  std::vector<std::string> warnings;
  setLogSink([&warnings](LogLevel level, const std::string& message) {
    if (level == LogLevel::Warn)
      warnings.push_back(message);
  });
  NodeConfig config;
  omni_topo_slam_ros::loadConfigYaml(writeTemp("old_key.yaml", "transport: compressed\n"), config);
  EXPECT_EQ(config.node.image_transport, "compressed");
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_TRUE(contains(warnings[0], "'transport'")) << warnings[0];
  EXPECT_TRUE(contains(warnings[0], "deprecated")) << warnings[0];
  EXPECT_TRUE(contains(warnings[0], "image_transport")) << warnings[0];
  // Both keys: the same value is accepted, two values are refused naming both.
  NodeConfig same;
  omni_topo_slam_ros::loadConfigYaml(
      writeTemp("both_same.yaml", "transport: compressed\nimage_transport: compressed\n"), same);
  EXPECT_EQ(same.node.image_transport, "compressed");
  NodeConfig both;
  try
  {
    omni_topo_slam_ros::loadConfigYaml(writeTemp("both_differ.yaml", "transport: compressed\nimage_transport: raw\n"),
                                       both);
    ADD_FAILURE() << "two values for one parameter were accepted";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_TRUE(contains(e.what(), "'transport'")) << e.what();
    EXPECT_TRUE(contains(e.what(), "'image_transport'")) << e.what();
  }
  // An old key of the core's in the same file is read too.
  NodeConfig mixed;
  omni_topo_slam_ros::loadConfigYaml(writeTemp("old_keys.yaml", "transport: compressed\njoin_threshold: 0.2\n"), mixed);
  EXPECT_EQ(mixed.node.image_transport, "compressed");
  EXPECT_DOUBLE_EQ(mixed.params.map.join_threshold, 0.2);
  setLogSink(nullptr);
}

TEST(NodeConfig, WrittenYamlReadsBackIdentically)
{
  NodeConfig config;
  config.params.features.max_features = 777;
  config.node.queue_size = 9;
  config.node.place_frame = "";
  config.node.tf_timeout = 0.25;
  std::ostringstream os;
  omni_topo_slam_ros::writeConfigYaml(config, os);
  NodeConfig back;
  omni_topo_slam_ros::loadConfigYaml(writeTemp("roundtrip.yaml", os.str()), back);
  EXPECT_EQ(printed(back), printed(config));
  EXPECT_EQ(back.node.queue_size, 9);
}
