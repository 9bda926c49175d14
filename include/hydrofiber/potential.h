/**
 * @file potential.h
 * @brief Composable potentials acting on the beads of a system.
 *
 * A system holds an ordered list of potentials; forces and energies add up.
 * Bond and bending potentials act within every fiber of the system (bond n
 * joins beads n and n+1 of the same fiber); external forces act on every bead.
 * A potential whose stiffness is zero is kept in the list but never evaluated.
 */
#ifndef HYDROFIBER_POTENTIAL_H
#define HYDROFIBER_POTENTIAL_H

#include <stddef.h>
#include "hydrofiber/common.h"
#include "hydrofiber/system.h"

#ifdef __cplusplus
extern "C" {
#endif

/**
 * @brief Add finite-extensible stretching to every bond (docs/model.md §2):
 *   U = -(1/2) k delta^2 sum ln[1 - ((l - l0)/delta)^2],
 * harmonic with constant k near l0, diverging at |l - l0| = delta.
 * The paper uses delta = l0 - d (d = bead diameter).
 * @param k      spring constant (force/length), >= 0
 * @param l0     rest length, > 0
 * @param delta  half-width of the window, 0 < delta <= l0
 * A bond with |l - l0| >= delta makes force and energy calls fail with
 * ::HF_EDOMAIN.
 */
HF_API int hf_system_add_fene(hf_system *sys, double k, double l0, double delta);

/**
 * @brief Add harmonic stretching to every bond: U = (k/2) sum (l - l0)^2.
 * @param k >= 0, l0 > 0
 */
HF_API int hf_system_add_harmonic(hf_system *sys, double k, double l0);

/**
 * @brief Add bending to every interior bead (docs/model.md §2):
 *   U = (A / (2 l0)) sum beta_n^2,  beta_n the angle between the bonds meeting at bead n,
 * computed as atan2(|a x b|, a.b) so that it is exact and smooth at beta = 0.
 * @param A   bending stiffness (energy·length), >= 0
 * @param l0  reference bond length, > 0
 */
HF_API int hf_system_add_bending(hf_system *sys, double A, double l0);

/**
 * @brief Add a constant force on every bead (e.g. buoyancy-corrected gravity
 * (0, 0, -m g)). U = -f . sum r_n.
 * @param force `double[3]`, finite
 */
HF_API int hf_system_add_constant_force(hf_system *sys, const double *force);

/**
 * @brief Add a short-range repulsion between beads of DIFFERENT fibers:
 *   U = F0 lambda sum exp(-(r - 2a)/lambda)   (r: centre distance, a: bead radius),
 * i.e. a force F0 at contact decaying over the range lambda (pairs farther than
 * 40 lambda from contact are skipped). Off unless added: the paper's model has
 * none, and nothing but lubrication keeps beads of different fibers apart there.
 * It keeps the gap of a fiber resting on another finite (about lambda ln(F0/F)
 * under a load F), so long runs do not grind.
 * @param force  F0 >= 0 (force), e.g. the weight of one fiber
 * @param range  lambda > 0 (length), e.g. 0.01 d
 */
HF_API int hf_system_add_contact_repulsion(hf_system *sys, double force, double range);

/** @brief Number of potentials in the system's list. */
HF_API size_t hf_system_num_potentials(const hf_system *sys);

/** @brief Remove all potentials. */
HF_API int hf_system_clear_potentials(hf_system *sys);

#ifdef __cplusplus
}
#endif
#endif
