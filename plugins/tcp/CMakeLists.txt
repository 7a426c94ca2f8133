rhr_add_plugin(rhr_tcp VERSION 1.0.0 COMPONENTS tcp:transport
  SOURCES src/tcp_transport.cpp)
if(RHR_BUILD_TESTS)
  rhr_add_contract_test(rhr_tcp COMPONENT tcp KIND transport)
  rhr_add_static_plugin_test(rhr_tcp_tests TESTS tests/tcp_transport_test.cpp
    SOURCES src/tcp_transport.cpp VERSION 1.0.0)
endif()
