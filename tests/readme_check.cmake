# Fails when README.md no longer shows the out-of-tree plugin's code exactly as tested.
file(READ "${SOURCE_DIR}/README.md" readme)
foreach(f pendulum_plant.cpp CMakeLists.txt)
  file(READ "${SOURCE_DIR}/tests/out_of_tree/pendulum/${f}" code)
  string(FIND "${readme}" "${code}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "README.md does not show tests/out_of_tree/pendulum/${f} verbatim")
  endif()
endforeach()
