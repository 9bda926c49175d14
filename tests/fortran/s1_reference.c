/* The C path of examples/fortran/s1.f90: the same scene S1, the same settings,
 * the same output lines (k t xc1 yc1 zc1 xc2 yc2 zc2 theta1 phi1 theta2 phi2
 * thetat1 thetat2 dH dZ dend, %.17g). Usage: s1_reference [T_END [DT_OUT]]. */
#include <stdio.h>
#include <stdlib.h>

#include <hydrofiber.h>

static const double pi = 3.14159265358979323846;

static int observe(const hf_system *sys, double t, size_t k, void *ud) {
  double c1[3], c2[3], th[2], ph[2], tt[2], dh, dz, dth, dend;
  int rc = 0;
  ++*(int *)ud;
  rc |= hf_fiber_centre(sys, 0, c1);
  rc |= hf_fiber_centre(sys, 1, c2);
  for (size_t i = 0; i < 2; i++) {
    rc |= hf_fiber_angles(sys, i, &th[i], &ph[i]);
    rc |= hf_fiber_theta_tilde(sys, i, &tt[i]);
  }
  rc |= hf_pair_separation(sys, 0, 1, &dh, &dz, &dth);
  rc |= hf_pair_end_distance(sys, 0, 1, &dend);
  if (rc != 0) return -1;
  printf("%zu %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", k,
         t, c1[0], c1[1], c1[2], c2[0], c2[1], c2[2], th[0], ph[0], th[1], ph[1], tt[0], tt[1], dh, dz, dend);
  return 0;
}

#define CHECK(call)                                                   \
  do {                                                                \
    int rc_ = (call);                                                 \
    if (rc_ != HF_OK) {                                               \
      fprintf(stderr, "%s: %s\n", #call, hf_strerror(rc_));           \
      return 1;                                                       \
    }                                                                 \
  } while (0)

int main(int argc, char **argv) {
  double t_end = argc > 1 ? atof(argv[1]) : 20.0, dt_out = argc > 2 ? atof(argv[2]) : 1.0;
  const double deg = pi / 180, c1[3] = {0, 0, 0}, c2[3] = {0, -4, 0}, g[3] = {0, 0, -0.25};
  hf_system *sys = NULL;
  hf_mobility *mob = NULL;
  hf_stepper *st = NULL;
  CHECK(hf_system_create(&sys));
  CHECK(hf_system_set_radius(sys, 0.5));
  CHECK(hf_system_set_viscosity(sys, 1 / pi));
  CHECK(hf_system_add_straight_fiber(sys, c1, 110 * deg, 0.0, 4, 1.01));
  CHECK(hf_system_add_straight_fiber(sys, c2, 110 * deg, 0.0, 4, 1.01));
  CHECK(hf_system_add_fene(sys, 14.544, 1.01, 0.01));
  CHECK(hf_system_add_bending(sys, 0.91809, 1.01));
  CHECK(hf_system_add_constant_force(sys, g));
  CHECK(hf_mobility_create(&mob, "rp", 0.5, 1 / pi));
  CHECK(hf_stepper_create(&st, "dopri5", sys, mob));
  CHECK(hf_stepper_set_tolerances(st, 1e-8, 1e-10));
  double t = 0;
  int ncalls = 0;
  CHECK(hf_stepper_integrate(st, &t, t_end, dt_out, observe, &ncalls));
  fprintf(stderr, "S1 (C): %zu steps, %zu rejected, %d outputs\n", hf_stepper_num_steps(st),
          hf_stepper_num_rejected(st), ncalls);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
  return 0;
}
