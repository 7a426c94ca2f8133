rhr_add_plugin(rhr_scripted_operator VERSION 1.0.0 COMPONENTS scripted_operator:console
  SOURCES src/scripted_operator.cpp)
if(RHR_BUILD_TESTS)
  rhr_add_contract_test(rhr_scripted_operator COMPONENT scripted_operator KIND console)
endif()
