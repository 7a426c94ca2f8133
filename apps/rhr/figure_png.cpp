// librhr_figure_png: rasterises a PixelFigure with cairo (antialiased paths, text through
// fontconfig and FreeType) and writes it as PNG. Loaded by `rhr` only when a PNG is asked
// for; see figure_raster.hpp.
#include <cairo.h>

#include <cmath>
#include <memory>

#include "figure_raster.hpp"

namespace {

using rhr::apps::Colour;
using rhr::apps::PixelFigure;
using rhr::apps::PixelShape;

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* c) const { cairo_destroy(c); }
};

void set_colour(cairo_t* cr, Colour c, double alpha) {
  cairo_set_source_rgba(cr, c.r / 255.0, c.g / 255.0, c.b / 255.0, alpha);
}

void draw(cairo_t* cr, const PixelShape& sh) {
  switch (sh.kind) {
    case PixelShape::Line: {
      if (sh.points.empty()) return;
      cairo_new_path(cr);
      cairo_move_to(cr, sh.points[0].x(), sh.points[0].y());
      for (std::size_t i = 1; i < sh.points.size(); ++i) {
        cairo_line_to(cr, sh.points[i].x(), sh.points[i].y());
      }
      // One stroke for the whole line, so where it crosses itself it is not darker.
      set_colour(cr, sh.colour, sh.opacity);
      cairo_set_line_width(cr, sh.width);
      cairo_stroke(cr);
      break;
    }
    case PixelShape::Ellipse: {
      if (!(sh.rx > 0) || !(sh.ry > 0)) return;
      cairo_new_path(cr);
      cairo_save(cr);
      cairo_translate(cr, sh.points[0].x(), sh.points[0].y());
      cairo_rotate(cr, -sh.angle);  // y points down on the surface
      cairo_scale(cr, sh.rx, sh.ry);
      cairo_arc(cr, 0, 0, 1, 0, 2 * M_PI);
      cairo_restore(cr);  // the outline's width in pixels, not in scaled units
      set_colour(cr, sh.colour, sh.opacity);
      cairo_fill_preserve(cr);
      set_colour(cr, sh.stroke, 1.0);
      cairo_set_line_width(cr, 1.2);
      cairo_stroke(cr);
      break;
    }
    case PixelShape::Marker:
      cairo_new_path(cr);
      cairo_arc(cr, sh.points[0].x(), sh.points[0].y(), sh.width / 2, 0, 2 * M_PI);
      set_colour(cr, sh.colour, 1.0);
      cairo_fill(cr);
      break;
    case PixelShape::Text:
      cairo_new_path(cr);
      cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
      cairo_set_font_size(cr, sh.width);
      set_colour(cr, sh.colour, 1.0);
      cairo_move_to(cr, sh.points[0].x(), sh.points[0].y());  // the baseline's start, as SVG
      cairo_show_text(cr, sh.text.c_str());
      break;
  }
}

}  // namespace

extern "C" __attribute__((visibility("default"))) bool rhr_figure_write_png(
    const PixelFigure& figure, const char* path, std::string* error) {
  auto fail = [&](const std::string& what, cairo_status_t status) {
    if (error) *error = what + ": " + cairo_status_to_string(status);
    return false;
  };
  std::unique_ptr<cairo_surface_t, SurfaceDeleter> surface(
      cairo_image_surface_create(CAIRO_FORMAT_RGB24, figure.width, figure.height));
  if (const auto st = cairo_surface_status(surface.get()); st != CAIRO_STATUS_SUCCESS) {
    return fail("cannot make a " + std::to_string(figure.width) + "x" +
                    std::to_string(figure.height) + " image",
                st);
  }
  std::unique_ptr<cairo_t, ContextDeleter> cr(cairo_create(surface.get()));
  cairo_set_antialias(cr.get(), CAIRO_ANTIALIAS_BEST);
  cairo_set_line_join(cr.get(), CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr.get(), CAIRO_LINE_CAP_ROUND);
  cairo_set_source_rgb(cr.get(), 1, 1, 1);
  cairo_paint(cr.get());
  for (const auto& sh : figure.shapes) draw(cr.get(), sh);
  if (const auto st = cairo_status(cr.get()); st != CAIRO_STATUS_SUCCESS) {
    return fail("drawing failed", st);
  }
  cairo_surface_flush(surface.get());
  if (const auto st = cairo_surface_write_to_png(surface.get(), path); st != CAIRO_STATUS_SUCCESS) {
    return fail("cannot write the PNG", st);
  }
  return true;
}
