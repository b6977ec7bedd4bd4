#include "omni_topo_slam/synth/texture.h"

#include <algorithm>
#include <filesystem>
#include <functional>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace omni_topo_slam
{
namespace synth
{
namespace
{
/// Levels stop once the smaller side would drop below this many texels.
constexpr int kMinLevelSide = 4;
constexpr int kAlphaThreshold = 128;

std::string lowerCase(std::string s)
{
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

/// FNV-1a: a stable (platform-independent) hash for choosing stand-in photos.
std::uint64_t stableHash(const std::string& s)
{
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s)
  {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

/// The imread flag that decodes at 1/reduction of full size.
int imreadFlag(int reduction)
{
  switch (reduction)
  {
    case 1:
      return cv::IMREAD_COLOR;
    case 2:
      return cv::IMREAD_REDUCED_COLOR_2;
    case 4:
      return cv::IMREAD_REDUCED_COLOR_4;
    case 8:
      return cv::IMREAD_REDUCED_COLOR_8;
    default:
      throw std::invalid_argument("PhotoLibrary: reduction must be 1, 2, 4 or 8");
  }
}

/// "Elephants_3840x2160" -> "Elephants"; other stems unchanged.
std::string resolutionlessStem(const std::string& stem)
{
  const std::size_t us = stem.rfind('_');
  if (us == std::string::npos)
    return stem;
  const std::string suffix = stem.substr(us + 1);
  const std::size_t x = suffix.find('x');
  const auto digits = [](const std::string& t) {
    return !t.empty() && std::all_of(t.begin(), t.end(), [](unsigned char c) { return std::isdigit(c); });
  };
  if (x == std::string::npos || !digits(suffix.substr(0, x)) || !digits(suffix.substr(x + 1)))
    return stem;
  return stem.substr(0, us);
}
}  // namespace

Texture::Texture(const cv::Mat& image, double px_per_metre, bool wrap_u, bool wrap_v)
  : px_per_metre_(px_per_metre), wrap_u_(wrap_u), wrap_v_(wrap_v)
{
  if (image.empty())
    throw std::invalid_argument("Texture: empty image");
  if (image.type() != CV_8UC3 && image.type() != CV_8UC4)
    throw std::invalid_argument("Texture: image must be CV_8UC3 or CV_8UC4");
  if (!(px_per_metre > 0.0))
    throw std::invalid_argument("Texture: px_per_metre must be > 0");
  width_m_ = image.cols / px_per_metre;
  height_m_ = image.rows / px_per_metre;

  cv::Mat bgr;
  if (image.channels() == 4)
  {
    cv::cvtColor(image, bgr, cv::COLOR_BGRA2BGR);
    cv::Mat a;
    cv::extractChannel(image, a, 3);
    cv::threshold(a, alpha_, kAlphaThreshold - 1, 1, cv::THRESH_BINARY);
  }
  else
  {
    bgr = image.clone();
  }
  levels_.push_back(bgr);
  // Wrapping textures are filtered with wrapped borders so that repeats stay seamless.
  const int border = (wrap_u || wrap_v) ? cv::BORDER_WRAP : cv::BORDER_REPLICATE;
  constexpr int kPad = 4;
  while (std::min(levels_.back().cols, levels_.back().rows) >= 2 * kMinLevelSide)
  {
    const cv::Mat& prev = levels_.back();
    cv::Mat padded;
    cv::copyMakeBorder(prev, padded, kPad, kPad, kPad, kPad, border);
    cv::Mat down;
    cv::pyrDown(padded, down);
    levels_.push_back(down(cv::Rect(kPad / 2, kPad / 2, (prev.cols + 1) / 2, (prev.rows + 1) / 2)).clone());
  }
  for (const cv::Mat& l : levels_)
  {
    scale_x_.push_back(l.cols / width_m_);
    scale_y_.push_back(l.rows / height_m_);
  }
}

PhotoLibrary::PhotoLibrary(const std::string& dir, int reduction) : PhotoLibrary(PhotoPackage{ "", dir, {} }, reduction)
{
}

PhotoLibrary::PhotoLibrary(const PhotoPackage& package, int reduction) : dir_(package.dir)
{
  namespace fs = std::filesystem;
  const int flag = imreadFlag(reduction);
  const std::string& dir = package.dir;
  const std::string hint = package.package.empty() ? "point texture_dir at a folder of photos"
                                                   : "install the Debian package " + package.package +
                                                         " or point texture_dir at a folder of photos";
  std::error_code ec;
  if (dir.empty() || !fs::is_directory(dir, ec))
    throw std::invalid_argument("texture_dir: '" + dir + "' is not a directory (" + hint + ")");
  if (!package.files.empty())
  {
    // A package's listed files, in the listed order: all of them or none.
    for (const std::string& name : package.files)
    {
      const fs::path p = fs::path(dir) / name;
      cv::Mat img = cv::imread(p.string(), flag);
      if (img.empty())
        throw std::invalid_argument("texture_dir: '" + p.string() + "' is missing or unreadable (" + hint + ")");
      stems_.push_back(p.stem().string());
      photos_.push_back(img);
    }
    return;
  }
  std::vector<fs::path> jpegs;
  std::vector<fs::path> pngs;
  for (fs::recursive_directory_iterator it(dir, fs::directory_options::skip_permission_denied, ec), end;
       !ec && it != end; it.increment(ec))
  {
    if (!it->is_regular_file(ec))
      continue;
    const std::string ext = lowerCase(it->path().extension().string());
    if (ext == ".jpg" || ext == ".jpeg")
      jpegs.push_back(it->path());
    else if (ext == ".png")
      pngs.push_back(it->path());
  }
  std::vector<fs::path>& files = jpegs.empty() ? pngs : jpegs;
  std::sort(files.begin(), files.end());
  for (const fs::path& p : files)
  {
    const std::string stem = p.stem().string();
    // The same picture can ship in several resolutions (Elephants_3840x2160): keep the first.
    if (has(stem) || has(resolutionlessStem(stem)))
      continue;
    cv::Mat img = cv::imread(p.string(), flag);
    if (img.empty())
      continue;
    stems_.push_back(stem);
    photos_.push_back(img);
  }
  if (photos_.empty())
    throw std::invalid_argument("texture_dir: no readable JPEG or PNG image under '" + dir + "' (" + hint + ")");
}

bool PhotoLibrary::has(const std::string& stem) const
{
  return std::find(stems_.begin(), stems_.end(), stem) != stems_.end();
}

const cv::Mat& PhotoLibrary::get(const std::string& stem) const
{
  const auto it = std::find(stems_.begin(), stems_.end(), stem);
  if (it != stems_.end())
    return photos_[static_cast<std::size_t>(it - stems_.begin())];
  return photos_[stableHash(stem) % photos_.size()];
}

}  // namespace synth
}  // namespace omni_topo_slam
