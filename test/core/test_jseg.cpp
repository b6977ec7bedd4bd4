/**
 * @file test_jseg.cpp
 * @brief Tests of the JSEG segmentation: J-images against the plain formula, the colour quantiser,
 * growing and merging on synthetic class maps, and the whole segmenter on mosaics of real
 * photographic textures (Debian package mate-backgrounds) with known region masks.
 *
 * Definitions used by the mosaic tests:
 *  - boundary pixels of a label map: pixels whose right (wrapping) or lower neighbour has another
 *    label; precision = fraction of predicted boundary pixels within 3 px (Euclidean, wrapping in
 *    x) of a true boundary pixel, recall = the converse;
 *  - a piece of a true region = a predicted region covering at least 5 % of the true region.
 */
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "../support/photo_mosaics.h"
#include "omni_topo_slam/core/segmentation/color_quantizer.h"
#include "omni_topo_slam/core/segmentation/draw.h"
#include "omni_topo_slam/core/segmentation/jimage.h"
#include "omni_topo_slam/core/segmentation/jseg.h"
#include "omni_topo_slam/core/segmentation/region_growing.h"
#include "omni_topo_slam/core/segmentation/region_merge.h"

namespace omni_topo_slam
{
namespace
{
using test_support::boundaries;
using test_support::fractionNear;
using test_support::loadTextures;
using test_support::Mosaic;

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

/// J of the window centred at (x0, y0) from the definition: explicit means and scatters.
double plainJ(const cv::Mat1b& classes, int x0, int y0, int step, bool wrap)
{
  std::vector<cv::Point2d> points;
  std::vector<int> labels;
  for (int j = -4; j <= 4; ++j)
    for (int i = -4; i <= 4; ++i)
    {
      if (std::abs(i) + std::abs(j) > 6)
        continue;  // the 9x9 lattice without its corners: 69 points
      const int y = y0 + step * j;
      int x = x0 + step * i;
      if (y < 0 || y >= classes.rows)
        continue;
      if (x < 0 || x >= classes.cols)
      {
        if (!wrap)
          continue;
        x = (x % classes.cols + classes.cols) % classes.cols;
      }
      points.emplace_back(i, j);  // lattice coordinates (J is scale invariant)
      labels.push_back(classes(y, x));
    }
  cv::Point2d mean(0, 0);
  for (const auto& p : points)
    mean += p;
  mean *= 1.0 / points.size();
  double total = 0.0;
  for (const auto& p : points)
    total += (p - mean).dot(p - mean);
  double within = 0.0;
  for (const int c : std::set<int>(labels.begin(), labels.end()))
  {
    cv::Point2d mc(0, 0);
    int n = 0;
    for (std::size_t k = 0; k < points.size(); ++k)
      if (labels[k] == c)
      {
        mc += points[k];
        ++n;
      }
    mc *= 1.0 / n;
    for (std::size_t k = 0; k < points.size(); ++k)
      if (labels[k] == c)
        within += (points[k] - mc).dot(points[k] - mc);
  }
  return within > 1e-12 ? (total - within) / within : 0.0;
}

/// Circular shift of the columns by s (content at x moves to x + s).
cv::Mat rollColumns(const cv::Mat& m, int s)
{
  cv::Mat out(m.size(), m.type());
  const int w = m.cols;
  s = ((s % w) + w) % w;
  m.colRange(0, w - s).copyTo(out.colRange(s, w));
  if (s > 0)
    m.colRange(w - s, w).copyTo(out.colRange(0, s));
  return out;
}

/// Number of pixels where b differs from a under a one-to-one relabelling (-1 if none exists).
long relabelledDifference(const cv::Mat1i& a, const cv::Mat1i& b)
{
  std::map<int, int> a_to_b, b_to_a;
  long differing = 0;
  for (int y = 0; y < a.rows; ++y)
    for (int x = 0; x < a.cols; ++x)
    {
      const int p = a(y, x), q = b(y, x);
      const auto ia = a_to_b.find(p);
      const auto ib = b_to_a.find(q);
      if (ia == a_to_b.end() && ib == b_to_a.end())
      {
        a_to_b[p] = q;
        b_to_a[q] = p;
      }
      else if (ia == a_to_b.end() || ia->second != q)
        ++differing;
    }
  return differing;
}

/// Largest number of pieces (predicted regions covering >= 5 % of it) of any true region.
int maxPieces(const cv::Mat1i& truth, const cv::Mat1i& predicted)
{
  std::map<int, std::map<int, int>> overlap;
  std::map<int, int> area;
  for (int y = 0; y < truth.rows; ++y)
    for (int x = 0; x < truth.cols; ++x)
    {
      ++overlap[truth(y, x)][predicted(y, x)];
      ++area[truth(y, x)];
    }
  int worst = 0;
  for (const auto& [t, parts] : overlap)
  {
    int pieces = 0;
    for (const auto& [p, n] : parts)
      pieces += n >= 0.05 * area[t];
    worst = std::max(worst, pieces);
  }
  return worst;
}

// ---------------------------------------------------------------------------------------------
// Photo mosaics
// ---------------------------------------------------------------------------------------------

/// The textures at magnification m; fails the calling test if a photo is missing.
const std::vector<cv::Mat>& textures(double m)
{
  static std::map<double, std::vector<cv::Mat>> cache;
  auto it = cache.find(m);
  if (it != cache.end())
    return it->second;
  std::string missing;
  std::vector<cv::Mat> loaded = loadTextures(m, &missing);
  if (loaded.empty())
  {
    ADD_FAILURE() << "texture photo " << missing << " is missing: install the Debian package mate-backgrounds";
    static const std::vector<cv::Mat> none;
    return none;
  }
  return cache[m] = loaded;
}

std::vector<Mosaic> sixCellMosaics(double m)
{
  return test_support::sixCellMosaics(m, textures(m));
}

struct BoundaryScore
{
  double precision;
  double recall;
  int max_pieces;
};

BoundaryScore score(const cv::Mat1i& truth, const cv::Mat1i& predicted, double tolerance)
{
  const cv::Mat1b bt = boundaries(truth), bp = boundaries(predicted);
  return { fractionNear(bp, bt, tolerance), fractionNear(bt, bp, tolerance), maxPieces(truth, predicted) };
}

JsegParams workingResolutionParams()
{
  JsegParams p;
  p.scale = 1.0;  // the mosaic already has the default working resolution
  return p;
}

/// A blobby random class map: thresholded smoothed noise.
cv::Mat1b blobbyClasses(cv::Size size, int classes, double blur, int seed)
{
  cv::RNG rng(seed);
  cv::Mat1f noise(size);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), blur);
  cv::normalize(noise, noise, 0.0, classes - 1e-3, cv::NORM_MINMAX);
  cv::Mat1b out;
  noise.convertTo(out, CV_8U, 1.0, -0.5);  // floor
  return out;
}

