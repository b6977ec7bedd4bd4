/*
 * Saving a map to a file: the map JSON, or a complete database written beside the target and
 * renamed over it, so a failed save never truncates or damages an existing file.
 */
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include <sys/stat.h>
#include <unistd.h>

#include "files.h"
#include "omni_topo_slam/core/log.h"
#include "omni_topo_slam/core/storage/map_json.h"
#include "omni_topo_slam/core/storage/map_store.h"

namespace omni_topo_slam
{
using storage::lowerExtension;
using storage::parentFolder;
using storage::pathExists;
using storage::removeDatabaseFiles;
using storage::requireFolder;
using storage::syncToDisk;

namespace
{
/// The match parameters of stores that are only written: they shape the features a load indexes.
const MatchParams kWriteOnly{};
}  // namespace

bool isMapJson(const std::string& path)
{
  return lowerExtension(path) == ".json";
}

void saveMapFile(const MapState& state, const std::string& path, const Thumbnails* thumbnails)
{
  if (path.empty())
    throw std::runtime_error("saveMapFile: the path is empty");
  const std::string ext = lowerExtension(path);
  if (ext == ".json")
  {
    writeMapJson(state.snapshot, path);
    return;
  }
  if (ext != ".db")
    throw std::runtime_error(concat("saveMapFile: '", path, "' has ",
                                    ext.empty() ? "no extension" : "the extension '" + ext + "'",
                                    ": use .db (the complete map, with features) or .json (interchange, no features)"));
  requireFolder(path, "saveMapFile");
  const std::string folder = parentFolder(path);
  if (::access(folder.c_str(), W_OK) != 0)
    throw std::runtime_error(concat("saveMapFile: '", path, "': the folder '", folder, "' is not writable"));
  struct stat st
  {};
  const bool target_exists = ::stat(path.c_str(), &st) == 0;
  if (target_exists && S_ISDIR(st.st_mode))
    throw std::runtime_error(concat("saveMapFile: '", path, "' is a directory"));

  // A target with a write-ahead log is either open for writing (refused) or was left by a
  // killed writer: its log must not survive next to the new file, where SQLite would replay it.
  if (pathExists(path + "-wal"))
  {
    try
    {
      MapStore old(path, false, kWriteOnly);
      old.close();  // replays and removes the log
    }
    catch (const std::exception& e)
    {
      throw std::runtime_error(concat("saveMapFile: cannot replace '", path, "': ", e.what()));
    }
  }

  static std::atomic<unsigned> counter{ 0 };
  const std::string temp = concat(path, ".tmp-", ::getpid(), "-", counter++);
  removeDatabaseFiles(temp);  // a leftover of a killed process that had the same pid
  try
  {
    MapStore out(temp, false, kWriteOnly);
    out.writeAll(state, thumbnails);
    out.close();
    if (target_exists)
      ::chmod(temp.c_str(), st.st_mode & 07777);  // the replacement keeps the file's permissions
    syncToDisk(temp, false);
    if (std::rename(temp.c_str(), path.c_str()) != 0)
      throw std::runtime_error(
          concat("saveMapFile: cannot rename '", temp, "' to '", path, "': ", std::strerror(errno)));
  }
  catch (...)
  {
    removeDatabaseFiles(temp);
    throw;
  }
  syncToDisk(folder, true);
}

}  // namespace omni_topo_slam
