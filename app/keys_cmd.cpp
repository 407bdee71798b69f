// `quicksand keys [SCENE]`: every scene key with its value in a scene, grouped by TOML table and
// wrapped to the terminal (COLUMNS, else the terminal's width, else 80 columns). Keys the scene
// (the file or --set) set are marked with '*'; a key whose default lies outside its stated range
// because it is not used unless given (intruder.diameter = 0: zeta d_p; time.dt = 0: the rule's
// step) is shown as "unset"; bed.material.rho, when not given, as resolved from intruder.psi.
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "app/commands.h"
#include "app/scene.h"

namespace qs {

namespace {

int terminal_columns() {
  if (const char* c = std::getenv("COLUMNS"); c && *c) {
    char* end = nullptr;
    const long n = std::strtol(c, &end, 10);
    if (*end == '\0' && n >= 20 && n <= 1000) return static_cast<int>(n);
  }
  winsize ws{};
  if (isatty(STDOUT_FILENO) && ioctl(STDOUT_FILENO, TIOCGWINSZ, &ws) == 0 && ws.ws_col >= 20) return ws.ws_col;
  return 80;
}

// `text` broken at spaces into lines of at most `width` characters (a longer word stands alone)
std::vector<std::string> wrap(const std::string& text, std::size_t width) {
  std::vector<std::string> lines;
  std::string line;
  std::size_t i = 0;
  while (i < text.size()) {
    const std::size_t j = std::min(text.find(' ', i), text.size());
    const std::string word = text.substr(i, j - i);
    if (!line.empty() && line.size() + 1 + word.size() > width) {
      lines.push_back(line);
      line.clear();
    }
    line += (line.empty() ? "" : " ") + word;
    i = j + 1;
  }
  if (!line.empty() || lines.empty()) lines.push_back(line);
  return lines;
}

// "bed.material.E" -> table "bed.material", leaf "E"; "seed" -> table "", leaf "seed"
std::pair<std::string, std::string> split_key(const std::string& key) {
  const auto dot = key.rfind('.');
  if (dot == std::string::npos) return {"", key};
  return {key.substr(0, dot), key.substr(dot + 1)};
}

}  // namespace

int cmd_keys(const RunOptions& o) {
  Scene d;
  std::string title;
  if (o.scene.empty() && o.sets.empty()) {
    d = quick_scene();
    title =
        "the built-in quick scene (`quicksand run` without a scene file); `quicksand keys FILE` prints a scene's "
        "values; keys a file leaves out take the paper's defaults";
  } else {
    std::string source, text;
    d = resolve_scene(o, source, text, false);
    title = "the values of " + source + "; * = set by it (the file or --set), the rest are defaults";
  }
  const int columns = terminal_columns();
  for (const std::string& l : wrap(title, static_cast<std::size_t>(columns - 2))) std::printf("# %s\n", l.c_str());
  std::size_t leaf_w = 0;
  std::vector<std::string> values;
  for (const SceneKey& k : scene_keys()) {
    leaf_w = std::max(leaf_w, split_key(k.key).second.size());
    std::string v = k.shown(d);  // "unset" for an unset key (intruder.diameter, time.dt)
    if (k.key == "bed.material.rho" && !d.explicitly_set.count(k.key)) {  // resolved: rho_i / psi
      char b[32];
      std::snprintf(b, sizeof b, "%.6g", d.bed_density());
      v = b;
    }
    values.push_back(v);
  }
  std::size_t value_w = 0;
  for (const std::string& v : values) value_w = std::max(value_w, std::min<std::size_t>(v.size(), 12));
  // "  * leaf = value  help": the help wraps under itself, or under the key when there is no room
  const std::size_t indent = 4 + leaf_w + 3 + value_w + 2;
  const bool room = static_cast<int>(indent) + 30 <= columns;
  const std::size_t help_w = room ? columns - indent : std::max(20, columns - 6);
  std::string table = "\x01";
  std::size_t i = 0;
  for (const SceneKey& k : scene_keys()) {
    const auto [t, leaf] = split_key(k.key);
    if (t != table) {
      table = t;
      std::printf("\n%s\n", t.empty() ? "# top level" : ("[" + t + "]").c_str());
    }
    const std::string mark = d.explicitly_set.count(k.key) ? "* " : "  ";
    const std::string& v = values[i++];
    char head[256];
    std::snprintf(head, sizeof head, "  %s%-*s = %-*s  ", mark.c_str(), static_cast<int>(leaf_w), leaf.c_str(),
                  static_cast<int>(value_w), v.c_str());
    const auto lines = wrap(k.help, help_w);
    if (room && std::string(head).size() == indent) {
      std::printf("%s%s\n", head, lines[0].c_str());
      for (std::size_t l = 1; l < lines.size(); ++l)
        std::printf("%*s%s\n", static_cast<int>(indent), "", lines[l].c_str());
    } else {  // a long value, or a narrow terminal: the help on its own lines
      std::printf("%s\n", std::string(head).substr(0, std::string(head).find_last_not_of(' ') + 1).c_str());
      for (const std::string& l : lines) std::printf("      %s\n", l.c_str());
    }
  }
  return 0;
}

}  // namespace qs
