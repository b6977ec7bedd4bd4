// Tests of the ROS parameter loader against a live parameter server (run by param_loader.test).
#include <algorithm>
#include <string>

#include <gtest/gtest.h>
#include <ros/ros.h>

#include "omni_topo_slam/ros/param_loader.h"

using namespace omni_topo_slam_ros;

namespace
{
/// A private namespace of its own for each test.
ros::NodeHandle freshNamespace(const std::string& name)
{
  ros::NodeHandle pnh("~" + name);
  pnh.deleteParam("");
  return pnh;
}

/// Every parameter of both registries as text, in order.
std::vector<std::string> asText(const NodeConfig& config)
{
  std::vector<std::string> out;
  const auto add = [&out](const omni_topo_slam::ParamInfo& info, const auto& value) {
    out.push_back(std::string(info.key) + "=" + omni_topo_slam::paramToString(value));
  };
  omni_topo_slam::visitParams(config.params, add);
  visitParams(config.node, add);
  return out;
}

/// The message of the std::invalid_argument thrown by readParams, or "" if it did not throw.
std::string readError(const ros::NodeHandle& pnh)
{
  try
  {
    readParams(pnh);
  }
  catch (const std::invalid_argument& e)
  {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(ReadParams, AnEmptyNamespaceGivesTheStructDefaults)
{
  const ros::NodeHandle pnh = freshNamespace("empty");
  EXPECT_EQ(asText(readParams(pnh)), asText(NodeConfig{}));
}

TEST(ReadParams, EveryScalarTypeIsAccepted)
{
  ros::NodeHandle pnh = freshNamespace("types");
  pnh.setParam("feature_mser_max_variation", 1);  // int for a double
  pnh.setParam("feature_mser_delta", 7.0);        // integral double for an int
  pnh.setParam("panorama_wrap", false);           // bool
  pnh.setParam("feature_equalize", 0);            // 0/1 for a bool
  pnh.setParam("gtm_threshold", "mean");          // text choice
  pnh.setParam("image_transport", "compressed");
  pnh.setParam("database", "maps/lab.db");
  pnh.setParam("map_join_threshold", 0.1);  // not exact in binary: must survive the text form
  pnh.setParam("map_recompute_threshold", 0.1);
  pnh.setParam("tf_timeout", 1);  // int for a double of the node's
  const NodeConfig config = readParams(pnh);
  const omni_topo_slam::Params& p = config.params;
  EXPECT_EQ(p.features.mser_max_variation, 1.0);
  EXPECT_EQ(p.features.mser_delta, 7);
  EXPECT_FALSE(p.map.wrap);
  EXPECT_FALSE(p.features.equalize);
  EXPECT_EQ(p.gtm.threshold, omni_topo_slam::GtmThreshold::Mean);
  EXPECT_EQ(config.node.image_transport, "compressed");
  EXPECT_EQ(config.node.tf_timeout, 1.0);
  EXPECT_EQ(p.runtime.database, "maps/lab.db");
  EXPECT_EQ(p.map.join_threshold, 0.1);
  EXPECT_EQ(p.map.recompute_threshold, 0.1);
  // Untouched keys keep their defaults.
  EXPECT_EQ(p.matching.kdtree_trees, omni_topo_slam::Params{}.matching.kdtree_trees);
  EXPECT_EQ(config.node.queue_size, NodeParams{}.queue_size);
}

TEST(ReadParams, OutOfRangeValuesNameTheParameterAndItsRange)
{
  ros::NodeHandle pnh = freshNamespace("range");
  pnh.setParam("queue_size", 0);
  std::string error = readError(pnh);
  EXPECT_NE(error.find("queue_size"), std::string::npos) << error;
  EXPECT_NE(error.find("[1, 1000]"), std::string::npos) << error;

  pnh = freshNamespace("range_tf");
  pnh.setParam("tf_timeout", -0.5);
  error = readError(pnh);
  EXPECT_NE(error.find("tf_timeout"), std::string::npos) << error;
  EXPECT_NE(error.find("[0, 10]"), std::string::npos) << error;

  pnh = freshNamespace("range_core");
  pnh.setParam("map_join_threshold", 2.0);
  error = readError(pnh);
  EXPECT_NE(error.find("map_join_threshold"), std::string::npos) << error;
  EXPECT_NE(error.find("[0, 1]"), std::string::npos) << error;
}

TEST(ReadParams, WrongTypesAndChoicesNameTheParameter)
{
  ros::NodeHandle pnh = freshNamespace("type_error");
  pnh.setParam("feature_mser_delta", 5.5);
  std::string error = readError(pnh);
  EXPECT_NE(error.find("feature_mser_delta"), std::string::npos) << error;
  EXPECT_NE(error.find("integer"), std::string::npos) << error;

  pnh = freshNamespace("choice_error");
  pnh.setParam("image_transport", "theora");
  error = readError(pnh);
  EXPECT_NE(error.find("image_transport"), std::string::npos) << error;
  EXPECT_NE(error.find("raw"), std::string::npos) << error;

  pnh = freshNamespace("list_error");
  pnh.setParam("match_kdtree_checks", std::vector<int>{ 1, 2 });
  error = readError(pnh);
  EXPECT_NE(error.find("match_kdtree_checks"), std::string::npos) << error;
  EXPECT_NE(error.find("single value"), std::string::npos) << error;

  pnh = freshNamespace("bool_error");
  pnh.setParam("gtm_enabled", "sometimes");
  error = readError(pnh);
  EXPECT_NE(error.find("gtm_enabled"), std::string::npos) << error;
}

TEST(ReadParams, CrossParameterRulesAreChecked)
{
  ros::NodeHandle pnh = freshNamespace("cross");
  pnh.setParam("map_frame", "map");  // base_frame missing
  std::string error = readError(pnh);
  EXPECT_NE(error.find("base_frame"), std::string::npos) << error;
  pnh.setParam("base_frame", "base_link");
  EXPECT_EQ(readError(pnh), "");
  // A rule of the core's registry.
  pnh = freshNamespace("cross_core");
  pnh.setParam("map_recompute_threshold", 0.5);
  pnh.setParam("map_join_threshold", 0.2);
  error = readError(pnh);
  EXPECT_NE(error.find("map_recompute_threshold"), std::string::npos) << error;
}

TEST(ReadParams, TheOldTransportKeyIsReadAsImageTransportAndReported)
{
  ros::NodeHandle pnh = freshNamespace("renamed");
  pnh.setParam("transport", "compressed");
  std::vector<std::string> deprecated;
  EXPECT_EQ(readParams(pnh, &deprecated).node.image_transport, "compressed");
  EXPECT_EQ(deprecated, std::vector<std::string>{ "transport" });
  EXPECT_TRUE(unknownParams(pnh).empty());
  // Beside the new key: the same value is fine, another one is refused naming both keys.
  pnh.setParam("image_transport", "compressed");
  EXPECT_EQ(readParams(pnh).node.image_transport, "compressed");
  pnh.setParam("image_transport", "raw");
  const std::string error = readError(pnh);
  EXPECT_NE(error.find("'transport'"), std::string::npos) << error;
  EXPECT_NE(error.find("'image_transport'"), std::string::npos) << error;
}

TEST(ReadParams, OldStageKeysAreReadAsTheirNewKeysAndReported)
{
  ros::NodeHandle pnh = freshNamespace("renamed_stage");
  pnh.setParam("join_threshold", 0.2);
  pnh.setParam("mser_delta", 7);
  std::vector<std::string> deprecated;
  const omni_topo_slam::Params p = readParams(pnh, &deprecated).params;
  EXPECT_DOUBLE_EQ(p.map.join_threshold, 0.2);
  EXPECT_EQ(p.features.mser_delta, 7);
  std::sort(deprecated.begin(), deprecated.end());
  EXPECT_EQ(deprecated, (std::vector<std::string>{ "join_threshold", "mser_delta" }));
  EXPECT_TRUE(unknownParams(pnh).empty());
  // Beside the new key: the same value is fine, another one is refused naming both keys.
  pnh.setParam("map_join_threshold", 0.2);
  EXPECT_DOUBLE_EQ(readParams(pnh).params.map.join_threshold, 0.2);
  pnh.setParam("map_join_threshold", 0.3);
  const std::string error = readError(pnh);
  EXPECT_NE(error.find("'join_threshold'"), std::string::npos) << error;
  EXPECT_NE(error.find("'map_join_threshold'"), std::string::npos) << error;
}

TEST(UnknownParams, ListsTyposButNotKnownKeysOrNestedNamespaces)
{
  ros::NodeHandle pnh = freshNamespace("unknown");
  pnh.setParam("join_treshold", 0.2);
  pnh.setParam("queue_size", 3);     // the node's registry
  pnh.setParam("gtm_k", 4);          // the core's
  pnh.setParam("transport", "raw");  // an old key
  pnh.setParam("nested/whatever", 1);
  const std::vector<std::string> unknown = unknownParams(pnh);
  ASSERT_EQ(unknown.size(), 1u);
  EXPECT_EQ(unknown[0], pnh.resolveName("join_treshold"));
}

TEST(LoadParams, ReturnsWhatReadParamsReadsAndRethrowsItsErrors)
{
  ros::NodeHandle pnh = freshNamespace("load");
  pnh.setParam("map_max_candidates", 3);
  EXPECT_EQ(loadParams(pnh).params.map.max_candidates, 3);
  pnh.setParam("map_max_candidates", -1);
  EXPECT_THROW(loadParams(pnh), std::invalid_argument);
}

TEST(XmlRpcToString, DoublesKeepFullPrecision)
{
  for (const double v : { 0.1, 1.0 / 3.0, 1e-7, 123456.789 })
  {
    double parsed = 0.0;
    omni_topo_slam::paramFromString("x", xmlRpcToString("x", XmlRpc::XmlRpcValue(v)), parsed);
    EXPECT_EQ(parsed, v);
  }
  EXPECT_EQ(xmlRpcToString("x", XmlRpc::XmlRpcValue(true)), "true");
  EXPECT_EQ(xmlRpcToString("x", XmlRpc::XmlRpcValue(-4)), "-4");
  EXPECT_EQ(xmlRpcToString("x", XmlRpc::XmlRpcValue(std::string("a b"))), "a b");
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "param_loader_test");
  ros::NodeHandle keep_alive;
  return RUN_ALL_TESTS();
}
