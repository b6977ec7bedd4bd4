/**
 * @file param_loader.h
 * @brief Reads a node configuration (ros/node_params.h: the core's registry, core/params.h, and
 * the node's) from a ROS private namespace.
 */
#pragma once

#include <string>
#include <vector>

#include <ros/node_handle.h>
#include <xmlrpcpp/XmlRpcValue.h>

#include "omni_topo_slam/core/params.h"
#include "omni_topo_slam/ros/node_params.h"

namespace omni_topo_slam_ros
{
/**
 * @brief The text form of a scalar parameter value, as paramFromString() parses it: a boolean
 * as true/false, an integer in decimal, a double with full precision, a string as it is.
 * @throws std::invalid_argument naming `key` for a list, a dictionary or another non-scalar.
 */
std::string xmlRpcToString(const std::string& key, const XmlRpc::XmlRpcValue& value);

/**
 * @brief Reads every parameter of both registries present in `pnh`'s namespace over the struct
 * defaults (any scalar type: an integer for a double parameter, 0/1 for a boolean ...) and
 * validates the result (validate(const NodeConfig&)). A renamed parameter's old key
 * (renamedConfigParams) is read as its new key when that is not set. Nothing is printed.
 * @param deprecated if given, receives the old keys that were found
 * @throws std::invalid_argument naming the parameter and its allowed range or type, or an old key
 * and its new key set to different values.
 */
NodeConfig readParams(const ros::NodeHandle& pnh, std::vector<std::string>* deprecated = nullptr);

/**
 * @brief Parameters in `pnh`'s namespace that neither registry knows (typos), as resolved
 * names. Nested namespaces below it (e.g. a nodelet's own) are not reported.
 */
std::vector<std::string> unknownParams(const ros::NodeHandle& pnh);

/**
 * @brief readParams(), then a ROS_INFO echo of every value in effect, a ROS_WARN per deprecated
 * key and one per unknown parameter. On an invalid value: ROS_FATAL naming it and its allowed range, then rethrows.
 * @throws std::invalid_argument as readParams()
 */
NodeConfig loadParams(const ros::NodeHandle& pnh);

}  // namespace omni_topo_slam_ros
