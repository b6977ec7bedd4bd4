#include "omni_topo_slam/synth/paint.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace omni_topo_slam
{
namespace synth
{
namespace paint
{
namespace
{
const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kOpaque(255, 255, 255);  ///< mask value of a sprite's visible texels

int toPx(double metres, double ppm)
{
  return static_cast<int>(std::lround(metres * ppm));
}

int atLeast1(int n)
{
  return n < 1 ? 1 : n;
}

cv::Scalar jitter(const cv::Scalar& c, double sigma, cv::RNG& rng)
{
  const double d = rng.gaussian(sigma);
  return { std::clamp(c[0] + d + rng.gaussian(sigma * 0.3), 0.0, 255.0),
           std::clamp(c[1] + d + rng.gaussian(sigma * 0.3), 0.0, 255.0),
           std::clamp(c[2] + d + rng.gaussian(sigma * 0.3), 0.0, 255.0), 0.0 };
}

/// Gaussian blur with wrapped borders (GaussianBlur itself does not support BORDER_WRAP).
cv::Mat wrapBlur(const cv::Mat& src, double sigma)
{
  if (sigma <= 0.0)
    return src.clone();
  const int pad = std::min({ static_cast<int>(std::ceil(3 * sigma)) + 1, src.cols, src.rows });
  cv::Mat padded;
  cv::copyMakeBorder(src, padded, pad, pad, pad, pad, cv::BORDER_WRAP);
  cv::GaussianBlur(padded, padded, cv::Size(), sigma, sigma, cv::BORDER_REFLECT);
  return padded(cv::Rect(pad, pad, src.cols, src.rows)).clone();
}

/**
 * Smooth value noise in about [-1, 1] (CV_32F, rows x cols), `cells` random values across the
 * width, bicubically interpolated; seamless in x (and in y when wrap_y).
 */
cv::Mat smoothNoise(int rows, int cols, int cells_x, int cells_y, bool wrap_y, cv::RNG& rng)
{
  cells_x = std::max(cells_x, 2);
  cells_y = std::max(cells_y, 2);
  cv::Mat grid(cells_y, cells_x, CV_32F);
  rng.fill(grid, cv::RNG::UNIFORM, -1.0, 1.0);
  constexpr int kPad = 2;
  cv::Mat padded;
  cv::copyMakeBorder(grid, padded, kPad, kPad, 0, 0, wrap_y ? cv::BORDER_WRAP : cv::BORDER_REFLECT);
  cv::copyMakeBorder(padded, padded, 0, 0, kPad, kPad, cv::BORDER_WRAP);
  const double sx = static_cast<double>(cols) / cells_x;
  const double sy = static_cast<double>(rows) / cells_y;
  cv::Mat big;
  cv::resize(padded, big,
             cv::Size(static_cast<int>(std::lround(padded.cols * sx)), static_cast<int>(std::lround(padded.rows * sy))),
             0, 0, cv::INTER_CUBIC);
  const int ox = std::min(static_cast<int>(std::lround(kPad * sx)), big.cols - cols);
  const int oy = std::min(static_cast<int>(std::lround(kPad * sy)), big.rows - rows);
  return big(cv::Rect(ox, oy, cols, rows)).clone();
}

/// Adds `amount` * noise (CV_32F, same size) to every channel of an 8-bit BGR image.
void addNoise(cv::Mat& bgr, const cv::Mat& noise, double amount)
{
  cv::Mat n3;
  cv::merge(std::vector<cv::Mat>{ noise, noise, noise }, n3);
  cv::Mat f;
  bgr.convertTo(f, CV_32FC3);
  f += n3 * amount;
  f.convertTo(bgr, CV_8UC3);
}

/// Multiplies an 8-bit BGR image by (1 + amount * noise).
void modulate(cv::Mat& bgr, const cv::Mat& noise, double amount)
{
  cv::Mat n3;
  cv::Mat one_plus = 1.0 + noise * amount;
  cv::merge(std::vector<cv::Mat>{ one_plus, one_plus, one_plus }, n3);
  cv::Mat f;
  bgr.convertTo(f, CV_32FC3);
  f = f.mul(n3);
  f.convertTo(bgr, CV_8UC3);
}

/// A photo crop (fractions) resized to `size`.
cv::Mat cropResized(const cv::Mat& photo, const cv::Rect2d& crop, cv::Size size)
{
  const cv::Rect r(static_cast<int>(crop.x * photo.cols), static_cast<int>(crop.y * photo.rows),
                   atLeast1(static_cast<int>(crop.width * photo.cols)),
                   atLeast1(static_cast<int>(crop.height * photo.rows)));
  const cv::Rect clipped = r & cv::Rect(0, 0, photo.cols, photo.rows);
  cv::Mat out;
  cv::resize(photo(clipped.empty() ? cv::Rect(0, 0, 1, 1) : clipped), out, size, 0, 0, cv::INTER_AREA);
  return out;
}

/// A random crop rectangle of relative size (w, h) inside the unit square.
cv::Rect2d randomCrop(double w, double h, cv::RNG& rng)
{
  return { rng.uniform(0.0, 1.0 - w), rng.uniform(0.0, 1.0 - h), w, h };
}

/// Multiplies channels by tint / 128 (128 = unchanged) — a colour cast for photo materials.
void tintImage(cv::Mat& bgr, const cv::Scalar& tint)
{
  cv::multiply(bgr, cv::Scalar(tint[0] / 128.0, tint[1] / 128.0, tint[2] / 128.0), bgr);
}

/// Mirror-tiles a 2x2 arrangement so the result repeats without seams.
cv::Mat mirrorTile(const cv::Mat& quarter)
{
  cv::Mat right;
  cv::flip(quarter, right, 1);
  cv::Mat top;
  cv::hconcat(quarter, right, top);
  cv::Mat bottom;
  cv::flip(top, bottom, 0);
  cv::Mat out;
  cv::vconcat(top, bottom, out);
  return out;
}

/// Glass: a sky-photo reflection with a vertical gradient, darker towards the bottom (or, for
/// a view, the photo itself slightly tinted).
cv::Mat glass(cv::Size size, const cv::Mat& sky_photo, cv::RNG& rng, bool lit, double crop = 0.35, bool view = false)
{
  cv::Mat g = cropResized(sky_photo, randomCrop(crop, crop, rng), size);
  cv::Mat f;
  g.convertTo(f, CV_32FC3, 1.0 / 255.0);
  for (int y = 0; y < f.rows; ++y)
  {
    const float t = static_cast<float>(y) / std::max(1, f.rows - 1);
    const cv::Vec3f dark(0.22f, 0.20f, 0.17f);
    const float keep = view ? 0.9f : 0.75f - 0.45f * t;
    for (int x = 0; x < f.cols; ++x)
    {
      cv::Vec3f& p = f.at<cv::Vec3f>(y, x);
      p = keep * p + (1.f - keep) * dark;
      p[0] *= 1.08f;  // glass is bluish
      if (lit)
        p = 0.55f * p + 0.45f * cv::Vec3f(0.55f, 0.80f, 0.95f);
    }
  }
  f.convertTo(g, CV_8UC3, 255.0);
  return g;
}
}  // namespace

// ---- Canvas ---------------------------------------------------------------------------------

Canvas::Canvas(double width_m, double height_m, double px_per_metre, const cv::Scalar& fill)
  : ppm_(px_per_metre), width_m_(width_m), height_m_(height_m)
{
  if (!(width_m > 0.0) || !(height_m > 0.0) || !(px_per_metre > 0.0))
    throw std::invalid_argument("Canvas: sizes and resolution must be > 0");
  img_.create(atLeast1(toPx(height_m, ppm_)), atLeast1(toPx(width_m, ppm_)), CV_8UC3);
  img_.setTo(fill);
}

cv::Rect Canvas::rect(double u0, double z0, double u1, double z1) const
{
  const int x0 = toPx(std::min(u0, u1), ppm_);
  const int x1 = toPx(std::max(u0, u1), ppm_);
  const int y0 = toPx(height_m_ - std::max(z0, z1), ppm_);
  const int y1 = toPx(height_m_ - std::min(z0, z1), ppm_);
  return cv::Rect(x0, y0, std::max(x1 - x0, 1), std::max(y1 - y0, 1)) & cv::Rect(0, 0, img_.cols, img_.rows);
}

void Canvas::fill(double u0, double z0, double u1, double z1, const cv::Scalar& colour)
{
  const cv::Rect r = rect(u0, z0, u1, z1);
  if (!r.empty())
    img_(r).setTo(colour);
}

void Canvas::frame(double u0, double z0, double u1, double z1, double t, const cv::Scalar& colour)
{
  fill(u0, z0, u1, z0 + t, colour);
  fill(u0, z1 - t, u1, z1, colour);
  fill(u0, z0, u0 + t, z1, colour);
  fill(u1 - t, z0, u1, z1, colour);
}

void Canvas::line(double u0, double z0, double u1, double z1, double t, const cv::Scalar& colour)
{
  constexpr int kShift = 4;  // sub-pixel precision bits
  const double s = ppm_ * (1 << kShift);
  cv::line(img_, cv::Point(static_cast<int>(u0 * s), static_cast<int>((height_m_ - z0) * s)),
           cv::Point(static_cast<int>(u1 * s), static_cast<int>((height_m_ - z1) * s)), colour, atLeast1(toPx(t, ppm_)),
           cv::LINE_AA, kShift);
}

void Canvas::disc(double u, double z, double radius, const cv::Scalar& colour)
{
  constexpr int kShift = 4;
  const double s = ppm_ * (1 << kShift);
  cv::circle(img_, cv::Point(static_cast<int>(u * s), static_cast<int>((height_m_ - z) * s)),
             atLeast1(static_cast<int>(radius * s)), colour, cv::FILLED, cv::LINE_AA, kShift);
}

void Canvas::photo(double u0, double z0, double u1, double z1, const cv::Mat& photo, const cv::Rect2d& crop,
                   double alpha)
{
  const int x0 = toPx(u0, ppm_);
  const int y0 = toPx(height_m_ - z1, ppm_);
  const cv::Size size(atLeast1(toPx(u1, ppm_) - x0), atLeast1(toPx(height_m_ - z0, ppm_) - y0));
  const cv::Rect full(x0, y0, size.width, size.height);
  const cv::Rect vis = full & cv::Rect(0, 0, img_.cols, img_.rows);
  if (vis.empty())
    return;
  const cv::Mat patch = cropResized(photo, crop, size);
  const cv::Mat src = patch(cv::Rect(vis.x - x0, vis.y - y0, vis.width, vis.height));
  if (alpha >= 1.0)
    src.copyTo(img_(vis));
  else
    cv::addWeighted(src, alpha, img_(vis), 1.0 - alpha, 0.0, img_(vis));
}

void Canvas::text(const std::string& s, double u_centre, double z_centre, double height, const cv::Scalar& colour,
                  double weight)
{
  if (s.empty())
    return;
  constexpr int kFont = cv::FONT_HERSHEY_DUPLEX;
  const double h_px = height * ppm_;
  int baseline = 0;
  const cv::Size unit = cv::getTextSize(s, kFont, 1.0, 1, &baseline);
  const double scale = h_px / std::max(1, unit.height);
  const int thickness = atLeast1(static_cast<int>(std::lround(weight * h_px)));
  const cv::Size size = cv::getTextSize(s, kFont, scale, thickness, &baseline);
  const cv::Point org(toPx(u_centre, ppm_) - size.width / 2, toPx(height_m_ - z_centre, ppm_) + size.height / 2);
  cv::putText(img_, s, org, kFont, scale, colour, thickness, cv::LINE_AA);
}

void Canvas::shade(double u0, double z0, double u1, double z1, double factor)
{
  const cv::Rect r = rect(u0, z0, u1, z1);
  if (!r.empty())
    img_(r).convertTo(img_(r), -1, factor);
}

// ---- wall materials ---------------------------------------------------------------------------

void brickwork(Canvas& c, const cv::Rect2d& area, const cv::Scalar& brick, const cv::Scalar& mortar, cv::RNG& rng)
{
  constexpr double kBrickW = 0.30;
  constexpr double kCourse = 0.10;
  constexpr double kJoint = 0.02;
  c.fill(area.x, area.y, area.x + area.width, area.y + area.height, mortar);
  int course = 0;
  for (double z = area.y; z < area.y + area.height; z += kCourse, ++course)
  {
    const double start = area.x - (course % 2 ? 0.5 * kBrickW : 0.0);
    for (double u = start; u < area.x + area.width; u += kBrickW)
    {
      const double u0 = std::max(u, area.x);
      const double u1 = std::min(u + kBrickW - kJoint, area.x + area.width);
      const double z1 = std::min(z + kCourse - kJoint, area.y + area.height);
      if (u1 > u0)
        c.fill(u0, z, u1, z1, jitter(brick, 14.0, rng));
    }
  }
}

void plaster(Canvas& c, const cv::Rect2d& area, const cv::Scalar& colour, cv::RNG& rng)
{
  c.fill(area.x, area.y, area.x + area.width, area.y + area.height, colour);
  const cv::Rect r = c.rect(area.x, area.y, area.x + area.width, area.y + area.height);
  if (r.width < 2 || r.height < 2)
    return;
  cv::Mat roi = c.image()(r);
  const cv::Mat blotches = smoothNoise(r.height, r.width, atLeast1(static_cast<int>(area.width / 1.5)),
                                       atLeast1(static_cast<int>(area.height / 1.5)), false, rng);
  // Rain streaks: narrow in u, long in z.
  const cv::Mat streaks = smoothNoise(r.height, r.width, atLeast1(static_cast<int>(area.width / 0.25)), 3, false, rng);
  cv::Mat combined = blotches * 0.6 + streaks * 0.4;
  cv::Mat tile = roi.clone();
  modulate(tile, combined, 0.09);
  tile.copyTo(roi);
}

void concretePanels(Canvas& c, const cv::Rect2d& area, const cv::Scalar& colour, double panel_w, double panel_h,
                    cv::RNG& rng)
{
  constexpr double kSeam = 0.025;
  constexpr double kTieHoleRadius = 0.018;
  const cv::Scalar seam = colour * 0.55;
  c.fill(area.x, area.y, area.x + area.width, area.y + area.height, seam);
  for (double z = area.y; z < area.y + area.height - 1e-6; z += panel_h)
  {
    for (double u = area.x; u < area.x + area.width - 1e-6; u += panel_w)
    {
      const double u1 = std::min(u + panel_w - kSeam, area.x + area.width);
      const double z1 = std::min(z + panel_h - kSeam, area.y + area.height);
      c.fill(u, z, u1, z1, jitter(colour, 9.0, rng));
      // Form-tie holes in a regular grid, the classic fair-faced concrete look.
      for (int i = 1; i <= 2; ++i)
        for (int j = 1; j <= 2; ++j)
          c.disc(u + (u1 - u) * i / 3.0, z + (z1 - z) * j / 3.0, kTieHoleRadius, colour * 0.6);
    }
  }
}

void timberCladding(Canvas& c, const cv::Rect2d& area, const cv::Mat& wood, const cv::Scalar& tint, cv::RNG& rng)
{
  constexpr double kBoard = 0.16;
  constexpr double kGap = 0.012;
  cv::Mat grain;
  cv::rotate(wood, grain, cv::ROTATE_90_CLOCKWISE);  // grain runs up the boards
  for (double u = area.x; u < area.x + area.width; u += kBoard)
  {
    const double u1 = std::min(u + kBoard - kGap, area.x + area.width);
    c.photo(u, area.y, u1, area.y + area.height, grain, randomCrop(0.12, 0.9, rng));
    const double tone = rng.uniform(0.85, 1.1);
    const cv::Rect r = c.rect(u, area.y, u1, area.y + area.height);
    if (!r.empty())
    {
      cv::Mat roi = c.image()(r);
      tintImage(roi, tint * tone);
    }
  }
  // The gaps between boards are a dark line each.
  for (double u = area.x + kBoard - kGap; u < area.x + area.width; u += kBoard)
    c.fill(u, area.y, u + kGap, area.y + area.height, cv::Scalar(25, 30, 35));
}

void photoGrit(Canvas& c, const cv::Mat& photo, double strength)
{
  cv::Mat grey;
  cv::cvtColor(photo, grey, cv::COLOR_BGR2GRAY);
  cv::Mat& img = c.image();
  // Tile the photo at its own scale (or the canvas height if smaller), mirrored, over the canvas.
  const int th = std::min(img.rows, grey.rows);
  const int tw = atLeast1(static_cast<int>(std::lround(static_cast<double>(grey.cols) * th / grey.rows)));
  cv::Mat tile;
  cv::resize(grey, tile, cv::Size(tw, th), 0, 0, cv::INTER_AREA);
  cv::Mat tf;
  tile.convertTo(tf, CV_32F);
  cv::Mat blurred;
  constexpr double kDetailSigma = 1.5;  // px: keep only the finest photographic detail
  cv::GaussianBlur(tf, blurred, cv::Size(), kDetailSigma);
  cv::Mat detail = tf - blurred;
  cv::Scalar mean, stddev;
  cv::meanStdDev(detail, mean, stddev);
  detail /= std::max(1e-3, stddev[0]);
  cv::Mat full(img.rows, img.cols, CV_32F);
  for (int y = 0; y < img.rows; y += th)
    for (int x = 0, k = 0; x < img.cols; x += tw, ++k)
    {
      cv::Mat piece = detail;
      cv::Mat flipped;
      if (k % 2)
      {
        cv::flip(detail, flipped, 1);
        piece = flipped;
      }
      const cv::Rect dst(x, y, std::min(tw, img.cols - x), std::min(th, img.rows - y));
      piece(cv::Rect(0, 0, dst.width, dst.height)).copyTo(full(dst));
    }
  addNoise(img, full, strength);
}

// ---- facade elements ---------------------------------------------------------------------------

void window(Canvas& c, double u0, double z0, double w, double h, const WindowLook& look, const cv::Mat& sky_photo,
            cv::RNG& rng)
{
  constexpr double kFrame = 0.07;
  constexpr double kMullion = 0.05;
  constexpr double kSillDepth = 0.06;
  constexpr double kSillOverhang = 0.06;
  const cv::Rect r = c.rect(u0, z0, u0 + w, z0 + h);
  if (r.width < 1 || r.height < 1)
    return;
  glass(r.size(), sky_photo, rng, look.lit, look.crop, look.view).copyTo(c.image()(r));
  if (look.curtains)
  {
    const double cw = w * rng.uniform(0.18, 0.3);
    c.fill(u0, z0, u0 + cw, z0 + h, look.curtain);
    c.fill(u0 + w - cw, z0, u0 + w, z0 + h, look.curtain);
    // Folds: darker vertical lines.
    for (double u = u0 + 0.05; u < u0 + cw; u += 0.09)
      c.line(u, z0, u, z0 + h, 0.015, look.curtain * 0.7);
    for (double u = u0 + w - cw + 0.05; u < u0 + w; u += 0.09)
      c.line(u, z0, u, z0 + h, 0.015, look.curtain * 0.7);
  }
  if (look.blinds > 0.0)
  {
    constexpr double kSlat = 0.05;
    const double z_bottom = z0 + h * (1.0 - std::min(look.blinds, 1.0));
    c.fill(u0, z_bottom, u0 + w, z0 + h, cv::Scalar(200, 215, 225));
    for (double z = z_bottom; z < z0 + h; z += kSlat)
      c.line(u0, z, u0 + w, z, 0.008, cv::Scalar(150, 165, 175));
  }
  c.frame(u0, z0, u0 + w, z0 + h, kFrame, look.frame);
  for (int i = 1; i < look.mullion_cols; ++i)
  {
    const double u = u0 + w * i / look.mullion_cols;
    c.fill(u - kMullion / 2, z0, u + kMullion / 2, z0 + h, look.frame);
  }
  for (int j = 1; j < look.mullion_rows; ++j)
  {
    const double z = z0 + h * j / look.mullion_rows;
    c.fill(u0, z - kMullion / 2, u0 + w, z + kMullion / 2, look.frame);
  }
  if (look.sill)
  {
    c.fill(u0 - kSillOverhang, z0 - kSillDepth, u0 + w + kSillOverhang, z0, cv::Scalar(205, 210, 212));
    c.fill(u0 - kSillOverhang, z0 - kSillDepth - 0.03, u0 + w + kSillOverhang, z0 - kSillDepth,
           cv::Scalar(90, 95, 100));  // the sill's shadow line
  }
}

void glassDoor(Canvas& c, double u0, double w, double h, const cv::Scalar& frame, const cv::Mat& sky_photo,
               cv::RNG& rng)
{
  constexpr double kFrame = 0.08;
  constexpr double kBarHeight = 1.0;
  const cv::Rect r = c.rect(u0, 0.0, u0 + w, h);
  if (r.empty())
    return;
  cv::Mat g = glass(r.size(), sky_photo, rng, true);
  g.convertTo(g, -1, 0.75);  // deeper interior than a window
  g.copyTo(c.image()(r));
  c.frame(u0, 0.0, u0 + w, h, kFrame, frame);
  c.fill(u0 + w / 2 - kFrame / 2, 0.0, u0 + w / 2 + kFrame / 2, h, frame);
  c.fill(u0, 0.0, u0 + w, 0.15, frame);  // kick plates
  c.fill(u0 + 0.12, kBarHeight - 0.03, u0 + w / 2 - 0.12, kBarHeight + 0.03, cv::Scalar(200, 200, 200));
  c.fill(u0 + w / 2 + 0.12, kBarHeight - 0.03, u0 + w - 0.12, kBarHeight + 0.03, cv::Scalar(200, 200, 200));
}

void timberDoor(Canvas& c, double u0, double w, double h, const cv::Mat& wood, const cv::Scalar& frame,
                const std::string& plate)
{
  constexpr double kFrame = 0.06;
  constexpr double kHandleHeight = 1.0;
  cv::Mat grain;
  cv::rotate(wood, grain, cv::ROTATE_90_CLOCKWISE);
  c.photo(u0, 0.0, u0 + w, h, grain, cv::Rect2d(0.1, 0.05, 0.8, 0.9));
  const cv::Rect r = c.rect(u0, 0.0, u0 + w, h);
  if (!r.empty())
  {
    cv::Mat roi = c.image()(r);
    tintImage(roi, cv::Scalar(70, 100, 135));
  }
  c.frame(u0 - kFrame, 0.0, u0 + w + kFrame, h + kFrame, kFrame, frame);
  // A narrow vision panel and the handle.
  c.fill(u0 + w * 0.62, 1.25, u0 + w * 0.8, h - 0.25, cv::Scalar(70, 60, 55));
  c.frame(u0 + w * 0.62, 1.25, u0 + w * 0.8, h - 0.25, 0.015, cv::Scalar(160, 160, 160));
  c.fill(u0 + 0.06, kHandleHeight - 0.02, u0 + 0.2, kHandleHeight + 0.02, cv::Scalar(185, 185, 190));
  c.fill(u0 + 0.06, kHandleHeight - 0.05, u0 + 0.09, kHandleHeight + 0.05, cv::Scalar(150, 150, 155));
  if (!plate.empty())
  {
    c.fill(u0 + w * 0.15, 1.55, u0 + w * 0.55, 1.72, cv::Scalar(245, 245, 245));
    c.frame(u0 + w * 0.15, 1.55, u0 + w * 0.55, 1.72, 0.01, cv::Scalar(60, 60, 60));
    c.text(plate, u0 + w * 0.35, 1.635, 0.09, cv::Scalar(30, 30, 30));
  }
}

void sign(Canvas& c, double u_centre, double z_centre, const std::string& text, double text_height,
          const cv::Scalar& background, const cv::Scalar& foreground)
{
  int baseline = 0;
  const cv::Size unit = cv::getTextSize(text, cv::FONT_HERSHEY_DUPLEX, 1.0, 1, &baseline);
  const double width = text_height * unit.width / std::max(1, unit.height);
  const double half_w = 0.5 * width + 0.6 * text_height;
  const double half_h = 0.9 * text_height;
  c.fill(u_centre - half_w, z_centre - half_h, u_centre + half_w, z_centre + half_h, background);
  c.frame(u_centre - half_w, z_centre - half_h, u_centre + half_w, z_centre + half_h, 0.12 * text_height,
          foreground * 0.8);
  c.text(text, u_centre, z_centre, text_height, foreground, 0.14);
}

void poster(Canvas& c, double u0, double z0, double w, double h, const cv::Mat& photo, const cv::Rect2d& crop,
            const std::string& caption, const cv::Scalar& frame_colour)
{
  constexpr double kFrame = 0.04;
  const double band = caption.empty() ? 0.0 : std::min(0.22 * h, 0.3);
  c.fill(u0, z0, u0 + w, z0 + h, frame_colour);
  c.photo(u0 + kFrame, z0 + kFrame + band, u0 + w - kFrame, z0 + h - kFrame, photo, crop);
  if (!caption.empty())
  {
    c.fill(u0 + kFrame, z0 + kFrame, u0 + w - kFrame, z0 + kFrame + band, cv::Scalar(245, 245, 245));
    // Shrink the caption until it fits the band's width.
    double th = 0.5 * band;
    int baseline = 0;
    const cv::Size unit = cv::getTextSize(caption, cv::FONT_HERSHEY_DUPLEX, 1.0, 1, &baseline);
    const double max_w = w - 4 * kFrame;
    th = std::min(th, max_w * unit.height / std::max(1, unit.width));
    c.text(caption, u0 + w / 2, z0 + kFrame + band / 2, th, cv::Scalar(35, 35, 35), 0.15);
  }
}

void noticeBoard(Canvas& c, double u0, double z0, double w, double h, cv::RNG& rng)
{
  constexpr double kFrame = 0.035;
  c.fill(u0, z0, u0 + w, z0 + h, cv::Scalar(75, 125, 170));
  const cv::Rect r = c.rect(u0, z0, u0 + w, z0 + h);
  if (r.width > 2 && r.height > 2)
  {
    cv::Mat cork = c.image()(r).clone();
    cv::Mat n(r.height, r.width, CV_32F);
    rng.fill(n, cv::RNG::NORMAL, 0.0, 1.0);
    addNoise(cork, n, 14.0);
    cork.copyTo(c.image()(r));
  }
  const cv::Scalar papers[] = {
    { 245, 245, 245 }, { 170, 240, 250 }, { 220, 200, 250 }, { 250, 225, 190 }, { 200, 250, 205 }
  };
  const int n_sheets = rng.uniform(6, 11);
  for (int i = 0; i < n_sheets; ++i)
  {
    const double sw = rng.uniform(0.18, 0.3);
    const double sh = sw * rng.uniform(1.1, 1.45);
    const double su = u0 + kFrame + rng.uniform(0.0, std::max(0.01, w - 2 * kFrame - sw));
    const double sz = z0 + kFrame + rng.uniform(0.0, std::max(0.01, h - 2 * kFrame - sh));
    const cv::Scalar paper = papers[rng.uniform(0, 5)];
    c.fill(su, sz, su + sw, sz + sh, paper);
    // A heading and lines of "text".
    c.fill(su + 0.03, sz + sh - 0.07, su + sw * 0.8, sz + sh - 0.04, cv::Scalar(40, 40, 40));
    for (double z = sz + sh - 0.11; z > sz + 0.04; z -= 0.025)
      c.fill(su + 0.03, z, su + 0.03 + (sw - 0.06) * rng.uniform(0.5, 1.0), z + 0.008, cv::Scalar(110, 110, 110));
    c.disc(su + sw / 2, sz + sh - 0.02, 0.012, cv::Scalar(30, 30, 200));
  }
  c.frame(u0, z0, u0 + w, z0 + h, kFrame, cv::Scalar(60, 90, 120));
}

void radiator(Canvas& c, double u0, double z0, double w, double h)
{
  constexpr double kFin = 0.05;
  c.fill(u0, z0, u0 + w, z0 + h, cv::Scalar(228, 232, 232));
  for (double u = u0 + kFin; u < u0 + w; u += kFin)
    c.line(u, z0 + 0.02, u, z0 + h - 0.02, 0.008, cv::Scalar(165, 170, 170));
  c.fill(u0, z0 - 0.04, u0 + 0.04, z0, cv::Scalar(150, 150, 150));
}

void extinguisher(Canvas& c, double u_centre)
{
  const cv::Scalar red(30, 30, 200);
  c.fill(u_centre - 0.08, 0.35, u_centre + 0.08, 0.85, red);
  c.disc(u_centre, 0.85, 0.08, red);
  c.fill(u_centre - 0.03, 0.9, u_centre + 0.05, 0.98, cv::Scalar(40, 40, 40));
  c.line(u_centre + 0.05, 0.95, u_centre + 0.12, 0.6, 0.015, cv::Scalar(30, 30, 30));
  c.fill(u_centre - 0.07, 0.55, u_centre + 0.07, 0.7, cv::Scalar(235, 235, 235));
  // The sign above: a red square with a white flame-ish glyph.
  c.fill(u_centre - 0.1, 1.5, u_centre + 0.1, 1.7, red);
  c.text("F", u_centre, 1.6, 0.11, kWhite, 0.2);
}

// ---- tiling textures ------------------------------------------------------------------------

cv::Mat photoTile(const cv::Mat& photo, const cv::Rect2d& crop, double size_m, double ppm, const cv::Scalar& tint)
{
  const int half = atLeast1(toPx(0.5 * size_m, ppm));
  cv::Mat q = cropResized(photo, crop, cv::Size(half, half));
  tintImage(q, tint);
  return mirrorTile(q);
}

cv::Mat asphalt(double size_m, double ppm, double brightness, cv::RNG& rng)
{
  const int n = atLeast1(toPx(size_m, ppm));
  cv::Mat grain(n, n, CV_32F);
  rng.fill(grain, cv::RNG::NORMAL, 0.0, 1.0);
  grain = wrapBlur(grain, 0.7);
  cv::Scalar mean, stddev;
  cv::meanStdDev(grain, mean, stddev);
  grain /= std::max(1e-3, stddev[0]);
  cv::Mat patches =
      smoothNoise(n, n, atLeast1(static_cast<int>(size_m / 1.2)), atLeast1(static_cast<int>(size_m / 1.2)), true, rng);
  // Grain and patches scale with the brightness: dark asphalt is also low-contrast.
  cv::Mat v = brightness + 0.12 * brightness * grain + 0.09 * brightness * patches;
  // Speckles: a few light stones.
  const int stones = n * n / 180;
  for (int i = 0; i < stones; ++i)
    v.at<float>(rng.uniform(0, n), rng.uniform(0, n)) += static_cast<float>(rng.uniform(20.0, 45.0));
  cv::Mat g;
  v.convertTo(g, CV_8U);
  cv::Mat out;
  cv::cvtColor(g, out, cv::COLOR_GRAY2BGR);
  cv::multiply(out, cv::Scalar(1.0, 1.0, 0.97), out);
  return out;
}

cv::Mat paving(double size_m, double slab_m, double ppm, const cv::Scalar& colour, cv::RNG& rng)
{
  constexpr double kJoint = 0.015;
  const int slabs = std::max(1, static_cast<int>(std::lround(size_m / slab_m)));
  Canvas c(slabs * slab_m, slabs * slab_m, ppm, colour * 0.55);
  for (int i = 0; i < slabs; ++i)
    for (int j = 0; j < slabs; ++j)
      c.fill(i * slab_m + kJoint / 2, j * slab_m + kJoint / 2, (i + 1) * slab_m - kJoint / 2,
             (j + 1) * slab_m - kJoint / 2, jitter(colour, 10.0, rng));
  cv::Mat out = c.image();
  cv::Mat n(out.rows, out.cols, CV_32F);
  rng.fill(n, cv::RNG::NORMAL, 0.0, 1.0);
  addNoise(out, wrapBlur(n, 0.6), 10.0);
  return out;
}

cv::Mat roadPaint(double size_m, double ppm, const cv::Scalar& colour, cv::RNG& rng)
{
  const int n = atLeast1(toPx(size_m, ppm));
  cv::Mat out(n, n, CV_8UC3, colour);
  cv::Mat wear = smoothNoise(n, n, 6, 6, true, rng);
  cv::Mat grain(n, n, CV_32F);
  rng.fill(grain, cv::RNG::NORMAL, 0.0, 1.0);
  modulate(out, wear * 0.5 + wrapBlur(grain, 0.6) * 0.5, 0.12);
  return out;
}

cv::Mat floorTiles(double size_m, double tile_m, double ppm, const cv::Scalar& a, const cv::Scalar& b, cv::RNG& rng)
{
  constexpr double kGrout = 0.006;
  const int tiles = std::max(2, static_cast<int>(std::lround(size_m / tile_m)) / 2 * 2);
  const cv::Scalar grout = (a + b) * (0.5 * 0.82);  // a little darker than the tiles
  Canvas c(tiles * tile_m, tiles * tile_m, ppm, grout);
  for (int i = 0; i < tiles; ++i)
    for (int j = 0; j < tiles; ++j)
      c.fill(i * tile_m + kGrout, j * tile_m + kGrout, (i + 1) * tile_m - kGrout, (j + 1) * tile_m - kGrout,
             jitter((i + j) % 2 ? a : b, 5.0, rng));
  cv::Mat out = c.image();
  // Terrazzo-like speckle (relative to the tile brightness) and a faint polish variation.
  cv::Mat n(out.rows, out.cols, CV_32F);
  rng.fill(n, cv::RNG::NORMAL, 0.0, 1.0);
  addNoise(out, wrapBlur(n, 0.5), 0.06 * (a[1] + b[1]) / 2.0);
  modulate(out, smoothNoise(out.rows, out.cols, 4, 4, true, rng), 0.05);
  return out;
}

cv::Mat ceilingTiles(double size_u, double size_v, double ppm, bool lights, cv::RNG& rng)
{
  constexpr double kTile = 0.6;
  constexpr double kTBar = 0.025;
  Canvas c(size_u, size_v, ppm, cv::Scalar(170, 175, 178));
  for (double u = 0.0; u < size_u - 1e-6; u += kTile)
    for (double v = 0.0; v < size_v - 1e-6; v += kTile)
      c.fill(u + kTBar / 2, v + kTBar / 2, u + kTile - kTBar / 2, v + kTile - kTBar / 2,
             jitter(cv::Scalar(222, 226, 228), 3.0, rng));
  cv::Mat& img = c.image();
  // Fissured mineral-fibre tiles: fine dark pinholes.
  const int holes = img.rows * img.cols / 60;
  for (int i = 0; i < holes; ++i)
  {
    cv::Vec3b& p = img.at<cv::Vec3b>(rng.uniform(0, img.rows), rng.uniform(0, img.cols));
    p = p * 0.8;
  }
  if (lights)
  {
    // One 1.2 x 0.6 m recessed panel per repeat, in the middle.
    const double u0 = 0.5 * size_u - kTile;
    const double v0 = 0.5 * size_v - 0.5 * kTile;
    c.fill(u0, v0, u0 + 2 * kTile, v0 + kTile, cv::Scalar(252, 253, 253));
    c.frame(u0, v0, u0 + 2 * kTile, v0 + kTile, 0.03, cv::Scalar(200, 200, 200));
    for (int k = 1; k < 4; ++k)
      c.line(u0 + k * 0.3, v0, u0 + k * 0.3, v0 + kTile, 0.01, cv::Scalar(225, 228, 230));
  }
  return img.clone();
}

cv::Mat darkConcrete(double size_u, double size_v, double ppm, double brightness, cv::RNG& rng)
{
  const int w = atLeast1(toPx(size_u, ppm));
  const int h = atLeast1(toPx(size_v, ppm));
  cv::Mat n =
      smoothNoise(h, w, atLeast1(static_cast<int>(size_u / 2)), atLeast1(static_cast<int>(size_v / 2)), true, rng);
  cv::Mat grain(h, w, CV_32F);
  rng.fill(grain, cv::RNG::NORMAL, 0.0, 1.0);
  cv::Mat v = brightness + 2.5 * n + 1.5 * wrapBlur(grain, 0.8);
  cv::Mat g;
  v.convertTo(g, CV_8U);
  cv::Mat out;
  cv::cvtColor(g, out, cv::COLOR_GRAY2BGR);
  return out;
}

cv::Mat sky(int width, int height, const cv::Mat& foliage, cv::RNG& rng)
{
  constexpr double kTreeLineMaxDeg = 3.5;
  constexpr double kTreeLineMinDeg = 0.8;
  const cv::Vec3f zenith(205.f, 150.f, 95.f);
  const cv::Vec3f horizon(236.f, 222.f, 205.f);
  const cv::Vec3f cloud_top(248.f, 248.f, 248.f);
  const cv::Vec3f cloud_base(200.f, 197.f, 196.f);
  // Fractal cloud cover (three octaves), wrapped in azimuth; wider than tall.
  cv::Mat cover = smoothNoise(height, width, 12, 3, false, rng) * 0.55 +
                  smoothNoise(height, width, 36, 8, false, rng) * 0.3 +
                  smoothNoise(height, width, 110, 24, false, rng) * 0.15;
  cv::Mat shading = smoothNoise(height, width, 160, 40, false, rng);
  cv::Mat out(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y)
  {
    const float t = static_cast<float>(y) / std::max(1, height - 1);  // 0 zenith, 1 horizon
    const cv::Vec3f base = (1.f - t * t) * zenith + t * t * horizon;
    for (int x = 0; x < width; ++x)
    {
      const float c = cover.at<float>(y, x);
      const float amount = std::clamp((c - 0.04f) * 1.6f, 0.f, 0.92f);
      const float s = 0.5f + 0.5f * shading.at<float>(y, x);
      const cv::Vec3f cloud = s * cloud_top + (1.f - s) * cloud_base;
      const cv::Vec3f p = (1.f - amount) * base + amount * cloud;
      out.at<cv::Vec3b>(y, x) =
          cv::Vec3b(cv::saturate_cast<uchar>(p[0]), cv::saturate_cast<uchar>(p[1]), cv::saturate_cast<uchar>(p[2]));
    }
  }
  // The distant tree line: a dark foliage band whose height varies with azimuth.
  const double rows_per_deg = height / 90.0;
  cv::Mat trees;
  cv::resize(foliage, trees, cv::Size(width, atLeast1(static_cast<int>(kTreeLineMaxDeg * rows_per_deg) + 2)), 0, 0,
             cv::INTER_AREA);
  trees.convertTo(trees, -1, 0.45);
  cv::multiply(trees, cv::Scalar(0.8, 1.0, 0.8), trees);
  const cv::Mat profile = smoothNoise(1, width, 40, 2, false, rng);
  const cv::Mat fine = smoothNoise(1, width, 400, 2, false, rng);
  for (int x = 0; x < width; ++x)
  {
    const double p = 0.5 + 0.35 * profile.at<float>(0, x) + 0.15 * fine.at<float>(0, x);
    const double deg = kTreeLineMinDeg + (kTreeLineMaxDeg - kTreeLineMinDeg) * std::clamp(p, 0.0, 1.0);
    const int rows = static_cast<int>(deg * rows_per_deg);
    for (int k = 0; k < rows && k < trees.rows; ++k)
      out.at<cv::Vec3b>(height - 1 - k, x) = trees.at<cv::Vec3b>(trees.rows - 1 - k, x);
  }
  return out;
}

// ---- sprites -----------------------------------------------------------------------------------

namespace
{
/// Joins a BGR canvas and a mask canvas (channel 0 used) into BGRA.
cv::Mat withAlpha(const Canvas& colour, const Canvas& mask)
{
  std::vector<cv::Mat> ch;
  cv::split(colour.image(), ch);
  cv::Mat m;
  cv::extractChannel(mask.image(), m, 0);
  ch.push_back(m);
  cv::Mat out;
  cv::merge(ch, out);
  return out;
}
}  // namespace

cv::Mat tree(double width_m, double height_m, double ppm, const cv::Mat& foliage, const cv::Mat& bark, cv::RNG& rng)
{
  constexpr int kBlobs = 30;
  constexpr double kLeafTile = 0.9;  // m covered by one (mirror-tiled) foliage photo crop
  Canvas col(width_m, height_m, ppm, kBlack);
  Canvas mask(width_m, height_m, ppm, kBlack);
  const double cu = 0.5 * width_m;
  const double trunk_w = 0.06 * width_m + 0.15;
  const double crown_base = height_m * rng.uniform(0.3, 0.42);
  // Trunk: bark photo, darkened.
  col.photo(cu - trunk_w / 2, 0.0, cu + trunk_w / 2, crown_base + 0.5, bark, randomCrop(0.2, 0.6, rng));
  {
    const cv::Rect r = col.rect(cu - trunk_w / 2, 0.0, cu + trunk_w / 2, crown_base + 0.5);
    if (!r.empty())
    {
      cv::Mat roi = col.image()(r);
      tintImage(roi, cv::Scalar(55, 65, 75));
    }
  }
  mask.fill(cu - trunk_w / 2, 0.0, cu + trunk_w / 2, crown_base + 0.5, kOpaque);
  // Crown: clumps (discs) inside an ellipse, each lit from above-left: a shade map that the
  // fine foliage texture is multiplied with.
  const double crown_h = height_m - crown_base;
  const double crown_cz = crown_base + 0.5 * crown_h;
  cv::Mat shade(col.image().size(), CV_32F, cv::Scalar(0.0));
  const double s = ppm * 16.0;  // fixed-point scale for sub-pixel discs
  auto px = [&](double u, double z) {
    return cv::Point(static_cast<int>(u * s), static_cast<int>((height_m - z) * s));
  };
  for (int i = 0; i < kBlobs; ++i)
  {
    const double a = rng.uniform(0.0, 2.0 * M_PI);
    const double rr = std::sqrt(rng.uniform(0.0, 1.0));
    const double u = cu + 0.32 * width_m * rr * std::cos(a);
    const double z = crown_cz + 0.32 * crown_h * rr * std::sin(a);
    const double r = rng.uniform(0.16, 0.24) * std::min(width_m, crown_h);
    mask.disc(u, z, r, kOpaque);
    const double height_light = 0.45 + 0.3 * (z - crown_base) / crown_h;  // the top is sunnier
    cv::circle(shade, px(u, z), static_cast<int>(r * s), cv::Scalar(height_light), cv::FILLED, cv::LINE_AA, 4);
    cv::circle(shade, px(u - 0.3 * r, z + 0.3 * r), static_cast<int>(0.6 * r * s), cv::Scalar(height_light + 0.25),
               cv::FILLED, cv::LINE_AA, 4);
  }
  cv::GaussianBlur(shade, shade, cv::Size(), std::max(1.0, 0.08 * ppm));
  // Fine foliage: a patchwork of random crops of the photo, kLeafTile metres each (no repeats).
  Canvas leaf_canvas(width_m, height_m, ppm, kBlack);
  for (double u = 0.0; u < width_m; u += kLeafTile)
    for (double z = 0.0; z < height_m; z += kLeafTile)
      leaf_canvas.photo(u, z, u + kLeafTile, z + kLeafTile, foliage, randomCrop(0.3, 0.3, rng));
  cv::Mat leaves = leaf_canvas.image();
  tintImage(leaves, cv::Scalar(90, 118, 100));
  cv::Mat lf;
  leaves.convertTo(lf, CV_32FC3);
  cv::Mat shade3;
  cv::merge(std::vector<cv::Mat>{ shade, shade, shade }, shade3);
  lf = lf.mul(shade3);
  lf.convertTo(leaves, CV_8UC3);
  const cv::Rect crown = col.rect(0.0, crown_base, width_m, height_m);
  cv::Mat crown_mask;
  cv::extractChannel(mask.image()(crown), crown_mask, 0);
  leaves(crown).copyTo(col.image()(crown), crown_mask);
  // Ragged edge and a few see-through gaps.
  cv::Mat holes(mask.image().rows, mask.image().cols, CV_32F);
  rng.fill(holes, cv::RNG::UNIFORM, 0.0, 1.0);
  cv::GaussianBlur(holes, holes, cv::Size(), std::max(0.8, 0.05 * ppm));
  cv::Scalar h_mean, h_std;
  cv::meanStdDev(holes, h_mean, h_std);
  holes = (holes - h_mean[0]) / std::max(1e-4, h_std[0]);
  cv::Mat m;
  cv::extractChannel(mask.image(), m, 0);
  cv::Mat mf;
  m.convertTo(mf, CV_32F, 1.0 / 255.0);
  cv::GaussianBlur(mf, mf, cv::Size(), std::max(1.0, 0.12 * ppm));
  cv::Mat keep = (mf - 0.5) * 4.0 + holes * 0.9;
  cv::Mat crown_alpha = (keep > 0.0) & (mf > 0.35);
  cv::Mat trunk_alpha = cv::Mat::zeros(m.size(), CV_8U);
  const cv::Rect tr = col.rect(cu - trunk_w / 2, 0.0, cu + trunk_w / 2, crown_base + 0.3);
  trunk_alpha(tr).setTo(255);
  cv::Mat alpha = crown_alpha | trunk_alpha;
  std::vector<cv::Mat> ch;
  cv::split(col.image(), ch);
  ch.push_back(alpha);
  cv::Mat out;
  cv::merge(ch, out);
  return out;
}

cv::Mat person(double width_m, double height_m, double ppm, const cv::Mat& top_photo, const cv::Mat& bottom_photo,
               cv::RNG& rng)
{
  Canvas col(width_m, height_m, ppm, kBlack);
  Canvas mask(width_m, height_m, ppm, kBlack);
  const double cu = 0.5 * width_m;
  const double s = height_m / 1.75;  // body proportions scale with the height
  const cv::Scalar skins[] = { { 150, 180, 225 }, { 110, 145, 195 }, { 70, 100, 140 }, { 45, 65, 95 } };
  const cv::Scalar skin = skins[rng.uniform(0, 4)];
  const cv::Scalar hair = jitter(cv::Scalar(30, 40, 55), 15.0, rng);
  const cv::Scalar top_tint(rng.uniform(40, 200), rng.uniform(40, 200), rng.uniform(40, 200));
  const cv::Scalar bottom_tint(rng.uniform(60, 140), rng.uniform(40, 110), rng.uniform(30, 90));
  // Legs (slightly apart: mid-stride), trousers from a photo.
  const double leg_w = 0.14 * s;
  const double stride = rng.uniform(0.02, 0.12) * s;
  for (int side = -1; side <= 1; side += 2)
  {
    const double u = cu + side * (0.06 * s + stride);
    col.photo(u - leg_w / 2, 0.08 * s, u + leg_w / 2, 0.92 * s, bottom_photo, randomCrop(0.1, 0.4, rng));
    mask.fill(u - leg_w / 2, 0.08 * s, u + leg_w / 2, 0.92 * s, kOpaque);
    col.fill(u - leg_w / 2 - 0.02, 0.0, u + leg_w / 2 + 0.03, 0.08 * s, cv::Scalar(30, 30, 35));
    mask.fill(u - leg_w / 2 - 0.02, 0.0, u + leg_w / 2 + 0.03, 0.08 * s, kOpaque);
  }
  {
    const cv::Rect r = col.rect(cu - 0.2 * s, 0.08 * s, cu + 0.2 * s, 0.92 * s);
    cv::Mat roi = col.image()(r);
    tintImage(roi, bottom_tint);
  }
  // Torso and arms: a jacket from a photo, strongly tinted.
  const double shoulder = 0.21 * s;
  col.photo(cu - shoulder, 0.88 * s, cu + shoulder, 1.47 * s, top_photo, randomCrop(0.2, 0.3, rng));
  mask.fill(cu - shoulder, 0.88 * s, cu + shoulder, 1.47 * s, kOpaque);
  for (int side = -1; side <= 1; side += 2)
  {
    const double u = cu + side * (shoulder + 0.045 * s);
    col.photo(u - 0.05 * s, 0.82 * s, u + 0.05 * s, 1.44 * s, top_photo, randomCrop(0.1, 0.3, rng));
    mask.fill(u - 0.05 * s, 0.82 * s, u + 0.05 * s, 1.44 * s, kOpaque);
  }
  {
    const cv::Rect r = col.rect(cu - shoulder - 0.1 * s, 0.82 * s, cu + shoulder + 0.1 * s, 1.47 * s);
    cv::Mat roi = col.image()(r);
    tintImage(roi, top_tint);
  }
  for (int side = -1; side <= 1; side += 2)
  {
    const double u = cu + side * (shoulder + 0.045 * s);
    col.disc(u, 0.8 * s, 0.05 * s, skin);
    mask.disc(u, 0.8 * s, 0.05 * s, kOpaque);
  }
  // Neck, head, hair.
  col.fill(cu - 0.04 * s, 1.45 * s, cu + 0.04 * s, 1.53 * s, skin);
  mask.fill(cu - 0.04 * s, 1.45 * s, cu + 0.04 * s, 1.53 * s, kOpaque);
  col.disc(cu, 1.63 * s, 0.105 * s, skin);
  mask.disc(cu, 1.63 * s, 0.105 * s, kOpaque);
  col.disc(cu, 1.68 * s, 0.095 * s, hair);
  col.fill(cu - 0.1 * s, 1.62 * s, cu + 0.1 * s, 1.68 * s, skin);
  col.disc(cu - 0.035 * s, 1.64 * s, 0.012 * s, cv::Scalar(30, 30, 30));
  col.disc(cu + 0.035 * s, 1.64 * s, 0.012 * s, cv::Scalar(30, 30, 30));
  return withAlpha(col, mask);
}

cv::Mat lampPost(double width_m, double height_m, double ppm)
{
  Canvas col(width_m, height_m, ppm, kBlack);
  Canvas mask(width_m, height_m, ppm, kBlack);
  const double cu = 0.5 * width_m;
  const cv::Scalar metal(70, 72, 75);
  const double pole = 0.1;
  col.fill(cu - pole / 2, 0.0, cu + pole / 2, height_m - 0.25, metal);
  mask.fill(cu - pole / 2, 0.0, cu + pole / 2, height_m - 0.25, kOpaque);
  col.fill(cu - 0.1, 0.0, cu + 0.1, 0.5, metal * 0.8);
  mask.fill(cu - 0.1, 0.0, cu + 0.1, 0.5, kOpaque);
  col.fill(cu - 0.45 * width_m, height_m - 0.3, cu + 0.45 * width_m, height_m - 0.12, metal);
  mask.fill(cu - 0.45 * width_m, height_m - 0.3, cu + 0.45 * width_m, height_m - 0.12, kOpaque);
  col.fill(cu - 0.4 * width_m, height_m - 0.36, cu + 0.4 * width_m, height_m - 0.3, cv::Scalar(210, 235, 245));
  mask.fill(cu - 0.4 * width_m, height_m - 0.36, cu + 0.4 * width_m, height_m - 0.3, kOpaque);
  return withAlpha(col, mask);
}

cv::Mat carSide(double length_m, double height_m, double ppm, const cv::Scalar& body, const cv::Mat& sky_photo,
                cv::RNG& rng)
{
  Canvas col(length_m, height_m, ppm, kBlack);
  Canvas mask(length_m, height_m, ppm, kBlack);
  constexpr double kWheelR = 0.31;
  const double sill = 0.25;
  const double belt = 0.92;
  // Lower body and cabin (a trapezoid drawn as a polygon in both canvases).
  col.fill(0.05, sill, length_m - 0.05, belt, body);
  mask.fill(0.05, sill, length_m - 0.05, belt, kOpaque);
  const double c0 = length_m * 0.22;
  const double c1 = length_m * 0.82;
  auto cabin = [&](Canvas& c, const cv::Scalar& colour) {
    const double ppm_c = c.pxPerMetre();
    std::vector<cv::Point> poly = {
      { toPx(c0, ppm_c), toPx(height_m - belt, ppm_c) },
      { toPx(c0 + 0.45, ppm_c), toPx(0.0, ppm_c) },
      { toPx(c1 - 0.35, ppm_c), toPx(0.0, ppm_c) },
      { toPx(c1, ppm_c), toPx(height_m - belt, ppm_c) },
    };
    cv::fillConvexPoly(c.image(), poly, colour, cv::LINE_AA);
  };
  cabin(col, body);
  cabin(mask, kOpaque);
  // Side windows.
  const cv::Rect wr = col.rect(c0 + 0.25, belt + 0.05, c1 - 0.2, height_m - 0.07);
  if (!wr.empty())
  {
    cv::Mat g = glass(wr.size(), sky_photo, rng, false);
    g.convertTo(g, -1, 0.6);
    g.copyTo(col.image()(wr));
  }
  col.fill(0.5 * (c0 + c1) - 0.04, belt, 0.5 * (c0 + c1) + 0.04, height_m, body * 0.8);
  // Door seams and handles, lights.
  col.line(0.5 * (c0 + c1), sill + 0.05, 0.5 * (c0 + c1), belt, 0.012, body * 0.55);
  col.line(c0 + 0.1, sill + 0.05, c0 + 0.1, belt, 0.012, body * 0.55);
  col.fill(0.5 * (c0 + c1) - 0.25, belt - 0.12, 0.5 * (c0 + c1) - 0.1, belt - 0.09, body * 0.5);
  col.fill(0.05, sill + 0.35, 0.18, sill + 0.5, cv::Scalar(60, 60, 200));
  col.fill(length_m - 0.16, sill + 0.35, length_m - 0.05, sill + 0.5, cv::Scalar(200, 220, 230));
  // Wheels.
  for (double u : { 0.78, length_m - 0.78 })
  {
    col.disc(u, kWheelR, kWheelR + 0.05, body * 0.3);
    col.disc(u, kWheelR, kWheelR, cv::Scalar(25, 25, 25));
    col.disc(u, kWheelR, 0.6 * kWheelR, cv::Scalar(165, 165, 170));
    col.disc(u, kWheelR, 0.15 * kWheelR, cv::Scalar(90, 90, 95));
    mask.disc(u, kWheelR, kWheelR + 0.05, kOpaque);
  }
  return withAlpha(col, mask);
}

cv::Mat carEnd(double width_m, double height_m, double ppm, const cv::Scalar& body, bool front)
{
  Canvas col(width_m, height_m, ppm, kBlack);
  Canvas mask(width_m, height_m, ppm, kBlack);
  const double sill = 0.25;
  const double belt = 0.92;
  col.fill(0.0, 0.0, width_m, belt, body);
  mask.fill(0.0, 0.0, width_m, belt, kOpaque);
  col.fill(0.15, belt, width_m - 0.15, height_m - 0.03, body);
  mask.fill(0.15, belt, width_m - 0.15, height_m - 0.03, kOpaque);
  col.fill(0.25, belt + 0.05, width_m - 0.25, height_m - 0.1, cv::Scalar(55, 50, 45));
  col.fill(0.0, 0.0, width_m, sill, cv::Scalar(30, 30, 30));
  const cv::Scalar lamp = front ? cv::Scalar(215, 230, 240) : cv::Scalar(40, 40, 190);
  col.fill(0.08, belt - 0.25, 0.38, belt - 0.1, lamp);
  col.fill(width_m - 0.38, belt - 0.25, width_m - 0.08, belt - 0.1, lamp);
  col.fill(0.5 * width_m - 0.26, sill + 0.08, 0.5 * width_m + 0.26, sill + 0.2, kWhite);
  col.frame(0.5 * width_m - 0.26, sill + 0.08, 0.5 * width_m + 0.26, sill + 0.2, 0.01, kBlack);
  if (front)
    col.fill(0.5 * width_m - 0.3, belt - 0.3, 0.5 * width_m + 0.3, belt - 0.12, cv::Scalar(40, 40, 40));
  return withAlpha(col, mask);
}

}  // namespace paint
}  // namespace synth
}  // namespace omni_topo_slam
