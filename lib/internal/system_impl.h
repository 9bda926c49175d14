/* The system's internals, shared by the core, the steppers and the scenes. */
#ifndef HF_SYSTEM_IMPL_H
#define HF_SYSTEM_IMPL_H

#include "hydrofiber/system.h"
#include "internal/hf_internal.h"

typedef enum hf__potential_kind {
  HF__POT_FENE,
  HF__POT_HARMONIC,
  HF__POT_BENDING,
  HF__POT_CONSTANT_FORCE,
  HF__POT_REPULSION,
  HF__POT_USER /* a user's table of operations (lib/core/user_potential.c) */
} hf__potential_kind;

struct hf__user_potential;

/* Contact repulsion between beads of different fibers beyond this many ranges is
 * not evaluated (exp(-40) < 5e-18 of the contact force). */
#define HF__REPULSION_REACH 40.0

/* One entry of a system's potential list. Parameters by kind (REPULSION:
 * p[0] = force at contact F0, p[1] = range lambda):
 * FENE: p[0] = k, p[1] = l0, p[2] = delta; HARMONIC: k, l0;
 * BENDING: p[0] = A, p[1] = l0; CONSTANT_FORCE: p[0..2] = force. */
typedef struct hf__potential {
  hf__potential_kind kind;
  double p[3];
  /* the one fiber it acts on, 1-based; 0: every fiber (a potential without a
   * fiber written as {kind, {...}} acts on all) */
  size_t fiber1;
} hf__potential;

struct hf_system {
  hf__error err;
  double radius, viscosity;
  /* HF_SYSTEM_RADIUS | HF_SYSTEM_VISCOSITY bits: still the creation default
   * (hf_system_create) or not set at all (hf_system_create_unset, value NaN) */
  unsigned defaulted, unset;
  size_t nbeads, bead_cap;
  double *x;            /* 3*nbeads */
  size_t nfibers, fiber_cap;
  size_t *fiber_off;    /* nfibers + 1 offsets, fiber k = [off[k], off[k+1]) */
  hf__potential *pot;
  size_t npot, pot_cap;
  hf_force_fn user_fn;
  void *user_data;
  /* user potentials, owned; a USER entry of the list has p[0] = its index here */
  struct hf__user_potential **upot;
  size_t nupot, upot_cap;
};

/* The positions sys->x belong to the system; besides hf_system_set_positions()
 * and the system's own builders, this is the one way to write them, used by a
 * stepper to publish its state (lib/stepper): the accepted state after each
 * step, the interpolated state during an observer call (restored after), the
 * state at a stop. Copies n3 = 3M finite coordinates; HF_EDIM (wrong count) or
 * HF_EDOMAIN (not finite) leave them unchanged. */
int hf__system_publish_positions(hf_system *sys, const double *x, size_t n3);

/* The positions user potentials and the force callback see: y + origin in
 * xabs (3M) when there is an origin and someone reads absolute positions,
 * else y itself (the built-in potentials depend on differences only). */
const double *hf__system_absolute(const hf_system *sys, const double *y, const double *origin, double *xabs);

/* Add the forces (f may be NULL) and energy (U may be NULL) of one potential
 * at positions x into f and *U. Returns HF_OK or HF_EDOMAIN (message in err). */
int hf__potential_eval(const hf__potential *p, const hf_system *sys, const double *x,
                       double *f, double *U, hf__error *err);

/* Domain margin of a step for its error control: the largest over the bonds
 * of finite-extension (FENE) potentials of |(e_{n+1} - e_n) . b| / (frac m),
 * b the bond's unit vector at y1, m = delta - |l - l0| the smaller distance
 * of its length to the window's edge at y0 and y1, e the step's error
 * estimate; 0 without such bonds. Above 1: the estimated error could carry a
 * bond a fraction frac of the way out of its window. */
double hf__bond_margin_ratio(const hf_system *sys, const double *e, const double *y0, const double *y1, double frac);

/* Total forces at positions y (+ origin, if origin != NULL: the user callback
 * sees y + origin, computed into xabs[3M]; built-in potentials see y, since
 * they depend on differences only). */
