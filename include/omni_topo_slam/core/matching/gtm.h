/**
 * @file gtm.h
 * @brief Graph Transformation Matching (Aguilar et al., Image and Vision Computing 27(7), 2009)
 * on panoramas whose x axis wraps.
 *
 * Input: n correspondences p[i] <-> q[i]. Output: the indices of the correspondences whose
 * K-nearest-neighbour graphs agree in both images. Its place in the similarity: doc/recognition.md.
 *
 * Algorithm (one image at a time, the same for p and q):
 *  1. eta = median (or mean) of the m = n(n-1)/2 pairwise distances, computed once; the median is
 *     the distance of rank floor(m/2) in ascending order (the upper median when m is even).
 *  2. Directed K-NN graph: edge i -> j iff j is among the K nearest alive vertices of i and
 *     d(i, j) <= eta. All-or-nothing: a vertex with fewer than K alive vertices within eta has no
 *     out-edges at all (and, since vertices are only ever removed, never regains any).
 *  3. Residual column sums col[j] = sum_i |A_p(i, j) - A_q(i, j)|; the alive vertex with the
 *     largest column sum (ties -> lowest index) is removed from both graphs, and every vertex
 *     whose K-NN list contained it takes its next nearest alive vertex within eta (or loses all
 *     its edges if none is left).
 *  4. Repeat 3 until every column sum is zero (both graphs identical: the consensus graph).
 *  5. Output the consensus vertices with at least one edge (in or out).
 *
 * Distances: with a wrap width W > 0 the x difference is circular, |dx_c| = min(|dx| mod W,
 * W - |dx| mod W), so a set shifted circularly in x (a robot yaw rotation) gives the same graphs.
 * Ties between equal distances are broken by the lower index, which makes the result
 * deterministic.
 *
 * Complexity (n correspondences, K neighbours, r removals); memory O(n K) plus the distances of
 * one histogram bin (no n x n matrix):
 *  - eta: O(n^2), two passes over the n(n-1)/2 distances (a histogram locates the median, then
 *    std::nth_element runs inside the one bin that holds it); the mean needs one pass.
 *  - Initial graphs: each vertex's 2K nearest candidates within eta from a uniform grid whose
 *    columns wrap with the panorama, O(K) per vertex for evenly spread points (O(n) worst case).
 *  - Removal loop: O(n) arg-max scan per removal, plus O(K (d_in + K)) to update the vertices
 *    whose K-NN held the removed one (d_in ~ K on average) and their column sums; a vertex that
 *    has used up its 2K candidates queries the grid again.
 *  Total O(n^2 + r n); the O(n^2) distance passes dominate. bench/bench_gtm.cpp (30 % outliers,
 *  K = 5, one thread, CPU time on a loaded 2-core machine): n = 100: 0.1 ms, 500: 1.6 ms,
 *  1000: 4.1 ms, 2000: 12.6 ms.
 *
 * Degenerate inputs (documented results, never a crash):
 *  - p.size() != q.size(): std::invalid_argument.
 *  - params.enabled == false: every index 0..n-1 is returned (min_matches is not applied).
 *  - n < params.min_matches: empty (the group is too small to be validated).
 *  - n <= K (including 0 and 1): empty, since no vertex can have K neighbours.
 *  - n == K + 1: a vertex has edges only if all K other points lie within eta; usually the
 *    farthest pair has no edges, so few or no correspondences survive.
 *  - Duplicate points are ordinary neighbours at distance 0 (ties to the lower index); a point
 *    duplicated in one image but not in the other makes the two graphs differ there, so such
 *    one-to-many matches tend to be removed.
 *  - A correspondence with a non-finite coordinate is dropped before the graphs are built (it
 *    takes no part in eta) and never survives.
 *  - Everything disconnected: the residual is trivially zero and the result is empty.
 */
#pragma once

#include <memory>
#include <vector>

#include <opencv2/core.hpp>

