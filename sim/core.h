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
#include <cstdint>
#include <stdexcept>
#include <string>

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
