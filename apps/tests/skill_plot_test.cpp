// `rhr skill plot` as a user runs it: a PNG that is a picture (white ground, the red
// reproductions, the dark title), an SVG with its shapes and text, and an `rhr` whose
// start loads no image library (they come with the PNG writer module, when it is used).
#include <cairo.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace {

struct ProcessResult {
  int status = -1;
  std::string output;  // stdout and stderr
};

ProcessResult run(const std::string& command) {
  ProcessResult r;
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) r.output += buf;
  r.status = ::pclose(p);
  return r;
}

class SkillPlot : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("rhr_skill_plot_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    // Three strokes curving in to the origin, 200 samples each.
    std::ofstream csv(dir_ / "demos.csv");
    csv << "demo,t,x,y\n";
    for (int d = 0; d < 3; ++d) {
      for (int i = 0; i < 200; ++i) {
        const double u = i / 199.0, r = (10 + d) * (1 - u) * (1 - 0.5 * u);
        const double a = M_PI * (0.8 + 0.05 * d) + 1.1 * M_PI * u;
        csv << d << ',' << 2 * u << ',' << r * std::cos(a) << ',' << 0.7 * r * std::sin(a) << '\n';
      }
    }
    csv.close();
    const ProcessResult learn = run(rhr_ + " skill learn --demos " + path("demos.csv") +
                                    " --state x,y --method gmr --k 3 --out " + path("skill.yaml"));
    ASSERT_EQ(learn.status, 0) << learn.output;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  ProcessResult plot(const std::string& out) const {
    return run(rhr_ + " skill plot --model " + path("skill.yaml") + " --demos " +
               path("demos.csv") + " --allow-uncertified --out " + path(out));
  }

  const std::string rhr_ = RHR_BINARY;
  fs::path dir_;
};

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};

TEST_F(SkillPlot, WritesAPngPicture) {
  const ProcessResult r = plot("skill.png");
  ASSERT_EQ(r.status, 0) << r.output;
  std::unique_ptr<cairo_surface_t, SurfaceDeleter> png(
      cairo_image_surface_create_from_png(path("skill.png").c_str()));
  ASSERT_EQ(cairo_surface_status(png.get()), CAIRO_STATUS_SUCCESS);
  ASSERT_EQ(cairo_image_surface_get_width(png.get()), 900);
  ASSERT_EQ(cairo_image_surface_get_height(png.get()), 720);
  cairo_surface_flush(png.get());
  const unsigned char* data = cairo_image_surface_get_data(png.get());
  const int stride = cairo_image_surface_get_stride(png.get());
  auto pixel = [&](int x, int y) {  // 0xRRGGBB (cairo keeps pixels as native-endian words)
    std::uint32_t v = 0;
    std::memcpy(&v, data + y * stride + 4 * x, 4);
    return v & 0xffffffu;
  };
  EXPECT_EQ(pixel(2, 2), 0xffffffu) << "the ground is white";
  int red = 0, dark_title = 0, partial = 0;
  for (int y = 0; y < 720; ++y) {
    for (int x = 0; x < 900; ++x) {
      const std::uint32_t p = pixel(x, y);
      const int r8 = static_cast<int>(p >> 16), g8 = static_cast<int>((p >> 8) & 0xff),
                b8 = static_cast<int>(p & 0xff);
      if (r8 > 180 && g8 < 80 && b8 < 80) ++red;
      if (y < 32 && r8 < 80 && g8 < 80 && b8 < 80) ++dark_title;
      if (y < 32 && r8 > 80 && r8 < 230 && r8 == g8 && g8 == b8) ++partial;
    }
  }
  EXPECT_GT(red, 500) << "the reproductions are drawn in red";
  EXPECT_GT(dark_title, 100) << "the title is drawn";
  EXPECT_GT(partial, 50) << "the title's edges are antialiased";
}

TEST_F(SkillPlot, WritesAnSvgWithShapesAndText) {
  const ProcessResult r = plot("skill.svg");
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream in(path("skill.svg"));
  std::stringstream svg;
  svg << in.rdbuf();
  const std::string s = svg.str();
  EXPECT_EQ(s.rfind("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"900\" height=\"720\"", 0),
            0u);
  for (const char* part :
       {"<polyline", "<ellipse", "<circle", "<text", "gmr model, K=3", "</svg>"}) {
    EXPECT_NE(s.find(part), std::string::npos) << part;
  }
}

TEST_F(SkillPlot, RefusesAnUnknownFigureFormat) {
  const ProcessResult r = plot("skill.jpg");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find(".svg or .png"), std::string::npos) << r.output;
}

TEST_F(SkillPlot, AHandWrittenCertificateDoesNotMakeAModelStable) {
  // The GMR model claims a certificate it does not have; rhr recomputes it and refuses.
  std::string doc;
  {
    std::ifstream in(path("skill.yaml"));
    std::stringstream ss;
    ss << in.rdbuf();
    doc = ss.str();
  }
  const std::string none = "certificate: {max_eigenvalues: [], certified: false}";
  const std::size_t at = doc.find(none);
  ASSERT_NE(at, std::string::npos) << doc;
  doc.replace(at, none.size(), "certificate: {max_eigenvalues: [-1, -1, -1], certified: true}");
  std::ofstream(path("claimed.yaml")) << doc;
  const std::string reproduce = rhr_ + " skill reproduce --model " + path("claimed.yaml") +
                                " --from 5,5 --out " + path("traj.csv");
  const ProcessResult refused = run(reproduce);
  EXPECT_NE(refused.status, 0);
  EXPECT_NE(refused.output.find("claimed.yaml: not certified stable (component "),
            std::string::npos)
      << refused.output;
  EXPECT_FALSE(fs::exists(path("traj.csv")));
  const ProcessResult plotted = run(rhr_ + " skill plot --model " + path("claimed.yaml") +
                                    " --demos " + path("demos.csv") + " --out " + path("c.svg"));
  EXPECT_NE(plotted.status, 0);
  EXPECT_NE(plotted.output.find("not certified stable"), std::string::npos) << plotted.output;
  // The user may still run it, knowingly.
  const ProcessResult allowed = run(reproduce + " --allow-uncertified --steps 100");
  EXPECT_EQ(allowed.status, 0) << allowed.output;
}

TEST(RhrStart, LoadsNoImageLibrary) {
  // What the dynamic loader maps at start, as ldd lists it.
  const ProcessResult r = run("LD_TRACE_LOADED_OBJECTS=1 " + std::string(RHR_BINARY));
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_NE(r.output.find("librhr_core"), std::string::npos) << r.output;
  for (const char* lib : {"opencv", "cairo", "libpng", "fontconfig", "freetype", "libX11"}) {
    EXPECT_EQ(r.output.find(lib), std::string::npos) << lib << " at start:\n" << r.output;
  }
}

}  // namespace
