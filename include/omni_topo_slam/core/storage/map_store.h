/**
 * @file map_store.h
 * @brief The persistent map: an SQLite database (WAL) holding places, frames, edges, sessions and
 * the features of every kept member, so a loaded map matches new frames without the images.
 *
 * Crash safety: each processed frame is one transaction (commitFrame), committed before the
 * frame's event is published; a killed process loses at most the frame in flight.
 */
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "omni_topo_slam/core/pipeline.h"

struct sqlite3;

namespace omni_topo_slam
{
/** @brief Everything needed to restore a Pipeline (see Pipeline::restore). */
struct StoredMap
{
  MapSnapshot snapshot;
  std::map<PlaceId, std::vector<FrameIndex>> kept;
  std::map<PlaceId, std::map<std::pair<FrameIndex, FrameIndex>, double>> sims;
  std::map<FrameIndex, std::shared_ptr<const IndexedFeatures>> features;
};

/** @brief An open map database. */
class MapStore
{
public:
  /// Current schema version (PRAGMA user_version).
  static constexpr int kSchemaVersion = 1;

  /**
   * @brief Opens `path`, creating it (and the schema) if it does not exist and !read_only.
   * @throws std::runtime_error naming the file and the problem: missing folder, not an SQLite
   * file, a database of another application or schema version, locked by another process.
   */
  MapStore(const std::string& path, bool read_only, const MatchParams& match_params);
  ~MapStore();
  MapStore(const MapStore&) = delete;
  MapStore& operator=(const MapStore&) = delete;

  const std::string& path() const { return path_; }
  bool readOnly() const { return read_only_; }
  /// True if the database holds no frame yet.
  bool empty() const;

  /// Reads the whole map. @throws std::runtime_error on inconsistent content.
  StoredMap load() const;

  /// Records one processed frame and every change it made to the map, in one transaction.
  void commitFrame(const FrameResult& result, const Pipeline& pipeline);
  /// Replaces the whole content by the pipeline's map (one transaction).
  void writeAll(const Pipeline& pipeline);
  /// Records a new mapping session (its start time) and returns its number.
  int startSession(double stamp);

private:
  void exec(const std::string& sql) const;
  void writePlace(const Pipeline& pipeline, PlaceId id);

  std::string path_;
  bool read_only_;
  MatchParams match_params_;
  sqlite3* db_ = nullptr;
};

/// Restores `pipeline` from a map file (".db"). On any failure it throws and the pipeline is
/// left as it was. A ".json" map holds no features and is refused for loading with that reason.
void loadMapFile(const std::string& path, bool read_only, Pipeline& pipeline);

/// Saves the pipeline's map to ".db" (a complete database) or ".json" (interchange) by
/// extension, writing a temporary file beside `path` and renaming it: an existing file is never
/// truncated by a failed save. @throws std::runtime_error naming the problem.
void saveMapFile(const Pipeline& pipeline, const std::string& path);

}  // namespace omni_topo_slam
