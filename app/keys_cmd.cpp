// `quicksand keys`: every scene key with its value in a scene.
#include <cstdio>

#include "app/commands.h"
#include "app/scene.h"

namespace qs {

int cmd_keys(const RunOptions& o) {
  Scene d;
  if (o.scene.empty() && o.sets.empty()) {
    d = quick_scene();
    std::printf(
        "# the built-in quick scene (`quicksand run` without a scene file); `quicksand keys FILE` prints a "
        "scene's values; keys a file leaves out take the paper's defaults\n");
  } else {
    std::string source, text;
    d = resolve_scene(o, source, text);
    std::printf("# the values of %s\n", source.c_str());
  }
  for (const SceneKey& k : scene_keys())
    std::printf("%-34s = %-14s %s\n", k.key.c_str(), k.get(d).c_str(), k.help.c_str());
  return 0;
}

}  // namespace qs
