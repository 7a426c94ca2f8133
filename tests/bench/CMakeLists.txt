# Benchmarks: each prints one JSON line per figure (see bench_report.hpp).

# Peers (peers/): programs a benchmark runs beside its own figure, built into peers/ of the
# build tree where scripts/bench.sh passes them on. peers/sklearn_gmm.py runs from the source.
# opencv_segmentation is the peer of the perception benchmark (perception_bench.cpp).
find_package(OpenCV REQUIRED COMPONENTS core imgproc ml)
add_executable(rhr_peer_opencv_em peers/opencv_em.cpp)
target_link_libraries(rhr_peer_opencv_em PRIVATE opencv_core opencv_ml)
add_executable(rhr_peer_opencv_segmentation peers/opencv_segmentation.cpp)
target_link_libraries(rhr_peer_opencv_segmentation PRIVATE opencv_core opencv_imgproc)
add_executable(rhr_peer_tcp_echo_limit peers/tcp_echo_limit.cpp)
target_link_libraries(rhr_peer_tcp_echo_limit PRIVATE Threads::Threads)
foreach(peer opencv_em opencv_segmentation tcp_echo_limit)
  set_target_properties(rhr_peer_${peer} PROPERTIES OUTPUT_NAME ${peer}
    RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/peers")
  rhr_project_target(rhr_peer_${peer})
endforeach()

# lipm_walk on the simbody plant: walking speed, the walker's cost per tick, and the
# real-time factor of a GOTO across the Moon's corridor through `rhr run`.
if(TARGET rhr_simbody AND TARGET rhr_lipm_walk)
  add_executable(rhr_bench_walk walk_bench.cpp)
  target_include_directories(rhr_bench_walk PRIVATE ${PROJECT_SOURCE_DIR}/plugins/lipm_walk/tests)
  target_link_libraries(rhr_bench_walk PRIVATE rhr_core)
  target_compile_definitions(rhr_bench_walk PRIVATE RHR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    RHR_PLUGIN_DIR="${RHR_BUILD_PLUGIN_DIR}" RHR_BENCH_RHR="$<TARGET_FILE:rhr>")
  add_dependencies(rhr_bench_walk rhr rhr_simbody rhr_lipm_walk rhr_inproc rhr_scripted_operator)
  rhr_project_target(rhr_bench_walk)
endif()

# The Moon robot's speed: the plant standing and at rest, the walk example with and
# without perception, and a 1200 s wait over a Mars link, through `rhr run`.
if(TARGET rhr_simbody AND TARGET rhr_lipm_walk AND TARGET rhr_colour_blobs)
  add_executable(rhr_bench_speed speed_bench.cpp)
  target_link_libraries(rhr_bench_speed PRIVATE rhr_simbody_world)
  target_include_directories(rhr_bench_speed PRIVATE ${PROJECT_SOURCE_DIR}/plugins/simbody/tests
    ${PROJECT_SOURCE_DIR}/tests/support)
  target_compile_definitions(rhr_bench_speed PRIVATE RHR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    RHR_BENCH_RHR="$<TARGET_FILE:rhr>")
  add_dependencies(rhr_bench_speed rhr rhr_simbody rhr_lipm_walk rhr_colour_blobs rhr_inproc
    rhr_scripted_operator)
  rhr_project_target(rhr_bench_speed)
endif()

# dls_arm reproducing a seds_gmm skill on the simbody plant: the cost per 1 kHz tick.
if(TARGET rhr_simbody AND TARGET rhr_dls_arm AND TARGET rhr_seds_gmm)
  add_executable(rhr_bench_manipulation manipulation_bench.cpp)
  target_link_libraries(rhr_bench_manipulation PRIVATE rhr_core)
  target_compile_definitions(rhr_bench_manipulation PRIVATE
    RHR_BENCH_MODELS_DIR="${PROJECT_SOURCE_DIR}/models" RHR_BENCH_PLUGIN_DIR="${RHR_BUILD_PLUGIN_DIR}")
  add_dependencies(rhr_bench_manipulation rhr_simbody rhr_dls_arm rhr_seds_gmm)
  rhr_project_target(rhr_bench_manipulation)
endif()

add_executable(rhr_bench_executor executor_bench.cpp)
target_link_libraries(rhr_bench_executor PRIVATE rhr_core)
rhr_project_target(rhr_bench_executor)

add_executable(rhr_bench_graph_load graph_load_bench.cpp)
target_link_libraries(rhr_bench_graph_load PRIVATE rhr_core yaml-cpp)
target_compile_definitions(rhr_bench_graph_load PRIVATE
  RHR_PLUGIN_DIR="${RHR_BUILD_PLUGIN_DIR}" RHR_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
add_dependencies(rhr_bench_graph_load rhr_inproc rhr_kinematic rhr_scripted_operator)
rhr_project_target(rhr_bench_graph_load)

add_executable(rhr_bench_learning learning_bench.cpp)
target_link_libraries(rhr_bench_learning PRIVATE rhr_learn rhr_sdk yaml-cpp)
add_dependencies(rhr_bench_learning rhr_peer_opencv_em)
rhr_project_target(rhr_bench_learning)

add_executable(rhr_bench_accuracy accuracy_bench.cpp)
target_link_libraries(rhr_bench_accuracy PRIVATE rhr_core)
target_compile_definitions(rhr_bench_accuracy PRIVATE RHR_PLUGIN_DIR="${RHR_BUILD_PLUGIN_DIR}")
add_dependencies(rhr_bench_accuracy rhr_seds_gmm)
rhr_project_target(rhr_bench_accuracy)

find_package(SQLite3 REQUIRED)
add_executable(rhr_bench_store store_bench.cpp)
target_link_libraries(rhr_bench_store PRIVATE rhr_core SQLite::SQLite3)
target_compile_definitions(rhr_bench_store PRIVATE RHR_PLUGIN_DIR="${RHR_BUILD_PLUGIN_DIR}")
add_dependencies(rhr_bench_store rhr_sqlite)
if(TARGET rhr_postgres)
  # PostgreSQL figures when RHR_TEST_POSTGRES_URL names a server.
  target_link_libraries(rhr_bench_store PRIVATE PkgConfig::LIBPQ)
  target_compile_definitions(rhr_bench_store PRIVATE RHR_BENCH_POSTGRES)
  add_dependencies(rhr_bench_store rhr_postgres)
endif()
rhr_project_target(rhr_bench_store)

add_executable(rhr_bench_rcp rcp_bench.cpp)
target_link_libraries(rhr_bench_rcp PRIVATE rhr_core)
target_compile_definitions(rhr_bench_rcp PRIVATE RHR_PLUGIN_DIR="${RHR_BUILD_PLUGIN_DIR}")
add_dependencies(rhr_bench_rcp rhr_tcp rhr_kinematic rhr_peer_tcp_echo_limit)
rhr_project_target(rhr_bench_rcp)

if(TARGET rhr_simbody_world)
  add_executable(rhr_bench_plant plant_bench.cpp)
  target_link_libraries(rhr_bench_plant PRIVATE rhr_simbody_world)
  target_include_directories(rhr_bench_plant PRIVATE ${PROJECT_SOURCE_DIR}/plugins/simbody/tests)
  target_compile_definitions(rhr_bench_plant PRIVATE
    RHR_BENCH_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
  rhr_project_target(rhr_bench_plant)
  # Step time against the number of scene objects (the contact broad phase and the solve).
  add_executable(rhr_bench_scene_scale scene_scale_bench.cpp)
  target_link_libraries(rhr_bench_scene_scale PRIVATE rhr_simbody_world)
  target_include_directories(rhr_bench_scene_scale PRIVATE
    ${PROJECT_SOURCE_DIR}/plugins/simbody/tests)
  target_compile_definitions(rhr_bench_scene_scale PRIVATE
    RHR_BENCH_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
  rhr_project_target(rhr_bench_scene_scale)
endif()

# TLS round trips, throughput and connect time of the tcp transport beside plain tcp.
find_package(OpenSSL 3 REQUIRED)
add_executable(rhr_bench_tls tls_bench.cpp ${PROJECT_SOURCE_DIR}/plugins/tcp/tests/tls_test_pki.cpp)
target_include_directories(rhr_bench_tls PRIVATE ${PROJECT_SOURCE_DIR}/plugins/tcp/tests)
target_link_libraries(rhr_bench_tls PRIVATE rhr_core OpenSSL::Crypto)
target_compile_definitions(rhr_bench_tls PRIVATE RHR_PLUGIN_DIR="${RHR_BUILD_PLUGIN_DIR}")
add_dependencies(rhr_bench_tls rhr_tcp)
rhr_project_target(rhr_bench_tls)

# Whole `rhr` processes: start-up beside /bin/true, and `rhr skill learn` beside
# scikit-learn's fit alone (tests/bench/peers/sklearn_gmm.py; no ratio without it).
add_executable(rhr_bench_startup startup_bench.cpp)
target_compile_definitions(rhr_bench_startup PRIVATE
  RHR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RHR_BENCH_PEERS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/peers")
add_dependencies(rhr_bench_startup rhr rhr_inproc rhr_kinematic rhr_scripted_operator
                 rhr_seds_gmm)
rhr_project_target(rhr_bench_startup)

# Login figures of the robot's RCP server: failed logins for a known and an unknown user,
# an operator's login during a flood of guesses from another address.
add_executable(rhr_bench_login login_bench.cpp)
target_link_libraries(rhr_bench_login PRIVATE rhr_core)
target_compile_definitions(rhr_bench_login PRIVATE RHR_PLUGIN_DIR="${RHR_BUILD_PLUGIN_DIR}")
add_dependencies(rhr_bench_login rhr_tcp rhr_kinematic)
rhr_project_target(rhr_bench_login)

# colour_blobs' segmentation beside OpenCV's on the Moon frame the simbody plant renders,
# label agreement per table resolution, and the whole stereo pipeline per pair.
if(TARGET rhr_simbody AND TARGET rhr_colour_blobs)
  add_executable(rhr_bench_perception perception_bench.cpp)
  target_link_libraries(rhr_bench_perception PRIVATE rhr_core rhr_colour_blobs_vision
                        opencv_imgproc)
  target_compile_definitions(rhr_bench_perception PRIVATE
    RHR_PLUGIN_DIR="${RHR_BUILD_PLUGIN_DIR}"
    RHR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    RHR_BENCH_SEGMENTATION_PEER="$<TARGET_FILE:rhr_peer_opencv_segmentation>")
  add_dependencies(rhr_bench_perception rhr_simbody rhr_colour_blobs
                   rhr_peer_opencv_segmentation)
  rhr_project_target(rhr_bench_perception)
endif()

# One whole teaching experiment (teach + learn + reproduce) beside the plant alone stepping
# the same simulated time (apps/experiment).
if(TARGET rhr_experiment AND TARGET rhr_simbody)
  add_executable(rhr_bench_experiment experiment_bench.cpp)
  target_link_libraries(rhr_bench_experiment PRIVATE rhr_experiment)
  target_compile_definitions(rhr_bench_experiment PRIVATE
    RHR_BENCH_MODELS_DIR="${PROJECT_SOURCE_DIR}/models" RHR_BENCH_PLUGIN_DIR="${RHR_BUILD_PLUGIN_DIR}")
  add_dependencies(rhr_bench_experiment rhr_simbody rhr_scripted_teacher rhr_seds_gmm rhr_dls_arm)
  rhr_project_target(rhr_bench_experiment)
endif()
