# web_console: the operator's console in a browser (issue 15). Boost.Beast (Debian's Boost,
# header-only) serves HTTP and WebSocket; the page (www/) is compiled into the plugin.
set(www_files ${CMAKE_CURRENT_SOURCE_DIR}/www/index.html ${CMAKE_CURRENT_SOURCE_DIR}/www/app.js
              ${CMAKE_CURRENT_SOURCE_DIR}/www/style.css)
set(assets_cpp ${CMAKE_CURRENT_BINARY_DIR}/page_assets.cpp)
add_custom_command(OUTPUT ${assets_cpp}
  COMMAND ${CMAKE_COMMAND} -DWWW=${CMAKE_CURRENT_SOURCE_DIR}/www -DOUT=${assets_cpp}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  DEPENDS ${www_files} ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  COMMENT "web_console: embedding the page")

# The server, the bridge and the page, private to the plugin; its tests link them too.
add_library(rhr_web_console_server STATIC src/web_server.cpp src/bridge.cpp src/json.cpp
  ${assets_cpp})
set_target_properties(rhr_web_console_server PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(rhr_web_console_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(rhr_web_console_server PUBLIC rhr::sdk Boost::headers Threads::Threads)
rhr_project_target(rhr_web_console_server)

rhr_add_plugin(rhr_web_console VERSION 1.0.0 COMPONENTS web_console:console
  SOURCES src/web_console.cpp LINK rhr_web_console_server)

if(RHR_BUILD_TESTS)
  rhr_add_contract_test(rhr_web_console COMPONENT web_console KIND console
    ARGS --param port=0)
  # Real sockets and real graphs: the page, the WebSocket's rules and bad input, and the
  # console in an operator role beside a simbody robot that streams video (plugins loaded
  # from the build).
  add_executable(rhr_web_console_tests tests/web_console_test.cpp tests/page_client.cpp)
  target_link_libraries(rhr_web_console_tests PRIVATE rhr_core rhr_web_console_server
                        GTest::gtest_main)
  target_include_directories(rhr_web_console_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_compile_definitions(rhr_web_console_tests PRIVATE
    RHR_SOURCE_DIR="${PROJECT_SOURCE_DIR}" RHR_PLUGIN_DIR="${RHR_BUILD_PLUGIN_DIR}")
  add_dependencies(rhr_web_console_tests rhr_web_console rhr_tcp rhr_inproc rhr_kinematic
                   rhr_simbody rhr_colour_blobs rhr_sqlite rhr_robot_vision)
  rhr_project_target(rhr_web_console_tests)
  gtest_discover_tests(rhr_web_console_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endif()

# The page in a real browser (tests/e2e): Debian's chromium driven by playwright-core
# (pinned in tests/e2e/package-lock.json; scripts/install-deps.sh installs both). Serial:
# the robot walks on the wall clock, and a loaded machine would make it stumble.
if(RHR_BUILD_TESTS)
  find_program(RHR_NODE node)
  if(RHR_NODE)
    add_test(NAME web_console.e2e
             COMMAND ${RHR_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/e2e/console_e2e.mjs
                     --rhr $<TARGET_FILE:rhr> --source ${PROJECT_SOURCE_DIR}
                     --artifacts ${CMAKE_BINARY_DIR}/e2e-artifacts)
    set_tests_properties(web_console.e2e PROPERTIES TIMEOUT 240 RUN_SERIAL TRUE LABELS e2e)
  else()
    message(WARNING "web_console: no node: the browser test web_console.e2e is not registered "
                    "(scripts/install-deps.sh installs nodejs and chromium)")
  endif()
endif()
