/**
 * @file tune_defaults.cpp
 * @brief Runs the pipeline on generated worlds in-process (no bag) for a grid of parameter
 * values and scores each run with the package's metrics (doc/evaluation.md): the harness behind the documented
 * procedure that chooses the defaults (scripts/tune) and behind the ablation table.
 *
 * Frames are rendered once per world and kept in memory, so every grid point sees identical
 * images.
 */
#include <algorithm>
#include <cctype>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "omni_topo_slam/core/log.h"
#include "omni_topo_slam/core/params.h"
#include "omni_topo_slam/core/pipeline.h"
#include "omni_topo_slam/core/progress.h"
#include "omni_topo_slam/core/stats.h"
#include "omni_topo_slam/core/storage/map_json.h"
#include "omni_topo_slam/eval/map_plot.h"
#include "omni_topo_slam/eval/metrics.h"
#include "omni_topo_slam/eval/sweeps.h"
#include "omni_topo_slam/ros/node_params.h"
#include "omni_topo_slam/synth/synthetic_sequence.h"

using namespace omni_topo_slam;

namespace
{
const char* const kUsage = R"(usage: tune_defaults [options]

Renders generated worlds in memory, runs the pipeline on every frame for each combination of
the --grid values and prints the metrics of each run (one line per run and world).
  --worlds LIST       comma-separated worlds (default campus,corridors)
  --seeds LIST        comma-separated seeds (default 101)
  --laps N            laps per sequence (default 3)
  --width W --height H   panorama size (default 1024 x 309)
  --config FILE       base parameters (flat YAML)
  --set KEY=VALUE     override one parameter (repeatable)
  --grid KEY=V1,V2    try each value (repeatable: the grid is the product)
  --frames N          use only the first N frames of each sequence (0 = all)
  --timing            print the per-stage timing table of each run
  --study             instead of mapping: C between frame pairs binned by their distance
                      (same lap and across laps), to see how well C separates places
  --holdout LIST      seeds kept apart: after the grid, the chosen parameters run on these
                      (same worlds) and their figures are printed; the choice never sees them
  --leave-one-out     after the grid and its choice: for each world W of --worlds in turn, the
                      choice made by the same rule on the other worlds only (W left out), and
                      its figures on W (the --seeds runs, and the --holdout seeds, which run
                      then); prints them as a Markdown table, with the point W alone would pick
  --precision-floor P the revisit precision a grid point needs in every run to be chosen
                      (default 0.9; see "The choice" below)
  --ablation          instead of the grid: the ablation rows, each adding one part of the
                      method to the previous one (features only, + JSEG regions, + GTM as the
                      paper has it, + circular geometry, + the ground mask and other early
                      changes, + the front end for real images, + panoramic verification,
                      + azimuth coverage, + place views, + member checks, + neighbours first,
                      + established places and absorbed duplicates, + loop consistency = the
                      defaults of --config), then the defaults without each of these parts;
                      prints a Markdown table and, with --pr-prefix, draws
                      each world's precision-recall curves to PREFIX<world>_<seed>.png
  --pr-prefix PREFIX  where --ablation writes its precision-recall PNGs
  --maps-dir DIR      write each run's map (JSON) and its world's ground truth (CSV) there,
                      named after the run, for a closer look with evaluate_map
  --rows LIST         run only these ablation rows (0-based, in the order above)
  --quiet             no progress bar

The choice (printed after the grid): each run scores
  F1(revisit) * min(1, node precision / 0.9) * min(1, edge precision / 0.95)
              * min(1, nodes per place / 0.7, 1.5 / nodes per place),
i.e. its revisit F1, discounted where it misses the node, edge and nodes-per-place targets of
the quality issue. A grid point's score is its worst run (every world must work). The choice is
the best-scoring point among those whose revisit precision reaches --precision-floor (default
0.9) in every run, since a false loop closure costs a map more than a missed one. When no point
reaches it, the floor becomes the best worst precision any point reaches, less 0.02, and the
same rule applies. Ties go to the earlier grid point.
With --leave-one-out the same rule also chooses on every subset of all worlds but one, and the
figures on the world left out tell how the choice fares on a world it never saw.
)";

struct Options
{
  std::vector<std::string> worlds = { "campus", "corridors" };
  std::vector<std::uint64_t> seeds = { 101 };
  int laps = 3;
  int width = 1024;
  int height = 309;
  std::string config;
  std::vector<std::pair<std::string, std::string>> sets;
  std::vector<std::pair<std::string, std::vector<std::string>>> grid;
  long frames = 0;
  bool timing = false;
  bool study = false;
  bool quiet = false;
  bool ablation = false;
  std::string pr_prefix;
  std::string maps_dir;
  std::vector<std::size_t> rows;  ///< ablation rows to run (empty = all)
  std::vector<std::uint64_t> holdout;
  double precision_floor = 0.9;
  bool leave_one_out = false;
};

