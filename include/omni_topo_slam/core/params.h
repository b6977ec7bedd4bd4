/**
 * @file params.h
 * @brief Every parameter of omni_topo_slam's core, declared once.
 *
 * Each stage's parameter struct lives with its stage (FeatureParams in features/mser_sift.h,
 * JsegParams in segmentation/jseg.h, MatchParams in matching/descriptor_index.h, GtmParams in
 * matching/gtm.h, VerifyParams in matching/panoramic_verification.h, MapParams in
 * mapping/place_graph.h), which never includes this file; this file gathers them. Defaults live
 * in the structs' initialisers, each field's comment names its key. visitParams() lists each
 * parameter with its key, unit, one line of meaning (its only description) and its allowed
 * range; the YAML loader, the ROS parameter loader,
 * the start-up echo, validation and the test that compares config/default.yaml with the structs
 * all walk that one list.
 *
 * The keys only the node reads (input topic, queue, tf, rate bound, map services, diagnostics)
 * are the ROS layer's, described the same way in ros/node_params.h. The templates below
 * (checkParamRanges, paramKeys, printParams, writeParamsYamlEntries, takeParamTexts) serve any
 * struct that has a visitParams() overload, so both registries share them.
 */
#pragma once

#include <limits>
#include <map>
#include <ostream>
#include <string>
#include <type_traits>
#include <vector>

#include "omni_topo_slam/core/features/mser_sift.h"
#include "omni_topo_slam/core/mapping/place_graph.h"
#include "omni_topo_slam/core/matching/descriptor_index.h"
#include "omni_topo_slam/core/matching/gtm.h"
#include "omni_topo_slam/core/matching/panoramic_verification.h"
#include "omni_topo_slam/core/segmentation/jseg.h"

