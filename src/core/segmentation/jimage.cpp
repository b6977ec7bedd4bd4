/**
 * @file jimage.cpp
 * @brief Polyphase sliding-window J-images (see jimage.h for the method and its exactness).
 */
#include "omni_topo_slam/core/segmentation/jimage.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include <opencv2/core.hpp>

namespace omni_topo_slam
{
namespace
{
constexpr int kWindowRows = 2 * kJWindowRadius + 1;
/// Half width (in lattice steps) of each row of the 69-point disc, top to bottom.
constexpr std::array<int, kWindowRows> kRowHalfWidth = { 2, 3, 4, 4, 4, 4, 4, 3, 2 };
/// Scatters are kept in fixed point with this many fractional bits.
constexpr int kScatterFracBits = 24;
/// Lattice coordinates are re-based this often so that 32-bit moments cannot overflow.
constexpr int kRebaseInterval = 1024;

/// Sum of i^2 for i = -h..h.
constexpr int sumOfSquares(int h)
{
  return h * (h + 1) * (2 * h + 1) / 3;
}

/// 2^kScatterFracBits / n for n = 0..kJWindowPoints (index 0 unused).
const std::array<double, kJWindowPoints + 1>& inverseCounts()
{
  static const std::array<double, kJWindowPoints + 1> table = [] {
    std::array<double, kJWindowPoints + 1> t{};
    for (int n = 1; n <= kJWindowPoints; ++n)
      t[n] = std::ldexp(1.0, kScatterFracBits) / n;
    return t;
  }();
  return table;
}

/// Moments of a set of lattice points: count, sum x, sum y, sum x^2 + y^2.
struct Moments
{
  std::int32_t n = 0;
  std::int32_t sx = 0;
  std::int32_t sy = 0;
  std::int32_t q = 0;
};

/**
 * Scatter sum ||z - m||^2 of a point set in fixed point. n*q - |s|^2 is an exact integer equal to
 * n^2 times the variance (translation invariant); one correctly rounded multiplication by the
 * tabulated 2^k/n makes the result a fixed function of the point set.
 */
inline std::int64_t fixedScatter(std::int64_t n, std::int64_t sx, std::int64_t sy, std::int64_t q, const double* inv)
{
  if (n <= 1)
    return 0;
  const std::int64_t n2_var = n * q - sx * sx - sy * sy;
  return static_cast<std::int64_t>(static_cast<double>(n2_var) * inv[n]);
}

/// J = (S_T - S_W) / S_W in fixed point, 0 for degenerate windows.
inline std::int32_t toFixedJ(std::int64_t total_scatter, std::int64_t within)
{
  if (within <= 0)
    return 0;  // every class a single point
  const double j = static_cast<double>(total_scatter - within) / static_cast<double>(within);
  if (!(j > 0.0))
    return 0;
  const double scaled = j * kJFixedOne + 0.5;
  if (scaled >= static_cast<double>(std::numeric_limits<std::int32_t>::max()))
    return std::numeric_limits<std::int32_t>::max();
  return static_cast<std::int32_t>(scaled);
}

/**
 * The class map split into lattice phases: phase p holds, for every image row, the classes at
 * columns p + step*u for u in [-R, centres(p) + R) (wrapped, or `outside` beyond the borders),
 * so that a window sweep reads contiguous bytes.
 */
class PhaseRows
{
public:
  PhaseRows(const cv::Mat1b& class_map, int step, bool wrap, std::uint8_t outside) : width_(class_map.cols), step_(step)
  {
    const int height = class_map.rows;
    const int phases = std::min(step, width_);
    offset_.resize(phases + 1, 0);
    stride_.resize(phases);
    for (int p = 0; p < phases; ++p)
    {
      stride_[p] = centres(p) + 2 * kJWindowRadius;
      offset_[p + 1] = offset_[p] + static_cast<std::size_t>(stride_[p]) * height;
    }
    data_.resize(offset_[phases]);
    cv::parallel_for_(cv::Range(0, height), [&](const cv::Range& range) {
      for (int y = range.start; y < range.end; ++y)
      {
        const std::uint8_t* src = class_map.ptr<std::uint8_t>(y);
        for (int p = 0; p < phases; ++p)
        {
          std::uint8_t* dst = data_.data() + offset_[p] + static_cast<std::size_t>(stride_[p]) * y;
          for (int u = -kJWindowRadius; u < stride_[p] - kJWindowRadius; ++u)
          {
            int x = p + step_ * u;
            if (wrap)
              x = ((x % width_) + width_) % width_;
            dst[u + kJWindowRadius] = (x >= 0 && x < width_) ? src[x] : outside;
          }
        }
      }
    });
  }

