// Map JSON and ground-truth CSV: round trips, refusals with clear messages, atomic writes.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "../support/temp_folder.h"
#include "omni_topo_slam/core/storage/atomic_file.h"
#include "omni_topo_slam/core/storage/map_json.h"
#include "omni_topo_slam/eval/ground_truth.h"

namespace omni_topo_slam
{
namespace
{
namespace fs = std::filesystem;
using test_support::TempFolder;

void writeText(const std::string& path, const std::string& text)
{
  std::ofstream out(path, std::ios::binary);
  out << text;
}

/// A small map that uses every field, optional ones included.
MapSnapshot fullMap()
{
  MapSnapshot map;
  PlaceRecord a;
  a.id = 0;
  a.representative = 2;
  a.members = { 0, 2, 5 };
  a.min_similarity = 0.3125;
  a.label = "kitchen \"door\"";
  a.session = 2;
  a.pose = Pose2D{ 1.5, -2.25, 0.1 };
  PlaceRecord b;
  b.id = 3;
  b.representative = 3;
  b.members = { 3 };
  b.min_similarity = 1.0;
  map.nodes = { a, b };
  map.edges = { EdgeRecord{ 0, 3, 4 } };
  const double base = 1290000000.2;
  for (FrameIndex f : { 0, 2, 3, 5 })
  {
    FrameRecord r;
    r.frame = f;
    r.stamp = base + 0.2 * static_cast<double>(f);
    r.node = f == 3 ? 3 : 0;
    r.similarity = 0.1 * static_cast<double>(f) + 0.01;
    r.new_place = f == 0 || f == 3;
    r.loop_closure = f == 5;
    r.low_confidence = f == 2;
    if (f != 3)
      r.pose = Pose2D{ 0.5 * static_cast<double>(f), 3.0, -1.0 };
    map.frames.push_back(r);
  }
  // Frame 7 was processed but assigned no place.
  FrameRecord lost;
  lost.frame = 7;
  lost.stamp = base + 1.4;
  map.frames.push_back(lost);
  return map;
}

void expectPoseEq(const std::optional<Pose2D>& expected, const std::optional<Pose2D>& actual)
{
  ASSERT_EQ(expected.has_value(), actual.has_value());
  if (!expected)
    return;
  EXPECT_EQ(expected->x, actual->x);
  EXPECT_EQ(expected->y, actual->y);
  EXPECT_EQ(expected->yaw, actual->yaw);
}

void expectMapEq(const MapSnapshot& expected, const MapSnapshot& actual)
{
  ASSERT_EQ(expected.nodes.size(), actual.nodes.size());
  for (std::size_t i = 0; i < expected.nodes.size(); ++i)
  {
    const PlaceRecord& e = expected.nodes[i];
    const PlaceRecord& a = actual.nodes[i];
    EXPECT_EQ(e.id, a.id);
    EXPECT_EQ(e.representative, a.representative);
    EXPECT_EQ(e.members, a.members);
    EXPECT_EQ(e.min_similarity, a.min_similarity);
    EXPECT_EQ(e.label, a.label);
    EXPECT_EQ(e.session, a.session);
    expectPoseEq(e.pose, a.pose);
  }
  ASSERT_EQ(expected.edges.size(), actual.edges.size());
  for (std::size_t i = 0; i < expected.edges.size(); ++i)
  {
    EXPECT_EQ(expected.edges[i].a, actual.edges[i].a);
    EXPECT_EQ(expected.edges[i].b, actual.edges[i].b);
    EXPECT_EQ(expected.edges[i].traversals, actual.edges[i].traversals);
  }
  ASSERT_EQ(expected.frames.size(), actual.frames.size());
  for (std::size_t i = 0; i < expected.frames.size(); ++i)
  {
    const FrameRecord& e = expected.frames[i];
    const FrameRecord& a = actual.frames[i];
    EXPECT_EQ(e.frame, a.frame);
    EXPECT_EQ(e.stamp, a.stamp);
    EXPECT_EQ(e.node, a.node);
    EXPECT_EQ(e.similarity, a.similarity);
    EXPECT_EQ(e.new_place, a.new_place);
    EXPECT_EQ(e.loop_closure, a.loop_closure);
    EXPECT_EQ(e.low_confidence, a.low_confidence);
    expectPoseEq(e.pose, a.pose);
  }
}

/// Expects `text` to be refused with a message containing `fragment`.
void expectRefused(const std::string& text, const std::string& fragment)
{
  try
  {
    mapFromJson(text);
    ADD_FAILURE() << "accepted: " << text;
  }
  catch (const std::runtime_error& e)
  {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos)
        << "message \"" << e.what() << "\" lacks \"" << fragment << "\"";
  }
}

const char* const kMinimal = R"({"format": "omni_topo_slam/map", "version": 1,
 "nodes":  [{"id": 0, "representative": 7, "members": [0, 7], "min_similarity": 0.31},
            {"id": 1, "representative": 1, "members": [1], "min_similarity": 1.0}],
 "edges":  [[1, 0]],
 "frames": [{"frame": 7, "stamp": 1290000001.6, "node": 0},
            {"frame": 0, "stamp": 1290000000.2, "node": 0},
            {"frame": 1, "stamp": 1290000000.4, "node": 1}]})";

