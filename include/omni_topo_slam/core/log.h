/**
 * @file log.h
 * @brief The core's logging sink. The core never prints directly: it calls log(), which the
 * offline tools point at stderr and the ROS layer points at rosconsole.
 */
#pragma once

#include <functional>
#include <sstream>
#include <string>

namespace omni_topo_slam
{
enum class LogLevel
{
  Debug,
  Info,
  Warn,
  Error
};

using LogSink = std::function<void(LogLevel, const std::string&)>;

/// Replaces the process-wide sink (the default writes Info and above to stderr).
void setLogSink(LogSink sink);
/// Sends one message to the sink.
void log(LogLevel level, const std::string& message);

/// Formats its arguments with operator<< into one string.
template <class... Args>
std::string concat(const Args&... args)
{
  std::ostringstream os;
  (os << ... << args);
  return os.str();
}

}  // namespace omni_topo_slam
