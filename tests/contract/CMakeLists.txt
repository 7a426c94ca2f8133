# Test-only components for the kinds that have no in-tree plugin yet: each is a small but
# real implementation, built into its own directory (never installed) and checked by its
# kind's contract suite through the runtime, like any plugin.
set(fixture_dir ${CMAKE_CURRENT_BINARY_DIR}/plugins)

rhr_add_plugin(test_perception VERSION 1.0.0 COMPONENTS test_perception:perception
  SOURCES fixtures/perception/colour_stereo_perception.cpp
  LINK opencv_imgproc
  NO_INSTALL OUTPUT_DIRECTORY ${fixture_dir})
rhr_add_contract_test(test_perception COMPONENT test_perception KIND perception)
rhr_add_plugin(buggy_perception VERSION 1.0.0 COMPONENTS buggy_perception:perception
  SOURCES fixtures/perception/colour_stereo_perception.cpp
  LINK opencv_imgproc
  NO_INSTALL OUTPUT_DIRECTORY ${fixture_dir})
target_compile_definitions(buggy_perception PRIVATE RHR_PLANTED_BUGS)

rhr_add_plugin(test_locomotion VERSION 1.0.0 COMPONENTS test_locomotion:locomotion
  SOURCES fixtures/locomotion/gait_locomotion.cpp
  NO_INSTALL OUTPUT_DIRECTORY ${fixture_dir})
rhr_add_contract_test(test_locomotion COMPONENT test_locomotion KIND locomotion)

rhr_add_plugin(test_manipulation VERSION 1.0.0 COMPONENTS test_manipulation:manipulation
  SOURCES fixtures/manipulation/planar_arm_manipulation.cpp
  NO_INSTALL OUTPUT_DIRECTORY ${fixture_dir})
rhr_add_contract_test(test_manipulation COMPONENT test_manipulation KIND manipulation)

rhr_add_plugin(test_learner VERSION 1.0.0 COMPONENTS test_learner:learner
  SOURCES fixtures/learner/linear_ds_learner.cpp
  NO_INSTALL OUTPUT_DIRECTORY ${fixture_dir})
rhr_add_contract_test(test_learner COMPONENT test_learner KIND learner)

rhr_add_plugin(test_store VERSION 1.0.0 COMPONENTS test_store:store
  SOURCES fixtures/store/memory_store.cpp
  NO_INSTALL OUTPUT_DIRECTORY ${fixture_dir})
rhr_add_contract_test(test_store COMPONENT test_store KIND store)

# The same store with one planted bug at a time (parameter `bug`): planted_bugs.sh runs the
# store suite on each and fails unless every bug fails at least one case; it writes the
# table of which cases caught which bug to planted_bugs.store.md.
rhr_add_plugin(buggy_store VERSION 1.0.0 COMPONENTS buggy_store:store
  SOURCES fixtures/store/memory_store.cpp
  NO_INSTALL OUTPUT_DIRECTORY ${fixture_dir})
target_compile_definitions(buggy_store PRIVATE RHR_PLANTED_BUGS)
if(TARGET rhr_contract_runner)
  add_test(NAME contract.store.planted_bugs
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/planted_bugs.sh $<TARGET_FILE:rhr>
            $<TARGET_FILE:rhr_contract_runner>
            ${fixture_dir} buggy_store store ${CMAKE_CURRENT_BINARY_DIR}/planted_bugs.store.md)
  set_tests_properties(contract.store.planted_bugs PROPERTIES TIMEOUT 900)
  # The same for the perception suite (buggy_perception, built above).
  add_test(NAME contract.perception.planted_bugs
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/planted_bugs.sh $<TARGET_FILE:rhr>
            $<TARGET_FILE:rhr_contract_runner> ${fixture_dir} buggy_perception perception
            ${CMAKE_CURRENT_BINARY_DIR}/planted_bugs.perception.md)
  set_tests_properties(contract.perception.planted_bugs PROPERTIES TIMEOUT 900)
endif()

rhr_add_plugin(test_demonstrator VERSION 1.0.0 COMPONENTS test_demonstrator:demonstrator
  SOURCES fixtures/demonstrator/line_demonstrator.cpp
  NO_INSTALL OUTPUT_DIRECTORY ${fixture_dir})
rhr_add_contract_test(test_demonstrator COMPONENT test_demonstrator KIND demonstrator)

# The suites simulate minutes of robot time; keep a hung component from stalling CTest.
foreach(kind IN LISTS RHR_KINDS)
  if(TEST contract.${kind}.test_${kind})
    set_tests_properties(contract.${kind}.test_${kind} PROPERTIES TIMEOUT 300)
  endif()
endforeach()

# docs/plugins.md's examples, also built here with the project's warnings and checked by
# their suites on every build (tests/out_of_tree/run.sh builds them against an install).
rhr_add_plugin(example_memory_store VERSION 1.0.0 COMPONENTS memory_store:store
  SOURCES ${PROJECT_SOURCE_DIR}/tests/out_of_tree/memory_store/memory_store.cpp
  NO_INSTALL OUTPUT_DIRECTORY ${fixture_dir})
rhr_add_contract_test(example_memory_store COMPONENT memory_store KIND store)
rhr_add_plugin(example_colour_centroids VERSION 1.0.0 COMPONENTS colour_centroids:perception
  SOURCES ${PROJECT_SOURCE_DIR}/tests/out_of_tree/colour_centroids/colour_centroids.cpp
  NO_INSTALL OUTPUT_DIRECTORY ${fixture_dir})
rhr_add_contract_test(example_colour_centroids COMPONENT colour_centroids KIND perception)
rhr_add_plugin(example_local_socket VERSION 1.0.0 COMPONENTS local_socket:transport
  SOURCES ${PROJECT_SOURCE_DIR}/tests/out_of_tree/local_socket/local_socket.cpp
  NO_INSTALL OUTPUT_DIRECTORY ${fixture_dir})
rhr_add_contract_test(example_local_socket COMPONENT local_socket KIND transport)
rhr_add_plugin(example_linear_attractor VERSION 1.0.0 COMPONENTS linear_attractor:learner
  SOURCES ${PROJECT_SOURCE_DIR}/tests/out_of_tree/linear_attractor/linear_attractor.cpp
  NO_INSTALL OUTPUT_DIRECTORY ${fixture_dir})
rhr_add_contract_test(example_linear_attractor COMPONENT linear_attractor KIND learner)
