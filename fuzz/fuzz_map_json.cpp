/**
 * @file fuzz_map_json.cpp
 * @brief libFuzzer target: the map JSON reader (storage/map_json.h) on arbitrary text.
 *
 * mapFromJson either throws std::runtime_error (its documented way of refusing) or returns a
 * map; any other exception escapes and is reported as a crash. A map it accepts must be one the
 * writer writes (the two insist on the same consistency), and reading the written text back must
 * give the same text again (nothing lost or changed by a round trip).
 */
#include <cstdint>
#include <stdexcept>
#include <string>

#include "fuzz_common.h"
#include "omni_topo_slam/core/storage/map_json.h"

using namespace omni_topo_slam;
using omni_topo_slam::fuzz::require;

extern "C" int LLVMFuzzerInitialize(int*, char***)
{
  fuzz::initialise();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  const std::string text(reinterpret_cast<const char*>(data), size);
  MapSnapshot map;
  try
  {
    map = mapFromJson(text);
  }
  catch (const std::runtime_error&)
  {
    return 0;  // refused, with a reason
  }
  const std::string written = mapToJson(map);  // throws (a finding) if the reader let through what the writer refuses
  const std::string rewritten = mapToJson(mapFromJson(written));
  require(rewritten == written, "a read map round-trips through the writer unchanged");
  return 0;
}
