# A stand-in for an outside teleop GUI: it only knows the installed package.
cmake_minimum_required(VERSION 3.25)
project(spir_consumer LANGUAGES CXX)
find_package(spir 0.2 CONFIG REQUIRED)
add_executable(spir_consumer main.cpp)
target_link_libraries(spir_consumer PRIVATE spir::engine spir::raster spir::log spir::util)
