#include "files.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "omni_topo_slam/core/log.h"

namespace omni_topo_slam::storage
{
std::string parentFolder(const std::string& path)
{
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos)
    return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

bool pathExists(const std::string& path)
{
  struct stat st
  {};
  return ::stat(path.c_str(), &st) == 0;
}

std::string lowerExtension(const std::string& path)
{
  const auto slash = path.find_last_of('/');
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash))
    return "";
  std::string ext = path.substr(dot);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

void requireFolder(const std::string& path, const char* who)
{
  const std::string folder = parentFolder(path);
  struct stat st
  {};
  if (::stat(folder.c_str(), &st) != 0)
    throw std::runtime_error(concat(who, " '", path, "': the folder '", folder, "' does not exist"));
  if (!S_ISDIR(st.st_mode))
    throw std::runtime_error(concat(who, " '", path, "': '", folder, "' is not a folder"));
}

void removeDatabaseFiles(const std::string& path)
{
  for (const char* suffix : { "", "-wal", "-shm", "-journal" })
    ::unlink((path + suffix).c_str());
}

void syncToDisk(const std::string& path, bool folder)
{
  const int fd = ::open(path.c_str(), (folder ? O_RDONLY | O_DIRECTORY : O_RDONLY) | O_CLOEXEC);
  const bool ok = fd >= 0 && ::fsync(fd) == 0;
  const int error = errno;
  if (fd >= 0)
    ::close(fd);
  // Some file systems cannot sync a folder; the rename is still atomic there.
  if (!ok && !folder)
    throw std::runtime_error(concat("cannot flush '", path, "' to disk: ", std::strerror(error)));
}

}  // namespace omni_topo_slam::storage
