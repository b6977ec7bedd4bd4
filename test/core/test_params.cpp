// The parameter registry, config/default.yaml and validation agree. config/default.yaml holds the
// keys of the core's registry and of the node's (ros/node_params.h, tested in test_node_params.cpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "omni_topo_slam/core/log.h"
#include "omni_topo_slam/core/params.h"
#include "omni_topo_slam/ros/node_params.h"

using namespace omni_topo_slam;

namespace
{
const std::string kDefaultYaml = std::string(OMNI_TOPO_SOURCE_DIR) + "/config/default.yaml";

std::string printed(const Params& p)
{
  std::ostringstream os;
  printParams(p, os);
  return os.str();
}

std::string writeTemp(const std::string& name, const std::string& text)
{
  const std::string path = testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}
}  // namespace

TEST(Params, DefaultYamlHoldsExactlyTheKeysOfBothRegistriesInOrder)
{
  // The core's keys, then the node's: a key of the file that neither registry knows, or a key of
  // either that the file lacks, fails here.
  std::vector<std::string> keys = paramKeys<Params>();
  const auto node_keys = paramKeys<omni_topo_slam_ros::NodeParams>();
  ASSERT_FALSE(node_keys.empty());
  keys.insert(keys.end(), node_keys.begin(), node_keys.end());
  EXPECT_EQ(yamlKeys(kDefaultYaml), keys);
  EXPECT_EQ(omni_topo_slam_ros::configKeys(), keys);
}

TEST(Params, DefaultYamlIsWhatDumpConfigWrites)
{
  std::ostringstream os;
  omni_topo_slam_ros::writeConfigYaml(omni_topo_slam_ros::NodeConfig{}, os);
  std::ifstream file(kDefaultYaml);
  std::stringstream text;
  text << file.rdbuf();
  EXPECT_EQ(text.str(), os.str()) << "regenerate config/default.yaml with topo_slam_offline --dump-config";
}

TEST(Params, DefaultYamlValuesAreTheStructDefaults)
{
  omni_topo_slam_ros::NodeConfig from_yaml;
  // Start from values that differ from every default so that each key must be read.
  from_yaml.params.features.width = 333;
  from_yaml.params.map.join_threshold = 0.99;
  from_yaml.params.gtm.threshold = GtmThreshold::Mean;
  from_yaml.node.image_transport = "compressed";
  from_yaml.node.queue_size = 17;
  omni_topo_slam_ros::loadConfigYaml(kDefaultYaml, from_yaml);
  std::ostringstream read, defaults;
  omni_topo_slam_ros::printConfig(from_yaml, read);
  omni_topo_slam_ros::printConfig(omni_topo_slam_ros::NodeConfig{}, defaults);
  EXPECT_EQ(read.str(), defaults.str());
}

TEST(Params, DefaultsAreValid)
{
  EXPECT_NO_THROW(validate(Params{}));
}

TEST(Params, OutOfRangeValueNamesParameterAndRange)
{
  Params p;
  p.map.join_threshold = 1.5;
  try
  {
    validate(p);
    FAIL() << "validate accepted map_join_threshold = 1.5";
  }
  catch (const std::invalid_argument& e)
  {
    const std::string what = e.what();
    EXPECT_NE(what.find("map_join_threshold"), std::string::npos) << what;
    EXPECT_NE(what.find("[0, 1]"), std::string::npos) << what;
  }
  p = Params{};
  p.gtm.k = 0;
  EXPECT_THROW(validate(p), std::invalid_argument);
  p = Params{};
  p.runtime.mode = "exploration";
  EXPECT_THROW(validate(p), std::invalid_argument);
  p = Params{};
  p.runtime.mode = "localization";
  p.runtime.database = "";  // localisation needs a database
  EXPECT_THROW(validate(p), std::invalid_argument);
}

TEST(Params, YamlWithUnknownKeyOrBadValueIsRefusedAndLeavesParamsUnchanged)
{
  Params p;
  const std::string before = printed(p);
  EXPECT_THROW(loadParamsYaml(writeTemp("unknown.yaml", "map_join_threshold: 0.2\njoin_treshold: 0.3\n"), p),
               std::invalid_argument);
  EXPECT_THROW(loadParamsYaml(writeTemp("bad.yaml", "map_join_threshold: 0.2\ngtm_k: five\n"), p),
               std::invalid_argument);
  EXPECT_EQ(printed(p), before);
  loadParamsYaml(writeTemp("good.yaml", "map_join_threshold: 0.2\ngtm_threshold: mean\n"), p);
  EXPECT_DOUBLE_EQ(p.map.join_threshold, 0.2);
  EXPECT_EQ(p.gtm.threshold, GtmThreshold::Mean);
}