// ---------------------------------------------------------------------------------------------
// J-images
// ---------------------------------------------------------------------------------------------

TEST(JImage, HalfPlaneSplitMatchesHandComputation)
{
  // 9x9 map split at the centre column: the centre window covers the whole map. Its rows have
  // half widths 2,3,4,4,4,4,4,3,2: class 0 (i <= -1) has 30 points, class 1 (i >= 0) has 39, both
  // with sum of x = -68 and +68 and sum of y = 0 (symmetric). S_T = 752 (sum of i^2 + j^2 over
  // the disc); S_B = 68^2/30 + 68^2/39; J = S_B / (S_T - S_B) = 0.56895.
  const double s_b = 68.0 * 68.0 / 30.0 + 68.0 * 68.0 / 39.0;
  const double expected = s_b / (752.0 - s_b);
  cv::Mat1b half(9, 9, std::uint8_t(0));
  half.colRange(4, 9).setTo(1);
  EXPECT_NEAR(computeJImage(half, 1, false)(4, 4), expected, 1e-4);
  // The same split on the lattice of step 2 (17x17 map) gives the same J.
  cv::Mat1b half2(17, 17, std::uint8_t(0));
  half2.colRange(8, 17).setTo(1);
  EXPECT_NEAR(computeJImage(half2, 2, false)(8, 8), expected, 1e-4);
  // A uniform map has J = 0 everywhere (one class: S_W = S_T).
  const cv::Mat1f uniform = computeJImage(cv::Mat1b(11, 13, std::uint8_t(3)), 1, true);
  EXPECT_EQ(cv::countNonZero(uniform), 0);
}

