#include "omni_topo_slam/core/stats.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <numeric>

namespace omni_topo_slam
{
void StageTimes::add(const std::string& name, double ms)
{
  for (auto& stage : stages)
  {
    if (stage.first == name)
    {
      stage.second += ms;
      return;
    }
  }
  stages.emplace_back(name, ms);
}

double StageTimes::get(const std::string& name) const
{
  for (const auto& stage : stages)
  {
    if (stage.first == name)
      return stage.second;
  }
  return 0.0;
}

double StageTimes::total() const
{
  double sum = 0.0;
  for (const auto& stage : stages)
    sum += stage.second;
  return sum;
}

double msSince(std::chrono::steady_clock::time_point start)
{
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

StageTimer::StageTimer(StageTimes& times, std::string name)
  : times_(times), name_(std::move(name)), start_(std::chrono::steady_clock::now())
{
}

StageTimer::~StageTimer()
{
  stop();
}

double StageTimer::stop()
{
  if (stopped_)
    return 0.0;
  stopped_ = true;
  const double ms = msSince(start_);
  times_.add(name_, ms);
  return ms;
}

double quantile(std::vector<double> values, double q)
{
  if (values.empty())
    return 0.0;
  q = std::clamp(q, 0.0, 1.0);
  const auto k = static_cast<std::size_t>(std::lround(q * static_cast<double>(values.size() - 1)));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

void TimingSummary::add(const StageTimes& times)
{
  ++frames_;
  for (const auto& [name, ms] : times.stages)
  {
    auto it = samples_.find(name);
    if (it == samples_.end())
    {
      order_.push_back(name);
      it = samples_.emplace(name, std::vector<double>{}).first;
    }
    it->second.push_back(ms);
  }
  totals_.push_back(times.total());
}

void TimingSummary::add(const StageTimes& times, double wall_ms)
{
  add(times);
  walls_.push_back(wall_ms);
}

double TimingSummary::median(const std::string& stage) const
{
  const auto it = samples_.find(stage);
  return it == samples_.end() ? 0.0 : quantile(it->second, 0.5);
}

double TimingSummary::medianTotal() const
{
  return quantile(totals_, 0.5);
}

void TimingSummary::print(std::ostream& os) const
{
  const auto row = [&os](const std::string& name, const std::vector<double>& v) {
    const double mean = v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / v.size();
    os << std::left << std::setw(16) << name << std::right << std::fixed << std::setprecision(2) << std::setw(10)
       << quantile(v, 0.5) << std::setw(10) << mean << std::setw(10) << quantile(v, 0.95) << std::setw(10)
       << (v.empty() ? 0.0 : *std::max_element(v.begin(), v.end())) << "\n";
  };
  os << "timing over " << frames_ << " frames (ms)\n"
     << std::left << std::setw(16) << "stage" << std::right << std::setw(10) << "median" << std::setw(10) << "mean"
     << std::setw(10) << "p95" << std::setw(10) << "max"
     << "\n";
  for (const auto& name : order_)
    row(name, samples_.at(name));
  row("total", totals_);
  if (!walls_.empty())
    row("wall", walls_);
}

}  // namespace omni_topo_slam
