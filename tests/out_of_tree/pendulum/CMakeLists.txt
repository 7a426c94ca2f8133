cmake_minimum_required(VERSION 3.22)
project(pendulum_plugin LANGUAGES CXX)

find_package(rhr 0.1 REQUIRED COMPONENTS sdk vision)  # vision: OpenCV, for cv::Mat
enable_testing()

rhr_add_plugin(pendulum VERSION 1.0.0 COMPONENTS pendulum:plant
  SOURCES pendulum_plant.cpp)
rhr_add_contract_test(pendulum COMPONENT pendulum KIND plant)
