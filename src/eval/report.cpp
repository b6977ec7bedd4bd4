/**
 * @file report.cpp
 * @brief evaluate_map's JSON and tables (see report.h).
 */
#include "omni_topo_slam/eval/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

namespace omni_topo_slam
{
namespace
{
using OrderedJson = nlohmann::ordered_json;

/// JSON has no NaN: undefined figures are null.
OrderedJson number(double v)
{
  return std::isfinite(v) ? OrderedJson(v) : OrderedJson(nullptr);
}

OrderedJson scoreToJson(const MapScore& s)
{
  OrderedJson j;
  if (s.lap != kAllLaps)
    j["lap"] = s.lap;
  j["revisit_precision"] = number(s.revisitPrecision());
  j["revisit_recall"] = number(s.revisitRecall());
  j["revisit_f1"] = number(s.revisitF1());
  j["node_precision"] = number(s.nodePrecision());
  j["node_recall"] = number(s.nodeRecall());
  j["edge_precision"] = number(s.edgePrecision());
  j["nodes_per_place"] = number(s.nodesPerPlace());
  j["num_nodes"] = s.num_nodes;
  j["num_frames"] = s.num_frames;
  j["num_places"] = s.num_places;
  j["new_nodes"] = s.new_nodes;
  j["num_unassigned"] = s.num_unassigned;
  j["num_edges"] = s.num_edges;
  j["loop_closure_precision"] = number(s.loopClosurePrecision());
  j["counts"] = { { "revisits_ground_truth", s.revisits.ground_truth },
                  { "revisits_predicted", s.revisits.predicted },
                  { "revisits_correct", s.revisits.correct },
                  { "shared_pairs", s.shared_pairs },
                  { "shared_pairs_within_2r", s.shared_pairs_close },
                  { "pairs_within_r", s.near_pairs },
                  { "pairs_within_r_shared", s.near_pairs_shared },
                  { "edges_correct", s.correct_edges },
                  { "loop_closures", s.loop_closures },
                  { "loop_closures_correct", s.correct_loop_closures } };
  return j;
}

OrderedJson evaluationToJson(const MapEvaluation& e)
{
  OrderedJson j = scoreToJson(e.overall);
  j["frames_without_ground_truth"] = e.frames_without_ground_truth;
  j["per_lap"] = OrderedJson::array();
  for (const MapScore& lap : e.per_lap)
    j["per_lap"].push_back(scoreToJson(lap));
  return j;
}

OrderedJson revisitsToJson(const RevisitCounts& c)
{
  OrderedJson j;
  j["revisit_precision"] = number(c.precision());
  j["revisit_recall"] = number(c.recall());
  j["revisit_f1"] = number(c.f1());
  j["revisits_ground_truth"] = c.ground_truth;
  j["predictions"] = c.predicted;
  j["predictions_correct"] = c.correct;
  j["revisits_recalled"] = c.recalled;
  return j;
}

OrderedJson curveToJson(const PrCurve& curve)
{
  OrderedJson j;
  j["name"] = curve.name;
  j["recall_at_full_precision"] = number(curve.recall_at_full_precision);
  j["threshold_at_full_precision"] = number(curve.threshold_at_full_precision);
  j["max_f1"] = number(curve.max_f1);
  j["threshold_at_max_f1"] = number(curve.threshold_at_max_f1);
  j["revisits_ground_truth"] = curve.ground_truth;
  j["points_columns"] = { "threshold", "precision", "recall", "predicted", "correct" };
  j["points"] = OrderedJson::array();
  for (const PrPoint& p : curve.points)
    j["points"].push_back({ number(p.threshold), number(p.counts.precision()), number(p.counts.recall()),
                            p.counts.predicted, p.counts.correct });
  return j;
}

/// Indented JSON whose arrays of plain values stay on one line (PR points, counts).
void appendPretty(const OrderedJson& j, std::string& out, int indent)
{
  const std::string pad(static_cast<std::size_t>(indent) + 2, ' ');
  auto flat = [](const OrderedJson& a) {
    return std::none_of(a.begin(), a.end(), [](const OrderedJson& e) { return e.is_structured(); });
  };
  if (j.is_object() && !j.empty())
  {
    out += "{\n";
    std::size_t i = 0;
    for (auto it = j.begin(); it != j.end(); ++it, ++i)
    {
      out += pad + OrderedJson(it.key()).dump() + ": ";
      appendPretty(it.value(), out, indent + 2);
      out += i + 1 < j.size() ? ",\n" : "\n";
    }
    out += std::string(static_cast<std::size_t>(indent), ' ') + "}";
  }
  else if (j.is_array() && !j.empty() && !flat(j))
  {
    out += "[\n";
    for (std::size_t i = 0; i < j.size(); ++i)
    {
      out += pad;
      appendPretty(j[i], out, indent + 2);
      out += i + 1 < j.size() ? ",\n" : "\n";
    }
    out += std::string(static_cast<std::size_t>(indent), ' ') + "]";
  }
  else
  {
    out += j.dump(-1, ' ', false, OrderedJson::error_handler_t::replace);
  }
}

std::string cell(double v, int width, int precision)
{
  char buffer[64];
  if (std::isfinite(v))
    std::snprintf(buffer, sizeof(buffer), "%*.*f", width, precision, v);
  else
    std::snprintf(buffer, sizeof(buffer), "%*s", width, "-");
  return buffer;
}

std::string cell(std::size_t v, int width)
{
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%*zu", width, v);
  return buffer;
}

std::string pad(const std::string& s, std::size_t width)
{
  return s.size() >= width ? s : s + std::string(width - s.size(), ' ');
}

constexpr int kFigureWidth = 8;
constexpr int kCountWidth = 7;
constexpr int kDigits = 3;
constexpr std::size_t kScopeWidth = 9;

void printScoreRow(std::ostream& os, const std::string& scope, const MapScore& s)
{
  os << pad(scope, kScopeWidth) << cell(s.num_frames, kCountWidth) << cell(s.num_nodes, kCountWidth)
     << cell(s.num_places, kCountWidth) << cell(s.nodesPerPlace(), kFigureWidth, 2)
     << cell(s.revisitPrecision(), kFigureWidth, kDigits) << cell(s.revisitRecall(), kFigureWidth, kDigits)
     << cell(s.revisitF1(), kFigureWidth, kDigits) << cell(s.nodePrecision(), kFigureWidth, kDigits)
     << cell(s.nodeRecall(), kFigureWidth, kDigits) << cell(s.edgePrecision(), kFigureWidth, kDigits)
     << cell(s.num_unassigned, kCountWidth) << "\n";
}

void printRevisitRow(std::ostream& os, const std::string& scope, const RevisitCounts& c)
{
  os << pad(scope, kScopeWidth) << cell(c.predicted, kCountWidth) << cell(c.ground_truth, kCountWidth)
     << cell(c.precision(), kFigureWidth, kDigits) << cell(c.recall(), kFigureWidth, kDigits)
     << cell(c.f1(), kFigureWidth, kDigits) << "\n";
}

void printCurve(std::ostream& os, const PrCurve& curve)
{
  os << "sweep over " << curve.name << ": " << curve.points.size() << " thresholds, recall at 100% precision "
     << cell(curve.recall_at_full_precision, 0, kDigits) << " (threshold "
     << cell(curve.threshold_at_full_precision, 0, kDigits) << "), max F1 " << cell(curve.max_f1, 0, kDigits)
     << " (threshold " << cell(curve.threshold_at_max_f1, 0, kDigits) << ")\n";
}
}  // namespace

std::string metricsToJson(const MetricsReport& report)
{
  OrderedJson j;
  j["radius"] = report.map.params.radius;
  j["min_gap"] = report.map.params.min_gap;
  const OrderedJson map_figures = evaluationToJson(report.map);
  for (const auto& [key, value] : map_figures.items())
    j[key] = value;
  if (report.oracle)
    j["oracle"] = evaluationToJson(*report.oracle);
  if (report.sweep)
    j["sweep"] = curveToJson(*report.sweep);
  if (report.detector)
  {
    OrderedJson d = revisitsToJson(report.detector->overall);
    d["lines_without_ground_truth"] = report.detector->lines_without_ground_truth;
    d["per_lap"] = OrderedJson::array();
    for (const LapRevisits& lap : report.detector->per_lap)
    {
      OrderedJson l;
      l["lap"] = lap.lap;
      const OrderedJson figures = revisitsToJson(lap.revisits);
      for (const auto& [key, value] : figures.items())
        l[key] = value;
      d["per_lap"].push_back(l);
    }
    if (report.detector_sweep)
      d["sweep"] = curveToJson(*report.detector_sweep);
    j["loop_closures"] = d;
  }
  std::string out;
  appendPretty(j, out, 0);
  return out + "\n";
}

void printEvaluationTable(std::ostream& os, const MapEvaluation& evaluation, const std::string& title)
{
  os << title << " (R = " << evaluation.params.radius << " m, T = " << evaluation.params.min_gap << " s)\n";
  os << pad("scope", kScopeWidth)
     << "  frames  nodes places nodes/pl   rev-P   rev-R  rev-F1  node-P  node-R  edge-P"
        " unassig\n";
  printScoreRow(os, "overall", evaluation.overall);
  for (const MapScore& lap : evaluation.per_lap)
    printScoreRow(os, "lap " + std::to_string(lap.lap), lap);
  if (evaluation.frames_without_ground_truth > 0)
    os << "(" << evaluation.frames_without_ground_truth << " map frames have no ground truth and were not scored)\n";
}

void printReport(std::ostream& os, const MetricsReport& report)
{
  printEvaluationTable(os, report.map, "map");
  const MapScore& s = report.map.overall;
  os << "revisits: " << s.revisits.correct << " correct of " << s.revisits.predicted << " predicted, "
     << s.revisits.ground_truth << " in the ground truth; edges: " << s.correct_edges << " correct of " << s.num_edges
     << "; loop closures flagged: " << s.loop_closures << " (" << s.correct_loop_closures << " correct)\n";
  if (report.oracle)
  {
    os << "\n";
    printEvaluationTable(os, *report.oracle, "oracle (ground-truth partition; read every figure against it)");
  }
  if (report.sweep)
  {
    os << "\n";
    printCurve(os, *report.sweep);
  }
  if (report.detector)
  {
    os << "\nloop-closure detector\n" << pad("scope", kScopeWidth) << "  lines revisit   rev-P   rev-R  rev-F1\n";
    printRevisitRow(os, "overall", report.detector->overall);
    for (const LapRevisits& lap : report.detector->per_lap)
      printRevisitRow(os, "lap " + std::to_string(lap.lap), lap.revisits);
    if (report.detector->lines_without_ground_truth > 0)
      os << "(" << report.detector->lines_without_ground_truth << " lines name frames without ground truth)\n";
    if (report.detector_sweep)
      printCurve(os, *report.detector_sweep);
  }
}

}  // namespace omni_topo_slam
