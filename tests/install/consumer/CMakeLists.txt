# A project outside jamflow that uses the installed package (test install.find_package):
#   cmake -S tests/install/consumer -B B -DCMAKE_PREFIX_PATH=PREFIX && cmake --build B && B/jamflow_consumer
cmake_minimum_required(VERSION 3.25)
project(jamflow_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(jamflow 0.1 REQUIRED)
add_executable(jamflow_consumer main.cpp)
target_link_libraries(jamflow_consumer PRIVATE jamflow::jamflow)
