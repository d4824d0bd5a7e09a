# A pipeline of one's own that uses the installed grasp C++ client (docs/cpp.md):
#   cmake -S examples/cpp-consumer -B build-consumer -DCMAKE_PREFIX_PATH=<grasp's install prefix>
#   cmake --build build-consumer && build-consumer/grasp-consumer 127.0.0.1:50051
cmake_minimum_required(VERSION 3.25)
project(grasp_consumer LANGUAGES CXX)

find_package(grasp 0.1 CONFIG REQUIRED)

add_executable(grasp-consumer main.cc)
target_link_libraries(grasp-consumer PRIVATE grasp::client)
