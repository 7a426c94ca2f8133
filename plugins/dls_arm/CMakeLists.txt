rhr_add_plugin(rhr_dls_arm VERSION 1.0.0 COMPONENTS dls_arm:manipulation
  SOURCES src/dls_arm.cpp src/clik.cpp)

if(RHR_BUILD_TESTS)
  rhr_add_contract_test(rhr_dls_arm COMPONENT dls_arm KIND manipulation)
  # The arms on the real simbody plant, both loaded through the runtime's loader.
  add_executable(rhr_dls_arm_tests tests/arm_test.cpp tests/clik_test.cpp src/clik.cpp)
  target_include_directories(rhr_dls_arm_tests PRIVATE src)
  target_link_libraries(rhr_dls_arm_tests PRIVATE rhr_core GTest::gtest_main)
  target_compile_definitions(rhr_dls_arm_tests PRIVATE
    RHR_SOURCE_DIR="${PROJECT_SOURCE_DIR}" RHR_PLUGIN_DIR="${RHR_BUILD_PLUGIN_DIR}")
  add_dependencies(rhr_dls_arm_tests rhr_dls_arm rhr_simbody)
  rhr_project_target(rhr_dls_arm_tests)
  gtest_discover_tests(rhr_dls_arm_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endif()
