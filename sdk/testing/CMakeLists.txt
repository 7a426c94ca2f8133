# librhr_contract: the contract test kit. One GoogleTest suite per kind, registered when
# the library loads; a runner (rhr-contract, or a plugin author's own main) registers
# subjects and runs them. Shared, so the suites' static registration reaches the
# runner's GoogleTest even though the runner names none of them.
file(GLOB RHR_CONTRACT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(rhr_contract SHARED ${RHR_CONTRACT_SOURCES})
add_library(rhr::contract ALIAS rhr_contract)
set_target_properties(rhr_contract PROPERTIES OUTPUT_NAME rhr_contract EXPORT_NAME contract
                                              VERSION ${PROJECT_VERSION}
                                              SOVERSION ${RHR_SDK_SOVERSION})
target_include_directories(rhr_contract PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(rhr_contract
  PUBLIC rhr_sdk GTest::gtest
  PRIVATE Threads::Threads)
rhr_project_target(rhr_contract)

install(TARGETS rhr_contract EXPORT rhrTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/rhr DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
