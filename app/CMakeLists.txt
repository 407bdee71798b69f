# app: the command line wiring scene -> sim -> sinks.
find_package(CLI11 CONFIG REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
add_library(qs_app STATIC scene.cpp lammps_data.cpp commands.cpp h5md.cpp export.cpp)
target_link_libraries(qs_app PUBLIC qs_sim qs_render qs_flags CLI11::CLI11 ${HDF5_C_LIBRARIES})
target_include_directories(qs_app SYSTEM PUBLIC ${HDF5_C_INCLUDE_DIRS})
target_compile_definitions(qs_app PUBLIC ${HDF5_C_DEFINITIONS})
add_executable(quicksand main.cpp)
target_link_libraries(quicksand PRIVATE qs_app)
