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

#include "omni_topo_slam/core/pipeline.h"

struct sqlite3;

namespace omni_topo_slam
{
/** @brief One mapping session as recorded in the database. */
struct SessionRecord
{
  int id = 0;                           ///< the map's session number (TopologicalMap::session())
  std::optional<double> started_stamp;  ///< s; absent when unknown (a map saved from memory)
};

/** @brief Everything needed to restore a Pipeline (see Pipeline::restore). */
struct StoredMap
{
  MapSnapshot snapshot;
  std::map<PlaceId, std::vector<FrameIndex>> kept;
  std::map<PlaceId, std::map<std::pair<FrameIndex, FrameIndex>, double>> sims;
  std::map<FrameIndex, std::shared_ptr<const IndexedFeatures>> features;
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
   * @brief Reads the whole map in one read transaction.
   * @throws std::runtime_error on unreadable or inconsistent content (naming what is wrong).
   */
  StoredMap load() const;

  /**
   * @brief Loads the whole map, then restores `pipeline` from it. On any failure it throws and
   * the pipeline is left as it was.
   */
  void loadInto(Pipeline& pipeline) const;

  /**
   * @brief Records one processed frame and every change it made to the map, in one transaction:
   * the frame row, the place it was assigned to (representative, N_R, pose, label, kept members
   * and their similarities), the edges of that place, the features of kept members not stored
   * yet, and the removal of the features the frame released. A rejected frame (`!accepted`)
   * changed nothing and writes nothing.
   * @param result what pipeline.process() returned for the pipeline's last frame
   * @param thumbnail a JPEG picture of the frame, stored if the frame is a kept member (every
   * representative is); a released member's thumbnail goes with its features
   * @throws std::invalid_argument if `result` is not the pipeline's last frame
   * @throws std::runtime_error if the database cannot be written (nothing of the frame is kept)
   */
  void commitFrame(const FrameResult& result, const Pipeline& pipeline,
                   const std::vector<unsigned char>* thumbnail = nullptr);

  /**
   * @brief Brings the database up to the pipeline's map after writes failed (a full disk, a
   * file size limit, an I/O error), in one transaction: the frames missing at the end, every
   * place (with its kept members, similarities and any features not stored yet), every edge and
   * the sessions; features no place keeps any more are removed. Frames written here have NULL
   * per-frame counts, like those of writeAll. If the stored frames are not the first frames of the
   * pipeline's map (the map was reset or replaced since), the content is replaced (writeAll).
   * Costs O(places + kept members), not O(frames): meant for the first write after a failure.
   * @param thumbnails pictures of frames the database lacks (those of kept members are stored)
   * @throws std::runtime_error if the database cannot be written (it keeps its previous content)
   */
  void catchUp(const Pipeline& pipeline, const Thumbnails* thumbnails = nullptr);

  /**
   * @brief Bounds the database file to about `bytes` (SQLite max_page_count; 0 = no bound
   * but SQLite's own). Writes that would grow it further fail as "the disk is full", exactly like
   * a full disk. A bound below the current size stops any growth. Not stored in the file.
   */
  void setSizeLimit(std::int64_t bytes);

  /**
   * @brief Replaces the whole content by the pipeline's map (one transaction). Per-frame counts
   * (regions, features, matches) are not known to the pipeline and are stored as NULL. Session
   * rows up to the map's current session are kept (missing ones added without a stamp); an
   * empty map clears them. Stored thumbnails of frames still kept stay; `thumbnails` adds those
   * of kept members the database lacks.
   */
  void writeAll(const Pipeline& pipeline, const Thumbnails* thumbnails = nullptr);

  /**
   * @brief The stored thumbnail of `frame` (JPEG bytes), or nullopt: not a kept member, no picture
   * was given for it, or a file written before thumbnails existed.
   */
  std::optional<std::vector<unsigned char>> thumbnail(FrameIndex frame) const;

  /** @brief Every stored thumbnail. */
  Thumbnails thumbnails() const;

  /**
   * @brief Records that mapping session `session` (pipeline.map().session() after
   * pipeline.startSession()) started at `stamp` (s). commitFrame records a session it has not
   * seen with the stamp of its first frame, so calling this is needed only for a better stamp.
   */
  void startSession(int session, double stamp);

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
  struct Statements;

  void open(bool& fresh);
  void checkHeader(bool& fresh);
  void checkIdentity(bool& has_schema);
  void createSchema();
  void requireWritable(const char* operation) const;
  void exec(const std::string& sql) const;
  void writeFrame(const FrameRecord& record, std::int64_t position, const FrameResult* result);
  void writePlace(const Pipeline& pipeline, PlaceId id, const Thumbnails* thumbnails);
  void writeThumbnail(FrameIndex frame, const std::vector<unsigned char>& jpeg);
  /// Removes the features and the thumbnail of a frame no place keeps any more.
  void releaseFrame(FrameIndex frame);
  /// Records the id the next new place gets (meta 'next_place_id').
  void writeNextPlaceId(PlaceId id);
  void writeEdge(PlaceId a, PlaceId b, int traversals);
  void writeFeatures(FrameIndex frame, const FeatureSet& features);
  void ensureSession(int session, std::optional<double> stamp);
  /// writeAll's content, inside the caller's transaction.
  void replaceContent(const Pipeline& pipeline, const Thumbnails* thumbnails);
  StoredMap read(const MatchParams& match_params) const;

  std::string path_;
  bool read_only_;
  MatchParams match_params_;
  sqlite3* db_ = nullptr;
  std::unique_ptr<Statements> statements_;
  std::int64_t default_max_pages_ = 0;  ///< SQLite's max_page_count before setSizeLimit (0: not read yet)
  bool has_thumbnails_ = false;  ///< the file has the thumbnails table (always, once opened for writing)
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
 * @brief Saves the pipeline's map to ".db" (a complete database) or ".json" (interchange, no
 * features) by extension, writing a temporary file beside `path` and renaming it over `path`:
 * an existing file is never truncated or damaged by a failed save.
 * @param thumbnails the pictures of kept members to store in a ".db" (a JSON has none)
 * @throws std::runtime_error naming the problem (another extension, a missing or unwritable
 * folder, a target database that is open for writing, a failed write).
 */
void saveMapFile(const Pipeline& pipeline, const std::string& path, const Thumbnails* thumbnails = nullptr);

}  // namespace omni_topo_slam
