#include "omni_topo_slam/core/matching/similarity.h"

#include <algorithm>
#include <map>
#include <stdexcept>

#include "omni_topo_slam/core/matching/gtm.h"

namespace omni_topo_slam
{
IndexedFeatures::IndexedFeatures(FeatureSet set, const MatchParams& params) : features_(std::move(set)), params_(params)
{
  if (features_.regions.size() != features_.keypoints.size() ||
      static_cast<int>(features_.keypoints.size()) != features_.descriptors.rows)
    throw std::invalid_argument("IndexedFeatures: keypoints, descriptors and regions differ in size");
  for (int r : features_.regions)
  {
    if (r == kNoRegion)
      throw std::invalid_argument("IndexedFeatures: a feature lies in no region");
  }
}

const DescriptorIndex& IndexedFeatures::index() const
{
  std::call_once(index_once_,
                 [this] { index_ = std::make_unique<DescriptorIndex>(cv::Mat(features_.descriptors), params_); });
  return *index_;
}

void dropUnassigned(FeatureSet& set)
{
  std::vector<int> keep;
  for (std::size_t i = 0; i < set.size(); ++i)
  {
    if (set.regions[i] != kNoRegion)
      keep.push_back(static_cast<int>(i));
  }
  if (keep.size() == set.size())
    return;
  FeatureSet kept;
  kept.image_width = set.image_width;
  kept.image_height = set.image_height;
  kept.descriptors.create(static_cast<int>(keep.size()), 128, CV_32F);
  for (std::size_t i = 0; i < keep.size(); ++i)
  {
    const auto f = static_cast<std::size_t>(keep[i]);
    kept.keypoints.push_back(set.keypoints[f]);
    kept.regions.push_back(set.regions[f]);
    set.descriptors.row(keep[i]).copyTo(kept.descriptors.row(static_cast<int>(i)));
  }
  set = std::move(kept);
}

SimilarityMeasure::SimilarityMeasure(const MatchParams& matching, const GtmParams& gtm, const VerifyParams& verify,
                                     bool wrap)
  : matching_(matching), gtm_(gtm), verify_(verify), wrap_(wrap)
{
}

std::vector<Correspondence> SimilarityMeasure::gtm(const std::vector<Correspondence>& matches, const FeatureSet& cur,
                                                   const FeatureSet& ref) const
{
  // Group the matches by the region of the current feature (one graph per region), or not at all.
  std::map<int, std::vector<Correspondence>> groups;
  const bool by_region = gtm_.grouping == GtmGrouping::Region;
  for (const auto& c : matches)
    groups[by_region ? cur.regions[static_cast<std::size_t>(c.query)] : 0].push_back(c);

  // GTM on each group, on the panorama's circular geometry.
  const double wrap_cur = wrap_ ? cur.image_width : 0.0;
  const double wrap_ref = wrap_ ? ref.image_width : 0.0;
  std::vector<Correspondence> survivors;
  std::vector<cv::Point2f> p, q;
  for (const auto& [region, group] : groups)
  {
    p.clear();
    q.clear();
    for (const auto& c : group)
    {
      p.push_back(cur.keypoints[static_cast<std::size_t>(c.query)].pt);
      q.push_back(ref.keypoints[static_cast<std::size_t>(c.train)].pt);
    }
    for (int i : gtmFilter(p, q, gtm_, wrap_cur, wrap_ref))
      survivors.push_back(group[static_cast<std::size_t>(i)]);
  }
  std::sort(survivors.begin(), survivors.end(),
            [](const Correspondence& a, const Correspondence& b) { return a.query < b.query; });
  return survivors;
}

std::vector<Correspondence> SimilarityMeasure::verify(const std::vector<Correspondence>& matches, const FeatureSet& cur,
                                                      const FeatureSet& ref, Similarity& result) const
{
  // The model is that of a 360-degree panorama: without the wrap there is nothing to verify.
  if (!verify_.enabled || !wrap_ || matches.empty())
    return matches;
  std::vector<cv::Point2f> p, q;
  p.reserve(matches.size());
  q.reserve(matches.size());
  for (const auto& c : matches)
  {
    p.push_back(cur.keypoints[static_cast<std::size_t>(c.query)].pt);
    q.push_back(ref.keypoints[static_cast<std::size_t>(c.train)].pt);
  }
  const PanoramicFit fit = verifyPanoramic(p, q, cv::Size(cur.image_width, cur.image_height),
                                           cv::Size(ref.image_width, ref.image_height), verify_);
  result.heading = fit.heading;
  result.log10_nfa = fit.log10_nfa;
  std::vector<Correspondence> inliers;
  inliers.reserve(fit.inliers.size());
  std::vector<cv::Point2f> matched;
  matched.reserve(fit.inliers.size());
  for (int i : fit.inliers)
  {
    inliers.push_back(matches[static_cast<std::size_t>(i)]);
    matched.push_back(p[static_cast<std::size_t>(i)]);
  }
  // Matches that all sit in one part of the panorama are a look-alike there, not this place.
  std::vector<cv::Point2f> features;
  features.reserve(cur.keypoints.size());
  for (const auto& k : cur.keypoints)
    features.push_back(k.pt);
  result.coverage = azimuthCoverage(features, matched, cur.image_width);
  if (result.coverage < verify_.min_coverage)
  {
    inliers.clear();
    result.heading = std::numeric_limits<double>::quiet_NaN();
  }
  return inliers;
}

Similarity SimilarityMeasure::compare(const IndexedFeatures& current, const IndexedFeatures& base) const
{
  Similarity result;
  const int np = std::min(current.size(), base.size());
  if (np == 0)
    return result;

  // Tentative matches of every current feature against the whole base image (one batch query:
  // the same as querying region by region, with one-to-one enforced across regions).
  const FeatureSet& cur = current.features();
  const FeatureSet& ref = base.features();
  const std::vector<Correspondence> tentative = base.index().match(cur.descriptors);
  result.tentative = static_cast<int>(tentative.size());

  // GTM per region and the panoramic verification, in the configured order.
  if (verify_.before_gtm)
  {
    result.matches = gtm(verify(tentative, cur, ref, result), cur, ref);
    result.gtm_inliers = static_cast<int>(result.matches.size());
  }
  else
  {
    const std::vector<Correspondence> survivors = gtm(tentative, cur, ref);
    result.gtm_inliers = static_cast<int>(survivors.size());
    result.matches = verify(survivors, cur, ref, result);
  }
  result.inliers = static_cast<int>(result.matches.size());
  result.value = static_cast<double>(result.inliers) / np;
  return result;
}

}  // namespace omni_topo_slam
