#include "omni_topo_slam/core/route.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <set>

namespace omni_topo_slam
{
std::optional<Route> shortestRoute(const MapSnapshot& map, PlaceId from, PlaceId to)
{
  if (!map.findPlace(from) || !map.findPlace(to))
    return std::nullopt;
  // Neighbours in ascending id (std::set), with the traversals of each edge.
  std::map<PlaceId, std::set<PlaceId>> neighbours;
  std::map<std::pair<PlaceId, PlaceId>, int> traversals;
  for (const EdgeRecord& e : map.edges)
  {
    neighbours[e.a].insert(e.b);
    neighbours[e.b].insert(e.a);
    traversals[{ std::min(e.a, e.b), std::max(e.a, e.b) }] = e.traversals;
  }
  // Breadth first from the start: the first visit of each place is by a shortest route, and
  // visiting neighbours in ascending id breaks ties towards smaller ids.
  std::map<PlaceId, PlaceId> parent{ { from, from } };
  std::deque<PlaceId> frontier{ from };
  while (!frontier.empty() && !parent.count(to))
  {
    const PlaceId p = frontier.front();
    frontier.pop_front();
    for (const PlaceId n : neighbours[p])
      if (parent.emplace(n, p).second)
        frontier.push_back(n);
  }
  if (!parent.count(to))
    return std::nullopt;

  Route route;
  for (PlaceId p = to;; p = parent.at(p))
  {
    route.places.push_back(p);
    if (p == from)
      break;
  }
  std::reverse(route.places.begin(), route.places.end());
  double length = 0.0;
  bool poses = true;
  for (std::size_t i = 0; i < route.places.size(); ++i)
  {
    const PlaceRecord* place = map.findPlace(route.places[i]);
    poses = poses && place->pose.has_value();
    if (i == 0)
    {
      route.traversals.push_back(0);
      continue;
    }
    const PlaceId a = route.places[i - 1];
    const PlaceId b = route.places[i];
    route.traversals.push_back(traversals.at({ std::min(a, b), std::max(a, b) }));
    const PlaceRecord* previous = map.findPlace(a);
    if (poses && previous->pose)
      length += std::hypot(place->pose->x - previous->pose->x, place->pose->y - previous->pose->y);
  }
  if (poses)
    route.length = length;
  return route;
}

std::vector<PlaceId> placesLabelled(const MapSnapshot& map, const std::string& label)
{
  std::vector<PlaceId> ids;
  for (const PlaceRecord& p : map.nodes)
    if (p.label == label)
      ids.push_back(p.id);
  std::sort(ids.begin(), ids.end());
  return ids;
}

}  // namespace omni_topo_slam
