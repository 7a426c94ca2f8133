find_package(yaml-cpp REQUIRED)

rhr_add_plugin(rhr_lipm_walk VERSION 1.0.0 COMPONENTS lipm_walk:locomotion
  SOURCES src/lipm_walk.cpp src/preview_control.cpp src/footsteps.cpp src/keepout_map.cpp)
target_link_libraries(rhr_lipm_walk PRIVATE yaml-cpp)

if(RHR_BUILD_TESTS)
  rhr_add_contract_test(rhr_lipm_walk COMPONENT lipm_walk KIND locomotion)
  # The walker on the real simbody plant, both loaded through the runtime's loader.
  add_executable(rhr_lipm_walk_tests tests/walk_test.cpp tests/planner_test.cpp
    tests/keepout_map_test.cpp src/preview_control.cpp src/footsteps.cpp src/keepout_map.cpp)
  target_include_directories(rhr_lipm_walk_tests PRIVATE src)
  target_link_libraries(rhr_lipm_walk_tests PRIVATE rhr_core yaml-cpp GTest::gtest_main)
  target_compile_definitions(rhr_lipm_walk_tests PRIVATE
    RHR_SOURCE_DIR="${PROJECT_SOURCE_DIR}" RHR_PLUGIN_DIR="${RHR_BUILD_PLUGIN_DIR}")
  add_dependencies(rhr_lipm_walk_tests rhr_lipm_walk rhr_simbody)
  rhr_project_target(rhr_lipm_walk_tests)
  gtest_discover_tests(rhr_lipm_walk_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
  # Draws one go-to as an SVG (doc/goto-moon.svg): rhr_lipm_walk_plot OUT.svg
  add_executable(rhr_lipm_walk_plot tools/goto_plot.cpp src/keepout_map.cpp)
  target_include_directories(rhr_lipm_walk_plot PRIVATE src tests)
  target_link_libraries(rhr_lipm_walk_plot PRIVATE rhr_core yaml-cpp)
  target_compile_definitions(rhr_lipm_walk_plot PRIVATE
    RHR_SOURCE_DIR="${PROJECT_SOURCE_DIR}" RHR_PLUGIN_DIR="${RHR_BUILD_PLUGIN_DIR}")
  add_dependencies(rhr_lipm_walk_plot rhr_lipm_walk rhr_simbody)
  rhr_project_target(rhr_lipm_walk_plot)
endif()
