/* Internals of steppers: a small vtable behind the opaque handle. */
#ifndef HF_STEPPER_IMPL_H
#define HF_STEPPER_IMPL_H

#include "hydrofiber/stepper.h"
#include "internal/hf_internal.h"

#define HF__MAX_STAGES 7

typedef struct hf__stepper_ops {
  const char *name;
  int order;
  int adaptive;
  /* One trial step of size h from (t, y), where st->k[0] = y'(t, y) is valid.
   * Writes the propagated solution to ynew; adaptive steppers also write the
   * scaled RMS error estimate to *err and leave y'(t+h, ynew) in st->k_last
   * when they are FSAL. Returns HF_OK or an evaluation status (recoverable:
   * HF_EDOMAIN, HF_ESTEP, HF_ENUMERIC; otherwise fatal). Never modifies y or
   * st->k[0], so that it can be repeated from the same start. */
  int (*trial)(hf_stepper *st, double t, const double *y, double h, double *ynew, double *err);
  int fsal;
} hf__stepper_ops;

struct hf_stepper {
  const hf__stepper_ops *ops;
  hf_system *sys;
  hf_mobility *mob;
  hf__error err;
  size_t n3;
  /* The state is kept relative to a moving origin (the bead centroid), so that
   * small differences stay resolvable however far the fibers fall; the system
   * holds origin + y, and xabs is the copy last written there. */
  double origin[3];
  double *y;                 /* state at the start of the step, relative to origin */
  double *xabs;              /* origin + y as last written into the system */
  double *xscratch;          /* absolute positions handed to the user callback */
  int have_state;
  double *ynew, *ytmp, *force;
  double *k[HF__MAX_STAGES]; /* stage derivatives; k[0] = y'(t, y) */
  double *k_last;            /* FSAL: y'(t+h, ynew) of the last trial */
  double *ev_y0, *ev_k0;     /* start of the last step, kept for event location */
  int have_k0;               /* k[0] is valid for y at t_k0 */
  double t_k0;
  /* settings */
  double dt, rtol, atol, dt_min, dt_max, stop_dend;
  size_t max_steps;
  /* controller */
  double h_next, err_prev;
  /* statistics */
  size_t nsteps, nrejected, nforce, nmobility;
  double last_dt;
  int stop_reason;
};

/* y' = M(y) F(t, y) into dydt; counts evaluations. */
int hf__stepper_rhs(hf_stepper *st, double t, const double *y, double *dydt);

/* Make st->y the system's state at t and st->k[0] its derivative. */
int hf__stepper_sync(hf_stepper *st, double t);

/* Make y (relative to the origin) the accepted state and publish it. */
void hf__stepper_set_state(hf_stepper *st, const double *y);

/* x = origin + y. */
void hf__stepper_absolute(const hf_stepper *st, const double *y, double *x);

/* Statuses after which a trial step may be retried with a smaller step. */
int hf__is_recoverable(int status);

/* Scaled RMS norm of e against tolerances at states y0, y1. */
double hf__error_norm(const hf_stepper *st, const double *e, const double *y0, const double *y1);

extern const hf__stepper_ops hf__euler_ops, hf__rk4_ops, hf__dopri5_ops;

#endif
