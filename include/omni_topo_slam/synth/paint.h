/**
 * @file paint.h
 * @brief Procedural painting of the synthetic worlds' textures from photographs: facades
 * (brick, plaster, concrete, timber, glass), windows, doors, signs, posters, ground and ceiling
 * tiles, the sky, and sprites (trees, people, lamp posts). Used by the world builders.
 *
 * All drawing is specified in metres on a Canvas whose origin is the bottom-left corner (u to
 * the right, z up), so the same layout comes out at any texture resolution. Randomness comes
 * only from the cv::RNG passed in, so a seed reproduces every texel.
 */
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "omni_topo_slam/synth/texture.h"

namespace omni_topo_slam
{
namespace synth
{
namespace paint
{
/** @brief A BGR image addressed in metres: u from the left edge, z up from the bottom edge. */
class Canvas
{
public:
  /** @throws std::invalid_argument if a size or the resolution is not positive. */
  Canvas(double width_m, double height_m, double px_per_metre, const cv::Scalar& fill);

  cv::Mat& image() { return img_; }
  const cv::Mat& image() const { return img_; }
  double pxPerMetre() const { return ppm_; }
  double widthMetres() const { return width_m_; }
  double heightMetres() const { return height_m_; }

  /** @brief Pixel rectangle of [u0, u1] x [z0, z1], clipped to the image (may be empty). */
  cv::Rect rect(double u0, double z0, double u1, double z1) const;
  /** @brief Fills [u0, u1] x [z0, z1]. */
  void fill(double u0, double z0, double u1, double z1, const cv::Scalar& colour);
  /** @brief Draws the outline of [u0, u1] x [z0, z1], `thickness` metres wide, inside it. */
  void frame(double u0, double z0, double u1, double z1, double thickness, const cv::Scalar& colour);
  /** @brief A straight line `thickness` metres wide (anti-aliased). */
  void line(double u0, double z0, double u1, double z1, double thickness, const cv::Scalar& colour);
  /** @brief A filled disc. */
  void disc(double u, double z, double radius, const cv::Scalar& colour);
  /**
   * @brief Pastes the `crop` (fractions of the photo, x, y, w, h in [0, 1]) of a photo resized
   * into [u0, u1] x [z0, z1], blended with weight `alpha`.
   */
  void photo(double u0, double z0, double u1, double z1, const cv::Mat& photo, const cv::Rect2d& crop,
             double alpha = 1.0);
  /** @brief Centred text `height` metres tall (capital height), Hershey duplex font. */
  void text(const std::string& s, double u_centre, double z_centre, double height, const cv::Scalar& colour,
            double weight = 0.12);
  /** @brief Multiplies [u0, u1] x [z0, z1] by `factor` (1 = unchanged). */
  void shade(double u0, double z0, double u1, double z1, double factor);

private:
  cv::Mat img_;
  double ppm_;
  double width_m_;
  double height_m_;
};

// ---- wall materials: fill a rectangle of the canvas ----------------------------------------

/** @brief Running-bond brickwork with per-brick tone variation. */
void brickwork(Canvas& c, const cv::Rect2d& area, const cv::Scalar& brick, const cv::Scalar& mortar, cv::RNG& rng);
/** @brief Smooth plaster with weathering blotches and rain streaks. */
void plaster(Canvas& c, const cv::Rect2d& area, const cv::Scalar& colour, cv::RNG& rng);
/** @brief Precast concrete panels with seams and per-panel tone. */
void concretePanels(Canvas& c, const cv::Rect2d& area, const cv::Scalar& colour, double panel_w, double panel_h,
                    cv::RNG& rng);
/** @brief Vertical timber boards from a wood photo, tinted. */
void timberCladding(Canvas& c, const cv::Rect2d& area, const cv::Mat& wood, const cv::Scalar& tint, cv::RNG& rng);
/**
 * @brief Adds the fine detail (high-pass luminance) of a photo to the whole canvas, scaled by
 * `strength` (grey levels per unit of detail), so painted surfaces look photographed.
 */
void photoGrit(Canvas& c, const cv::Mat& photo, double strength);

// ---- facade elements -------------------------------------------------------------------------

/** @brief How a window looks. */
struct WindowLook
{
  cv::Scalar frame{ 235, 235, 235 };
  int mullion_cols = 2;  ///< panes across
  int mullion_rows = 1;  ///< panes down
  bool sill = true;
  double blinds = 0.0;  ///< fraction of the height covered by blinds (0..1)
  bool curtains = false;
  cv::Scalar curtain{ 60, 60, 160 };
  bool lit = false;  ///< interior lights on (warm glow)
  /// Relative size of the photo crop the glass shows; large crops of a landscape photo make a
  /// view out of the window, small ones a blurred reflection.
  double crop = 0.35;
  bool view = false;  ///< show the photo almost unaltered (a view outside), not a reflection
};

/** @brief A window [u0, u0 + w] x [z0, z0 + h]; the glass reflects a crop of `sky_photo`. */
void window(Canvas& c, double u0, double z0, double w, double h, const WindowLook& look, const cv::Mat& sky_photo,
            cv::RNG& rng);
/** @brief A glazed double door with a frame and push bars, standing on z = 0. */
void glassDoor(Canvas& c, double u0, double w, double h, const cv::Scalar& frame, const cv::Mat& sky_photo,
               cv::RNG& rng);
/** @brief A timber door (from a wood photo) with frame, handle and an optional number plate. */
void timberDoor(Canvas& c, double u0, double w, double h, const cv::Mat& wood, const cv::Scalar& frame,
                const std::string& plate);
/** @brief A sign board: a panel with centred text. */
void sign(Canvas& c, double u_centre, double z_centre, const std::string& text, double text_height,
          const cv::Scalar& background, const cv::Scalar& foreground);
/** @brief A framed poster: a photo crop with an optional caption band below it. */
void poster(Canvas& c, double u0, double z0, double w, double h, const cv::Mat& photo, const cv::Rect2d& crop,
            const std::string& caption, const cv::Scalar& frame_colour);
/** @brief A cork notice board with pinned sheets of paper. */
void noticeBoard(Canvas& c, double u0, double z0, double w, double h, cv::RNG& rng);
/** @brief A wall radiator with vertical fins. */
void radiator(Canvas& c, double u0, double z0, double w, double h);
/** @brief A red fire extinguisher with its green sign above it. */
void extinguisher(Canvas& c, double u_centre);

// ---- tiling textures (wrap in both directions) ---------------------------------------------

/** @brief A seamless tile from a photo crop (mirror-tiled), `size_m` metres square. */
cv::Mat photoTile(const cv::Mat& photo, const cv::Rect2d& crop, double size_m, double ppm, const cv::Scalar& tint);
/** @brief Asphalt: fine grey grain with speckles and faint patches. */
cv::Mat asphalt(double size_m, double ppm, double brightness, cv::RNG& rng);
/** @brief Square paving slabs with joints. */
cv::Mat paving(double size_m, double slab_m, double ppm, const cv::Scalar& colour, cv::RNG& rng);
/** @brief Road paint (white or yellow), slightly worn. */
cv::Mat roadPaint(double size_m, double ppm, const cv::Scalar& colour, cv::RNG& rng);
/** @brief Floor tiles with grout lines and alternating tones. */
cv::Mat floorTiles(double size_m, double tile_m, double ppm, const cv::Scalar& a, const cv::Scalar& b, cv::RNG& rng);
/** @brief Suspended ceiling tiles, `lights` true adds one light panel per repeat. */
cv::Mat ceilingTiles(double size_u, double size_v, double ppm, bool lights, cv::RNG& rng);
/** @brief Dark, nearly featureless concrete (the tunnel). */
cv::Mat darkConcrete(double size_u, double size_v, double ppm, double brightness, cv::RNG& rng);

/**
 * @brief The sky dome: `width` texels over 360 degrees of azimuth, rows from the zenith (row 0)
 * to the horizon; blue gradient, clouds, and a distant tree line on the horizon.
 */
cv::Mat sky(int width, int height, const cv::Mat& foliage, cv::RNG& rng);

// ---- sprites (BGRA, transparent background) ---------------------------------------------------

/** @brief A deciduous tree: trunk and a lumpy crown of foliage from a photo. */
cv::Mat tree(double width_m, double height_m, double ppm, const cv::Mat& foliage, const cv::Mat& bark, cv::RNG& rng);
/** @brief A walking person about 1.75 m tall, clothes textured from photos. */
cv::Mat person(double width_m, double height_m, double ppm, const cv::Mat& top_photo, const cv::Mat& bottom_photo,
               cv::RNG& rng);
/** @brief A street lamp post. */
cv::Mat lampPost(double width_m, double height_m, double ppm);

/** @brief The side of a parked car (body colour, windows, wheels), as a BGR facade. */
cv::Mat carSide(double length_m, double height_m, double ppm, const cv::Scalar& body, const cv::Mat& sky_photo,
                cv::RNG& rng);
/** @brief The front or rear of a car. */
cv::Mat carEnd(double width_m, double height_m, double ppm, const cv::Scalar& body, bool front);

}  // namespace paint
}  // namespace synth
}  // namespace omni_topo_slam
