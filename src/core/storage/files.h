/**
 * @file files.h
 * @brief File-system helpers of the map database and its saving, private to src/core/storage.
 */
#pragma once

#include <string>

namespace omni_topo_slam::storage
{
/** @brief The folder of `path` ("." for a bare name, "/" for a file at the root). */
std::string parentFolder(const std::string& path);

/** @brief Whether anything exists at `path`. */
bool pathExists(const std::string& path);

/** @brief The lower-case extension (".db"), or "" if none. */
std::string lowerExtension(const std::string& path);

/**
 * @brief The folder a new file at `path` would go in must exist (and be a folder).
 * @throws std::runtime_error "<who> '<path>': ..." naming the folder
 */
void requireFolder(const std::string& path, const char* who);

/** @brief Removes a database and its side files (ignoring those that do not exist). */
void removeDatabaseFiles(const std::string& path);

/**
 * @brief Flushes a file or folder to disk.
 * @throws std::runtime_error for a file that cannot be flushed (a folder that cannot is ignored:
 * some file systems cannot sync one, and the rename is still atomic there)
 */
void syncToDisk(const std::string& path, bool folder);

}  // namespace omni_topo_slam::storage
