# Fails when the docs no longer show the out-of-tree plugins' code exactly as tested:
# README.md the pendulum plant, docs/plugins.md every other example.
function(rhr_check_shown doc example files)
  file(READ "${SOURCE_DIR}/${doc}" text)
  foreach(f IN LISTS files)
    file(READ "${SOURCE_DIR}/tests/out_of_tree/${example}/${f}" code)
    string(FIND "${text}" "${code}" at)
    if(at EQUAL -1)
      message(FATAL_ERROR "${doc} does not show tests/out_of_tree/${example}/${f} verbatim")
    endif()
  endforeach()
endfunction()

rhr_check_shown(README.md pendulum "pendulum_plant.cpp;CMakeLists.txt")
rhr_check_shown(docs/plugins.md memory_store "memory_store.cpp;CMakeLists.txt")
rhr_check_shown(docs/plugins.md colour_centroids "colour_centroids.cpp;CMakeLists.txt")
rhr_check_shown(docs/plugins.md local_socket "local_socket.cpp;CMakeLists.txt")
rhr_check_shown(docs/plugins.md linear_attractor "linear_attractor.cpp;CMakeLists.txt")
