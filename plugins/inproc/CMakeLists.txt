rhr_add_plugin(rhr_inproc VERSION 1.0.0 COMPONENTS inproc:transport
  SOURCES src/inproc_transport.cpp)
if(RHR_BUILD_TESTS)
  rhr_add_contract_test(rhr_inproc COMPONENT inproc KIND transport)
  rhr_add_static_plugin_test(rhr_inproc_tests TESTS tests/inproc_transport_test.cpp
    SOURCES src/inproc_transport.cpp VERSION 1.0.0)
endif()
