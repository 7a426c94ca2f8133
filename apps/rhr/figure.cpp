#include "figure.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>

namespace rhr::apps {

namespace {
constexpr double kMargin = 40;  // px around the data rectangle
std::string hex(Colour c) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", c.r, c.g, c.b);
  return buf;
}
std::string escape(const std::string& s) {
  std::string out;
  for (char ch : s) {
    if (ch == '<')
      out += "&lt;";
    else if (ch == '>')
      out += "&gt;";
    else if (ch == '&')
      out += "&amp;";
    else
      out += ch;
  }
  return out;
}

// The PNG writer lives in a module beside the executable's libraries, loaded on first use
// and never unloaded (cairo and fontconfig keep caches for the life of the process).
WritePngFn png_writer() {
  static std::once_flag once;
  static WritePngFn fn = nullptr;
  static std::string problem;
  std::call_once(once, [] {
    std::error_code ec;
    const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (ec) {
      problem = "cannot find the rhr executable's directory: " + ec.message();
      return;
    }
    const std::filesystem::path module =
        (exe.parent_path() / RHR_FIGURE_PNG_MODULE).lexically_normal();
    void* lib = ::dlopen(module.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
      problem = std::string("cannot load the PNG writer: ") + ::dlerror();
      return;
    }
    fn = reinterpret_cast<WritePngFn>(::dlsym(lib, kWritePngSymbol));
    if (!fn) problem = module.string() + ": no " + kWritePngSymbol;
  });
  if (!fn) throw std::runtime_error(problem);
  return fn;
}
}  // namespace

Figure::Figure(int width_px, int height_px, std::string title)
    : w_(width_px), h_(height_px), title_(std::move(title)) {}

void Figure::set_view(double x0, double y0, double x1, double y1) {
  if (!(x1 > x0)) x1 = x0 + 1;
  if (!(y1 > y0)) y1 = y0 + 1;
  x0_ = x0;
  y0_ = y0;
  x1_ = x1;
  y1_ = y1;
}

double Figure::scale() const {
  return std::min((w_ - 2 * kMargin) / (x1_ - x0_), (h_ - 2 * kMargin) / (y1_ - y0_));
}

Eigen::Vector2d Figure::to_px(const Eigen::Vector2d& p) const {
  const double s = scale();
  const double ox = (w_ - s * (x1_ - x0_)) / 2, oy = (h_ - s * (y1_ - y0_)) / 2;
  return {ox + s * (p.x() - x0_), h_ - (oy + s * (p.y() - y0_))};  // y grows upwards
}

void Figure::polyline(const std::vector<Eigen::Vector2d>& points, Colour colour, double width_px,
                      double opacity) {
  PixelShape sh;
  sh.kind = PixelShape::Line;
  sh.points = points;
  sh.colour = colour;
  sh.width = width_px;
  sh.opacity = opacity;
  shapes_.push_back(std::move(sh));
}

void Figure::ellipse(const Eigen::Vector2d& c, double a, double b, double angle, Colour fill,
                     double fill_opacity, Colour stroke) {
  PixelShape sh;
  sh.kind = PixelShape::Ellipse;
  sh.points = std::vector<Eigen::Vector2d>{c};
  sh.rx = a;
  sh.ry = b;
  sh.angle = angle;
  sh.colour = fill;
  sh.opacity = fill_opacity;
  sh.stroke = stroke;
  shapes_.push_back(std::move(sh));
}

void Figure::marker(const Eigen::Vector2d& p, Colour colour, double size_px) {
  PixelShape sh;
  sh.kind = PixelShape::Marker;
  sh.points = std::vector<Eigen::Vector2d>{p};
  sh.colour = colour;
  sh.width = size_px;
  shapes_.push_back(std::move(sh));
}

void Figure::text(const Eigen::Vector2d& p_px, const std::string& s, double size_px,
                  Colour colour) {
  PixelShape sh;
  sh.kind = PixelShape::Text;
  sh.points = std::vector<Eigen::Vector2d>{p_px};
  sh.text = s;
  sh.width = size_px;
  sh.colour = colour;
  shapes_.push_back(std::move(sh));
}

PixelFigure Figure::pixels() const {
  PixelFigure out;
  out.width = w_;
  out.height = h_;
  out.title = title_;
  out.shapes = shapes_;
  const double s = scale();
  for (auto& sh : out.shapes) {
    if (sh.kind == PixelShape::Text) continue;
    for (auto& p : sh.points) p = to_px(p);
    sh.rx *= s;
    sh.ry *= s;
  }
  return out;
}

std::string Figure::svg() const {
  const PixelFigure fig = pixels();
  std::ostringstream os;
  os.precision(6);
  os << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << fig.width << "\" height=\""
     << fig.height << "\" viewBox=\"0 0 " << fig.width << ' ' << fig.height
     << "\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  os << "<title>" << escape(fig.title) << "</title>\n";
  for (const auto& sh : fig.shapes) {
    switch (sh.kind) {
      case PixelShape::Line: {
        os << "<polyline fill=\"none\" stroke=\"" << hex(sh.colour) << "\" stroke-width=\""
           << sh.width << "\" stroke-opacity=\"" << sh.opacity
           << "\" stroke-linejoin=\"round\" stroke-linecap=\"round\" points=\"";
        for (const auto& p : sh.points) os << p.x() << ',' << p.y() << ' ';
        os << "\"/>\n";
        break;
      }
      case PixelShape::Ellipse: {
        const auto& c = sh.points[0];
        os << "<ellipse cx=\"" << c.x() << "\" cy=\"" << c.y() << "\" rx=\"" << sh.rx << "\" ry=\""
           << sh.ry << "\" transform=\"rotate(" << -sh.angle * 180 / M_PI << ' ' << c.x() << ' '
           << c.y() << ")\" fill=\"" << hex(sh.colour) << "\" fill-opacity=\"" << sh.opacity
           << "\" stroke=\"" << hex(sh.stroke) << "\" stroke-width=\"1.2\"/>\n";
        break;
      }
      case PixelShape::Marker: {
        const auto& c = sh.points[0];
        os << "<circle cx=\"" << c.x() << "\" cy=\"" << c.y() << "\" r=\"" << sh.width / 2
           << "\" fill=\"" << hex(sh.colour) << "\"/>\n";
        break;
      }
      case PixelShape::Text:
        os << "<text x=\"" << sh.points[0].x() << "\" y=\"" << sh.points[0].y()
           << "\" font-family=\"sans-serif\" font-size=\"" << sh.width << "\" fill=\""
           << hex(sh.colour) << "\">" << escape(sh.text) << "</text>\n";
        break;
    }
  }
  os << "</svg>\n";
  return os.str();
}

void Figure::save(const std::filesystem::path& path) const {
  const std::string ext = path.extension().string();
  if (ext == ".svg") {
    std::ofstream out(path);
    out << svg();
    if (!out) throw std::runtime_error("cannot write " + path.string());
  } else if (ext == ".png") {
    std::string error;
    if (!png_writer()(pixels(), path.c_str(), &error)) {
      throw std::runtime_error("cannot write " + path.string() + ": " + error);
    }
  } else {
    throw std::runtime_error(path.string() +
                             ": the figure format is chosen by the extension, "
                             ".svg or .png");
  }
}

}  // namespace rhr::apps