namespace omni_topo_slam
{
/** @brief How the GTM distance threshold eta is derived from the pairwise distances. */
enum class GtmThreshold
{
  Median,  ///< median of all pairwise distances (GTM paper, default)
  Mean     ///< mean of all pairwise distances (the seed paper's "average distance")
};

/** @brief Which adjacency matrix the residual compares: the GTM paper's directed one, or undirected. */
enum class GtmAdjacency
{
  Directed,   ///< A(i, j) = 1 iff j is in i's K-NN (the GTM paper)
  Undirected  ///< A(i, j) = 1 iff j is in i's K-NN or i is in j's (VICAR / Landform variant);
              ///< keeps more inliers at high outlier ratios (test_gtm: ~95 % vs ~85 % at 60 %);
              ///< the default: on panoramas 3 m apart it keeps twice the true matches
              ///< (tune_defaults --study)
};

/** @brief Which correspondences form one GTM graph (`gtm_grouping`; doc/recognition.md). */
enum class GtmGrouping
{
  Region,  ///< one graph per JSEG region of the current image (Romero & Cazorla)
  All      ///< one graph over all tentative matches of the image pair
};

/// Largest accepted GtmParams::k (K-NN graphs with more neighbours make no sense for GTM).
constexpr int kGtmMaxK = 256;
/// Marks an unused slot in GtmTrace's neighbour tables.
constexpr int kGtmNoNeighbour = -1;

/**
 * @brief Parameters of GTM. Each field is one parameter of the registry; its key (in the
 * comment), unit, meaning and range are in visitParams() (params.h).
 */
struct GtmParams
{
  bool enabled = true;                                ///< gtm_enabled
  int k = 5;                                          ///< gtm_k, in [1, kGtmMaxK]
  GtmThreshold threshold = GtmThreshold::Median;      ///< gtm_threshold
  GtmAdjacency adjacency = GtmAdjacency::Undirected;  ///< gtm_adjacency
  GtmGrouping grouping = GtmGrouping::Region;         ///< gtm_grouping (SimilarityMeasure's, not the filter's)
  int min_matches = 10;                               ///< gtm_min_matches
};

/**
 * @brief What one GTM run did, for tests and diagnostics (indices into the caller's p/q).
 *
 * Everything is empty when GTM did not run (disabled, or fewer than min_matches correspondences).
 */
struct GtmTrace
{
  double eta_p = 0.0;  ///< distance threshold in the first image (px), 0 if not computed
  double eta_q = 0.0;  ///< distance threshold in the second image (px), 0 if not computed
  /// Row i (K entries, nearest first) = i's initial K-NN in p, all kGtmNoNeighbour if disconnected.
  std::vector<int> initial_neighbours_p;
  std::vector<int> initial_neighbours_q;  ///< the same for q
  std::vector<int> initial_residuals;     ///< column sum of every correspondence before any removal
  std::vector<int> removal_order;         ///< correspondences removed for their residual, in order
  std::vector<int> removal_residuals;     ///< the column sum each of them had when removed
  std::vector<int> isolated;              ///< consensus vertices without an edge (dropped)
  std::vector<int> invalid;               ///< correspondences with a non-finite coordinate
  // (isolated and invalid are ascending)

  /// @brief Empties every field (eta back to 0).
  void clear();
};

/**
 * @brief GTM with reusable buffers and a trace of the last run.
 *
 * Not thread-safe (filter() reuses internal buffers); use one instance per thread.
 */
class GraphTransformationMatcher
{
public:
  /// @throws std::invalid_argument if k is outside [1, kGtmMaxK] or min_matches < 0
  explicit GraphTransformationMatcher(const GtmParams& params);
  ~GraphTransformationMatcher();
  GraphTransformationMatcher(GraphTransformationMatcher&&) noexcept;
  GraphTransformationMatcher& operator=(GraphTransformationMatcher&&) noexcept;

  /**
   * @brief Filters correspondences p[i] <-> q[i] with GTM.
   *
   * @param wrap_width_p x period of the first image (px); 0 = planar, > 0 = circular
   * @param wrap_width_q x period of the second image (px); 0 = planar, > 0 = circular
   * @return indices into p/q of the surviving correspondences, ascending
   * @throws std::invalid_argument if p.size() != q.size() or a wrap width is negative or not finite
   */
  std::vector<int> filter(const std::vector<cv::Point2f>& p, const std::vector<cv::Point2f>& q, double wrap_width_p,
                          double wrap_width_q);

  /// @brief The trace of the last filter() call.
  const GtmTrace& trace() const { return trace_; }
  /// @brief Correspondences removed by the last filter() call, in removal order.
  const std::vector<int>& removalOrder() const { return trace_.removal_order; }
  const GtmParams& params() const { return params_; }

private:
  struct Workspace;

  GtmParams params_;
  GtmTrace trace_;
  std::unique_ptr<Workspace> ws_;
};

/**
 * @brief Filters correspondences with GTM (a one-shot GraphTransformationMatcher).
 *
 * @param p points in the first image (x wraps at `wrap_width_p` when it is > 0)
 * @param q points in the second image (x wraps at `wrap_width_q` when it is > 0)
 * @return indices into p/q of the surviving correspondences, ascending
 * @throws std::invalid_argument on invalid params, p.size() != q.size() or a negative or
 *         non-finite wrap width
 */
std::vector<int> gtmFilter(const std::vector<cv::Point2f>& p, const std::vector<cv::Point2f>& q,
                           const GtmParams& params, double wrap_width_p, double wrap_width_q);

}  // namespace omni_topo_slam
