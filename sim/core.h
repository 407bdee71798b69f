#pragma once
// quicksand/sim core vocabulary.
//
// Design note: the simulator is templated on the spatial dimension D and the floating-point
// type T (2 and double by default). A quasi-2D particle has D = 2 translational degrees of
// freedom and rot_dof<2> = 1 rotational one (about the plane's normal), with the mass and
// moment of inertia of a sphere. Errors are exceptions of two kinds: ParameterError for input
// that is refused before anything runs, NumericalFailure for a run that went wrong, naming the
// particle, the step and the likely cause.

#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

namespace qs {

inline constexpr int kDefaultDim = 2;
using DefaultReal = double;

/// A point or vector in D dimensions, SI units (set-up and output; the state is of type T).
template <int D>
using VecD = std::array<double, D>;

/// Number of rotational degrees of freedom of a particle in D dimensions.
template <int D>
inline constexpr int rot_dof = D == 2 ? 1 : 3;

/// Refused input: names the parameter and what is allowed.
struct ParameterError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// FNV-1a, 64 bit (Fowler, Noll, Vo): h updated with n bytes. The one hash of the project: the
/// state hash (sim/state_hash.h), the bed cache's keys (app/bed_prep.cpp) and the bed file's
/// content hash (app/lammps_data.cpp).
inline void fnv1a(std::uint64_t& h, const void* data, std::size_t n) {
  const auto* b = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) {
    h ^= b[i];
    h *= 1099511628211ull;  // the FNV prime 2^40 + 2^8 + 0xb3
  }
}
/// The offset basis the project's hashes start from. It is 1469598103934665603, one digit short of
/// FNV's published 14695981039346656037: kept, since the pinned state hashes and the keys of
/// cached beds were made with it (the hash is as good; only its values differ from other tools').
inline constexpr std::uint64_t kFnv1aStart = 1469598103934665603ull;
/// FNV-1a of a text, from kFnv1aStart (or `h`).
inline std::uint64_t fnv1a(std::string_view text, std::uint64_t h = kFnv1aStart) {
  fnv1a(h, text.data(), text.size());
  return h;
}

/// A number for messages, `digits` significant digits ("%g" style).
std::string format_number(double v, int digits = 4);

/// The shortest text that reads back as the same double (std::to_chars): for values kept in text
/// (scene keys, /parameters, sweep values, exported decks) without losing a bit.
std::string exact_number(double v);

/// Levenshtein distance between two words, for "did you mean" (scene keys, commands).
std::size_t edit_distance(const std::string& a, const std::string& b);

/// Throws ParameterError "KEY = VALUE is out of range; allowed: ALLOWED", the one wording every
/// range check uses.
[[noreturn]] void refuse_range(const std::string& key, double value, const std::string& allowed);

/// A run that went numerically wrong (non-finite value, excessive overlap, energy growth).
struct NumericalFailure : std::runtime_error {
  NumericalFailure(const std::string& what, std::int64_t step_, std::int64_t particle_id_, std::string kind_)
      : std::runtime_error(what), step(step_), particle_id(particle_id_), kind(std::move(kind_)) {}
  std::int64_t step;         // step at which it was detected
  std::int64_t particle_id;  // persistent id of the offending particle (-1 if none)
  std::string kind;          // "non-finite", "overlap", "energy-growth"
};

}  // namespace qs