TEST(MapJson, RoundTripKeepsEveryField)
{
  const MapSnapshot map = fullMap();
  expectMapEq(map, mapFromJson(mapToJson(map)));
}

TEST(MapJson, FileRoundTripKeepsEveryField)
{
  TempFolder dir;
  const MapSnapshot map = fullMap();
  writeMapJson(map, dir / "map.json");
  expectMapEq(map, readMapJson(dir / "map.json"));
  EXPECT_EQ(1u, dir.entries().size()) << "a temporary file was left behind";
}

TEST(MapJson, AcceptsTheMinimalFormAndNormalisesOrder)
{
  const MapSnapshot map = mapFromJson(kMinimal);
  ASSERT_EQ(2u, map.nodes.size());
  EXPECT_EQ(7, map.nodes[0].representative);
  EXPECT_EQ((std::vector<FrameIndex>{ 0, 7 }), map.nodes[0].members);
  ASSERT_EQ(1u, map.edges.size());
  EXPECT_EQ(0, map.edges[0].a);  // [1, 0] stored as a < b
  EXPECT_EQ(1, map.edges[0].b);
  EXPECT_EQ(1, map.edges[0].traversals);
  ASSERT_EQ(3u, map.frames.size());
  EXPECT_EQ(0, map.frames[0].frame);  // frames sorted by index
  EXPECT_EQ(1, map.frames[1].frame);
  EXPECT_EQ(7, map.frames[2].frame);
  EXPECT_DOUBLE_EQ(1290000001.6, map.frames[2].stamp);
  EXPECT_FALSE(map.frames[2].pose.has_value());
  EXPECT_TRUE(map.nodes[0].label.empty());
  EXPECT_EQ(0, map.nodes[0].session);
}

TEST(MapJson, FindPlaceLooksUpById)
{
  const MapSnapshot map = mapFromJson(mapToJson(fullMap()));
  ASSERT_NE(nullptr, map.findPlace(3));
  EXPECT_EQ(3, map.findPlace(3)->id);
  EXPECT_EQ(0, map.findPlace(0)->id);
  EXPECT_EQ(nullptr, map.findPlace(1));
  MapSnapshot unordered = map;
  std::swap(unordered.nodes[0], unordered.nodes[1]);
  ASSERT_NE(nullptr, unordered.findPlace(0));
  EXPECT_EQ(0, unordered.findPlace(0)->id);
}

