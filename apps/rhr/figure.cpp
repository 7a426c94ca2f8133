#include "figure.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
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
  Item it;
  it.kind = Item::Line;
  it.points = points;
  it.colour = colour;
  it.width = width_px;
  it.opacity = opacity;
  items_.push_back(std::move(it));
}

void Figure::ellipse(const Eigen::Vector2d& c, double a, double b, double angle, Colour fill,
                     double fill_opacity, Colour stroke) {
  Item it;
  it.kind = Item::Ellipse;
  it.points = std::vector<Eigen::Vector2d>{c};
  it.a = a;
  it.b = b;
  it.angle = angle;
  it.colour = fill;
  it.fill_opacity = fill_opacity;
  it.stroke = stroke;
  items_.push_back(std::move(it));
}

void Figure::marker(const Eigen::Vector2d& p, Colour colour, double size_px) {
  Item it;
  it.kind = Item::Marker;
  it.points = std::vector<Eigen::Vector2d>{p};
  it.colour = colour;
  it.width = size_px;
  items_.push_back(std::move(it));
}

void Figure::text(const Eigen::Vector2d& p_px, const std::string& s, double size_px,
                  Colour colour) {
  Item it;
  it.kind = Item::Text;
  it.points = std::vector<Eigen::Vector2d>{p_px};
  it.text = s;
  it.width = size_px;
  it.colour = colour;
  items_.push_back(std::move(it));
}

std::string Figure::svg() const {
  std::ostringstream os;
  os.precision(6);
  os << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w_ << "\" height=\"" << h_
     << "\" viewBox=\"0 0 " << w_ << ' ' << h_
     << "\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  os << "<title>" << escape(title_) << "</title>\n";
  const double s = scale();
  for (const auto& it : items_) {
    switch (it.kind) {
      case Item::Line: {
        os << "<polyline fill=\"none\" stroke=\"" << hex(it.colour) << "\" stroke-width=\""
           << it.width << "\" stroke-opacity=\"" << it.opacity << "\" points=\"";
        for (const auto& p : it.points) {
          const auto q = to_px(p);
          os << q.x() << ',' << q.y() << ' ';
        }
        os << "\"/>\n";
        break;
      }
      case Item::Ellipse: {
        const auto c = to_px(it.points[0]);
        os << "<ellipse cx=\"" << c.x() << "\" cy=\"" << c.y() << "\" rx=\"" << it.a * s
           << "\" ry=\"" << it.b * s << "\" transform=\"rotate(" << -it.angle * 180 / M_PI << ' '
           << c.x() << ' ' << c.y() << ")\" fill=\"" << hex(it.colour) << "\" fill-opacity=\""
           << it.fill_opacity << "\" stroke=\"" << hex(it.stroke) << "\" stroke-width=\"1.2\"/>\n";
        break;
      }
      case Item::Marker: {
        const auto c = to_px(it.points[0]);
        os << "<circle cx=\"" << c.x() << "\" cy=\"" << c.y() << "\" r=\"" << it.width / 2
           << "\" fill=\"" << hex(it.colour) << "\"/>\n";
        break;
      }
      case Item::Text:
        os << "<text x=\"" << it.points[0].x() << "\" y=\"" << it.points[0].y()
           << "\" font-family=\"sans-serif\" font-size=\"" << it.width << "\" fill=\""
           << hex(it.colour) << "\">" << escape(it.text) << "</text>\n";
        break;
    }
  }
  os << "</svg>\n";
  return os.str();
}

void Figure::render_png(const std::filesystem::path& path) const {
  // Drawn at twice the size and scaled down, for smooth, even lines.
  const int k = 2;
  cv::Mat img(h_ * k, w_ * k, CV_8UC3, cv::Scalar(255, 255, 255));
  auto pt = [&](const Eigen::Vector2d& p) {
    return cv::Point(static_cast<int>(std::lround(p.x() * k)),
                     static_cast<int>(std::lround(p.y() * k)));
  };
  auto bgr = [](Colour c) { return cv::Scalar(c.b, c.g, c.r); };
  const double s = scale();
  for (const auto& it : items_) {
    switch (it.kind) {
      case Item::Line: {
        std::vector<cv::Point> pts;
        for (const auto& p : it.points) pts.push_back(pt(to_px(p)));
        cv::Mat layer = img.clone();
        cv::polylines(layer, pts, false, bgr(it.colour),
                      std::max(1, static_cast<int>(it.width * k)), cv::LINE_AA);
        cv::addWeighted(layer, it.opacity, img, 1 - it.opacity, 0, img);
        break;
      }
      case Item::Ellipse: {
        const cv::Point c = pt(to_px(it.points[0]));
        const cv::Size axes(static_cast<int>(it.a * s * k), static_cast<int>(it.b * s * k));
        const double deg = -it.angle * 180 / M_PI;
        cv::Mat layer = img.clone();
        cv::ellipse(layer, c, axes, deg, 0, 360, bgr(it.colour), cv::FILLED, cv::LINE_AA);
        cv::addWeighted(layer, it.fill_opacity, img, 1 - it.fill_opacity, 0, img);
        cv::ellipse(img, c, axes, deg, 0, 360, bgr(it.stroke), 2, cv::LINE_AA);
        break;
      }
      case Item::Marker:
        cv::circle(img, pt(to_px(it.points[0])), static_cast<int>(it.width * k / 2), bgr(it.colour),
                   cv::FILLED, cv::LINE_AA);
        break;
      case Item::Text:
        cv::putText(img, it.text, pt(it.points[0]), cv::FONT_HERSHEY_SIMPLEX, it.width * k / 28.0,
                    bgr(it.colour), k, cv::LINE_AA);
        break;
    }
  }
  cv::Mat out;
  cv::resize(img, out, cv::Size(w_, h_), 0, 0, cv::INTER_AREA);
  if (!cv::imwrite(path.string(), out)) throw std::runtime_error("cannot write " + path.string());
}

void Figure::save(const std::filesystem::path& path) const {
  const std::string ext = path.extension().string();
  if (ext == ".svg") {
    std::ofstream out(path);
    out << svg();
    if (!out) throw std::runtime_error("cannot write " + path.string());
  } else if (ext == ".png") {
    render_png(path);
  } else {
    throw std::runtime_error(path.string() +
                             ": the figure format is chosen by the extension, "
                             ".svg or .png");
  }
}

}  // namespace rhr::apps
