// Stereo: triangulation and its covariance, sub-pixel disparity from rows of runs, and the
// rectification of a pair whose right camera is turned and shifted, on exactly ray-cast
// spheres (any extrinsics can be made here; the plant's head has only one).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "ray_cast.hpp"
#include "rhr/sdk/perception.hpp"
#include "stereo.hpp"
#include "vision_under_test.hpp"

namespace {

using colour_blobs_test::cast_pair;
using colour_blobs_test::head_left;
using colour_blobs_test::head_right_in_left;
using colour_blobs_test::PerceptionUnderTest;
using colour_blobs_test::Sphere;
using rhr::plugins::colour_blobs::RectifiedGeometry;
using rhr::plugins::colour_blobs::triangulate;

const cv::Vec3b kRed(30, 30, 230), kGreen(40, 210, 40), kBlue(220, 60, 30);

rhr::sdk::CatalogueObject ball(const std::string& id, const std::string& colour, double radius) {
  rhr::sdk::CatalogueObject o;
  o.id = id;
  o.colour = colour;
  o.size = Eigen::Vector3d::Constant(2 * radius);
  return o;
}

const rhr::sdk::Detection* find(const std::vector<rhr::sdk::Detection>& ds, const std::string& id) {
  for (const auto& d : ds) {
    if (d.object_id == id) return &d;
  }
  return nullptr;
}

TEST(Triangulation, APixelAndADisparityGiveThePointAndItsCovariance) {
  RectifiedGeometry g;
  g.fx = 277;
  g.fy = 270;
  g.cx = 159.5;
  g.cy = 119.5;
  g.baseline_m = 0.06;
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  base.translate(Eigen::Vector3d(0.1, 0.2, 0.5))
      .rotate(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  // A point 2 m ahead, 0.25 m to the left, 0.1 m down, in the camera's own axes.
  const Eigen::Vector3d p_cam(2.0, 0.25, -0.1);
  const double u = g.cx + g.fx * (-p_cam.y() / p_cam.x());
  const double v = g.cy + g.fy * (-p_cam.z() / p_cam.x());
  const double d = g.fx * g.baseline_m / p_cam.x();
  const auto t = triangulate(g, u, v, d, 0.5, 0.2, base);
  EXPECT_LT((t.position - base * p_cam).norm(), 1e-12);
  EXPECT_NEAR(t.depth_m, 2.0, 1e-12);
  // The covariance is J·diag(σ²)·Jᵀ: check it against finite differences of the map.
  const auto at = [&](double du, double dv, double dd) {
    return triangulate(g, u + du, v + dv, d + dd, 0, 0, base).position;
  };
  const double h = 1e-6;
  Eigen::Matrix3d j;
  j.col(0) = (at(h, 0, 0) - at(-h, 0, 0)) / (2 * h);
  j.col(1) = (at(0, h, 0) - at(0, -h, 0)) / (2 * h);
  j.col(2) = (at(0, 0, h) - at(0, 0, -h)) / (2 * h);
  const Eigen::Matrix3d expected =
      j * Eigen::Vector3d(0.25, 0.25, 0.04).asDiagonal() * j.transpose();
  EXPECT_LT((t.covariance - expected).norm(), 1e-8 * expected.norm());
  EXPECT_LT((t.covariance - t.covariance.transpose()).norm(), 1e-15);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(t.covariance);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0);
  // Depth is the uncertain direction: σ_depth = depth²·σ_d/(f·B).
  const Eigen::Vector3d ray = (base.linear() * p_cam).normalized();
  EXPECT_NEAR(std::sqrt(ray.dot(t.covariance * ray)), 4.0 * 0.2 / (277 * 0.06), 2e-3);
}

// Spheres from 0.4 to 3 m, across the view: each found where it is, within
// 2 cm + 3 % of its distance + its radius, and its covariance grows with distance.
TEST(Stereo, SpheresOfARectifiedPairAreLocated) {
  PerceptionUnderTest vision;
  struct Ball {
    Eigen::Vector3d at;
    double r;
    const char* colour;
    cv::Vec3b bgr;
  };
  const Ball balls[] = {{{0.45, 0.10, 0.35}, 0.03, "red", kRed},
                        {{1.2, -0.35, 0.25}, 0.05, "green", kGreen},
                        {{2.0, 0.6, 0.5}, 0.06, "blue", kBlue},
                        {{3.0, -0.8, 0.3}, 0.08, "red", kRed}};
  std::vector<Sphere> spheres;
  std::vector<rhr::sdk::CatalogueObject> catalogue;
  for (std::size_t i = 0; i < 4; ++i) {
    spheres.push_back({balls[i].at, balls[i].r, balls[i].bgr});
    catalogue.push_back(ball("ball" + std::to_string(i), balls[i].colour, balls[i].r));
  }
  ASSERT_TRUE(vision.perception->set_catalogue(catalogue).empty());
  const auto frame = cast_pair(spheres, head_left(), head_right_in_left());
  const auto found = vision.perception->detect(frame);
  double previous_sigma = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    const auto* d = find(found, "ball" + std::to_string(i));
    ASSERT_NE(d, nullptr) << "ball " << i << " at " << balls[i].at.transpose() << " not found";
    const double distance = (balls[i].at - head_left().translation()).norm();
    const double error = (d->position_base - balls[i].at).norm();
    EXPECT_LT(error, 0.02 + 0.03 * distance + balls[i].r) << "ball " << i;
    EXPECT_NEAR(d->distance_m, std::hypot(d->position_base.x(), d->position_base.y()), 1e-12);
    EXPECT_NEAR(d->bearing_rad, std::atan2(balls[i].at.y(), balls[i].at.x()), 0.03) << i;
    EXPECT_EQ(d->colour, balls[i].colour);
    EXPECT_DOUBLE_EQ(d->time_s, 2.5);
    const double sigma = std::sqrt(d->covariance.trace());
    EXPECT_GT(sigma, previous_sigma) << "farther is less certain";
    previous_sigma = sigma;
  }
}

