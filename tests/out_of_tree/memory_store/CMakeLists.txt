cmake_minimum_required(VERSION 3.22)
project(memory_store_plugin LANGUAGES CXX)

find_package(rhr 0.1 REQUIRED COMPONENTS sdk)  # no GTest: the suite runs in rhr-contract
enable_testing()

rhr_add_plugin(memory_store VERSION 1.0.0 COMPONENTS memory_store:store
  SOURCES memory_store.cpp)
rhr_add_contract_test(memory_store COMPONENT memory_store KIND store)
