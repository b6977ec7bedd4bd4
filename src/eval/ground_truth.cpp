#include "omni_topo_slam/eval/ground_truth.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <iterator>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <string_view>

#include "omni_topo_slam/core/storage/atomic_file.h"

namespace omni_topo_slam
{
namespace
{
constexpr const char* kHeader = "frame,stamp_sec,x,y,yaw,lap";
constexpr int kUnknownLap = -1;
/// Longest shortest-round-trip rendering of a double, with room to spare.
constexpr std::size_t kNumberBuffer = 64;

/// The shortest text that reads back as exactly `value`.
std::string formatNumber(double value)
{
  char buffer[kNumberBuffer];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

/// At most kQuoteLength characters of `text`, for error messages.
std::string quote(std::string_view text)
{
  constexpr std::size_t kQuoteLength = 60;
  return text.size() <= kQuoteLength ? std::string(text) : std::string(text.substr(0, kQuoteLength)) + "...";
}

std::string_view trim(std::string_view s)
{
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string_view::npos)
    return {};
  const auto last = s.find_last_not_of(" \t\r");
  return s.substr(first, last - first + 1);
}

std::vector<std::string_view> splitFields(std::string_view line)
{
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true)
  {
    const std::size_t comma = line.find(',', start);
    fields.push_back(
        trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos)
      return fields;
    start = comma + 1;
  }
}

class LineError
{
public:
  LineError(std::string path, std::size_t line) : path_(std::move(path)), line_(line) {}
  std::runtime_error operator()(const std::string& what) const
  {
    return std::runtime_error("ground truth '" + path_ + "' line " + std::to_string(line_) + ": " + what);
  }

private:
  std::string path_;
  std::size_t line_;
};

template <class T>
std::optional<T> parseNumber(std::string_view text)
{
  T value{};
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
  if (result.ec != std::errc() || result.ptr != text.data() + text.size())
    return std::nullopt;
  return value;
}

}  // namespace

void writeGroundTruthCsv(const std::vector<GroundTruthFrame>& frames, const std::string& path)
{
  std::string out = std::string(kHeader) + "\n";
  for (const GroundTruthFrame& f : frames)
  {
    out += std::to_string(f.frame) + "," + formatNumber(f.stamp) + "," + formatNumber(f.pose.x) + "," +
           formatNumber(f.pose.y) + "," + formatNumber(f.pose.yaw) + "," + std::to_string(f.lap) + "\n";
  }
  writeFileAtomically(path, out);
}

