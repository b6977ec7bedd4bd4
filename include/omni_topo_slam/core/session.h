/**
 * @file session.h
 * @brief A mapping session: the pipeline, its map database and the persistence policy, ROS-free.
 * The node (ros/topo_slam_ros.h) and topo_slam_offline both run their frames through this one
 * class, so a map is kept, continued and protected the same way in both.
 *
 * The policy:
 * - Opening: without a database the map lives in memory only. A database that does not exist is
 *   created (and its folder). An existing one is continued: its map is restored and a new mapping
 *   session starts (no edge from the place mapped last), recorded with its start stamp;
 *   nextFrameIndex() numbers new frames after the map's last one, so indices stay unique across
 *   sessions. read_only (or localization) opens it read-only; it must exist then.
 * - Every accepted frame is committed to the database in one transaction (MapStore::commitFrame)
 *   before process() returns, with a picture of the frame if it is a kept member.
 * - A write that fails (a full disk, database_max_mb reached, a file size limit, an I/O error)
 *   stops nothing: the frame stays in the map in memory, and so do the pictures the database
 *   lacks; the failed transaction leaves the database as it was. Every later frame retries with
 *   MapStore::catchUp, which stores everything missed at once, and so does close(). health() and
 *   each SessionFrame say what the database lacks and why.
 * - Changes made outside frames (a label, a reset, a load) are written at once; a failed write
 *   is caught up by the next frame.
 *
 * Not thread-safe: one thread at a time (the node holds one mutex around every call).
 */
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "omni_topo_slam/core/merge.h"
#include "omni_topo_slam/core/params.h"
#include "omni_topo_slam/core/pipeline.h"
#include "omni_topo_slam/core/storage/map_store.h"

namespace omni_topo_slam
{
/** @brief Where and how a session keeps its map. */
struct SessionOptions
{
  std::string database;    ///< the map database (a path, used as it is); "" = memory only
  bool read_only = false;  ///< never write the database; it must exist
  /// Localisation first: the database must exist and is opened read-only until startMapping().
  bool localization = false;
  double database_max_mb = 0.0;  ///< bound of the database file (MB; 0 = none but the disk's)
  /// When the first mapping session of a continued database starts (s), recorded with it;
  /// nullopt: the stamp of its first frame is recorded.
  std::optional<double> session_stamp;
  /// The robot this session maps with, recorded with every session it starts; "" = the stem
  /// of the database's file name ("" without a database).
  std::string robot;
};

/** @brief What the database lacks of the map in memory, and why. */
struct StoreHealth
{
  bool behind = false;              ///< a write failed: the database lacks changes
  std::int64_t unsaved_frames = 0;  ///< frames processed since the last good write
  FrameIndex first_unsaved = -1;    ///< the first of them
  std::string error;                ///< the last write error ("" if none)
};

/** @brief One frame through the session: the pipeline's result and what became of its write. */
struct SessionFrame
{
  FrameResult result;  ///< result.accepted false: rejected, the map and the database unchanged
  /// This frame's write failed (the frame is mapped in memory only), with the database's error.
  std::string write_error;
  /// This frame's write succeeded after failed ones: how many frames it stored at once (this one
  /// included), and the first of them; 0 otherwise.
  std::int64_t recovered_frames = 0;
  FrameIndex recovered_since = -1;
  std::int64_t unsaved_frames = 0;  ///< frames the database lacks after this one
  FrameIndex first_unsaved = -1;    ///< the first of them (-1: none)
  double storage_ms = 0.0;          ///< time spent writing the database
};

/** @brief What a load replaced the map with (MapSession::load). */
struct SessionLoad
{
  bool continues = false;  ///< a writable database: mapping continues into it
  /// A read-only load leaves the session without a database: the one written until now ("" if
  /// there was none, or the load continues into another).
  std::string detached;
  std::vector<std::string> warnings;  ///< what did not work beside the load itself (pictures, size bound)
};

/** @brief What closing the database did (MapSession::close). */
struct SessionClose
{
  bool had_database = false;          ///< a database was open
  std::int64_t caught_up_frames = 0;  ///< frames the last catch-up stored (0: none were missing)
  /// The database still lacks frames: why ("" if it holds the whole map).
  std::string catch_up_error;
  std::int64_t unsaved_frames = 0;  ///< frames it lacks then
  FrameIndex first_unsaved = -1;    ///< the first of them
  std::string close_error;          ///< the database could not be closed cleanly ("" if it was)
};

/** @brief The pipeline, its database and the persistence policy (see the file comment). */
class MapSession
{
public:
  /**
   * @brief Builds the pipeline and opens the database of `options` (see the file comment).
   * @throws std::invalid_argument for parameters out of range (naming the parameter)
   * @throws std::runtime_error for a database that cannot be used, naming the problem (the
   * file is left untouched)
   */
  MapSession(const Params& params, const SessionOptions& options);
  /// Closes the database (close()); problems are logged (core log), not thrown.
  ~MapSession();
  MapSession(const MapSession&) = delete;
  MapSession& operator=(const MapSession&) = delete;

