/*
 * The map database (SQLite, schema version 1).
 *
 * Schema
 * ------
 *   PRAGMA application_id = 0x4F54534D ("OTSM"), PRAGMA user_version = 1 (the schema version).
 *
 *   meta(key TEXT PRIMARY KEY, value TEXT)
 *       'application' = 'omni_topo_slam/map', 'schema_version' = '1', and 'next_place_id' (the id
 *       the next new place gets: ids of places absorbed into others are not reused; absent in
 *       older files, where it is one more than the largest stored id).
 *   sessions(id INTEGER PRIMARY KEY, started_stamp REAL, robot TEXT)
 *       one row per mapping session (the map's session number); the stamp (s) is NULL when
 *       unknown (a map saved from memory), the robot (the name of the robot that mapped it, see
 *       MapSession and mergeMaps) NULL when unknown. `robot` was added after version 1 without a
 *       new version number, as `thumbnails` was: a writer adds the column to older files
 *       (ALTER TABLE), readers of files without it know no robot, and builds that predate it
 *       ignore it.
 *   places(id INTEGER PRIMARY KEY, representative, min_similarity, label, session,
 *          has_pose, x, y, yaw)
 *       one row per place: R (a frame index), N_R, the user label ('' if none), the session that
 *       created it, and R's pose (has_pose = 0: x, y, yaw are NULL). Members are not stored
 *       twice: they are the frames whose `place` is the id.
 *   frames(frame INTEGER PRIMARY KEY, position, stamp, place, has_pose, x, y, yaw, similarity,
 *          new_place, loop_closure, low_confidence, base_frame, num_compared, num_regions,
 *          num_features, num_tentative, num_inliers)
 *       one row per processed frame; `position` is its rank in processing order (the order the
 *       map saw the frames in). The counts come from the pipeline's FrameResult and are NULL for
 *       frames written by a whole rewrite (writeAll), which does not know them.
 *   edges(a, b, traversals, PRIMARY KEY(a, b)), a < b
 *   kept(place, position, frame, PRIMARY KEY(place, position))
 *       the members of each place whose features are kept for representative updates, in the
 *       map's order; always includes R.
 *   sims(place, a, b, c, PRIMARY KEY(place, a, b)), a < b
 *       C(a, b) among the kept members of a place.
 *   features(frame INTEGER PRIMARY KEY, width, height, count, keypoints BLOB, regions BLOB,
 *            descriptor_bytes, descriptors BLOB)
 *       the features of every kept member. All BLOBs are little-endian arrays of `count`
 *       entries: keypoints 3 float32 (x, y, size; angle, response and octave are not stored:
 *       matching uses positions only), regions int32, descriptors 128 values each of
 *       `descriptor_bytes` bytes: 1 = uint8 (SIFT from OpenCV: integers in 0..255, stored
 *       losslessly in a quarter of the space), 4 = float32 (any other descriptor, verbatim).
 *   thumbnails(frame INTEGER PRIMARY KEY, jpeg BLOB)
 *       a JPEG picture of kept members (so of every representative) for people to look at: the
 *       node's ~get_place_image. Only frames that have features have a thumbnail, and only those
 *       the writer was given pictures of. Added after version 1 without a new version number: a
 *       writer creates the table in older files, readers of files without it find no thumbnail,
 *       and builds that predate it ignore it.
 *
 * Durability and locking
 * ----------------------
 *   journal_mode = WAL with synchronous = NORMAL: a committed transaction survives the process
 *   being killed (the log is in the OS cache and is replayed on the next open); only a power
 *   loss can lose the last few commits. Each frame is one transaction (commitFrame).
 *   A writer sets locking_mode = EXCLUSIVE before its first access: it holds the file
 *   exclusively until closed, so a second writer (or a reader) is refused with "locked" after a
 *   short busy timeout instead of interleaving with it. close() switches the journal back to
 *   DELETE, which folds the log into the file and removes it: a closed map is one file, and a
 *   read-only open (SQLITE_OPEN_READONLY) of it creates no side file and never writes.
 *   Before anything is written to an existing file its header is checked through SQLite's own
 *   file handle (magic, size, application id, schema version), so foreign, truncated or newer
 *   files are refused untouched.
 */
#include "omni_topo_slam/core/storage/map_store.h"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <set>
#include <stdexcept>
#include <tuple>

#include <sys/stat.h>
#include <unistd.h>

#include "feature_blobs.h"
#include "files.h"
#include "omni_topo_slam/core/log.h"
#include "sqlite.h"

