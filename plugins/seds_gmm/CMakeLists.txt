# The learning library (GMM/EM, GMR, SEDS, L-BFGS) is private to the plugin; the tests and
# benchmarks link it as a static library.
add_library(rhr_learn STATIC src/gmm.cpp src/gmr.cpp src/lbfgs.cpp src/seds.cpp
                             src/velocity_estimate.cpp)
target_include_directories(rhr_learn PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(rhr_learn PUBLIC Eigen3::Eigen)
rhr_project_target(rhr_learn)
# The EM and GMR inner loops are written for the optimiser to unroll and vectorise.
target_compile_options(rhr_learn PRIVATE -O3)
# The EM kernels' AVX2 entry point fuses multiply-adds (-std=c++17 alone forbids it); the
# baseline x86-64 and arm64 code is unaffected.
set_source_files_properties(src/gmm.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=fast)

rhr_add_plugin(rhr_seds_gmm VERSION 1.0.0 COMPONENTS seds_gmm:learner
  SOURCES src/seds_gmm_learner.cpp LINK rhr_learn)
if(RHR_BUILD_TESTS)
  rhr_add_contract_test(rhr_seds_gmm COMPONENT seds_gmm KIND learner)
  rhr_add_static_plugin_test(rhr_seds_gmm_tests
    TESTS tests/gmm_test.cpp tests/seds_test.cpp tests/learner_test.cpp
    SOURCES src/seds_gmm_learner.cpp VERSION 1.0.0
    DEFINITIONS RHR_TEST_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
  target_link_libraries(rhr_seds_gmm_tests PRIVATE rhr_learn)
endif()
