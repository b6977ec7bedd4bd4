/**
 * @file route.h
 * @brief Routes on the topological map: the shortest path of places between two places, and
 * places by label ("go to the kitchen" on a graph, with no metric map).
 */
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "omni_topo_slam/core/mapping/map_snapshot.h"

namespace omni_topo_slam
{
/** @brief A path of places along the map's edges. */
struct Route
{
  std::vector<PlaceId> places;  ///< from the start to the goal, both included
  std::vector<int> traversals;  ///< traversals[i]: of the edge into places[i] (0 for the start)
  /// Metres between consecutive places' poses; nullopt if a place on the route has no pose.
  std::optional<double> length;
};

/**
 * @brief The route through the fewest places from `from` to `to` along the map's edges (each edge
 * is a move the robot made, in either direction). Among routes of equal length, the one through
 * smaller place ids is taken, so the answer does not depend on the order of the edges.
 * @return nullopt if either place is not in the map or no chain of edges joins them
 */
std::optional<Route> shortestRoute(const MapSnapshot& map, PlaceId from, PlaceId to);

/** @brief The ids of the places whose label is exactly `label`, ascending. */
std::vector<PlaceId> placesLabelled(const MapSnapshot& map, const std::string& label);

}  // namespace omni_topo_slam