std::vector<GroundTruthFrame> readGroundTruthCsv(const std::string& path)
{
  const std::string text = readFile(path);

  enum Column
  {
    kFrame,
    kStamp,
    kX,
    kY,
    kYaw,
    kLap,
    kColumnCount
  };
  static const char* const kColumnNames[kColumnCount] = { "frame", "stamp_sec", "x", "y", "yaw", "lap" };
  std::optional<std::size_t> column_of[kColumnCount];
  std::size_t field_count = 0;
  bool have_header = false;

  std::vector<GroundTruthFrame> frames;
  std::map<FrameIndex, std::size_t> line_of_frame;
  std::size_t line_number = 0;
  std::size_t pos = 0;
  while (pos < text.size())
  {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    const std::string_view line = trim(std::string_view(text).substr(pos, end - pos));
    pos = end + 1;
    ++line_number;
    if (line.empty())
      continue;
    const LineError error(path, line_number);
    const std::vector<std::string_view> fields = splitFields(line);

    // The first non-blank line names the columns; any order, extra columns ignored.
    if (!have_header)
    {
      for (std::size_t i = 0; i < fields.size(); ++i)
        for (int c = 0; c < kColumnCount; ++c)
          if (fields[i] == kColumnNames[c])
          {
            if (column_of[c])
              throw error("column \"" + std::string(kColumnNames[c]) + "\" appears twice in the header");
            column_of[c] = i;
          }
      for (int c = 0; c < kLap; ++c)
        if (!column_of[c])
          throw error("the header must name the columns " + std::string(kHeader) + " (lap optional); \"" +
                      std::string(kColumnNames[c]) + "\" is missing in \"" + quote(line) + "\"");
      field_count = fields.size();
      have_header = true;
      continue;
    }

    if (fields.size() != field_count)
      throw error("expected " + std::to_string(field_count) + " fields like the header, got " +
                  std::to_string(fields.size()));
    auto number = [&](Column c) {
      const std::string_view field = fields[*column_of[c]];
      const auto v = parseNumber<double>(field);
      if (!v || !std::isfinite(*v))
        throw error(std::string(kColumnNames[c]) + " \"" + quote(field) + "\" is not a finite number");
      return *v;
    };
    auto integer = [&](Column c) {
      const std::string_view field = fields[*column_of[c]];
      const auto v = parseNumber<std::int64_t>(field);
      if (!v)
        throw error(std::string(kColumnNames[c]) + " \"" + quote(field) + "\" is not an integer");
      return *v;
    };

    GroundTruthFrame f;
    f.frame = integer(kFrame);
    if (f.frame < 0)
      throw error("frame " + std::to_string(f.frame) + " is negative");
    f.stamp = number(kStamp);
    f.pose.x = number(kX);
    f.pose.y = number(kY);
    f.pose.yaw = number(kYaw);
    if (column_of[kLap])
    {
      const std::int64_t lap = integer(kLap);
      if (lap < kUnknownLap || lap > std::numeric_limits<int>::max())
        throw error("lap " + std::to_string(lap) + " must be >= 0, or -1 for unknown");
      f.lap = static_cast<int>(lap);
    }
    const auto [previous, inserted] = line_of_frame.emplace(f.frame, line_number);
    if (!inserted)
      throw error("frame " + std::to_string(f.frame) + " already appeared on line " + std::to_string(previous->second));
    frames.push_back(f);
  }
  if (!have_header)
    throw std::runtime_error("ground truth '" + path + "': no header line (" + std::string(kHeader) +
                             "); the file is empty");

  std::stable_sort(frames.begin(), frames.end(),
                   [](const GroundTruthFrame& l, const GroundTruthFrame& r) { return l.frame < r.frame; });
  return frames;
}

std::vector<GroundTruthFrame> groundTruthAtStamps(const std::vector<FrameRecord>& frames,
                                                  std::vector<StampedPose> trajectory, double max_gap,
                                                  std::size_t* skipped)
{
  if (!(max_gap >= 0.0))
    throw std::invalid_argument("max_gap must be >= 0 s, got " + std::to_string(max_gap));
  std::stable_sort(trajectory.begin(), trajectory.end(),
                   [](const StampedPose& l, const StampedPose& r) { return l.stamp < r.stamp; });

  std::vector<GroundTruthFrame> truth;
  truth.reserve(frames.size());
  std::size_t missing = 0;
  for (const FrameRecord& record : frames)
  {
    // The nearest stamp is the first pose at or after the frame, or the one before it.
    const auto after = std::lower_bound(trajectory.begin(), trajectory.end(), record.stamp,
                                        [](const StampedPose& p, double t) { return p.stamp < t; });
    auto nearest = trajectory.end();
    if (after != trajectory.end())
      nearest = after;
    if (after != trajectory.begin())
    {
      const auto before = std::prev(after);
      if (nearest == trajectory.end() || record.stamp - before->stamp <= nearest->stamp - record.stamp)
        nearest = before;
    }
    if (nearest == trajectory.end() || std::fabs(nearest->stamp - record.stamp) > max_gap)
    {
      ++missing;
      continue;
    }
    GroundTruthFrame f;
    f.frame = record.frame;
    f.stamp = record.stamp;
    f.pose = nearest->pose;
    truth.push_back(f);
  }
  std::stable_sort(truth.begin(), truth.end(),
                   [](const GroundTruthFrame& l, const GroundTruthFrame& r) { return l.frame < r.frame; });
  if (skipped)
    *skipped = missing;
  return truth;
}

}  // namespace omni_topo_slam
