# app: the command line wiring scene -> sim -> sinks.
find_package(CLI11 CONFIG REQUIRED)
add_library(qs_app STATIC scene.cpp lammps_data.cpp commands.cpp)
target_link_libraries(qs_app PUBLIC qs_sim qs_render qs_flags CLI11::CLI11)
add_executable(quicksand main.cpp)
target_link_libraries(quicksand PRIVATE qs_app)
