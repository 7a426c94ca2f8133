#pragma once
// A small vector figure: lines, ellipses, markers and text in data coordinates, written
// as SVG, or as PNG through the cairo module (figure_raster.hpp). For the pictures rhr's
// commands produce.

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "figure_raster.hpp"

namespace rhr::apps {

class Figure {
 public:
  Figure(int width_px, int height_px, std::string title);

  /// The data rectangle shown (a margin is added around it; aspect ratio kept equal).
  void set_view(double x0, double y0, double x1, double y1);

  void polyline(const std::vector<Eigen::Vector2d>& points, Colour colour, double width_px,
                double opacity = 1.0);
  /// An ellipse of centre c, semi-axes (a, b) in data units, rotated by angle (rad).
  void ellipse(const Eigen::Vector2d& c, double a, double b, double angle, Colour fill,
               double fill_opacity, Colour stroke);
  void marker(const Eigen::Vector2d& p, Colour colour, double size_px);
  void text(const Eigen::Vector2d& p_px, const std::string& s, double size_px, Colour colour);

  /// Writes SVG for a .svg path and PNG for a .png path; other extensions throw.
  void save(const std::filesystem::path& path) const;
  std::string svg() const;
  /// Every shape in pixel coordinates, for the current view.
  PixelFigure pixels() const;

 private:
  Eigen::Vector2d to_px(const Eigen::Vector2d& p) const;
  double scale() const;

  int w_, h_;
  std::string title_;
  double x0_ = 0, y0_ = 0, x1_ = 1, y1_ = 1;
  std::vector<PixelShape> shapes_;  // points and ellipse axes in data units (Text: px)
};

}  // namespace rhr::apps
