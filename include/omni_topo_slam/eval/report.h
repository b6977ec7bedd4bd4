/**
 * @file report.h
 * @brief What evaluate_map reports: the figures of a map, its oracle, the sweeps and a detector,
 * as JSON with stable keys and as tables for people.
 */
#pragma once

#include <optional>
#include <ostream>
#include <string>

#include "omni_topo_slam/eval/loop_closures.h"
#include "omni_topo_slam/eval/metrics.h"
#include "omni_topo_slam/eval/sweeps.h"

namespace omni_topo_slam
{
/** @brief Everything evaluate_map reports. */
struct MetricsReport
{
  MapEvaluation map;
  std::optional<MapEvaluation> oracle;
  std::optional<PrCurve> sweep;
  std::optional<DetectorEvaluation> detector;
  std::optional<PrCurve> detector_sweep;
};

/**
 * @brief The report as JSON with stable keys: revisit_precision, revisit_recall, revisit_f1,
 * node_precision, node_recall, edge_precision, nodes_per_place, num_nodes, num_frames, the counts
 * behind them, per_lap: [...], oracle: {...}, sweep: {...}, loop_closures: {...}. NaN -> null.
 */
std::string metricsToJson(const MetricsReport& report);

/// Prints a table (overall, then one row per lap) of a map's figures; NaN prints as "-".
void printEvaluationTable(std::ostream& os, const MapEvaluation& evaluation, const std::string& title);

/// Prints the whole report: map, oracle, sweep and detector figures, for humans.
void printReport(std::ostream& os, const MetricsReport& report);

}  // namespace omni_topo_slam
