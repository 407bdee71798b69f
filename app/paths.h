#pragma once
// Where quicksand keeps what outlives a run, independent of the working directory.
//
// The bed cache: settle.cache, by default the per-user cache folder (XDG base directories):
// $XDG_CACHE_HOME/quicksand/beds when XDG_CACHE_HOME is an absolute path, else
// $HOME/.cache/quicksand/beds. A relative settle.cache is taken against the folder of the scene
// file that sets it (so a scene means the same from any working directory); given with --set it is
// taken against the working directory, as every other path on the command line.

#include <string>

namespace qs {

struct Scene;

/// The default settle.cache (see above); "beds" (relative) only when no home folder is known.
std::string default_bed_cache();

/// A scene read from `scene_file`: a relative settle.cache made absolute against the file's folder,
/// and, when the file sets no name, the name the file's own (its name without the extension).
void resolve_scene_file_paths(Scene& s, const std::string& scene_file);

}  // namespace qs