  int phases() const { return static_cast<int>(stride_.size()); }
  int centres(int p) const { return (width_ - p + step_ - 1) / step_; }
  /// Row y of phase p, pointing at lattice position 0 (valid indices -R .. centres(p) + R - 1).
  const std::uint8_t* row(int p, int y) const
  {
    return data_.data() + offset_[p] + static_cast<std::size_t>(stride_[p]) * y + kJWindowRadius;
  }

private:
  int width_;
  int step_;
  std::vector<std::size_t> offset_;
  std::vector<int> stride_;
  std::vector<std::uint8_t> data_;
};

/// One thread's sweep state: per-class moments and cached scatters, the touched-class list.
class WindowSweep
{
public:
  /// `outside` is the extra class index of positions beyond a non-wrapping border; it never counts.
  explicit WindowSweep(int outside)
    : outside_(outside)
    , moments_(outside + 1)
    , scatter_(outside + 1, 0)
    , touched_flag_(outside + 1, 0)
    , inv_(inverseCounts().data())
  {
  }

  /**
   * Computes J for the centres 0..num_centres-1 of one lattice row. `rows[k]` are the window rows
   * inside the image (pointing at lattice position 0), with half widths `half[k]` and y offsets
   * `dy[k]`; with `any_outside` some positions hold the `outside` class.
   */
  void sweep(const std::uint8_t* const* rows, const int* half, const int* dy, int num_rows, int num_centres,
             bool any_outside, std::int32_t* out, int out_step)
  {
    std::fill(moments_.begin(), moments_.end(), Moments{});
    std::fill(scatter_.begin(), scatter_.end(), 0);
    within_ = 0;

    // Moments of all window positions (inside the image or not) about the centre; the totals are
    // these minus the moments of the `outside` class.
    std::int32_t all_n = 0, all_sy = 0, all_q0 = 0;
    for (int k = 0; k < num_rows; ++k)
    {
      const int w = 2 * half[k] + 1;
      all_n += w;
      all_sy += w * dy[k];
      all_q0 += sumOfSquares(half[k]) + w * dy[k] * dy[k];
    }
    std::int64_t total_scatter = fixedScatter(all_n, 0, all_sy, all_q0, inv_);

    int base = 0;  // lattice position of x = 0 in the moments (re-based periodically)
    for (int k = 0; k < num_rows; ++k)
      for (int i = -half[k]; i <= half[k]; ++i)
        add(rows[k][i], i, dy[k]);
    commit();
    for (int u = 0;;)
    {
      if (any_outside)
      {
        const Moments& o = moments_[outside_];
        const std::int64_t cx = u - base;
        total_scatter =
            fixedScatter(all_n - o.n, all_n * cx - o.sx, all_sy - o.sy, all_n * cx * cx + all_q0 - o.q, inv_);
      }
      out[static_cast<std::ptrdiff_t>(u) * out_step] = toFixedJ(total_scatter, within_);
      if (++u == num_centres)
        break;
      if (u - base >= kRebaseInterval)
      {
        rebase(kRebaseInterval);
        base += kRebaseInterval;
      }
      // Slide by one lattice step: each row loses its leftmost point and gains a new rightmost.
      const int x = u - base;
      for (int k = 0; k < num_rows; ++k)
      {
        const int h = half[k];
        const int leaving = rows[k][u - 1 - h];
        const int entering = rows[k][u + h];
        if (leaving == entering)
          shift(entering, h, x);  // same class: only its x moments move
        else
        {
          remove(leaving, x - 1 - h, dy[k]);
          add(entering, x + h, dy[k]);
        }
      }
      commit();
    }
  }

private:
  void add(int c, int x, int y)
  {
    Moments& m = moments_[c];
    ++m.n;
    m.sx += x;
    m.sy += y;
    m.q += x * x + y * y;
    touch(c);
  }
  void remove(int c, int x, int y)
  {
    Moments& m = moments_[c];
    --m.n;
    m.sx -= x;
    m.sy -= y;
    m.q -= x * x + y * y;
    touch(c);
  }
  /// Class c loses the point (x - 1 - h, y) and gains (x + h, y): n and the y sums are unchanged.
  void shift(int c, int h, int x)
  {
    Moments& m = moments_[c];
    const int width = 2 * h + 1;  // x_in - x_out
    m.sx += width;
    m.q += width * (2 * x - 1);  // x_in^2 - x_out^2 = (x_in - x_out)(x_in + x_out)
    touch(c);
  }
  /// Branch-free append of c to the touched list (once per commit).
  void touch(int c)
  {
    touched_[num_touched_] = c;
    num_touched_ += touched_flag_[c] ^ 1;
    touched_flag_[c] = 1;
  }

