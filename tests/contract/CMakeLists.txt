# Test-only components for the kinds that have no in-tree plugin yet: each is a small but
# real implementation, built into its own directory (never installed) and checked by its
# kind's contract suite through the runtime, like any plugin.
set(fixture_dir ${CMAKE_CURRENT_BINARY_DIR}/plugins)

rhr_add_plugin(test_perception VERSION 1.0.0 COMPONENTS test_perception:perception
  SOURCES fixtures/perception/colour_stereo_perception.cpp
  LINK opencv_imgproc
  NO_INSTALL OUTPUT_DIRECTORY ${fixture_dir})
rhr_add_contract_test(test_perception COMPONENT test_perception KIND perception)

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
