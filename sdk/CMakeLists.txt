# librhr_sdk: what plugin authors compile against. Never depends on core.
add_library(rhr_sdk SHARED
  src/component.cpp
  src/demonstration_io.cpp
  src/descriptor.cpp
  src/input_limits.cpp
  src/interfaces.cpp
  src/kinematics.cpp
  src/parameter.cpp
  src/paths.cpp
  src/perception.cpp
  src/plant.cpp
  src/rcp_format.cpp
  src/rcp_lexer.cpp
  src/rcp_parse.cpp
  src/scene_objects.cpp
  src/store_support.cpp
  src/task_space.cpp
  src/skill_io.cpp
  src/skill_reader.cpp
  src/stability.cpp
  src/skill_refinement.cpp
)
add_library(rhr::sdk ALIAS rhr_sdk)
set_target_properties(rhr_sdk PROPERTIES OUTPUT_NAME rhr_sdk EXPORT_NAME sdk VERSION ${PROJECT_VERSION}
                                         SOVERSION ${RHR_SDK_SOVERSION})
target_include_directories(rhr_sdk PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(rhr_sdk PUBLIC cxx_std_17)
# Boost.DLL is told to use std::filesystem, so plugins need no Boost library to link.
target_compile_definitions(rhr_sdk PUBLIC BOOST_DLL_USE_STD_FS)
# tinyxml (Debian's libtinyxml-dev, urdfdom's own XML parser): the URDF's joints are read
# before urdfdom builds its tree.
find_path(TINYXML_INCLUDE_DIR tinyxml.h REQUIRED)
find_library(TINYXML_LIBRARY tinyxml REQUIRED)
target_include_directories(rhr_sdk SYSTEM PRIVATE ${TINYXML_INCLUDE_DIR})
# OpenCV (cv::Mat) is in the interfaces of the image kinds only (include/rhr/sdk/detail/
# image_kinds.def): the installed rhr::sdk does not pass it on, rhr::sdk_vision does, so a
# store, transport or learner builds without OpenCV. In the build tree rhr_sdk passes it on
# as before, so in-tree targets are unchanged.
target_link_libraries(rhr_sdk
  PUBLIC Eigen3::Eigen $<BUILD_INTERFACE:opencv_core> spdlog::spdlog Boost::headers
  PRIVATE urdfdom::urdfdom_model yaml-cpp ${TINYXML_LIBRARY})
rhr_project_target(rhr_sdk)

# rhr::sdk_vision: the SDK with OpenCV's core, for the image kinds (plant, perception, ...).
add_library(rhr_sdk_vision INTERFACE)
add_library(rhr::sdk_vision ALIAS rhr_sdk_vision)
set_target_properties(rhr_sdk_vision PROPERTIES EXPORT_NAME sdk_vision)
target_link_libraries(rhr_sdk_vision INTERFACE rhr_sdk opencv_core)

install(TARGETS rhr_sdk rhr_sdk_vision EXPORT rhrTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/rhr DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

if(RHR_BUILD_TESTS)
  add_subdirectory(testing)
  add_subdirectory(tests)
endif()

option(RHR_BUILD_FUZZ "Build the libFuzzer targets (needs clang++)" OFF)
if(RHR_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()

# The package that `find_package(rhr)` finds.
set(RHR_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/rhr)
install(EXPORT rhrTargets NAMESPACE rhr:: DESTINATION ${RHR_CMAKE_INSTALL_DIR})
configure_package_config_file(cmake/rhrConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/rhrConfig.cmake
  INSTALL_DESTINATION ${RHR_CMAKE_INSTALL_DIR}
  PATH_VARS RHR_PLUGIN_INSTALL_DIR CMAKE_INSTALL_INCLUDEDIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/rhrConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES
  ${CMAKE_CURRENT_BINARY_DIR}/rhrConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/rhrConfigVersion.cmake
  cmake/rhrPluginHelpers.cmake
  DESTINATION ${RHR_CMAKE_INSTALL_DIR})
