/* An outside program: one bead settling, checked against Stokes' law. */
#include <math.h>
#include <stdio.h>

#include <hydrofiber.h>

int main(void) {
  hf_system *sys = NULL;
  hf_mobility *mob = NULL;
  hf_stepper *st = NULL;
  const double x[3] = {0, 0, 0}, g[3] = {0, 0, -1.0};
  int rc = hf_system_create(&sys);
  if (!rc) rc = hf_system_add_fiber(sys, 1, x);
  if (!rc) rc = hf_system_add_constant_force(sys, g);
  if (!rc) rc = hf_mobility_create(&mob, "rp", hf_system_radius(sys), hf_system_viscosity(sys));
  if (!rc) rc = hf_stepper_create(&st, "rk4", sys, mob);
  if (!rc) rc = hf_stepper_set_dt(st, 0.1);
  double t = 0.0;
  if (!rc) rc = hf_stepper_integrate(st, &t, 3.0, 1.0, NULL, NULL);
  const double z = rc ? NAN : hf_system_positions(sys)[2];
  const double expect = -3.0 / (6.0 * 3.14159265358979323846 * hf_system_viscosity(sys) * hf_system_radius(sys));
  printf("libhydrofiber %s: z(3) = %.15g, Stokes %.15g\n", hf_version_string(), z, expect);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
  return (rc == HF_OK && fabs(z - expect) < 1e-12) ? 0 : 1;
}
