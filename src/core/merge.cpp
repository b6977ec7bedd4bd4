#include "omni_topo_slam/core/merge.h"

#include <algorithm>
#include <set>
#include <stdexcept>

#include "omni_topo_slam/core/log.h"

namespace omni_topo_slam
{
namespace
{
std::pair<FrameIndex, FrameIndex> ordered(FrameIndex a, FrameIndex b)
{
  return a < b ? std::make_pair(a, b) : std::make_pair(b, a);
}

/// The image size of a map's features (empty if it has none).
cv::Size imageSizeOf(const FeatureMap& features)
{
  for (const auto& entry : features)
    return cv::Size(entry.second->features().image_width, entry.second->features().image_height);
  return cv::Size();
}

/// The place of `state` with this id (it must be there).
PlaceRecord& placeIn(MapState& state, PlaceId id)
{
  for (PlaceRecord& p : state.snapshot.nodes)
  {
    if (p.id == id)
      return p;
  }
  throw std::logic_error(concat("mergeMaps: no place ", id));
}

/// Session records 0 .. last: those given, the missing ones without a stamp.
std::vector<SessionRecord> allSessions(const std::vector<SessionRecord>& given, int last)
{
  std::map<int, SessionRecord> by_id;
  for (const SessionRecord& s : given)
    by_id[s.id] = s;
  std::vector<SessionRecord> out;
  for (int s = 0; s <= last; ++s)
  {
    const auto it = by_id.find(s);
    out.push_back(it != by_id.end() ? it->second : SessionRecord{ s, std::nullopt, "" });
  }
  return out;
}

/// The last session a map uses: its recorded one, or the largest of its places'.
int lastSession(const MapState& state, const std::vector<SessionRecord>& sessions)
{
  // An empty session (a map continued, nothing mapped yet) has no row and no place: not counted,
  // unless the map records no session at all (a map in memory).
  int last = sessions.empty() ? state.session : 0;
  for (const SessionRecord& s : sessions)
    last = std::max(last, s.id);
  for (const PlaceRecord& p : state.snapshot.nodes)
    last = std::max(last, p.session);
  return last;
}
}  // namespace

std::string MergeReport::summary() const
{
  return concat("joined ", places_joined, " places into known ones, added ", places_added, " places, ", sessions_added,
                " sessions, ", frames_added, " frames");
}

MergedMap mergeMaps(const Pipeline& base, const std::vector<SessionRecord>& base_sessions, const StoredMap& other,
                    const Thumbnails& other_thumbnails, const MergeOptions& options, const MergeProgress& progress)
{
  const Params& params = base.params();
  MergedMap out;
  out.state = base.state();
  MapState& merged = out.state;
  MergeReport& report = out.report;

  const cv::Size size_a = imageSizeOf(merged.features);
  const cv::Size size_b = imageSizeOf(other.features);
  if (!size_a.empty() && !size_b.empty() && size_a != size_b)
    throw std::invalid_argument(concat("the maps were built from images of different sizes (", size_a.width, "x",
                                       size_a.height, " and ", size_b.width, "x", size_b.height,
                                       "): their features cannot be compared"));

  // Sessions: A's (each with a robot), then B's after A's last.
  const bool a_empty = merged.snapshot.frames.empty() && merged.snapshot.nodes.empty();
  const int a_last = a_empty ? -1 : lastSession(merged, base_sessions);
  if (a_last >= 0)
    out.sessions = allSessions(base_sessions, a_last);
  for (SessionRecord& s : out.sessions)
  {
    if (s.robot.empty())
      s.robot = options.base_robot;
  }
  const bool b_empty = other.snapshot.frames.empty() && other.snapshot.nodes.empty();
  if (b_empty)
    return out;
  const int session_offset = a_last + 1;
  for (SessionRecord s : allSessions(other.sessions, lastSession(other, other.sessions)))
  {
    s.id += session_offset;
    s.robot = !options.robot.empty() ? options.robot : !s.robot.empty() ? s.robot : options.other_default_robot;
    out.sessions.push_back(s);
    ++report.sessions_added;
  }
  merged.session = out.sessions.back().id;

  // Frames: B's after A's last, in their order.
  FrameIndex b_first = other.snapshot.frames.empty() ? 0 : other.snapshot.frames.front().frame;
  for (const FrameRecord& f : other.snapshot.frames)
    b_first = std::min(b_first, f.frame);
  const FrameIndex next = merged.snapshot.frames.empty() ? 0 : merged.snapshot.frames.back().frame + 1;
  const FrameIndex offset = next - b_first;
  const auto renumber = [offset](FrameIndex f) { return f + offset; };
  report.first_frame = other.snapshot.frames.empty() ? -1 : next;
  report.frames_added = other.snapshot.frames.size();

  // The neighbours of A's places (for the evidence rule).
  std::map<PlaceId, std::set<PlaceId>> neighbours;
  for (const EdgeRecord& e : merged.snapshot.edges)
  {
    neighbours[e.a].insert(e.b);
    neighbours[e.b].insert(e.a);
  }
  const auto near = [&neighbours](PlaceId a, PlaceId b) {
    if (a == b)
      return true;
    const auto it = neighbours.find(a);
    return it != neighbours.end() && it->second.count(b) > 0;
  };

  // Decide every kept view of B against A's map as it was (B's places are not matched with each
  // other: B's own map decided those).
  const std::size_t consistency = static_cast<std::size_t>(std::max(1, params.map.loop_consistency));
  const std::size_t asked = static_cast<std::size_t>(std::max(1, params.map.max_candidates));
  const bool can_match = !a_empty && base.map().numPlaces() > 0;
  std::map<FrameIndex, PlaceId> target_of;  // B's view (B's numbering) -> the A place it joins
  std::size_t done = 0;
  for (const PlaceRecord& p : other.snapshot.nodes)
  {
    const auto kept = other.kept.find(p.id);
    std::vector<std::pair<FrameIndex, PlaceId>> pointed;  // per view, the A place it points at
    if (can_match && kept != other.kept.end())
    {
      for (FrameIndex v : kept->second)
      {
        const auto features = other.features.find(v);
        if (features == other.features.end())
          continue;
        const QueryResult q = base.queryFeatures(*features->second, asked);
        const bool match = q.ok && !q.ranked.empty() && q.ranked.front().similarity >= params.map.join_threshold;
        pointed.emplace_back(v, match ? q.ranked.front().place : kNoPlace);
      }
    }
    // Evidence, as before a jump: a target needs that many views pointing at it or its neighbours.
    const std::size_t needed = std::min(consistency, pointed.size());
    for (const auto& view : pointed)
    {
      // (A copy, not a structured binding: clang refuses to capture those in C++17.)
      const PlaceId target = view.second;
      if (target == kNoPlace)
        continue;
      const auto votes = static_cast<std::size_t>(std::count_if(pointed.begin(), pointed.end(), [&](const auto& o) {
        return o.second != kNoPlace && near(o.second, target);
      }));
      if (votes >= needed)
        target_of[view.first] = target;
    }
    if (progress)
      progress(++done, other.snapshot.nodes.size());
  }

  // Each frame of a B place goes where the nearest of the place's kept views (in frame order)
  // goes: an A place, or the rest of the place, which stays a place of its own (a new id). A
  // place of B thus follows the A places along it, as the frames of one robot would.
  PlaceId next_id = merged.snapshot.next_place_id;
  for (const PlaceRecord& p : merged.snapshot.nodes)
    next_id = std::max(next_id, p.id + 1);
  std::map<FrameIndex, PlaceId> place_of_frame;  // B's frame (B's numbering) -> merged place
  std::map<PlaceId, PlaceId> rest_of;            // B place -> its new place (if any frame stays)
  for (const PlaceRecord& p : other.snapshot.nodes)
  {
    std::vector<FrameIndex> views;
    if (const auto kept = other.kept.find(p.id); kept != other.kept.end())
      views = kept->second;
    std::sort(views.begin(), views.end());
    const auto targetOf = [&](FrameIndex v) {
      const auto it = target_of.find(v);
      return it != target_of.end() ? it->second : kNoPlace;
    };
    std::set<PlaceId> joined;
    bool rest = false;
    for (FrameIndex f : p.members)
    {
      PlaceId target = kNoPlace;
      if (!views.empty())
      {
        // The nearest view; a tie goes to the earlier one.
        auto it = std::lower_bound(views.begin(), views.end(), f);
        if (it == views.end() || (it != views.begin() && f - *std::prev(it) <= *it - f))
          it = it == views.begin() ? it : std::prev(it);
        target = targetOf(*it);
      }
      if (target == kNoPlace)
      {
        rest = true;
        if (!rest_of.count(p.id))
          rest_of[p.id] = next_id++;
        place_of_frame[f] = rest_of[p.id];
      }
      else
      {
        joined.insert(target);
        place_of_frame[f] = target;
      }
    }
    for (PlaceId q : joined)
      report.joins.emplace_back(p.id, q);
    report.places_joined += joined.empty() ? 0 : 1;
    report.places_added += rest ? 1 : 0;
    report.place_of[p.id] = place_of_frame.at(p.representative);
  }
  merged.snapshot.next_place_id = next_id;

  // B's frames, with their new numbers and places. A frame that enters a place of A from
  // elsewhere is a loop closure; the first frame of a new place opened it.
  std::set<PlaceId> new_places;
  for (const auto& entry : rest_of)
    new_places.insert(entry.second);
  std::set<PlaceId> opened;
  PlaceId previous = kNoPlace;
  for (const FrameRecord& f : other.snapshot.frames)
  {
    FrameRecord r = f;
    r.frame = renumber(f.frame);
    r.node = place_of_frame.at(f.frame);
    if (!new_places.count(r.node))
    {
      r.new_place = false;
      r.loop_closure = r.node != previous;
    }
    else
    {
      r.new_place = opened.insert(r.node).second;
      r.loop_closure = f.loop_closure && !r.new_place;
    }
    previous = r.node;
    merged.snapshot.frames.push_back(r);
  }
  std::map<FrameIndex, const FrameRecord*> frame_records;
  for (const FrameRecord& f : merged.snapshot.frames)
    frame_records[f.frame] = &f;

  // B's features and pictures of kept members, renumbered.
  for (const auto& [frame, features] : other.features)
    merged.features[renumber(frame)] = features;
  for (const auto& [frame, jpeg] : other_thumbnails)
  {
    if (other.features.count(frame))
      out.thumbnails[renumber(frame)] = jpeg;
  }

  // Places: each part of a B place joins its A place or becomes the rest place.
  std::set<FrameIndex> released;
  for (const PlaceRecord& p : other.snapshot.nodes)
  {
    std::map<PlaceId, std::vector<FrameIndex>> members;  // merged place -> B's frames (renumbered)
    for (FrameIndex f : p.members)
      members[place_of_frame.at(f)].push_back(renumber(f));
    std::map<PlaceId, std::vector<FrameIndex>> views;
    if (const auto it = other.kept.find(p.id); it != other.kept.end())
      for (FrameIndex f : it->second)
        views[place_of_frame.at(f)].push_back(renumber(f));
    MemberSimilarities sims;  // B's C among its kept members, renumbered
    if (const auto it = other.sims.find(p.id); it != other.sims.end())
      for (const auto& [pair, c] : it->second)
        sims[ordered(renumber(pair.first), renumber(pair.second))] = c;
    const auto simsAmong = [&sims](const std::vector<FrameIndex>& kept) {
      MemberSimilarities out_sims;
      for (const auto& [pair, c] : sims)
      {
        if (std::count(kept.begin(), kept.end(), pair.first) && std::count(kept.begin(), kept.end(), pair.second))
          out_sims.emplace(pair, c);
      }
      return out_sims;
    };

    for (const auto& [id, frames] : members)
    {
      const std::vector<FrameIndex>& part_views = views[id];
      const auto rest = rest_of.find(p.id);
      if (rest != rest_of.end() && rest->second == id)
      {
        // The rest of the place: a place of its own, with the views that stay with it.
        PlaceNode node;
        node.record = p;
        node.record.id = id;
        node.record.members = frames;
        node.record.session = p.session + session_offset;
        node.kept = part_views;
        node.sim = simsAmong(part_views);
        const FrameIndex rep = renumber(p.representative);
        const bool keeps_rep = std::count(part_views.begin(), part_views.end(), rep) > 0;
        node.record.representative = keeps_rep ? rep : part_views.front();
        for (FrameIndex gone : PlaceGraph::settleMembers(node, params.map.max_member_features))
          released.insert(gone);
        if (!keeps_rep || node.record.representative != rep)
        {
          const auto it = frame_records.find(node.record.representative);
          node.record.pose = it != frame_records.end() ? it->second->pose : std::nullopt;
        }
        merged.snapshot.nodes.push_back(node.record);
        merged.kept[id] = node.kept;
        merged.sims[id] = node.sim;
        continue;
      }
      // A join: B's members and kept views into the A place, C between the views and its kept
      // members, then the bound and Valgren's rule as after a join within one map.
      PlaceNode node;
      node.record = placeIn(merged, id);
      node.kept = merged.kept[id];
      node.sim = merged.sims[id];
      for (FrameIndex v : part_views)
      {
        const auto fv = merged.features.find(v);
        for (FrameIndex k : node.kept)
        {
          const auto fk = merged.features.find(k);
          if (fv == merged.features.end() || fk == merged.features.end())
            continue;
          node.sim[ordered(v, k)] = base.compare(*fv->second, *fk->second).value;
        }
      }
      for (const auto& entry : simsAmong(part_views))
        node.sim.insert(entry);
      node.kept.insert(node.kept.end(), part_views.begin(), part_views.end());
      node.record.members.insert(node.record.members.end(), frames.begin(), frames.end());
      std::sort(node.record.members.begin(), node.record.members.end());
      if (node.record.label.empty())
        node.record.label = p.label;
      const FrameIndex old_rep = node.record.representative;
      for (FrameIndex gone : PlaceGraph::settleMembers(node, params.map.max_member_features))
        released.insert(gone);
      if (node.record.representative != old_rep)
      {
        const auto it = frame_records.find(node.record.representative);
        node.record.pose = it != frame_records.end() ? it->second->pose : std::nullopt;
      }
      placeIn(merged, id) = node.record;
      merged.kept[id] = node.kept;
      merged.sims[id] = node.sim;
    }
  }
  std::sort(merged.snapshot.nodes.begin(), merged.snapshot.nodes.end(),
            [](const PlaceRecord& a, const PlaceRecord& b) { return a.id < b.id; });
  for (FrameIndex f : released)
  {
    merged.features.erase(f);
    out.thumbnails.erase(f);
    out.released.push_back(f);
  }

  // Edges: B's, followed through its frames: where consecutive frames of B went from one place
  // to another along an edge of B (or within one place of B), an edge between the places they
  // went to, one traversal each time; an edge of B its frames never crossed (moved with an
  // absorbed place) joins the places of the two places' representatives.
  std::map<std::pair<PlaceId, PlaceId>, int> edges;
  for (const EdgeRecord& e : merged.snapshot.edges)
    edges[{ std::min(e.a, e.b), std::max(e.a, e.b) }] += e.traversals;
  std::map<std::pair<PlaceId, PlaceId>, int> b_edges;
  for (const EdgeRecord& e : other.snapshot.edges)
    b_edges[{ std::min(e.a, e.b), std::max(e.a, e.b) }] = e.traversals;
  std::map<std::pair<PlaceId, PlaceId>, int> crossed;
  for (std::size_t i = 1; i < other.snapshot.frames.size(); ++i)
  {
    const FrameRecord& f0 = other.snapshot.frames[i - 1];
    const FrameRecord& f1 = other.snapshot.frames[i];
    const std::pair<PlaceId, PlaceId> key{ std::min(f0.node, f1.node), std::max(f0.node, f1.node) };
    if (f0.node != f1.node && !b_edges.count(key))
      continue;  // a session start, or a place absorbed since
    if (f0.node != f1.node)
      ++crossed[key];
    const PlaceId a = place_of_frame.at(f0.frame);
    const PlaceId b = place_of_frame.at(f1.frame);
    if (a != b)
      ++edges[{ std::min(a, b), std::max(a, b) }];
  }
  for (const auto& [key, traversals] : b_edges)
  {
    const int missing = traversals - (crossed.count(key) ? crossed.at(key) : 0);
    const PlaceId a = report.place_of.at(key.first);
    const PlaceId b = report.place_of.at(key.second);
    if (missing > 0 && a != b)
      edges[{ std::min(a, b), std::max(a, b) }] += missing;
  }
  merged.snapshot.edges.clear();
  for (const auto& [edge, traversals] : edges)
    merged.snapshot.edges.push_back(EdgeRecord{ edge.first, edge.second, traversals });
  return out;
}

}  // namespace omni_topo_slam
