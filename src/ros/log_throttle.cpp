#include "omni_topo_slam/ros/log_throttle.h"

#include <cctype>

namespace omni_topo_slam_ros
{
bool LogThrottle::allow(const std::string& key, std::int64_t& suppressed, Clock::time_point now)
{
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = entries_.find(key);
  if (it == entries_.end())
  {
    entries_.emplace(key, Entry{ now, 0 });
    suppressed = 0;
    return true;
  }
  Entry& entry = it->second;
  if (now - entry.last < period_)
  {
    ++entry.suppressed;
    return false;
  }
  suppressed = entry.suppressed;
  entry = Entry{ now, 0 };
  return true;
}

std::string LogThrottle::kindOf(const std::string& message)
{
  std::string kind;
  kind.reserve(message.size());
  for (const char c : message)
  {
    if (std::isdigit(static_cast<unsigned char>(c)))
    {
      if (kind.empty() || kind.back() != '#')
        kind.push_back('#');
    }
    else
    {
      kind.push_back(c);
    }
  }
  return kind;
}

}  // namespace omni_topo_slam_ros