std::vector<std::string> split(const std::string& text, char sep)
{
  std::vector<std::string> parts;
  std::stringstream ss(text);
  std::string part;
  while (std::getline(ss, part, sep))
    parts.push_back(part);
  return parts;
}

std::pair<std::string, std::string> keyValue(const std::string& text)
{
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw std::invalid_argument("expected KEY=VALUE, got '" + text + "'");
  return { text.substr(0, eq), text.substr(eq + 1) };
}

Options parseArgs(int argc, char** argv)
{
  Options o;
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc)
        throw std::invalid_argument(a + " needs a value");
      return argv[++i];
    };
    if (a == "--help")
    {
      std::cout << kUsage;
      std::exit(0);
    }
    else if (a == "--worlds")
      o.worlds = split(value(), ',');
    else if (a == "--seeds")
    {
      o.seeds.clear();
      for (const auto& s : split(value(), ','))
        o.seeds.push_back(std::stoull(s));
    }
    else if (a == "--laps")
      o.laps = std::stoi(value());
    else if (a == "--width")
      o.width = std::stoi(value());
    else if (a == "--height")
      o.height = std::stoi(value());
    else if (a == "--config")
      o.config = value();
    else if (a == "--set")
      o.sets.push_back(keyValue(value()));
    else if (a == "--grid")
    {
      const auto [key, values] = keyValue(value());
      o.grid.emplace_back(key, split(values, ','));
    }
    else if (a == "--frames")
      o.frames = std::stol(value());
    else if (a == "--timing")
      o.timing = true;
    else if (a == "--study")
      o.study = true;
    else if (a == "--quiet")
      o.quiet = true;
    else if (a == "--ablation")
      o.ablation = true;
    else if (a == "--maps-dir")
      o.maps_dir = value();
    else if (a == "--pr-prefix")
      o.pr_prefix = value();
    else if (a == "--rows")
    {
      for (const auto& r : split(value(), ','))
        o.rows.push_back(std::stoul(r));
    }
    else if (a == "--precision-floor")
      o.precision_floor = std::stod(value());
    else if (a == "--leave-one-out")
      o.leave_one_out = true;
    else if (a == "--holdout")
    {
      for (const auto& s : split(value(), ','))
        o.holdout.push_back(std::stoull(s));
    }
    else
      throw std::invalid_argument("unknown argument '" + a + "'");
  }
  return o;
}

/// Sets one parameter by its registry key (a renamed parameter's old key too, with a warning).
/// @throws std::invalid_argument for unknown keys.
void setParam(Params& params, const std::string& given, const std::string& text)
{
  std::string key = given;
  for (const RenamedParam& r : renamedParams())
    if (given == r.old_key)
    {
      key = r.new_key;
      std::cerr << "tune_defaults: parameter '" << given << "' is deprecated: it is read as '" << key
                << "', rename it\n";
    }
  bool found = false;
  visitParams(params, [&](const ParamInfo& info, auto& field) {
    if (key == info.key)
    {
      paramFromString(key, text, field);
      found = true;
    }
  });
  if (!found)
    throw std::invalid_argument("unknown parameter '" + key + "'");
}

/** @brief One rendered sequence kept in memory. */
struct World
{
  std::string name;
  std::uint64_t seed;
  std::vector<cv::Mat> frames;
  std::vector<GroundTruthFrame> truth;
  double stamp0;
};

World render(const Options& o, const std::string& name, std::uint64_t seed)
{
  synth::SynthOptions so;
  so.world = name;
  so.seed = seed;
  so.laps = o.laps;
  so.width = o.width;
  so.height = o.height;
  so.max_frames = o.frames;
  synth::SyntheticSequence sequence(so);
  World w{ name, seed, {}, sequence.groundTruth(), 0.0 };
  ProgressBar bar(sequence.size(), !o.quiet);
  for (std::size_t i = 0; i < sequence.size(); ++i)
  {
    w.frames.push_back(sequence.renderFrame(i));
    bar.update(i + 1, "rendering " + name);
  }
  bar.finish();
  return w;
}

std::string fmt(double v)
{
  if (std::isnan(v))
    return "    -";
  std::ostringstream os;
  os << std::fixed << std::setprecision(3) << v;
  return os.str();
}

/// The parameters that change a frame's features (the study re-uses features across runs
/// that differ only in matching, GTM or map parameters).
std::string featureKey(const Params& params)
{
  std::string key;
  visitParams(params, [&](const ParamInfo& info, const auto& field) {
    const std::string k = info.key;
    if (k.rfind("feature_", 0) == 0 || k.rfind("segmentation_", 0) == 0)
      key += k + "=" + paramToString(field) + ";";
  });
  return key;
}

