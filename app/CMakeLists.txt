# app: the command line wiring scene -> sim -> sinks.
find_package(CLI11 CONFIG REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(tomlplusplus REQUIRED)
find_package(ZLIB REQUIRED)  # crc32 of the state files (app/binio.h)
add_library(qs_app STATIC
  faults.cpp estimate.cpp scene.cpp scene_keys.cpp preset.cpp trade_cmd.cpp trade_table.cpp lammps_data.cpp lammps_dump.cpp
  cmd_util.cpp run_cmd.cpp bed_cmd.cpp info_cmd.cpp export_cmd.cpp render_cmd.cpp bench_cmd.cpp keys_cmd.cpp paths.cpp
  h5md_hdf5.cpp h5md_layout.cpp h5md_writer.cpp h5md_reader.cpp xdmf.cpp export.cpp export_mda.cpp bed_prep.cpp
  experiment.cpp render_sink.cpp plot_cmd.cpp model_cmd.cpp model_keys.cpp fit_cmd.cpp compare_cmd.cpp
  sweep_spec.cpp sweep_run.cpp sweep_folder.cpp sweep_summary.cpp sweep_slurm.cpp figures_cmd.cpp lammps_engine.cpp lammps_deck3d.cpp)
if(NOT QS_WITH_GL)
  # a build without GL: the live renderer and the plot command are replaced by stand-ins that
  # refuse with the no-GL message (app/no_gl.cpp); run_cmd.cpp and render_cmd.cpp check early, before anything runs
  set_source_files_properties(render_sink.cpp plot_cmd.cpp PROPERTIES HEADER_FILE_ONLY ON)
  target_sources(qs_app PRIVATE no_gl.cpp)
endif()
target_link_libraries(qs_app PUBLIC qs_sim qs_render qs_flags CLI11::CLI11 tomlplusplus::tomlplusplus ZLIB::ZLIB ${HDF5_C_LIBRARIES})
target_include_directories(qs_app SYSTEM PUBLIC ${HDF5_C_INCLUDE_DIRS})
target_compile_definitions(qs_app PUBLIC ${HDF5_C_DEFINITIONS} QS_VERSION="${PROJECT_VERSION}")
add_executable(quicksand main.cpp)
target_link_libraries(quicksand PRIVATE qs_app)

# `cmake --install build` (default prefix /usr/local): the binary in <prefix>/bin, the bundled
# files (assets/, examples/) in <prefix>/share/quicksand, where render/bundled.h finds them
install(TARGETS quicksand RUNTIME DESTINATION bin)
install(DIRECTORY ${CMAKE_SOURCE_DIR}/assets ${CMAKE_SOURCE_DIR}/examples DESTINATION share/quicksand)
