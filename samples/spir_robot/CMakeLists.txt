add_executable(spir_robot main.cpp)
spir_set_warnings(spir_robot)
target_link_libraries(spir_robot PRIVATE spir_live CLI11::CLI11)
