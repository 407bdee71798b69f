# sim: the physics. No OpenGL, no files on disk.
add_library(qs_sim STATIC
  core.cpp
  material.cpp
  ranges.cpp
  restitution.cpp
  world.cpp
  world_setup.cpp
  neighbours.cpp
  contacts.cpp
  forces.cpp
  diagnostics.cpp
  bed.cpp
  regime.cpp
  model/penetration.cpp
  model/fit.cpp
)
# OpenMP (GCC's libgomp, part of the compiler): the stepping threads. The loops are split so that
# every sum keeps the one-thread order (sim/forces.h): results do not depend on the thread count.
find_package(OpenMP REQUIRED COMPONENTS CXX)
# Eigen (header-only, libeigen3-dev): the fits' linear algebra (sim/model/fit.cpp)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
target_link_libraries(qs_sim PUBLIC qs_flags OpenMP::OpenMP_CXX PRIVATE Eigen3::Eigen)
