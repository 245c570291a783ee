add_executable(spir_station main.cpp)
spir_set_warnings(spir_station)
target_link_libraries(spir_station PRIVATE spir_live CLI11::CLI11)
