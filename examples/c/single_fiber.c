/* A single fiber of the paper's material settling under gravity, built and
 * integrated through the API; prints its centre and orientation. */
#include <stdio.h>

#include <hydrofiber.h>

static int check(int rc, const char *what) {
  if (rc != HF_OK) fprintf(stderr, "%s: %s\n", what, hf_strerror(rc));
  return rc;
}

static int print_state(const hf_system *sys, double t, size_t k, void *ud) {
  (void)k;
  (void)ud;
  double c[3], theta, phi;
  hf_fiber_centre(sys, 0, c);
  hf_fiber_angles(sys, 0, &theta, &phi);
  printf("%8.1f %12.6f %12.6f %12.6f %10.4f\n", t, c[0], c[1], c[2], theta * 180.0 / 3.14159265358979);
  return 0;
}

int main(void) {
  /* paper units: d = 1 (radius 0.5), N m g = 1 with N = 4, pi eta = 1 */
  hf_system *sys = NULL;
  hf_mobility *mob = NULL;
  hf_stepper *st = NULL;
  const double centre[3] = {0, 0, 0}, gravity[3] = {0, 0, -0.25};
  const double pi = 3.14159265358979323846;
  int rc = check(hf_system_create(&sys), "system");
  if (!rc) rc = check(hf_system_add_straight_fiber(sys, centre, 110.0 * pi / 180.0, 0.0, 4, 1.01), "fiber");
  if (!rc) rc = check(hf_system_add_fene(sys, 14.544, 1.01, 0.01), "fene");
  if (!rc) rc = check(hf_system_add_bending(sys, 0.91809, 1.01), "bending");
  if (!rc) rc = check(hf_system_add_constant_force(sys, gravity), "gravity");
  if (!rc) rc = check(hf_mobility_create(&mob, "rp", hf_system_radius(sys), hf_system_viscosity(sys)), "mobility");
  if (!rc) rc = check(hf_stepper_create(&st, "dopri5", sys, mob), "stepper");
  if (!rc) rc = check(hf_stepper_set_tolerances(st, 1e-7, 1e-9), "tolerances");
  double t = 0.0;
  if (!rc) {
    printf("%8s %12s %12s %12s %10s\n", "t", "xc", "yc", "zc", "theta");
    rc = hf_stepper_integrate(st, &t, 200.0, 20.0, print_state, NULL);
    if (rc != HF_OK) {
      const char *msg;
      hf_stepper_last_error(st, &msg);
      fprintf(stderr, "integrate: %s\n", msg);
    } else {
      printf("steps %zu, rejected %zu, mobility evaluations %zu\n", hf_stepper_num_steps(st),
             hf_stepper_num_rejected(st), hf_stepper_num_mobility_evals(st));
    }
  }
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
  return rc == HF_OK ? 0 : 1;
}
