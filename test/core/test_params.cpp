// The parameter registry, config/default.yaml and validation agree.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "omni_topo_slam/core/log.h"
#include "omni_topo_slam/core/params.h"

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

TEST(Params, DefaultYamlHoldsExactlyTheRegistryKeysInOrder)
{
  EXPECT_EQ(yamlKeys(kDefaultYaml), paramKeys());
}

TEST(Params, DefaultYamlValuesAreTheStructDefaults)
{
  Params from_yaml;
  // Start from values that differ from every default so that each key must be read.
  from_yaml.features.width = 333;
  from_yaml.map.join_threshold = 0.99;
  from_yaml.gtm.threshold = GtmThreshold::Mean;
  from_yaml.runtime.image_transport = "compressed";
  loadParamsYaml(kDefaultYaml, from_yaml);
  EXPECT_EQ(printed(from_yaml), printed(Params{}));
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
    FAIL() << "validate accepted join_threshold = 1.5";
  }
  catch (const std::invalid_argument& e)
  {
    const std::string what = e.what();
    EXPECT_NE(what.find("join_threshold"), std::string::npos) << what;
    EXPECT_NE(what.find("[0, 1]"), std::string::npos) << what;
  }
  p = Params{};
  p.gtm.k = 0;
  EXPECT_THROW(validate(p), std::invalid_argument);
  p = Params{};
  p.runtime.image_transport = "theora";
  EXPECT_THROW(validate(p), std::invalid_argument);
  p = Params{};
  p.runtime.map_frame = "map";  // without base_frame
  EXPECT_THROW(validate(p), std::invalid_argument);
}

TEST(Params, YamlWithUnknownKeyOrBadValueIsRefusedAndLeavesParamsUnchanged)
{
  Params p;
  const std::string before = printed(p);
  EXPECT_THROW(loadParamsYaml(writeTemp("unknown.yaml", "join_threshold: 0.2\njoin_treshold: 0.3\n"), p),
               std::invalid_argument);
  EXPECT_THROW(loadParamsYaml(writeTemp("bad.yaml", "join_threshold: 0.2\ngtm_k: five\n"), p), std::invalid_argument);
  EXPECT_EQ(printed(p), before);
  loadParamsYaml(writeTemp("good.yaml", "join_threshold: 0.2\ngtm_threshold: mean\n"), p);
  EXPECT_DOUBLE_EQ(p.map.join_threshold, 0.2);
  EXPECT_EQ(p.gtm.threshold, GtmThreshold::Mean);
}

TEST(Params, TheOldTransportKeyIsReadAsImageTransportWithAWarning)
{
  std::vector<std::string> warnings;
  setLogSink([&warnings](LogLevel level, const std::string& message) {
    if (level == LogLevel::Warn)
      warnings.push_back(message);
  });
  Params p;
  loadParamsYaml(writeTemp("old_key.yaml", "transport: compressed\n"), p);
  EXPECT_EQ(p.runtime.image_transport, "compressed");
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("'transport'"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("deprecated"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("image_transport"), std::string::npos) << warnings[0];
  // Both keys: the same value is accepted, two values are refused naming both.
  Params same;
  loadParamsYaml(writeTemp("both_same.yaml", "transport: compressed\nimage_transport: compressed\n"), same);
  EXPECT_EQ(same.runtime.image_transport, "compressed");
  Params both;
  try
  {
    loadParamsYaml(writeTemp("both_differ.yaml", "transport: compressed\nimage_transport: raw\n"), both);
    ADD_FAILURE() << "two values for one parameter were accepted";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("'transport'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'image_transport'"), std::string::npos) << e.what();
  }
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
