# libFuzzer target for the RCP parser (clang only): the codec's sources alone, with the
# fuzzer, AddressSanitizer and UndefinedBehaviorSanitizer. scripts/fuzz.sh builds and runs it.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "RHR_BUILD_FUZZ needs clang++ (-DCMAKE_CXX_COMPILER=clang++)")
endif()
set(rcp_sources rcp_lexer.cpp rcp_parse.cpp rcp_format.cpp)
list(TRANSFORM rcp_sources PREPEND ${PROJECT_SOURCE_DIR}/sdk/src/)
add_executable(rhr_rcp_fuzz rcp_fuzz.cpp ${rcp_sources})
target_include_directories(rhr_rcp_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/sdk/include)
target_compile_options(rhr_rcp_fuzz PRIVATE -g -O1 -fno-omit-frame-pointer
  -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
target_link_options(rhr_rcp_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
rhr_project_target(rhr_rcp_fuzz)
