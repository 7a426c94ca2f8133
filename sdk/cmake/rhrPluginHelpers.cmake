# rhr_add_plugin(<target> VERSION <v> COMPONENTS <name>:<kind> [...] SOURCES <files...>
#                [LINK <libs...>] [OUTPUT_DIRECTORY <dir>] [NO_INSTALL])
#
# Builds a plugin library linked against the SDK only, defines RHR_PLUGIN_VERSION for its
# sources, and writes the manifest <target>.rhr.yaml next to the library so the runtime
# can list the plugin without loading it. The SDK is rhr::sdk_vision (with OpenCV's core)
# when a component's kind passes images (RHR_IMAGE_KINDS: plant, perception, console, ...;
# find_package(rhr COMPONENTS sdk vision)), else rhr::sdk, which needs no OpenCV. The COMPONENTS given here must be the ones the
# sources register with RHR_REGISTER_COMPONENT; the runtime cross-checks the two. A
# changed COMPONENTS list rewrites the manifest on the next build even when the library
# itself need not be relinked.
#
# `cmake --install` puts the library and its manifest in <prefix>/lib/rhr/plugins
# (RHR_PLUGIN_INSTALL_DIR, relative to the install prefix) unless NO_INSTALL is given:
# installed into rhr's own prefix, `rhr` finds the plugin with no --path; installed
# elsewhere, name that directory in RHR_PLUGIN_PATH.
# The kinds of component, from the SDK's own list (rhr/sdk/detail/kinds.def): RHR_KINDS.
if(NOT RHR_KINDS_FILE)
  set(RHR_KINDS_FILE "${CMAKE_CURRENT_LIST_DIR}/../include/rhr/sdk/detail/kinds.def")
endif()
file(STRINGS "${RHR_KINDS_FILE}" _rhr_kind_lines REGEX "^RHR_KIND\\(")
set(RHR_KINDS "")
foreach(_rhr_line IN LISTS _rhr_kind_lines)
  string(REGEX REPLACE "^RHR_KIND\\([A-Za-z]+, *([a-z_]+)\\).*" "\\1" _rhr_kind "${_rhr_line}")
  list(APPEND RHR_KINDS ${_rhr_kind})
endforeach()
# The kinds whose interface passes images (OpenCV's cv::Mat): RHR_IMAGE_KINDS, from
# rhr/sdk/detail/image_kinds.def. A plugin with a component of one of them builds against
# rhr::sdk_vision (OpenCV's core); every other plugin against rhr::sdk alone.
if(NOT RHR_IMAGE_KINDS_FILE)
  set(RHR_IMAGE_KINDS_FILE "${CMAKE_CURRENT_LIST_DIR}/../include/rhr/sdk/detail/image_kinds.def")
endif()
file(STRINGS "${RHR_IMAGE_KINDS_FILE}" _rhr_kind_lines REGEX "^RHR_IMAGE_KIND\\(")
set(RHR_IMAGE_KINDS "")
foreach(_rhr_line IN LISTS _rhr_kind_lines)
  string(REGEX REPLACE "^RHR_IMAGE_KIND\\([A-Za-z]+, *([a-z_]+)\\).*" "\\1" _rhr_kind "${_rhr_line}")
  list(APPEND RHR_IMAGE_KINDS ${_rhr_kind})
endforeach()

