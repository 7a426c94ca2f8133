find_package(yaml-cpp REQUIRED)

# The vision pipeline (colour file, look-up table, runs and blobs, stereo, recognition),
# private to the plugin; its tests and the perception benchmark link it as a static
# library. It needs OpenCV's core (cv::Mat, through the SDK) and nothing of imgproc.
add_library(rhr_colour_blobs_vision STATIC src/colour_classes.cpp src/colour_table.cpp
  src/segmentation.cpp src/stereo.cpp src/recognition.cpp)
set_target_properties(rhr_colour_blobs_vision PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(rhr_colour_blobs_vision PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(rhr_colour_blobs_vision PUBLIC rhr::sdk PRIVATE yaml-cpp)
rhr_project_target(rhr_colour_blobs_vision)
# The per-pixel loop is written for the optimiser.
target_compile_options(rhr_colour_blobs_vision PRIVATE -O3)

rhr_add_plugin(rhr_colour_blobs VERSION 1.0.0 COMPONENTS colour_blobs:perception
  SOURCES src/colour_blobs.cpp LINK rhr_colour_blobs_vision)

if(RHR_BUILD_TESTS)
  rhr_add_contract_test(rhr_colour_blobs COMPONENT colour_blobs KIND perception)
  # The pipeline's parts and bad input (sanitizer label), against OpenCV's own functions
  # where it has them.
  rhr_add_static_plugin_test(rhr_colour_blobs_tests
    TESTS tests/colour_file_test.cpp tests/segmentation_test.cpp tests/stereo_test.cpp
          tests/bad_input_test.cpp
    SOURCES src/colour_blobs.cpp VERSION 1.0.0 LABELS sanitize
    DEFINITIONS RHR_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(rhr_colour_blobs_tests PRIVATE rhr_colour_blobs_vision opencv_imgproc)
  target_include_directories(rhr_colour_blobs_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  # Frames rendered by the simbody plant (loaded as a plugin) on the Moon and lab scenes,
  # against the plant's ground truth.
  if(TARGET rhr_simbody)
    rhr_add_static_plugin_test(rhr_colour_blobs_scene_tests
      TESTS tests/scene_test.cpp tests/accuracy_test.cpp
      SOURCES src/colour_blobs.cpp VERSION 1.0.0
      DEFINITIONS RHR_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                  RHR_TEST_PLUGIN_DIR="${RHR_BUILD_PLUGIN_DIR}")
    target_link_libraries(rhr_colour_blobs_scene_tests PRIVATE rhr_colour_blobs_vision yaml-cpp)
    target_include_directories(rhr_colour_blobs_scene_tests PRIVATE
      ${CMAKE_CURRENT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/tests/support)
    add_dependencies(rhr_colour_blobs_scene_tests rhr_simbody)
  endif()
endif()
