#pragma once
// The tiny scene and the temporary folders of the app-level tests (test_experiment.cpp,
// test_bed_file.cpp), written once.
#include <unistd.h>

#include <filesystem>
#include <string>

#include "app/scene.h"

namespace qs::test {

/// A fresh, empty folder <tmp>/qs-<prefix>-<name>-<pid>.
inline std::filesystem::path temp_dir(const std::string& prefix, const std::string& name) {
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() / ("qs-" + prefix + "-" + name + "-" + std::to_string(getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

/// A small, quick scene: 150 particles in a 4 cm box, a zeta = 2 intruder; bed and walls 10x
/// softer than the paper's (a 3x larger step), which the mechanism tests do not depend on; beds
/// cached in `cache`, 0.02 s after release.
inline Scene tiny_scene(const std::filesystem::path& cache, double psi = 100) {
  Scene s;
  s.name = "tiny";
  s.bed_count = 150;
  s.bed_width = 0.04;
  s.bed_material.E = s.wall_material.E = 3.37e8;
  s.intruder_psi = psi;
  s.settle_speed = 1e-3;
  s.settle_max_time = 1.0;
  s.settle_cache = cache.string();
  s.run_max_time = 0.02;
  return s;
}

}  // namespace qs::test