namespace omni_topo_slam
{
using storage::fail;
using storage::failSqlite;
using storage::inconsistent;
using storage::narrowed;
using storage::Query;
using storage::SqliteError;
using storage::Transaction;

namespace
{
constexpr const char* kApplicationName = "omni_topo_slam/map";
/// How long an open waits for a lock held by another connection before giving up (ms).
constexpr int kBusyTimeoutMs = 250;
/// The largest image side a Pipeline accepts (Pipeline::checkImage): features stored for a larger
/// image cannot come from this pipeline, and their size would overflow an int area.
constexpr std::int64_t kMaxImageSide = 16384;
/// Columns of a frame row that only commitFrame knows (base_frame .. num_inliers).
constexpr int kFrameCountColumns = 6;

// The SQLite file header (https://www.sqlite.org/fileformat.html), all integers big-endian.
constexpr std::size_t kHeaderSize = 100;
constexpr char kHeaderMagic[] = "SQLite format 3";  // 16 bytes with the terminating NUL
constexpr std::size_t kPageSizeOffset = 16;
constexpr std::size_t kChangeCounterOffset = 24;
constexpr std::size_t kPageCountOffset = 28;
constexpr std::size_t kUserVersionOffset = 60;
constexpr std::size_t kApplicationIdOffset = 68;
constexpr std::size_t kValidForOffset = 92;
/// A stored page size of 1 means 65536.
constexpr std::uint32_t kMaxPageSize = 65536;

constexpr const char* kSchema = R"sql(
CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL) WITHOUT ROWID;
CREATE TABLE sessions(id INTEGER PRIMARY KEY, started_stamp REAL);
CREATE TABLE places(
  id INTEGER PRIMARY KEY, representative INTEGER NOT NULL, min_similarity REAL NOT NULL,
  label TEXT NOT NULL, session INTEGER NOT NULL,
  has_pose INTEGER NOT NULL, x REAL, y REAL, yaw REAL);
CREATE TABLE frames(
  frame INTEGER PRIMARY KEY, position INTEGER NOT NULL, stamp REAL NOT NULL, place INTEGER NOT NULL,
  has_pose INTEGER NOT NULL, x REAL, y REAL, yaw REAL, similarity REAL NOT NULL,
  new_place INTEGER NOT NULL, loop_closure INTEGER NOT NULL, low_confidence INTEGER NOT NULL,
  base_frame INTEGER, num_compared INTEGER, num_regions INTEGER, num_features INTEGER,
  num_tentative INTEGER, num_inliers INTEGER);
CREATE TABLE edges(
  a INTEGER NOT NULL, b INTEGER NOT NULL, traversals INTEGER NOT NULL,
  PRIMARY KEY(a, b), CHECK(a < b)) WITHOUT ROWID;
CREATE TABLE kept(
  place INTEGER NOT NULL, position INTEGER NOT NULL, frame INTEGER NOT NULL,
  PRIMARY KEY(place, position)) WITHOUT ROWID;
CREATE TABLE sims(
  place INTEGER NOT NULL, a INTEGER NOT NULL, b INTEGER NOT NULL, c REAL NOT NULL,
  PRIMARY KEY(place, a, b), CHECK(a < b)) WITHOUT ROWID;
CREATE TABLE features(
  frame INTEGER PRIMARY KEY, width INTEGER NOT NULL, height INTEGER NOT NULL, count INTEGER NOT NULL,
  keypoints BLOB NOT NULL, regions BLOB NOT NULL, descriptor_bytes INTEGER NOT NULL,
  descriptors BLOB NOT NULL);
)sql";

constexpr const char* kThumbnailSchema =
    "CREATE TABLE IF NOT EXISTS thumbnails(frame INTEGER PRIMARY KEY, jpeg BLOB NOT NULL)";
constexpr const char* kHasThumbnailTable =
    "SELECT EXISTS(SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'thumbnails')";
constexpr const char* kHasThumbnail = "SELECT EXISTS(SELECT 1 FROM thumbnails WHERE frame = ?)";
constexpr const char* kUpsertThumbnail = "INSERT OR REPLACE INTO thumbnails(frame, jpeg) VALUES(?, ?)";
constexpr const char* kDeleteThumbnail = "DELETE FROM thumbnails WHERE frame = ?";
constexpr const char* kDeleteUnkeptThumbnails =
    "DELETE FROM thumbnails WHERE frame NOT IN (SELECT frame FROM features)";
constexpr const char* kSelectThumbnail = "SELECT jpeg FROM thumbnails WHERE frame = ?";
constexpr const char* kSelectThumbnails = "SELECT frame, jpeg FROM thumbnails ORDER BY frame";
constexpr const char* kHasRobotColumn =
    "SELECT EXISTS(SELECT 1 FROM pragma_table_info('sessions') WHERE name = 'robot')";
constexpr const char* kAddRobotColumn = "ALTER TABLE sessions ADD COLUMN robot TEXT";
constexpr const char* kUpsertSessionRobot =
    "INSERT INTO sessions(id, started_stamp, robot) VALUES(?, NULL, ?) "
    "ON CONFLICT(id) DO UPDATE SET robot = excluded.robot";
constexpr const char* kInsertSessionRecord = "INSERT INTO sessions(id, started_stamp, robot) VALUES(?, ?, ?)";
constexpr const char* kSelectSessionsWithRobot = "SELECT id, started_stamp, robot FROM sessions ORDER BY id";
constexpr const char* kInsertMeta = "INSERT INTO meta(key, value) VALUES(?, ?)";
constexpr const char* kSelectMeta = "SELECT value FROM meta WHERE key = ?";
constexpr const char* kUpsertMeta =
    "INSERT INTO meta(key, value) VALUES(?, ?) ON CONFLICT(key) DO UPDATE SET value = excluded.value";
constexpr const char* kNextPlaceIdKey = "next_place_id";
constexpr const char* kMovePlaceFrames = "UPDATE frames SET place = ?, similarity = MIN(similarity, ?) WHERE place = ?";
constexpr const char* kDeletePlaceRow = "DELETE FROM places WHERE id = ?";
constexpr const char* kDeletePlaceEdges = "DELETE FROM edges WHERE a = ? OR b = ?";
constexpr const char* kDeleteEdges = "DELETE FROM edges";
constexpr const char* kMoveFrame =
    "UPDATE frames SET place = ?, similarity = ?, new_place = ?, loop_closure = ? WHERE frame = ?";
constexpr const char* kSelectFramePlaces = "SELECT frame, place FROM frames ORDER BY position";
constexpr const char* kInsertFrame =
    "INSERT INTO frames(frame, position, stamp, place, has_pose, x, y, yaw, similarity, new_place, "
    "loop_closure, low_confidence, base_frame, num_compared, num_regions, num_features, num_tentative, "
    "num_inliers) VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)";
constexpr const char* kUpsertPlace =
    "INSERT INTO places(id, representative, min_similarity, label, session, has_pose, x, y, yaw) "
    "VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?) ON CONFLICT(id) DO UPDATE SET "
    "representative = excluded.representative, min_similarity = excluded.min_similarity, "
    "label = excluded.label, session = excluded.session, has_pose = excluded.has_pose, "
    "x = excluded.x, y = excluded.y, yaw = excluded.yaw";
constexpr const char* kUpdateLabel = "UPDATE places SET label = ? WHERE id = ?";
constexpr const char* kDeleteKept = "DELETE FROM kept WHERE place = ?";
constexpr const char* kInsertKept = "INSERT INTO kept(place, position, frame) VALUES(?, ?, ?)";
constexpr const char* kDeleteSims = "DELETE FROM sims WHERE place = ?";
constexpr const char* kInsertSim = "INSERT INTO sims(place, a, b, c) VALUES(?, ?, ?, ?)";
constexpr const char* kUpsertEdge =
    "INSERT INTO edges(a, b, traversals) VALUES(?, ?, ?) "
    "ON CONFLICT(a, b) DO UPDATE SET traversals = excluded.traversals";