TEST(JImage, MatchesPlainFormulaOnRandomMaps)
{
  cv::RNG rng(7);
  for (const bool wrap : { false, true })
    for (const int step : { 1, 2, 3 })
    {
      cv::Mat1b classes(17, 23);
      rng.fill(classes, cv::RNG::UNIFORM, 0, 4);
      // Some structure so that J takes large values too.
      classes.colRange(0, 6).setTo(4);
      const cv::Mat1f j = computeJImage(classes, step, wrap);
      double worst = 0.0;
      for (int y = 0; y < classes.rows; ++y)
        for (int x = 0; x < classes.cols; ++x)
          worst = std::max(worst, std::abs(j(y, x) - plainJ(classes, x, y, step, wrap)));
      EXPECT_LT(worst, 1e-4) << "step " << step << " wrap " << wrap;
    }
}

TEST(JImage, CircularShiftGivesBitIdenticalShiftedJImage)
{
  const cv::Mat1b classes = blobbyClasses(cv::Size(200, 60), 6, 2.0, 3);
  for (const int step : { 1, 2, 4 })
  {
    const cv::Mat1i shifted_of_j = rollColumns(computeJImageFixed(classes, step, true), 77);
    const cv::Mat1i j_of_shifted = computeJImageFixed(rollColumns(classes, 77), step, true);
    EXPECT_EQ(cv::countNonZero(shifted_of_j != j_of_shifted), 0) << "step " << step;
  }
  // Without wrap the seam is a border, so the shifted J-image differs.
  const cv::Mat1i a = rollColumns(computeJImageFixed(classes, 1, false), 77);
  const cv::Mat1i b = computeJImageFixed(rollColumns(classes, 77), 1, false);
  EXPECT_GT(cv::countNonZero(a != b), 0);
}

// ---------------------------------------------------------------------------------------------
// Colour quantisation
// ---------------------------------------------------------------------------------------------

TEST(ColorQuantizer, FlatColoursBecomeOneClassEach)
{
  cv::Mat3b image(60, 160);
  const std::vector<cv::Vec3b> colours = { { 40, 40, 200 }, { 40, 180, 40 }, { 200, 60, 30 }, { 128, 128, 128 } };
  for (int k = 0; k < 4; ++k)
    image.colRange(40 * k, 40 * (k + 1)).setTo(colours[k]);
  cv::Mat3b noise(image.size());
  cv::RNG(1).fill(noise, cv::RNG::UNIFORM, 0, 4);
  image += noise;
  const ColorQuantization q = ColorQuantizer(QuantizerParams{}).quantize(image);
  ASSERT_EQ(q.num_classes, 4);
  std::set<int> seen;
  for (int k = 0; k < 4; ++k)
  {
    const cv::Mat1b block = q.class_map.colRange(40 * k, 40 * (k + 1));
    double lo = 0, hi = 0;
    cv::minMaxLoc(block, &lo, &hi);
    EXPECT_EQ(lo, hi) << "block " << k << " is not one class";
    seen.insert(static_cast<int>(lo));
  }
  EXPECT_EQ(seen.size(), 4u);
}

