/**
 * @file atomic_file.h
 * @brief Whole-file reads and crash-safe writes, shared by every file format of the core
 * (map JSON, ground-truth CSV, metrics, PNG pictures).
 */
#pragma once

#include <string>

namespace omni_topo_slam
{
/**
 * @brief Reads a whole file into a string (bytes, no newline conversion).
 * @throws std::runtime_error naming the file and the system error.
 */
std::string readFile(const std::string& path);

/**
 * @brief Replaces `path` by `content` atomically.
 *
 * The bytes go to a temporary file in the same folder, are flushed to disk, and the temporary
 * file is then renamed over `path`. Readers see either the old file or the complete new one; on
 * any failure the temporary file is removed and an existing `path` is left untouched. An
 * existing file keeps its permission bits; a new one gets 0644.
 * @throws std::runtime_error naming the file and the system error.
 */
void writeFileAtomically(const std::string& path, const std::string& content);

}  // namespace omni_topo_slam
