#pragma once
// The colour_blobs perception component: the seed's vision server (§2.1.1.1, Figure 2.7)
// — colour look-up table, runs, blobs, merging and sanity checks against the catalogue,
// stereo along rectified rows. See README.md.

#include <memory>
#include <string>
#include <vector>

#include "colour_table.hpp"
#include "recognition.hpp"
#include "rhr/sdk/perception.hpp"
#include "segmentation.hpp"
#include "stereo.hpp"

namespace rhr::plugins::colour_blobs {

class ColourBlobsPerception : public sdk::Perception {
 public:
  static std::vector<sdk::ParamSpec> parameters();

  void configure(const sdk::ComponentContext& context, const sdk::Params& params) override;
  std::vector<std::string> set_catalogue(const std::vector<sdk::CatalogueObject>& objects) override;
  std::vector<sdk::Detection> detect(const sdk::StereoFrame& frame) override;

  /// The table in use (after configure).
  const ColourTable& table() const { return *table_; }

 private:
  static void check_frame(const sdk::StereoFrame& frame);

  std::shared_ptr<const ColourTable> table_;
  std::int64_t min_area_ = 20;
  bool rectify_ = true;
  MatchOptions match_;
  RecognitionOptions recognition_;
  std::vector<sdk::CatalogueObject> catalogue_;
  std::vector<ObjectModel> objects_;
  Rectifier rectifier_;
  Segmentation left_, right_;
  // The last frame and what was found in it: a frame equal to it in every pixel and number
  // (a robot standing still before a still scene) gets the same detections, restamped.
  bool same_as_last(const sdk::StereoFrame& frame) const;
  bool have_last_ = false;
  sdk::StereoFrame last_;
  std::vector<sdk::Detection> last_detections_;
};

}  // namespace rhr::plugins::colour_blobs
