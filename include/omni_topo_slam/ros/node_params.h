/**
 * @file node_params.h
 * @brief The parameters only the node (and the nodelet) reads: the input topic and queue, tf,
 * the rate bound, the map services' folder and the diagnostics bounds.
 *
 * The core's registry (core/params.h) holds what the core and both front ends use; this one
 * describes the node's own keys the same way, once each: visitParams() below lists each with its
 * key, unit, one line of meaning and its allowed range, and the ROS parameter loader, the
 * start-up echo, validation, `topo_slam_offline --dump-config` and the test that compares
 * config/default.yaml with both registries walk that list.
 *
 * ROS-free and header-only on purpose: config/default.yaml holds the keys of both registries,
 * and the tools that read it without ROS (tune_defaults) need the node's keys to tell them from
 * typos. NodeConfig is such a file: the core's parameters and the node's.
 */
#pragma once

#include <limits>
#include <map>
#include <ostream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "omni_topo_slam/core/params.h"

namespace omni_topo_slam_ros
{
/**
 * @brief The node's own parameters. Each field is one parameter of the node's registry; its key
 * (in the comment), unit, meaning and range are in visitParams() below.
 */
struct NodeParams
{
  std::string image_transport = "raw";                  ///< image_transport
  double max_rate_hz = 0.0;                             ///< max_rate_hz
  int queue_size = 5;                                   ///< queue_size
  std::string map_frame = "";                           ///< map_frame
  std::string base_frame = "";                          ///< base_frame
  double tf_timeout = 0.1;                              ///< tf_timeout
  std::string place_frame = "topo_slam_place";          ///< place_frame
  std::string map_folder = "$ROS_HOME/omni_topo_slam";  ///< map_folder
  bool allow_any_path = false;                          ///< allow_any_path
  double diagnostics_min_rate_hz = 1.0;                 ///< diagnostics_min_rate_hz
  double diagnostics_max_rate_hz = 0.0;                 ///< diagnostics_max_rate_hz
  double diagnostics_max_delay = 2.0;                   ///< diagnostics_max_delay
};

/**
 * @brief Calls `visit(const omni_topo_slam::ParamInfo&, T& field)` for every parameter of the
 * node, in YAML order (after the core's). T is bool, int, double or std::string. Works on const
 * and non-const NodeParams.
 */
template <class P, class Visitor, std::enable_if_t<std::is_same_v<std::remove_const_t<P>, NodeParams>, int> = 0>
void visitParams(P& p, Visitor&& visit)
{
  using omni_topo_slam::ParamInfo;
  constexpr double inf = std::numeric_limits<double>::infinity();
  // Input
  visit(ParamInfo{ "image_transport",
                   "text",
                   "input: raw reads sensor_msgs/Image on image, compressed reads sensor_msgs/CompressedImage on "
                   "image/compressed (formerly 'transport', still read)",
                   -inf,
                   inf,
                   { "raw", "compressed" } },
        p.image_transport);
  visit(ParamInfo{ "max_rate_hz", "Hz",
                   "process at most this many frames per second of image stamps, skipping the others (0 = no bound)",
                   0.0, 1000.0 },
        p.max_rate_hz);
  visit(ParamInfo{ "queue_size", "count", "frames waiting for the worker; the oldest is dropped", 1, 1000 },
        p.queue_size);
  // tf
  visit(ParamInfo{ "map_frame", "text", "tf frame of place poses (empty = no tf)" }, p.map_frame);
  visit(ParamInfo{ "base_frame", "text", "robot frame looked up in map_frame" }, p.base_frame);
  visit(ParamInfo{ "tf_timeout", "s", "wait for a transform at a frame's stamp", 0.0, 10.0 }, p.tf_timeout);
  visit(ParamInfo{ "place_frame", "text",
                   "tf frame broadcast (latched, /tf_static) at the current place, child of map_frame or of 'map' "
                   "without tf, for rviz to follow (empty = none)" },
        p.place_frame);
  // The map services
  visit(ParamInfo{ "map_folder", "text",
                   "~save_map and ~load_map read and write only in this folder (relative paths are taken in it); "
                   "$ROS_HOME and ~ as for database" },
        p.map_folder);
  visit(
      ParamInfo{
          "allow_any_path", "bool",
          "~save_map and ~load_map may also use absolute paths outside map_folder (any file the node can write)" },
      p.allow_any_path);
  // Diagnostics
  visit(ParamInfo{ "diagnostics_min_rate_hz", "Hz",
                   "/diagnostics is WARN while images arrive slower than this (stamps' clock; 0 = no bound)", 0.0,
                   1000.0 },
        p.diagnostics_min_rate_hz);
  visit(ParamInfo{ "diagnostics_max_rate_hz", "Hz",
                   "/diagnostics is WARN while images arrive faster than this (0 = no bound)", 0.0, 1e6 },
        p.diagnostics_max_rate_hz);
  visit(ParamInfo{ "diagnostics_max_delay", "s",
                   "/diagnostics is WARN when a frame is processed more than this after its stamp (the node lags)",
                   0.01, 3600.0 },
        p.diagnostics_max_delay);
}

/// The node's renamed parameters: "transport" is now "image_transport" (doc/ros_guide.md).
inline const std::vector<omni_topo_slam::RenamedParam>& renamedNodeParams()
{
  static const std::vector<omni_topo_slam::RenamedParam> renamed = {
    { "transport", "image_transport" },
  };
  return renamed;
}

/**
 * @brief The ranges and choices of every parameter of the node, then the rules between them.
 * @throws std::invalid_argument naming the first parameter out of range and its allowed range,
 * or the rule broken and its parameters.
 */
inline void validate(const NodeParams& node)
{
  using omni_topo_slam::paramToString;
  omni_topo_slam::checkParamRanges(node);
  if (node.diagnostics_max_rate_hz > 0.0 && node.diagnostics_max_rate_hz < node.diagnostics_min_rate_hz)
    throw std::invalid_argument("parameter 'diagnostics_max_rate_hz' (" + paramToString(node.diagnostics_max_rate_hz) +
                                ") must not be below 'diagnostics_min_rate_hz' (" +
                                paramToString(node.diagnostics_min_rate_hz) + ") unless it is 0");
  if (node.map_frame.empty() != node.base_frame.empty())
    throw std::invalid_argument("parameters 'map_frame' and 'base_frame' must be set together");
}

/** @brief A configuration of the node, as config/default.yaml holds it: the core's parameters and the node's. */
struct NodeConfig
{
  omni_topo_slam::Params params;
  NodeParams node;
};

/// Both registries' validation (core first). @throws std::invalid_argument as validate() of each.
inline void validate(const NodeConfig& config)
{
  omni_topo_slam::validate(config.params);
  validate(config.node);
}

/// Every key of a node configuration, in YAML order: the core's, then the node's.
inline std::vector<std::string> configKeys()
{
  std::vector<std::string> keys = omni_topo_slam::paramKeys<omni_topo_slam::Params>();
  for (const auto& key : omni_topo_slam::paramKeys<NodeParams>())
    keys.push_back(key);
  return keys;
}

/// Every renamed parameter of a node configuration: the core's and the node's.
inline const std::vector<omni_topo_slam::RenamedParam>& renamedConfigParams()
{
  static const std::vector<omni_topo_slam::RenamedParam> renamed = [] {
    std::vector<omni_topo_slam::RenamedParam> all = omni_topo_slam::renamedParams();
    for (const auto& r : renamedNodeParams())
      all.push_back(r);
    return all;
  }();
  return renamed;
}

/// One line per parameter, core's then node's: key = value [unit].
inline void printConfig(const NodeConfig& config, std::ostream& os)
{
  omni_topo_slam::printParams(config.params, os);
  omni_topo_slam::printParams(config.node, os);
}

/// A commented flat YAML file of every parameter of both registries (how config/default.yaml is made).
inline void writeConfigYaml(const NodeConfig& config, std::ostream& os)
{
  omni_topo_slam::writeParamsYaml(config.params, os);
  omni_topo_slam::writeParamsYamlEntries(
      config.node, { { "image_transport", "Node (ROS): input, tf, map services, diagnostics" } }, os);
}

/**
 * @brief Applies a flat YAML file of both registries over `config` (keys absent from the file keep
 * their value); a renamed key of either is read as its new key, with a warning through the core's
 * log. Nothing is validated. `config` is unchanged when this throws.
 * @throws std::invalid_argument for a key neither registry knows, a bad value or a renamed key
 * given beside its new key with another value; std::runtime_error for I/O.
 */
inline void loadConfigYaml(const std::string& path, NodeConfig& config)
{
  omni_topo_slam::ParamTexts texts = omni_topo_slam::readParamTexts(path, renamedConfigParams());
  NodeConfig updated = config;
  omni_topo_slam::takeParamTexts(texts, updated.params);
  omni_topo_slam::takeParamTexts(texts, updated.node);
  omni_topo_slam::refuseUnknownParams(texts, path);
  config = updated;
}

}  // namespace omni_topo_slam_ros
