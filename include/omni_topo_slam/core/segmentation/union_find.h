/**
 * @file union_find.h
 * @brief Disjoint sets over 0..n-1 (union by size, path halving), used for connected components
 * on the panorama grid and for region merging.
 */
#pragma once

#include <numeric>
#include <utility>
#include <vector>

namespace omni_topo_slam
{
/** @brief Union-find with union by size and path halving. */
class UnionFind
{
public:
  explicit UnionFind(int n = 0) { reset(n); }

  /// n singletons.
  void reset(int n)
  {
    parent_.resize(n);
    std::iota(parent_.begin(), parent_.end(), 0);
    size_.assign(n, 1);
  }

  /// Makes `i` a singleton again (for incremental activation).
  void makeSet(int i)
  {
    parent_[i] = i;
    size_[i] = 1;
  }

  int find(int i)
  {
    while (parent_[i] != i)
    {
      parent_[i] = parent_[parent_[i]];
      i = parent_[i];
    }
    return i;
  }

  /// Joins the sets of a and b; returns the new root (the root of the larger set).
  int unite(int a, int b)
  {
    a = find(a);
    b = find(b);
    if (a == b)
      return a;
    if (size_[a] < size_[b])
      std::swap(a, b);
    parent_[b] = a;
    size_[a] += size_[b];
    return a;
  }

  /// Size of the set containing i.
  int setSize(int i) { return size_[find(i)]; }
  /// Size stored at a root (valid only for roots).
  int rootSize(int root) const { return size_[root]; }

private:
  std::vector<int> parent_;
  std::vector<int> size_;
};

}  // namespace omni_topo_slam
