/**
 * @file tune_defaults.cpp
 * @brief Runs the pipeline on generated worlds in-process (no bag) for a grid of parameter
 * values and scores each run with the contract's metrics: the harness behind the documented
 * procedure that chooses the defaults (scripts/tune) and behind the ablation table.
 *
 * Frames are rendered once per world and kept in memory, so every grid point sees identical
 * images.
 */
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <map>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "omni_topo_slam/core/eval/metrics.h"
#include "omni_topo_slam/core/log.h"
#include "omni_topo_slam/core/params.h"
#include "omni_topo_slam/core/pipeline.h"
#include "omni_topo_slam/core/progress.h"
#include "omni_topo_slam/core/stats.h"
#include "omni_topo_slam/core/synth/synthetic_sequence.h"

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
  --quiet             no progress bar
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
    else
      throw std::invalid_argument("unknown argument '" + a + "'");
  }
  return o;
}

/// Sets one parameter by its registry key. @throws std::invalid_argument for unknown keys.
void setParam(Params& params, const std::string& key, const std::string& text)
{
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

/// C between frame pairs at known separations: along one lap (how C decays as the robot moves)
/// and from later laps to the nearest frame of lap 0 (revisits), versus far-apart pairs (what
/// must stay below tau_join). Prints median / p10 / p90 of C and the median tentative matches.
void study(const Params& params, const World& w, const std::string& label)
{
  Pipeline pipeline(params);
  std::map<std::size_t, std::shared_ptr<IndexedFeatures>> described;
  const auto describe = [&](std::size_t i) {
    auto& d = described[i];
    if (!d)
    {
      StageTimes t;
      d = pipeline.extract(w.frames[i], t).features;
    }
    return d;
  };
  const auto dist = [&](std::size_t a, std::size_t b) {
    return std::hypot(w.truth[a].pose.x - w.truth[b].pose.x, w.truth[a].pose.y - w.truth[b].pose.y);
  };
  const std::size_t n = w.frames.size();
  struct Row
  {
    std::string name;
    std::vector<double> c, tentative, metres;
  };
  std::vector<Row> rows;
  const auto add = [&](const std::string& name, std::size_t q, std::size_t b) {
    auto it = std::find_if(rows.begin(), rows.end(), [&](const Row& r) { return r.name == name; });
    if (it == rows.end())
    {
      rows.push_back(Row{ name, {}, {}, {} });
      it = rows.end() - 1;
    }
    const Similarity s = pipeline.compare(*describe(q), *describe(b));
    it->c.push_back(s.value);
    it->tentative.push_back(s.tentative);
    it->metres.push_back(dist(q, b));
  };
  cv::RNG rng(7);
  constexpr int kSamples = 60;
  for (int sample = 0; sample < kSamples; ++sample)
  {
    const auto q = static_cast<std::size_t>(rng.uniform(0, static_cast<int>(n)));
    // Along the same lap.
    for (int step : { 1, 3, 6, 10, 16, 30 })
    {
      const std::size_t b = q + static_cast<std::size_t>(step);
      if (b < n && w.truth[b].lap == w.truth[q].lap)
        add("same lap +" + std::to_string(step) + " frames", q, b);
    }
    // A later lap against the nearest frame of lap 0.
    if (w.truth[q].lap > 0)
    {
      std::size_t nearest = 0;
      double best = 1e18;
      for (std::size_t i = 0; i < n; ++i)
      {
        if (w.truth[i].lap == 0 && dist(i, q) < best)
        {
          best = dist(i, q);
          nearest = i;
        }
      }
      add("lap " + std::to_string(w.truth[q].lap) + " vs nearest lap 0", q, nearest);
    }
    // Far apart (> 20 m): must stay low.
    for (int tries = 0; tries < 20; ++tries)
    {
      const auto b = static_cast<std::size_t>(rng.uniform(0, static_cast<int>(n)));
      if (dist(q, b) > 20.0)
      {
        add("far apart (> 20 m)", q, b);
        break;
      }
    }
  }
  std::cout << label << "  " << w.name << " seed " << w.seed << "\n";
  for (const auto& r : rows)
    std::cout << "  " << std::left << std::setw(28) << r.name << std::right << " C median " << fmt(quantile(r.c, 0.5))
              << "  p10 " << fmt(quantile(r.c, 0.1)) << "  p90 " << fmt(quantile(r.c, 0.9)) << "  max "
              << fmt(quantile(r.c, 1.0)) << "  tentative " << std::setw(4) << quantile(r.tentative, 0.5) << "  at "
              << std::setprecision(1) << std::fixed << quantile(r.metres, 0.5) << " m  (" << r.c.size() << ")\n";
}

void runOne(const Params& params, const World& w, const std::string& label, bool quiet, bool print_timing)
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
  const MapEvaluation e = evaluateMap(pipeline.snapshot(), w.truth);
  std::ostringstream laps;
  for (const auto& lap : e.per_lap)
    laps << " L" << lap.lap << " P" << fmt(lap.revisitPrecision()) << " R" << fmt(lap.revisitRecall());
  std::cout << std::left << std::setw(34) << label << std::setw(10) << w.name << " seed " << std::setw(4) << w.seed
            << " revP " << fmt(e.overall.revisitPrecision()) << " revR " << fmt(e.overall.revisitRecall()) << " nodeP "
            << fmt(e.overall.nodePrecision()) << " nodeR " << fmt(e.overall.nodeRecall()) << " edgeP "
            << fmt(e.overall.edgePrecision()) << " n/pl " << fmt(e.overall.nodesPerPlace()) << " feat "
            << static_cast<int>(quantile(features, 0.5)) << " ms "
            << std::setprecision(1) << std::fixed << timing.medianTotal() << " |" << laps.str() << std::endl;
  if (print_timing)
    timing.print(std::cout);
}
}  // namespace

int main(int argc, char** argv)
{
  try
  {
    const Options o = parseArgs(argc, argv);
    Params base;
    if (!o.config.empty())
      loadParamsYaml(o.config, base);
    for (const auto& [k, v] : o.sets)
      setParam(base, k, v);
    setLogSink([](LogLevel level, const std::string& m) {
      if (level >= LogLevel::Warn)
        std::cerr << m << "\n";
    });

    // The grid: every combination of the listed values.
    std::vector<std::pair<Params, std::string>> runs = { { base, "base" } };
    for (const auto& [key, values] : o.grid)
    {
      std::vector<std::pair<Params, std::string>> next;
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

    for (const auto& name : o.worlds)
    {
      for (const auto seed : o.seeds)
      {
        const World w = render(o, name, seed);
        for (const auto& [params, label] : runs)
        {
          if (o.study)
            study(params, w, label);
          else
            runOne(params, w, label, o.quiet, o.timing);
        }
      }
    }
    return 0;
  }
  catch (const std::exception& e)
  {
    std::cerr << "tune_defaults: " << e.what() << "\n";
    return 1;
  }
}
