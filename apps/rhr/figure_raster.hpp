#pragma once
// What `rhr` hands the PNG writer module: a figure's shapes already in pixel coordinates
// (y grows downwards), so the module needs nothing else from the executable. The module
// (librhr_figure_png.so, linking cairo) is loaded only when a PNG is written, which keeps
// cairo, fontconfig and X11 out of every other command's start.

#include <Eigen/Core>
#include <string>
#include <vector>

namespace rhr::apps {

struct Colour {
  unsigned char r = 0, g = 0, b = 0;
};

struct PixelShape {
  enum Kind { Line, Ellipse, Marker, Text } kind = Line;
  std::vector<Eigen::Vector2d> points;  // a line's vertices; the centre or baseline start
  double rx = 0, ry = 0;                // ellipse semi-axes, px
  double angle = 0;                     // ellipse rotation, rad, counter-clockwise on screen
  double width = 1;                     // line width, marker diameter or font size, px
  double opacity = 1;                   // of a line's stroke or an ellipse's fill
  Colour colour;                        // line, fill, marker or text colour
  Colour stroke;                        // ellipse outline
  std::string text;                     // UTF-8
};

struct PixelFigure {
  int width = 0, height = 0;
  std::string title;
  std::vector<PixelShape> shapes;  // drawn in order, later ones on top
};

/// The module's entry point, looked up by this name. Returns false and sets *error (when
/// not null) if the PNG cannot be written.
using WritePngFn = bool (*)(const PixelFigure& figure, const char* path, std::string* error);
inline constexpr const char* kWritePngSymbol = "rhr_figure_write_png";

}  // namespace rhr::apps
