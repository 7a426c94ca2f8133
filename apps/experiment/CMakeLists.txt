# The seed's teaching experiments (issue 13 §4): `rhr experiment` and its tests and bench.
# The loop loads its plugins by name through core's loader, so the library links core only.
add_library(rhr_experiment STATIC src/teaching_experiment.cpp src/self_exploration.cpp)
target_include_directories(rhr_experiment PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rhr_experiment PUBLIC rhr_core)
set_target_properties(rhr_experiment PROPERTIES POSITION_INDEPENDENT_CODE ON)
rhr_project_target(rhr_experiment)

if(RHR_BUILD_TESTS)
  include(GoogleTest)
  add_executable(rhr_experiment_tests tests/experiment_test.cpp)
  target_link_libraries(rhr_experiment_tests PRIVATE rhr_experiment GTest::gtest_main)
  target_compile_definitions(rhr_experiment_tests PRIVATE
    RHR_SOURCE_DIR="${PROJECT_SOURCE_DIR}" RHR_PLUGIN_DIR="${RHR_BUILD_PLUGIN_DIR}")
  add_dependencies(rhr_experiment_tests rhr_simbody rhr_scripted_teacher rhr_seds_gmm rhr_dls_arm)
  rhr_project_target(rhr_experiment_tests)
  gtest_discover_tests(rhr_experiment_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endif()