TEST(ColorQuantizer, PaletteAndClassesFollowACircularShift)
{
  const std::vector<cv::Mat>& tex = textures(1.0);
  ASSERT_FALSE(tex.empty());
  const cv::Mat image = tex[4](cv::Rect(0, 100, 300, 80)).clone();  // dune grass
  const ColorQuantizer quantizer(QuantizerParams{});
  const ColorQuantization a = quantizer.quantize(image);
  const ColorQuantization b = quantizer.quantize(rollColumns(image, 123));
  ASSERT_EQ(a.num_classes, b.num_classes);
  EXPECT_GE(a.num_classes, 2);
  for (int k = 0; k < a.num_classes; ++k)
    EXPECT_EQ(a.palette[k], b.palette[k]);
  EXPECT_EQ(cv::countNonZero(rollColumns(a.class_map, 123) != b.class_map), 0);
}

TEST(ColorQuantizer, ThresholdControlsTheNumberOfClasses)
{
  const std::vector<cv::Mat>& tex = textures(1.0);
  ASSERT_FALSE(tex.empty());
  const cv::Mat image = tex[5](cv::Rect(0, 0, 160, 120)).clone();  // petals
  QuantizerParams fine, coarse;
  fine.threshold = 10.0;
  coarse.threshold = kMaxQuantizeThreshold;
  EXPECT_GT(ColorQuantizer(fine).quantize(image).num_classes, ColorQuantizer(coarse).quantize(image).num_classes);
  QuantizerParams few;
  few.max_classes = 3;
  few.threshold = 1.0;
  EXPECT_LE(ColorQuantizer(few).quantize(image).num_classes, 3);
}

// ---------------------------------------------------------------------------------------------
// Parameters
// ---------------------------------------------------------------------------------------------

void expectRejected(const JsegParams& p, const std::string& name)
{
  try
  {
    JsegSegmenter s(p);
    ADD_FAILURE() << name << " was accepted";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
  }
}

TEST(JsegSegmenter, RejectsParametersOutOfRange)
{
  JsegParams p;
  p.scale = 0.0;
  expectRejected(p, "scale");
  p = JsegParams{};
  p.scale = 1.5;
  expectRejected(p, "scale");
  p = JsegParams{};
  p.quantize_threshold = 601.0;
  expectRejected(p, "quantize_threshold");
  p = JsegParams{};
  p.max_classes = 1;
  expectRejected(p, "max_classes");
  p = JsegParams{};
  p.max_classes = 65;
  expectRejected(p, "max_classes");
  p = JsegParams{};
  p.num_scales = -1;
  expectRejected(p, "num_scales");
  p = JsegParams{};
  p.merge_threshold = 2.0;
  expectRejected(p, "merge_threshold");
  p = JsegParams{};
  p.peer_group_window = 4;
  expectRejected(p, "peer_group_window");
  EXPECT_NO_THROW(JsegSegmenter(JsegParams{}));
}

// ---------------------------------------------------------------------------------------------
// Growing and merging on class maps
// ---------------------------------------------------------------------------------------------

TEST(RegionGrowing, RegionAcrossTheSeamIsOneRegion)
{
  // Two textures: A (classes 0/1 mixed) in the columns x < 60 and x >= 200 (crossing the seam),
  // B (classes 2/3 mixed) in between.
  cv::Mat1b classes(90, 260);
  cv::RNG rng(5);
  for (int y = 0; y < classes.rows; ++y)
    for (int x = 0; x < classes.cols; ++x)
    {
      const bool a = x < 60 || x >= 200;
      classes(y, x) = static_cast<std::uint8_t>((a ? 0 : 2) + rng.uniform(0, 2));
    }
  JsegParams p = workingResolutionParams();
  const Segmentation wrapped = JsegSegmenter(p).segmentClassMap(classes);
  EXPECT_EQ(wrapped.num_regions, 2);
  EXPECT_EQ(wrapped.labels(45, 0), wrapped.labels(45, 259));
  EXPECT_NE(wrapped.labels(45, 0), wrapped.labels(45, 130));
  p.wrap = false;
  const Segmentation flat = JsegSegmenter(p).segmentClassMap(classes);
  EXPECT_EQ(flat.num_regions, 3);
  EXPECT_NE(flat.labels(45, 0), flat.labels(45, 259));
}