function(rhr_add_plugin target)
  cmake_parse_arguments(ARG "NO_INSTALL" "VERSION;OUTPUT_DIRECTORY" "COMPONENTS;SOURCES;LINK" ${ARGN})
  if(NOT ARG_VERSION)
    message(FATAL_ERROR "rhr_add_plugin(${target}): VERSION is required")
  endif()
  if(NOT ARG_COMPONENTS)
    message(FATAL_ERROR "rhr_add_plugin(${target}): COMPONENTS <name>:<kind> is required")
  endif()
  # The first component of a kind that passes images, if any: it needs OpenCV.
  set(image_component "")
  foreach(entry IN LISTS ARG_COMPONENTS)
    string(REGEX REPLACE "^.*:" "" ckind "${entry}")
    if(NOT image_component AND ckind IN_LIST RHR_IMAGE_KINDS)
      set(image_component "${entry}")
    endif()
  endforeach()
  add_library(${target} MODULE ${ARG_SOURCES})
  if(RHR_IN_TREE)
    # In the build tree rhr_sdk passes OpenCV on itself.
    target_link_libraries(${target} PRIVATE rhr_sdk ${ARG_LINK})
    rhr_project_target(${target})
    set(default_dir "${RHR_BUILD_PLUGIN_DIR}")
  elseif(image_component)
    if(NOT RHR_VISION_FOUND)
      string(REPLACE ":" "' has kind '" what "${image_component}")
      string(REPLACE ";" ", " image_kinds "${RHR_IMAGE_KINDS}")
      message(FATAL_ERROR "rhr_add_plugin(${target}): component '${what}', whose interface "
                          "passes images (OpenCV's cv::Mat; so do ${image_kinds}): ask for the "
                          "SDK's image part with find_package(rhr ... COMPONENTS sdk vision)")
    endif()
    target_link_libraries(${target} PRIVATE rhr::sdk_vision ${ARG_LINK})
    set(default_dir "${CMAKE_CURRENT_BINARY_DIR}/plugins")
  else()
    target_link_libraries(${target} PRIVATE rhr::sdk ${ARG_LINK})
    set(default_dir "${CMAKE_CURRENT_BINARY_DIR}/plugins")
  endif()
  if(NOT ARG_OUTPUT_DIRECTORY)
    set(ARG_OUTPUT_DIRECTORY "${default_dir}")
  endif()
  target_compile_definitions(${target} PRIVATE RHR_PLUGIN_VERSION="${ARG_VERSION}")
  set_target_properties(${target} PROPERTIES
    PREFIX "lib"
    LIBRARY_OUTPUT_DIRECTORY "${ARG_OUTPUT_DIRECTORY}"
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON
    INSTALL_RPATH "$ORIGIN/../..")
  # Every symbol a plugin uses must resolve when the library is linked, not when loaded.
  target_link_options(${target} PRIVATE "LINKER:--no-undefined")

  set(manifest "# Written by rhr_add_plugin; lists what ${target} exports.\n")
  string(APPEND manifest "rhr_manifest: 1\n")
  string(APPEND manifest "library: $<TARGET_FILE_NAME:${target}>\n")
  string(APPEND manifest "plugin_version: \"${ARG_VERSION}\"\n")
  string(APPEND manifest "components:\n")
  foreach(entry IN LISTS ARG_COMPONENTS)
    string(REPLACE ":" ";" parts "${entry}")
    list(LENGTH parts n)
    if(NOT n EQUAL 2)
      message(FATAL_ERROR "rhr_add_plugin(${target}): component '${entry}' is not <name>:<kind>")
    endif()
    list(GET parts 0 cname)
    list(GET parts 1 ckind)
    if(NOT ckind IN_LIST RHR_KINDS)
      string(REPLACE ";" ", " known "${RHR_KINDS}")
      message(FATAL_ERROR "rhr_add_plugin(${target}): component '${cname}' has kind '${ckind}'; "
                          "the kinds are ${known}")
    endif()
    string(APPEND manifest "  - { name: ${cname}, kind: ${ckind} }\n")
  endforeach()
  # Written aside at configure time and put beside the library when the library is built,
  # so a partial build never lists a plugin whose library is not there.
  set(staged_manifest "${CMAKE_CURRENT_BINARY_DIR}/rhr_manifests/${target}.rhr.yaml")
  set(manifest_file "${ARG_OUTPUT_DIRECTORY}/${target}.rhr.yaml")
  file(GENERATE OUTPUT "${staged_manifest}" CONTENT "${manifest}")
  add_custom_command(TARGET ${target} POST_BUILD
    COMMAND ${CMAKE_COMMAND} -E copy_if_different "${staged_manifest}" "${manifest_file}"
    VERBATIM)
  # The manifest also follows what it is made from when only COMPONENTS changed (nothing
  # to relink): it depends on the staged text and, so that it never appears before its
  # library, on the library file.
  add_custom_command(OUTPUT "${manifest_file}"
    COMMAND ${CMAKE_COMMAND} -E copy_if_different "${staged_manifest}" "${manifest_file}"
    DEPENDS "${staged_manifest}" "$<TARGET_FILE:${target}>"
    COMMENT "Manifest of ${target}"
    VERBATIM)
  add_custom_target(${target}_manifest ALL DEPENDS "${manifest_file}")
  set_property(TARGET ${target} PROPERTY RHR_MANIFEST "${manifest_file}")

  if(NOT ARG_NO_INSTALL)
    if(RHR_IN_TREE)
      set_property(GLOBAL APPEND PROPERTY RHR_SHIPPED_PLUGINS ${target})
      set(install_dir "${RHR_PLUGIN_INSTALL_DIR}")
    else()
      include(GNUInstallDirs)
      set(install_dir "${CMAKE_INSTALL_LIBDIR}/rhr/plugins")
    endif()
    install(TARGETS ${target} LIBRARY DESTINATION "${install_dir}")
    install(FILES "${staged_manifest}" DESTINATION "${install_dir}")
  endif()
