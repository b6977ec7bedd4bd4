// evaluate_map: scores a map (JSON or database) against ground truth (a CSV, or a bag's odometry), prints a
// table, writes metrics.json, and draws the map over the trajectory.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>

#include "omni_topo_slam/core/storage/atomic_file.h"
#include "omni_topo_slam/core/storage/map_json.h"
#include "omni_topo_slam/core/storage/map_store.h"
#include "omni_topo_slam/eval/ground_truth.h"
#include "omni_topo_slam/eval/loop_closures.h"
#include "omni_topo_slam/eval/map_plot.h"
#include "omni_topo_slam/eval/metrics.h"
#include "omni_topo_slam/eval/report.h"
#include "omni_topo_slam/eval/sweeps.h"
#include "omni_topo_slam/tools/command_line.h"

namespace
{
using namespace omni_topo_slam;

constexpr const char* kDefaultOdomTopic = "/ground_truth/odom";
/// A frame whose nearest odometry message is further away than this has no ground truth.
constexpr double kDefaultMaxOdomGap = 0.5;  // s

using omni_topo_slam_tools::UsageError;

struct Options
{
  std::string map_path;
  std::string gt_path;
  std::string bag_path;
  std::string odom_topic = kDefaultOdomTopic;
  double max_odom_gap = kDefaultMaxOdomGap;
  EvalParams params;
  std::string out_path;
  std::string png_path;
  std::string sweep_path;
  std::string oracle_path;
  std::string loop_closures_path;
};

void declareOptions(omni_topo_slam_tools::CommandLine& cli, Options& o)
{
  namespace po = omni_topo_slam_tools::po;
  cli.options().add_options()(
      "map", po::value(&o.map_path)->value_name("FILE"),
      "the map to score: a map JSON (\"omni_topo_slam/map\", version 1) or a map database (.db)")(
      "gt", po::value(&o.gt_path)->value_name("FILE"), "ground truth CSV: frame,stamp_sec,x,y,yaw[,lap]")(
      "bag", po::value(&o.bag_path)->value_name("FILE"),
      "ground truth from a bag's nav_msgs/Odometry: each map frame takes the message whose stamp is nearest")(
      "odom-topic", po::value(&o.odom_topic)->value_name("TOPIC")->default_value(o.odom_topic),
      "odometry topic in the bag")("max-odom-gap",
                                   po::value(&o.max_odom_gap)->value_name("S")->default_value(o.max_odom_gap),
                                   "frames further than S seconds from every odometry message get no ground truth")(
      "radius", po::value(&o.params.radius)->value_name("R")->default_value(o.params.radius),
      "R in metres: frames within R show the same place")(
      "min-gap", po::value(&o.params.min_gap)->value_name("T")->default_value(o.params.min_gap),
      "T in seconds: a revisit is at least T after the earlier visit")(
      "out", po::value(&o.out_path)->value_name("FILE"),
      "write the figures as JSON (revisit_precision, node_precision, ...)")(
      "png", po::value(&o.png_path)->value_name("FILE"), "draw the map over the trajectory")(
      "sweep", po::value(&o.sweep_path)->value_name("FILE"),
      "draw the precision-recall curve of the similarity sweep (and of the loop-closure scores of --loop-closures)")(
      "oracle", po::value(&o.oracle_path)->value_name("FILE"),
      "write the oracle map (the ground-truth partition) as map JSON")(
      "loop-closures", po::value(&o.loop_closures_path)->value_name("FILE"),
      "also score a detector's lines query_frame,match_frame[,score]");
}

void checkOptions(Options& o, const omni_topo_slam_tools::po::variables_map& vm)
{
  using omni_topo_slam_tools::given;
  if (o.map_path.empty())
    throw UsageError("--map is required");
  if (o.gt_path.empty() == o.bag_path.empty())
    throw UsageError("give exactly one of --gt and --bag");
  if (!o.gt_path.empty() && (given(vm, "odom-topic") || given(vm, "max-odom-gap")))
    throw UsageError("--odom-topic and --max-odom-gap only apply with --bag");
  if (!std::isfinite(o.params.radius) || !std::isfinite(o.params.min_gap))
    throw UsageError("--radius and --min-gap need finite numbers");
  try
  {
    o.params.validate();
  }
  catch (const std::invalid_argument& e)
  {
    throw UsageError(std::string("--radius/--min-gap: ") + e.what());
  }
  if (!(o.max_odom_gap >= 0.0))
    throw UsageError("--max-odom-gap must be >= 0 s");
}

/// A map JSON, or the map of a map database (opened read-only; its features are not needed).
MapSnapshot readMap(const std::string& path)
{
  if (std::filesystem::path(path).extension() == ".db")
    return MapStore(path, true, MatchParams{}).load().snapshot;
  return readMapJson(path);
}

double yawOf(const geometry_msgs::Quaternion& q)
{
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}

/// Every odometry message of `topic`, stamped by its header (the bag time if the header has none).
std::vector<StampedPose> readOdometry(const std::string& bag_path, const std::string& topic)
{
  rosbag::Bag bag;
  try
  {
    bag.open(bag_path, rosbag::bagmode::Read);
  }
  catch (const rosbag::BagException& e)
  {
    throw std::runtime_error("cannot open bag '" + bag_path + "': " + e.what());
  }
  std::vector<StampedPose> trajectory;
  rosbag::View view(bag, rosbag::TopicQuery(topic));
  for (const rosbag::MessageInstance& message : view)
  {
    const nav_msgs::Odometry::ConstPtr odom = message.instantiate<nav_msgs::Odometry>();
    if (!odom)
      throw std::runtime_error("topic " + topic + " in '" + bag_path + "' carries " + message.getDataType() +
                               ", not nav_msgs/Odometry");
    StampedPose pose;
    pose.stamp = odom->header.stamp.isZero() ? message.getTime().toSec() : odom->header.stamp.toSec();
    pose.pose.x = odom->pose.pose.position.x;
    pose.pose.y = odom->pose.pose.position.y;
    pose.pose.yaw = yawOf(odom->pose.pose.orientation);
    trajectory.push_back(pose);
  }
  if (trajectory.empty())
  {
    std::set<std::string> topics;
    rosbag::View all(bag);
    for (const rosbag::ConnectionInfo* connection : all.getConnections())
      topics.insert(connection->topic + " (" + connection->datatype + ")");
    std::string list;
    for (const std::string& t : topics)
      list += (list.empty() ? "" : ", ") + t;
    throw std::runtime_error("no message on " + topic + " in '" + bag_path +
                             "'; its topics: " + (list.empty() ? std::string("none") : list));
  }
  return trajectory;
}

std::vector<GroundTruthFrame> loadGroundTruth(const Options& options, const MapSnapshot& map)
{
  if (!options.gt_path.empty())
    return readGroundTruthCsv(options.gt_path);
  std::size_t skipped = 0;
  std::vector<GroundTruthFrame> truth = groundTruthAtStamps(
      map.frames, readOdometry(options.bag_path, options.odom_topic), options.max_odom_gap, &skipped);
  if (skipped > 0)
    std::cerr << "evaluate_map: " << skipped << " of " << map.frames.size() << " map frames are more than "
              << options.max_odom_gap << " s from every message on " << options.odom_topic
              << " and have no ground truth\n";
  return truth;
}

/// Refuses a map and a ground truth that share no frame (the wrong pair of files).
void checkOverlap(const MapSnapshot& map, const std::vector<GroundTruthFrame>& truth)
{
  if (truth.empty())
    throw std::runtime_error("the ground truth holds no frame");
  std::set<FrameIndex> known;
  for (const GroundTruthFrame& f : truth)
    known.insert(f.frame);
  for (const FrameRecord& f : map.frames)
    if (known.count(f.frame))
      return;
  if (map.frames.empty())
    return;  // an empty map is scored (everything unassigned)
  throw std::runtime_error("no frame of the map (" + std::to_string(map.frames.front().frame) + ".." +
                           std::to_string(map.frames.back().frame) + ") is in the ground truth (" +
                           std::to_string(truth.front().frame) + ".." + std::to_string(truth.back().frame) +
                           "): are these files of the same run?");
}

std::string figure(const char* name, double value)
{
  char buffer[64];
  if (std::isfinite(value))
    std::snprintf(buffer, sizeof(buffer), "%s %.3f", name, value);
  else
    std::snprintf(buffer, sizeof(buffer), "%s -", name);
  return buffer;
}

std::vector<std::string> legendLines(const MetricsReport& report)
{
  const MapScore& s = report.map.overall;
  std::vector<std::string> lines;
  std::ostringstream scale;
  scale << "R = " << report.map.params.radius << " m, T = " << report.map.params.min_gap << " s";
  lines.push_back(scale.str());
  lines.push_back(figure("revisit P", s.revisitPrecision()) + "  " + figure("R", s.revisitRecall()) + "  " +
                  figure("F1", s.revisitF1()));
  lines.push_back(figure("node P", s.nodePrecision()) + "  " + figure("node R", s.nodeRecall()));
  lines.push_back(figure("edge P", s.edgePrecision()));
  lines.push_back(figure("nodes/place", s.nodesPerPlace()) + " (" + std::to_string(s.num_nodes) + " / " +
                  std::to_string(s.num_places) + ")");
  if (report.oracle)
  {
    const MapScore& o = report.oracle->overall;
    lines.push_back("oracle: " + figure("rev R", o.revisitRecall()) + "  " + figure("node R", o.nodeRecall()));
  }
  if (report.sweep)
    lines.push_back(figure("recall@100%P", report.sweep->recall_at_full_precision));
  for (const MapScore& lap : report.map.per_lap)
    lines.push_back("lap " + std::to_string(lap.lap) + ": " + figure("rev P", lap.revisitPrecision()) + " " +
                    figure("R", lap.revisitRecall()) + " " + figure("node P", lap.nodePrecision()));
  return lines;
}

int run(const Options& options)
{
  const MapSnapshot map = readMap(options.map_path);
  const std::vector<GroundTruthFrame> truth = loadGroundTruth(options, map);
  checkOverlap(map, truth);

  MetricsReport report;
  report.map = evaluateMap(map, truth, options.params);
  const MapSnapshot oracle = oracleMap(truth, options.params);
  report.oracle = evaluateMap(oracle, truth, options.params);
  report.sweep = sweepMapSimilarity(map, truth, options.params);
  if (!options.loop_closures_path.empty())
  {
    const std::vector<LoopClosureLine> lines = readLoopClosureCsv(options.loop_closures_path);
    report.detector = evaluateLoopClosures(lines, truth, options.params);
    const bool scored = std::any_of(lines.begin(), lines.end(), [](const LoopClosureLine& l) { return l.score; });
    if (scored)
      report.detector_sweep = sweepLoopClosureScores(lines, truth, options.params);
  }

  printReport(std::cout, report);

  if (!options.out_path.empty())
    writeFileAtomically(options.out_path, metricsToJson(report));
  if (!options.oracle_path.empty())
    writeMapJson(oracle, options.oracle_path);
  if (!options.png_path.empty())
  {
    MapPlotOptions plot;
    plot.radius = options.params.radius;
    plot.title = options.map_path + " over the ground truth";
    plot.legend = legendLines(report);
    writePng(drawMapOverTrajectory(map, truth, plot), options.png_path);
  }
  if (!options.sweep_path.empty())
  {
    std::vector<PrCurve> curves{ *report.sweep };
    if (report.detector_sweep)
      curves.push_back(*report.detector_sweep);
    PrPlotOptions plot;
    plot.title = "revisit precision-recall";
    writePng(drawPrecisionRecall(curves, plot), options.sweep_path);
  }
  return EXIT_SUCCESS;
}

}  // namespace

int main(int argc, char** argv)
{
  Options options;
  omni_topo_slam_tools::CommandLine cli(
      "evaluate_map", "--map MAP.json|MAP.db (--gt GT.csv | --bag FILE.bag) [options]",
      "Scores a topological map against ground truth with the metrics of the project's contract (revisit\n"
      "precision/recall/F1, node precision/recall, edge precision, nodes per place, per lap when the ground\n"
      "truth names laps), prints a table and writes the figures, the map picture and the oracle on request.");
  declareOptions(cli, options);
  cli.setEpilogue("Exit status: 0 on success, 1 on runtime errors (unreadable files ...), 2 on usage errors.");
  return cli.run(argc, argv, [&](const omni_topo_slam_tools::po::variables_map& vm) {
    checkOptions(options, vm);
    return run(options);
  });
}
