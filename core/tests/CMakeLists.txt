include(GoogleTest)
add_subdirectory(fixtures)

# Loader tests against the broken fixture plugins.
add_executable(rhr_loader_tests loader_test.cpp)
target_link_libraries(rhr_loader_tests PRIVATE rhr_core GTest::gtest_main)
target_compile_definitions(rhr_loader_tests PRIVATE RHR_TEST_FIXTURE_DIR="${RHR_TEST_FIXTURE_DIR}")
add_dependencies(rhr_loader_tests ${RHR_FIXTURE_TARGETS})
rhr_project_target(rhr_loader_tests)
gtest_discover_tests(rhr_loader_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS sanitize)

# The same registration macro, built into the executable instead of a plugin.
add_executable(rhr_static_registration_tests static_registration_test.cpp fixtures/static_console.cpp)
target_link_libraries(rhr_static_registration_tests PRIVATE rhr_core GTest::gtest_main)
set_source_files_properties(fixtures/static_console.cpp PROPERTIES
  COMPILE_DEFINITIONS RHR_STATIC_COMPONENTS)
rhr_project_target(rhr_static_registration_tests)
gtest_discover_tests(rhr_static_registration_tests DISCOVERY_TIMEOUT 60)

# Unit tests of the runtime: role graphs (checked against the in-tree plugins), the
# executor, the delay stage of links and the RCP command server. The loader and static
# registration tests above keep their own executables: one needs the broken fixtures, the
# other a component linked into the executable, which would change what these tests see.
add_executable(rhr_core_tests
  graph_test.cpp
  executor_test.cpp
  delayed_link_test.cpp
  command_server_test.cpp
  command_log_test.cpp
  runtime_delay_test.cpp
  video_link_test.cpp
  subtask_test.cpp
)
target_link_libraries(rhr_core_tests PRIVATE rhr_core GTest::gtest_main)
target_compile_definitions(rhr_core_tests PRIVATE RHR_TEST_PLUGIN_DIR="${RHR_BUILD_PLUGIN_DIR}")
add_dependencies(rhr_core_tests rhr_inproc rhr_kinematic rhr_scripted_operator)
# command_log_test.cpp tests a class private to core's role hosts.
target_include_directories(rhr_core_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support
                                                  ${PROJECT_SOURCE_DIR}/core/src/roles)
rhr_project_target(rhr_core_tests)
gtest_discover_tests(rhr_core_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS sanitize)
