#include "app/paths.h"

#include <pwd.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>

#include "app/scene.h"

namespace qs {

std::string default_bed_cache() {
  namespace fs = std::filesystem;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && fs::path(x).is_absolute())
    return (fs::path(x) / "quicksand" / "beds").string();
  std::string home;
  if (const char* h = std::getenv("HOME"); h && *h) home = h;
  if (home.empty())
    if (const passwd* pw = getpwuid(getuid()); pw && pw->pw_dir) home = pw->pw_dir;
  if (home.empty()) return "beds";
  return (fs::path(home) / ".cache" / "quicksand" / "beds").string();
}

void resolve_scene_file_paths(Scene& s, const std::string& scene_file) {
  namespace fs = std::filesystem;
  if (s.explicitly_set.count("settle.cache") && fs::path(s.settle_cache).is_relative())
    s.settle_cache = (fs::absolute(fs::path(scene_file)).parent_path() / s.settle_cache).lexically_normal().string();
  if (!s.explicitly_set.count("name")) s.name = fs::path(scene_file).stem().string();
}

}  // namespace qs
