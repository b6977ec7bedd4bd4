#include "omni_topo_slam/core/log.h"

#include <iostream>
#include <mutex>

namespace omni_topo_slam
{
namespace
{
std::mutex& sinkMutex()
{
  static std::mutex mutex;
  return mutex;
}

LogSink& sink()
{
  static LogSink current = [](LogLevel level, const std::string& message) {
    static const char* const kNames[] = { "debug", "info", "warn", "error" };
    if (level >= LogLevel::Info)
      std::cerr << "[" << kNames[static_cast<int>(level)] << "] " << message << std::endl;
  };
  return current;
}
}  // namespace

void setLogSink(LogSink new_sink)
{
  std::lock_guard<std::mutex> lock(sinkMutex());
  sink() = std::move(new_sink);
}

void log(LogLevel level, const std::string& message)
{
  std::lock_guard<std::mutex> lock(sinkMutex());
  if (sink())
    sink()(level, message);
}

}  // namespace omni_topo_slam