constexpr const char* kHasFeatures = "SELECT EXISTS(SELECT 1 FROM features WHERE frame = ?)";
constexpr const char* kInsertFeatures =
    "INSERT INTO features(frame, width, height, count, keypoints, regions, descriptor_bytes, descriptors) "
    "VALUES(?, ?, ?, ?, ?, ?, ?, ?)";
constexpr const char* kDeleteFeatures = "DELETE FROM features WHERE frame = ?";
constexpr const char* kEnsureSession = "INSERT OR IGNORE INTO sessions(id, started_stamp) VALUES(?, ?)";
constexpr const char* kEnsureSessionRobot =
    "INSERT INTO sessions(id, started_stamp, robot) VALUES(?, ?, ?) "
    "ON CONFLICT(id) DO UPDATE SET robot = COALESCE(sessions.robot, excluded.robot), "
    "started_stamp = COALESCE(sessions.started_stamp, excluded.started_stamp)";
constexpr const char* kUpsertSession =
    "INSERT INTO sessions(id, started_stamp) VALUES(?, ?) "
    "ON CONFLICT(id) DO UPDATE SET started_stamp = excluded.started_stamp";
constexpr const char* kDeleteLaterSessions = "DELETE FROM sessions WHERE id > ?";
constexpr const char* kHasFrames = "SELECT EXISTS(SELECT 1 FROM frames)";
constexpr const char* kLastFrame = "SELECT position, frame FROM frames ORDER BY position DESC LIMIT 1";
constexpr const char* kSelectFeatureFrames = "SELECT frame FROM features";
constexpr const char* kSelectSessions = "SELECT id, started_stamp FROM sessions ORDER BY id";
constexpr const char* kSelectPlaces =
    "SELECT id, representative, min_similarity, label, session, has_pose, x, y, yaw FROM places ORDER BY id";
constexpr const char* kSelectFrames =
    "SELECT frame, stamp, place, has_pose, x, y, yaw, similarity, new_place, loop_closure, low_confidence "
    "FROM frames ORDER BY position";
constexpr const char* kSelectEdges = "SELECT a, b, traversals FROM edges ORDER BY a, b";
constexpr const char* kSelectKept = "SELECT place, frame FROM kept ORDER BY place, position";
constexpr const char* kSelectSims = "SELECT place, a, b, c FROM sims";
constexpr const char* kSelectFeatures =
    "SELECT frame, width, height, count, keypoints, regions, descriptor_bytes, descriptors FROM features";

std::uint32_t bigEndian32(const unsigned char* p)
{
  return (std::uint32_t{ p[0] } << 24) | (std::uint32_t{ p[1] } << 16) | (std::uint32_t{ p[2] } << 8) | p[3];
}
}  // namespace

MapStore::MapStore(const std::string& path, bool read_only, const MatchParams& match_params)
  : path_(path), read_only_(read_only), match_params_(match_params)
{
  if (path_.empty())
    throw std::runtime_error("map database: the path is empty");
  struct stat st
  {};
  const bool existed = ::stat(path_.c_str(), &st) == 0;
  if (existed && S_ISDIR(st.st_mode))
    fail(path_, "it is a directory, not a file");
  if (existed && !S_ISREG(st.st_mode))
    fail(path_, "it is not a regular file");
  if (!existed)
  {
    if (errno != ENOENT)
      fail(path_, concat("cannot access it: ", std::strerror(errno)));
    if (read_only_)
      fail(path_, "it does not exist");
    storage::requireFolder(path_, "map database");
    if (::access(storage::parentFolder(path_).c_str(), W_OK) != 0)
      fail(path_, concat("it cannot be created: the folder '", storage::parentFolder(path_), "' is not writable"));
  }
  bool fresh = false;
  try
  {
    open(fresh);
  }
  catch (...)
  {
    statements_.reset();
    sqlite3_close(db_);  // nothing was written to a refused file: no checkpoint, no journal switch
    db_ = nullptr;
    if (!existed && fresh)
      storage::removeDatabaseFiles(path_);  // a half-made file of our own
    throw;
  }
}

MapStore::~MapStore()
{
  try
  {
    close();
  }
  catch (const std::exception& e)
  {
    log(LogLevel::Warn, e.what());
  }
}

void MapStore::open(bool& fresh)
{
  const int flags = read_only_ ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
  const int rc = sqlite3_open_v2(path_.c_str(), &db_, flags, nullptr);
  if (rc != SQLITE_OK)
    failSqlite(path_, rc, db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc), "cannot open");
  sqlite3_extended_result_codes(db_, 1);
  sqlite3_busy_timeout(db_, kBusyTimeoutMs);
  statements_ = std::make_unique<storage::Statements>(db_, path_);

  checkHeader(fresh);
  if (read_only_)
  {
    // Normal locking: a read-only file handle cannot take the exclusive lock; reads are
    // transactions of their own, so a writer can still open the file after we are done.
    bool has_schema = false;
    checkIdentity(has_schema);
    if (!has_schema)
      fail(path_, "it holds no map (its creation was interrupted)");
    exec("PRAGMA query_only = ON");
    Query q = statements_->use(kHasThumbnailTable);
    has_thumbnails_ = q.step() && q.integer(0) != 0;
    Query r = statements_->use(kHasRobotColumn);
    has_robots_ = r.step() && r.integer(0) != 0;
    return;
  }

  // One writer: hold the file exclusively from the first access until close().
  exec("PRAGMA locking_mode = EXCLUSIVE");
  if (fresh)
  {
    // The identity goes into the file header before WAL mode, so even a creation interrupted
    // right after this point leaves a file recognisable as ours.
    exec(concat("PRAGMA application_id = ", kApplicationId));
    exec(concat("PRAGMA user_version = ", kSchemaVersion));
  }
  bool has_schema = false;
  if (!fresh)
    checkIdentity(has_schema);
  {
    Query q = statements_->use("PRAGMA journal_mode = WAL");
    if (!q.step() || q.text(0) != "wal")
      fail(path_, "cannot switch to write-ahead logging (journal_mode = WAL)");
  }
  exec("PRAGMA synchronous = NORMAL");
  // Takes the write lock now: a second writer is refused here, not at its first frame.
  Transaction tx(db_, path_, true);
  if (!has_schema)
    createSchema();
  exec(kThumbnailSchema);  // also into a file written before thumbnails existed
  has_thumbnails_ = true;
  bool has_robots = false;
  {
    Query q = statements_->use(kHasRobotColumn);
    has_robots = q.step() && q.integer(0) != 0;
  }
  if (!has_robots)
    exec(kAddRobotColumn);  // also into a file written before robots were recorded
  has_robots_ = true;
  tx.commit();
}

