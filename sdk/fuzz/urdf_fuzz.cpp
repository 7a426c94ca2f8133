// libFuzzer target for URDF robot descriptions (sdk::RobotModel::from_urdf_string): any
// bytes give a model or a KinematicsError that names the source, never a crash, hang or
// leak; a model read has its kinematics computed at the zero pose.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "fuzz_support.hpp"
#include "rhr/sdk/kinematics.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(rhr::fuzz::as_text(data, size));
  rhr::sdk::RobotModel model;
  try {
    model = rhr::sdk::RobotModel::from_urdf_string(text, "fuzz.urdf");
  } catch (const rhr::sdk::KinematicsError& e) {
    rhr::fuzz::expect_named(e.what(), "fuzz.urdf");
    return 0;
  }
  const Eigen::VectorXd q =
      model.clamp(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model.dof())));
  const auto poses = model.forward_kinematics(q);
  if (poses.size() != model.link_names().size()) std::abort();
  for (const auto& link : model.link_names()) (void)model.jacobian(q, link);
  return 0;
}
