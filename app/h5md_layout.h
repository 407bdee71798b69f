#pragma once
// The H5MD layout of run.h5: every group, dataset and attribute name, defined once here and used
// by the writer (app/h5md_writer.cpp), the reader (app/h5md_reader.cpp), the XDMF sidecar
// (app/xdmf.cpp) and the MDAnalysis export (app/export_mda.cpp); and the functions that create,
// check and read the layout. app/h5md.h documents the layout; docs/h5md.md describes it for users.
//
// Design note: names are the leaves (H5MD 1.1's own vocabulary first, then quicksand's); the
// run file's paths are joined from them below, so a name appears in exactly one place.

#include <hdf5.h>

#include <initializer_list>
#include <set>
#include <string>
#include <vector>

#include "app/h5md.h"

namespace qs::layout {

// H5MD 1.1 names (https://www.nongnu.org/h5md/h5md.html), also used by the MDAnalysis export
inline constexpr const char* kH5md = "h5md";
inline constexpr const char* kAuthor = "author";
inline constexpr const char* kCreator = "creator";
inline constexpr const char* kModules = "modules";
inline constexpr const char* kUnits = "units";
inline constexpr const char* kParticles = "particles";
inline constexpr const char* kObservables = "observables";
inline constexpr const char* kBox = "box";
inline constexpr const char* kEdges = "edges";
inline constexpr const char* kPosition = "position";
inline constexpr const char* kVelocity = "velocity";
inline constexpr const char* kId = "id";
inline constexpr const char* kSpecies = "species";
inline constexpr const char* kStep = "step";  // the members of a time-dependent element
inline constexpr const char* kTime = "time";
inline constexpr const char* kValue = "value";
namespace attr {
inline constexpr const char* kVersion = "version";
inline constexpr const char* kName = "name";
inline constexpr const char* kSystem = "system";
inline constexpr const char* kDimension = "dimension";
inline constexpr const char* kBoundary = "boundary";
inline constexpr const char* kUnit = "unit";
}  // namespace attr

// quicksand's names
inline constexpr const char* kAll = "all";  // the particle group
inline constexpr const char* kAngularVelocity = "angular_velocity";
inline constexpr const char* kRadius = "radius";
inline constexpr const char* kIntruder = "intruder";
inline constexpr const char* kDepth = "depth";
inline constexpr const char* kAcceleration = "acceleration";
inline constexpr const char* kForce = "force";
inline constexpr const char* kContacts = "contacts";  // the intruder's contact count and the contact table
inline constexpr const char* kWalls = "walls";
inline constexpr const char* kCoordination = "coordination_number";
inline constexpr const char* kOffset = "offset";
inline constexpr const char* kCount = "count";
inline constexpr const char* kPair = "pair";
inline constexpr const char* kWall = "wall";
inline constexpr const char* kFn = "fn";
inline constexpr const char* kFt = "ft";
inline constexpr const char* kDelta = "delta";
inline constexpr const char* kParameters = "parameters";
inline constexpr const char* kSceneText = "scene_text";
inline constexpr const char* kMaterialNames = "material_names";
inline constexpr const char* kWallNames = "wall_names";
inline constexpr const char* kQuicksand = "quicksand";
inline constexpr const char* kCommitted = "committed";
inline constexpr const char* kResult = "result";
namespace attr {
inline constexpr const char* kDescription = "description";
inline constexpr const char* kFormatVersion = "format_version";
inline constexpr const char* kInitialBox = "initial_box";
// /parameters attributes of RunMeta's own fields (scene keys must differ: reserved_parameter_names)
inline constexpr const char* kCodeVersion = "code_version";
inline constexpr const char* kSeed = "seed";
inline constexpr const char* kIntruderId = "intruder_id";
inline constexpr const char* kZSurface = "z_surface";
inline constexpr const char* kDt = "dt";
inline constexpr const char* kWriteContacts = "write_contacts";
inline constexpr const char* kWriteVelocities = "write_velocities";
}  // namespace attr

inline constexpr int kFormatVersion = 2;                  // /quicksand format_version
inline constexpr const char* kCreatorName = "quicksand";  // /h5md/creator name: what the reader requires
inline constexpr const char* kAuthorName = "quicksand user";

/// "/a/b/c" from {"a", "b", "c"} (absolute), or "a/b" from {"a", "b"} with absolute = false.
std::string join(std::initializer_list<std::string> parts, bool absolute = true);

// The run file's paths
namespace path {
inline const std::string h5md = join({kH5md});
inline const std::string all = join({kParticles, kAll});
inline const std::string box = join({kParticles, kAll, kBox});
inline const std::string box_edges = join({kParticles, kAll, kBox, kEdges});             // element
inline const std::string position = join({kParticles, kAll, kPosition});                 // element
inline const std::string velocity = join({kParticles, kAll, kVelocity});                 // element
inline const std::string angular_velocity = join({kParticles, kAll, kAngularVelocity});  // element
inline const std::string id = join({kParticles, kAll, kId});
inline const std::string species = join({kParticles, kAll, kSpecies});
inline const std::string radius = join({kParticles, kAll, kRadius});
inline const std::string observables = join({kObservables});
inline const std::string intruder = join({kObservables, kIntruder});
inline const std::string walls = join({kObservables, kWalls});
inline const std::string coordination = join({kObservables, kCoordination});  // element
inline const std::string contacts = join({kContacts});
inline const std::string contact_offset = join({kContacts, kOffset});  // element
inline const std::string contact_count = join({kContacts, kCount});    // element
inline const std::string contact_pair = join({kContacts, kPair});
inline const std::string contact_wall = join({kContacts, kWall});
inline const std::string contact_fn = join({kContacts, kFn});
inline const std::string contact_ft = join({kContacts, kFt});
inline const std::string contact_delta = join({kContacts, kDelta});
inline const std::string parameters = join({kParameters});
inline const std::string scene_text = join({kParameters, kSceneText});
inline const std::string material_names = join({kParameters, kMaterialNames});
inline const std::string wall_names = join({kParameters, kWallNames});
inline const std::string quicksand = join({kQuicksand});
inline const std::string committed = join({kQuicksand, kCommitted});
inline const std::string result = join({kResult});
/// The intruder observables' elements, in the order the file lists them.
inline const std::vector<std::string> intruder_elements{kDepth, kVelocity, kAcceleration, kForce, kContacts};
inline std::string intruder_element(const char* name) { return join({kObservables, kIntruder, name}); }
inline std::string wall_force(const std::string& wall) { return join({kObservables, kWalls, wall, kForce}); }
/// The members of an element.
inline std::string value(const std::string& element) { return element + "/" + kValue; }
inline std::string step(const std::string& element) { return element + "/" + kStep; }
inline std::string time(const std::string& element) { return element + "/" + kTime; }
// The clocks: every frame element shares position's step/time, every sample element depth's.
inline const std::string frame_step = step(position);
inline const std::string frame_time = time(position);
inline const std::string sample_step = step(intruder_element(kDepth));
inline const std::string sample_time = time(intruder_element(kDepth));
}  // namespace path

/// Reserved attribute names of /parameters (scene keys must differ).
const std::set<std::string>& reserved_parameter_names();

enum class Clock { frame, sample, contact };

/// One extendible dataset: rows along the first (unlimited) axis, each of shape `row`.
struct SeriesSpec {
  std::string path;
  hid_t file_type;
  hid_t mem_type;
  std::vector<hsize_t> row;
  hsize_t chunk_rows;
  const char* unit;  // nullptr: none
  Clock clock;
};

/// Every value dataset of the file (the step/time clocks are listed first), derived from the metadata.
std::vector<SeriesSpec> series_layout(const RunMeta& m);

/// Refuses (ParameterError naming `path`) metadata the layout cannot hold.
void validate_meta(const std::string& path, const RunMeta& m);
/// Creates every group, dataset and attribute of the layout (before SWMR starts).
void create_layout(hid_t file, const RunMeta& m);

/// Which required object is missing, or "" if the file looks like quicksand output.
std::string missing_object(hid_t file);
RunMeta read_meta(hid_t file);
/// Every dataset's shape and type class against the metadata (N from /particles/all/id), before
/// anything is read: a mismatch names the dataset and both shapes; "" if all match.
std::string shape_mismatch(hid_t file, const RunMeta& m);
/// Committed counts, limited by what the datasets hold.
H5mdCounts read_counts(hid_t file, const RunMeta& m, bool refresh);

}  // namespace qs::layout
