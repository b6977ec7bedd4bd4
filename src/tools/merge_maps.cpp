/**
 * @file merge_maps.cpp
 * @brief Brings another robot's map database into a map database as new sessions (mergeMaps of
 * core/merge.h): loop closures across the two maps with the verification of a loop closure,
 * every frame, place, edge and session of both kept, each session with its robot. The target is
 * rewritten in one transaction: a failed merge leaves it as it was.
 */
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <string>

#include "omni_topo_slam/core/log.h"
#include "omni_topo_slam/core/merge.h"
#include "omni_topo_slam/core/params.h"
#include "omni_topo_slam/core/progress.h"
#include "omni_topo_slam/core/session.h"
#include "omni_topo_slam/core/storage/map_store.h"
#include "omni_topo_slam/tools/command_line.h"

namespace
{
using namespace omni_topo_slam;
using omni_topo_slam_tools::UsageError;

struct Options
{
  std::string into;
  std::string from;
  std::string robot;
  std::string base_robot;
  std::string config;
  bool quiet = false;
};

int run(const Options& o)
{
  if (o.into.empty() || o.from.empty())
    throw UsageError("give both --into (the map database to merge into) and --from (the one to bring in)");
  if (isMapJson(o.into) || isMapJson(o.from))
    throw UsageError("a map JSON holds no features to compare: merge the maps' .db databases");
  Params params;
  if (!o.config.empty())
    loadParamsYaml(o.config, params);
  validate(params);

  // The other map first, read-only: a missing, foreign or corrupt file is refused before the
  // target is opened for writing.
  StoredMap other;
  Thumbnails pictures;
  {
    MapStore store(o.from, true, params.matching);
    other = store.load();
    pictures = store.thumbnails();
  }
  // The target must exist: merging into a new file is a copy (cp).
  std::error_code ec;
  if (!std::filesystem::exists(o.into, ec))
    throw std::runtime_error(
        concat("map database '", o.into, "': it does not exist (to start a map from '", o.from, "', copy it)"));
  MapStore target(o.into, false, params.matching);
  if (target.empty() && other.snapshot.frames.empty())
    throw std::runtime_error(concat("both '", o.into, "' and '", o.from, "' hold no frame: nothing to merge"));
  Pipeline pipeline(params);
  restoreFrom(target, pipeline);
  std::cerr << "merging '" << o.from << "' (" << other.snapshot.nodes.size() << " places, "
            << other.snapshot.frames.size() << " frames) into '" << o.into << "' (" << pipeline.map().numPlaces()
            << " places, " << pipeline.map().numFrames() << " frames)\n";

  MergeOptions options;
  options.robot = o.robot;
  options.other_default_robot = robotNameOf(o.from);
  options.base_robot = o.base_robot.empty() ? robotNameOf(o.into) : o.base_robot;
  ProgressBar progress(other.snapshot.nodes.size(), !o.quiet);
  MergedMap merged;
  try
  {
    merged = mergeMaps(pipeline, target.sessions(), other, pictures, options,
                       [&progress](std::size_t done, std::size_t) { progress.update(done, "places"); });
  }
  catch (const std::invalid_argument& e)
  {
    throw std::runtime_error(concat("cannot merge '", o.from, "' into '", o.into, "': ", e.what()));
  }
  progress.finish();
  // One transaction: a failure leaves the target as it was.
  target.writeAll(merged.state, &merged.thumbnails, &merged.sessions);
  target.close();
  const MergeReport& r = merged.report;
  std::cout << "merged '" << o.from << "' into '" << o.into << "': " << r.summary() << " (frames " << r.first_frame
            << ".." << (r.first_frame + static_cast<FrameIndex>(r.frames_added) - 1) << "); the map has "
            << merged.state.snapshot.nodes.size() << " places, " << merged.state.snapshot.frames.size() << " frames, "
            << merged.sessions.size() << " sessions\n";
  for (const SessionRecord& s : merged.sessions)
    std::cout << "  session " << s.id << ": robot '" << s.robot << "'\n";
  return 0;
}
}  // namespace

int main(int argc, char** argv)
{
  Options o;
  omni_topo_slam_tools::CommandLine cli(
      "merge_maps", "--into A.db --from B.db [--robot NAME] [options]",
      "Brings the map database B (another robot's, or another run's) into the map database A as new\n"
      "sessions. Each kept view of B's places is looked up in A's map as a QueryPlace does (place index,\n"
      "verification, map_loop_min_coverage) and joins the A place it matches with a loop closure's\n"
      "acceptance (map_join_threshold, map_loop_consistency); the rest of B is added as new places.\n"
      "Nothing of A is lost; B's frames are numbered after A's; every session records its robot. A is\n"
      "rewritten in one transaction: a failed merge leaves it unchanged. B is only read. Use the\n"
      "parameters the maps were built with (--config). To keep A as it was, merge into a copy of it.");
  namespace po = omni_topo_slam_tools::po;
  cli.options().add_options()("into", po::value(&o.into)->value_name("A.db"),
                              "the map database to merge into (it must exist and not be open elsewhere)")(
      "from", po::value(&o.from)->value_name("B.db"), "the map database to bring in (read only)")(
      "robot", po::value(&o.robot)->value_name("NAME"),
      "the robot of B's sessions (default: the robots B records, else B's file name without extension)")(
      "base-robot", po::value(&o.base_robot)->value_name("NAME"),
      "the robot of A's sessions that record none (default: A's file name without extension)")(
      "config", po::value(&o.config)->value_name("FILE"), "parameters (flat YAML, see config/default.yaml)")(
      "quiet", po::bool_switch(&o.quiet), "no progress bar (there is none when stderr is not a terminal)");
  cli.setEpilogue(
      "Exit status: 0 on success, 1 on runtime errors (a missing, foreign, corrupt or locked database, maps\n"
      "from images of different sizes; A is unchanged then), 2 on usage errors.");
  return cli.run(argc, argv, [&](const po::variables_map&) { return run(o); });
}
