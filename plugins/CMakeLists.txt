# One folder per plugin: CMakeLists.txt, src/, tests/, README.md.
include(GoogleTest)
add_subdirectory(inproc)
add_subdirectory(kinematic)
add_subdirectory(lipm_walk)
add_subdirectory(scripted_operator)
add_subdirectory(postgres)
add_subdirectory(seds_gmm)
add_subdirectory(tcp)
add_subdirectory(simbody)
# After simbody: its scene tests render with the simbody plant.
add_subdirectory(colour_blobs)
add_subdirectory(sqlite)
add_subdirectory(web_console)
