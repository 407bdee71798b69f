#pragma once
// Diagnostics of a state: energies, contact counts, the worst overlap.
//
// Design note: these read the particles and the contact list and never change them; each goes
// over the touching contacts with ContactList::for_each_touching, the one touch test. The checks
// that stop a run (overlap, non-finite values, energy growth) are World members in
// diagnostics.cpp and use these; they run on one thread, in a fixed order.

#include <cstdint>
#include <vector>

#include "sim/contact_laws.h"
#include "sim/contacts.h"
#include "sim/particles.h"

namespace qs {

/// Energies in J. `tangential` is the energy in the tangential springs: with the slip
/// rule (the spring alone is truncated to the Coulomb cap when the contact slides) it is not a true
/// potential energy, so the energy-growth check leaves it out (conserved()).
struct EnergyReport {
  double kinetic = 0, rotational = 0, gravitational = 0, elastic = 0, tangential = 0;
  double conserved() const { return kinetic + rotational + gravitational + elastic; }
  double total() const { return conserved() + tangential; }
};

/// Energies of the state; gravitational energy measured from the height pe_zero, m.
template <class T>
EnergyReport energy_of(const Particles<2, T>& p, const ContactList<2, T>& cl, const std::vector<Wall<2>>& walls,
                       const PairCoeffs<T>* coeffs, int nmat, NormalLaw law, const VecD<2>& gravity, double pe_zero);

/// The largest overlap relative to the smaller radius among those beyond `limit`, scanned in
/// for_each_touching order (i, j: slots; j = wall index when wall).
template <class T>
struct WorstOverlap {
  bool found = false;
  std::size_t i = 0, j = 0;
  bool wall = false;
  T ratio = 0;
};
template <class T>
WorstOverlap<T> worst_overlap(const Particles<2, T>& p, const ContactList<2, T>& cl, const std::vector<Wall<2>>& walls,
                              T limit);

}  // namespace qs