/// Features of a world's frames, extracted on demand and kept for later runs of the study.
class FeatureCache
{
public:
  std::shared_ptr<const IndexedFeatures> get(const Pipeline& pipeline, const Params& params, const World& w,
                                             std::size_t frame)
  {
    auto& slot = cache_[featureKey(params) + w.name + std::to_string(w.seed)][frame];
    if (!slot)
    {
      StageTimes t;
      slot = pipeline.extract(w.frames[frame], t).features;
    }
    return slot;
  }

private:
  std::map<std::string, std::map<std::size_t, std::shared_ptr<const IndexedFeatures>>> cache_;
};

/**
 * C between frame pairs at known separations, to see whether some tau_join separates places:
 *  - same lap, the frame about 1, 2, 3 and 4 m further on (what must stay >= tau_join inside a
 *    place: a place spans R = 5 m, so members lie up to ~2.5-4 m from the representative);
 *  - later laps (relit and offset, reversed) against lap-0 frames about 0, 2 and 3.5 m away
 *    (revisits, the loop closures);
 *  - each query against 12 frames more than 15 m away, drawn from a fixed pool: all of them, and
 *    the largest of the 12 per query ("hardest far"), the aliasing a loop closure must not take.
 * The summary gives tau = p95 of the hardest far C and the fraction of each near row at or above it.
 */
void study(const Params& params, const World& w, const std::string& label, FeatureCache& cache)
{
  const Pipeline pipeline(params);
  const auto describe = [&](std::size_t i) { return cache.get(pipeline, params, w, i); };
  const auto dist = [&](std::size_t a, std::size_t b) {
    return std::hypot(w.truth[a].pose.x - w.truth[b].pose.x, w.truth[a].pose.y - w.truth[b].pose.y);
  };
  const std::size_t n = w.frames.size();
  struct Row
  {
    std::string name;
    std::vector<double> c, tentative, metres, sectors, significance, inliers;
  };
  std::vector<Row> rows;
  const auto row = [&](const std::string& name) -> Row& {
    auto it = std::find_if(rows.begin(), rows.end(), [&](const Row& r) { return r.name == name; });
    if (it == rows.end())
    {
      rows.push_back(Row{ name, {}, {}, {}, {}, {}, {} });
      it = rows.end() - 1;
    }
    return *it;
  };
  const auto add = [&](const std::string& name, std::size_t q, std::size_t b) {
    const Similarity s = pipeline.compare(*describe(q), *describe(b));
    Row& r = row(name);
    r.c.push_back(s.value);
    r.tentative.push_back(s.tentative);
    r.significance.push_back(-s.log10_nfa);
    r.inliers.push_back(s.inliers);
    r.metres.push_back(dist(q, b));
    // Azimuth spread of the surviving matches: eighths of the current panorama with >= 3.
    const FeatureSet& f = describe(q)->features();
    int count[8] = {};
    for (const auto& m : s.matches)
      ++count[std::clamp(static_cast<int>(8.0 * f.keypoints[static_cast<std::size_t>(m.query)].pt.x / f.image_width), 0,
                         7)];
    r.sectors.push_back(static_cast<double>(std::count_if(count, count + 8, [](int k) { return k >= 3; })));
    return s.value;
  };
  // lap < 0: the first frame ahead of q in its own lap that is at least d away (within 0.5 m);
  // lap >= 0: the frame of that lap whose distance to q is nearest to d (within 0.5 m).
  const auto at = [&](std::size_t q, int lap, double d) -> std::optional<std::size_t> {
    if (lap < 0)
    {
      for (std::size_t i = q + 1; i < n && w.truth[i].lap == w.truth[q].lap; ++i)
      {
        if (dist(i, q) >= d)
          return dist(i, q) <= d + 0.5 ? std::optional<std::size_t>(i) : std::nullopt;
      }
      return std::nullopt;
    }
    std::optional<std::size_t> best;
    double err = 0.5;
    for (std::size_t i = 0; i < n; ++i)
    {
      const double e = std::abs(dist(i, q) - d);
      if (w.truth[i].lap == lap && e < err)
      {
        err = e;
        best = i;
      }
    }
    return best;
  };
  cv::RNG rng(7);
  std::vector<std::size_t> pool;
  for (int i = 0; i < 200; ++i)
    pool.push_back(static_cast<std::size_t>(rng.uniform(0, static_cast<int>(n))));
  constexpr int kSamples = 60;
  for (int sample = 0; sample < kSamples; ++sample)
  {
    const auto q = static_cast<std::size_t>(rng.uniform(0, static_cast<int>(n)));
    for (double d : { 1.0, 2.0, 3.0, 4.0 })
    {
      if (const auto b = at(q, -1, d))
        add(concat("same lap ~", d, " m"), q, *b);
    }
    if (w.truth[q].lap > 0)
    {
      for (double d : { 0.0, 2.0, 3.5 })
      {
        if (const auto b = at(q, 0, d))
          add(concat("lap ", w.truth[q].lap, " vs lap 0 ~", d, " m"), q, *b);
      }
    }
    double hardest = 0.0, hardest_significance = 0.0;
    int drawn = 0;
    for (int tries = 0; tries < 200 && drawn < 12; ++tries)
    {
      const std::size_t b = pool[static_cast<std::size_t>(rng.uniform(0, static_cast<int>(pool.size())))];
      if (dist(q, b) > 15.0)
      {
        hardest = std::max(hardest, add("far (> 15 m)", q, b));
        hardest_significance = std::max(hardest_significance, row("far (> 15 m)").significance.back());
        ++drawn;
      }
    }
    row("hardest far of 12").c.push_back(hardest);
    row("hardest far of 12").significance.push_back(hardest_significance);
  }
  std::cout << label << "  " << w.name << " seed " << w.seed << "\n";
  for (const auto& r : rows)
  {
    std::cout << "  " << std::left << std::setw(24) << r.name << std::right << " C median " << fmt(quantile(r.c, 0.5))
              << "  p10 " << fmt(quantile(r.c, 0.1)) << "  p90 " << fmt(quantile(r.c, 0.9)) << "  max "
              << fmt(quantile(r.c, 1.0));
    if (!r.tentative.empty())
      std::cout << "  tentative " << std::setw(4) << quantile(r.tentative, 0.5) << "  at " << std::setprecision(1)
                << std::fixed << quantile(r.metres, 0.5) << " m  sectors p10/50/90 " << quantile(r.sectors, 0.1) << "/"
                << quantile(r.sectors, 0.5) << "/" << quantile(r.sectors, 0.9);
    if (!r.significance.empty())
      std::cout << "  -lgNFA " << fmt(quantile(r.significance, 0.1)) << "/" << fmt(quantile(r.significance, 0.5)) << "/"
                << fmt(quantile(r.significance, 0.9));
    if (!r.inliers.empty())
      std::cout << "  inl " << quantile(r.inliers, 0.5);
    std::cout << "  (" << r.c.size() << ")\n";
  }
  const double tau = quantile(row("hardest far of 12").c, 0.95);
  std::cout << "  tau = p95 of hardest far = " << fmt(tau) << "; share of each row with C >= tau:";
  for (const auto& r : rows)
  {
    if (r.name.rfind("far", 0) == 0 || r.name.rfind("hardest", 0) == 0)
      continue;
    const auto above = std::count_if(r.c.begin(), r.c.end(), [tau](double c) { return c >= tau && c > 0.0; });
    std::cout << "  [" << r.name << "] " << fmt(r.c.empty() ? 0.0 : static_cast<double>(above) / r.c.size());
  }
  std::cout << std::endl;
  const double tau_nfa = quantile(row("hardest far of 12").significance, 0.95);
  std::cout << "  tau = p95 of hardest far -lgNFA = " << fmt(tau_nfa) << "; share of each row above:";
  for (const auto& r : rows)
  {
    if (r.name.rfind("far", 0) == 0 || r.name.rfind("hardest", 0) == 0)
      continue;
    const auto above =
        std::count_if(r.significance.begin(), r.significance.end(), [tau_nfa](double v) { return v > tau_nfa; });
    std::cout << "  [" << r.name << "] "
              << fmt(r.significance.empty() ? 0.0 : static_cast<double>(above) / r.significance.size());
  }
  std::cout << std::endl;
}

