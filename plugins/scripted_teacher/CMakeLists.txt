rhr_add_plugin(rhr_scripted_teacher VERSION 1.0.0 COMPONENTS scripted_teacher:demonstrator
  SOURCES src/scripted_teacher.cpp)

if(RHR_BUILD_TESTS)
  rhr_add_contract_test(rhr_scripted_teacher COMPONENT scripted_teacher KIND demonstrator)
  # The seed's §4.3 loop on the real plugins: the teacher guides simbody's passive arm,
  # seds_gmm learns a certified skill, dls_arm reproduces it under perturbations.
  add_executable(rhr_scripted_teacher_tests tests/teach_test.cpp)
  target_link_libraries(rhr_scripted_teacher_tests PRIVATE rhr_core GTest::gtest_main)
  target_compile_definitions(rhr_scripted_teacher_tests PRIVATE
    RHR_SOURCE_DIR="${PROJECT_SOURCE_DIR}" RHR_PLUGIN_DIR="${RHR_BUILD_PLUGIN_DIR}")
  add_dependencies(rhr_scripted_teacher_tests rhr_scripted_teacher rhr_simbody rhr_seds_gmm
                   rhr_dls_arm)
  rhr_project_target(rhr_scripted_teacher_tests)
  gtest_discover_tests(rhr_scripted_teacher_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endif()