void MapStore::checkHeader(bool& fresh)
{
  sqlite3_file* file = nullptr;
  if (sqlite3_file_control(db_, "main", SQLITE_FCNTL_FILE_POINTER, &file) != SQLITE_OK || !file || !file->pMethods)
    fail(path_, "cannot read its header");
  sqlite3_int64 size = 0;
  if (file->pMethods->xFileSize(file, &size) != SQLITE_OK)
    fail(path_, "cannot read its size");
  if (size == 0)
  {
    if (read_only_)
      fail(path_, "it is empty: it holds no map");
    fresh = true;
    return;
  }
  // Read through SQLite's own handle: a second descriptor on the file would drop SQLite's
  // POSIX locks when closed.
  unsigned char header[kHeaderSize] = {};
  const int rc = file->pMethods->xRead(file, header, static_cast<int>(kHeaderSize), 0);
  if (rc != SQLITE_OK && rc != SQLITE_IOERR_SHORT_READ)
    fail(path_, "cannot read its header");
  if (size < static_cast<sqlite3_int64>(kHeaderSize) || std::memcmp(header, kHeaderMagic, sizeof(kHeaderMagic)) != 0)
    fail(path_, "it is not an SQLite database (not a map database)");

  const std::uint32_t application_id = bigEndian32(header + kApplicationIdOffset);
  if (application_id != static_cast<std::uint32_t>(kApplicationId))
    fail(path_, concat("it is an SQLite database but not an omni_topo_slam map (application id 0x", std::hex,
                       application_id, ", expected 0x", static_cast<std::uint32_t>(kApplicationId), ")"));
  const auto version = static_cast<std::int32_t>(bigEndian32(header + kUserVersionOffset));
  if (version != kSchemaVersion)
    fail(path_, concat("it was written by schema version ", version, "; this build reads version ", kSchemaVersion));

  // The page count in the header is valid when its "version valid for" matches the change
  // counter. A file shorter than that lost its tail, unless pages still wait in the log.
  std::uint32_t page_size = (std::uint32_t{ header[kPageSizeOffset] } << 8) | header[kPageSizeOffset + 1];
  if (page_size == 1)
    page_size = kMaxPageSize;
  const std::uint32_t pages = bigEndian32(header + kPageCountOffset);
  const bool count_valid =
      bigEndian32(header + kValidForOffset) == bigEndian32(header + kChangeCounterOffset) && pages > 0;
  struct stat wal
  {};
  const bool log_pending = ::stat((path_ + "-wal").c_str(), &wal) == 0 && wal.st_size > 0;
  const auto expected = static_cast<sqlite3_int64>(pages) * page_size;
  if (count_valid && !log_pending && size < expected)
    fail(path_, concat("it is truncated: its header describes ", pages, " pages of ", page_size, " bytes (", expected,
                       " bytes) but the file holds ", size, " bytes"));
}

void MapStore::checkIdentity(bool& has_schema)
{
  // The header check came first; these read through the log, which holds the latest state.
  std::int64_t application_id = 0;
  std::int64_t version = 0;
  {
    Query q = statements_->use("PRAGMA application_id");
    if (q.step())
      application_id = q.integer(0);
  }
  {
    Query q = statements_->use("PRAGMA user_version");
    if (q.step())
      version = q.integer(0);
  }
  if (static_cast<std::uint32_t>(application_id) != static_cast<std::uint32_t>(kApplicationId))
    fail(path_, concat("it is an SQLite database but not an omni_topo_slam map (application id 0x", std::hex,
                       static_cast<std::uint32_t>(application_id), ")"));
  if (version != kSchemaVersion)
    fail(path_, concat("it was written by schema version ", version, "; this build reads version ", kSchemaVersion));
  {
    Query q = statements_->use("SELECT EXISTS(SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'meta')");
    has_schema = q.step() && q.integer(0) != 0;
  }
  if (!has_schema)
    return;
  const auto metaValue = [this](const std::string& key) -> std::optional<std::string> {
    Query q = statements_->use(kSelectMeta);
    q.bind(key);
    if (!q.step())
      return std::nullopt;
    return q.text(0);
  };
  const auto application = metaValue("application");
  if (application != std::optional<std::string>(kApplicationName))
    fail(path_,
         concat("it is not an omni_topo_slam map (meta 'application' is '", application.value_or("<none>"), "')"));
  const auto schema = metaValue("schema_version");
  if (schema != std::optional<std::string>(std::to_string(kSchemaVersion)))
    fail(path_, concat("it was written by schema version ", schema.value_or("<none>"), "; this build reads version ",
                       kSchemaVersion));
}

void MapStore::createSchema()
{
  exec(kSchema);
  for (const auto& [key, value] :
       { std::pair<std::string, std::string>{ "application", kApplicationName },
         std::pair<std::string, std::string>{ "schema_version", std::to_string(kSchemaVersion) } })
  {
    Query q = statements_->use(kInsertMeta);
    q.bind(key).bind(value).run();
  }
}

