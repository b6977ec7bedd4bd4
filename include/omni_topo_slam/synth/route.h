/**
 * @file route.h
 * @brief The closed centre line a synthetic robot drives: straight pieces joined by circular
 * arcs, parametrised by arc length.
 */
#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace omni_topo_slam
{
namespace synth
{
/**
 * @brief A closed, smooth (C1) planar curve made of line segments and circular arcs.
 *
 * Arc length s runs in the forward direction from the start point; every query wraps s into
 * [0, length()). On a rounded rectangle (driven counter-clockwise) the left normal points into
 * the loop; a route from corners may turn either way and may cross itself.
 */
class Route
{
public:
  Route() = default;

  /**
   * @brief The rectangle [min, max] with corners rounded by `radius`, driven counter-clockwise
   * from the middle of its bottom (min.y) side, heading +x.
   * @throws std::invalid_argument if the rectangle is empty or radius is not in (0, half the
   * shorter side].
   */
  static Route roundedRectangle(const cv::Point2d& min, const cv::Point2d& max, double radius);

  /**
   * @brief The closed polygon through `corners` (in driving order), each corner rounded by a
   * circular arc of `radius` tangent to both sides, driven from the middle of the side
   * corners[0] -> corners[1], heading along it. The polygon may turn either way at each corner
   * and may cross itself (a figure of eight).
   * @throws std::invalid_argument for fewer than 3 corners, repeated or U-turn corners, radius
   * <= 0, or arcs that do not fit on their sides (on side 0, each arc within its half).
   */
  static Route fromCorners(const std::vector<cv::Point2d>& corners, double radius);

  double length() const { return length_; }
  /** @brief The point at arc length s (wrapped). */
  cv::Point2d point(double s) const;
  /** @brief The forward tangent direction at s (rad, counter-clockwise from +x). */
  double heading(double s) const;
  /** @brief Signed curvature at s (1/m, > 0 turning left, 0 on straights). */
  double curvature(double s) const;
  /** @brief The unit left normal at s. */
  cv::Point2d leftNormal(double s) const;
  /** @brief The point at s displaced by `offset` metres along the left normal. */
  cv::Point2d offsetPoint(double s, double offset) const;
  /** @brief Points every `step` metres (at least 3), for rasterising the road. */
  std::vector<cv::Point2d> sample(double step) const;
  /** @brief Arc length of the point of the route nearest to p (by dense sampling). */
  double nearestArcLength(const cv::Point2d& p) const;

private:
  struct Piece
  {
    double s0 = 0.0;       ///< arc length at the start of the piece
    double len = 0.0;      ///< arc length of the piece
    cv::Point2d start;     ///< start point
    double heading0 = 0;   ///< heading at the start (rad)
    double curvature = 0;  ///< 1/radius, > 0 turning left, 0 for a line
  };
  const Piece& pieceAt(double& s) const;
  /// The point `s` metres into piece p.
  static cv::Point2d pointOn(const Piece& p, double s);

  std::vector<Piece> pieces_;
  double length_ = 0.0;
};

}  // namespace synth
}  // namespace omni_topo_slam
