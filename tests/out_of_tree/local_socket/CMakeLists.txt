cmake_minimum_required(VERSION 3.22)
project(local_socket_plugin LANGUAGES CXX)

find_package(rhr 0.1 REQUIRED COMPONENTS sdk)
enable_testing()

rhr_add_plugin(local_socket VERSION 1.0.0 COMPONENTS local_socket:transport
  SOURCES local_socket.cpp)
rhr_add_contract_test(local_socket COMPONENT local_socket KIND transport)
