rhr_add_plugin(rhr_kinematic VERSION 1.0.0 COMPONENTS kinematic:plant
  SOURCES src/kinematic_plant.cpp)
if(RHR_BUILD_TESTS)
  rhr_add_contract_test(rhr_kinematic COMPONENT kinematic KIND plant)
endif()
