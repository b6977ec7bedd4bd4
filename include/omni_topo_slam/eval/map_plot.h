/**
 * @file map_plot.h
 * @brief Pictures for evaluation: the topological map drawn over the true trajectory (in the
 * manner of Figure 1 of Romero & Cazorla 2010) and precision-recall curves of threshold sweeps.
 */
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "omni_topo_slam/core/mapping/map_snapshot.h"
#include "omni_topo_slam/eval/ground_truth.h"
#include "omni_topo_slam/eval/sweeps.h"

namespace omni_topo_slam
{
/** @brief How the map picture is laid out. */
struct MapPlotOptions
{
  int plot_width = 1200;            ///< most px across the map area; > 0
  int plot_height = 1000;           ///< most px down the map area (it takes the route's aspect ratio); > 0
  double radius = 5.0;              ///< R (m): an edge whose places have no members within 2R is a false link
  std::string title;                ///< drawn at the top
  std::vector<std::string> legend;  ///< key figures, one per line, listed in the legend panel

  /// @throws std::invalid_argument naming the parameter and its allowed range.
  void validate() const;
};

/**
 * @brief Draws the map over the trajectory (BGR, CV_8UC3).
 *
 * The route in grey (broken where consecutive frames are more than 2R apart), members as small
 * dots and places as circles at their members' mean position, both coloured by place id (circle
 * area grows with the member count), edges as lines, edges made by a loop closure (first crossed by a
 * frame flagged loop_closure) in orange,
 * false links (no members within 2R) dashed red, unassigned ground-truth frames as black
 * crosses; a scale bar in metres and a legend panel with the options' key figures. Positions come
 * from `truth`, else from the frames' own poses; frames with neither are not drawn.
 * @throws std::invalid_argument for bad options.
 */
cv::Mat drawMapOverTrajectory(const MapSnapshot& map, const std::vector<GroundTruthFrame>& truth,
                              const MapPlotOptions& options = {});

/** @brief How the precision-recall picture is laid out. */
struct PrPlotOptions
{
  int size = 800;     ///< px of the square plot area; > 0
  std::string title;  ///< drawn at the top
};

/**
 * @brief Draws precision (y) against recall (x) of one or more sweeps (BGR, CV_8UC3), each curve
 * in its own colour, with its recall at 100% precision marked and listed in a legend.
 */
cv::Mat drawPrecisionRecall(const std::vector<PrCurve>& curves, const PrPlotOptions& options = {});

/// Encodes `image` as PNG and writes it atomically. @throws std::runtime_error.
void writePng(const cv::Mat& image, const std::string& path);

}  // namespace omni_topo_slam
