#include "omni_topo_slam/core/storage/map_json.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <set>
#include <stdexcept>
#include <tuple>
#include <unordered_map>
#include <unordered_set>

#include <nlohmann/json.hpp>

#include "omni_topo_slam/core/storage/atomic_file.h"

namespace omni_topo_slam
{
namespace
{
using Json = nlohmann::json;
using OrderedJson = nlohmann::ordered_json;

constexpr const char* kFormatTag = "omni_topo_slam/map";
constexpr std::int64_t kFormatVersion = 1;
/// Edges are short; this many share a line of the file.
constexpr std::size_t kEdgesPerLine = 16;
/// How much of an offending value an error message quotes.
constexpr std::size_t kQuoteLength = 40;

std::runtime_error formatError(const std::string& what)
{
  return std::runtime_error("map JSON: " + what);
}

// ------------------------------------------------------------------------------------------
// Consistency of a snapshot: what both the writer and the reader insist on.
// ------------------------------------------------------------------------------------------

void requireFinite(double value, const std::string& what)
{
  if (!std::isfinite(value))
    throw formatError(what + " is not a finite number");
}

void requireFinitePose(const std::optional<Pose2D>& pose, const std::string& where)
{
  if (!pose)
    return;
  requireFinite(pose->x, where + " pose.x");
  requireFinite(pose->y, where + " pose.y");
  requireFinite(pose->yaw, where + " pose.yaw");
}

std::string nodeName(const PlaceRecord& node)
{
  return "node " + std::to_string(node.id);
}

std::string frameName(const FrameRecord& frame)
{
  return "frame " + std::to_string(frame.frame);
}

/**
 * Checks that nodes, edges and frames describe one map: unique ids, every member and
 * representative is a frame of the map that names this node, every assigned frame is listed
 * by its node, every edge joins two distinct existing nodes once.
 */
void checkConsistency(const MapSnapshot& map)
{
  std::unordered_map<FrameIndex, const FrameRecord*> frames;
  frames.reserve(map.frames.size());
  for (const FrameRecord& frame : map.frames)
  {
    if (frame.frame < 0)
      throw formatError("frame index " + std::to_string(frame.frame) + " is negative");
    if (!frames.emplace(frame.frame, &frame).second)
      throw formatError(frameName(frame) + " appears twice in \"frames\"");
    requireFinite(frame.stamp, frameName(frame) + " stamp");
    requireFinite(frame.similarity, frameName(frame) + " similarity");
    requireFinitePose(frame.pose, frameName(frame));
  }

  std::unordered_set<PlaceId> ids;
  std::unordered_map<FrameIndex, PlaceId> owner;  // frame -> node that lists it
  for (const PlaceRecord& node : map.nodes)
  {
    if (node.id < 0)
      throw formatError("node id " + std::to_string(node.id) + " is negative");
    if (!ids.insert(node.id).second)
      throw formatError(nodeName(node) + " appears twice in \"nodes\"");
    requireFinite(node.min_similarity, nodeName(node) + " min_similarity");
    requireFinitePose(node.pose, nodeName(node));
    if (std::find(node.members.begin(), node.members.end(), node.representative) == node.members.end())
      throw formatError(nodeName(node) + ": representative " + std::to_string(node.representative) +
                        " is not one of its members");
    for (FrameIndex member : node.members)
    {
      const auto frame = frames.find(member);
      if (frame == frames.end())
        throw formatError(nodeName(node) + ": member " + std::to_string(member) + " is not in \"frames\"");
      if (frame->second->node != node.id)
        throw formatError(nodeName(node) + ": member " + std::to_string(member) +
                          " is recorded in \"frames\" as node " + std::to_string(frame->second->node));
      if (!owner.emplace(member, node.id).second)
        throw formatError("frame " + std::to_string(member) + " is a member of node " + std::to_string(owner[member]) +
                          " and of node " + std::to_string(node.id));
    }
  }

  for (const FrameRecord& frame : map.frames)
  {
    if (frame.node == kNoPlace)
      continue;
    if (!ids.count(frame.node))
      throw formatError(frameName(frame) + " names node " + std::to_string(frame.node) + ", which is not in \"nodes\"");
    if (!owner.count(frame.frame))
      throw formatError(frameName(frame) + " names node " + std::to_string(frame.node) +
                        ", which does not list it as a member");
  }

  std::set<std::pair<PlaceId, PlaceId>> edges;
  for (const EdgeRecord& edge : map.edges)
  {
    const std::string name = "edge [" + std::to_string(edge.a) + ", " + std::to_string(edge.b) + "]";
    if (edge.a == edge.b)
      throw formatError(name + " joins a node to itself");
    if (!ids.count(edge.a) || !ids.count(edge.b))
      throw formatError(name + " names a node that is not in \"nodes\"");
    if (edge.traversals < 1)
      throw formatError(name + " has traversal count " + std::to_string(edge.traversals) + " (must be >= 1)");
    if (!edges.emplace(std::min(edge.a, edge.b), std::max(edge.a, edge.b)).second)
      throw formatError(name + " appears twice");
  }
}

// ------------------------------------------------------------------------------------------
// Writing
// ------------------------------------------------------------------------------------------

OrderedJson poseToJson(const Pose2D& pose)
{
  OrderedJson j;
  j["x"] = pose.x;
  j["y"] = pose.y;
  j["yaw"] = pose.yaw;
  return j;
}

OrderedJson nodeToJson(const PlaceRecord& node)
{
  OrderedJson j;
  j["id"] = node.id;
  j["representative"] = node.representative;
  j["members"] = node.members;
  j["min_similarity"] = node.min_similarity;
  // Optional keys are written only when they carry information.
  if (!node.label.empty())
    j["label"] = node.label;
  if (node.session != 0)
    j["session"] = node.session;
  if (node.pose)
    j["pose"] = poseToJson(*node.pose);
  return j;
}

OrderedJson frameToJson(const FrameRecord& frame)
{
  OrderedJson j;
  j["frame"] = frame.frame;
  j["stamp"] = frame.stamp;
  j["node"] = frame.node;
  j["similarity"] = frame.similarity;
  j["new_place"] = frame.new_place;
  j["loop_closure"] = frame.loop_closure;
  j["low_confidence"] = frame.low_confidence;
  if (frame.pose)
    j["pose"] = poseToJson(*frame.pose);
  return j;
}

/// Compact one-line dump; invalid UTF-8 in a label is replaced rather than failing the save.
std::string dumpCompact(const OrderedJson& j)
{
  return j.dump(-1, ' ', false, OrderedJson::error_handler_t::replace);
}

/// Appends `"key": [` + one element per line + `]` (elements already serialised).
void appendArray(std::string& out, const std::string& key, const std::vector<std::string>& items, std::size_t per_line,
                 bool last)
{
  out += " \"" + key + "\": [";
  for (std::size_t i = 0; i < items.size(); ++i)
  {
    if (i % per_line == 0)
      out += "\n  ";
    out += items[i];
    if (i + 1 < items.size())
      out += i % per_line == per_line - 1 ? "," : ", ";
  }
  out += items.empty() ? "]" : "\n ]";
  out += last ? "}\n" : ",\n";
}

// ------------------------------------------------------------------------------------------
// Reading: every accessor names the key and the element it was looking at.
// ------------------------------------------------------------------------------------------

std::string describe(const Json& value)
{
  std::string text = value.dump(-1, ' ', false, Json::error_handler_t::replace);
  if (text.size() > kQuoteLength)
    text = text.substr(0, kQuoteLength) + "...";
  return std::string(value.type_name()) + " " + text;
}

const Json& requireKey(const Json& object, const char* key, const std::string& where)
{
  const auto it = object.find(key);
  if (it == object.end())
    throw formatError(where + " has no key \"" + key + "\"");
  return *it;
}

const Json* optionalKey(const Json& object, const char* key)
{
  const auto it = object.find(key);
  return it == object.end() ? nullptr : &*it;
}

std::int64_t asInteger(const Json& value, const std::string& what)
{
  if (value.is_number_integer())
  {
    if (value.is_number_unsigned() &&
        value.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
      throw formatError(what + " is out of range: " + describe(value));
    return value.get<std::int64_t>();
  }
  // Writers in other languages sometimes emit 7.0 for 7: accept integral floats.
  if (value.is_number_float())
  {
    const double v = value.get<double>();
    if (std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 9.0e15)
      return static_cast<std::int64_t>(v);
  }
  throw formatError(what + " must be an integer, got " + describe(value));
}

PlaceId asPlaceId(const Json& value, const std::string& what)
{
  const std::int64_t v = asInteger(value, what);
  if (v < std::numeric_limits<PlaceId>::min() || v > std::numeric_limits<PlaceId>::max())
    throw formatError(what + " is out of range for a place id: " + std::to_string(v));
  return static_cast<PlaceId>(v);
}

double asNumber(const Json& value, const std::string& what)
{
  if (!value.is_number())
    throw formatError(what + " must be a number, got " + describe(value));
  return value.get<double>();
}

bool asBool(const Json& value, const std::string& what)
{
  if (!value.is_boolean())
    throw formatError(what + " must be true or false, got " + describe(value));
  return value.get<bool>();
}

const Json& asArray(const Json& value, const std::string& what)
{
  if (!value.is_array())
    throw formatError(what + " must be an array, got " + describe(value));
  return value;
}

const Json& asObject(const Json& value, const std::string& what)
{
  if (!value.is_object())
    throw formatError(what + " must be an object, got " + describe(value));
  return value;
}

std::optional<Pose2D> poseFromJson(const Json& object, const std::string& where)
{
  const Json* pose = optionalKey(object, "pose");
  if (!pose || pose->is_null())
    return std::nullopt;
  const std::string what = where + " \"pose\"";
  asObject(*pose, what);
  Pose2D result;
  result.x = asNumber(requireKey(*pose, "x", what), what + ".x");
  result.y = asNumber(requireKey(*pose, "y", what), what + ".y");
  result.yaw = asNumber(requireKey(*pose, "yaw", what), what + ".yaw");
  return result;
}

PlaceRecord nodeFromJson(const Json& j, const std::string& where)
{
  asObject(j, where);
  PlaceRecord node;
  node.id = asPlaceId(requireKey(j, "id", where), where + " \"id\"");
  const std::string name = where + " (id " + std::to_string(node.id) + ")";
  node.representative = asInteger(requireKey(j, "representative", name), name + " \"representative\"");
  const Json& members = asArray(requireKey(j, "members", name), name + " \"members\"");
  node.members.reserve(members.size());
  for (std::size_t i = 0; i < members.size(); ++i)
    node.members.push_back(asInteger(members[i], name + " \"members\"[" + std::to_string(i) + "]"));
  node.min_similarity = asNumber(requireKey(j, "min_similarity", name), name + " \"min_similarity\"");
  if (const Json* label = optionalKey(j, "label"))
  {
    if (!label->is_string())
      throw formatError(name + " \"label\" must be a string, got " + describe(*label));
    node.label = label->get<std::string>();
  }
  if (const Json* session = optionalKey(j, "session"))
  {
    const std::int64_t s = asInteger(*session, name + " \"session\"");
    if (s < 0 || s > std::numeric_limits<int>::max())
      throw formatError(name + " \"session\" must be in [0, " + std::to_string(std::numeric_limits<int>::max()) +
                        "], got " + std::to_string(s));
    node.session = static_cast<int>(s);
  }
  node.pose = poseFromJson(j, name);
  return node;
}

FrameRecord frameFromJson(const Json& j, const std::string& where)
{
  asObject(j, where);
  FrameRecord frame;
  frame.frame = asInteger(requireKey(j, "frame", where), where + " \"frame\"");
  const std::string name = where + " (frame " + std::to_string(frame.frame) + ")";
  frame.stamp = asNumber(requireKey(j, "stamp", name), name + " \"stamp\"");
  frame.node = asPlaceId(requireKey(j, "node", name), name + " \"node\"");
  if (const Json* v = optionalKey(j, "similarity"))
    frame.similarity = asNumber(*v, name + " \"similarity\"");
  if (const Json* v = optionalKey(j, "new_place"))
    frame.new_place = asBool(*v, name + " \"new_place\"");
  if (const Json* v = optionalKey(j, "loop_closure"))
    frame.loop_closure = asBool(*v, name + " \"loop_closure\"");
  if (const Json* v = optionalKey(j, "low_confidence"))
    frame.low_confidence = asBool(*v, name + " \"low_confidence\"");
  frame.pose = poseFromJson(j, name);
  return frame;
}

void readEdges(const Json& root, MapSnapshot& map)
{
  const Json& edges = asArray(requireKey(root, "edges", "the map"), "\"edges\"");
  map.edges.reserve(edges.size());
  for (std::size_t i = 0; i < edges.size(); ++i)
  {
    const std::string where = "\"edges\"[" + std::to_string(i) + "]";
    const Json& pair = asArray(edges[i], where);
    if (pair.size() != 2)
      throw formatError(where + " must hold two node ids, got " + describe(pair));
    EdgeRecord edge;
    const PlaceId a = asPlaceId(pair[0], where + "[0]");
    const PlaceId b = asPlaceId(pair[1], where + "[1]");
    edge.a = std::min(a, b);
    edge.b = std::max(a, b);
    map.edges.push_back(edge);
  }
  if (const Json* traversals = optionalKey(root, "edge_traversals"))
  {
    asArray(*traversals, "\"edge_traversals\"");
    if (traversals->size() != edges.size())
      throw formatError("\"edge_traversals\" has " + std::to_string(traversals->size()) + " entries for " +
                        std::to_string(edges.size()) + " edges");
    for (std::size_t i = 0; i < edges.size(); ++i)
    {
      const std::int64_t n = asInteger((*traversals)[i], "\"edge_traversals\"[" + std::to_string(i) + "]");
      if (n < 1 || n > std::numeric_limits<int>::max())
        throw formatError("\"edge_traversals\"[" + std::to_string(i) + "] must be >= 1, got " + std::to_string(n));
      map.edges[i].traversals = static_cast<int>(n);
    }
  }
}

}  // namespace

std::string mapToJson(const MapSnapshot& map)
{
  checkConsistency(map);

  std::vector<std::string> nodes, edges, traversals, frames;
  nodes.reserve(map.nodes.size());
  for (const PlaceRecord& node : map.nodes)
    nodes.push_back(dumpCompact(nodeToJson(node)));
  edges.reserve(map.edges.size());
  traversals.reserve(map.edges.size());
  for (const EdgeRecord& edge : map.edges)
  {
    edges.push_back("[" + std::to_string(std::min(edge.a, edge.b)) + ", " + std::to_string(std::max(edge.a, edge.b)) +
                    "]");
    traversals.push_back(std::to_string(edge.traversals));
  }
  frames.reserve(map.frames.size());
  for (const FrameRecord& frame : map.frames)
    frames.push_back(dumpCompact(frameToJson(frame)));

  // One node / frame per line keeps big maps readable and diffable.
  std::string out =
      "{\"format\": \"" + std::string(kFormatTag) + "\", \"version\": " + std::to_string(kFormatVersion) + ",\n";
  appendArray(out, "nodes", nodes, 1, false);
  appendArray(out, "edges", edges, kEdgesPerLine, false);
  appendArray(out, "edge_traversals", traversals, kEdgesPerLine, false);
  appendArray(out, "frames", frames, 1, true);
  return out;
}

MapSnapshot mapFromJson(const std::string& text)
{
  if (text.find_first_not_of(" \t\r\n") == std::string::npos)
    throw formatError("the text is empty");
  Json root;
  try
  {
    root = Json::parse(text);
  }
  catch (const Json::parse_error& e)
  {
    throw formatError(std::string("not valid JSON (") + e.what() + ")");
  }
  catch (const Json::exception& e)  // out_of_range: a number beyond a double, e.g. 1e999
  {
    throw formatError(std::string("a number is out of range (") + e.what() + ")");
  }
  if (!root.is_object())
    throw formatError("the top level must be an object, got " + describe(root));

  const Json& format = requireKey(root, "format", "the map");
  if (!format.is_string() || format.get<std::string>() != kFormatTag)
    throw formatError("\"format\" must be \"" + std::string(kFormatTag) + "\", got " + describe(format) +
                      " (not an omni_topo_slam map)");
  const std::int64_t version = asInteger(requireKey(root, "version", "the map"), "\"version\"");
  if (version != kFormatVersion)
    throw formatError("unsupported version " + std::to_string(version) + " (this reader supports version " +
                      std::to_string(kFormatVersion) + ")");

  MapSnapshot map;
  const Json& nodes = asArray(requireKey(root, "nodes", "the map"), "\"nodes\"");
  map.nodes.reserve(nodes.size());
  for (std::size_t i = 0; i < nodes.size(); ++i)
    map.nodes.push_back(nodeFromJson(nodes[i], "\"nodes\"[" + std::to_string(i) + "]"));
  readEdges(root, map);
  const Json& frames = asArray(requireKey(root, "frames", "the map"), "\"frames\"");
  map.frames.reserve(frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i)
    map.frames.push_back(frameFromJson(frames[i], "\"frames\"[" + std::to_string(i) + "]"));

  // Establish the snapshot's ordering contract whatever order the file used.
  std::sort(map.nodes.begin(), map.nodes.end(), [](const PlaceRecord& l, const PlaceRecord& r) { return l.id < r.id; });
  for (PlaceRecord& node : map.nodes)
  {
    std::sort(node.members.begin(), node.members.end());
    const auto repeated = std::adjacent_find(node.members.begin(), node.members.end());
    if (repeated != node.members.end())
      throw formatError(nodeName(node) + " lists member " + std::to_string(*repeated) + " twice");
  }
  std::sort(map.edges.begin(), map.edges.end(),
            [](const EdgeRecord& l, const EdgeRecord& r) { return std::tie(l.a, l.b) < std::tie(r.a, r.b); });
  std::sort(map.frames.begin(), map.frames.end(),
            [](const FrameRecord& l, const FrameRecord& r) { return l.frame < r.frame; });
  checkConsistency(map);
  return map;
}

void writeMapJson(const MapSnapshot& map, const std::string& path)
{
  std::string text;
  try
  {
    text = mapToJson(map);
  }
  catch (const std::runtime_error& e)
  {
    throw std::runtime_error("cannot write map '" + path + "': " + e.what());
  }
  writeFileAtomically(path, text);
}

MapSnapshot readMapJson(const std::string& path)
{
  const std::string text = readFile(path);
  try
  {
    return mapFromJson(text);
  }
  catch (const std::runtime_error& e)
  {
    throw std::runtime_error("cannot read map '" + path + "': " + e.what());
  }
}

}  // namespace omni_topo_slam
