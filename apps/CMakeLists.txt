add_executable(rhr rhr/main.cpp rhr/skill_command.cpp rhr/store_command.cpp rhr/figure.cpp
                   rhr/rcp_command.cpp)
# libedit (Debian's libedit-dev) edits and remembers the lines typed into `rhr rcp`.
find_path(EDIT_INCLUDE_DIR editline/readline.h REQUIRED)
find_library(EDIT_LIBRARY edit REQUIRED)
target_include_directories(rhr PRIVATE ${EDIT_INCLUDE_DIR})
target_link_libraries(rhr PRIVATE rhr_core yaml-cpp spdlog::spdlog opencv_imgproc opencv_imgcodecs
                                  ${EDIT_LIBRARY})
target_compile_definitions(rhr PRIVATE RHR_VERSION="${PROJECT_VERSION}")
rhr_project_target(rhr)
install(TARGETS rhr EXPORT rhrTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(RHR_BUILD_TESTS)
  add_executable(rhr_contract_runner contract/main.cpp)
  set_target_properties(rhr_contract_runner PROPERTIES OUTPUT_NAME rhr-contract
                                                       EXPORT_NAME rhr-contract)
  target_link_libraries(rhr_contract_runner PRIVATE rhr_core rhr_contract)
  # The suites live in librhr_contract; keep it linked although main names none of them.
  target_link_options(rhr_contract_runner PRIVATE "LINKER:--no-as-needed")
  rhr_project_target(rhr_contract_runner)
  install(TARGETS rhr_contract_runner EXPORT rhrTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