void MapStore::close()
{
  if (!db_)
    return;
  std::string problem;
  if (!read_only_)
  {
    // Back to a rollback journal: folds the log into the file and removes it, so the closed map
    // is one self-contained file that read-only opens can read without side files.
    try
    {
      Query q = statements_->use("PRAGMA journal_mode = DELETE");
      if (!q.step() || q.text(0) != "delete")
        problem = "the write-ahead log could not be folded back (it stays beside the file, the data are safe)";
      else
        ::unlink((path_ + "-shm").c_str());  // left by a reader of a crashed writer's log; we hold the lock
    }
    catch (const std::exception& e)
    {
      problem = e.what();
    }
  }
  statements_.reset();
  const int rc = sqlite3_close(db_);
  if (rc != SQLITE_OK && problem.empty())
    problem = concat("cannot close: ", sqlite3_errmsg(db_));
  db_ = nullptr;
  if (!problem.empty())
    fail(path_, problem);
}

void MapStore::requireWritable(const char* operation) const
{
  if (!db_)
    fail(path_, concat(operation, ": the store is closed"));
  if (read_only_)
    fail(path_, concat(operation, ": it is open read-only"));
}

void MapStore::exec(const std::string& sql) const
{
  if (!db_)
    fail(path_, "the store is closed");
  storage::execSql(db_, path_, sql);
}

bool MapStore::empty() const
{
  if (!db_)
    fail(path_, "the store is closed");
  Query q = statements_->use(kHasFrames);
  return !(q.step() && q.integer(0) != 0);
}

// ---------------------------------------------------------------------------------------------
// Writing
// ---------------------------------------------------------------------------------------------
void MapStore::writeFrame(const FrameRecord& record, std::int64_t position, const FrameCounts* counts)
{
  Query q = statements_->use(kInsertFrame);
  q.bind(record.frame)
      .bind(position)
      .bind(record.stamp)
      .bind(record.node)
      .bind(record.pose)
      .bind(record.similarity)
      .bind(record.new_place)
      .bind(record.loop_closure)
      .bind(record.low_confidence);
  if (counts)
  {
    q.bind(counts->base_frame >= 0 ? std::optional<std::int64_t>(counts->base_frame) : std::nullopt)
        .bind(counts->num_compared)
        .bind(counts->num_regions)
        .bind(counts->num_features)
        .bind(counts->num_tentative)
        .bind(counts->num_inliers);
  }
  else
  {
    for (int i = 0; i < kFrameCountColumns; ++i)
      q.bindNull();
  }
  try
  {
    q.run();
  }
  catch (const SqliteError& e)
  {
    if (e.code() == SQLITE_CONSTRAINT_PRIMARYKEY)
      fail(path_, concat("frame ", record.frame, " is already stored (frame indices must be unique in a map)"));
    throw;
  }
}

void MapStore::writeFeatures(FrameIndex frame, const FeatureSet& features)
{
  const storage::EncodedFeatures encoded = storage::encodeFeatures(features);
  Query q = statements_->use(kInsertFeatures);
  q.bind(frame)
      .bind(features.image_width)
      .bind(features.image_height)
      .bind(static_cast<std::int64_t>(features.size()))
      .bind(encoded.keypoints)
      .bind(encoded.regions)
      .bind(encoded.descriptor_bytes)
      .bind(encoded.descriptors)
      .run();
}

void MapStore::writeThumbnail(FrameIndex frame, const std::vector<unsigned char>& jpeg)
{
  Query q = statements_->use(kUpsertThumbnail);
  q.bind(frame).bind(jpeg).run();
}

void MapStore::releaseFrame(FrameIndex frame)
{
  {
    Query q = statements_->use(kDeleteFeatures);
    q.bind(frame).run();
  }
  Query q = statements_->use(kDeleteThumbnail);
  q.bind(frame).run();
}

void MapStore::writePlace(const PlaceRecord& r, const std::vector<FrameIndex>& kept, const MemberSimilarities& sims,
                          const FeatureMap& features, const Thumbnails* thumbnails)
{
  const PlaceId id = r.id;
  {
    Query q = statements_->use(kUpsertPlace);
    q.bind(r.id).bind(r.representative).bind(r.min_similarity).bind(r.label).bind(r.session).bind(r.pose).run();
  }
  {
    Query q = statements_->use(kDeleteKept);
    q.bind(id).run();
  }
  for (std::size_t i = 0; i < kept.size(); ++i)
  {
    Query q = statements_->use(kInsertKept);
    q.bind(id).bind(static_cast<std::int64_t>(i)).bind(kept[i]).run();
  }
  {
    Query q = statements_->use(kDeleteSims);
    q.bind(id).run();
  }
  for (const auto& [pair, c] : sims)
  {
    Query q = statements_->use(kInsertSim);
    q.bind(id).bind(pair.first).bind(pair.second).bind(c).run();
  }
  // Features of kept members that are not stored yet (normally just the new frame's), and their
  // thumbnails when given.
  for (FrameIndex f : kept)
  {
    if (thumbnails)
      if (const auto t = thumbnails->find(f); t != thumbnails->end())
      {
        bool has_thumbnail = false;
        {
          Query q = statements_->use(kHasThumbnail);
          q.bind(f);
          has_thumbnail = q.step() && q.integer(0) != 0;
        }
        if (!has_thumbnail)
          writeThumbnail(f, t->second);
      }
    bool stored = false;
    {
      Query q = statements_->use(kHasFeatures);
      q.bind(f);
      stored = q.step() && q.integer(0) != 0;
    }
    if (stored)
      continue;
    const auto it = features.find(f);
    if (it == features.end())
      throw std::invalid_argument(
          concat("MapStore: the map state has no features of frame ", f, ", a kept member of place ", id));
    writeFeatures(f, it->second->features());
  }
}

void MapStore::writeEdge(PlaceId a, PlaceId b, int traversals)
{
  Query q = statements_->use(kUpsertEdge);
  q.bind(std::min(a, b)).bind(std::max(a, b)).bind(traversals).run();
}

void MapStore::ensureSession(int session, std::optional<double> stamp)
{
  Query q = statements_->use(kEnsureSession);
  q.bind(session).bind(stamp).run();
}

