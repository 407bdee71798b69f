cmake_minimum_required(VERSION 3.22)
project(quicksand VERSION 0.2.0 LANGUAGES C CXX)

# Options, namespaced and documented.
option(QS_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(QS_BUILD_TESTS "Build the test suite" ON)
option(QS_NATIVE "Tune for this CPU (-march=native); changes results across machines" OFF)
option(QS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer (CI runs a test subset so)" OFF)
option(QS_FUZZ "Build the libFuzzer targets in tests/fuzz (needs clang: CXX=clang++ CC=clang)" OFF)
option(QS_WITH_GL "Build the pictures (frames, plots; needs the OpenGL headers). OFF: a data-only build, no GL at all"
       ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# Reproducibility: no -ffast-math, and no FMA contraction (it changes rounding between builds).
add_library(qs_flags INTERFACE)
target_compile_options(qs_flags INTERFACE -Wall -Wextra -Wpedantic -ffp-contract=off
                       $<$<BOOL:${QS_WERROR}>:-Werror>
                       $<$<BOOL:${QS_NATIVE}>:-march=native>)
target_include_directories(qs_flags INTERFACE ${CMAKE_SOURCE_DIR})

if(QS_SANITIZE OR QS_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(QS_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "QS_FUZZ needs clang (libFuzzer): configure with CXX=clang++ CC=clang")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Threads REQUIRED)

add_subdirectory(sim)
add_subdirectory(render)
add_subdirectory(app)

if(QS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(QS_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