/// The score of one run (see the usage text).
double score(const MapEvaluation& e)
{
  const auto& m = e.overall;
  const double p = m.revisitPrecision(), r = m.revisitRecall();
  const double f1 = p + r > 0.0 ? 2.0 * p * r / (p + r) : 0.0;
  const double npp = m.nodesPerPlace();
  const auto clip = [](double v) { return std::isfinite(v) ? std::clamp(v, 0.0, 1.0) : 0.0; };
  return clip(f1) * clip(m.nodePrecision() / 0.9) * clip(m.edgePrecision() / 0.95) *
         clip(std::min(npp / 0.7, 1.5 / npp));
}

/** @brief The figures of one grid point on one world and seed, what the choice is made from. */
struct RunFigures
{
  std::string world;
  std::uint64_t seed = 0;
  double score = 0.0;
  double precision = 0.0;  ///< revisit precision, 0 when nothing was predicted
  MapScore overall;
};

RunFigures figuresOf(const std::string& world, std::uint64_t seed, const MapEvaluation& e)
{
  const double precision = e.overall.revisitPrecision();
  return { world, seed, score(e), std::isfinite(precision) ? precision : 0.0, e.overall };
}

/// How far below the best worst precision a point may be when no point reaches the floor.
constexpr double kPrecisionSlack = 0.02;

/** @brief A grid point chosen by the rule of the usage text. */
struct Choice
{
  std::size_t index = 0;
  double worst_score = 0.0;
  double worst_precision = 0.0;
  bool floor_met = false;
};

/**
 * @brief The choice among grid points (figures[r]: every run of point r) over the runs whose
 * world is not `left_out` (empty: all runs): the best worst score among the points whose worst
 * revisit precision reaches `floor`. When none does, the floor drops to the best worst precision
 * reached, less kPrecisionSlack, and the same rule applies: precision still comes first (a point
 * that is only a little less precise is not given up for a much better score); ties to the
 * earlier point.
 */
