#include "robot_vision.hpp"

#include <dlfcn.h>

#include <filesystem>
#include <mutex>
#include <string>

#include "rhr/core/runtime/executor.hpp"

namespace rhr::core {

std::unique_ptr<RobotVision> make_robot_vision(sdk::Plant& plant, sdk::Perception& perception,
                                               sdk::Locomotion* locomotion, sdk::Store* store,
                                               spdlog::logger& log) {
  // Loaded once and never unloaded: loops made from it may live until the process ends.
  static std::once_flag once;
  static MakeRobotVisionFn make = nullptr;
  static std::string problem;
  std::call_once(once, [] {
    Dl_info self{};
    if (::dladdr(reinterpret_cast<void*>(&make_robot_vision), &self) == 0 || !self.dli_fname) {
      problem = "cannot tell where librhr_core is, to find the robot vision module beside it";
      return;
    }
    const std::filesystem::path module =
        (std::filesystem::path(self.dli_fname).parent_path() / RHR_ROBOT_VISION_MODULE)
            .lexically_normal();
    void* lib = ::dlopen(module.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
      problem = std::string("cannot load the robot vision module: ") + ::dlerror();
      return;
    }
    make = reinterpret_cast<MakeRobotVisionFn>(::dlsym(lib, kMakeRobotVisionSymbol));
    if (!make) problem = module.string() + ": no " + kMakeRobotVisionSymbol;
  });
  if (!make) throw RuntimeError(problem);
  return std::unique_ptr<RobotVision>(make(plant, perception, locomotion, store, log));
}

}  // namespace rhr::core