void MapStore::commitFrame(const FrameChange& change, const std::vector<unsigned char>* thumbnail,
                           const Thumbnails* earlier)
{
  requireWritable("commitFrame");
  const FrameRecord& record = change.record;

  Transaction tx(db_, path_, true);
  // A place absorbed into another: its frames move, its rows and edges go (the edges it had
  // are the keeper's now, written below with the frame's place).
  for (const auto& [from, into] : change.absorbed)
  {
    statements_->use(kMovePlaceFrames).bind(into).bind(change.similarity).bind(from).run();
    statements_->use(kDeletePlaceRow).bind(from).run();
    statements_->use(kDeleteKept).bind(from).run();
    statements_->use(kDeleteSims).bind(from).run();
    statements_->use(kDeletePlaceEdges).bind(from).bind(from).run();
  }
  // A withdrawn loop closure: its frames went to places of their own (written below).
  for (const FrameRecord& moved : change.moved)
    statements_->use(kMoveFrame)
        .bind(moved.node)
        .bind(moved.similarity)
        .bind(moved.new_place)
        .bind(moved.loop_closure)
        .bind(moved.frame)
        .run();
  if (record.new_place || !change.absorbed.empty() || !change.moved.empty())
    writeNextPlaceId(change.next_place_id);
  writeFrame(record, change.position, &change.counts);
  if (change.robot.empty())
    ensureSession(change.session, record.stamp);
  else
    statements_->use(kEnsureSessionRobot).bind(change.session).bind(record.stamp).bind(change.robot).run();
  for (const PlaceNode& place : change.places)
    writePlace(place.record, place.kept, place.sim, change.features, nullptr);
  // The frame's picture, if it is kept (every representative is): its place, among the changed
  // ones, then holds its features.
  if (thumbnail && !thumbnail->empty() && change.features.count(record.frame))
    writeThumbnail(record.frame, *thumbnail);
  if (earlier)
    for (const auto& [frame, jpeg] : *earlier)
    {
      if (frame != record.frame && !jpeg.empty() && change.features.count(frame))
        writeThumbnail(frame, jpeg);
    }
  // Only edges at the frame's place can have changed (a new edge or one more traversal), unless
  // a split moved traversals: then the change holds every edge.
  if (change.all_edges)
    statements_->use(kDeleteEdges).run();
  for (const EdgeRecord& edge : change.edges)
    writeEdge(edge.a, edge.b, edge.traversals);
  for (FrameIndex f : change.released)
    releaseFrame(f);
  tx.commit();
}

void MapStore::catchUp(const MapState& state, const Thumbnails* thumbnails)
{
  requireWritable("catchUp");
  const MapSnapshot& map = state.snapshot;
  Transaction tx(db_, path_, true);
  std::int64_t stored = 0;
  FrameIndex last_stored = -1;
  {
    Query q = statements_->use(kLastFrame);
    if (q.step())
    {
      stored = q.integer(0) + 1;
      last_stored = q.integer(1);
    }
  }
  // Frames are only ever appended between two whole writes: the stored ones must be the map's
  // first ones. Otherwise (a reset or a load whose rewrite failed) nothing stored is reusable.
  const bool prefix = stored <= static_cast<std::int64_t>(map.frames.size()) &&
                      (stored == 0 || map.frames[static_cast<std::size_t>(stored - 1)].frame == last_stored);
  // A stored place the map no longer has was absorbed into another meanwhile: its stored frames
  // belong elsewhere now, so the stored rows are rewritten too.
  bool absorbed = false;
  {
    Query q = statements_->use("SELECT id FROM places");
    while (q.step() && !absorbed)
      absorbed = map.findPlace(narrowed<PlaceId>(path_, q.integer(0), "places.id")) == nullptr;
  }
  // A stored frame whose place changed since (a withdrawn loop closure): rewritten too.
  bool moved = false;
  if (prefix && !absorbed)
  {
    Query q = statements_->use(kSelectFramePlaces);
    for (std::size_t i = 0; !moved && q.step(); ++i)
      moved = i >= map.frames.size() || map.frames[i].frame != q.integer(0) || map.frames[i].node != q.integer(1);
  }
  if (!prefix || absorbed || moved)
  {
    replaceContent(state, thumbnails);
    tx.commit();
    return;
  }
  for (std::size_t i = static_cast<std::size_t>(stored); i < map.frames.size(); ++i)
    writeFrame(map.frames[i], static_cast<std::int64_t>(i), nullptr);
  for (int s = 0; s <= state.session; ++s)
    ensureSession(s, std::nullopt);
  std::vector<FrameIndex> released;
  {
    Query q = statements_->use(kSelectFeatureFrames);
    while (q.step())
    {
      if (state.features.count(q.integer(0)) == 0)
        released.push_back(q.integer(0));
    }
  }
  for (FrameIndex f : released)
    releaseFrame(f);
  writePlaces(state, thumbnails);
  for (const EdgeRecord& edge : map.edges)
    writeEdge(edge.a, edge.b, edge.traversals);
  writeNextPlaceId(map.next_place_id);
  tx.commit();
}

void MapStore::setSizeLimit(std::int64_t bytes)
{
  requireWritable("setSizeLimit");
  if (bytes < 0)
    throw std::invalid_argument(concat("MapStore::setSizeLimit: ", bytes, " bytes"));
  const auto pragma = [this](const char* sql) {
    Query q = statements_->use(sql);
    return q.step() ? q.integer(0) : 0;
  };
  if (default_max_pages_ == 0)
    default_max_pages_ = pragma("PRAGMA max_page_count");  // SQLite's own bound: "0 bytes" restores it
  const std::int64_t page_size = pragma("PRAGMA page_size");
  if (page_size <= 0 || default_max_pages_ <= 0)
    fail(path_, "cannot read its page size and count");
  const std::int64_t pages = bytes == 0 ? default_max_pages_ : std::max<std::int64_t>(1, bytes / page_size);
  exec(concat("PRAGMA max_page_count = ", pages));
}

