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

namespace
{
/// The old key of a renamed parameter, or nullptr.
const char* oldKeyOf(const std::string& key)
{
  for (const auto& r : renamedConfigParams())
    if (key == r.new_key)
      return r.old_key;
  return nullptr;
}

/// Reads every parameter of `registry` (Params or NodeParams) present in `pnh`'s namespace.
template <class R>
void readRegistry(const ros::NodeHandle& pnh, R& registry, std::vector<std::string>* deprecated)
{
  visitParams(registry, [&](const omni_topo_slam::ParamInfo& info, auto& field) {
    XmlRpc::XmlRpcValue value;
    const bool has_new = pnh.getParam(info.key, value);
    if (const char* old_key = oldKeyOf(info.key))
    {
      XmlRpc::XmlRpcValue old_value;
      if (pnh.getParam(old_key, old_value))
      {
        const std::string old_text = xmlRpcToString(old_key, old_value);
        if (has_new && xmlRpcToString(info.key, value) != old_text)
          throw std::invalid_argument(std::string("parameters '") + old_key + "' (" + old_text + ") and '" + info.key +
                                      "' (" + xmlRpcToString(info.key, value) + ") disagree: '" + old_key +
                                      "' is the old name of '" + info.key + "', remove it");
        if (deprecated)
          deprecated->push_back(old_key);
        if (!has_new)
        {
          omni_topo_slam::paramFromString(info.key, old_text, field);
          return;
        }
      }
    }
    if (!has_new)
      return;  // keeps the struct default
    omni_topo_slam::paramFromString(info.key, xmlRpcToString(info.key, value), field);
  });
}
}  // namespace

NodeConfig readParams(const ros::NodeHandle& pnh, std::vector<std::string>* deprecated)
{
  NodeConfig config;
  readRegistry(pnh, config.params, deprecated);
  readRegistry(pnh, config.node, deprecated);
  validate(config);
  return config;
}

std::vector<std::string> unknownParams(const ros::NodeHandle& pnh)
{
  std::vector<std::string> names;
  if (!ros::param::getParamNames(names))
    return {};
  const std::string prefix = pnh.getNamespace() + "/";
  const std::vector<std::string> keys = configKeys();
  const auto& renamed = renamedConfigParams();
  std::vector<std::string> unknown;
  for (const auto& name : names)
  {
    if (name.compare(0, prefix.size(), prefix) != 0)
      continue;
    const std::string key = name.substr(prefix.size());
    if (key.find('/') != std::string::npos)
      continue;  // a nested namespace
    if (std::find(keys.begin(), keys.end(), key) == keys.end() &&
        std::none_of(renamed.begin(), renamed.end(), [&](const auto& r) { return key == r.old_key; }))
      unknown.push_back(name);
  }
  return unknown;
}

NodeConfig loadParams(const ros::NodeHandle& pnh)
{
  NodeConfig config;
  std::vector<std::string> deprecated;
  try
  {
    config = readParams(pnh, &deprecated);
  }
  catch (const std::invalid_argument& e)
  {
    ROS_FATAL("%s: invalid configuration: %s", pnh.getNamespace().c_str(), e.what());
    throw;
  }
  std::ostringstream echo;
  printConfig(config, echo);
  ROS_INFO("%s: parameters in effect:\n%s", pnh.getNamespace().c_str(), echo.str().c_str());
  for (const auto& old_key : deprecated)
    for (const auto& r : renamedConfigParams())
      if (old_key == r.old_key)
        ROS_WARN("%s: parameter '%s' is deprecated and read as '%s': rename it (launch argument %s:=...)",
                 pnh.getNamespace().c_str(), r.old_key, r.new_key, r.new_key);
  for (const auto& name : unknownParams(pnh))
    ROS_WARN("%s: unknown parameter '%s' is ignored (see config/default.yaml for the known keys)",
             pnh.getNamespace().c_str(), name.c_str());
  return config;
}

}  // namespace omni_topo_slam_ros
