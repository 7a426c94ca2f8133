rhr_add_plugin(rhr_scripted_operator VERSION 1.0.0 COMPONENTS scripted_operator:console
  SOURCES src/scripted_operator.cpp)
if(RHR_BUILD_TESTS)
  rhr_add_contract_test(rhr_scripted_operator COMPONENT scripted_operator KIND console)
  rhr_add_static_plugin_test(rhr_scripted_operator_tests TESTS tests/scripted_operator_test.cpp
    SOURCES src/scripted_operator.cpp VERSION 1.0.0)
endif()
