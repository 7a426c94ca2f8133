#include "robot_perception.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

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
    set_base_offset();
  } catch (const std::exception& e) {
    pair_.reset();
    log_.warn("perception has nothing to look at: {}", e.what());
  }
}

void RobotPerception::set_base_offset() {
  // Locomotion's odometry is the middle of the soles; positions seen from the base are
  // placed from the base's own pose, the soles' middle in the base frame taken back.
  if (!locomotion_ || !model_->has_link("l_sole") || !model_->has_link("r_sole")) return;
  const auto names = plant_.joint_names();
  const auto encoders = plant_.sensors().encoders;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model_->dof()));
  for (std::size_t i = 0; i < names.size() && i < static_cast<std::size_t>(encoders.size()); ++i) {
    if (const auto k = model_->joint_index(names[i])) {
      q[static_cast<Eigen::Index>(*k)] = encoders[static_cast<Eigen::Index>(i)];
    }
  }
  const Eigen::Vector3d middle = 0.5 * (model_->link_pose(q, "l_sole").translation() +
                                        model_->link_pose(q, "r_sole").translation());
  world_.set_base_offset(-middle.head<2>());
  log_.info("the base stands ({:.3f}, {:.3f}) m from the middle of the soles", -middle.x(),
            -middle.y());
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
    latest_ = frame;
    latest_capture_s_ = t_s;
    latest_capture_unix_s_ =
        std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    latest_detections_ = detections;
    ++sequence_;
    last_error_.clear();
  } catch (const std::exception& e) {
    // Said once per kind of failure, not at every frame.
    if (e.what() != last_error_) log_.warn("perception skipped a frame: {}", e.what());
    last_error_ = e.what();
  }
}

std::vector<sdk::VideoFrame> RobotPerception::encode_latest(const sdk::VideoSettings& settings,
                                                            std::uint64_t after_sequence) {
  if (!latest_ || sequence_ <= after_sequence) return {};
  // Sessions asking alike share one encoding of a capture.
  if (encoded_sequence_ == sequence_ && encoded_settings_ == settings) return encoded_;
  const bool png = settings.encoding == "png";
  std::vector<int> options;
  if (png) {
    options = {cv::IMWRITE_PNG_COMPRESSION,
               1};  // fast: PNG is the lossless choice, not the small one
  } else {
    options = {cv::IMWRITE_JPEG_QUALITY, std::clamp(settings.quality, 1, 100)};
  }
  std::vector<sdk::VideoFrame> out;
  std::vector<uchar> bytes;
  for (const bool left : {true, false}) {
    const cv::Mat& image = left ? latest_->left : latest_->right;
    if (image.empty()) continue;
    const auto t0 = std::chrono::steady_clock::now();
    if (!cv::imencode(png ? ".png" : ".jpg", image, bytes, options)) {
      throw std::runtime_error(std::string("cannot encode the ") + (left ? "left" : "right") +
                               " camera's image as " + settings.encoding);
    }
    sdk::VideoFrame f;
    f.camera = left ? "left" : "right";
    f.encoding = png ? "png" : "jpeg";
    f.encode_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    f.data.assign(bytes.begin(), bytes.end());
    f.width = image.cols;
    f.height = image.rows;
    f.sequence = sequence_;
    f.capture_s = latest_capture_s_;
    f.capture_unix_s = latest_capture_unix_s_;
    for (const auto& d : latest_detections_) {
      const cv::Rect& box = left ? d.box_left : d.box_right;
      if (box.area() <= 0) continue;
      sdk::FrameDetection fd;
      fd.object_id = d.object_id;
      fd.colour = d.colour;
      fd.x = box.x;
      fd.y = box.y;
      fd.width = box.width;
      fd.height = box.height;
      fd.distance_m = d.distance_m;
      fd.bearing_rad = d.bearing_rad;
      fd.confidence = d.confidence;
      f.detections.push_back(std::move(fd));
    }
    out.push_back(std::move(f));
  }
  encoded_sequence_ = sequence_;
  encoded_settings_ = settings;
  encoded_ = out;
  return out;
}

}  // namespace rhr::core

extern "C" __attribute__((visibility("default"))) rhr::core::RobotVision* rhr_make_robot_vision(
    rhr::sdk::Plant& plant, rhr::sdk::Perception& perception, rhr::sdk::Locomotion* locomotion,
    rhr::sdk::Store* store, spdlog::logger& log) {
  return new rhr::core::RobotPerception(plant, perception, locomotion, store, log);
}