Choice choose(const std::vector<std::vector<RunFigures>>& figures, const std::string& left_out, double floor)
{
  std::vector<double> worst(figures.size(), std::numeric_limits<double>::infinity());
  std::vector<double> worst_precision(figures.size(), std::numeric_limits<double>::infinity());
  for (std::size_t r = 0; r < figures.size(); ++r)
    for (const RunFigures& f : figures[r])
      if (f.world != left_out)
      {
        worst[r] = std::min(worst[r], f.score);
        worst_precision[r] = std::min(worst_precision[r], f.precision);
      }
  const auto best = [&](bool need_floor) {
    std::size_t b = figures.size();
    for (std::size_t r = 0; r < figures.size(); ++r)
    {
      if (need_floor && worst_precision[r] < floor)
        continue;
      if (b == figures.size() || worst[r] > worst[b])
        b = r;
    }
    return b;
  };
  Choice c;
  c.index = best(true);
  c.floor_met = c.index < figures.size();
  if (!c.floor_met)
  {
    floor = -std::numeric_limits<double>::infinity();
    for (const double p : worst_precision)
      floor = std::max(floor, p);
    floor -= kPrecisionSlack;
    c.index = best(true);
  }
  c.worst_score = worst[c.index];
  c.worst_precision = worst_precision[c.index];
  return c;
}

/// "P / R, node P, nodes/place, score" of one run, for the tables.
std::string cell(const MapScore& m, double run_score)
{
  const auto f = [](double v) { return std::isnan(v) ? std::string("-") : fmt(v); };
  return f(m.revisitPrecision()) + " / " + f(m.revisitRecall()) + ", " + f(m.nodePrecision()) + ", " +
         f(m.nodesPerPlace()) + ", " + f(run_score);
}

/** @brief What one run of the pipeline over a world gives. */
struct RunResult
{
  MapEvaluation evaluation;
  PrCurve sweep;           ///< the map's similarity sweep (recall at 100 % precision)
  double median_ms = 0.0;  ///< median total time per frame
};

RunResult runOne(const Params& params, const World& w, const std::string& label, bool quiet, bool print_timing,
                 const std::string& maps_dir)
{
  Pipeline pipeline(params);
  TimingSummary timing;
  std::vector<double> features;
  ProgressBar bar(w.frames.size(), !quiet);
  for (std::size_t i = 0; i < w.frames.size(); ++i)
  {
    const auto r = pipeline.process(FrameInput{ w.frames[i], w.truth[i].stamp, w.truth[i].frame, w.truth[i].pose });
    timing.add(r.times);
    features.push_back(r.num_features);
    bar.update(i + 1, concat(pipeline.map().numPlaces(), " places"));
  }
  bar.finish();
  const MapSnapshot snapshot = pipeline.snapshot();
  if (!maps_dir.empty())
  {
    std::string name = concat(label, "_", w.name, "_", w.seed);
    std::replace_if(
        name.begin(), name.end(),
        [](char c) { return !std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '.'; }, '-');
    writeMapJson(snapshot, maps_dir + "/" + name + ".json");
    writeGroundTruthCsv(w.truth, maps_dir + "/" + concat(w.name, "_", w.seed) + "_truth.csv");
  }
  RunResult result{ evaluateMap(snapshot, w.truth), sweepMapSimilarity(snapshot, w.truth), timing.medianTotal() };
  result.sweep.name = label;
  const MapEvaluation& e = result.evaluation;
  std::ostringstream laps;
  for (const auto& lap : e.per_lap)
    laps << " L" << lap.lap << " P" << fmt(lap.revisitPrecision()) << " R" << fmt(lap.revisitRecall());
  std::cout << std::left << std::setw(34) << label << std::setw(10) << w.name << " seed " << std::setw(4) << w.seed
            << " revP " << fmt(e.overall.revisitPrecision()) << " revR " << fmt(e.overall.revisitRecall()) << " nodeP "
            << fmt(e.overall.nodePrecision()) << " nodeR " << fmt(e.overall.nodeRecall()) << " edgeP "
            << fmt(e.overall.edgePrecision()) << " n/pl " << fmt(e.overall.nodesPerPlace()) << " R@P1 "
            << fmt(result.sweep.recall_at_full_precision) << " feat " << static_cast<int>(quantile(features, 0.5))
            << " ms " << std::setprecision(1) << std::fixed << result.median_ms << " |" << laps.str() << "  score "
            << fmt(score(e)) << std::endl;
  if (print_timing)
    timing.print(std::cout);
  return result;
}

/// A row of the ablation: its name and the parameters that switch off the part it adds.
using Overrides = std::vector<std::pair<std::string, std::string>>;
/// A step of the ablation: its name, the parameters that switch off what it adds, and whether
/// the defaults are also run without it alone (a leave-one-out row).
struct AblationStep
{
  std::string name;
  Overrides off;
  bool leave_out;
};

