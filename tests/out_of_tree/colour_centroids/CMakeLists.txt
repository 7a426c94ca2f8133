cmake_minimum_required(VERSION 3.22)
project(colour_centroids_plugin LANGUAGES CXX)

find_package(rhr 0.1 REQUIRED COMPONENTS sdk vision)  # vision: OpenCV, for cv::Mat
enable_testing()

rhr_add_plugin(colour_centroids VERSION 1.0.0 COMPONENTS colour_centroids:perception
  SOURCES colour_centroids.cpp)
rhr_add_contract_test(colour_centroids COMPONENT colour_centroids KIND perception)
