find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(qs_tests test_collision.cpp test_contact_pp.cpp test_pinned.cpp test_conservation.cpp test_stability.cpp test_validation.cpp test_neighbours.cpp test_regime.cpp test_h5md.cpp test_experiment.cpp test_cli_run.cpp test_imgdiff.cpp test_gl_context.cpp test_frame_renderer.cpp test_frame_scene.cpp test_plot.cpp test_model.cpp test_model_cli.cpp test_sweep.cpp test_figures.cpp test_lammps_engine.cpp test_threads.cpp test_faults.cpp thread_override.cpp test_cli_grammar.cpp test_extremes.cpp test_trade.cpp test_bed_file.cpp test_frame_movie.cpp)
if(NOT QS_WITH_GL)
  # a build without GL has no contexts, frame renderer or plots to test (the CLI tests check that
  # pictures are refused there and that everything else works)
  set_source_files_properties(test_gl_context.cpp test_frame_renderer.cpp test_frame_scene.cpp test_plot.cpp PROPERTIES HEADER_FILE_ONLY ON)
endif()
target_include_directories(qs_tests PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(qs_tests PRIVATE qs_app qs_render qs_sim GTest::gtest_main)
# OpenMP threads wait passively (as the quicksand binary sets for itself, app/main.cpp): spinning
# threads take the CPU from the other tests and helpers sharing the cores. The default bed cache
# (app/paths.h) goes into the build folder, not the user's ~/.cache.
gtest_discover_tests(qs_tests DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT
                     "OMP_WAIT_POLICY=passive;XDG_CACHE_HOME=${CMAKE_BINARY_DIR}/test-cache")
# The verification groups again with every World on 3 threads and a grain of one particle
# (tests/thread_override.cpp): the physics, the pinned hash and the determinism checks hold at
# another thread count, through the threaded kernels (issue: bitwise independent of threads).
gtest_discover_tests(qs_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "threads3/"
  TEST_FILTER "Restitution*:Duration.*:Moduli.*:Static.*:Energy.*:Friction.*:Rolling.*:ObliqueImpact.*:SphereOnSphere.*:Stability.*:ExperimentRules.*:Determinism.*:Pinned.*:Neighbours.*:Experiment.*:StateHash.*:Bed.*"
  PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=passive;QS_TEST_THREADS=3;XDG_CACHE_HOME=${CMAKE_BINARY_DIR}/test-cache")
target_compile_definitions(qs_tests PRIVATE QS_BINARY="$<TARGET_FILE:quicksand>" QS_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                            QS_BUILD_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(qs_tests quicksand)

# The code follows .clang-format (checked when clang-format is installed; setup.sh installs it).
find_program(CLANG_FORMAT NAMES clang-format clang-format-14)
if(CLANG_FORMAT)
  file(GLOB_RECURSE QS_SOURCES CONFIGURE_DEPENDS
       ${CMAKE_SOURCE_DIR}/sim/*.h ${CMAKE_SOURCE_DIR}/sim/*.cpp ${CMAKE_SOURCE_DIR}/app/*.h ${CMAKE_SOURCE_DIR}/app/*.cpp
       ${CMAKE_SOURCE_DIR}/render/*.h ${CMAKE_SOURCE_DIR}/render/*.cpp ${CMAKE_SOURCE_DIR}/tests/*.h
       ${CMAKE_SOURCE_DIR}/tests/*.cpp)
  add_test(NAME format COMMAND ${CLANG_FORMAT} --dry-run --Werror ${QS_SOURCES})
endif()

# Whole run files bitwise the same at 1, 2 and 3 threads (tests/threads; needs h5py, skipped without)
find_program(QS_H5_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
add_test(NAME Threads.RunFilesAreBitwiseTheSameForOneTwoAndThreeThreads
         COMMAND ${CMAKE_SOURCE_DIR}/tests/threads/run_h5_threads.sh $<TARGET_FILE:quicksand> ${QS_H5_PYTHON})
set_tests_properties(Threads.RunFilesAreBitwiseTheSameForOneTwoAndThreeThreads PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)

# A sweep through a real SLURM on localhost (tests/slurm; skipped when slurm-wlm is not installed)
add_test(NAME SlurmSweep.FourCasesEqualTheLocalSweep COMMAND ${CMAKE_SOURCE_DIR}/tests/slurm/test_slurm_sweep.sh $<TARGET_FILE:quicksand>)
set_tests_properties(SlurmSweep.FourCasesEqualTheLocalSweep PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 RUN_SERIAL TRUE)

# Interoperability with the real clients (docs/interop.md, "Clients"): one short run of
# tests/interop/splash.toml (grains splash above the bed), then one test per client on its files.
# A client test fails when the client is installed and the file is wrong, and is skipped (exit 77)
# with a message only when the client is absent (`./setup.sh --clients` installs them all).
if(QS_WITH_GL)
  find_program(QS_DEBIAN_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)  # Debian's: h5py, MDAnalysis
  if(NOT QS_DEBIAN_PYTHON)
    set(QS_DEBIAN_PYTHON python3)
  endif()
  set(QS_INTEROP ${CMAKE_BINARY_DIR}/interop)
  add_test(NAME Interop.Run
           COMMAND sh -c "rm -rf '${QS_INTEROP}/run' && '$<TARGET_FILE:quicksand>' run '${CMAKE_SOURCE_DIR}/tests/interop/splash.toml' -q -o '${QS_INTEROP}/run' --set settle.cache='${QS_INTEROP}/beds'")
  set_tests_properties(Interop.Run PROPERTIES FIXTURES_SETUP interop_run TIMEOUT 300)
  foreach(client box paraview mdanalysis lammps ffmpeg)
    set(name ${client})
    if(client STREQUAL "box")
      set(name Box)
    elseif(client STREQUAL "paraview")
      set(name ParaView)
    elseif(client STREQUAL "mdanalysis")
      set(name MDAnalysis)
    elseif(client STREQUAL "lammps")
      set(name LAMMPS)
    endif()
    add_test(NAME Interop.${name}
             COMMAND ${QS_DEBIAN_PYTHON} ${CMAKE_SOURCE_DIR}/tests/interop/interop.py ${client} ${QS_INTEROP}/run
                     $<TARGET_FILE:quicksand> ${QS_INTEROP}/work-${client})
    set_tests_properties(Interop.${name} PROPERTIES FIXTURES_REQUIRED interop_run SKIP_RETURN_CODE 77 TIMEOUT 300)
  endforeach()
  # Debian's pvbatch renders through Xvfb, whose window creation failed three times in a row
  # (vtkXOpenGLRenderWindow::CreateAWindow, SIGABRT) with two other tests running on the 2 cores
  # (2026-12-25), and passed alone: it runs with nothing beside it
  set_tests_properties(Interop.ParaView PROPERTIES RUN_SERIAL TRUE)
endif()
