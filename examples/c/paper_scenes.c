/* The paper's scenes S1-S4 built through the API (docs/model.md §5: fiber 1 at the
 * origin, fiber 2 displaced; angles in degrees), each run for a short time
 * under Rotne-Prager; prints the pair observables at the end. */
#include <stdio.h>

#include <hydrofiber.h>

typedef struct scene {
  const char *name;
  double d[3];                 /* centre of fiber 2 minus fiber 1, in d */
  double th1, th2, ph1, ph2;   /* degrees */
} scene;

static const scene scenes[4] = {
    {"S1", {0.0, -4.0, 0.0}, 110, 110, 0, 0},
    {"S2", {0.6, 3.3, 0.05}, 105, 119, 0, -45},
    {"S3", {-5.5, -2.6, 1.0}, 139, 41, 0, 31},
    {"S4", {-4.7, -4.8, 3.0}, 149, 51, 0, 32},
};

int main(int argc, char **argv) {
  const double t_end = argc > 1 ? 0 : 100.0; /* any argument: just build and print t = 0 */
  const double deg = 3.14159265358979323846 / 180.0, origin[3] = {0, 0, 0}, g[3] = {0, 0, -0.25};
  (void)argv;
  printf("%-3s %8s %10s %10s %10s %10s %10s\n", "", "t", "dH", "dZ", "dtheta", "thetat1", "dend");
  for (int s = 0; s < 4; s++) {
    const scene *sc = &scenes[s];
    hf_system *sys = NULL;
    hf_mobility *mob = NULL;
    hf_stepper *st = NULL;
    int rc = hf_system_create(&sys);
    if (!rc) rc = hf_system_add_straight_fiber(sys, origin, sc->th1 * deg, sc->ph1 * deg, 4, 1.01);
    if (!rc) rc = hf_system_add_straight_fiber(sys, sc->d, sc->th2 * deg, sc->ph2 * deg, 4, 1.01);
    if (!rc) rc = hf_system_add_fene(sys, 14.544, 1.01, 0.01);
    if (!rc) rc = hf_system_add_bending(sys, 0.91809, 1.01);
    if (!rc) rc = hf_system_add_constant_force(sys, g);
    if (!rc) rc = hf_mobility_create(&mob, "rp", 0.5, 1.0 / 3.14159265358979323846);
    if (!rc) rc = hf_stepper_create(&st, "dopri5", sys, mob);
    double t = 0.0;
    if (!rc && t_end > 0) rc = hf_stepper_integrate(st, &t, t_end, 0.0, NULL, NULL);
    if (rc != HF_OK) {
      const char *msg = hf_strerror(rc);
      if (st) hf_stepper_last_error(st, &msg);
      fprintf(stderr, "%s: %s\n", sc->name, msg);
    } else {
      double dH, dZ, dth, tt1, dend;
      hf_pair_separation(sys, 0, 1, &dH, &dZ, &dth);
      hf_fiber_theta_tilde(sys, 0, &tt1);
      hf_pair_end_distance(sys, 0, 1, &dend);
      printf("%-3s %8.1f %10.5f %10.5f %10.4f %10.4f %10.5f\n", sc->name, t, dH, dZ, dth / deg, tt1 / deg, dend);
    }
    hf_stepper_destroy(&st);
    hf_mobility_destroy(&mob);
    hf_system_destroy(&sys);
    if (rc != HF_OK) return 1;
  }
  return 0;
}
