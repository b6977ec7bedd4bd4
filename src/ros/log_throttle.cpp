#include "omni_topo_slam/ros/log_throttle.h"

#include <algorithm>
#include <cctype>

namespace omni_topo_slam_ros
{
bool LogThrottle::allow(const std::string& key, std::int64_t& suppressed, Clock::time_point now)
{
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = entries_.find(key);
  if (it == entries_.end())
  {
    if (entries_.size() >= kMaxKinds)
    {
      const auto oldest = std::min_element(entries_.begin(), entries_.end(),
                                           [](const auto& a, const auto& b) { return a.second.last < b.second.last; });
      entries_.erase(oldest);
    }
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

std::size_t LogThrottle::size() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  return entries_.size();
}

std::string LogThrottle::kindOf(const std::string& message)
{
  std::string kind;
  kind.reserve(message.size());
  for (std::size_t i = 0; i < message.size(); ++i)
  {
    const char c = message[i];
    if (c == '\'' || c == '"')
    {
      // Quoted text, up to the same quote; a lone quote (an apostrophe) is kept as it is.
      const std::size_t close = message.find(c, i + 1);
      if (close != std::string::npos)
      {
        kind += c;
        kind += '*';
        kind += c;
        i = close;
        continue;
      }
    }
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
