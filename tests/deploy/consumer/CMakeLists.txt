# SPDX-License-Identifier: Apache-2.0
# A master's build against the installed edgetrack-dev, through its CMake package.
cmake_minimum_required(VERSION 3.16)
project(edgetrack_consumer LANGUAGES CXX)
find_package(edgetrack 0.1 REQUIRED)
add_executable(master master.cpp)
target_link_libraries(master PRIVATE edgetrack::fuser_client edgetrack::lcmtypes)
