rhr_add_plugin(rhr_scripted_operator VERSION 1.0.0 COMPONENTS scripted_operator:console
  SOURCES src/scripted_operator.cpp)
if(RHR_BUILD_TESTS)
  rhr_add_contract_test(rhr_scripted_operator COMPONENT scripted_operator KIND console)
endif()
if(RHR_BUILD_TESTS)
  add_executable(rhr_scripted_operator_tests tests/scripted_operator_test.cpp
                                             src/scripted_operator.cpp)
  target_compile_definitions(rhr_scripted_operator_tests PRIVATE RHR_STATIC_COMPONENTS
    RHR_PLUGIN_VERSION="1.0.0")
  target_link_libraries(rhr_scripted_operator_tests PRIVATE rhr_core GTest::gtest_main)
  rhr_project_target(rhr_scripted_operator_tests)
  gtest_discover_tests(rhr_scripted_operator_tests DISCOVERY_TIMEOUT 60)
endif()
