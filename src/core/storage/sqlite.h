/**
 * @file sqlite.h
 * @brief The thin SQLite layer under MapStore, private to src/core/storage: errors worded for a
 * map database and named by file, one use of a cached prepared statement (Query), transactions
 * and the statement cache.
 */
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <sqlite3.h>

#include "omni_topo_slam/core/log.h"
#include "omni_topo_slam/core/types.h"

namespace omni_topo_slam::storage
{
/** @brief An SQLite failure, with its extended result code. */
class SqliteError : public std::runtime_error
{
public:
  SqliteError(int code, const std::string& what) : std::runtime_error(what), code_(code) {}
  int code() const { return code_; }

private:
  int code_;
};

/** @brief A reader's words for an SQLite result code. */
std::string describe(int code, const char* message);

/** @brief Throws std::runtime_error "map database '<path>': <what>". */
[[noreturn]] void fail(const std::string& path, const std::string& what);

/** @brief Throws SqliteError "map database '<path>': <doing>: <describe(code, message)>". */
[[noreturn]] void failSqlite(const std::string& path, int code, const char* message, const std::string& doing);

/** @brief Throws std::runtime_error "map database '<path>' is inconsistent: <what>". */
[[noreturn]] void inconsistent(const std::string& path, const std::string& what);

/**
 * @brief A stored 64-bit integer as the narrower type the map holds it in (a place id, a
 * session, a count): a value outside that type's range comes from a foreign or damaged file and
 * is refused, naming what it is, instead of being wrapped round to some other, valid-looking id.
 */
template <class T>
T narrowed(const std::string& path, std::int64_t value, const char* what)
{
  if (value < static_cast<std::int64_t>(std::numeric_limits<T>::min()) ||
      value > static_cast<std::int64_t>(std::numeric_limits<T>::max()))
    inconsistent(path, concat(what, " = ", value, " is out of range (", std::numeric_limits<T>::min(), " to ",
                              std::numeric_limits<T>::max(), ")"));
  return static_cast<T>(value);
}

/** @brief Runs SQL that returns no rows. @throws SqliteError */
void execSql(sqlite3* db, const std::string& path, const std::string& sql);

/**
 * @brief One use of a prepared (cached) statement: binds parameters in order, steps, reads
 * columns, and resets the statement when it goes out of scope (releasing its locks).
 */
class Query
{
public:
  Query(sqlite3_stmt* statement, const std::string& path) : statement_(statement), path_(path) {}
  ~Query()
  {
    sqlite3_reset(statement_);
    sqlite3_clear_bindings(statement_);
  }
  Query(const Query&) = delete;
  Query& operator=(const Query&) = delete;

  Query& bind(std::int64_t v) { return check(sqlite3_bind_int64(statement_, ++index_, v)); }
  Query& bind(int v) { return bind(static_cast<std::int64_t>(v)); }
  Query& bind(bool v) { return bind(static_cast<std::int64_t>(v ? 1 : 0)); }
  Query& bind(double v) { return check(sqlite3_bind_double(statement_, ++index_, v)); }
  Query& bind(const std::string& v)
  {
    return check(sqlite3_bind_text(statement_, ++index_, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
  }
  /// The bytes must stay alive until the statement has been stepped.
  Query& bind(const std::vector<unsigned char>& bytes)
  {
    if (bytes.empty())
      return check(sqlite3_bind_zeroblob(statement_, ++index_, 0));
    return check(sqlite3_bind_blob64(statement_, ++index_, bytes.data(), bytes.size(), SQLITE_STATIC));
  }
  Query& bindNull() { return check(sqlite3_bind_null(statement_, ++index_)); }
  template <class T>
  Query& bind(const std::optional<T>& v)
  {
    return v ? bind(*v) : bindNull();
  }
  /// has_pose, x, y, yaw
  Query& bind(const std::optional<Pose2D>& pose)
  {
    bind(pose.has_value());
    if (!pose)
      return bindNull().bindNull().bindNull();
    return bind(pose->x).bind(pose->y).bind(pose->yaw);
  }

  /// True while there is a row to read; false when done. @throws SqliteError
  bool step();
  /// Runs a statement that returns no row.
  void run();

  bool isNull(int column) const { return sqlite3_column_type(statement_, column) == SQLITE_NULL; }
  std::int64_t integer(int column) const { return sqlite3_column_int64(statement_, column); }
  double real(int column) const { return sqlite3_column_double(statement_, column); }
  std::string text(int column) const
  {
    const auto* p = sqlite3_column_text(statement_, column);
    return p ? std::string(reinterpret_cast<const char*>(p),
                           static_cast<std::size_t>(sqlite3_column_bytes(statement_, column)))
             : std::string();
  }
  /// The bytes of a BLOB column (valid until the next step); size 0 for an empty one.
  std::pair<const unsigned char*, std::size_t> blob(int column) const
  {
    const void* p = sqlite3_column_blob(statement_, column);
    const int n = sqlite3_column_bytes(statement_, column);
    return { static_cast<const unsigned char*>(p), p ? static_cast<std::size_t>(n) : 0 };
  }
  /// Columns x, y, yaw at `first`..first+2, present if column first-1 (has_pose) is set.
  std::optional<Pose2D> pose(int has_pose_column) const;

private:
  Query& check(int rc);

  sqlite3_stmt* statement_;
  const std::string& path_;
  int index_ = 0;
};

/** @brief BEGIN (IMMEDIATE for writes) ... COMMIT; rolls back if destroyed uncommitted. */
class Transaction
{
public:
  Transaction(sqlite3* db, const std::string& path, bool write);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;

  void commit();

private:
  sqlite3* db_;
  const std::string& path_;
  bool done_ = false;
};

/** @brief Prepared statements of one connection, compiled once each, finalised together. */
class Statements
{
public:
  Statements(sqlite3* db, const std::string& path) : db_(db), path_(path) {}
  ~Statements();
  Statements(const Statements&) = delete;
  Statements& operator=(const Statements&) = delete;

  /// A use of the statement `sql` (prepared on its first use). @throws SqliteError
  Query use(const char* sql);

private:
  sqlite3* db_;
  const std::string& path_;
  std::unordered_map<std::string, sqlite3_stmt*> by_sql_;
};

}  // namespace omni_topo_slam::storage
