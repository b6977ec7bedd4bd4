#include "omni_topo_slam/core/params.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "omni_topo_slam/core/log.h"

namespace omni_topo_slam
{
std::string paramToString(bool v)
{
  return v ? "true" : "false";
}

std::string paramToString(int v)
{
  return std::to_string(v);
}

std::string paramToString(double v)
{
  std::ostringstream os;
  os << v;
  return os.str();
}

std::string paramToString(const std::string& v)
{
  return v;
}

std::string paramToString(GtmThreshold v)
{
  return v == GtmThreshold::Mean ? "mean" : "median";
}

std::string paramToString(GtmAdjacency v)
{
  return v == GtmAdjacency::Undirected ? "undirected" : "directed";
}

std::string paramToString(GtmGrouping v)
{
  return v == GtmGrouping::All ? "all" : "region";
}

namespace
{
[[noreturn]] void badValue(const std::string& key, const std::string& text, const char* expected)
{
  throw std::invalid_argument("parameter '" + key + "': '" + text + "' is not " + expected);
}
}  // namespace

void paramFromString(const std::string& key, const std::string& text, bool& v)
{
  if (text == "true" || text == "True" || text == "1")
    v = true;
  else if (text == "false" || text == "False" || text == "0")
    v = false;
  else
    badValue(key, text, "a boolean (true/false)");
}

void paramFromString(const std::string& key, const std::string& text, int& v)
{
  std::size_t used = 0;
  try
  {
    const long value = std::stol(text, &used);
    if (used == text.size() && value >= std::numeric_limits<int>::min() && value <= std::numeric_limits<int>::max())
    {
      v = static_cast<int>(value);
      return;
    }
  }
  catch (const std::exception&)
  {
  }
  badValue(key, text, "an integer");
}

void paramFromString(const std::string& key, const std::string& text, double& v)
{
  std::size_t used = 0;
  try
  {
    const double value = std::stod(text, &used);
    if (used == text.size() && std::isfinite(value))
    {
      v = value;
      return;
    }
  }
  catch (const std::exception&)
  {
  }
  badValue(key, text, "a finite number");
}

void paramFromString(const std::string&, const std::string& text, std::string& v)
{
  v = text;
}

void paramFromString(const std::string& key, const std::string& text, GtmThreshold& v)
{
  if (text == "median")
    v = GtmThreshold::Median;
  else if (text == "mean")
    v = GtmThreshold::Mean;
  else
    badValue(key, text, "one of: median, mean");
}

void paramFromString(const std::string& key, const std::string& text, GtmAdjacency& v)
{
  if (text == "directed")
    v = GtmAdjacency::Directed;
  else if (text == "undirected")
    v = GtmAdjacency::Undirected;
  else
    badValue(key, text, "one of: directed, undirected");
}

void paramFromString(const std::string& key, const std::string& text, GtmGrouping& v)
{
  if (text == "region")
    v = GtmGrouping::Region;
  else if (text == "all")
    v = GtmGrouping::All;
  else
    badValue(key, text, "one of: region, all");
}

double paramToNumber(bool)
{
  return NAN;
}

double paramToNumber(int v)
{
  return v;
}

double paramToNumber(double v)
{
  return v;
}

double paramToNumber(const std::string&)
{
  return NAN;
}

double paramToNumber(GtmThreshold)
{
  return NAN;
}

double paramToNumber(GtmAdjacency)
{
  return NAN;
}

double paramToNumber(GtmGrouping)
{
  return NAN;
}

namespace
{
std::string joined(const std::vector<std::string>& items)
{
  std::string out;
  for (const auto& item : items)
    out += (out.empty() ? "" : ", ") + item;
  return out;
}
}  // namespace

void checkParam(const ParamInfo& info, double number, const std::string& text)
{
  if (!std::isnan(number) && (number < info.min || number > info.max))
  {
    throw std::invalid_argument(std::string("parameter '") + info.key + "' = " + text + " is out of range [" +
                                paramToString(info.min) + ", " + paramToString(info.max) + "] (" + info.doc + ")");
  }
  if (!info.choices.empty() && std::find(info.choices.begin(), info.choices.end(), text) == info.choices.end())
    throw std::invalid_argument(std::string("parameter '") + info.key + "' = '" + text +
                                "' is not one of: " + joined(info.choices));
}

void validate(const Params& params)
{
  checkParamRanges(params);
  if (params.map.recompute_threshold > params.map.join_threshold)
    throw std::invalid_argument(
        "parameter 'map_recompute_threshold' (" + paramToString(params.map.recompute_threshold) +
        ") must not exceed 'map_join_threshold' (" + paramToString(params.map.join_threshold) + ")");
  if (params.runtime.mode == "localization" && params.runtime.database.empty())
    throw std::invalid_argument(
        "parameter 'mode' is localization but 'database' is empty: localisation needs the "
        "map of a database");
  if (params.runtime.mode == "localization" && params.runtime.new_map)
    throw std::invalid_argument(
        "parameters 'mode' localization and 'new_map' exclude each other: a new map is "
        "empty, there is nothing to localise on");
}

void printParam(const ParamInfo& info, const std::string& text, std::ostream& os)
{
  os << "  " << info.key << " = " << text;
  if (*info.unit && std::string(info.unit) != "bool" && std::string(info.unit) != "text")
    os << " [" << info.unit << "]";
  os << "\n";
}

void writeParamYaml(const ParamInfo& info, const std::string& text, bool quoted, const std::string& section,
                    std::ostream& os)
{
  if (!section.empty())
    os << "\n# --- " << section << "\n";
  os << "# " << info.doc;
  const std::string unit = info.unit;
  if (!unit.empty() && unit != "bool" && unit != "text")
    os << " [" << unit << "]";
  if (std::isfinite(info.min))
    os << "; range " << paramToString(info.min) << " .. " << paramToString(info.max);
  if (!info.choices.empty())
    os << "; one of: " << joined(info.choices);
  os << "\n" << info.key << ": " << (quoted ? "\"" + text + "\"" : text) << "\n";
}

void writeParamsYaml(const Params& params, std::ostream& os)
{
  // A section comment before the first key of each group.
  const std::map<std::string, std::string> sections = {
    { "feature_width", "Features: MSER regions described by upright SIFT" },
    { "segmentation_enabled", "Segmentation: JSEG colour-texture regions" },
    { "match_max_distance", "Matching: FLANN KD-tree over 128-D SIFT descriptors" },
    { "gtm_enabled", "Outlier rejection: Graph Transformation Matching" },
    { "verify_enabled", "Panoramic verification: one azimuth shift (the heading change) up to parallax" },
    { "map_join_threshold", "Topological map (Valgren's representatives)" },
    { "process_every_n", "Runtime: frame skipping, mode, database" },
  };
  os << "# omni_topo_slam parameters: every key, its default, unit and meaning.\n"
        "# Load into the node's private namespace (launch/topo_slam.launch does) or pass to\n"
        "# topo_slam_offline --config. Regenerate with: topo_slam_offline --dump-config\n";
  writeParamsYamlEntries(params, sections, os);
}

const std::vector<RenamedParam>& renamedParams()
{
  // Old key -> new key (doc/ros_guide.md, "Renamed parameters", lists the same and the node's).
  static const std::vector<RenamedParam> renamed = {
    { "mser_delta", "feature_mser_delta" },
    { "mser_min_area", "feature_mser_min_area" },
    { "mser_max_area", "feature_mser_max_area" },
    { "mser_max_variation", "feature_mser_max_variation" },
    { "mser_noise_floor", "feature_mser_noise_floor" },
    { "mser_fine_delta", "feature_mser_fine_delta" },
    { "mser_fine_min_area", "feature_mser_fine_min_area" },
    { "mser_fine_below", "feature_mser_fine_below" },
    { "mser_fine_texture", "feature_mser_fine_texture" },
    { "max_features", "feature_max_count" },
    { "jseg_quantize_threshold", "segmentation_quantize_threshold" },
    { "jseg_max_classes", "segmentation_max_classes" },
    { "jseg_num_scales", "segmentation_num_scales" },
    { "jseg_peer_group_window", "segmentation_peer_group_window" },
    { "jseg_merge_threshold", "segmentation_merge_threshold" },
    { "kdtree_trees", "match_kdtree_trees" },
    { "kdtree_checks", "match_kdtree_checks" },
    { "rank_checks", "match_rank_checks" },
    { "rank_views", "match_rank_views" },
    { "join_threshold", "map_join_threshold" },
    { "recompute_threshold", "map_recompute_threshold" },
    { "min_features", "map_min_features" },
    { "max_member_features", "map_max_member_features" },
    { "max_candidates", "map_max_candidates" },
    { "revisit_candidates", "map_revisit_candidates" },
    { "loop_consistency", "map_loop_consistency" },
    { "member_checks", "map_member_checks" },
    { "member_anchor", "map_member_anchor" },
    { "established_gap", "map_established_gap" },
    { "jump_margin", "map_jump_margin" },
    { "loop_min_coverage", "map_loop_min_coverage" },
    { "absorb_duplicates", "map_absorb_duplicates" },
  };
  return renamed;
}

ParamTexts readParamTexts(const std::string& path, const std::vector<RenamedParam>& renamed)
{
  YAML::Node root;
  try
  {
    root = YAML::LoadFile(path);
  }
  catch (const YAML::Exception& e)
  {
    throw std::runtime_error("cannot read parameter file '" + path + "': " + e.what());
  }
  if (root.IsNull())
    return {};
  if (!root.IsMap())
    throw std::invalid_argument("parameter file '" + path + "' is not a map of key: value");
  for (const RenamedParam& r : renamed)
  {
    const YAML::Node old_node = root[r.old_key];
    if (!old_node)
      continue;
    const YAML::Node new_node = root[r.new_key];
    if (new_node && !(new_node.IsScalar() && old_node.IsScalar() && new_node.Scalar() == old_node.Scalar()))
      throw std::invalid_argument(std::string("parameters '") + r.old_key + "' and '" + r.new_key + "' in '" + path +
                                  "' disagree: '" + r.old_key + "' is the old name of '" + r.new_key + "', remove it");
    log(LogLevel::Warn, std::string("parameter '") + r.old_key + "' in '" + path + "' is deprecated: it is read as '" +
                            r.new_key + "', rename it");
    if (!new_node)
      root[r.new_key] = old_node;
    root.remove(r.old_key);
  }
  ParamTexts texts;
  for (const auto& entry : root)
  {
    const auto key = entry.first.as<std::string>();
    if (!entry.second.IsScalar())
      throw std::invalid_argument("parameter '" + key + "' in '" + path + "' is not a single value");
    texts[key] = entry.second.Scalar();
  }
  return texts;
}

void refuseUnknownParams(const ParamTexts& texts, const std::string& path)
{
  if (!texts.empty())
    throw std::invalid_argument("unknown parameter '" + texts.begin()->first + "' in '" + path + "'");
}

void loadParamsYaml(const std::string& path, Params& params)
{
  ParamTexts texts = readParamTexts(path, renamedParams());
  Params updated = params;
  takeParamTexts(texts, updated);
  refuseUnknownParams(texts, path);
  params = updated;
}

std::vector<std::string> yamlKeys(const std::string& path)
{
  std::vector<std::string> keys;
  const YAML::Node root = YAML::LoadFile(path);
  for (const auto& entry : root)
    keys.push_back(entry.first.as<std::string>());
  return keys;
}

}  // namespace omni_topo_slam