TEST(MapJson, RefusesTextThatIsNotJson)
{
  expectRefused("this is a plain text file\nwith two lines\n", "not valid JSON");
  expectRefused("", "empty");
}

TEST(MapJson, RefusesTruncatedJson)
{
  const std::string text = mapToJson(fullMap());
  expectRefused(text.substr(0, text.size() / 2), "not valid JSON");
}

// Found by fuzz/fuzz_map_json: the parser's out_of_range for a number beyond a double escaped as
// an exception that is not a std::runtime_error.
TEST(MapJson, RefusesNumbersBeyondADouble)
{
  expectRefused(R"({"format": "omni_topo_slam/map", "version": 1, "nodes": [], "edges": [],
                   "frames": [{"frame": 0, "stamp": 0.76315e8947368421, "node": 0}]})",
                "out of range");
  expectRefused(R"({"format": "omni_topo_slam/map", "version": 1e999, "nodes": [], "edges": [], "frames": []})",
                "out of range");
}

TEST(MapJson, RefusesWrongFormatAndVersion)
{
  std::string wrong_version = kMinimal;
  wrong_version.replace(wrong_version.find("\"version\": 1"), 12, "\"version\": 2");
  expectRefused(wrong_version, "unsupported version 2");
  std::string wrong_tag = kMinimal;
  wrong_tag.replace(wrong_tag.find("omni_topo_slam/map"), 18, "other/map");
  expectRefused(wrong_tag, "\"format\"");
  expectRefused(R"({"nodes": [], "edges": [], "frames": []})", "no key \"format\"");
  expectRefused("[1, 2, 3]", "top level must be an object");
}

TEST(MapJson, RefusesMissingKeysAndWrongTypes)
{
  const std::string head = R"({"format": "omni_topo_slam/map", "version": 1, )";
  expectRefused(head + R"("nodes": [], "edges": []})", "no key \"frames\"");
  expectRefused(head + R"("nodes": {}, "edges": [], "frames": []})", "\"nodes\" must be an array");
  expectRefused(head + R"("nodes": [{"id": 0, "members": [0], "min_similarity": 1}], "edges": [],
                          "frames": [{"frame": 0, "stamp": 1, "node": 0}]})",
                "no key \"representative\"");
  expectRefused(head + R"("nodes": [], "edges": [], "frames": [{"frame": "zero", "stamp": 1, "node": -1}]})",
                "\"frame\" must be an integer");
  expectRefused(head + R"("nodes": [], "edges": [], "frames": [{"frame": 0, "stamp": "noon", "node": -1}]})",
                "\"stamp\" must be a number");
  expectRefused(head + R"("nodes": [], "edges": [], "frames": [{"frame": 0, "stamp": 1, "node": -1,
                          "loop_closure": 1}]})",
                "\"loop_closure\" must be true or false");
  expectRefused(head + R"("nodes": [], "edges": [[0]], "frames": []})", "must hold two node ids");
}

TEST(MapJson, RefusesMembersThatAreNotFrames)
{
  const std::string head = R"({"format": "omni_topo_slam/map", "version": 1, "edges": [], )";
  expectRefused(head + R"("nodes": [{"id": 0, "representative": 0, "members": [0, 9], "min_similarity": 1}],
                          "frames": [{"frame": 0, "stamp": 1, "node": 0}]})",
                "member 9 is not in \"frames\"");
  expectRefused(head + R"("nodes": [{"id": 0, "representative": 4, "members": [0], "min_similarity": 1}],
                          "frames": [{"frame": 0, "stamp": 1, "node": 0}]})",
                "representative 4 is not one of its members");
  expectRefused(head + R"("nodes": [{"id": 0, "representative": 0, "members": [0], "min_similarity": 1}],
                          "frames": [{"frame": 0, "stamp": 1, "node": 0}, {"frame": 1, "stamp": 2, "node": 0}]})",
                "does not list it as a member");
  expectRefused(R"({"format": "omni_topo_slam/map", "version": 1, "edges": [[0, 5]],
                   "nodes": [{"id": 0, "representative": 0, "members": [0], "min_similarity": 1}],
                   "frames": [{"frame": 0, "stamp": 1, "node": 0}]})",
                "names a node that is not in \"nodes\"");
}

