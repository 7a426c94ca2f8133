cmake_minimum_required(VERSION 3.22)
project(linear_attractor_plugin LANGUAGES CXX)

find_package(rhr 0.1 REQUIRED COMPONENTS sdk)
enable_testing()

rhr_add_plugin(linear_attractor VERSION 1.0.0 COMPONENTS linear_attractor:learner
  SOURCES linear_attractor.cpp)
rhr_add_contract_test(linear_attractor COMPONENT linear_attractor KIND learner)
