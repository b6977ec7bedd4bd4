#include "omni_topo_slam/core/mapping/map_snapshot.h"

#include <algorithm>

namespace omni_topo_slam
{
const PlaceRecord* MapSnapshot::findPlace(PlaceId id) const
{
  // Nodes are ordered by id (the snapshot's contract): binary search first.
  const auto it = std::lower_bound(nodes.begin(), nodes.end(), id,
                                   [](const PlaceRecord& place, PlaceId key) { return place.id < key; });
  if (it != nodes.end() && it->id == id)
    return &*it;
  // A snapshot assembled out of order still answers correctly, only slower.
  const auto linear =
      std::find_if(nodes.begin(), nodes.end(), [id](const PlaceRecord& place) { return place.id == id; });
  return linear == nodes.end() ? nullptr : &*linear;
}

}  // namespace omni_topo_slam