TEST(RegionGrowing, ValleysNeedTheMinimumSize)
{
  // A 6x6 patch of another class is smaller than any valley: one region; a 40x40 patch is not.
  cv::Mat1b small(80, 200, std::uint8_t(0));
  small(cv::Rect(97, 37, 6, 6)).setTo(1);
  cv::Mat1b large(80, 200, std::uint8_t(0));
  large(cv::Rect(80, 20, 40, 40)).setTo(1);
  const JsegSegmenter segmenter(workingResolutionParams());
  const Segmentation s = segmenter.segmentClassMap(small);
  const Segmentation l = segmenter.segmentClassMap(large);
  EXPECT_EQ(l.num_regions, 2);
  EXPECT_NE(l.labels(40, 100), l.labels(5, 5));
  EXPECT_EQ(s.num_regions, 1);
  // The small patch is absorbed: it cannot be a valley, only the surrounding area is one.
  EXPECT_EQ(s.labels(40, 100), s.labels(5, 5));
}

TEST(RegionMerge, MergesAdjacentRegionsWithSimilarHistograms)
{
  // Four vertical strips: 0 and 1 share one class mix, 2 has another, 3 the first mix again.
  cv::Mat1b classes(40, 160);
  cv::Mat1i labels(40, 160);
  cv::RNG rng(11);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 160; ++x)
    {
      const int strip = x / 40;
      labels(y, x) = strip;
      classes(y, x) = static_cast<std::uint8_t>((strip == 2 ? 2 : 0) + rng.uniform(0, 2));
    }
  const RegionMap regions{ labels, 4 };
  const RegionMap flat = mergeRegions(regions, classes, 0.4, false);
  EXPECT_EQ(flat.num_regions, 3);  // 0+1 merge; 3 is similar to them but only adjacent to 2
  EXPECT_EQ(flat.labels(0, 0), flat.labels(0, 60));
  EXPECT_NE(flat.labels(0, 0), flat.labels(0, 140));
  const RegionMap wrapped = mergeRegions(regions, classes, 0.4, true);
  EXPECT_EQ(wrapped.num_regions, 2);  // across the seam 3 touches 0
  EXPECT_EQ(wrapped.labels(0, 0), wrapped.labels(0, 140));
  EXPECT_EQ(mergeRegions(regions, classes, 0.0, true).num_regions, 4);
}

// ---------------------------------------------------------------------------------------------
// The segmenter on photo mosaics
// ---------------------------------------------------------------------------------------------

TEST(JsegSegmenter, AWiderImageIsSegmentedAtTheReferenceWidthsWorkingSize)
{
  JsegParams p;
  p.scale = 0.25;
  p.reference_width = 1024;
  const JsegSegmenter segmenter(p);
  EXPECT_EQ(segmenter.workingSize(cv::Size(1024, 309)), cv::Size(256, 77));
  EXPECT_EQ(segmenter.workingSize(cv::Size(2048, 618)), cv::Size(256, 77));
  EXPECT_DOUBLE_EQ(segmenter.workingScale(cv::Size(2048, 618)), 0.125);
  EXPECT_EQ(segmenter.workingSize(cv::Size(512, 155)), cv::Size(128, 39));  // narrower: scale as is
  p.reference_width = 0;
  EXPECT_EQ(JsegSegmenter(p).workingSize(cv::Size(2048, 618)), cv::Size(512, 154));  // 154.5 rounds to even
  // The labels still come back at the input's size.
  p.reference_width = 1024;
  const Segmentation s = JsegSegmenter(p).segment(sixCellMosaics(4.0).front().image);
  EXPECT_EQ(s.labels.size(), cv::Size(2048, 620));
  EXPECT_GE(s.num_regions, 4);
}

