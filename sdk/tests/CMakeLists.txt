include(GoogleTest)
add_executable(rhr_sdk_tests parameter_test.cpp kinematics_test.cpp skill_io_test.cpp stability_test.cpp
                             task_space_test.cpp skill_refinement_test.cpp
                             demonstration_io_test.cpp input_limits_test.cpp scene_objects_test.cpp)
# yaml-cpp: the nesting scan is checked against yaml-cpp's own trees.
target_link_libraries(rhr_sdk_tests PRIVATE rhr_sdk GTest::gtest_main yaml-cpp)
target_compile_definitions(rhr_sdk_tests PRIVATE RHR_TEST_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
target_include_directories(rhr_sdk_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
rhr_project_target(rhr_sdk_tests)
gtest_discover_tests(rhr_sdk_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS sanitize)

# The RCP codec on its own: parse/format of every command, generated round trips, bad input.
add_executable(rhr_sdk_rcp_tests rcp_test.cpp)
target_link_libraries(rhr_sdk_rcp_tests PRIVATE rhr_sdk GTest::gtest_main)
rhr_project_target(rhr_sdk_rcp_tests)
gtest_discover_tests(rhr_sdk_rcp_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS sanitize)
