#include "omni_topo_slam/core/progress.h"

#include <algorithm>
#include <cstdio>

#include <unistd.h>

namespace omni_topo_slam
{
namespace
{
constexpr int kBarWidth = 30;
constexpr auto kRedrawPeriod = std::chrono::milliseconds(200);
}  // namespace

ProgressBar::ProgressBar(std::size_t total, bool enabled)
  : total_(total)
  , enabled_(enabled && ::isatty(::fileno(stderr)) == 1)
  , start_(std::chrono::steady_clock::now())
  , last_draw_(start_ - kRedrawPeriod)
{
}

void ProgressBar::update(std::size_t done, const std::string& status)
{
  last_done_ = done;
  last_status_ = status;
  const auto now = std::chrono::steady_clock::now();
  if (!enabled_ || now - last_draw_ < kRedrawPeriod)
    return;
  last_draw_ = now;
  draw(done, status);
}

void ProgressBar::finish()
{
  if (!enabled_)
    return;
  draw(last_done_, last_status_);
  std::fputc('\n', stderr);
}

void ProgressBar::draw(std::size_t done, const std::string& status)
{
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = seconds > 0 ? static_cast<double>(done) / seconds : 0.0;
  if (total_ > 0)
  {
    const int filled = static_cast<int>(kBarWidth * std::min<double>(1.0, static_cast<double>(done) / total_));
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.append(static_cast<std::size_t>(kBarWidth - filled), '.');
    const double eta = rate > 0 ? static_cast<double>(total_ - std::min(done, total_)) / rate : 0.0;
    std::fprintf(stderr, "\r[%s] %zu/%zu  %.1f/s  eta %.0fs  %s   ", bar.c_str(), done, total_, rate, eta,
                 status.c_str());
  }
  else
  {
    std::fprintf(stderr, "\r%zu  %.1f/s  %s   ", done, rate, status.c_str());
  }
  std::fflush(stderr);
}

}  // namespace omni_topo_slam
