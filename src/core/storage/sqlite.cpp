#include "sqlite.h"

namespace omni_topo_slam::storage
{
std::string describe(int code, const char* message)
{
  switch (code & 0xff)
  {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return "it is locked: another store (in this or another process) has it open for writing";
    case SQLITE_NOTADB:
      return "it is not an SQLite database";
    case SQLITE_CORRUPT:
      return concat("it is corrupt (", message, ")");
    case SQLITE_FULL:
      return "the disk is full (or a size limit was reached)";
    case SQLITE_CANTOPEN:
      return concat("it cannot be opened (", message, "): check the permissions of the file and its folder");
    default:
      return message;
  }
}

[[noreturn]] void fail(const std::string& path, const std::string& what)
{
  throw std::runtime_error(concat("map database '", path, "': ", what));
}

[[noreturn]] void failSqlite(const std::string& path, int code, const char* message, const std::string& doing)
{
  throw SqliteError(code, concat("map database '", path, "': ", doing, ": ", describe(code, message)));
}

[[noreturn]] void inconsistent(const std::string& path, const std::string& what)
{
  throw std::runtime_error(concat("map database '", path, "' is inconsistent: ", what));
}

void execSql(sqlite3* db, const std::string& path, const std::string& sql)
{
  char* message = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &message);
  if (rc != SQLITE_OK)
  {
    const std::string text = message ? message : sqlite3_errmsg(db);
    sqlite3_free(message);
    failSqlite(path, sqlite3_extended_errcode(db), text.c_str(), concat("cannot run '", sql.substr(0, 40), "'"));
  }
}

bool Query::step()
{
  const int rc = sqlite3_step(statement_);
  if (rc == SQLITE_ROW)
    return true;
  if (rc == SQLITE_DONE)
    return false;
  sqlite3* db = sqlite3_db_handle(statement_);
  failSqlite(path_, sqlite3_extended_errcode(db), sqlite3_errmsg(db),
             concat("cannot run '", std::string(sqlite3_sql(statement_)).substr(0, 40), "'"));
}

void Query::run()
{
  if (step())
    fail(path_, concat("'", sqlite3_sql(statement_), "' returned a row"));
}

std::optional<Pose2D> Query::pose(int has_pose_column) const
{
  if (integer(has_pose_column) == 0)
    return std::nullopt;
  for (int c = has_pose_column + 1; c <= has_pose_column + 3; ++c)
  {
    if (isNull(c))
      inconsistent(path_, "a pose flagged present has a NULL coordinate");
  }
  return Pose2D{ real(has_pose_column + 1), real(has_pose_column + 2), real(has_pose_column + 3) };
}

Query& Query::check(int rc)
{
  if (rc != SQLITE_OK)
  {
    sqlite3* db = sqlite3_db_handle(statement_);
    failSqlite(path_, rc, sqlite3_errmsg(db), "cannot bind a value");
  }
  return *this;
}

Transaction::Transaction(sqlite3* db, const std::string& path, bool write) : db_(db), path_(path)
{
  execSql(db_, path_, write ? "BEGIN IMMEDIATE" : "BEGIN");
}

Transaction::~Transaction()
{
  if (!done_)
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);  // best effort: SQLite may have rolled back
}

void Transaction::commit()
{
  execSql(db_, path_, "COMMIT");
  done_ = true;
}

Statements::~Statements()
{
  for (auto& entry : by_sql_)
    sqlite3_finalize(entry.second);
}

Query Statements::use(const char* sql)
{
  auto it = by_sql_.find(sql);
  if (it == by_sql_.end())
  {
    sqlite3_stmt* statement = nullptr;
    const int rc = sqlite3_prepare_v3(db_, sql, -1, SQLITE_PREPARE_PERSISTENT, &statement, nullptr);
    if (rc != SQLITE_OK)
    {
      sqlite3_finalize(statement);
      failSqlite(path_, sqlite3_extended_errcode(db_), sqlite3_errmsg(db_),
                 concat("cannot prepare '", std::string(sql).substr(0, 40), "'"));
    }
    it = by_sql_.emplace(sql, statement).first;
  }
  return Query(it->second, path_);
}

}  // namespace omni_topo_slam::storage
