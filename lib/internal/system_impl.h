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
  HF__POT_REPULSION
} hf__potential_kind;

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
} hf__potential;

struct hf_system {
  hf__error err;
  double radius, viscosity;
  size_t nbeads, bead_cap;
  double *x;            /* 3*nbeads */
  size_t nfibers, fiber_cap;
  size_t *fiber_off;    /* nfibers + 1 offsets, fiber k = [off[k], off[k+1]) */
  hf__potential *pot;
  size_t npot, pot_cap;
  hf_force_fn user_fn;
  void *user_data;
};

/* The positions sys->x belong to the system; besides hf_system_set_positions()
 * and the system's own builders, this is the one way to write them, used by a
 * stepper to publish its state (lib/stepper): the accepted state after each
 * step, the interpolated state during an observer call (restored after), the
 * state at a stop. Copies n3 = 3M finite coordinates; HF_EDIM (wrong count) or
 * HF_EDOMAIN (not finite) leave them unchanged. */
int hf__system_publish_positions(hf_system *sys, const double *x, size_t n3);

/* Add the forces (f may be NULL) and energy (U may be NULL) of one potential
 * at positions x into f and *U. Returns HF_OK or HF_EDOMAIN (message in err). */
int hf__potential_eval(const hf__potential *p, const hf_system *sys, const double *x,
                       double *f, double *U, hf__error *err);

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

/* True when the potential cannot contribute (zero stiffness or force). */
int hf__potential_is_inert(const hf__potential *p);

#endif