endfunction()

# rhr_add_contract_test(<plugin target> COMPONENT <name> KIND <kind> [PLUGIN_PATH <dirs>]
#                       [ARGS <runner options...>])
#
# Registers a CTest test that loads component <name> through the runtime, from the
# plugin's output directory, and runs the contract suite of <kind> on it. ARGS go to the
# runner before the GoogleTest options: `--param NAME=VALUE` sets a parameter ({tmp} in
# VALUE is a fresh directory of the run), `--param-env NAME=VAR` takes it from the
# environment and skips the test when VAR is unset, `--skip-if-unavailable` skips it when
# the component cannot be configured (a server that is not there). Skips exit with 77,
# which CTest reports as skipped.
function(rhr_add_contract_test target)
  cmake_parse_arguments(ARG "" "COMPONENT;KIND" "PLUGIN_PATH;ARGS" ${ARGN})
  if(NOT ARG_COMPONENT OR NOT ARG_KIND)
    message(FATAL_ERROR "rhr_add_contract_test(${target}): COMPONENT and KIND are required")
  endif()
  if(RHR_IN_TREE)
    if(NOT TARGET rhr_contract)  # the contract kit is not built (RHR_BUILD_TESTS=OFF)
      return()
    endif()
    set(runner $<TARGET_FILE:rhr_contract_runner>)
  else()
    set(runner $<TARGET_FILE:rhr::rhr-contract>)
  endif()
  set(path "$<TARGET_FILE_DIR:${target}>")
  foreach(p IN LISTS ARG_PLUGIN_PATH)
    string(APPEND path ":${p}")
  endforeach()
  add_test(NAME contract.${ARG_KIND}.${ARG_COMPONENT}
           COMMAND ${runner} --path "${path}" --plugin ${ARG_COMPONENT} --kind ${ARG_KIND}
                   ${ARG_ARGS})
  set_tests_properties(contract.${ARG_KIND}.${ARG_COMPONENT} PROPERTIES SKIP_RETURN_CODE 77)
endfunction()

# rhr_add_static_plugin_test(<test target> TESTS <files...> SOURCES <plugin sources...>
#                            [VERSION <v>] [DEFINITIONS <defs...>] [LABELS <labels...>]
#                            [RUN_SERIAL])
#
# Builds a GoogleTest executable with the plugin's own sources compiled in and registered
# statically (RHR_STATIC_COMPONENTS), so the tests load the component by name through the
# runtime without a library. In-tree only: it links the runtime.
function(rhr_add_static_plugin_test target)
  cmake_parse_arguments(ARG "RUN_SERIAL" "VERSION" "TESTS;SOURCES;DEFINITIONS;LABELS" ${ARGN})
  if(NOT ARG_VERSION)
    set(ARG_VERSION "0.0.0")
  endif()
  add_executable(${target} ${ARG_TESTS} ${ARG_SOURCES})
  target_compile_definitions(${target} PRIVATE RHR_STATIC_COMPONENTS
    RHR_PLUGIN_VERSION="${ARG_VERSION}" ${ARG_DEFINITIONS})
  target_link_libraries(${target} PRIVATE rhr_core GTest::gtest_main)
  rhr_project_target(${target})
  set(props "")
  if(ARG_LABELS)
    list(APPEND props LABELS "${ARG_LABELS}")
  endif()
  if(ARG_RUN_SERIAL)
    list(APPEND props RUN_SERIAL TRUE)
  endif()
  if(props)
    gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES ${props})
  else()
    gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60)
  endif()
endfunction()
