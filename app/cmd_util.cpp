// What the commands share: the version text, the peak memory, and the scene a command runs
// (file or built-in, --set, --gl, --threads) with its TOML form.
#include "app/cmd_util.h"

#include <fstream>
#include <sstream>

#include "app/commands.h"
#include "app/faults.h"
#include "app/scene.h"
#include "render/gl_build.h"

namespace qs {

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

Scene resolve_scene(const RunOptions& o, std::string& source, std::string& text) {
  Scene s;
  if (o.scene.empty()) {
    s = quick_scene();
    source = "built-in quick scene";
  } else {
    text = read_scene_file(o.scene);  // not a folder, device, empty or oversize file
    s = parse_scene(text, o.scene);
    source = o.scene;
  }
  for (const std::string& a : o.sets) apply_setting(s, a);
  if (!o.gl.empty()) apply_setting(s, "render.gl=" + o.gl);
  if (o.threads >= 0) apply_setting(s, "run.threads=" + std::to_string(o.threads));
  validate_scene(s, source);
  return s;
}

// The scene as TOML: every key given in the file or with --set (so re-reading it gives the same
// scene), for the output folder and for --resume.
std::string scene_toml(const Scene& s) {
  std::string out = "# resolved by quicksand: every key that was set explicitly\n";
  for (const SceneKey& k : scene_keys()) {
    if (!s.explicitly_set.count(k.key)) continue;
    const std::string v = k.get(s);
    out += k.key + " = " + (k.type == SceneKey::text ? "\"" + v + "\"" : v) + "\n";
  }
  if (!s.explicitly_set.count("name")) out += "name = \"" + s.name + "\"\n";
  return out;
}

}  // namespace qs
