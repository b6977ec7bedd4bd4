// The parameter registry, config/default.yaml and validation agree.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>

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
  from_yaml.runtime.transport = "compressed";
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
  p.runtime.transport = "theora";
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
