#include "omni_topo_slam/core/matching/panoramic_verification.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace omni_topo_slam
{
namespace
{
constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;
constexpr double kDegree = kPi / 180.0;
/// Re-weighting rounds of the parallax fit.
constexpr int kFitRounds = 5;
/// Tukey's biweight vanishes beyond this many azimuth tolerances of residual.
constexpr double kTukeyWidth = 2.0;

/// An angle in (-pi, pi].
double wrapPi(double a)
{
  a = std::fmod(a + kPi, kTwoPi);
  if (a <= 0.0)
    a += kTwoPi;
  return a - kPi;
}

/** @brief The azimuth model b - a = shift + c1 cos(a) + c2 sin(a). */
struct Model
{
  double shift = 0.0;
  double c1 = 0.0;
  double c2 = 0.0;
  double at(double a) const { return shift + c1 * std::cos(a) + c2 * std::sin(a); }
  double amplitude() const { return std::hypot(c1, c2); }
};

/**
 * Weighted least squares of the model on differences d (unwrapped near `around`) at azimuths a.
 * The amplitude is clamped to max_amplitude (then the shift is re-fitted alone). False when the
 * weights do not determine the model: the caller keeps its previous one.
 */
bool fitModel(const std::vector<double>& a, const std::vector<double>& d, const std::vector<double>& w,
              double max_amplitude, Model& model)
{
  double sw = 0.0;
  for (double v : w)
    sw += v;
  if (sw <= 0.0)
    return false;
  if (max_amplitude <= 0.0)
  {
    double s = 0.0;
    for (std::size_t i = 0; i < d.size(); ++i)
      s += w[i] * d[i];
    model = Model{ s / sw, 0.0, 0.0 };
    return true;
  }
  cv::Matx33d ata = cv::Matx33d::zeros();
  cv::Vec3d atb(0, 0, 0);
  for (std::size_t i = 0; i < d.size(); ++i)
  {
    if (w[i] <= 0.0)
      continue;
    const cv::Vec3d row(1.0, std::cos(a[i]), std::sin(a[i]));
    ata += w[i] * row * row.t();
    atb += w[i] * d[i] * row;
  }
  cv::Vec3d x;
  if (!cv::solve(ata, atb, x, cv::DECOMP_CHOLESKY) || !std::isfinite(x[0]))
    return fitModel(a, d, w, 0.0, model);
  Model m{ x[0], x[1], x[2] };
  if (m.amplitude() > max_amplitude)
  {
    const double k = max_amplitude / m.amplitude();
    m.c1 *= k;
    m.c2 *= k;
    double s = 0.0;
    for (std::size_t i = 0; i < d.size(); ++i)
      s += w[i] * (d[i] - m.c1 * std::cos(a[i]) - m.c2 * std::sin(a[i]));
    m.shift = s / sw;
  }
  model = m;
  return true;
}

/// Centre of the densest window of width 2 * half among sorted angles in (-pi, pi] (circular).
double densestWindow(std::vector<double> sorted, double half)
{
  const std::size_t n = sorted.size();
  for (std::size_t i = 0; i < n; ++i)
    sorted.push_back(sorted[i] + kTwoPi);
  std::size_t best_begin = 0, best_count = 0, end = 0;
  for (std::size_t begin = 0; begin < n; ++begin)
  {
    end = std::max(end, begin);
    while (end < begin + n && sorted[end] - sorted[begin] <= 2.0 * half)
      ++end;
    if (end - begin > best_count)
    {
      best_count = end - begin;
      best_begin = begin;
    }
  }
  const double sum = std::accumulate(sorted.begin() + static_cast<long>(best_begin),
                                     sorted.begin() + static_cast<long>(best_begin + best_count), 0.0);
  return wrapPi(sum / static_cast<double>(best_count));
}
}  // namespace

double log10BinomialTail(int n, int k, double p)
{
  if (k <= 0)
    return 0.0;
  if (k > n || p <= 0.0)
    return -std::numeric_limits<double>::infinity();
  if (p >= 1.0)
    return 0.0;
  // log P(X = j) for j = k..n, summed with the largest term factored out.
  const double lp = std::log(p), lq = std::log1p(-p);
  const auto term = [&](int j) {
    return std::lgamma(n + 1.0) - std::lgamma(j + 1.0) - std::lgamma(n - j + 1.0) + j * lp + (n - j) * lq;
  };
  double top = -std::numeric_limits<double>::infinity();
  for (int j = k; j <= n; ++j)
    top = std::max(top, term(j));
  double sum = 0.0;
  for (int j = k; j <= n; ++j)
    sum += std::exp(term(j) - top);
  return std::min(0.0, (top + std::log(sum)) / std::log(10.0));
}

PanoramicFit verifyPanoramic(const std::vector<cv::Point2f>& p, const std::vector<cv::Point2f>& q,
                             const cv::Size& size_p, const cv::Size& size_q, const VerifyParams& params)
{
  if (p.size() != q.size())
    throw std::invalid_argument("verifyPanoramic: p and q differ in size");
  if (size_p.area() <= 0 || size_q.area() <= 0)
    throw std::invalid_argument("verifyPanoramic: empty image size");
  PanoramicFit fit;
  if (!params.enabled)
  {
    fit.inliers.resize(p.size());
    std::iota(fit.inliers.begin(), fit.inliers.end(), 0);
    fit.candidates = static_cast<int>(p.size());
    return fit;
  }
  const double tolerance = params.azimuth_tolerance * kDegree;
  const double max_amplitude = params.max_parallax * kDegree;

  // Step 1: the vertical test; azimuths and their differences of the candidates.
  std::vector<int> index;
  std::vector<double> azimuth, diff;
  for (std::size_t i = 0; i < p.size(); ++i)
  {
    const double dy = q[i].y / size_q.height - p[i].y / size_p.height;
    if (!std::isfinite(dy) || std::abs(dy) > params.vertical_tolerance || !std::isfinite(p[i].x) ||
        !std::isfinite(q[i].x))
      continue;
    const double a = kTwoPi * p[i].x / size_p.width;
    const double b = kTwoPi * q[i].x / size_q.width;
    index.push_back(static_cast<int>(i));
    azimuth.push_back(a);
    diff.push_back(wrapPi(b - a));
  }
  const std::size_t n = index.size();
  fit.candidates = static_cast<int>(n);
  if (n == 0)
    return fit;

  // Step 2: the densest shift.
  std::vector<double> sorted = diff;
  std::sort(sorted.begin(), sorted.end());
  Model model{ densestWindow(std::move(sorted), tolerance), 0.0, 0.0 };

  // Step 3: the parallax term, re-weighted around the current model.
  std::vector<double> d(n), w(n);
  const auto unwrapAround = [&](const Model& m) {
    for (std::size_t i = 0; i < n; ++i)
      d[i] = m.at(azimuth[i]) + wrapPi(diff[i] - m.at(azimuth[i]));
  };
  const double reach = tolerance + max_amplitude;
  for (int round = 0; round < (max_amplitude > 0.0 ? kFitRounds : 1); ++round)
  {
    unwrapAround(model);
    const double width = round == 0 ? reach : kTukeyWidth * tolerance;
    for (std::size_t i = 0; i < n; ++i)
    {
      const double r = std::abs(d[i] - model.at(azimuth[i])) / width;
      w[i] = r < 1.0 ? (1.0 - r * r) * (1.0 - r * r) : 0.0;
    }
    if (!fitModel(azimuth, d, w, max_amplitude, model))
      break;
  }

  // Step 4: inliers of the model, one refit on them, the final inliers.
  const auto collect = [&](std::vector<char>& in) {
    unwrapAround(model);
    std::size_t count = 0;
    for (std::size_t i = 0; i < n; ++i)
    {
      in[i] = std::abs(d[i] - model.at(azimuth[i])) <= tolerance;
      count += in[i] ? 1 : 0;
    }
    return count;
  };
  std::vector<char> in(n, 0);
  if (collect(in) >= 3)
  {
    for (std::size_t i = 0; i < n; ++i)
      w[i] = in[i] ? 1.0 : 0.0;
    fitModel(azimuth, d, w, max_amplitude, model);
  }
  const std::size_t k = collect(in);
  for (std::size_t i = 0; i < n; ++i)
  {
    if (in[i])
      fit.inliers.push_back(index[i]);
  }
  fit.heading = wrapPi(-model.shift);
  fit.parallax = model.amplitude();

  // Significance: a random match falls in the window with probability tolerance / pi; the models
  // told apart are the window positions times the parallax amplitudes and directions.
  const double share = std::min(1.0, tolerance / kPi);
  const double shifts = kPi / tolerance;
  const double parallaxes = 1.0 + max_amplitude / tolerance;
  const double tests = shifts * parallaxes * parallaxes;
  fit.log10_nfa = std::log10(tests) + log10BinomialTail(static_cast<int>(n), static_cast<int>(k), share);
  return fit;
}

double azimuthCoverage(const std::vector<cv::Point2f>& features, const std::vector<cv::Point2f>& matched, int width)
{
  if (width <= 0)
    return 0.0;
  const auto sectorOf = [width](const cv::Point2f& pt) {
    if (!std::isfinite(pt.x))
      return -1;
    const double u = std::fmod(static_cast<double>(pt.x) / width, 1.0);
    return std::min(kCoverageSectors - 1, static_cast<int>((u < 0.0 ? u + 1.0 : u) * kCoverageSectors));
  };
  std::array<int, kCoverageSectors> texture{}, hits{};
  for (const auto& pt : features)
  {
    if (const int s = sectorOf(pt); s >= 0)
      ++texture[static_cast<std::size_t>(s)];
  }
  for (const auto& pt : matched)
  {
    if (const int s = sectorOf(pt); s >= 0)
      ++hits[static_cast<std::size_t>(s)];
  }
  int textured = 0, covered = 0;
  for (std::size_t s = 0; s < texture.size(); ++s)
  {
    if (texture[s] < kTexturedSectorFeatures)
      continue;
    ++textured;
    covered += hits[s] > 0 ? 1 : 0;
  }
  return textured == 0 ? 0.0 : static_cast<double>(covered) / textured;
}

}  // namespace omni_topo_slam
