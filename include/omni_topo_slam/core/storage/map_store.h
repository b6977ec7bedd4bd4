/**
 * @file map_store.h
 * @brief The persistent map: an SQLite database (WAL) holding places, frames, edges, sessions and
 * the features of every kept member, so a loaded map matches new frames without the images.
 *
 * Crash safety: each processed frame is one transaction (commitFrame), committed before the
 * frame's event is published; a killed process loses at most the frame in flight.
 *
 * One writer: a store opened for writing holds the database exclusively (SQLite
 * locking_mode=EXCLUSIVE) until it is closed; any other open of the same file, for writing or
 * reading, in this or another process, is refused as "locked". A cleanly closed database is a single
 * self-contained file (its write-ahead log is folded back and removed on close), so read-only
 * opens of it create no side files and never write.
 */
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "omni_topo_slam/core/map_state.h"
#include "omni_topo_slam/core/params.h"

struct sqlite3;

namespace omni_topo_slam
{
namespace storage
{
class Statements;
}  // namespace storage

/** @brief One mapping session as recorded in the database. */
struct SessionRecord
{
  int id = 0;                           ///< the map's session number (PlaceGraph::session())
  std::optional<double> started_stamp;  ///< s; absent when unknown (a map saved from memory)
  std::string robot;                    ///< the robot that mapped it; "" when unknown
};

/**
 * @brief What a database holds: the map's state (Pipeline::restore takes it; its `session` is
 * the last recorded session) and the sessions with their start stamps.
 */
struct StoredMap : MapState
{
  std::vector<SessionRecord> sessions;  ///< by id
};

/** @brief JPEG pictures of frames, by frame index (the representatives' thumbnails). */
using Thumbnails = std::map<FrameIndex, std::vector<unsigned char>>;

/** @brief An open map database. Not thread-safe: one thread uses a store at a time. */
class MapStore
{
public:
  /// Current schema version (PRAGMA user_version and meta 'schema_version').
  static constexpr int kSchemaVersion = 1;
  /// PRAGMA application_id of every map database: "OTSM" in ASCII.
  static constexpr std::int32_t kApplicationId = 0x4F54534D;

  /**
   * @brief Opens `path`, creating it (and the schema) if it does not exist and !read_only.
   *
   * Read-only opens use SQLITE_OPEN_READONLY and never write. Nothing is written to an existing
   * file before it has been recognised as a map database of this schema version.
   * @throws std::runtime_error naming the file and the problem: empty path, a directory, a
   * missing file (read-only) or folder, not an SQLite file, a truncated file, a database of
   * another application or schema version, locked by another process.
   */
  MapStore(const std::string& path, bool read_only, const MatchParams& match_params);
  /// Closes the database (see close()); errors are logged, not thrown.
  ~MapStore();
  MapStore(const MapStore&) = delete;
  MapStore& operator=(const MapStore&) = delete;

  /** @brief The file this store was opened on. */
  const std::string& path() const { return path_; }
  /** @brief Whether the store was opened read-only. */
  bool readOnly() const { return read_only_; }
  /** @brief True if the database holds no frame yet. */
  bool empty() const;

  /**
   * @brief Reads the whole map in one read transaction; its features are indexed with the
   * store's match parameters.
   * @throws std::runtime_error on unreadable or inconsistent content (naming what is wrong).
   */
  StoredMap load() const;

  /**
   * @brief Records one processed frame and every change it made to the map, in one transaction:
   * the frame row, the places it changed (representative, N_R, pose, label, kept members and
   * their similarities), the edges of its place, the features of kept members not stored yet,
   * and the removal of the features the frame released. The change's robot is recorded with its
   * session if the session names none yet.
   * @param change what the frame changed (Pipeline::changeOf right after the frame)
   * @param thumbnail a JPEG picture of the frame, stored if the frame is a kept member (every
   * representative is); a released member's thumbnail goes with its features
   * @param earlier pictures of earlier frames the database lacks: those of the change's kept
   * members are stored (a withdrawn loop closure's frames that now represent places of their own)
   * @throws std::invalid_argument if `change` lacks the features of a kept member not stored yet
   * @throws std::runtime_error if the database cannot be written (nothing of the frame is kept),
   * or holds the frame already
   */
  void commitFrame(const FrameChange& change, const std::vector<unsigned char>* thumbnail = nullptr,
                   const Thumbnails* earlier = nullptr);

  /**
   * @brief Brings the database up to the map's state after writes failed (a full disk, a
   * file size limit, an I/O error), in one transaction: the frames missing at the end, every
   * place (with its kept members, similarities and any features not stored yet), every edge and
   * the sessions; features no place keeps any more are removed. Frames written here have NULL
   * per-frame counts, like those of writeAll. If the stored frames are not the first frames of the
   * state's map (the map was reset or replaced since), the content is replaced (writeAll).
   * Writes O(places + kept members), not O(frames): meant for the first write after a failure.
   * @param thumbnails pictures of frames the database lacks (those of kept members are stored)
   * @throws std::runtime_error if the database cannot be written (it keeps its previous content)
   */
  void catchUp(const MapState& state, const Thumbnails* thumbnails = nullptr);

