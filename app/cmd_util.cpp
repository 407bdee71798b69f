// What the commands share: the version text, the peak memory, and the scene a command runs
// (file or built-in, --set, --gl, --threads) with its TOML form.
#include "app/cmd_util.h"

#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "app/commands.h"
#include "app/faults.h"
#include "app/paths.h"
#include "app/scene.h"
#include "render/gl_build.h"
#include "sim/core.h"

namespace qs {

double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::int64_t peak_rss_bytes() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) {
      std::istringstream ls(line.substr(6));
      std::int64_t kb = 0;
      ls >> kb;
      return kb * 1024;
    }
  return 0;
}

std::string version_text() { return std::string("quicksand ") + kVersion + " (" + gl_build_summary() + ")"; }

Scene resolve_scene(const RunOptions& o, std::string& source, std::string& text, bool quasi2d) {
  namespace fs = std::filesystem;
  Scene s;
  if (o.scene.empty()) {
    s = quick_scene();
    source = "built-in quick scene";
  } else {
    text = read_scene_file(o.scene);  // not a folder, device, empty or oversize file
    s = parse_scene(text, o.scene);
    resolve_scene_file_paths(s, o.scene);  // settle.cache against the file's folder; the name from the file's
    source = o.scene;
  }
  if (!o.preset.empty()) apply_setting(s, "preset=" + o.preset);  // explicit keys still win over it
  for (const std::string& a : o.sets) apply_setting(s, a);
  if (fs::path(s.settle_cache).is_relative())  // --set settle.cache=DIR: the working directory's
    s.settle_cache = fs::absolute(s.settle_cache).lexically_normal().string();
  if (!o.gl.empty()) apply_setting(s, "render.gl=" + o.gl);
  if (!o.color_by.empty()) apply_setting(s, "render.color_by=" + o.color_by);
  if (!o.camera.empty()) apply_setting(s, "render.camera=" + o.camera);
  if (o.threads >= 0) apply_setting(s, "run.threads=" + std::to_string(o.threads));
  validate_scene(s, source);
  if (quasi2d && s.bed_dimension == 3)
    throw ParameterError(source +
                         ": bed.dimension = 3: quicksand steps quasi-2D beds only; a 3D bed is prepared and run "
                         "by LAMMPS: quicksand export-scene " +
                         (o.scene.empty() ? std::string("SCENE") : o.scene) + " --format lammps -o DIR");
  return s;
}

// The scene as TOML: every key given in the file or with --set (so re-reading it gives the same
// scene), for the output folder and for --resume.
std::string scene_toml(const Scene& s) {
  std::string out = "# resolved by quicksand: every key that was set explicitly (and a built-in scene's own values)\n";
  // a built-in scene's own value, unless a given key takes its place (the bed density beside
  // psi; a bed file beside the bed's own keys)
  auto base = [&](const std::string& key) {
    if (!s.base_set.count(key)) return false;
    if (key == "intruder.psi") return !s.explicitly_set.count("bed.material.rho");
    if (key.rfind("bed.", 0) == 0) return !s.explicitly_set.count("bed.file");
    return true;
  };
  for (const SceneKey& k : scene_keys()) {
    if (!s.explicitly_set.count(k.key) && !base(k.key)) continue;
    const std::string v = k.get(s);
    out += k.key + " = " + (k.type == SceneKey::text ? "\"" + v + "\"" : v) + "\n";
  }
  if (!s.explicitly_set.count("name")) out += "name = \"" + s.name + "\"\n";
  return out;
}

std::string run_file_of(const std::string& path) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(path)) return path;
  const std::string f = (fs::path(path) / "run.h5").string();
  if (!fs::exists(f)) throw ParameterError(path + ": no run.h5 in this folder (not a quicksand output folder?)");
  return f;
}

int replacing(bool overwrite, const std::vector<std::string>& paths, const std::function<int()>& write) {
  namespace fs = std::filesystem;
  if (!overwrite) return write();
  std::vector<std::pair<fs::path, fs::path>> aside;  // (path, where it waits)
  auto put_back = [&] {
    for (const auto& [p, a] : aside) {
      std::error_code ec;
      fs::remove(p, ec);
      fs::rename(a, p, ec);
    }
  };
  try {
    for (const std::string& p : paths) {
      if (!fs::exists(p)) continue;
      if (fs::is_directory(p)) throw ParameterError(p + " is a folder; --overwrite replaces files only");
      const fs::path a = p + ".replaced~";
      fs::rename(p, a);
      aside.emplace_back(p, a);
    }
    const int rc = write();
    for (const auto& [p, a] : aside) fs::remove(a);
    return rc;
  } catch (...) {
    put_back();
    throw;
  }
}

void prepare_output(const std::string& path, bool overwrite) {
  namespace fs = std::filesystem;
  if (fs::exists(path) && !overwrite)
    throw ParameterError("output file " + path + " exists; refusing to overwrite it (pass --overwrite)");
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty()) fs::create_directories(parent);
}

void check_plot(bool plot) {
  if (plot && !kWithGl) no_gl("pass --no-plot for the numbers alone, or rebuild with GL");
}

}  // namespace qs
