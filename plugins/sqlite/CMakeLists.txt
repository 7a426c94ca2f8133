find_package(SQLite3 REQUIRED)

set(sqlite_sources src/sqlite_store.cpp src/sqlite_database.cpp)
rhr_add_plugin(rhr_sqlite VERSION 1.0.0 COMPONENTS sqlite:store
  SOURCES ${sqlite_sources} LINK SQLite::SQLite3)
if(RHR_BUILD_TESTS)
  # On a fresh file in a temporary directory of the runner's, validating documents (the
  # suite uploads real skill documents, and checks bytes with validate_documents=false).
  rhr_add_contract_test(rhr_sqlite COMPONENT sqlite KIND store
    ARGS --param "path={tmp}/contract.sqlite")
  rhr_add_static_plugin_test(rhr_sqlite_tests TESTS tests/sqlite_store_test.cpp
    SOURCES ${sqlite_sources} VERSION 1.0.0 LABELS sanitize)
  target_include_directories(rhr_sqlite_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src
                                                      ${PROJECT_SOURCE_DIR}/tests/support)
  target_link_libraries(rhr_sqlite_tests PRIVATE SQLite::SQLite3)
endif()