TEST(JsegSegmenter, RecoversPhotoMosaicsAtTheWorkingResolution)
{
  const std::vector<Mosaic> mosaics = sixCellMosaics(1.0);
  ASSERT_FALSE(mosaics.front().image.empty());
  const JsegSegmenter segmenter(workingResolutionParams());
  for (std::size_t i = 0; i < mosaics.size(); ++i)
  {
    const Segmentation s = segmenter.segment(mosaics[i].image);
    const BoundaryScore b = score(mosaics[i].truth, s.labels, 3.0);
    EXPECT_GE(b.precision, 0.8) << "mosaic " << i;
    EXPECT_GE(b.recall, 0.8) << "mosaic " << i;
    EXPECT_LE(b.max_pieces, 2) << "mosaic " << i;
  }
}

TEST(JsegSegmenter, RecoversFullSizeMosaicsWithTheDefaults)
{
  // 2048x620 with the default scale 0.25; boundaries within 3 working pixels (12 px).
  const std::vector<Mosaic> mosaics = sixCellMosaics(4.0);
  ASSERT_FALSE(mosaics.front().image.empty());
  const JsegParams defaults;
  const JsegSegmenter segmenter(defaults);
  for (std::size_t i = 0; i < mosaics.size(); ++i)
  {
    const Segmentation s = segmenter.segment(mosaics[i].image);
    ASSERT_EQ(s.labels.size(), mosaics[i].image.size());
    const BoundaryScore b = score(mosaics[i].truth, s.labels, 3.0 / defaults.scale);
    EXPECT_GE(b.precision, 0.8) << "mosaic " << i;
    EXPECT_GE(b.recall, 0.8) << "mosaic " << i;
    EXPECT_LE(b.max_pieces, 2) << "mosaic " << i;
  }
}

TEST(JsegSegmenter, ShiftAcrossTheSeamGivesTheShiftedSegmentation)
{
  const std::vector<Mosaic> mosaics = sixCellMosaics(1.0);
  ASSERT_FALSE(mosaics.front().image.empty());
  const Mosaic& m = mosaics[0];
  // Move the middle top cell (seed x = 0.45 W) onto the seam.
  const int shift = m.image.cols - static_cast<int>(0.45 * m.image.cols);
  const int middle_row = static_cast<int>(0.25 * m.image.rows);
  const cv::Mat1i shifted_truth = rollColumns(m.truth, shift);
  ASSERT_EQ(shifted_truth(middle_row, 0), shifted_truth(middle_row, m.image.cols - 1));

  JsegParams p = workingResolutionParams();
  const JsegSegmenter segmenter(p);
  const Segmentation plain = segmenter.segment(m.image);
  const Segmentation shifted = segmenter.segment(rollColumns(m.image, shift));
  EXPECT_EQ(plain.num_regions, shifted.num_regions);
  EXPECT_EQ(relabelledDifference(rollColumns(plain.labels, shift), shifted.labels), 0);
  EXPECT_EQ(shifted.labels(middle_row, 0), shifted.labels(middle_row, m.image.cols - 1));

  // The same at the default scale on the 2048-px mosaic (shift by a multiple of 1/scale).
  const std::vector<Mosaic> large = sixCellMosaics(4.0);
  const JsegSegmenter defaults{ JsegParams{} };
  const int large_shift = 4 * shift;
  const Segmentation a = defaults.segment(large[0].image);
  const Segmentation b = defaults.segment(rollColumns(large[0].image, large_shift));
  EXPECT_EQ(a.num_regions, b.num_regions);
  EXPECT_EQ(relabelledDifference(rollColumns(a.labels, large_shift), b.labels), 0);

  // Without wrap the seam cuts the middle cell: the shifted result is not a relabelled shift.
  p.wrap = false;
  const JsegSegmenter flat(p);
  const Segmentation flat_shifted = flat.segment(rollColumns(m.image, shift));
  EXPECT_NE(flat_shifted.labels(middle_row, 0), flat_shifted.labels(middle_row, m.image.cols - 1));
  EXPECT_GT(relabelledDifference(rollColumns(flat.segment(m.image).labels, shift), flat_shifted.labels),
            m.image.total() / 100);
}

