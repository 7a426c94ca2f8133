#pragma once
// `rhr perceive --scene FILE ...`: the tool a user points at a scene. The default plant on
// the scene, settled standing, head turned, both cameras rendered, perception run with the
// scene's objects as catalogue, the detections printed (or written as JSON lines).

namespace rhr::apps {

/// The command lives in a module, librhr_perceive.so beside the figure module (it handles
/// images, which no other command loads at start-up). Its entry point, extern "C" under
/// this name, takes the words after "perceive" and returns the exit code (2 for bad usage,
/// 1 when something fails).
using PerceiveMainFn = int (*)(int argc, const char* const* argv);
inline constexpr const char* kPerceiveMainSymbol = "rhr_perceive_main";

}  // namespace rhr::apps