void MapStore::writeAll(const MapState& state, const Thumbnails* thumbnails, const std::vector<SessionRecord>* sessions)
{
  requireWritable("writeAll");
  Transaction tx(db_, path_, true);
  replaceContent(state, thumbnails);
  if (sessions)
  {
    exec("DELETE FROM sessions");
    for (const SessionRecord& session : *sessions)
    {
      Query q = statements_->use(kInsertSessionRecord);
      q.bind(session.id).bind(session.started_stamp);
      if (session.robot.empty())
        q.bindNull();
      else
        q.bind(session.robot);
      q.run();
    }
  }
  tx.commit();
}

void MapStore::replaceContent(const MapState& state, const Thumbnails* thumbnails)
{
  const MapSnapshot& map = state.snapshot;
  exec(
      "DELETE FROM frames; DELETE FROM places; DELETE FROM edges; DELETE FROM kept; DELETE FROM sims; "
      "DELETE FROM features");
  if (map.frames.empty() && map.nodes.empty())
  {
    exec("DELETE FROM sessions");
  }
  else
  {
    {
      Query q = statements_->use(kDeleteLaterSessions);
      q.bind(state.session).run();
    }
    for (int s = 0; s <= state.session; ++s)
      ensureSession(s, std::nullopt);
  }
  for (std::size_t i = 0; i < map.frames.size(); ++i)
    writeFrame(map.frames[i], static_cast<std::int64_t>(i), nullptr);
  writePlaces(state, thumbnails);
  for (const EdgeRecord& edge : map.edges)
    writeEdge(edge.a, edge.b, edge.traversals);
  // Thumbnails already stored stay with the frames still kept.
  exec(kDeleteUnkeptThumbnails);
  writeNextPlaceId(map.next_place_id);
}

void MapStore::writePlaces(const MapState& state, const Thumbnails* thumbnails)
{
  static const std::vector<FrameIndex> kNoKept;
  static const MemberSimilarities kNoSims;
  for (const PlaceRecord& place : state.snapshot.nodes)
  {
    const auto kept = state.kept.find(place.id);
    const auto sims = state.sims.find(place.id);
    writePlace(place, kept != state.kept.end() ? kept->second : kNoKept,
               sims != state.sims.end() ? sims->second : kNoSims, state.features, thumbnails);
  }
}

void MapStore::writeNextPlaceId(PlaceId id)
{
  statements_->use(kUpsertMeta).bind(std::string(kNextPlaceIdKey)).bind(std::to_string(id)).run();
}

void MapStore::startSession(int session, double stamp)
{
  requireWritable("startSession");
  Query q = statements_->use(kUpsertSession);
  q.bind(session).bind(stamp).run();
}

void MapStore::setSessionRobot(int session, const std::string& robot)
{
  requireWritable("setSessionRobot");
  Query q = statements_->use(kUpsertSessionRobot);
  q.bind(session);
  if (robot.empty())
    q.bindNull();
  else
    q.bind(robot);
  q.run();
}

void MapStore::setLabel(PlaceId place, const std::string& label)
{
  requireWritable("setLabel");
  {
    Query q = statements_->use(kUpdateLabel);
    q.bind(label).bind(place).run();
  }
  if (sqlite3_changes(db_) == 0)
    fail(path_, concat("setLabel: it holds no place ", place));
}

