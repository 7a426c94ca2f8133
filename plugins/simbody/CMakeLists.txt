find_package(Simbody REQUIRED CONFIG)
find_package(OpenCV REQUIRED COMPONENTS core)
find_package(urdfdom REQUIRED)
find_package(yaml-cpp REQUIRED)

# The simulation library, shared by the plugin, its tests and its benchmark. The world's
# files are the ones that include Simbody.
set(simbody_world_sources src/world_geometry.cpp src/world_build.cpp src/world_step.cpp
  src/world_sensors.cpp)
add_library(rhr_simbody_world STATIC src/scene.cpp src/aabb_tree.cpp ${simbody_world_sources}
  src/renderer.cpp)
set_target_properties(rhr_simbody_world PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(rhr_simbody_world PUBLIC src)
target_link_libraries(rhr_simbody_world PUBLIC rhr::sdk SimTKsimbody SimTKmath SimTKcommon
  ${OpenCV_LIBS} urdfdom::urdfdom_model yaml-cpp)
# Debian's Simbody is built without NDEBUG, and its State classes change layout with
# NDEBUG: code that includes Simbody's headers must not define it (a file that does
# crashes at run time, not at compile time). EIGEN_NO_DEBUG keeps Eigen's assertions out
# of the stepping loop.
set_source_files_properties(${simbody_world_sources}
  PROPERTIES COMPILE_OPTIONS "-UNDEBUG;-DEIGEN_NO_DEBUG")
target_compile_options(rhr_simbody_world PRIVATE -O2)

rhr_add_plugin(rhr_simbody VERSION 1.0.0 COMPONENTS simbody:plant
  SOURCES src/simbody_plant.cpp LINK rhr_simbody_world)

if(RHR_BUILD_TESTS)
  rhr_add_contract_test(rhr_simbody COMPONENT simbody KIND plant)
  rhr_add_static_plugin_test(rhr_simbody_tests
    TESTS tests/physics_test.cpp tests/scene_test.cpp tests/camera_test.cpp tests/validate_test.cpp
    tests/broad_phase_test.cpp tests/speed_test.cpp
    SOURCES src/simbody_plant.cpp VERSION 1.0.0 LABELS sanitize
    DEFINITIONS RHR_TEST_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
  target_link_libraries(rhr_simbody_tests PRIVATE rhr_simbody_world)
  target_include_directories(rhr_simbody_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
endif()