const std::vector<AblationStep>& ablationSteps()
{
  static const std::vector<AblationStep> steps = {
    { "features only (MSER+SIFT, kd-tree)", {}, false },
    { "+ JSEG regions", { { "segmentation_enabled", "false" } }, true },
    { "+ GTM (paper: directed graphs)", { { "gtm_enabled", "false" } }, true },
    { "+ circular geometry", { { "panorama_wrap", "false" } }, true },
    { "+ ground mask, CLAHE, undirected GTM, revisit candidates",
      { { "gtm_adjacency", "directed" },
        { "feature_mask_bottom", "0" },
        { "feature_equalize_clip", "0" },
        { "map_revisit_candidates", "0" } },
      false },
    { "+ front end for real images (noise floor, finer pass)",
      { { "feature_mser_noise_floor", "0" }, { "feature_mser_fine_delta", "0" } },
      true },
    { "+ panoramic verification", { { "verify_enabled", "false" } }, true },
    { "+ azimuth coverage", { { "verify_min_coverage", "0" }, { "map_loop_min_coverage", "0" } }, true },
    { "+ place views in the index", { { "match_rank_views", "1" } }, true },
    { "+ member checks", { { "map_member_checks", "0" } }, true },
    { "+ neighbours first", { { "map_jump_margin", "1" } }, true },
    { "+ established places, absorbed duplicates",
      { { "map_established_gap", "0" }, { "map_absorb_duplicates", "false" } },
      true },
    { "+ loop consistency (defaults)", { { "map_loop_consistency", "1" } }, true },
  };
  return steps;
}

Params without(const Params& base, const Overrides& overrides)
{
  Params p = base;
  for (const auto& [key, value] : overrides)
    setParam(p, key, value);
  validate(p);
  return p;
}

/**
 * @brief The cumulative ablation: each row adds one part of the method to the row before it, the
 * last being the base parameters (the defaults). The earlier rows switch off, on top of the base,
 * what the paper did not have (undirected GTM graphs, the ground mask, contrast-limited
 * equalisation, revisit candidates), then the circular geometry, then GTM, then JSEG.
 */
std::vector<std::pair<std::string, Params>> cumulativeRows(const Params& base)
{
  const auto& steps = ablationSteps();
  std::vector<std::pair<std::string, Params>> rows;
  for (std::size_t i = 0; i < steps.size(); ++i)
  {
    Overrides off;  // row i switches off what every later row adds
    for (std::size_t j = i + 1; j < steps.size(); ++j)
      off.insert(off.end(), steps[j].off.begin(), steps[j].off.end());
    rows.emplace_back(steps[i].name, without(base, off));
  }
  return rows;
}

/// The defaults without one part each (JSEG, GTM, the circular geometry, the panoramic
/// verification ... the loop consistency, as listed in ablationSteps): that part's effect
/// with everything else in place.
std::vector<std::pair<std::string, Params>> leaveOneOutRows(const Params& base)
{
  std::vector<std::pair<std::string, Params>> rows;
  for (const AblationStep& step : ablationSteps())
  {
    if (!step.leave_out)
      continue;
    std::string part = step.name.substr(2);
    if (const auto cut = part.find(" ("); cut != std::string::npos)
      part = part.substr(0, cut);
    rows.emplace_back("defaults without " + part, without(base, step.off));
  }
  return rows;
}

void printAblationTable(std::ostream& os, const std::vector<std::string>& rows, const World& w,
                        const std::vector<RunResult>& results)
{
  os << "\n"
     << w.name << " seed " << w.seed << ", " << w.frames.size() << " frames, " << w.frames.front().cols << "x"
     << w.frames.front().rows << "\n\n";
  os << "| configuration | revisit P | revisit R | F1 | R@100%P | node P | node R | edge P | nodes/place |";
  const auto& laps = results.front().evaluation.per_lap;
  for (const auto& lap : laps)
    os << " lap " << lap.lap << " P / R |";
  os << " ms |\n|---|---|---|---|---|---|---|---|---|";
  for (std::size_t l = 0; l < laps.size(); ++l)
    os << "---|";
  os << "---|\n";
  for (std::size_t r = 0; r < rows.size(); ++r)
  {
    const auto& e = results[r].evaluation;
    os << "| " << rows[r] << " | " << fmt(e.overall.revisitPrecision()) << " | " << fmt(e.overall.revisitRecall())
       << " | " << fmt(e.overall.revisitF1()) << " | " << fmt(results[r].sweep.recall_at_full_precision) << " | "
       << fmt(e.overall.nodePrecision()) << " | " << fmt(e.overall.nodeRecall()) << " | "
       << fmt(e.overall.edgePrecision()) << " | " << fmt(e.overall.nodesPerPlace()) << " |";
    for (const auto& lap : e.per_lap)
      os << " " << fmt(lap.revisitPrecision()) << " / " << fmt(lap.revisitRecall()) << " |";
    os << " " << std::setprecision(0) << std::fixed << results[r].median_ms << " |\n";
  }
  os << std::flush;
}

