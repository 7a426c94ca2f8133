rhr_add_plugin(rhr_inproc VERSION 1.0.0 COMPONENTS inproc:transport
  SOURCES src/inproc_transport.cpp)
if(RHR_BUILD_TESTS)
  rhr_add_contract_test(rhr_inproc COMPONENT inproc KIND transport)
endif()
if(RHR_BUILD_TESTS)
  add_executable(rhr_inproc_tests tests/inproc_transport_test.cpp src/inproc_transport.cpp)
  target_compile_definitions(rhr_inproc_tests PRIVATE RHR_STATIC_COMPONENTS
    RHR_PLUGIN_VERSION="1.0.0")
  target_link_libraries(rhr_inproc_tests PRIVATE rhr_core GTest::gtest_main)
  rhr_project_target(rhr_inproc_tests)
  gtest_discover_tests(rhr_inproc_tests DISCOVERY_TIMEOUT 60)
endif()