  /// Folds the changed classes into the within-class scatter.
  void commit()
  {
    for (int t = 0; t < num_touched_; ++t)
    {
      const int c = touched_[t];
      touched_flag_[c] = 0;
      const Moments& m = moments_[c];
      const std::int64_t s = c == outside_ ? 0 : fixedScatter(m.n, m.sx, m.sy, m.q, inv_);
      within_ += s - scatter_[c];
      scatter_[c] = s;
    }
    num_touched_ = 0;
  }

  /// Moves the x origin by `shift` lattice steps (exact; scatters are translation invariant).
  void rebase(int shift)
  {
    for (Moments& m : moments_)
    {
      m.q += -2 * shift * m.sx + m.n * shift * shift;
      m.sx -= m.n * shift;
    }
  }

  int outside_;
  std::vector<Moments> moments_;
  std::vector<std::int64_t> scatter_;
  std::vector<std::uint8_t> touched_flag_;
  std::array<int, 2 * kJWindowPoints + 2> touched_{};
  int num_touched_ = 0;
  std::int64_t within_ = 0;
  const double* inv_;
};

}  // namespace

cv::Mat1i computeJImageFixed(const cv::Mat1b& class_map, int step, bool wrap)
{
  if (step < 1)
    throw std::invalid_argument("computeJImage: step must be >= 1");
  if (class_map.empty())
    return cv::Mat1i();
  const int width = class_map.cols;
  const int height = class_map.rows;
  double max_class = 0.0;
  cv::minMaxLoc(class_map, nullptr, &max_class);
  // Beyond a non-wrapping border the window reads the extra class `outside`, which never counts.
  const int outside = static_cast<int>(max_class) + 1;
  if (!wrap && outside > std::numeric_limits<std::uint8_t>::max())
    throw std::invalid_argument("computeJImage: class 255 is reserved when wrap is false");

  const PhaseRows phase_rows(class_map, step, wrap, static_cast<std::uint8_t>(std::min(outside, 255)));
  cv::Mat1i jimage(height, width);
  cv::parallel_for_(cv::Range(0, height), [&](const cv::Range& range) {
    WindowSweep sweep(outside);
    std::array<const std::uint8_t*, kWindowRows> rows{};
    std::array<int, kWindowRows> half{};
    std::array<int, kWindowRows> dy{};
    for (int y = range.start; y < range.end; ++y)
    {
      std::int32_t* out = jimage.ptr<std::int32_t>(y);
      for (int p = 0; p < phase_rows.phases(); ++p)
      {
        // The window rows of centre row y that lie inside the image (top/bottom truncation).
        int num_rows = 0;
        for (int j = 0; j < kWindowRows; ++j)
        {
          const int yy = y + step * (j - kJWindowRadius);
          if (yy < 0 || yy >= height)
            continue;
          rows[num_rows] = phase_rows.row(p, yy);
          half[num_rows] = kRowHalfWidth[j];
          dy[num_rows] = j - kJWindowRadius;
          ++num_rows;
        }
        // Without wrap the first and last centres of a row see positions beyond the borders.
        sweep.sweep(rows.data(), half.data(), dy.data(), num_rows, phase_rows.centres(p), !wrap, out + p, step);
      }
    }
  });
  return jimage;
}

cv::Mat1f computeJImage(const cv::Mat1b& class_map, int step, bool wrap)
{
  const cv::Mat1i fixed = computeJImageFixed(class_map, step, wrap);
  cv::Mat1f jimage;
  fixed.convertTo(jimage, CV_32F, 1.0 / kJFixedOne);
  return jimage;
}

}  // namespace omni_topo_slam
