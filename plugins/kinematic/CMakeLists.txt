rhr_add_plugin(rhr_kinematic VERSION 1.0.0 COMPONENTS kinematic:plant
  SOURCES src/kinematic_plant.cpp)
if(RHR_BUILD_TESTS)
  rhr_add_contract_test(rhr_kinematic COMPONENT kinematic KIND plant)
  rhr_add_static_plugin_test(rhr_kinematic_tests TESTS tests/kinematic_plant_test.cpp
    SOURCES src/kinematic_plant.cpp VERSION 1.0.0
    DEFINITIONS RHR_TEST_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
endif()
