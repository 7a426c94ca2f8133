# libFuzzer targets (clang only), one per format rhr reads: RCP lines, skill documents,
# demonstration files, role graphs, scenes, store exports, plugin manifests, users files
# and URDF models. Only the sources the readers need are compiled again, with the fuzzer's
# coverage, AddressSanitizer and UndefinedBehaviorSanitizer; yaml-cpp, urdfdom and
# libsodium are Debian's (built with GCC, the same libstdc++). scripts/fuzz.sh builds and
# runs them; the seed corpus of target rhr_<name>_fuzz is corpus/<name>.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "RHR_BUILD_FUZZ needs clang++ (-DCMAKE_CXX_COMPILER=clang++)")
endif()
set(fuzz_compile -gline-tables-only -O1 -fno-omit-frame-pointer
                 -fsanitize=fuzzer-no-link,address,undefined
                 -fno-sanitize-recover=undefined)
set(fuzz_link -fsanitize=fuzzer,address,undefined)

# The readers' code, with what it calls: the SDK's formats and the parts of core that read
# graphs, manifests and users files (the catalog reports through the loader's LoadError).
set(reader_sources
  sdk/src/component.cpp sdk/src/demonstration_io.cpp sdk/src/descriptor.cpp
  sdk/src/input_limits.cpp sdk/src/interfaces.cpp sdk/src/kinematics.cpp sdk/src/parameter.cpp
  sdk/src/paths.cpp sdk/src/plant.cpp sdk/src/skill_io.cpp sdk/src/skill_reader.cpp
  sdk/src/store_support.cpp
  core/src/text.cpp core/src/plugin/catalog.cpp core/src/plugin/loader.cpp
  core/src/graph/graph.cpp core/src/graph/graph_check.cpp core/src/roles/users.cpp
  plugins/simbody/src/scene.cpp)
list(TRANSFORM reader_sources PREPEND ${PROJECT_SOURCE_DIR}/)
find_path(SODIUM_INCLUDE_DIR sodium.h REQUIRED)
find_library(SODIUM_LIBRARY sodium REQUIRED)
add_library(rhr_fuzz_readers STATIC ${reader_sources})
target_include_directories(rhr_fuzz_readers PUBLIC ${PROJECT_SOURCE_DIR}/sdk/include
  ${PROJECT_SOURCE_DIR}/core/include ${PROJECT_SOURCE_DIR}/plugins/simbody/src ${SODIUM_INCLUDE_DIR})
target_compile_definitions(rhr_fuzz_readers PUBLIC BOOST_DLL_USE_STD_FS)
target_compile_options(rhr_fuzz_readers PRIVATE ${fuzz_compile})
target_link_libraries(rhr_fuzz_readers PUBLIC Eigen3::Eigen opencv_core spdlog::spdlog Boost::headers
  urdfdom::urdfdom_model yaml-cpp ${TINYXML_LIBRARY} ${SODIUM_LIBRARY} Threads::Threads
  ${CMAKE_DL_LIBS})
rhr_project_target(rhr_fuzz_readers)

# The RCP codec on its own.
set(rcp_sources rcp_lexer.cpp rcp_parse.cpp rcp_format.cpp)
list(TRANSFORM rcp_sources PREPEND ${PROJECT_SOURCE_DIR}/sdk/src/)
add_executable(rhr_rcp_fuzz rcp_fuzz.cpp ${rcp_sources})
target_include_directories(rhr_rcp_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/sdk/include)
target_compile_options(rhr_rcp_fuzz PRIVATE ${fuzz_compile})
target_link_options(rhr_rcp_fuzz PRIVATE ${fuzz_link})
rhr_project_target(rhr_rcp_fuzz)

# One target per reader; the store export's reader is `rhr store`'s own file.
set(RHR_FUZZ_TARGETS rhr_rcp_fuzz)
foreach(name skill_document demonstration graph scene manifest users urdf store_export)
  set(sources ${name}_fuzz.cpp)
  if(name STREQUAL "store_export")
    list(APPEND sources ${PROJECT_SOURCE_DIR}/apps/rhr/store_command.cpp
                        ${PROJECT_SOURCE_DIR}/apps/rhr/store_export.cpp)
  endif()
  add_executable(rhr_${name}_fuzz ${sources})
  target_include_directories(rhr_${name}_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/apps/rhr)
  target_compile_options(rhr_${name}_fuzz PRIVATE ${fuzz_compile})
  target_link_options(rhr_${name}_fuzz PRIVATE ${fuzz_link})
  target_link_libraries(rhr_${name}_fuzz PRIVATE rhr_fuzz_readers)
  rhr_project_target(rhr_${name}_fuzz)
  list(APPEND RHR_FUZZ_TARGETS rhr_${name}_fuzz)
endforeach()
add_custom_target(rhr_fuzz)
add_dependencies(rhr_fuzz ${RHR_FUZZ_TARGETS})