  // --- what the session holds
  const Pipeline& pipeline() const { return pipeline_; }
  const PlaceGraph& map() const { return pipeline_.map(); }
  /// Whether a database is open (false: memory only, or closed).
  bool hasDatabase() const { return store_ != nullptr; }
  /// The open database's path ("" if none).
  std::string databasePath() const { return store_ ? store_->path() : std::string(); }
  /// Whether the open database is read-only (false if none).
  bool databaseReadOnly() const { return store_ && store_->readOnly(); }
  /// Whether the database existed at opening and its map was continued.
  bool continued() const { return continued_; }
  /// The file the map in memory was read from ("" if it was started here) and how.
  const std::string& source() const { return source_; }
  bool sourceReadOnly() const { return source_read_only_; }
  /// The index the next frame must have at least: one after the map's last frame (0 if none).
  FrameIndex nextFrameIndex() const;
  /// What the database lacks of the map in memory.
  const StoreHealth& health() const { return health_; }
  /// The robot recorded with the sessions started here (SessionOptions::robot or its default).
  const std::string& robot() const { return robot_; }

  // --- frames
  /**
   * @brief Processes a frame and commits it to the database (see the file comment). Never
   * throws for the frame: a malformed image or a failure of the pipeline rejects it with the
   * reason, a failed write is reported in the answer.
   * @param thumbnail a JPEG picture of the frame, kept if the frame becomes a kept member
   */
  SessionFrame process(const FrameInput& input, std::vector<unsigned char> thumbnail = {});
  /// Keep the intermediate products of each frame for the pipeline's lastDetails().
  void setKeepDetails(bool keep) { pipeline_.setKeepDetails(keep); }
  /// Pipeline::setMapParams (between two frames). @throws std::invalid_argument as it does
  void setMapParams(const MapParams& map) { pipeline_.setMapParams(map); }

