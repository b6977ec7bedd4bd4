#include "omni_topo_slam/ros/param_loader.h"

#include <algorithm>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <ros/console.h>
#include <ros/param.h>

namespace omni_topo_slam_ros
{
std::string xmlRpcToString(const std::string& key, const XmlRpc::XmlRpcValue& value)
{
  // XmlRpcValue's conversion operators are non-const.
  XmlRpc::XmlRpcValue v = value;
  switch (v.getType())
  {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      return static_cast<bool>(v) ? "true" : "false";
    case XmlRpc::XmlRpcValue::TypeInt:
      return std::to_string(static_cast<int>(v));
    case XmlRpc::XmlRpcValue::TypeDouble:
    {
      std::ostringstream os;
      os.precision(std::numeric_limits<double>::max_digits10);
      os << static_cast<double>(v);
      return os.str();
    }
    case XmlRpc::XmlRpcValue::TypeString:
      return static_cast<std::string>(v);
    default:
      throw std::invalid_argument("parameter '" + key + "' must be a single value (a number, boolean or text)");
  }
}

omni_topo_slam::Params readParams(const ros::NodeHandle& pnh)
{
  omni_topo_slam::Params params;
  omni_topo_slam::visitParams(params, [&pnh](const omni_topo_slam::ParamInfo& info, auto& field) {
    XmlRpc::XmlRpcValue value;
    if (!pnh.getParam(info.key, value))
      return;  // keeps the struct default
    omni_topo_slam::paramFromString(info.key, xmlRpcToString(info.key, value), field);
  });
  omni_topo_slam::validate(params);
  return params;
}

std::vector<std::string> unknownParams(const ros::NodeHandle& pnh)
{
  std::vector<std::string> names;
  if (!ros::param::getParamNames(names))
    return {};
  const std::string prefix = pnh.getNamespace() + "/";
  const std::vector<std::string> keys = omni_topo_slam::paramKeys();
  std::vector<std::string> unknown;
  for (const auto& name : names)
  {
    if (name.compare(0, prefix.size(), prefix) != 0)
      continue;
    const std::string key = name.substr(prefix.size());
    if (key.find('/') != std::string::npos)
      continue;  // a nested namespace
    if (std::find(keys.begin(), keys.end(), key) == keys.end())
      unknown.push_back(name);
  }
  return unknown;
}

omni_topo_slam::Params loadParams(const ros::NodeHandle& pnh)
{
  omni_topo_slam::Params params;
  try
  {
    params = readParams(pnh);
  }
  catch (const std::invalid_argument& e)
  {
    ROS_FATAL("%s: invalid configuration: %s", pnh.getNamespace().c_str(), e.what());
    throw;
  }
  std::ostringstream echo;
  omni_topo_slam::printParams(params, echo);
  ROS_INFO("%s: parameters in effect:\n%s", pnh.getNamespace().c_str(), echo.str().c_str());
  for (const auto& name : unknownParams(pnh))
    ROS_WARN("%s: unknown parameter '%s' is ignored (see config/default.yaml for the known keys)",
             pnh.getNamespace().c_str(), name.c_str());
  return params;
}

}  // namespace omni_topo_slam_ros