int hf__system_forces_at(hf_system *sys, double t, const double *y, const double *origin,
                         double *xabs, double *f);

/* Analytic Jacobian of one potential's forces dF/dx at x: adds into the dense
 * row-major J (3M x 3M, may be NULL) and/or into Jv = (dF/dx) v (Jv and v may
 * be NULL). Returns HF_OK or HF_EDOMAIN (message in err). lib/core/jacobian.c */
int hf__potential_jacobian(const hf__potential *p, const hf_system *sys, const double *x,
                           const double *v, double *J, double *Jv, hf__error *err);

/* Jacobian of all potentials' forces (not the user callback) at x: J (dense,
 * overwritten, may be NULL) and/or Jv = J v (overwritten, may be NULL). */
int hf__system_jacobian_at(hf_system *sys, const double *x, const double *v, double *J,
                           double *Jv);

/* The fibers [*f0, *f1) potential p acts on (all, or its one fiber). */
void hf__potential_fibers(const hf__potential *p, const hf_system *sys, size_t *f0, size_t *f1);

/* The stretching law of one bond of length l, coded once for the forces and
 * the Jacobian: U(l), dU/dl and d2U/dl2 (any may be NULL) of a FENE or harmonic
 * potential. Outside the FENE window: HF_EDOMAIN, the message naming beads n
 * and n+1 and fiber fib (0-based arguments, written 1-based). */
int hf__bond_law(const hf__potential *p, double l, size_t fib, size_t n, double *U, double *dU,
                 double *d2U, hf__error *err);

/* HF_OK when the parameters the system needs are set (the radius, and with
 * need_viscosity the viscosity); else HF_EINVAL with a message in err naming
 * the missing one(s) (the stepper's create and the forces call it). */
int hf__system_check_params(const hf_system *sys, int need_viscosity, hf__error *err);

/* True when a potential reads the bead radius (the contact repulsion). */
int hf__system_uses_radius(const hf_system *sys);

/* As hf__system_jacobian_at at positions y relative to origin (origin NULL:
 * y absolute): user potentials see origin + y, computed into xabs[3M]. */
int hf__system_jacobian_origin(hf_system *sys, const double *y, const double *origin, double *xabs,
                               const double *v, double *J, double *Jv);

/* Only the diagonal fiber blocks of the Jacobian of all potentials' forces at
 * y (+ origin as for hf__system_jacobian_origin): fiber f's (3 n_f)^2 row-major
 * block at B + boff[f], boff[f + 1] = boff[f] + (3 n_f)^2 (B overwritten).
 * O(M) work and memory for the built-in intra-fiber potentials; a user
 * potential with a Jacobian is evaluated dense into a temporary (its callbacks
 * give the whole matrix). Used by the block W of ros34pw2. */
int hf__system_jacobian_blocks(hf_system *sys, const double *y, const double *origin, double *xabs,
                               const size_t *boff, double *B);

/* ---- user potentials (lib/core/user_potential.c) ---- */

/* 1 when the user potential offers a Jacobian (jacobian or jvp), else 0. */
int hf__user_potential_has_jacobian(const hf__potential *p, const hf_system *sys);

/* Forces into f (may be NULL) and energy into *U (may be NULL) at absolute x. */
int hf__user_potential_eval(const hf__potential *p, hf_system *sys, const double *x, double *f,
                            double *U, hf__error *err);

/* Jacobian into J (dense, may be NULL) and/or Jv += J v at absolute x. */
int hf__user_potential_jacobian(const hf__potential *p, hf_system *sys, const double *x,
                                const double *v, double *J, double *Jv, hf__error *err);

/* Append an entry to the potential list (lib/core/system.c). */
int hf__system_push_potential(hf_system *sys, hf__potential p);

/* Release the system's user potentials (destroy callbacks, memory). */
void hf__system_release_user_potentials(hf_system *sys);

/* True when the potential cannot contribute (zero stiffness or force). */
int hf__potential_is_inert(const hf__potential *p);

#endif
