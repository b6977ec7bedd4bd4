#include "omni_topo_slam/core/storage/atomic_file.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace omni_topo_slam
{
namespace
{
constexpr mode_t kNewFileMode = 0644;

std::string systemError(const std::string& what, const std::string& path, int error)
{
  return what + " '" + path + "': " + std::strerror(error);
}

/// Writes all of `content` to `fd`, retrying after signals and short writes; returns errno or 0.
int writeAll(int fd, const std::string& content)
{
  const char* data = content.data();
  std::size_t left = content.size();
  while (left > 0)
  {
    const ssize_t n = ::write(fd, data, left);
    if (n < 0)
    {
      if (errno == EINTR)
        continue;
      return errno;
    }
    data += n;
    left -= static_cast<std::size_t>(n);
  }
  return 0;
}
}  // namespace

std::string readFile(const std::string& path)
{
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw std::runtime_error("cannot read '" + path + "': it is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw std::runtime_error(systemError("cannot open", path, errno));
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad())
    throw std::runtime_error(systemError("cannot read", path, errno));
  return buffer.str();
}

void writeFileAtomically(const std::string& path, const std::string& content)
{
  namespace fs = std::filesystem;
  if (path.empty())
    throw std::runtime_error("cannot write a file with an empty name");
  const fs::path target(path);
  const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  if (!target.has_filename())
    throw std::runtime_error("cannot write '" + path + "': it names a folder, not a file");

  // The temporary file must live in the target's folder: rename() is atomic only within a
  // file system.
  std::string temp_name = (folder / ("." + target.filename().string() + ".tmp-XXXXXX")).string();
  std::vector<char> temp_buffer(temp_name.begin(), temp_name.end());
  temp_buffer.push_back('\0');
  const int fd = ::mkstemp(temp_buffer.data());
  if (fd < 0)
    throw std::runtime_error(systemError("cannot create a temporary file in", folder.string(), errno));
  temp_name = temp_buffer.data();

  auto fail = [&](const std::string& what, int error) {
    ::close(fd);
    ::unlink(temp_name.c_str());
    throw std::runtime_error(systemError(what, path, error));
  };

  struct stat existing
  {};
  const mode_t mode = ::stat(path.c_str(), &existing) == 0 ? (existing.st_mode & 07777) : kNewFileMode;
  if (::fchmod(fd, mode) != 0)
    fail("cannot set the permissions of the temporary file for", errno);
  if (const int error = writeAll(fd, content))
    fail("cannot write", error);
  if (::fsync(fd) != 0)
    fail("cannot flush", errno);
  if (::close(fd) != 0)
  {
    const int error = errno;
    ::unlink(temp_name.c_str());
    throw std::runtime_error(systemError("cannot close", path, error));
  }
  if (::rename(temp_name.c_str(), path.c_str()) != 0)
  {
    const int error = errno;
    ::unlink(temp_name.c_str());
    throw std::runtime_error(systemError("cannot replace", path, error));
  }

  // Make the rename itself durable; failing here loses nothing, so it is best effort.
  const int dir_fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY);
  if (dir_fd >= 0)
  {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
}

}  // namespace omni_topo_slam
