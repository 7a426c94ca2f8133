cmake_minimum_required(VERSION 3.22)
project(rhr VERSION 0.1.0 LANGUAGES CXX)

# C++17 everywhere: Simbody 3.7's headers do not compile as C++20 under GCC 12, and the
# SDK's public headers must stay C++17 for plugin authors.
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(RHR_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RHR_BUILD_TESTS "Build the tests" ON)
option(RHR_BUILD_BENCH "Build the benchmarks" ON)
option(RHR_WERROR "Treat warnings as errors in project code" OFF)

set(RHR_SDK_SOVERSION 1)  # follows RHR_SDK_VERSION_MAJOR
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# Every binary of the build tree sits where the installed layout puts it, so the runtime
# finds its plugins relative to its own executable in both trees.
set(RHR_PLUGIN_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/rhr/plugins")
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
set(RHR_BUILD_PLUGIN_DIR "${CMAKE_BINARY_DIR}/${RHR_PLUGIN_INSTALL_DIR}")
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_BUILD_RPATH_USE_ORIGIN ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(urdfdom REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS filesystem)
find_package(Threads REQUIRED)

set(RHR_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast
                 -Woverloaded-virtual)
if(RHR_WERROR)
  list(APPEND RHR_WARNINGS -Werror)
endif()

if(RHR_SANITIZE)
  # GCC 12's -Wmaybe-uninitialized misfires on std::variant under ASan instrumentation;
  # the normal build keeps the warning.
  list(APPEND RHR_WARNINGS -Wno-maybe-uninitialized)
  # -O1: the sanitizers find the same faults, and CI compiles everything again for them.
  add_compile_options(-O1 -fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Project code gets the warning set; third-party headers are included as SYSTEM.
function(rhr_project_target target)
  target_compile_options(${target} PRIVATE ${RHR_WARNINGS})
endfunction()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/sdk/cmake")
set(RHR_IN_TREE ON)
include(rhrPluginHelpers)

if(RHR_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()

add_subdirectory(sdk)
add_subdirectory(core)
add_subdirectory(plugins)
add_subdirectory(apps)
if(RHR_BUILD_TESTS)
  add_subdirectory(tests)
endif()

# `rhr` and every shipped plugin: what the main job needs, without the tests.
get_property(shipped GLOBAL PROPERTY RHR_SHIPPED_PLUGINS)
add_custom_target(rhr_runtime)
add_dependencies(rhr_runtime rhr ${shipped})

# What CI runs under the sanitizers: the tests of bad input (graphs, plugin libraries, skill
# documents, demonstration files, protocol lines, scene files, store exports, users files,
# URDF models), labelled `sanitize`, and the plugins their `rhr` processes load. Every
# target with a `sanitize` test must be listed: ctest does not see the tests of a target
# that was not built.
if(RHR_BUILD_TESTS)
  add_custom_target(rhr_sanitize_set)
  add_dependencies(rhr_sanitize_set rhr rhr_inproc rhr_kinematic rhr_scripted_operator rhr_tcp
                   rhr_sqlite rhr_sdk_tests rhr_sdk_rcp_tests rhr_core_tests rhr_loader_tests
                   rhr_cli_tests rhr_teleop_cli_tests rhr_sqlite_tests rhr_simbody_tests
                   rhr_colour_blobs_tests
                   ${RHR_FIXTURE_TARGETS})
endif()

install(DIRECTORY models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/rhr/models)
install(DIRECTORY config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/rhr/config)
# What a plugin author reads beside the installed headers, in <prefix>/share/doc/rhr: the
# README, docs/ (docs/plugins.md: a compiled example of each kind), each in-tree plugin's
# README (with its doc/ folder), and the examples' sources (tests/out_of_tree).
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs)
file(GLOB rhr_plugin_readmes RELATIVE ${CMAKE_SOURCE_DIR}/plugins ${CMAKE_SOURCE_DIR}/plugins/*/README.md)
foreach(readme IN LISTS rhr_plugin_readmes)
  get_filename_component(plugin ${readme} DIRECTORY)
  install(FILES plugins/${readme} DESTINATION ${CMAKE_INSTALL_DOCDIR}/plugins/${plugin})
  if(IS_DIRECTORY ${CMAKE_SOURCE_DIR}/plugins/${plugin}/doc)
    install(DIRECTORY plugins/${plugin}/doc DESTINATION ${CMAKE_INSTALL_DOCDIR}/plugins/${plugin})
  endif()
endforeach()
install(DIRECTORY tests/out_of_tree/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples
        PATTERN run.sh EXCLUDE)

# The build tree mirrors the installed share/ so data lookups work in both.
file(MAKE_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_DATADIR}/rhr")
file(CREATE_LINK "${CMAKE_SOURCE_DIR}/models" "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_DATADIR}/rhr/models" SYMBOLIC)
file(CREATE_LINK "${CMAKE_SOURCE_DIR}/config" "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_DATADIR}/rhr/config" SYMBOLIC)
