/**
 * @file loop_closures.cpp
 * @brief A loop-closure detector's lines: parsing and revisit figures (see loop_closures.h).
 */
#include "omni_topo_slam/eval/loop_closures.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string_view>

#include "omni_topo_slam/core/storage/atomic_file.h"
#include "scene.h"

namespace omni_topo_slam
{
using namespace scoring;

std::vector<LoopClosureLine> parseLoopClosureLines(const std::string& text, const std::string& source)
{
  std::vector<LoopClosureLine> lines;
  std::size_t line_number = 0;
  bool seen_content = false;
  std::size_t pos = 0;
  while (pos < text.size())
  {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    std::string_view line = std::string_view(text).substr(pos, end - pos);
    pos = end + 1;
    ++line_number;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string_view::npos || line[first] == '#')
      continue;
    line = line.substr(first, line.find_last_not_of(" \t\r") - first + 1);
    const bool first_content = !seen_content;
    seen_content = true;
    if (first_content && std::isalpha(static_cast<unsigned char>(line.front())))
      continue;  // a header such as "query_frame,match_frame,score"

    auto error = [&](const std::string& what) {
      return std::runtime_error("loop closures '" + source + "' line " + std::to_string(line_number) + ": " + what);
    };
    std::vector<std::string_view> fields;
    for (std::size_t start = 0;;)
    {
      const std::size_t comma = line.find(',', start);
      std::string_view field =
          line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
      const auto b = field.find_first_not_of(" \t");
      field = b == std::string_view::npos ? std::string_view() : field.substr(b, field.find_last_not_of(" \t") - b + 1);
      fields.push_back(field);
      if (comma == std::string_view::npos)
        break;
      start = comma + 1;
    }
    if (fields.size() != 2 && fields.size() != 3)
      throw error("expected query_frame,match_frame[,score], got " + std::to_string(fields.size()) + " fields");
    auto frameField = [&](std::string_view field, const char* name) {
      FrameIndex v = 0;
      const auto r = std::from_chars(field.data(), field.data() + field.size(), v);
      if (r.ec != std::errc() || r.ptr != field.data() + field.size() || v < 0)
        throw error(std::string(name) + " \"" + std::string(field) + "\" is not a frame index (an integer >= 0)");
      return v;
    };
    LoopClosureLine lc;
    lc.query = frameField(fields[0], "query_frame");
    lc.match = frameField(fields[1], "match_frame");
    if (fields.size() == 3)
    {
      double score = 0.0;
      const auto r = std::from_chars(fields[2].data(), fields[2].data() + fields[2].size(), score);
      if (r.ec != std::errc() || r.ptr != fields[2].data() + fields[2].size() || std::isnan(score))
        throw error("score \"" + std::string(fields[2]) + "\" is not a number");
      lc.score = score;
    }
    lines.push_back(lc);
  }
  return lines;
}

std::vector<LoopClosureLine> readLoopClosureCsv(const std::string& path)
{
  return parseLoopClosureLines(readFile(path), path);
}

DetectorEvaluation evaluateLoopClosures(const std::vector<LoopClosureLine>& lines,
                                        const std::vector<GroundTruthFrame>& truth, const EvalParams& params)
{
  const Scene scene = makeScene(truth, params);
  DetectorEvaluation evaluation;
  evaluation.params = params;
  for (int lap : scene.laps)
  {
    evaluation.per_lap.emplace_back();
    evaluation.per_lap.back().lap = lap;
  }
  auto scopes = [&](int slot, auto&& update) {
    update(evaluation.overall);
    if (slot != kNoSlot)
      update(evaluation.per_lap[slot].revisits);
  };

  const std::vector<char> revisit = groundTruthRevisits(scene);
  std::vector<char> recalled(scene.size(), 0);
  for (const LoopClosureLine& line : lines)
  {
    const int q = scene.find(line.query);
    const int m = scene.find(line.match);
    if (q < 0 || m < 0)
    {
      ++evaluation.lines_without_ground_truth;
      continue;
    }
    const bool correct = isRevisitPair(scene, q, m);
    recalled[q] = recalled[q] || correct;
    scopes(scene.lap_slot[q], [&](RevisitCounts& c) {
      ++c.predicted;
      c.correct += correct;
    });
  }
  for (std::size_t q = 0; q < scene.size(); ++q)
    scopes(scene.lap_slot[q], [&](RevisitCounts& c) {
      c.ground_truth += revisit[q];
      c.recalled += recalled[q];
    });
  return evaluation;
}

}  // namespace omni_topo_slam
