# Integration, end-to-end and contract tests; benchmarks in bench/.
include(GoogleTest)
add_subdirectory(contract)

add_executable(rhr_cli_tests cli/rhr_cli_test.cpp)
target_link_libraries(rhr_cli_tests PRIVATE GTest::gtest_main)
target_compile_definitions(rhr_cli_tests PRIVATE
  RHR_BINARY="$<TARGET_FILE:rhr>"
  RHR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RHR_FIXTURE_DIR="${RHR_TEST_FIXTURE_DIR}")
add_dependencies(rhr_cli_tests rhr rhr_inproc rhr_kinematic rhr_scripted_operator rhr_tcp rhr_sqlite
                 ${RHR_FIXTURE_TARGETS})
if(TARGET rhr_simbody)
  add_dependencies(rhr_cli_tests rhr_simbody)
endif()
rhr_project_target(rhr_cli_tests)
gtest_discover_tests(rhr_cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 LABELS sanitize)

# `rhr run --report`: the JSON report of a run, on the kinematic and the Simbody plant.
add_executable(rhr_run_report_tests cli/run_report_test.cpp)
target_link_libraries(rhr_run_report_tests PRIVATE GTest::gtest_main)
target_compile_definitions(rhr_run_report_tests PRIVATE
  RHR_BINARY="$<TARGET_FILE:rhr>"
  RHR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(rhr_run_report_tests rhr rhr_inproc rhr_kinematic rhr_scripted_operator rhr_simbody
                 rhr_lipm_walk)
rhr_project_target(rhr_run_report_tests)
gtest_discover_tests(rhr_run_report_tests TEST_PREFIX cli. DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# config/examples/teleop.yaml in two processes over tcp, `rhr rcp --script`, and bad input
# against the running robot (loopback; a free port per test).
add_executable(rhr_teleop_cli_tests cli/teleop_cli_test.cpp)
target_link_libraries(rhr_teleop_cli_tests PRIVATE GTest::gtest_main Threads::Threads)
target_include_directories(rhr_teleop_cli_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(rhr_teleop_cli_tests PRIVATE
  RHR_BINARY="$<TARGET_FILE:rhr>"
  RHR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RHR_PLUGIN_DIR="${RHR_BUILD_PLUGIN_DIR}"
  RHR_TEST_PKI_TOOL="$<TARGET_FILE:rhr_tcp_test_pki>")
add_dependencies(rhr_teleop_cli_tests rhr rhr_tcp rhr_kinematic rhr_scripted_operator
                 rhr_tcp_test_pki)
rhr_project_target(rhr_teleop_cli_tests)
gtest_discover_tests(rhr_teleop_cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 LABELS sanitize)

# `rhr store`: import, export, ls, show and rm on real stores (and on the PostgreSQL server
# of RHR_TEST_POSTGRES_URL when there is one).
# SQLite directly, to damage a store as another program would.
find_package(SQLite3 REQUIRED)
add_executable(rhr_store_cli_tests cli/store_cli_test.cpp)
target_link_libraries(rhr_store_cli_tests PRIVATE rhr_sdk GTest::gtest_main SQLite::SQLite3)
target_include_directories(rhr_store_cli_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(rhr_store_cli_tests PRIVATE RHR_BINARY="$<TARGET_FILE:rhr>")
add_dependencies(rhr_store_cli_tests rhr rhr_sqlite)
if(TARGET rhr_postgres)
  add_dependencies(rhr_store_cli_tests rhr_postgres)
endif()
rhr_project_target(rhr_store_cli_tests)
gtest_discover_tests(rhr_store_cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# A plugin built out of tree against the installed SDK, loaded through the installed
# runtime and checked by its kind's contract suite.
set(oot_env "")
if(RHR_SANITIZE)
  set(oot_env "RHR_OOT_CXX_FLAGS=-fsanitize=address,undefined" "RHR_OOT_LINK_FLAGS=-fsanitize=address,undefined")
endif()
add_test(NAME out_of_tree.pendulum
  COMMAND ${CMAKE_COMMAND} -E env ${oot_env}
          ${CMAKE_CURRENT_SOURCE_DIR}/out_of_tree/run.sh ${CMAKE_BINARY_DIR} ${CMAKE_BINARY_DIR}/out_of_tree)
set_tests_properties(out_of_tree.pendulum PROPERTIES TIMEOUT 600)

if(RHR_BUILD_BENCH)
  add_subdirectory(bench)
endif()

add_test(NAME readme.shows_tested_plugin_code
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/readme_check.cmake)

# Kinaesthetic teaching on the simbody plant, learnt by seds_gmm (both loaded as plugins).
if(TARGET rhr_simbody)
  add_executable(rhr_kinaesthetic_tests kinaesthetic/kinaesthetic_test.cpp)
  target_link_libraries(rhr_kinaesthetic_tests PRIVATE rhr_core GTest::gtest_main)
  target_compile_definitions(rhr_kinaesthetic_tests PRIVATE
    RHR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    RHR_PLUGIN_DIR="${RHR_BUILD_PLUGIN_DIR}")
  add_dependencies(rhr_kinaesthetic_tests rhr_simbody rhr_seds_gmm)
  rhr_project_target(rhr_kinaesthetic_tests)
  gtest_discover_tests(rhr_kinaesthetic_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endif()

# The robot role's perception: simbody, colour_blobs and sqlite in one graph, queried over RCP.
if(TARGET rhr_simbody AND TARGET rhr_colour_blobs)
  add_executable(rhr_robot_perception_tests perception/robot_perception_test.cpp)
  target_link_libraries(rhr_robot_perception_tests PRIVATE rhr_core GTest::gtest_main)
  target_include_directories(rhr_robot_perception_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_compile_definitions(rhr_robot_perception_tests PRIVATE
    RHR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    RHR_PLUGIN_DIR="${RHR_BUILD_PLUGIN_DIR}")
  add_dependencies(rhr_robot_perception_tests rhr_simbody rhr_colour_blobs rhr_sqlite rhr_inproc
                   rhr_scripted_operator rhr_robot_vision)
  rhr_project_target(rhr_robot_perception_tests)
  gtest_discover_tests(rhr_robot_perception_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endif()

# Skill transfer (issue 14 §2): a robot, a teacher and a scripted operator in one graph on
# simbody, a real SQLite store file; the teacher serves the robot's requests.
if(TARGET rhr_simbody AND TARGET rhr_colour_blobs AND TARGET rhr_dls_arm AND TARGET rhr_seds_gmm)
  add_executable(rhr_teaching_tests teaching/teaching_test.cpp)
  target_link_libraries(rhr_teaching_tests PRIVATE rhr_core GTest::gtest_main)
  target_include_directories(rhr_teaching_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_compile_definitions(rhr_teaching_tests PRIVATE
    RHR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    RHR_PLUGIN_DIR="${RHR_BUILD_PLUGIN_DIR}")
  add_dependencies(rhr_teaching_tests rhr_simbody rhr_colour_blobs rhr_sqlite rhr_inproc
                   rhr_scripted_operator rhr_scripted_teacher rhr_seds_gmm rhr_dls_arm
                   rhr_robot_vision)
  rhr_project_target(rhr_teaching_tests)
  gtest_discover_tests(rhr_teaching_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endif()

# `rhr perceive` on the shipped scenes, and its bad usage.
if(TARGET rhr_simbody AND TARGET rhr_colour_blobs)
  add_executable(rhr_perceive_cli_tests cli/perceive_cli_test.cpp)
  target_link_libraries(rhr_perceive_cli_tests PRIVATE GTest::gtest_main)
  target_compile_definitions(rhr_perceive_cli_tests PRIVATE
    RHR_BINARY="$<TARGET_FILE:rhr>"
    RHR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(rhr_perceive_cli_tests rhr rhr_simbody rhr_colour_blobs)
  rhr_project_target(rhr_perceive_cli_tests)
  gtest_discover_tests(rhr_perceive_cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endif()

# The robot's executive on the Moon (issue 14 §1, subtasks I and II of the mission):
# config/examples/moon-exec.yaml through the runtime, judged in the plant's ground truth.
if(TARGET rhr_simbody AND TARGET rhr_colour_blobs)
  add_executable(rhr_moon_executive_tests executive/moon_executive_test.cpp)
  target_link_libraries(rhr_moon_executive_tests PRIVATE rhr_core GTest::gtest_main yaml-cpp)
  target_include_directories(rhr_moon_executive_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_compile_definitions(rhr_moon_executive_tests PRIVATE
    RHR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    RHR_PLUGIN_DIR="${RHR_BUILD_PLUGIN_DIR}")
  add_dependencies(rhr_moon_executive_tests rhr_simbody rhr_colour_blobs rhr_sqlite rhr_inproc
                   rhr_scripted_operator rhr_robot_vision rhr_lipm_walk rhr_dls_arm)
  rhr_project_target(rhr_moon_executive_tests)
  gtest_discover_tests(rhr_moon_executive_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endif()

# The Moon mission, the main job (issue 14 §3–4): `rhr run config/moon.yaml` from a fresh
# store, with a Mars delay, and each role in its own process over tcp and PostgreSQL.
if(TARGET rhr_simbody AND TARGET rhr_colour_blobs AND TARGET rhr_dls_arm AND TARGET rhr_seds_gmm)
  add_executable(rhr_moon_mission_tests mission/moon_mission_test.cpp)
  target_link_libraries(rhr_moon_mission_tests PRIVATE GTest::gtest_main Threads::Threads)
  target_include_directories(rhr_moon_mission_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_compile_definitions(rhr_moon_mission_tests PRIVATE
    RHR_BINARY="$<TARGET_FILE:rhr>"
    RHR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    RHR_PLUGIN_DIR="${RHR_BUILD_PLUGIN_DIR}")
  add_dependencies(rhr_moon_mission_tests rhr rhr_simbody rhr_colour_blobs rhr_sqlite rhr_inproc
                   rhr_tcp rhr_scripted_operator rhr_scripted_teacher rhr_seds_gmm rhr_dls_arm
                   rhr_lipm_walk rhr_robot_vision)
  if(TARGET rhr_postgres)
    add_dependencies(rhr_moon_mission_tests rhr_postgres)
  endif()
  rhr_project_target(rhr_moon_mission_tests)
  gtest_discover_tests(rhr_moon_mission_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 1500
                       LABELS mission)
endif()