TEST(JsegSegmenter, BrightnessChangeKeepsTheRegionCount)
{
  const std::vector<Mosaic> mosaics = sixCellMosaics(1.0);
  ASSERT_FALSE(mosaics.front().image.empty());
  const JsegSegmenter segmenter(workingResolutionParams());
  for (std::size_t i = 0; i < mosaics.size(); ++i)
  {
    const int n = segmenter.segment(mosaics[i].image).num_regions;
    for (const double gain : { 0.8, 1.2 })
    {
      cv::Mat changed;
      mosaics[i].image.convertTo(changed, -1, gain, 0.0);
      const int m = segmenter.segment(changed).num_regions;
      EXPECT_LE(std::abs(m - n), 0.2 * n) << "mosaic " << i << " gain " << gain << ": " << n << " -> " << m;
    }
  }
}

TEST(JsegSegmenter, OutputContract)
{
  const std::vector<Mosaic> mosaics = sixCellMosaics(1.0);
  ASSERT_FALSE(mosaics.front().image.empty());
  cv::Mat image;
  cv::resize(mosaics[1].image, image, cv::Size(1001, 303));  // a non-integer scale factor
  JsegParams p;
  p.scale = 0.3;
  const JsegSegmenter segmenter(p);
  for (const int code : { -1, static_cast<int>(cv::COLOR_BGR2GRAY), static_cast<int>(cv::COLOR_BGR2BGRA) })
  {
    cv::Mat input = image;
    if (code >= 0)
      cv::cvtColor(image, input, code);
    const Segmentation s = segmenter.segment(input);
    ASSERT_EQ(s.labels.size(), image.size());
    ASSERT_GE(s.num_regions, 2);
    double lo = 0, hi = 0;
    cv::minMaxLoc(s.labels, &lo, &hi);
    EXPECT_EQ(lo, 0);
    EXPECT_EQ(hi, s.num_regions - 1);
    std::set<int> present(s.labels.begin(), s.labels.end());
    EXPECT_EQ(static_cast<int>(present.size()), s.num_regions);
    for (const char* stage : { "resize", "quantize", "jimage", "grow", "merge", "upsample" })
      EXPECT_TRUE(std::any_of(s.times.stages.begin(), s.times.stages.end(), [&](const auto& st) {
        return st.first == stage;
      })) << stage;
  }
  EXPECT_EQ(segmenter.segment(cv::Mat()).num_regions, 0);
  EXPECT_EQ(segmenter.segment(cv::Mat(10, 10, CV_16UC1, cv::Scalar(0))).num_regions, 0);
  p.enabled = false;
  const Segmentation off = JsegSegmenter(p).segment(image);
  EXPECT_EQ(off.num_regions, 1);
  EXPECT_EQ(cv::countNonZero(off.labels), 0);
}

// ---------------------------------------------------------------------------------------------
// Drawing
// ---------------------------------------------------------------------------------------------

TEST(DrawSegmentation, PaintsExactlyTheBoundaries)
{
  cv::Mat1i labels(20, 30, 0);
  labels.colRange(10, 30).setTo(1);
  const cv::Mat3b image(20, 30, cv::Vec3b(10, 20, 30));
  const cv::Mat3b drawn = drawSegmentation(image, labels, cv::Scalar(0, 0, 255), 1, true);
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 30; ++x)
    {
      // Boundaries: x = 9 (right neighbour differs) and x = 29 (wraps to x = 0).
      const bool boundary = x == 9 || x == 29;
      EXPECT_EQ(drawn(y, x), boundary ? cv::Vec3b(0, 0, 255) : cv::Vec3b(10, 20, 30)) << x << "," << y;
    }
  const cv::Mat3b flat = drawSegmentation(image, labels, cv::Scalar(0, 0, 255), 1, false);
  EXPECT_EQ(flat(5, 29), cv::Vec3b(10, 20, 30));
  EXPECT_THROW(drawSegmentation(image, cv::Mat1i(5, 5, 0)), std::invalid_argument);
}

}  // namespace
}  // namespace omni_topo_slam
