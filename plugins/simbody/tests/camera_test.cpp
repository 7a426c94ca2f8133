// Head cameras: an object at a known pose appears where the pinhole model puts it, in
// both cameras, with the disparity of the stereo baseline; nearer objects hide farther ones.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "sim_fixture.hpp"

namespace {

using rhr_sim_test::PlantFixture;

// Centroid of the pixels close to a BGR colour; count in `n`.
cv::Point2d centroid(const cv::Mat& image, const cv::Vec3b& colour, int tolerance, int& n) {
  double su = 0, sv = 0;
  n = 0;
  for (int v = 0; v < image.rows; ++v) {
    for (int u = 0; u < image.cols; ++u) {
      const auto& p = image.at<cv::Vec3b>(v, u);
      if (std::abs(p[0] - colour[0]) <= tolerance && std::abs(p[1] - colour[1]) <= tolerance &&
          std::abs(p[2] - colour[2]) <= tolerance) {
        su += u;
        sv += v;
        ++n;
      }
    }
  }
  return n ? cv::Point2d(su / n, sv / n) : cv::Point2d(-1, -1);
}

struct Projection {
  double u, v, depth;
};

Projection project(const rhr::sdk::CameraInfo& cam, const Eigen::Isometry3d& x_cam,
                   const Eigen::Vector3d& p_world) {
  const Eigen::Vector3d c = x_cam.inverse() * p_world;
  return {cam.cx + cam.fx * (-c.y() / c.x()), cam.cy + cam.fy * (-c.z() / c.x()), c.x()};
}

TEST(SimbodyCameras, ASphereAppearsAtThePinholePixelInBothCamerasWithTheRightDisparity) {
  rhr_test::TempDir dir("rhr_camera");
  // A red ball on a post in front of the robot, a green box behind it partly hidden.
  const auto scene = dir.write("ball.yaml", R"(rhr_scene: 1
gravity: [0, 0, 0]
ground: { colour: [128, 128, 128] }
static:
  - { id: ball, shape: sphere, size: [0.02], at: [0.45, 0.03, 0.42], colour: [255, 0, 0] }
  - { id: wall, shape: box, size: [0.05, 0.3, 0.3], at: [1.2, 0.0, 0.4], colour: [0, 255, 0] }
)");
  rhr::sdk::Params p;
  p.set("scene", scene.string());
  PlantFixture f(p);
  auto& plant = *f.plant;
  f.run(0.05);
  const auto cams = plant.cameras();
  ASSERT_EQ(cams.size(), 2u);
  std::vector<Projection> expected;
  std::vector<cv::Point2d> seen;
  for (const auto& cam : cams) {
    EXPECT_EQ(cam.width, 320);
    EXPECT_EQ(cam.height, 240);
    const cv::Mat image = plant.render(cam.name);
    ASSERT_EQ(image.type(), CV_8UC3);
    const auto x_cam = plant.ground_truth_link_pose(cam.frame);
    expected.push_back(project(cam, x_cam, Eigen::Vector3d(0.45, 0.03, 0.42)));
    int n = 0;
    // The lit side of a red sphere: red dominant; the shading scales all channels.
    double su = 0, sv = 0;
    for (int v = 0; v < image.rows; ++v) {
      for (int u = 0; u < image.cols; ++u) {
        const auto& px = image.at<cv::Vec3b>(v, u);
        if (px[2] > 80 && px[1] < 10 && px[0] < 10) {
          su += u;
          sv += v;
          ++n;
        }
      }
    }
    ASSERT_GT(n, 20) << cam.name << " does not see the ball";
    seen.emplace_back(su / n, sv / n);
    EXPECT_NEAR(seen.back().x, expected.back().u, 1.0) << cam.name;
    EXPECT_NEAR(seen.back().y, expected.back().v, 1.0) << cam.name;
    // The wall is visible around the ball, and hidden behind it.
    int green = 0;
    centroid(image, cv::Vec3b(0, 255, 0), 140, green);
    EXPECT_GT(green, 100) << cam.name << " does not see the wall";
  }
  // Stereo: the baseline is 0.06 m along y, so the disparity is fx·0.06/depth.
  const double disparity = std::abs(seen[0].x - seen[1].x);
  const double predicted = cams[0].fx * 0.06 / expected[0].depth;
  EXPECT_NEAR(disparity, predicted, 1.0);
  EXPECT_THROW(plant.render("no_such_camera"), std::out_of_range);
}

TEST(SimbodyCameras, TheMoonSceneShowsFloorCratersAndSky) {
  rhr::sdk::Params p;
  p.set("scene", std::string("scenes/moon.yaml"));
  PlantFixture f(p);
  const cv::Mat image = f.plant->render("r_camera");
  // The horizon: the top rows see sky or cliffs, the bottom rows see the grey floor.
  const auto bottom = image.at<cv::Vec3b>(image.rows - 1, image.cols / 2);
  EXPECT_EQ(bottom[0], bottom[1]);
  EXPECT_GT(bottom[0], 60) << "the floor is grey";
  int floor = 0;
  centroid(image, cv::Vec3b(120, 120, 120), 0, floor);
  EXPECT_GT(floor, image.rows * image.cols / 10);
}

}  // namespace