// The right camera turned by 1.5° about each axis and shifted 4 mm down and 3 mm ahead:
// rows no longer match, and rectification restores them.
TEST(Stereo, APerturbedPairIsRectified) {
  Eigen::Isometry3d perturbed = head_right_in_left();
  perturbed.translation() += Eigen::Vector3d(0.003, 0, -0.004);
  const double a = 1.5 * rhr::sdk::kPi / 180;
  perturbed.rotate(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()));
  const std::vector<Sphere> spheres = {{{0.6, 0.15, 0.30}, 0.04, kRed},
                                       {{1.5, -0.3, 0.40}, 0.06, kGreen},
                                       {{2.5, 0.4, 0.20}, 0.08, kBlue}};
  const std::vector<rhr::sdk::CatalogueObject> catalogue = {
      ball("a", "red", 0.04), ball("b", "green", 0.06), ball("c", "blue", 0.08)};
  const auto frame = cast_pair(spheres, head_left(), perturbed);

  PerceptionUnderTest rectifying;
  ASSERT_TRUE(rectifying.perception->set_catalogue(catalogue).empty());
  const auto found = rectifying.perception->detect(frame);
  int within = 0;
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    const auto* d = find(found, catalogue[i].id);
    ASSERT_NE(d, nullptr) << catalogue[i].id << " not found after rectification";
    const double distance = (spheres[i].centre - head_left().translation()).norm();
    const double error = (d->position_base - spheres[i].centre).norm();
    EXPECT_LT(error, 0.02 + 0.03 * distance + spheres[i].radius) << catalogue[i].id;
    within += error < 0.02 + 0.03 * distance + spheres[i].radius;
    // Boxes are given in the original images: the left one holds the sphere's pixel.
    const Eigen::Vector3d c = head_left().inverse() * spheres[i].centre;
    const cv::Point2d px(frame.left_info.cx - frame.left_info.fx * c.y() / c.x(),
                         frame.left_info.cy - frame.left_info.fy * c.z() / c.x());
    EXPECT_TRUE(d->box_left.contains(cv::Point(static_cast<int>(px.x), static_cast<int>(px.y))))
        << catalogue[i].id;
  }
  ASSERT_EQ(within, 3);

  // Taken as rectified, the same frame loses objects or misplaces them.
  rhr::sdk::Params as_rectified;
  as_rectified.set("rectify", false);
  PerceptionUnderTest naive(as_rectified);
  ASSERT_TRUE(naive.perception->set_catalogue(catalogue).empty());
  const auto naive_found = naive.perception->detect(frame);
  int naive_within = 0;
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    const auto* d = find(naive_found, catalogue[i].id);
    if (!d) continue;
    const double distance = (spheres[i].centre - head_left().translation()).norm();
    naive_within +=
        (d->position_base - spheres[i].centre).norm() < 0.02 + 0.03 * distance + spheres[i].radius;
  }
  EXPECT_LT(naive_within, 3) << "without rectification the perturbed pair should fail";
}

TEST(Stereo, SwappedCamerasAreRefused) {
  PerceptionUnderTest vision;
  auto frame = cast_pair({{{1.0, 0, 0.4}, 0.05, kRed}}, head_left(), head_right_in_left());
  std::swap(frame.left, frame.right);
  frame.right_in_left = head_right_in_left().inverse();
  try {
    vision.perception->detect(frame);
    ADD_FAILURE() << "a swapped pair was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("right_in_left"), std::string::npos) << e.what();
  }
}

}  // namespace
