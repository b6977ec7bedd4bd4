// evaluate_map: scores a map JSON against ground truth (a CSV, or a bag's odometry), prints a
// table, writes metrics.json, and draws the map over the trajectory.
#include <cmath>
#include <cstdio>
#include <cstdlib>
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

#include "omni_topo_slam/core/eval/ground_truth.h"
#include "omni_topo_slam/core/eval/map_plot.h"
#include "omni_topo_slam/core/eval/metrics.h"
#include "omni_topo_slam/core/storage/atomic_file.h"
#include "omni_topo_slam/core/storage/map_json.h"

namespace
{
using namespace omni_topo_slam;

constexpr int kExitRuntimeError = 1;
constexpr int kExitUsageError = 2;
constexpr const char* kDefaultOdomTopic = "/ground_truth/odom";
/// A frame whose nearest odometry message is further away than this has no ground truth.
constexpr double kDefaultMaxOdomGap = 0.5;  // s

const char* const kUsage = R"(usage: evaluate_map --map MAP.json (--gt GT.csv | --bag FILE.bag [--odom-topic TOPIC])
                    [--radius R] [--min-gap T] [--out metrics.json] [--png map.png]
                    [--sweep pr.png] [--oracle oracle_map.json] [--loop-closures lc.csv]

Scores a topological map against ground truth with the metrics of interface.md and prints a
table (overall and per lap when the ground truth names laps).

  --map FILE            map JSON ("omni_topo_slam/map", version 1) to score
  --gt FILE             ground truth CSV: frame,stamp_sec,x,y,yaw[,lap]
  --bag FILE            ground truth from a bag's nav_msgs/Odometry: each map frame takes the
                        message whose stamp is nearest the frame's stamp
  --odom-topic TOPIC    odometry topic in the bag (default /ground_truth/odom)
  --max-odom-gap S      frames further than S seconds from every odometry message get no
                        ground truth (default 0.5)
  --radius R            R in metres: frames within R show the same place (default 5)
  --min-gap T           T in seconds: a revisit is at least T after the earlier visit (default 30)
  --out FILE            write the figures as JSON (keys revisit_precision, node_precision, ...)
  --png FILE            draw the map over the trajectory
  --sweep FILE          draw the precision-recall curve of the similarity sweep (and of the
                        loop-closure scores when --loop-closures has them)
  --oracle FILE         write the oracle map (the ground-truth partition) as map JSON
  --loop-closures FILE  also score a detector's lines query_frame,match_frame[,score]
  --help                show this text

Exit status: 0 on success, 1 on runtime errors (unreadable files...), 2 on usage errors.
)";

/** Thrown for bad command lines: reported with the usage hint, exit status 2. */
struct UsageError : std::runtime_error
{
  using std::runtime_error::runtime_error;
};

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

double parseNumber(const std::string& option, const std::string& text)
{
  std::size_t used = 0;
  double value = 0.0;
  try
  {
    value = std::stod(text, &used);
  }
  catch (const std::exception&)
  {
    used = 0;
  }
  if (used != text.size() || text.empty() || !std::isfinite(value))
    throw UsageError(option + " needs a number, got \"" + text + "\"");
  return value;
}

/// Parses the command line; returns nullopt for --help.
std::optional<Options> parseArguments(int argc, char** argv)
{
  Options options;
  const std::map<std::string, std::string*> paths = {
    { "--map", &options.map_path },       { "--gt", &options.gt_path },
    { "--bag", &options.bag_path },       { "--odom-topic", &options.odom_topic },
    { "--out", &options.out_path },       { "--png", &options.png_path },
    { "--sweep", &options.sweep_path },   { "--oracle", &options.oracle_path },
    { "--loop-closures", &options.loop_closures_path },
  };
  const std::map<std::string, double*> numbers = {
    { "--radius", &options.params.radius },
    { "--min-gap", &options.params.min_gap },
    { "--max-odom-gap", &options.max_odom_gap },
  };
  std::set<std::string> seen;
  for (int i = 1; i < argc; ++i)
  {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h")
      return std::nullopt;
    const bool is_path = paths.count(arg) > 0;
    if (!is_path && !numbers.count(arg))
      throw UsageError("unknown argument \"" + arg + "\"");
    if (!seen.insert(arg).second)
      throw UsageError(arg + " given twice");
    if (i + 1 >= argc)
      throw UsageError(arg + " needs a value");
    const std::string value = argv[++i];
    if (is_path)
    {
      if (value.empty())
        throw UsageError(arg + " needs a non-empty value");
      *paths.at(arg) = value;
    }
    else
    {
      *numbers.at(arg) = parseNumber(arg, value);
    }
  }
  if (options.map_path.empty())
    throw UsageError("--map is required");
  if (options.gt_path.empty() == options.bag_path.empty())
    throw UsageError("give exactly one of --gt and --bag");
  if (!options.gt_path.empty() && (seen.count("--odom-topic") || seen.count("--max-odom-gap")))
    throw UsageError("--odom-topic and --max-odom-gap only apply with --bag");
  try
  {
    options.params.validate();
  }
  catch (const std::invalid_argument& e)
  {
    throw UsageError(std::string("--radius/--min-gap: ") + e.what());
  }
  if (!(options.max_odom_gap >= 0.0))
    throw UsageError("--max-odom-gap must be >= 0 s");
  return options;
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
    throw std::runtime_error("no message on " + topic + " in '" + bag_path + "'; its topics: " +
                             (list.empty() ? std::string("none") : list));
  }
  return trajectory;
}

std::vector<GroundTruthFrame> loadGroundTruth(const Options& options, const MapSnapshot& map)
{
  if (!options.gt_path.empty())
    return readGroundTruthCsv(options.gt_path);
  std::size_t skipped = 0;
  std::vector<GroundTruthFrame> truth =
      groundTruthAtStamps(map.frames, readOdometry(options.bag_path, options.odom_topic), options.max_odom_gap, &skipped);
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
  const MapSnapshot map = readMapJson(options.map_path);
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
  std::optional<Options> options;
  try
  {
    options = parseArguments(argc, argv);
  }
  catch (const UsageError& e)
  {
    std::cerr << "evaluate_map: " << e.what() << "\n(run evaluate_map --help for the usage)\n";
    return kExitUsageError;
  }
  if (!options)
  {
    std::cout << kUsage;
    return EXIT_SUCCESS;
  }
  try
  {
    return run(*options);
  }
  catch (const std::exception& e)
  {
    std::cerr << "evaluate_map: error: " << e.what() << "\n";
    return kExitRuntimeError;
  }
}