/// A list of (parameters, label) grid points.
using GridPoints = std::vector<std::pair<Params, std::string>>;

/// --ablation: the cumulative rows, then the defaults without each part, on every world and seed;
/// a Markdown table per world and seed and, with --pr-prefix, its precision-recall PNG.
void runAblation(const Options& o, const Params& base)
{
  std::vector<std::pair<std::string, Params>> all = cumulativeRows(base);
  const std::size_t cumulative_rows = all.size();
  for (auto& row : leaveOneOutRows(base))
    all.push_back(std::move(row));
  std::vector<std::pair<std::string, Params>> rows;
  std::vector<bool> is_cumulative;
  for (std::size_t r = 0; r < all.size(); ++r)
  {
    if (o.rows.empty() || std::find(o.rows.begin(), o.rows.end(), r) != o.rows.end())
    {
      rows.push_back(all[r]);
      is_cumulative.push_back(r < cumulative_rows);
    }
  }
  for (const auto r : o.rows)
    if (r >= all.size())
      throw std::invalid_argument(concat("--rows: there are ", all.size(), " rows (0-", all.size() - 1, ")"));
  std::vector<std::string> names;
  for (const auto& row : rows)
    names.push_back(row.first);
  for (const auto& name : o.worlds)
  {
    for (const auto seed : o.seeds)
    {
      const World w = render(o, name, seed);
      std::vector<RunResult> results;
      for (const auto& [label, params] : rows)
        results.push_back(runOne(params, w, label, o.quiet, o.timing, o.maps_dir));
      printAblationTable(std::cout, names, w, results);
      if (!o.pr_prefix.empty())
      {
        std::vector<PrCurve> curves;  // the cumulative rows: how each part moves the curve
        for (std::size_t r = 0; r < rows.size(); ++r)
          if (is_cumulative[r])
            curves.push_back(results[r].sweep);
        PrPlotOptions plot;
        plot.title = concat("revisit precision-recall, ", name, " seed ", seed, " (", o.width, "x", o.height, ")");
        writePng(drawPrecisionRecall(curves, plot), concat(o.pr_prefix, name, "_", seed, ".png"));
      }
    }
  }
}

/// The grid: every combination of the --grid values over `base`, each validated.
/// @throws std::invalid_argument for a bad key or value.
GridPoints gridPoints(const Options& o, const Params& base)
{
  GridPoints runs = { { base, "base" } };
  for (const auto& [key, values] : o.grid)
  {
    GridPoints next;
    for (const auto& [params, label] : runs)
    {
      for (const auto& v : values)
      {
        Params p = params;
        setParam(p, key, v);
        next.emplace_back(p, (label == "base" ? "" : label + " ") + key + "=" + v);
      }
    }
    runs = std::move(next);
  }
  for (auto& run : runs)
    validate(run.first);
  return runs;
}

/// --study: C between frame pairs of every world and seed, for each grid point.
void runStudy(const Options& o, const GridPoints& runs)
{
  for (const auto& name : o.worlds)
  {
    for (const auto seed : o.seeds)
    {
      const World w = render(o, name, seed);
      FeatureCache cache;
      for (const auto& [params, label] : runs)
        study(params, w, label, cache);
    }
  }
}

/// Maps every world and seed with each grid point: figures[r] holds every run of point r.
std::vector<std::vector<RunFigures>> gridFigures(const Options& o, const GridPoints& runs)
{
  std::vector<std::vector<RunFigures>> figures(runs.size());
  for (const auto& name : o.worlds)
  {
    for (const auto seed : o.seeds)
    {
      const World w = render(o, name, seed);
      for (std::size_t r = 0; r < runs.size(); ++r)
        figures[r].push_back(
            figuresOf(name, seed, runOne(runs[r].first, w, runs[r].second, o.quiet, o.timing, o.maps_dir).evaluation));
    }
  }
  return figures;
}

/// Figures of some grid points on the held-out seeds, by (world, seed) and point.
using HeldOut = std::map<std::pair<std::string, std::uint64_t>, std::map<std::size_t, RunFigures>>;