  /**
   * @brief Bounds the database file to about `bytes` (SQLite max_page_count; 0 = no bound
   * but SQLite's own). Writes that would grow it further fail as "the disk is full", exactly like
   * a full disk. A bound below the current size stops any growth. Not stored in the file.
   */
  void setSizeLimit(std::int64_t bytes);

  /**
   * @brief Replaces the whole content by the map's state (one transaction). Per-frame counts
   * (regions, features, matches) are not part of the state and are stored as NULL. Session
   * rows up to the state's session are kept (missing ones added without a stamp); an
   * empty map clears them. Stored thumbnails of frames still kept stay; `thumbnails` adds those
   * of kept members the database lacks.
   * @param sessions when given, the session rows become exactly these (stamps and robots), in
   * the same transaction (a merge of maps writes its result so: all or nothing)
   */
  void writeAll(const MapState& state, const Thumbnails* thumbnails = nullptr,
                const std::vector<SessionRecord>* sessions = nullptr);

  /**
   * @brief The stored thumbnail of `frame` (JPEG bytes), or nullopt: not a kept member, no picture
   * was given for it, or a file written before thumbnails existed.
   */
  std::optional<std::vector<unsigned char>> thumbnail(FrameIndex frame) const;

  /** @brief Every stored thumbnail. */
  Thumbnails thumbnails() const;

  /** @brief The recorded sessions, by id (what load() returns with the map). */
  std::vector<SessionRecord> sessions() const;

  /**
   * @brief Records that mapping session `session` (the map's session after
   * Pipeline::startSession()) started at `stamp` (s). commitFrame records a session it has not
   * seen with the stamp of its first frame, so calling this is needed only for a better stamp.
   */
  void startSession(int session, double stamp);

  /**
   * @brief Records which robot mapped session `session` ("" = unknown), adding the session's
   * row (without a stamp) if it has none yet.
   */
  void setSessionRobot(int session, const std::string& robot);

  /**
   * @brief Stores a place's label (after Pipeline::setLabel), "" to clear it.
   * @throws std::runtime_error if the database holds no such place.
   */
  void setLabel(PlaceId place, const std::string& label);

  /**
   * @brief Folds the write-ahead log into the database file, removes it and closes the
   * database; the store is unusable afterwards. Idempotent.
   * @throws std::runtime_error if the log cannot be folded back (the data stay safe in it).
   */
  void close();

private:
  void open(bool& fresh);
  void checkHeader(bool& fresh);
  void checkIdentity(bool& has_schema);
  void createSchema();
  void requireWritable(const char* operation) const;
  void exec(const std::string& sql) const;
  /// A frame row; `counts` null: the per-frame counts are NULL.
  void writeFrame(const FrameRecord& record, std::int64_t position, const FrameCounts* counts);
  /// A place row with its kept members and similarities, and the features (and given thumbnails)
  /// of its kept members the database lacks.
  void writePlace(const PlaceRecord& record, const std::vector<FrameIndex>& kept, const MemberSimilarities& sims,
                  const FeatureMap& features, const Thumbnails* thumbnails);
  /// writePlace for every place of `state`.
  void writePlaces(const MapState& state, const Thumbnails* thumbnails);
  void writeThumbnail(FrameIndex frame, const std::vector<unsigned char>& jpeg);
  /// Removes the features and the thumbnail of a frame no place keeps any more.
  void releaseFrame(FrameIndex frame);
  /// Records the id the next new place gets (meta 'next_place_id').
  void writeNextPlaceId(PlaceId id);
  void writeEdge(PlaceId a, PlaceId b, int traversals);
  void writeFeatures(FrameIndex frame, const FeatureSet& features);
  void ensureSession(int session, std::optional<double> stamp);
  std::vector<SessionRecord> readSessions() const;
  /// writeAll's content, inside the caller's transaction.
  void replaceContent(const MapState& state, const Thumbnails* thumbnails);

  std::string path_;
  bool read_only_;
  MatchParams match_params_;
  sqlite3* db_ = nullptr;
  std::unique_ptr<storage::Statements> statements_;
  std::int64_t default_max_pages_ = 0;  ///< SQLite's max_page_count before setSizeLimit (0: not read yet)
  bool has_thumbnails_ = false;         ///< the file has the thumbnails table (always, once opened for writing)
  bool has_robots_ = false;             ///< the file's sessions have the robot column (always, once opened for writing)
};

/**
 * @brief Saves a map to ".db" (a complete database) or ".json" (interchange, no features) by
 * extension, writing a temporary file beside `path` and renaming it over `path`: an existing
 * file is never truncated or damaged by a failed save.
 * @param state the map (Pipeline::state())
 * @param thumbnails the pictures of kept members to store in a ".db" (a JSON has none)
 * @throws std::runtime_error naming the problem (another extension, a missing or unwritable
 * folder, a target database that is open for writing, a failed write).
 */
void saveMapFile(const MapState& state, const std::string& path, const Thumbnails* thumbnails = nullptr);

/** @brief Whether `path` names a map JSON (extension ".json", any case): it holds no features. */
bool isMapJson(const std::string& path);

}  // namespace omni_topo_slam
