#include "omni_topo_slam/core/session.h"

#include <chrono>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "omni_topo_slam/core/log.h"
#include "omni_topo_slam/core/stats.h"

namespace omni_topo_slam
{
namespace fs = std::filesystem;

namespace
{
/// A ".db" path (exactly that extension): the only kind of file a load can continue into.
bool isDatabasePath(const std::string& path)
{
  return fs::path(path).extension() == ".db";
}

bool sameFile(const std::string& a, const std::string& b)
{
  std::error_code ec;
  return fs::equivalent(a, b, ec) && !ec;
}
}  // namespace

std::string robotNameOf(const std::string& database)
{
  return fs::path(database).stem().string();
}

void restoreFrom(const MapStore& store, Pipeline& pipeline)
{
  StoredMap stored = store.load();
  // Everything is read and checked: only now is the pipeline touched.
  try
  {
    pipeline.restore(std::move(static_cast<MapState&>(stored)));
  }
  catch (const std::invalid_argument& e)
  {
    throw std::runtime_error(concat("map database '", store.path(), "' is inconsistent: ", e.what()));
  }
}

std::unique_ptr<MapStore> loadMapFile(const std::string& path, bool read_only, Pipeline& pipeline)
{
  if (isMapJson(path))
    throw std::runtime_error(concat("loadMapFile: '", path,
                                    "' is a JSON map: it holds no features to match new "
                                    "frames against; load the map's .db database instead"));
  auto store = std::make_unique<MapStore>(path, read_only, pipeline.params().matching);
  restoreFrom(*store, pipeline);
  if (read_only)
  {
    store->close();
    return nullptr;
  }
  return store;
}

MapSession::MapSession(const Params& params, const SessionOptions& options)
  : options_(options), pipeline_(params), robot_(options.robot.empty() ? robotNameOf(options.database) : options.robot)
{
  const std::string& path = options_.database;
  if (path.empty())
    return;
  // Localisation writes nothing: the database is opened read-only until startMapping().
  const bool read_only = options_.read_only || options_.localization;
  mode_read_only_ = options_.localization && !options_.read_only;
  std::error_code ec;
  const bool exists = fs::exists(path, ec);
  if (options_.localization && !exists)
    throw std::runtime_error(
        "mode is localization, which needs the map of an existing database; map it first "
        "with mode mapping");
  if (!exists && read_only)
    throw std::runtime_error("read_only is set but the database does not exist");
  const fs::path folder = fs::path(path).parent_path();
  if (!exists && !folder.empty() && !fs::exists(folder, ec))
  {
    fs::create_directories(folder, ec);
    if (ec)
      throw std::runtime_error(concat("cannot create its folder '", folder.string(), "': ", ec.message()));
  }
  store_ = std::make_unique<MapStore>(path, read_only, params.matching);
  limitDatabase();
  if (!exists)
    return;
  // A database that exists is continued, in a new session.
  if (!store_->empty())
    restoreFrom(*store_, pipeline_);
  beginSession(options_.session_stamp);
  continued_ = true;
  source_ = path;
  source_read_only_ = read_only;
  if (read_only)
    read_only_files_.push_back(path);
}

MapSession::~MapSession()
{
  const SessionClose closed = close();
  if (!closed.catch_up_error.empty())
    log(LogLevel::Error, closed.catch_up_error);
  if (!closed.close_error.empty())
    log(LogLevel::Error, closed.close_error);
}

FrameIndex MapSession::nextFrameIndex() const
{
  const auto& frames = pipeline_.map().frames();
  return frames.empty() ? 0 : frames.back().frame + 1;
}

void MapSession::limitDatabase()
{
  if (!store_ || store_->readOnly() || options_.database_max_mb <= 0.0)
    return;
  store_->setSizeLimit(static_cast<std::int64_t>(options_.database_max_mb * 1e6));
}

void MapSession::beginSession(std::optional<double> stamp)
{
  pipeline_.startSession();
  if (store_ && !store_->readOnly() && stamp)
    store_->startSession(pipeline_.map().session(), *stamp);
}

MergeReport MapSession::merge(const std::string& path, const std::string& robot, double stamp,
                              const MergeProgress& progress)
{
  if (store_ && store_->readOnly())
    throw std::runtime_error(concat("cannot merge into '", store_->path(), "': it is open read-only (",
                                    mode_read_only_ ? "localization" : "read_only", ")"));
  if (isMapJson(path))
    throw std::runtime_error(concat("'", path, "' is a JSON map: it holds no features to compare; merge its .db"));
  if (isDatabase(path))
    throw std::runtime_error(concat("'", path, "' is this map's own database"));
  StoredMap other;
  Thumbnails pictures;
  {
    // Throws for a missing, foreign, truncated, newer or inconsistent file, touching nothing.
    MapStore store(path, true, pipeline_.params().matching);
    other = store.load();
    pictures = store.thumbnails();
  }
  MergeOptions options;
  options.robot = robot;
  options.other_default_robot = robotNameOf(path);
  options.base_robot = robot_;
  MergedMap merged;
  try
  {
    merged = mergeMaps(pipeline_, store_ ? store_->sessions() : std::vector<SessionRecord>{}, other, pictures, options,
                       progress);
  }
  catch (const std::invalid_argument& e)
  {
    throw std::runtime_error(concat("cannot merge '", path, "': ", e.what()));
  }
  // The pictures the database lacks: the merged map's, and those waiting in memory.
  for (const auto& [frame, jpeg] : thumbnails_)
    merged.thumbnails.emplace(frame, jpeg);
  for (auto it = merged.thumbnails.begin(); it != merged.thumbnails.end();)
    it = merged.state.features.count(it->first) ? std::next(it) : merged.thumbnails.erase(it);
  for (const PlaceRecord& place : merged.state.snapshot.nodes)
  {
    if (!merged.state.features.count(place.representative))
      throw std::runtime_error(concat("cannot merge '", path, "': no features for the representative ",
                                      place.representative, " of place ", place.id));
  }
  if (store_)
  {
    // One transaction: a failed write leaves the database as it was (and the map in memory).
    store_->writeAll(merged.state, &merged.thumbnails, &merged.sessions);
    thumbnails_.clear();
  }
  else
  {
    thumbnails_ = std::move(merged.thumbnails);
  }
  pipeline_.restore(std::move(merged.state));
  markStored();
  try
  {
    beginSession(stamp);
    if (store_)
      store_->setSessionRobot(pipeline_.map().session(), robot_);
  }
  catch (const std::exception& e)
  {
    // The merge is stored; the next frame records its session (with the stamp of that frame).
    log(LogLevel::Warn, concat("merged '", path, "' but cannot record the new session: ", e.what()));
  }
  return merged.report;
}

void MapSession::markStored()
{
  health_ = StoreHealth{};
}

SessionFrame MapSession::process(const FrameInput& input, std::vector<unsigned char> thumbnail)
{
  SessionFrame out;
  try
  {
    out.result = pipeline_.process(input);
  }
  catch (const std::exception& e)
  {
    out.result = FrameResult{};
    out.result.record.frame = input.frame;
    out.result.record.stamp = input.stamp;
    out.result.error = concat("processing failed: ", e.what());
  }
  if (out.result.accepted)
  {
    const auto start = std::chrono::steady_clock::now();
    persist(out.result, std::move(thumbnail), out);
    out.storage_ms = msSince(start);
  }
  out.unsaved_frames = health_.unsaved_frames;
  out.first_unsaved = health_.unsaved_frames > 0 ? health_.first_unsaved : -1;
  return out;
}

void MapSession::keepThumbnail(FrameIndex frame, std::vector<unsigned char> thumbnail)
{
  const FeatureMap& kept = pipeline_.features();
  if (!thumbnail.empty() && kept.count(frame))
    thumbnails_[frame] = std::move(thumbnail);
  // Only kept members can become representatives: the others' pictures are of no use.
  for (auto it = thumbnails_.begin(); it != thumbnails_.end();)
    it = kept.count(it->first) ? std::next(it) : thumbnails_.erase(it);
}

void MapSession::persist(const FrameResult& result, std::vector<unsigned char> thumbnail, SessionFrame& out)
{
  const FrameIndex frame = result.record.frame;
  if (!store_ || store_->readOnly())
  {
    keepThumbnail(frame, std::move(thumbnail));
    return;
  }
  try
  {
    if (health_.behind)
    {
      keepThumbnail(frame, std::move(thumbnail));
      store_->catchUp(pipeline_.state(), &thumbnails_);
      thumbnails_.clear();
    }
    else
    {
      // The picture of a frame the map holds for a loop closure's audit: a split may make it a
      // representative later.
      if (!thumbnail.empty() && pipeline_.map().holdsFeatures(frame))
        thumbnails_[frame] = thumbnail;
      FrameChange change = pipeline_.changeOf(result);
      change.robot = robot_;
      store_->commitFrame(change, &thumbnail, &thumbnails_);
      for (auto it = thumbnails_.begin(); it != thumbnails_.end();)
        it = pipeline_.map().holdsFeatures(it->first) ? std::next(it) : thumbnails_.erase(it);
    }
  }
  catch (const std::exception& e)
  {
    // The failed transaction left the database as it was; the map goes on in memory, and the
    // pictures the database lacks wait with it.
    keepThumbnail(frame, std::move(thumbnail));
    if (health_.unsaved_frames == 0)
      health_.first_unsaved = frame;
    ++health_.unsaved_frames;
    health_.behind = true;
    health_.error = e.what();
    out.write_error = e.what();
    return;
  }
  if (health_.unsaved_frames > 0)
  {
    out.recovered_frames = health_.unsaved_frames + 1;
    out.recovered_since = health_.first_unsaved;
  }
  markStored();
}

bool MapSession::setLabel(PlaceId place, const std::string& label, std::string& error)
{
  error.clear();
  if (!pipeline_.setLabel(place, label))
    return false;
  if (store_ && !store_->readOnly())
  {
    try
    {
      store_->setLabel(place, label);
    }
    catch (const std::exception& e)
    {
      // The database lacks the label now: the next frame catches up.
      health_.behind = true;
      health_.error = e.what();
      error = concat("cannot write '", store_->path(), "': ", e.what());
    }
  }
  return true;
}

std::string MapSession::reset()
{
  pipeline_.reset();
  thumbnails_.clear();
  source_.clear();
  source_read_only_ = false;
  if (!store_ || store_->readOnly())
    return "";
  try
  {
    store_->writeAll(pipeline_.state(), &thumbnails_);
    thumbnails_.clear();
    markStored();
    return "";
  }
  catch (const std::exception& e)
  {
    health_.behind = true;
    health_.error = e.what();
    return concat("cannot write '", store_->path(), "': ", e.what());
  }
}

SessionLoad MapSession::load(const std::string& path, bool read_only, double stamp)
{
  SessionLoad out;
  // Writable: mapping continues into that database (loadMapFile hands back the open store).
  const bool continue_into = isDatabasePath(path) && !read_only;
  // Throws (foreign, corrupt, locked, a .json without features) before touching the pipeline.
  std::unique_ptr<MapStore> store = loadMapFile(path, !continue_into, pipeline_);
  pipeline_.startSession();
  // The loaded map's pictures: in the database that goes on, or read once from a read-only file.
  thumbnails_.clear();
  if (!store && isDatabasePath(path))
  {
    try
    {
      thumbnails_ = MapStore(path, true, pipeline_.params().matching).thumbnails();
    }
    catch (const std::exception& e)
    {
      out.warnings.push_back(concat("loaded '", path, "' but not its place pictures: ", e.what()));
    }
  }
  if (store_ && !store)
    out.detached = store_->path();
  // The old database must not receive frames of another map.
  store_ = std::move(store);
  markStored();
  if (store_)
  {
    try
    {
      limitDatabase();
      store_->startSession(pipeline_.map().session(), stamp);
    }
    catch (const std::exception& e)
    {
      out.warnings.push_back(concat("cannot set up '", path, "' for writing (size bound, session start): ", e.what()));
    }
  }
  source_ = path;
  source_read_only_ = !store_;
  if (source_read_only_)
    read_only_files_.push_back(path);
  out.continues = store_ != nullptr;
  return out;
}

bool MapSession::isDatabase(const std::string& path) const
{
  return store_ && sameFile(store_->path(), path);
}

void MapSession::save(const std::string& path) const
{
  if (isDatabase(path))
  {
    // Renaming a new file over the open database would detach the session from it.
    throw std::runtime_error(
        store_->readOnly()
            ? concat("'", path,
                     "' is the read-only database this map came from: it is never written; save to another path")
            : concat("'", path, "' is the live database (always up to date); save to another path to copy it"));
  }
  for (const auto& file : read_only_files_)
  {
    if (sameFile(file, path))
      throw std::runtime_error(
          concat("'", path, "' is a map this node loaded read-only: it is never overwritten; save to another path"));
  }
  Thumbnails thumbnails = store_ ? store_->thumbnails() : Thumbnails{};
  for (const auto& entry : thumbnails_)
    thumbnails[entry.first] = entry.second;
  saveMapFile(pipeline_.state(), path, &thumbnails);
}

std::string MapSession::startMapping(double stamp)
{
  if (store_ && store_->readOnly() && mode_read_only_)
  {
    store_ = std::make_unique<MapStore>(store_->path(), false, pipeline_.params().matching);
    mode_read_only_ = false;
    limitDatabase();
  }
  pipeline_.startSession();
  if (!store_ || store_->readOnly())
    return "";
  try
  {
    store_->startSession(pipeline_.map().session(), stamp);
  }
  catch (const std::exception& e)
  {
    return concat("cannot record the new session in '", store_->path(), "': ", e.what());
  }
  return "";
}

std::optional<std::vector<unsigned char>> MapSession::thumbnail(FrameIndex frame) const
{
  if (const auto it = thumbnails_.find(frame); it != thumbnails_.end())
    return it->second;
  if (store_)
    return store_->thumbnail(frame);
  return std::nullopt;
}

SessionClose MapSession::close()
{
  SessionClose out;
  if (!store_)
    return out;
  out.had_database = true;
  const std::string path = store_->path();
  if (health_.behind && !store_->readOnly())
  {
    // A last try: the disk may have room again.
    try
    {
      store_->catchUp(pipeline_.state(), &thumbnails_);
      out.caught_up_frames = health_.unsaved_frames;
      markStored();
    }
    catch (const std::exception& e)
    {
      out.unsaved_frames = health_.unsaved_frames;
      out.first_unsaved = health_.first_unsaved;
      out.catch_up_error = concat("the database '", path, "' lacks the last ", health_.unsaved_frames,
                                  " frames (since frame ", health_.first_unsaved, "): ", e.what());
    }
  }
  try
  {
    store_->close();
  }
  catch (const std::exception& e)
  {
    out.close_error = concat("closing database '", path, "': ", e.what());
  }
  store_.reset();
  return out;
}

}  // namespace omni_topo_slam