namespace omni_topo_slam
{
/**
 * @brief What both front ends (the node and topo_slam_offline) read around the pipeline: frame
 * skipping, the mode, the database and its pictures. Each field is one parameter of the registry;
 * its key (in the comment), unit, meaning and range are in visitParams() below. The node's own
 * keys are in ros/node_params.h.
 */
struct RuntimeParams
{
  int process_every_n = 1;                                   ///< process_every_n
  std::string mode = "mapping";                              ///< mode
  std::string database = "$ROS_HOME/omni_topo_slam/map.db";  ///< database
  bool new_map = false;                                      ///< new_map
  bool read_only = false;                                    ///< read_only
  double database_max_mb = 0.0;                              ///< database_max_mb
  int thumbnail_width = 320;                                 ///< thumbnail_width
};

/** @brief All parameters. */
struct Params
{
  FeatureParams features;
  JsegParams segmentation;
  MatchParams matching;
  GtmParams gtm;
  VerifyParams verify;
  MapParams map;
  RuntimeParams runtime;
};

/** @brief Static description of one parameter. */
struct ParamInfo
{
  const char* key;                                        ///< flat name: YAML key and ROS private parameter name
  const char* unit;                                       ///< unit or "" for plain numbers, "bool", "text"
  const char* doc;                                        ///< one line of meaning
  double min = -std::numeric_limits<double>::infinity();  ///< numbers: smallest allowed
  double max = std::numeric_limits<double>::infinity();   ///< numbers: largest allowed
  std::vector<std::string> choices = {};                  ///< texts: allowed values (empty = any)
};

/**
 * @brief Calls `visit(const ParamInfo&, T& field)` for every parameter, in YAML order.
 * T is bool, int, double, std::string, GtmThreshold, GtmAdjacency or GtmGrouping. Works on const and non-const Params.
 */
template <class P, class Visitor, std::enable_if_t<std::is_same_v<std::remove_const_t<P>, Params>, int> = 0>
void visitParams(P& p, Visitor&& visit)
{
  constexpr double inf = std::numeric_limits<double>::infinity();
  // Features
  visit(ParamInfo{ "feature_width", "px", "features are extracted on the frame resized to this width (0 = as is)", 0,
                   16384 },
        p.features.width);
  visit(ParamInfo{ "feature_mser_delta", "grey levels", "MSER stability step", 1, 255 }, p.features.mser_delta);
  visit(ParamInfo{ "feature_mser_min_area", "px", "smallest MSER region at the feature scale", 1, 1e6 },
        p.features.mser_min_area);
  visit(ParamInfo{ "feature_mser_max_area", "fraction", "largest MSER region as a fraction of the image area", 1e-5,
                   1.0 },
        p.features.mser_max_area);
  visit(ParamInfo{ "feature_mser_max_variation", "ratio", "MSER maximal relative area variation", 0.01, 10.0 },
        p.features.mser_max_variation);
  visit(ParamInfo{ "feature_mser_noise_floor", "noise sigmas",
                   "MSER steps stay at least this many times the noise of the frame's flattest areas, by bounding "
                   "the equalisation's gain or raising the step (0 = off)",
                   0.0, 100.0 },
        p.features.noise_floor);
  visit(ParamInfo{ "feature_mser_fine_delta", "grey levels",
                   "MSER stability step of a second, finer pass on frames with few features (0 = no second pass)", 0,
                   255 },
        p.features.fine_delta);
  visit(ParamInfo{ "feature_mser_fine_min_area", "px", "smallest MSER region of the second pass, at the feature scale",
                   1, 1e6 },
        p.features.fine_min_area);
  visit(ParamInfo{ "feature_mser_fine_below", "count",
                   "the second pass runs when the first keeps fewer features than this (0 = never)", 0, 1e6 },
        p.features.fine_below);
  visit(
      ParamInfo{
          "feature_mser_fine_texture", "fraction",
          "frames where less than this share of 24 px blocks (per 1024 px of width) shows structure get only the finer pass "
          "(0 = always the first pass first)",
          0.0, 1.0 },
      p.features.fine_texture);
  visit(ParamInfo{ "feature_max_count", "count", "keep at most this many features per frame (0 = all)", 0, 1e6 },
        p.features.max_features);
  visit(ParamInfo{ "feature_equalize", "bool", "contrast-normalise the grey image before MSER" }, p.features.equalize);
  visit(ParamInfo{ "feature_equalize_clip", "ratio",
                   "contrast limit of the equalisation, bounds the gain on dark frames (0 = unlimited)", 0.0, 100.0 },
        p.features.equalize_clip);
  visit(ParamInfo{ "feature_mask_bottom", "fraction",
                   "rows at the bottom of the panorama without features (ground, robot body)", 0.0, 0.9 },
        p.features.mask_bottom);
  visit(ParamInfo{ "feature_affine_patches", "bool",
                   "SIFT on each region's affine-normalised patch (false: an upright circle on the image)" },
        p.features.affine_patches);
  // Segmentation (JSEG)
  visit(ParamInfo{ "segmentation_enabled", "bool", "group features by JSEG colour-texture region" },
        p.segmentation.enabled);
  visit(ParamInfo{ "segmentation_scale", "ratio",
                   "JSEG runs on the frame resized by this (of feature_width, for a wider frame)", 0.05, 1.0 },
        p.segmentation.scale);
  visit(ParamInfo{ "segmentation_quantize_threshold", "squared LUV distance",
                   "colour-quantisation merge threshold (0 = automatic)", 0, 600 },
        p.segmentation.quantize_threshold);
  visit(ParamInfo{ "segmentation_max_classes", "count", "most colour classes after quantisation", 2, 64 },
        p.segmentation.max_classes);
  visit(ParamInfo{ "segmentation_num_scales", "count",
                   "J-image scales counted down from the starting scale (0 = automatic = 1)", 0, 6 },
        p.segmentation.num_scales);
  visit(ParamInfo{ "segmentation_peer_group_window", "px", "peer-group filter window (0 = off, else 3, 5 or 7)", 0, 7 },
        p.segmentation.peer_group_window);
  visit(ParamInfo{ "segmentation_merge_threshold", "histogram distance", "adjacent regions closer than this are merged",
                   0.0, 1.5 },
        p.segmentation.merge_threshold);
  // Matching
  visit(ParamInfo{ "match_max_distance", "SIFT L2", "largest descriptor distance of a tentative match", 1, 2000 },
        p.matching.max_distance);
  visit(ParamInfo{ "match_ratio", "ratio", "Lowe ratio test (1 = off)", 0.1, 1.0 }, p.matching.ratio);
  visit(ParamInfo{ "match_kdtree_trees", "count", "randomised KD-trees in the FLANN index", 1, 32 },
        p.matching.kdtree_trees);
  visit(ParamInfo{ "match_kdtree_checks", "count", "leaves visited per FLANN query", 1, 4096 },
        p.matching.kdtree_checks);
  visit(ParamInfo{ "match_rank_checks", "count",
                   "leaves visited per query of the place index that ranks candidate places", 1, 4096 },
        p.matching.rank_checks);
  visit(
      ParamInfo{
          "match_rank_views", "count",
          "views per place in the index that ranks candidate places: the representative and the members that bound the place",
          1, 100 },
      p.matching.rank_views);
  // GTM
  visit(ParamInfo{ "gtm_enabled", "bool", "remove outlier matches with Graph Transformation Matching" }, p.gtm.enabled);
  visit(ParamInfo{ "gtm_k", "count", "neighbours per vertex of the GTM K-NN graphs", 1, 50 }, p.gtm.k);
  visit(ParamInfo{ "gtm_threshold",
                   "text",
                   "GTM distance threshold: median or mean of pair distances",
                   -inf,
                   inf,
                   { "median", "mean" } },
        p.gtm.threshold);
  visit(ParamInfo{ "gtm_adjacency",
                   "text",
                   "GTM K-NN graph: directed (GTM paper) or undirected",
                   -inf,
                   inf,
                   { "directed", "undirected" } },
        p.gtm.adjacency);
  visit(ParamInfo{ "gtm_grouping",
                   "text",
                   "GTM graphs: one per region of the frame, or one over all matches",
                   -inf,
                   inf,
                   { "region", "all" } },
        p.gtm.grouping);
  visit(ParamInfo{ "gtm_min_matches", "count", "region groups with fewer matches are dropped", 0, 1e6 },
        p.gtm.min_matches);
  // Panoramic verification
  visit(ParamInfo{ "verify_enabled", "bool",
                   "count only matches that agree on one azimuth shift (the heading change) up to parallax" },
        p.verify.enabled);
  visit(ParamInfo{ "verify_azimuth_tolerance", "deg", "azimuth residual a verified match may have", 0.1, 90.0 },
        p.verify.azimuth_tolerance);
  visit(ParamInfo{ "verify_vertical_tolerance", "fraction", "share of the image height a verified match's row may move",
                   0.001, 1.0 },
        p.verify.vertical_tolerance);
  visit(ParamInfo{ "verify_max_parallax", "deg", "largest azimuth parallax of the translation term (0 = a pure shift)",
                   0.0, 90.0 },
        p.verify.max_parallax);
  visit(ParamInfo{ "verify_before_gtm", "bool", "verify the tentative matches before GTM (else GTM's survivors)" },
        p.verify.before_gtm);
  visit(ParamInfo{ "verify_min_coverage", "fraction",
                   "share of the frame's textured 30-degree azimuth sectors that must hold a verified match, "
                   "else the place does not match (0 = off)",
                   0.0, 1.0 },
        p.verify.min_coverage);
  // Map
  visit(ParamInfo{ "map_join_threshold", "similarity", "join a place if C(frame, representative) >= this", 0.0, 1.0 },
        p.map.join_threshold);
  visit(ParamInfo{ "map_recompute_threshold", "similarity", "recompute the representative when this <= C <= N_R", 0.0,
                   1.0 },
        p.map.recompute_threshold);
  visit(ParamInfo{ "map_min_features", "count", "frames with fewer features stay in the current place", 0, 1e6 },
        p.map.min_features);
  visit(ParamInfo{ "map_max_member_features", "count", "members per place kept for representative updates", 1, 10000 },
        p.map.max_member_features);
  visit(
      ParamInfo{ "map_max_candidates", "count", "places verified per frame, ranked by index votes (0 = all)", 0, 1e6 },
      p.map.max_candidates);
  visit(ParamInfo{ "map_revisit_candidates", "count",
                   "other places verified even when the current place matches (0 = only when it fails)", 0, 1e6 },
        p.map.revisit_candidates);
  visit(
      ParamInfo{
          "map_loop_consistency", "count",
          "consecutive frames that must agree before a jump to a place that is not a neighbour of the current one (1 = at once)",
          1, 100 },
      p.map.loop_consistency);
  visit(
      ParamInfo{
          "map_member_checks", "count",
          "members that bound the current place (its views) compared when its representative fails (0 = representative only)",
          0, 10000 },
      p.map.member_checks);
  visit(
      ParamInfo{
          "map_member_anchor", "ratio",
          "joining the current place through a member needs C(frame, representative) >= this * map_join_threshold", 0.0,
          1.0 },
      p.map.member_anchor);
  visit(
      ParamInfo{
          "map_established_gap", "s",
          "a matching place last visited this long before the current place was opened wins over it (0 = only if more similar)",
          0.0, 1e6 },
      p.map.established_gap);
  visit(
      ParamInfo{
          "map_jump_margin", "ratio",
          "a matching neighbour of the current place is chosen unless a jump elsewhere is this many times more similar (1 = the most similar wins)",
          1.0, 100.0 },
      p.map.jump_margin);
  visit(
      ParamInfo{
          "map_loop_min_coverage", "fraction",
          "a jump to a place that is not a neighbour (and a \"where am I\" answer) needs verified matches in this "
          "share of the frame's textured 30-degree azimuth sectors (0 = off)",
          0.0, 1.0 },
      p.map.loop_min_coverage);
  visit(ParamInfo{ "map_absorb_duplicates", "bool",
                   "merge a place opened on this visit into the established place a frame finds it duplicates" },
        p.map.absorb_duplicates);
  visit(ParamInfo{ "map_loop_audit_time", "s",
                   "a loop closure after which the route leaves the known places and stays out this long is withdrawn: "
                   "its frames become places of their own (0 = never)",
                   0.0, 1e6 },
        p.map.loop_audit_time);
  visit(ParamInfo{ "panorama_wrap", "bool", "the image x axis wraps (360 degree panorama)" }, p.map.wrap);
  // Runtime
  visit(ParamInfo{ "process_every_n", "count", "process one frame in n", 1, 1e6 }, p.runtime.process_every_n);
  visit(ParamInfo{ "mode",
                   "text",
                   "mapping: frames build the map; localization: each frame is only recognised (best place, or "
                   "unknown below map_join_threshold) on the map of the database, which is opened read-only; ~set_mode "
                   "switches",
                   -inf,
                   inf,
                   { "mapping", "localization" } },
        p.runtime.mode);
  visit(ParamInfo{ "database", "text",
                   "SQLite map file, continued if it exists; $ROS_HOME is ROS's home folder (ROS_HOME, else .ros "
                   "in the home folder), ~ the home folder (empty = memory only: the map is lost at exit)" },
        p.runtime.database);
  visit(ParamInfo{ "new_map", "bool",
                   "start a new map: an existing database is renamed to <name>-<UTC time>.db beside it, "
                   "nothing is deleted" },
        p.runtime.new_map);
  visit(ParamInfo{ "read_only", "bool", "localise on the database without writing it" }, p.runtime.read_only);
  visit(ParamInfo{ "database_max_mb", "MB",
                   "size the database may grow to, then it is treated as a full disk (0 = no bound)", 0.0, 1e9 },
        p.runtime.database_max_mb);
  visit(ParamInfo{ "thumbnail_width", "px",
                   "each kept member (every representative) is stored with a JPEG picture this wide, for "
                   "~get_place_image (0 = no pictures)",
                   0, 4096 },
        p.runtime.thumbnail_width);
}

/** @brief A parameter that was renamed: its old key is still read, with a warning, unless the new key is set too. */
struct RenamedParam
{
  const char* old_key;
  const char* new_key;
};

/**
 * @brief Every renamed parameter of the core: the keys of each stage share one prefix (feature_,
 * segmentation_, match_, gtm_, verify_, map_): "mser_delta" is now "feature_mser_delta",
 * "join_threshold" "map_join_threshold" ... (doc/ros_guide.md). The node's ("transport") are in
 * ros/node_params.h.
 */
const std::vector<RenamedParam>& renamedParams();

/// Text form of a value (as in YAML).
std::string paramToString(bool v);
std::string paramToString(int v);
std::string paramToString(double v);
std::string paramToString(const std::string& v);
std::string paramToString(GtmThreshold v);
std::string paramToString(GtmAdjacency v);
std::string paramToString(GtmGrouping v);

/// Parses a value; @throws std::invalid_argument naming `key` if the text is not of the type.
void paramFromString(const std::string& key, const std::string& text, bool& v);
void paramFromString(const std::string& key, const std::string& text, int& v);
void paramFromString(const std::string& key, const std::string& text, double& v);
void paramFromString(const std::string& key, const std::string& text, std::string& v);
void paramFromString(const std::string& key, const std::string& text, GtmThreshold& v);
void paramFromString(const std::string& key, const std::string& text, GtmAdjacency& v);
void paramFromString(const std::string& key, const std::string& text, GtmGrouping& v);

/// A value as a number for the range check: itself for int and double, NaN for the others.
double paramToNumber(bool v);
double paramToNumber(int v);
double paramToNumber(double v);
double paramToNumber(const std::string& v);
double paramToNumber(GtmThreshold v);
double paramToNumber(GtmAdjacency v);
double paramToNumber(GtmGrouping v);

/// One value against its description: `number` (NaN: not a number) within [info.min, info.max],
/// `text` one of info.choices if there are any.
/// @throws std::invalid_argument naming info.key and its allowed range or choices.
void checkParam(const ParamInfo& info, double number, const std::string& text);

/// checkParam() for every parameter of a registry (Params, or the node's NodeParams).
/// @throws std::invalid_argument naming the first parameter out of range and its allowed range.
template <class R>
void checkParamRanges(const R& registry)
{
  visitParams(registry, [](const ParamInfo& info, const auto& value) {
    checkParam(info, paramToNumber(value), paramToString(value));
  });
}

/// The ranges of every parameter (checkParamRanges), then the rules between parameters.
/// @throws std::invalid_argument naming the first parameter out of range and its allowed range,
/// or the rule broken and its parameters.
void validate(const Params& params);

/// Every key of a registry (Params, or the node's NodeParams), in order.
template <class R = Params>
std::vector<std::string> paramKeys()
{
  std::vector<std::string> keys;
  const R registry{};
  visitParams(registry, [&keys](const ParamInfo& info, const auto&) { keys.emplace_back(info.key); });
  return keys;
}

/// One line of printParams(): key = value [unit].
void printParam(const ParamInfo& info, const std::string& text, std::ostream& os);

/// Writes one line per parameter of a registry: key = value [unit].
template <class R>
void printParams(const R& registry, std::ostream& os)
{
  visitParams(registry,
              [&os](const ParamInfo& info, const auto& value) { printParam(info, paramToString(value), os); });
}

/// One entry of writeParamsYamlEntries(): `# doc [unit]; range ..` then `key: value` (a string
/// value in quotes), after a section comment if `section` is not empty.
void writeParamYaml(const ParamInfo& info, const std::string& text, bool quoted, const std::string& section,
                    std::ostream& os);

/// Writes every parameter of a registry as commented flat YAML, with a section comment before each
/// key of `sections` (first key -> title).
template <class R>
void writeParamsYamlEntries(const R& registry, const std::map<std::string, std::string>& sections, std::ostream& os)
{
  visitParams(registry, [&](const ParamInfo& info, const auto& value) {
    const auto it = sections.find(info.key);
    writeParamYaml(info, paramToString(value), std::is_same_v<std::decay_t<decltype(value)>, std::string>,
                   it == sections.end() ? std::string() : it->second, os);
  });
}

/// Writes a commented flat YAML file of every parameter of the core (the first part of
/// config/default.yaml; ros/node_params.h's writeConfigYaml() adds the node's).
void writeParamsYaml(const Params& params, std::ostream& os);

/// The scalar texts of a flat YAML parameter file, by key.
using ParamTexts = std::map<std::string, std::string>;

/**
 * @brief Reads a flat YAML parameter file. An old key of `renamed` is read as its new key, with a
 * warning through the core's log.
 * @throws std::invalid_argument for a file that is not a map of single values, or an old key given
 * beside its new key with another value; std::runtime_error for I/O.
 */
ParamTexts readParamTexts(const std::string& path, const std::vector<RenamedParam>& renamed);

/// Parses into `registry` (Params, or the node's NodeParams) the text of each of its keys present
/// in `texts`, and removes those from `texts`.
/// @throws std::invalid_argument naming the key for a text that is not of its type.
template <class R>
void takeParamTexts(ParamTexts& texts, R& registry)
{
  visitParams(registry, [&texts](const ParamInfo& info, auto& value) {
    const auto it = texts.find(info.key);
    if (it == texts.end())
      return;
    paramFromString(info.key, it->second, value);
    texts.erase(it);
  });
}

/// @throws std::invalid_argument "unknown parameter" naming a key of `texts` and `path`, if any is left.
void refuseUnknownParams(const ParamTexts& texts, const std::string& path);

/// Applies a flat YAML file of the core's keys over `params` (keys absent from the file keep
/// their value). A renamed key is read as its new key, with a warning through the core's log. A
/// file with the node's keys too (config/default.yaml) is read by ros/node_params.h's
/// loadConfigYaml().
/// @throws std::invalid_argument for unknown keys, bad values or a renamed key given beside its
/// new key with another value; std::runtime_error for I/O.
void loadParamsYaml(const std::string& path, Params& params);

/// The keys present in a YAML file (for the consistency test).
std::vector<std::string> yamlKeys(const std::string& path);

}  // namespace omni_topo_slam