// ---------------------------------------------------------------------------------------------
// Reading
// ---------------------------------------------------------------------------------------------
StoredMap MapStore::load() const
{
  if (!db_)
    fail(path_, "load: the store is closed");
  StoredMap out;
  Transaction tx(db_, path_, false);

  out.sessions = readSessions();

  std::map<PlaceId, PlaceRecord> places;
  {
    Query q = statements_->use(kSelectPlaces);
    while (q.step())
    {
      PlaceRecord p;
      p.id = narrowed<PlaceId>(path_, q.integer(0), "places.id");
      p.representative = q.integer(1);
      p.min_similarity = q.real(2);
      p.label = q.text(3);
      p.session = narrowed<int>(path_, q.integer(4), "places.session");
      p.pose = q.pose(5);
      places.emplace(p.id, std::move(p));
    }
  }

  {
    Query q = statements_->use(kSelectFrames);
    while (q.step())
    {
      FrameRecord f;
      f.frame = q.integer(0);
      f.stamp = q.real(1);
      f.node = narrowed<PlaceId>(path_, q.integer(2), "frames.place");
      f.pose = q.pose(3);
      f.similarity = q.real(7);
      f.new_place = q.integer(8) != 0;
      f.loop_closure = q.integer(9) != 0;
      f.low_confidence = q.integer(10) != 0;
      const auto it = places.find(f.node);
      if (it == places.end())
        inconsistent(path_, concat("frame ", f.frame, " belongs to place ", f.node, ", which does not exist"));
      it->second.members.push_back(f.frame);
      out.snapshot.frames.push_back(f);
    }
  }

  {
    Query q = statements_->use(kSelectEdges);
    while (q.step())
    {
      EdgeRecord e{ narrowed<PlaceId>(path_, q.integer(0), "edges.a"),
                    narrowed<PlaceId>(path_, q.integer(1), "edges.b"),
                    narrowed<int>(path_, q.integer(2), "edges.traversals") };
      if (!places.count(e.a) || !places.count(e.b) || e.traversals < 1)
        inconsistent(path_, concat("edge (", e.a, ", ", e.b, ") joins a missing place or has no traversal"));
      out.snapshot.edges.push_back(e);
    }
  }

  for (auto& [id, place] : places)
  {
    std::sort(place.members.begin(), place.members.end());
    if (!std::binary_search(place.members.begin(), place.members.end(), place.representative))
      inconsistent(path_, concat("the representative ", place.representative, " of place ", id, " is not a member"));
  }
  const auto isMember = [&](PlaceId id, FrameIndex f) {
    const auto& m = places.at(id).members;
    return std::binary_search(m.begin(), m.end(), f);
  };

  {
    Query q = statements_->use(kSelectKept);
    while (q.step())
    {
      const auto id = narrowed<PlaceId>(path_, q.integer(0), "kept.place");
      const FrameIndex f = q.integer(1);
      if (!places.count(id) || !isMember(id, f))
        inconsistent(path_, concat("kept frame ", f, " is not a member of place ", id));
      out.kept[id].push_back(f);
    }
  }
  std::set<FrameIndex> kept_frames;
  for (const auto& [id, place] : places)
  {
    const auto it = out.kept.find(id);
    if (it == out.kept.end() ||
        std::find(it->second.begin(), it->second.end(), place.representative) == it->second.end())
      inconsistent(path_, concat("place ", id, " does not keep its representative ", place.representative));
    kept_frames.insert(it->second.begin(), it->second.end());
  }

  {
    Query q = statements_->use(kSelectSims);
    while (q.step())
    {
      const auto id = narrowed<PlaceId>(path_, q.integer(0), "sims.place");
      const FrameIndex a = q.integer(1);
      const FrameIndex b = q.integer(2);
      const auto it = out.kept.find(id);
      const auto keeps = [&](FrameIndex f) {
        return it != out.kept.end() && std::find(it->second.begin(), it->second.end(), f) != it->second.end();
      };
      if (!keeps(a) || !keeps(b))
        inconsistent(path_, concat("similarity (", a, ", ", b, ") of place ", id, " names a frame it does not keep"));
      out.sims[id][{ a, b }] = q.real(3);
    }
  }

  {
    Query q = statements_->use(kSelectFeatures);
    cv::Size image_size;
    while (q.step())
    {
      const FrameIndex frame = q.integer(0);
      if (!kept_frames.count(frame))
      {
        // Harmless (nothing refers to it) but never written by this store: say so, skip it.
        log(LogLevel::Warn,
            concat("map database '", path_, "': ignoring the features of frame ", frame, ", which no place keeps"));
        continue;
      }
      // The image size is checked before it is narrowed to int or multiplied (Size::area).
      const std::int64_t width = q.integer(1);
      const std::int64_t height = q.integer(2);
      if (width <= 0 || height <= 0 || width > kMaxImageSide || height > kMaxImageSide)
        inconsistent(path_, concat("the features of frame ", frame, " come from a ", width, "x", height,
                                   " image (each side must be 1 to ", kMaxImageSide, " px)"));
      FeatureSet set;
      set.image_width = static_cast<int>(width);
      set.image_height = static_cast<int>(height);
      storage::FeatureBlobs blobs;
      blobs.count = q.integer(3);
      blobs.descriptor_bytes = q.integer(6);
      std::tie(blobs.keypoints, blobs.keypoints_size) = q.blob(4);
      std::tie(blobs.regions, blobs.regions_size) = q.blob(5);
      std::tie(blobs.descriptors, blobs.descriptors_size) = q.blob(7);
      if (!storage::consistent(blobs))
        inconsistent(path_, concat("the features of frame ", frame, " have the wrong size"));
      const cv::Size size(set.image_width, set.image_height);
      if (!image_size.empty() && size != image_size)
        inconsistent(path_, concat("the features of frame ", frame, " come from a ", size.width, "x", size.height,
                                   " image, others from ", image_size.width, "x", image_size.height));
      image_size = size;
      storage::decodeFeatures(blobs, set);
      try
      {
        out.features.emplace(frame, std::make_shared<const IndexedFeatures>(std::move(set), match_params_));
      }
      catch (const std::invalid_argument& e)
      {
        inconsistent(path_, concat("the features of frame ", frame, ": ", e.what()));
      }
    }
  }
  for (FrameIndex f : kept_frames)
  {
    if (!out.features.count(f))
      inconsistent(path_, concat("no features are stored for frame ", f, ", a kept member"));
  }
  tx.commit();

  out.snapshot.nodes.reserve(places.size());
  for (auto& entry : places)
    out.snapshot.nodes.push_back(std::move(entry.second));
  {
    Query q = statements_->use(kSelectMeta);
    q.bind(std::string(kNextPlaceIdKey));
    if (q.step())
    {
      const std::string text = q.text(0);
      char* end = nullptr;
      const long long id = std::strtoll(text.c_str(), &end, 10);
      if (text.empty() || *end != '\0' || id < 0 || id > std::numeric_limits<PlaceId>::max())
        inconsistent(path_, concat("meta '", kNextPlaceIdKey, "' is '", text, "', not a place id"));
      out.snapshot.next_place_id = static_cast<PlaceId>(id);
    }
  }
  out.session = out.sessions.empty() ? 0 : out.sessions.back().id;
  return out;
}

std::vector<SessionRecord> MapStore::readSessions() const
{
  std::vector<SessionRecord> out;
  Query q = statements_->use(has_robots_ ? kSelectSessionsWithRobot : kSelectSessions);
  while (q.step())
    out.push_back(SessionRecord{ narrowed<int>(path_, q.integer(0), "sessions.id"),
                                 q.isNull(1) ? std::nullopt : std::optional<double>(q.real(1)),
                                 has_robots_ && !q.isNull(2) ? q.text(2) : std::string() });
  return out;
}

std::vector<SessionRecord> MapStore::sessions() const
{
  if (!db_)
    fail(path_, "the store is closed");
  return readSessions();
}

std::optional<std::vector<unsigned char>> MapStore::thumbnail(FrameIndex frame) const
{
  if (!db_)
    fail(path_, "the store is closed");
  if (!has_thumbnails_)
    return std::nullopt;
  Query q = statements_->use(kSelectThumbnail);
  q.bind(frame);
  if (!q.step())
    return std::nullopt;
  const auto [bytes, size] = q.blob(0);
  return std::vector<unsigned char>(bytes, bytes + size);
}

Thumbnails MapStore::thumbnails() const
{
  if (!db_)
    fail(path_, "the store is closed");
  Thumbnails out;
  if (!has_thumbnails_)
    return out;
  Query q = statements_->use(kSelectThumbnails);
  while (q.step())
  {
    const auto [bytes, size] = q.blob(1);
    out.emplace(q.integer(0), std::vector<unsigned char>(bytes, bytes + size));
  }
  return out;
}

}  // namespace omni_topo_slam
