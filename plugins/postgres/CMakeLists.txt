# Built when libpq is found (Debian: libpq-dev), or on request with RHR_WITH_POSTGRES=ON.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(LIBPQ QUIET IMPORTED_TARGET GLOBAL libpq)
endif()
set(postgres_default OFF)
if(LIBPQ_FOUND)
  set(postgres_default ON)
endif()
option(RHR_WITH_POSTGRES "Build the postgres store plugin (needs libpq)" ${postgres_default})
if(NOT RHR_WITH_POSTGRES)
  message(STATUS "postgres store plugin: off (libpq not found or RHR_WITH_POSTGRES=OFF)")
  return()
endif()
if(NOT LIBPQ_FOUND)
  message(FATAL_ERROR "RHR_WITH_POSTGRES is ON but libpq was not found (Debian: libpq-dev)")
endif()

set(postgres_sources src/postgres_store.cpp src/postgres_connection.cpp
                     src/postgres_records.cpp src/postgres_notifications.cpp)
rhr_add_plugin(rhr_postgres VERSION 1.0.0 COMPONENTS postgres:store
  SOURCES ${postgres_sources} LINK PkgConfig::LIBPQ)
if(RHR_BUILD_TESTS)
  # Against the server named by RHR_TEST_POSTGRES_URL (scripts/postgres-test-server.sh);
  # skipped, saying why, when it is unset or unreachable. It validates documents, as a
  # deployed store does.
  rhr_add_contract_test(rhr_postgres COMPONENT postgres KIND store
    ARGS --param-env url=RHR_TEST_POSTGRES_URL --param schema=rhr_contract
         --skip-if-unavailable)
  rhr_add_static_plugin_test(rhr_postgres_tests TESTS tests/postgres_store_test.cpp
    SOURCES ${postgres_sources} VERSION 1.0.0 RUN_SERIAL)
  target_include_directories(rhr_postgres_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src
                                                        ${PROJECT_SOURCE_DIR}/tests/support)
  target_link_libraries(rhr_postgres_tests PRIVATE PkgConfig::LIBPQ)
endif()
