#include "omni_topo_slam/core/matching/descriptor_index.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include <opencv2/core/utility.hpp>
#include <opencv2/flann.hpp>

namespace omni_topo_slam
{
namespace
{
/// Seed of FLANN's tree randomisation: the same descriptors always give the same index.
constexpr unsigned kFlannSeed = 42;
/// nearest() splits its query rows over the cores in chunks of at least this many rows.
constexpr int kMinRowsPerChunk = 64;

/// Squared L2 distances as FLANN returns them -> L2.
inline float root(float d2)
{
  return std::sqrt(std::max(0.f, d2));
}
}  // namespace

DescriptorIndex::DescriptorIndex(const cv::Mat& descriptors, const MatchParams& params)
  : DescriptorIndex(descriptors.empty() ? cv::Mat() : descriptors.clone(), params)
{
}

DescriptorIndex::DescriptorIndex(cv::Mat&& descriptors, const MatchParams& params) : params_(params)
{
  CV_Assert(descriptors.empty() || (descriptors.type() == CV_32F && descriptors.cols == 128));
  if (descriptors.empty())
    data_ = cv::Mat(0, 128, CV_32F);
  else
    data_ = descriptors.isContinuous() ? std::move(descriptors) : descriptors.clone();
  if (data_.rows == 0)
    return;
  // cvflann draws from cv::theRNG() (tree shuffles and split choices: OpenCV 4's bundled FLANN
  // calls no std::rand), a generator of the calling thread: builds on two threads at once give
  // the trees each would give alone.
  cv::theRNG().state = kFlannSeed;
  index_ = std::make_unique<cv::flann::Index>(data_, cv::flann::KDTreeIndexParams(params_.kdtree_trees),
                                              cvflann::FLANN_DIST_L2);
}

DescriptorIndex::~DescriptorIndex() = default;

void DescriptorIndex::nearest(const cv::Mat& query, std::vector<int>& indices, std::vector<float>& distances) const
{
  const auto n = static_cast<std::size_t>(query.rows);
  indices.assign(n, -1);
  distances.assign(n, 0.f);
  if (!index_ || n == 0)
    return;
  // Query rows are independent: chunks of them are searched on every core (the same answers).
  const int chunks = std::clamp(query.rows / kMinRowsPerChunk, 1, cv::getNumThreads());
  cv::parallel_for_(cv::Range(0, chunks), [&](const cv::Range& range) {
    for (int c = range.start; c < range.end; ++c)
    {
      const int begin = query.rows * c / chunks, end = query.rows * (c + 1) / chunks;
      cv::Mat idx, dist2;
      index_->knnSearch(query.rowRange(begin, end), idx, dist2, 1, cv::flann::SearchParams(params_.kdtree_checks));
      for (int r = 0; r < end - begin; ++r)
      {
        const int j = idx.at<int>(r, 0);
        if (j >= 0 && j < data_.rows)
        {
          indices[static_cast<std::size_t>(begin + r)] = j;
          distances[static_cast<std::size_t>(begin + r)] = root(dist2.at<float>(r, 0));
        }
      }
    }
  });
}

std::vector<Correspondence> DescriptorIndex::match(const cv::Mat& query, const std::vector<int>& rows) const
{
  std::vector<Correspondence> out;
  if (!index_ || query.rows == 0)
    return out;

  // Step 1: the two nearest neighbours of every selected query row.
  cv::Mat selected;
  std::vector<int> row_of;
  if (rows.empty())
  {
    selected = query.isContinuous() ? query : query.clone();
    row_of.resize(static_cast<std::size_t>(query.rows));
    std::iota(row_of.begin(), row_of.end(), 0);
  }
  else
  {
    selected.create(static_cast<int>(rows.size()), 128, CV_32F);
    for (std::size_t i = 0; i < rows.size(); ++i)
      query.row(rows[i]).copyTo(selected.row(static_cast<int>(i)));
    row_of = rows;
  }
  const auto n = static_cast<std::size_t>(selected.rows);
  const int k = static_cast<int>(std::min<std::size_t>(2, size()));
  cv::Mat idx, dist2;
  index_->knnSearch(selected, idx, dist2, k, cv::flann::SearchParams(params_.kdtree_checks));

  // Step 2: absolute threshold and ratio test, on squared distances.
  const double max_d2 = params_.max_distance * params_.max_distance;
  const double ratio2 = params_.ratio * params_.ratio;
  std::unordered_map<int, std::size_t> best_for_train;  // train -> position in out
  for (std::size_t i = 0; i < n; ++i)
  {
    const int row = static_cast<int>(i);
    const int best = idx.at<int>(row, 0);
    const float d0 = dist2.at<float>(row, 0);
    if (best < 0 || best >= data_.rows || d0 > max_d2)
      continue;
    if (params_.ratio < 1.0 && k > 1 && idx.at<int>(row, 1) >= 0 && d0 > ratio2 * dist2.at<float>(row, 1))
      continue;
    Correspondence c{ row_of[i], best, root(d0) };
    // Step 3: one-to-one, the closest query wins a train feature.
    const auto [it, inserted] = best_for_train.emplace(c.train, out.size());
    if (inserted)
      out.push_back(c);
    else if (c.distance < out[it->second].distance)
      out[it->second] = c;
  }
  std::sort(out.begin(), out.end(), [](const Correspondence& a, const Correspondence& b) { return a.query < b.query; });
  return out;
}

}  // namespace omni_topo_slam
