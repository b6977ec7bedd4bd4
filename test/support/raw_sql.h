/**
 * @file raw_sql.h
 * @brief Plain-SQLite access to a map database for tests (test_map_store, the persistence
 * rostest): to inspect what the store wrote, or to forge a damaged file. Header-only, included by
 * relative path; reports failures through gtest.
 */
#pragma once

#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <sqlite3.h>

namespace omni_topo_slam
{
namespace test_support
{
/// Every row of `sql` run on `db`, NULL as "NULL"; opened with `flags` (read-only by default).
/// A failure to open or to run fails the calling test and returns the rows read so far.
inline std::vector<std::vector<std::string>> rawSql(const std::string& db, const std::string& sql,
                                                    int flags = SQLITE_OPEN_READONLY)
{
  std::vector<std::vector<std::string>> rows;
  sqlite3* handle = nullptr;
  if (sqlite3_open_v2(db.c_str(), &handle, flags, nullptr) != SQLITE_OK)
  {
    ADD_FAILURE() << "cannot open " << db << ": " << (handle ? sqlite3_errmsg(handle) : "");
    sqlite3_close(handle);
    return rows;
  }
  char* error = nullptr;
  const int rc = sqlite3_exec(
      handle, sql.c_str(),
      [](void* out, int n, char** values, char**) {
        auto& r = *static_cast<std::vector<std::vector<std::string>>*>(out);
        r.emplace_back();
        for (int i = 0; i < n; ++i)
          r.back().push_back(values[i] ? values[i] : "NULL");
        return 0;
      },
      &rows, &error);
  EXPECT_EQ(rc, SQLITE_OK) << sql << ": " << (error ? error : "");
  sqlite3_free(error);
  sqlite3_close(handle);
  return rows;
}

}  // namespace test_support
}  // namespace omni_topo_slam
