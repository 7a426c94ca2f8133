# librhr_core: the runtime (plugin loader, role graphs, executor, role hosts).
add_library(rhr_core SHARED
  src/text.cpp
  src/plugin/catalog.cpp
  src/plugin/loader.cpp
  src/graph/graph.cpp
  src/graph/graph_check.cpp
  src/graph/graph_validate.cpp
  src/runtime/executor.cpp
  src/runtime/delayed_link.cpp
  src/runtime/run_report.cpp
  src/runtime/run_report_html.cpp
  src/runtime/runtime.cpp
  src/roles/role_host.cpp
  src/roles/robot_host.cpp
  src/roles/robot_vision.cpp
  src/roles/world_model.cpp
  src/roles/operator_host.cpp
  src/roles/teacher_host.cpp
  src/roles/command_server.cpp
  src/roles/command_server_sessions.cpp
  src/roles/command_server_motion.cpp
  src/roles/command_server_executive.cpp
  src/roles/command_server_query.cpp
  src/roles/command_server_skills.cpp
  src/roles/command_server_teaching.cpp
  src/roles/users.cpp
  src/roles/body_tracker.cpp
  src/roles/command_log.cpp
  src/roles/video_link.cpp
  src/roles/video_server.cpp
  src/roles/message_log.cpp
  src/roles/skill_figure.cpp
)
add_library(rhr::core ALIAS rhr_core)
set_target_properties(rhr_core PROPERTIES OUTPUT_NAME rhr_core EXPORT_NAME core VERSION ${PROJECT_VERSION}
                                          SOVERSION ${RHR_SDK_SOVERSION})
target_include_directories(rhr_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# libsodium (Debian's libsodium-dev) hashes and checks the users' passwords.
find_path(SODIUM_INCLUDE_DIR sodium.h REQUIRED)
find_library(SODIUM_LIBRARY sodium REQUIRED)
target_include_directories(rhr_core PRIVATE ${SODIUM_INCLUDE_DIR})
# yaml-cpp is private: no public header of core names it. Installed, core's headers need
# the SDK's image part (rhr_sdk passes OpenCV on only in the build tree).
target_link_libraries(rhr_core PUBLIC rhr_sdk $<INSTALL_INTERFACE:rhr::sdk_vision> Threads::Threads PRIVATE yaml-cpp ${CMAKE_DL_LIBS}
                                                                       ${SODIUM_LIBRARY})
rhr_project_target(rhr_core)
# The robot role's perception loop handles images (OpenCV): a module beside librhr_core,
# loaded only by a robot whose role has perception (robot_vision.hpp).
add_library(rhr_robot_vision MODULE src/roles/robot_perception.cpp)
set_target_properties(rhr_robot_vision PROPERTIES PREFIX "lib"
  LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}/rhr")
target_link_libraries(rhr_robot_vision PRIVATE rhr_core spdlog::spdlog opencv_imgcodecs)
rhr_project_target(rhr_robot_vision)
install(TARGETS rhr_robot_vision LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/rhr)
target_compile_definitions(rhr_core PRIVATE
  RHR_ROBOT_VISION_MODULE="rhr/$<TARGET_FILE_NAME:rhr_robot_vision>")
install(TARGETS rhr_core EXPORT rhrTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/rhr DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

if(RHR_BUILD_TESTS)
  add_subdirectory(tests)
endif()