  // --- changes outside frames
  /**
   * @brief Sets a place's label in the map and the database.
   * @param[out] error why the database could not be written ("" if it was or there is none);
   * the label is set in memory then, and the next frame catches up
   * @return false if the map has no such place (nothing changes)
   */
  bool setLabel(PlaceId place, const std::string& label, std::string& error);
  /**
   * @brief Clears the map, and the database with it.
   * @return why the database could not be written ("" if it was or there is none)
   */
  std::string reset();
  /**
   * @brief Replaces the map by the one in `path` and starts a new session on it. A writable
   * ".db" (not `read_only`) becomes the session's database: mapping continues into it, and the
   * database open until now is no longer written. A read-only load keeps no database.
   * @param stamp when the new session starts (s)
   * @throws std::runtime_error naming the problem (the map in memory and the database are kept)
   */
  SessionLoad load(const std::string& path, bool read_only, double stamp);
  /**
   * @brief Saves the whole map in memory, with every picture of its places, to `path` (".db"
   * or ".json", saveMapFile). The open database and files loaded read-only are not replaced.
   * @throws std::runtime_error naming the problem
   */
  void save(const std::string& path) const;
  /**
   * @brief Back to mapping after localisation: a database opened read-only for localisation is
   * opened for writing; a new session starts (no edge from the place mapped last).
   * @param stamp when the new session starts (s)
   * @return a problem recording the session start ("" if none; mapping goes on regardless)
   * @throws std::runtime_error if the database cannot be opened for writing (nothing changes)
   */
  std::string startMapping(double stamp);
  /**
   * @brief Brings the map database `path` (another robot's) into this map as new sessions
   * (mergeMaps of core/merge.h) and writes the result to the database in one transaction; then
   * mapping goes on in a new session of this robot (no edge from the place mapped last).
   * @param robot the robot of the merged sessions ("" = those `path` records, else its stem)
   * @param stamp when the new session starts (s)
   * @throws std::runtime_error naming the problem (a missing, foreign, corrupt or locked file,
   * a JSON map, this map's own database, a read-only session, images of another size, a failed
   * write): the map in memory and the database are unchanged then
   */
  MergeReport merge(const std::string& path, const std::string& robot, double stamp,
                    const MergeProgress& progress = {});
  /// Whether `path` is the open database's file.
  bool isDatabase(const std::string& path) const;

  /**
   * @brief The picture of a frame (JPEG): kept in memory or stored in the database; nullopt if
   * neither has one.
   * @throws std::runtime_error if the database cannot be read
   */
  std::optional<std::vector<unsigned char>> thumbnail(FrameIndex frame) const;

  /**
   * @brief Stores whatever the database lacks (one last catch-up) and closes it; afterwards the
   * session has no database. Idempotent.
   */
  SessionClose close();

private:
  /// Applies database_max_mb to store_.
  void limitDatabase();
  /// A new mapping session in the pipeline, recorded in a writable database with `stamp`.
  /// @throws std::runtime_error if the database cannot record it
  void beginSession(std::optional<double> stamp);
  /// Keeps a picture if its frame is a kept member, and drops those of frames no longer kept.
  void keepThumbnail(FrameIndex frame, std::vector<unsigned char> thumbnail);
  /// commitFrame (catchUp after a failed write) with the frame's picture.
  void persist(const FrameResult& result, std::vector<unsigned char> thumbnail, SessionFrame& out);
  /// The database is up to date again.
  void markStored();

  SessionOptions options_;
  Pipeline pipeline_;
  std::unique_ptr<MapStore> store_;  ///< null: memory only
  StoreHealth health_;
  /// Pictures of kept members that the open database does not hold: all of them without a
  /// database or with a map loaded read-only, those not stored yet while writes fail.
  Thumbnails thumbnails_;
  bool continued_ = false;
  std::string robot_;
  std::string source_;
  bool source_read_only_ = false;
  bool mode_read_only_ = false;               ///< store_ is read-only for localisation, not because of read_only
  std::vector<std::string> read_only_files_;  ///< every file opened read-only: save() never replaces them
};

/**
 * @brief Restores `pipeline` from a map database (".db"). On any failure it throws and the
 * pipeline is left as it was. A ".json" map holds no features and is refused for loading with
 * that reason.
 * @param read_only open with SQLITE_OPEN_READONLY; the file is closed before returning
 * @return the open store, to commit the next frames to (continuing the map), or nullptr when
 * `read_only`
 * @throws std::runtime_error naming the file and the problem (see MapStore::MapStore)
 */
std::unique_ptr<MapStore> loadMapFile(const std::string& path, bool read_only, Pipeline& pipeline);

/**
 * @brief Restores `pipeline` from the map of an open store (MapStore::load, then
 * Pipeline::restore). On any failure it throws and the pipeline is left as it was.
 * @throws std::runtime_error naming the file and what is wrong with its content
 */
void restoreFrom(const MapStore& store, Pipeline& pipeline);

/// The default robot name of a database: its file name without folder and extension.
std::string robotNameOf(const std::string& database);

}  // namespace omni_topo_slam
