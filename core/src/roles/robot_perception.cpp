#include "robot_perception.hpp"

#include <spdlog/spdlog.h>

namespace rhr::core {

RobotPerception::RobotPerception(sdk::Plant& plant, sdk::Perception& perception,
                                 sdk::Locomotion* locomotion, sdk::Store* store,
                                 spdlog::logger& log)
    : plant_(plant), perception_(perception), locomotion_(locomotion), store_(store), log_(log) {
  try {
    model_ = sdk::RobotModel::from_urdf_string(plant_.robot_description(), "the plant's robot");
    pair_ = sdk::find_stereo_pair(plant_.cameras(), *model_, plant_.joint_names(),
                                  plant_.sensors().encoders);
    log_.info("perception on cameras {} (left) and {} (right)", pair_->left.name,
              pair_->right.name);
  } catch (const std::exception& e) {
    pair_.reset();
    log_.warn("perception has nothing to look at: {}", e.what());
  }
}

void RobotPerception::refresh_catalogue(double t_s) {
  if (catalogue_read_s_ >= 0 && t_s - catalogue_read_s_ < kCatalogueRefreshS) return;
  catalogue_read_s_ = t_s;
  if (!store_) return;
  std::vector<sdk::CatalogueObject> catalogue;
  try {
    for (const auto& record : store_->find_objects({})) {
      try {
        catalogue.push_back(sdk::CatalogueObject::from_record(record));
      } catch (const std::invalid_argument& e) {
        log_.warn("catalogue: {}", e.what());
      }
    }
  } catch (const std::exception& e) {
    log_.warn("catalogue: the store could not list its objects: {}", e.what());
    return;
  }
  if (catalogue.size() != catalogue_size_) {
    log_.info("catalogue: {} object(s) from the store", catalogue.size());
    catalogue_size_ = catalogue.size();
  }
  perception_.set_catalogue(catalogue);
}

void RobotPerception::tick(double t_s) {
  if (!pair_) return;
  refresh_catalogue(t_s);
  try {
    const sdk::StereoFrame frame = sdk::capture_stereo_frame(plant_, *model_, *pair_);
    const auto detections = perception_.detect(frame);
    sdk::Pose2D odometry;
    if (locomotion_) odometry = locomotion_->odometry();
    world_.update(detections, odometry);
    world_.count_frame();
    last_error_.clear();
  } catch (const std::exception& e) {
    // Said once per kind of failure, not at every frame.
    if (e.what() != last_error_) log_.warn("perception skipped a frame: {}", e.what());
    last_error_ = e.what();
  }
}

}  // namespace rhr::core

extern "C" __attribute__((visibility("default"))) rhr::core::RobotVision* rhr_make_robot_vision(
    rhr::sdk::Plant& plant, rhr::sdk::Perception& perception, rhr::sdk::Locomotion* locomotion,
    rhr::sdk::Store* store, spdlog::logger& log) {
  return new rhr::core::RobotPerception(plant, perception, locomotion, store, log);
}