TEST(Params, EachStagesKeysShareItsPrefix)
{
  // The runtime keys (frame skipping, mode, database) and panorama_wrap, which every stage reads, have
  // none; every other key names its stage.
  const std::vector<std::string> prefixes = { "feature_", "segmentation_", "match_", "gtm_", "verify_", "map_" };
  Params p;
  visitParams(p, [&](const ParamInfo& info, const auto& field) {
    const void* address = &field;
    const bool runtime =
        address >= static_cast<const void*>(&p.runtime) && address < static_cast<const void*>(&p.runtime + 1);
    const std::string key = info.key;
    if (runtime || key == "panorama_wrap")
      return;
    EXPECT_TRUE(std::any_of(prefixes.begin(), prefixes.end(), [&](const std::string& prefix) {
      return key.compare(0, prefix.size(), prefix) == 0;
    })) << key;
  });
  // Every old key is gone from the registry; its new key is in it.
  const auto keys = paramKeys();
  for (const RenamedParam& r : renamedParams())
  {
    EXPECT_EQ(std::count(keys.begin(), keys.end(), r.old_key), 0) << r.old_key;
    EXPECT_EQ(std::count(keys.begin(), keys.end(), r.new_key), 1) << r.new_key;
  }
}

TEST(Params, EveryOldKeyIsReadAsItsNewKeyWithAWarning)
{
  std::vector<std::string> warnings;
  setLogSink([&warnings](LogLevel level, const std::string& message) {
    if (level == LogLevel::Warn)
      warnings.push_back(message);
  });
  // Each old key alone, at the default value: accepted, one warning naming both keys.
  for (const RenamedParam& r : renamedParams())
  {
    std::string value;
    Params defaults;
    visitParams(defaults, [&](const ParamInfo& info, const auto& field) {
      if (info.key == std::string(r.new_key))
        value = paramToString(field);
    });
    warnings.clear();
    Params p;
    EXPECT_NO_THROW(loadParamsYaml(writeTemp("old_alone.yaml", std::string(r.old_key) + ": " + value + "\n"), p))
        << r.old_key;
    EXPECT_EQ(printed(p), printed(defaults)) << r.old_key;
    ASSERT_EQ(warnings.size(), 1u) << r.old_key;
    EXPECT_NE(warnings[0].find(std::string("'") + r.old_key + "'"), std::string::npos) << warnings[0];
    EXPECT_NE(warnings[0].find(std::string("'") + r.new_key + "'"), std::string::npos) << warnings[0];
    EXPECT_NE(warnings[0].find("deprecated"), std::string::npos) << warnings[0];
  }
  // Values given under old keys land in the new keys' fields, one per stage.
  Params p;
  loadParamsYaml(writeTemp("old_keys.yaml",
                           "mser_delta: 7\nmax_features: 900\njseg_max_classes: 16\nkdtree_trees: 2\n"
                           "join_threshold: 0.2\nabsorb_duplicates: false\n"),
                 p);
  EXPECT_EQ(p.features.mser_delta, 7);
  EXPECT_EQ(p.features.max_features, 900);
  EXPECT_EQ(p.segmentation.max_classes, 16);
  EXPECT_EQ(p.matching.kdtree_trees, 2);
  EXPECT_DOUBLE_EQ(p.map.join_threshold, 0.2);
  EXPECT_FALSE(p.map.absorb_duplicates);
  setLogSink(nullptr);
}

TEST(Params, AnOldKeyBesideItsNewKeyWithAnotherValueIsAnError)
{
  setLogSink([](LogLevel, const std::string&) {});
  Params same;
  loadParamsYaml(writeTemp("old_new_same.yaml", "join_threshold: 0.2\nmap_join_threshold: 0.2\n"), same);
  EXPECT_DOUBLE_EQ(same.map.join_threshold, 0.2);
  Params p;
  const std::string before = printed(p);
  try
  {
    loadParamsYaml(writeTemp("old_new_differ.yaml", "join_threshold: 0.2\nmap_join_threshold: 0.3\n"), p);
    ADD_FAILURE() << "an old key beside its new key with another value was accepted";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("'join_threshold'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'map_join_threshold'"), std::string::npos) << e.what();
  }
  EXPECT_EQ(printed(p), before);
  setLogSink(nullptr);
}

TEST(Params, WrittenYamlReadsBackIdentically)
{
  Params p;
  p.features.max_features = 777;
  p.runtime.database = "maps/x.db";
  std::ostringstream os;
  writeParamsYaml(p, os);
  Params back;
  loadParamsYaml(writeTemp("roundtrip.yaml", os.str()), back);
  EXPECT_EQ(printed(back), printed(p));
}
