/**
 * @file potential.h
 * @brief Composable potentials acting on the beads of a system.
 *
 * A system holds an ordered list of potentials; forces and energies add up.
 * Bond and bending potentials act within fibers (bond n joins beads n and n+1
 * of the same fiber); external forces act on beads. The hf_system_add_fene()
 * family acts on every fiber; the hf_system_add_fiber_*() family on one fiber,
 * which gives fibers their own materials (bond, bending, bead weight): e.g. one
 * fiber stiffer than the others. Both are covered by the analytic Jacobian
 * (hf_system_force_jacobian()), so the implicit stepper treats them alike.
 * A potential whose stiffness is zero is kept in the list but never evaluated.
 *
 * No material constant has a default: the paper's values (k, A, l0 and the
 * bead weight 1/N in its units) are given by the scene files, not by the library.
 * Messages name beads and fibers counting from 1 (the scene and CLI numbering).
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

/** Pass as @p fiber to act on every fiber (as the functions without a fiber argument do). */
#define HF_ALL_FIBERS ((size_t)-1)

/**
 * @brief As hf_system_add_fene(), on the bonds of fiber @p fiber only.
 * @param fiber  fiber index from 0 (it must exist already), or ::HF_ALL_FIBERS
 * @return ::HF_OK, ::HF_EINVAL (bad constants), ::HF_EDIM (no such fiber), ::HF_ENOMEM
 */
HF_API int hf_system_add_fiber_fene(hf_system *sys, size_t fiber, double k, double l0, double delta);

/**
 * @brief As hf_system_add_harmonic(), on the bonds of fiber @p fiber only.
 * @param fiber  fiber index from 0 (it must exist already), or ::HF_ALL_FIBERS
 */
HF_API int hf_system_add_fiber_harmonic(hf_system *sys, size_t fiber, double k, double l0);

/**
 * @brief As hf_system_add_bending(), at the interior beads of fiber @p fiber only.
 * @param fiber  fiber index from 0 (it must exist already), or ::HF_ALL_FIBERS
 */
HF_API int hf_system_add_fiber_bending(hf_system *sys, size_t fiber, double A, double l0);

/**
 * @brief As hf_system_add_constant_force(), on the beads of fiber @p fiber only
 * (e.g. a fiber of another bead weight).
 * @param fiber  fiber index from 0 (it must exist already), or ::HF_ALL_FIBERS
 * @param force  `double[3]`, finite
 */
HF_API int hf_system_add_fiber_constant_force(hf_system *sys, size_t fiber, const double *force);

/** @brief Number of potentials in the system's list. */
HF_API size_t hf_system_num_potentials(const hf_system *sys);

/** @brief Remove all potentials. */
HF_API int hf_system_clear_potentials(hf_system *sys);

/* ---- user potentials ---- */

/** Version of ::hf_potential_ops this header describes. */
#define HF_POTENTIAL_OPS_VERSION 1

/**
 * Operations of a user potential, version 1: a time-independent potential
 * energy U(x) of the beads, composed with the built-in ones (forces and
 * energies add up, in the order the potentials were added). Every callback
 * receives the system (for hf_system_set_error(), hf_system_radius(),
 * hf_system_fiber_range(): do not change the system from a callback), the
 * @p impl pointer given to hf_system_add_potential(), the bead count n and
 * the absolute bead centres x `double[3n]`.
 *
 * With a Jacobian (`jacobian` or `jvp`) the linearly implicit stepper
 * ros34pw2 treats the potential implicitly, like the built-in potentials: a
 * stiff potential does not limit its step. Without one its forces are
 * explicit there (as those of hf_system_set_force_fn()). Give either callback:
 * the library builds the dense Jacobian from `jvp` (3n products) or the
 * product from `jacobian` when only one is given.
 *
 * Callbacks return an ::hf_status: ::HF_EDOMAIN for a configuration outside
 * the potential's domain (an adaptive stepper retries a smaller step), any
 * other failure stops the computation. Other nonzero values are reported as
 * ::HF_EUSER.
 */
typedef struct hf_potential_ops {
  int version;        /**< ::HF_POTENTIAL_OPS_VERSION */
  size_t struct_size; /**< sizeof(hf_potential_ops) of the caller's header */
  const char *name;   /**< name for messages, non-empty (copied) */
  unsigned flags;     /**< none defined yet: 0 */
  /** Required: add the forces -dU/dx into f `double[3n]` (f may be NULL) and U
   *  into *energy (energy may be NULL). */
  int (*forces)(hf_system *sys, void *impl, size_t n, const double *x, double *f,
                double *energy);
  /** Optional: add the force Jacobian dF/dx = -d2U/dx2 into the dense
   *  row-major J `double[9 n^2]` (entry (3i+a, 3j+b) = dF_ia/dx_jb). */
  int (*jacobian)(hf_system *sys, void *impl, size_t n, const double *x, double *J);
  /** Optional: add (dF/dx) v into Jv `double[3n]`. */
  int (*jvp)(hf_system *sys, void *impl, size_t n, const double *x, const double *v,
             double *Jv);
  /** Optional: release impl (when the system is destroyed or its potentials cleared). */
  void (*destroy)(void *impl);
} hf_potential_ops;

/**
 * @brief Add a user potential to the system's list.
 * @param ops   the table; copied (with its name). ops->version must be
 *              1..::HF_POTENTIAL_OPS_VERSION, ops->struct_size at least that
 *              version's size, ops->flags 0
 * @param impl  the potential's state, passed to every callback; owned by the
 *              system on success (ops->destroy releases it), left to the caller
 *              on failure
 * @return ::HF_OK, ::HF_EVERSION (unknown version, struct_size too small,
 *         unknown flags), ::HF_EINVAL (NULL sys, ops or forces, empty name), ::HF_ENOMEM
 */
HF_API int hf_system_add_potential(hf_system *sys, const hf_potential_ops *ops, void *impl);

/**
 * @brief Record a failure on the system, for user potentials' callbacks: the
 * message is copied (truncated to 511 bytes), read by hf_system_last_error()
 * and passed on to the stepper's message.
 * @param status  a negative ::hf_status
 * @param msg     the message (NULL: the status' hf_strerror())
 * @return status (::HF_EINVAL for a NULL system or a status >= 0)
 */
HF_API int hf_system_set_error(hf_system *sys, int status, const char *msg);

#ifdef __cplusplus
}
#endif
#endif