TEST(MapJson, WriterRefusesAnInconsistentMapAndKeepsTheOldFile)
{
  TempFolder dir;
  const std::string path = dir / "map.json";
  writeMapJson(fullMap(), path);
  const std::string before = readFile(path);

  MapSnapshot broken = fullMap();
  broken.nodes[0].members.push_back(42);  // not a frame
  EXPECT_THROW(writeMapJson(broken, path), std::runtime_error);
  EXPECT_EQ(before, readFile(path));
  EXPECT_EQ(1u, dir.entries().size());
}

TEST(MapJson, FailedWriteLeavesNothingBehind)
{
  TempFolder dir;
  EXPECT_THROW(writeMapJson(fullMap(), dir / "missing_folder/map.json"), std::runtime_error);
  EXPECT_EQ(0u, dir.entries().size());
  // A folder in the way of the target: the rename fails, the folder survives, no temp file stays.
  fs::create_directory(dir / "taken");
  EXPECT_THROW(writeMapJson(fullMap(), dir / "taken"), std::runtime_error);
  EXPECT_TRUE(fs::is_directory(dir / "taken"));
  EXPECT_EQ(1u, dir.entries().size());
}

TEST(MapJson, ReadErrorsNameTheFile)
{
  TempFolder dir;
  const std::string path = dir / "notes.txt";
  writeText(path, "shopping list: eggs\n");
  try
  {
    readMapJson(path);
    ADD_FAILURE() << "a text file was accepted";
  }
  catch (const std::runtime_error& e)
  {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_THROW(readMapJson(dir / "absent.json"), std::runtime_error);
}

// ---------------------------------------------------------------------------------------------
// Ground-truth CSV
// ---------------------------------------------------------------------------------------------

std::string firstErrorOf(const std::string& csv_text)
{
  TempFolder dir;
  writeText(dir / "gt.csv", csv_text);
  try
  {
    readGroundTruthCsv(dir / "gt.csv");
  }
  catch (const std::runtime_error& e)
  {
    return e.what();
  }
  return "";
}

TEST(GroundTruthCsv, RoundTripIsExact)
{
  TempFolder dir;
  std::vector<GroundTruthFrame> frames;
  for (int i = 0; i < 5; ++i)
  {
    GroundTruthFrame f;
    f.frame = 3 * i;
    f.stamp = 1290000000.2 + 0.2 * i;
    f.pose = Pose2D{ 0.1 * i - 7.0, 1.0 / 3.0 * i, 3.14159 - i };
    f.lap = i < 3 ? 0 : 1;
    frames.push_back(f);
  }
  writeGroundTruthCsv(frames, dir / "gt.csv");
  const std::vector<GroundTruthFrame> read = readGroundTruthCsv(dir / "gt.csv");
  ASSERT_EQ(frames.size(), read.size());
  for (std::size_t i = 0; i < frames.size(); ++i)
  {
    EXPECT_EQ(frames[i].frame, read[i].frame);
    EXPECT_EQ(frames[i].stamp, read[i].stamp);
    EXPECT_EQ(frames[i].pose.x, read[i].pose.x);
    EXPECT_EQ(frames[i].pose.y, read[i].pose.y);
    EXPECT_EQ(frames[i].pose.yaw, read[i].pose.yaw);
    EXPECT_EQ(frames[i].lap, read[i].lap);
  }
  EXPECT_EQ("frame,stamp_sec,x,y,yaw,lap\n", readFile(dir / "gt.csv").substr(0, 28));
}

TEST(GroundTruthCsv, LapColumnIsOptionalAndColumnsMayBeReordered)
{
  TempFolder dir;
  writeText(dir / "gt.csv", "x, y, yaw, frame, stamp_sec\r\n1.5,2,0,4,10.5\r\n\r\n-1,0,0,2,10.1\r\n");
  const std::vector<GroundTruthFrame> read = readGroundTruthCsv(dir / "gt.csv");
  ASSERT_EQ(2u, read.size());
  EXPECT_EQ(2, read[0].frame);  // sorted by frame
  EXPECT_EQ(-1.0, read[0].pose.x);
  EXPECT_EQ(4, read[1].frame);
  EXPECT_EQ(1.5, read[1].pose.x);
  EXPECT_EQ(2.0, read[1].pose.y);
  EXPECT_EQ(10.5, read[1].stamp);
  EXPECT_EQ(-1, read[1].lap);
}

TEST(GroundTruthCsv, ErrorsNameTheLine)
{
  EXPECT_NE(std::string::npos, firstErrorOf("0,1.0,2,3,0,0\n").find("line 1")) << "a header is required";
  const std::string bad_number = firstErrorOf("frame,stamp_sec,x,y,yaw,lap\n0,1,2,3,0,0\n1,1.2,abc,3,0,0\n");
  EXPECT_NE(std::string::npos, bad_number.find("line 3")) << bad_number;
  EXPECT_NE(std::string::npos, bad_number.find("x \"abc\"")) << bad_number;
  const std::string short_row = firstErrorOf("frame,stamp_sec,x,y,yaw\n0,1,2,3\n");
  EXPECT_NE(std::string::npos, short_row.find("line 2")) << short_row;
  const std::string repeated = firstErrorOf("frame,stamp_sec,x,y,yaw\n5,1,2,3,0\n\n5,2,2,3,0\n");
  EXPECT_NE(std::string::npos, repeated.find("line 4")) << repeated;
  EXPECT_NE(std::string::npos, repeated.find("line 2")) << repeated;
  EXPECT_NE(std::string::npos, firstErrorOf("").find("no header"));
  EXPECT_NE(std::string::npos, firstErrorOf("frame,stamp_sec,x,y,yaw\n1,nan,0,0,0\n").find("line 2"));
}

TEST(GroundTruthAtStamps, TakesTheNearestPoseAndSkipsFarFrames)
{
  std::vector<FrameRecord> frames(4);
  const double stamps[] = { 10.04, 10.26, 20.0, 9.0 };
  for (std::size_t i = 0; i < frames.size(); ++i)
  {
    frames[i].frame = static_cast<FrameIndex>(i);
    frames[i].stamp = stamps[i];
  }
  std::vector<StampedPose> odometry;
  for (int k = 0; k <= 10; ++k)  // 10.0 .. 11.0 s every 0.1 s, x = 10 * t
    odometry.push_back({ 10.0 + 0.1 * k, Pose2D{ 100.0 + k, 0.0, 0.0 } });
  std::reverse(odometry.begin(), odometry.end());  // order must not matter
  std::size_t skipped = 0;
  const std::vector<GroundTruthFrame> truth = groundTruthAtStamps(frames, odometry, 0.5, &skipped);
  ASSERT_EQ(2u, truth.size());
  EXPECT_EQ(0, truth[0].frame);
  EXPECT_EQ(100.0, truth[0].pose.x);  // 10.04 is nearest 10.0
  EXPECT_EQ(10.04, truth[0].stamp);   // the frame keeps its own stamp
  EXPECT_EQ(1, truth[1].frame);
  EXPECT_EQ(103.0, truth[1].pose.x);  // 10.26 is nearest 10.3
  EXPECT_EQ(2u, skipped);             // 20.0 and 9.0 are more than 0.5 s from any pose
  EXPECT_THROW(groundTruthAtStamps(frames, odometry, -1.0), std::invalid_argument);
}

}  // namespace
}  // namespace omni_topo_slam
