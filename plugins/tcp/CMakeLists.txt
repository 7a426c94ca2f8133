find_package(OpenSSL 3 REQUIRED)  # TLS (Debian: libssl-dev)

# The transport, built once for the plugin and its tests; each of them adds the component's
# registration (src/tcp_plugin.cpp), which a plugin and a static test build compile
# differently.
add_library(rhr_tcp_transport STATIC src/address.cpp src/channel.cpp src/connection.cpp
  src/io_thread.cpp src/listener.cpp src/sockets.cpp src/tcp_transport.cpp src/tls.cpp)
# Linked into the plugin module: position-independent, and exporting nothing from it.
set_target_properties(rhr_tcp_transport PROPERTIES POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_link_libraries(rhr_tcp_transport PUBLIC rhr_sdk PRIVATE OpenSSL::SSL OpenSSL::Crypto)
rhr_project_target(rhr_tcp_transport)

rhr_add_plugin(rhr_tcp VERSION 1.0.0 COMPONENTS tcp:transport
  SOURCES src/tcp_plugin.cpp LINK rhr_tcp_transport)
if(RHR_BUILD_TESTS)
  rhr_add_contract_test(rhr_tcp COMPONENT tcp KIND transport)
  # TcpTransport.* (plain) and TlsTransport.*, Framings/TlsFraming.* (TLS, with a test PKI
  # made at run time by tls_test_pki.cpp).
  rhr_add_static_plugin_test(rhr_tcp_tests
    TESTS tests/tcp_transport_test.cpp tests/tls_transport_test.cpp tests/tls_test_pki.cpp
    SOURCES src/tcp_plugin.cpp VERSION 1.0.0)
  target_link_libraries(rhr_tcp_tests PRIVATE rhr_tcp_transport OpenSSL::SSL OpenSSL::Crypto)

  # The transport contract suite over TLS: a fixture writes a throwaway PKI into the build
  # tree, then the runner configures the tcp plugin with it (one transport serves both ends).
  if(TARGET rhr_contract)
    add_executable(rhr_tcp_test_pki tests/tls_test_pki_main.cpp tests/tls_test_pki.cpp)
    target_link_libraries(rhr_tcp_test_pki PRIVATE OpenSSL::Crypto)
    rhr_project_target(rhr_tcp_test_pki)
    set(pki "${CMAKE_CURRENT_BINARY_DIR}/tls-contract-pki")
    add_test(NAME contract.transport.tcp_tls.pki COMMAND rhr_tcp_test_pki "${pki}")
    set_tests_properties(contract.transport.tcp_tls.pki PROPERTIES FIXTURES_SETUP rhr_tcp_tls_pki)
    add_test(NAME contract.transport.tcp_tls
             COMMAND $<TARGET_FILE:rhr_contract_runner> --path "$<TARGET_FILE_DIR:rhr_tcp>"
                     --plugin tcp --kind transport
                     --param tls=true --param "tls_cert=${pki}/server.pem"
                     --param "tls_key=${pki}/server.key" --param "tls_ca=${pki}/ca.pem")
    set_tests_properties(contract.transport.tcp_tls PROPERTIES
      FIXTURES_REQUIRED rhr_tcp_tls_pki SKIP_RETURN_CODE 77)
  endif()
endif()
