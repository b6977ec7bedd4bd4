#include "omni_topo_slam/synth/route.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace omni_topo_slam
{
namespace synth
{
namespace
{
/// Spacing of the samples nearestArcLength() searches (m).
constexpr double kNearestSearchStep = 0.05;
/// A corner of fromCorners() must turn by less than pi minus this (rad): no U-turns.
constexpr double kMinCornerAngle = 0.05;
}  // namespace

Route Route::roundedRectangle(const cv::Point2d& min, const cv::Point2d& max, double radius)
{
  const double w = max.x - min.x;
  const double h = max.y - min.y;
  if (!(w > 0.0) || !(h > 0.0))
    throw std::invalid_argument("Route::roundedRectangle: max must exceed min on both axes");
  if (!(radius > 0.0) || radius > 0.5 * std::min(w, h))
    throw std::invalid_argument("Route::roundedRectangle: radius must be in (0, " +
                                std::to_string(0.5 * std::min(w, h)) + "]");
  Route r;
  cv::Point2d p(0.5 * (min.x + max.x), min.y);
  double heading = 0.0;
  // Half of the bottom side, then (arc, side) four times, ending with the other bottom half.
  const double sides[4] = { h - 2 * radius, w - 2 * radius, h - 2 * radius, 0.5 * w - radius };
  auto add = [&](double len, double curvature) {
    if (len <= 0.0)
      return;
    Piece piece;
    piece.s0 = r.length_;
    piece.len = len;
    piece.start = p;
    piece.heading0 = heading;
    piece.curvature = curvature;
    r.pieces_.push_back(piece);
    r.length_ += len;
    if (curvature == 0.0)
    {
      p += len * cv::Point2d(std::cos(heading), std::sin(heading));
    }
    else
    {
      const double rad = 1.0 / curvature;
      const cv::Point2d centre = p + rad * cv::Point2d(-std::sin(heading), std::cos(heading));
      heading += len * curvature;
      p = centre + rad * cv::Point2d(std::sin(heading), -std::cos(heading));
    }
  };
  add(0.5 * w - radius, 0.0);
  for (double side : sides)
  {
    add(0.5 * M_PI * radius, 1.0 / radius);
    add(side, 0.0);
  }
  return r;
}

Route Route::fromCorners(const std::vector<cv::Point2d>& corners, double radius)
{
  const std::size_t n = corners.size();
  if (n < 3)
    throw std::invalid_argument("Route::fromCorners: at least 3 corners required");
  if (!(radius > 0.0))
    throw std::invalid_argument("Route::fromCorners: radius must be > 0");
  // Per corner: the turn angle (signed, left positive) and the tangent length of its arc.
  std::vector<double> turn(n);
  std::vector<double> tangent(n);
  const auto side = [&](std::size_t i) { return corners[(i + 1) % n] - corners[i]; };
  for (std::size_t i = 0; i < n; ++i)
  {
    const cv::Point2d in = side((i + n - 1) % n);
    const cv::Point2d out = side(i);
    if (cv::norm(in) <= 0.0 || cv::norm(out) <= 0.0)
      throw std::invalid_argument("Route::fromCorners: repeated corner " + std::to_string(i));
    turn[i] = std::remainder(std::atan2(out.y, out.x) - std::atan2(in.y, in.x), 2.0 * M_PI);
    if (std::abs(turn[i]) > M_PI - kMinCornerAngle)
      throw std::invalid_argument("Route::fromCorners: corner " + std::to_string(i) + " turns back");
    tangent[i] = radius * std::tan(0.5 * std::abs(turn[i]));
  }
  for (std::size_t i = 0; i < n; ++i)
  {
    if (tangent[i] + tangent[(i + 1) % n] > cv::norm(side(i)) + 1e-9)
      throw std::invalid_argument("Route::fromCorners: the arcs at corners " + std::to_string(i) + " and " +
                                  std::to_string((i + 1) % n) + " do not fit on the side between them");
  }
  const double half0 = 0.5 * cv::norm(side(0));
  if (tangent[0] > half0 || tangent[1] > half0)
    throw std::invalid_argument("Route::fromCorners: the arcs at corners 0 and 1 must each fit on half of side 0");
  Route r;
  cv::Point2d p = 0.5 * (corners[0] + corners[1]);
  double heading = std::atan2(side(0).y, side(0).x);
  auto add = [&](double len, double curvature) {
    if (len <= 0.0)
      return;
    Piece piece;
    piece.s0 = r.length_;
    piece.len = len;
    piece.start = p;
    piece.heading0 = heading;
    piece.curvature = curvature;
    r.pieces_.push_back(piece);
    r.length_ += len;
    p = pointOn(piece, len);  // the end point, exactly as point() evaluates it
    heading += len * curvature;
  };
  // Half of side 0, then (arc, side) per corner, ending with the first half of side 0.
  add(half0 - tangent[1], 0.0);
  for (std::size_t k = 1; k <= n; ++k)
  {
    const std::size_t i = k % n;
    if (turn[i] != 0.0)
      add(radius * std::abs(turn[i]), (turn[i] > 0.0 ? 1.0 : -1.0) / radius);
    const double len = cv::norm(side(i)) - tangent[i] - tangent[(i + 1) % n];
    add(i == 0 ? half0 - tangent[0] : len, 0.0);
  }
  return r;
}

cv::Point2d Route::pointOn(const Piece& p, double s)
{
  if (p.curvature == 0.0)
    return p.start + s * cv::Point2d(std::cos(p.heading0), std::sin(p.heading0));
  const double rad = 1.0 / p.curvature;
  const cv::Point2d centre = p.start + rad * cv::Point2d(-std::sin(p.heading0), std::cos(p.heading0));
  const double h = p.heading0 + s * p.curvature;
  return centre + rad * cv::Point2d(std::sin(h), -std::cos(h));
}

const Route::Piece& Route::pieceAt(double& s) const
{
  s = std::fmod(s, length_);
  if (s < 0.0)
    s += length_;
  auto it = std::upper_bound(pieces_.begin(), pieces_.end(), s, [](double v, const Piece& p) { return v < p.s0; });
  const Piece& piece = *(it == pieces_.begin() ? it : it - 1);
  s -= piece.s0;
  return piece;
}

cv::Point2d Route::point(double s) const
{
  const Piece& p = pieceAt(s);
  return pointOn(p, s);
}

double Route::heading(double s) const
{
  const Piece& p = pieceAt(s);
  return std::remainder(p.heading0 + s * p.curvature, 2.0 * M_PI);
}

double Route::curvature(double s) const
{
  return pieceAt(s).curvature;
}

cv::Point2d Route::leftNormal(double s) const
{
  const double h = heading(s);
  return { -std::sin(h), std::cos(h) };
}

cv::Point2d Route::offsetPoint(double s, double offset) const
{
  return point(s) + offset * leftNormal(s);
}

std::vector<cv::Point2d> Route::sample(double step) const
{
  const int n = std::max(3, static_cast<int>(std::ceil(length_ / step)));
  std::vector<cv::Point2d> pts;
  pts.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i)
    pts.push_back(point(length_ * i / n));
  return pts;
}

double Route::nearestArcLength(const cv::Point2d& q) const
{
  double best_s = 0.0;
  double best_d = std::numeric_limits<double>::infinity();
  for (double s = 0.0; s < length_; s += kNearestSearchStep)
  {
    const cv::Point2d d = point(s) - q;
    const double d2 = d.dot(d);
    if (d2 < best_d)
    {
      best_d = d2;
      best_s = s;
    }
  }
  return best_s;
}

}  // namespace synth
}  // namespace omni_topo_slam