/// The --leave-one-out table (Markdown): per world left out, the choice on the others, its
/// figures on the left-out world (the --seeds runs and the held-out seeds), and the point the
/// left-out world alone would pick.
void printLeaveOneOutTable(const Options& o, const GridPoints& runs,
                           const std::vector<std::vector<RunFigures>>& figures,
                           const std::vector<Choice>& without_world, const HeldOut& held_out)
{
  std::cout << "\nLeave one world out (revisit P / R, node P, nodes/place, score; precision floor "
            << fmt(o.precision_floor) << "):\n\n"
            << "| left out | chosen on the others | worst score there | on the left-out world, seeds";
  for (const auto seed : o.seeds)
    std::cout << " " << seed;
  std::cout << " | held out, seeds";
  for (const auto seed : o.holdout)
    std::cout << " " << seed;
  std::cout << " | the left-out world's own choice, its worst score |\n|---|---|---|---|---|---|\n";
  for (std::size_t k = 0; k < o.worlds.size(); ++k)
  {
    const std::string& name = o.worlds[k];
    const Choice& c = without_world[k];
    const auto runsOn = [&](std::size_t r) {
      std::string text;
      for (const RunFigures& f : figures[r])
        if (f.world == name)
          text += (text.empty() ? "" : "; ") + cell(f.overall, f.score);
      return text;
    };
    std::string held;
    for (const auto seed : o.holdout)
    {
      const RunFigures& f = held_out.at({ name, seed }).at(c.index);
      held += (held.empty() ? "" : "; ") + cell(f.overall, f.score);
    }
    // What the rule would pick on the left-out world alone: the cost of not having seen it.
    std::vector<std::vector<RunFigures>> only(figures.size());
    for (std::size_t r = 0; r < figures.size(); ++r)
      for (const RunFigures& f : figures[r])
        if (f.world == name)
          only[r].push_back(f);
    const Choice own = choose(only, "", o.precision_floor);
    std::cout << "| " << name << " | " << runs[c.index].second << (c.floor_met ? "" : " (floor not met)") << " | "
              << fmt(c.worst_score) << " | " << runsOn(c.index) << " | " << (held.empty() ? "-" : held) << " | "
              << runs[own.index].second << ", " << fmt(own.worst_score) << " |\n";
  }
  std::cout << std::flush;
}

/// The grid (the default mode): maps with every point, the choice by the rule of the usage text,
/// with --leave-one-out the choice without each world, then the chosen points on --holdout.
void runGrid(const Options& o, const GridPoints& runs)
{
  if (o.leave_one_out && o.worlds.size() < 2)
    throw std::invalid_argument("--leave-one-out needs at least two --worlds");
  const std::vector<std::vector<RunFigures>> figures = gridFigures(o, runs);  // per grid point, every run
  const Choice chosen = choose(figures, "", o.precision_floor);
  std::cout << "chosen: " << runs[chosen.index].second << " (worst score " << fmt(chosen.worst_score)
            << ", worst revisit precision " << fmt(chosen.worst_precision)
            << (chosen.floor_met ? "" : "; no grid point reaches the precision floor " + fmt(o.precision_floor)) << ")"
            << std::endl;
  // Leave one world out: the choice without it, then what that choice does on it.
  std::vector<Choice> without_world;
  if (o.leave_one_out)
  {
    for (const auto& name : o.worlds)
    {
      without_world.push_back(choose(figures, name, o.precision_floor));
      std::cout << "chosen without " << name << ": " << runs[without_world.back().index].second << std::endl;
    }
  }
  // Held-out seeds: the overall choice on every world, and each world's leave-one-out choice on
  // that world (each world and seed rendered once).
  HeldOut held_out;
  for (std::size_t k = 0; k < o.worlds.size(); ++k)
  {
    const std::string& name = o.worlds[k];
    for (const auto seed : o.holdout)
    {
      const World w = render(o, name, seed);
      std::vector<std::size_t> points = { chosen.index };
      if (o.leave_one_out && without_world[k].index != chosen.index)
        points.push_back(without_world[k].index);
      for (const std::size_t r : points)
      {
        const std::string label = "held-out: " + runs[r].second;
        const MapEvaluation e = runOne(runs[r].first, w, label, o.quiet, o.timing, o.maps_dir).evaluation;
        held_out[{ name, seed }][r] = figuresOf(name, seed, e);
      }
    }
  }
  if (o.leave_one_out)
    printLeaveOneOutTable(o, runs, figures, without_world, held_out);
}
}  // namespace

int main(int argc, char** argv)
{
  try
  {
    const Options o = parseArgs(argc, argv);
    Params base;
    if (!o.config.empty())
    {
      // A node configuration (config/default.yaml): the node's keys are read (a typo is still
      // refused) and not used.
      omni_topo_slam_ros::NodeConfig config;
      omni_topo_slam_ros::loadConfigYaml(o.config, config);
      base = config.params;
    }
    for (const auto& [k, v] : o.sets)
      setParam(base, k, v);
    setLogSink([](LogLevel level, const std::string& m) {
      if (level >= LogLevel::Warn)
        std::cerr << m << "\n";
    });
    if (o.ablation)
      runAblation(o, base);
    else if (o.study)
      runStudy(o, gridPoints(o, base));
    else
      runGrid(o, gridPoints(o, base));
    return 0;
  }
  catch (const std::exception& e)
  {
    std::cerr << "tune_defaults: " << e.what() << "\n";
    return 1;
  }
}
