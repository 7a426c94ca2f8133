add_subdirectory(experiment)

add_executable(rhr rhr/main.cpp rhr/skill_command.cpp rhr/store_command.cpp rhr/store_export.cpp
                   rhr/figure.cpp rhr/rcp_command.cpp rhr/experiment_command.cpp)
# libedit (Debian's libedit-dev) edits and remembers the lines typed into `rhr rcp`.
find_path(EDIT_INCLUDE_DIR editline/readline.h REQUIRED)
find_library(EDIT_LIBRARY edit REQUIRED)
target_include_directories(rhr PRIVATE ${EDIT_INCLUDE_DIR})
target_link_libraries(rhr PRIVATE rhr_core rhr_experiment yaml-cpp spdlog::spdlog ${EDIT_LIBRARY} ${CMAKE_DL_LIBS})
target_compile_definitions(rhr PRIVATE RHR_VERSION="${PROJECT_VERSION}")
rhr_project_target(rhr)
install(TARGETS rhr EXPORT rhrTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# PNG figures go through cairo (Debian's libcairo2-dev) in a module that `rhr` loads only
# when it writes one: linked into rhr, cairo would bring fontconfig, FreeType and X11 into
# the start of every command. The module sits in lib/rhr/ of both the build and the
# installed tree, found relative to the executable.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
set(RHR_FIGURE_MODULE_DIR "${CMAKE_INSTALL_LIBDIR}/rhr")
add_library(rhr_figure_png MODULE rhr/figure_png.cpp)
set_target_properties(rhr_figure_png PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${RHR_FIGURE_MODULE_DIR}")
target_link_libraries(rhr_figure_png PRIVATE PkgConfig::CAIRO Eigen3::Eigen)
rhr_project_target(rhr_figure_png)
install(TARGETS rhr_figure_png LIBRARY DESTINATION ${RHR_FIGURE_MODULE_DIR})
file(RELATIVE_PATH figure_module_from_bin "${CMAKE_INSTALL_FULL_BINDIR}"
     "${CMAKE_INSTALL_FULL_LIBDIR}/rhr")
target_compile_definitions(rhr PRIVATE
  RHR_FIGURE_PNG_MODULE="${figure_module_from_bin}/$<TARGET_FILE_NAME:rhr_figure_png>")
add_dependencies(rhr rhr_figure_png)

# `rhr perceive` renders and handles images (OpenCV): a module beside the figure module,
# loaded only by that command. A robot with perception loads core's robot vision module.
add_library(rhr_perceive MODULE rhr/perceive_command.cpp rhr/png_image.cpp)
set_target_properties(rhr_perceive PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${RHR_FIGURE_MODULE_DIR}")
target_link_libraries(rhr_perceive PRIVATE rhr_core)
rhr_project_target(rhr_perceive)
install(TARGETS rhr_perceive LIBRARY DESTINATION ${RHR_FIGURE_MODULE_DIR})
target_compile_definitions(rhr PRIVATE
  RHR_PERCEIVE_MODULE="${figure_module_from_bin}/$<TARGET_FILE_NAME:rhr_perceive>")
add_dependencies(rhr rhr_perceive rhr_robot_vision)

if(RHR_BUILD_TESTS)
  add_executable(rhr_contract_runner contract/main.cpp)
  set_target_properties(rhr_contract_runner PROPERTIES OUTPUT_NAME rhr-contract
                                                       EXPORT_NAME rhr-contract)
  target_link_libraries(rhr_contract_runner PRIVATE rhr_core rhr_contract)
  # The suites live in librhr_contract; keep it linked although main names none of them.
  target_link_options(rhr_contract_runner PRIVATE "LINKER:--no-as-needed")
  rhr_project_target(rhr_contract_runner)
  install(TARGETS rhr_contract_runner EXPORT rhrTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

  # `rhr skill plot` to PNG and SVG, and what `rhr` loads at start.
  include(GoogleTest)
  add_executable(rhr_skill_plot_tests tests/skill_plot_test.cpp)
  target_link_libraries(rhr_skill_plot_tests PRIVATE GTest::gtest_main PkgConfig::CAIRO)
  target_compile_definitions(rhr_skill_plot_tests PRIVATE RHR_BINARY="$<TARGET_FILE:rhr>")
  add_dependencies(rhr_skill_plot_tests rhr rhr_seds_gmm)
  rhr_project_target(rhr_skill_plot_tests)
  gtest_discover_tests(rhr_skill_plot_tests TEST_PREFIX cli. DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 120)
endif()
