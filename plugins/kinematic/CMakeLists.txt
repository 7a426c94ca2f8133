rhr_add_plugin(rhr_kinematic VERSION 1.0.0 COMPONENTS kinematic:plant
  SOURCES src/kinematic_plant.cpp)
if(RHR_BUILD_TESTS)
  rhr_add_contract_test(rhr_kinematic COMPONENT kinematic KIND plant)
endif()
if(RHR_BUILD_TESTS)
  # The same source, registered statically into the test executable.
  add_executable(rhr_kinematic_tests tests/kinematic_plant_test.cpp src/kinematic_plant.cpp)
  target_compile_definitions(rhr_kinematic_tests PRIVATE RHR_STATIC_COMPONENTS
    RHR_PLUGIN_VERSION="1.0.0" RHR_TEST_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
  target_link_libraries(rhr_kinematic_tests PRIVATE rhr_core GTest::gtest_main)
  rhr_project_target(rhr_kinematic_tests)
  gtest_discover_tests(rhr_kinematic_tests DISCOVERY_TIMEOUT 60)
endif()
