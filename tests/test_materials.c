/* Fibers of different materials (per-fiber potentials, scene fields), the
 * parameters a system or scene must give, and pairs.csv for more than two fibers. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "test_util.h"

/* A bent, stretched chain of n beads from p0 (bond i of length l0 (1 + eps_i),
 * turning by angle beta about a tilted axis): a generic configuration. */
static void bent_chain(size_t n, double l0, const double *p0, double eps, double beta, double *x) {
  double dir[3] = {1, 0, 0};
  memcpy(x, p0, 3 * sizeof *x);
  for (size_t b = 0; b + 1 < n; b++) {
    const double c = cos(beta * (double)(b + 1)), s = sin(beta * (double)(b + 1));
    const double d[3] = {c * dir[0], s * 0.8, s * 0.6};
    const double l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    const double e = eps * (b % 2 ? -1.0 : 1.0);
    for (int k = 0; k < 3; k++) x[3 * (b + 1) + k] = x[3 * b + k] + l0 * (1.0 + e) * d[k] / l;
  }
}

/* Two fibers: fiber 0 FENE (paper), fiber 1 harmonic, stiffer, longer bonds, lighter. */
static hf_system *two_materials(double *x) {
  const double p0[3] = {0, 0, 0}, p1[3] = {0.3, 3.0, -0.5};
  bent_chain(5, 1.01, p0, 0.004, 0.3, x);
  bent_chain(4, 1.2, p1, 0.05, 0.5, x + 15);
  hf_system *sys;
  assert_int_equal(hf_system_create_unset(&sys), HF_OK);
  assert_int_equal(hf_system_set_radius(sys, 0.5), HF_OK);
  assert_int_equal(hf_system_set_viscosity(sys, 1.0 / T_PI), HF_OK);
  assert_int_equal(hf_system_add_fiber(sys, 5, x), HF_OK);
  assert_int_equal(hf_system_add_fiber(sys, 4, x + 15), HF_OK);
  const double g0[3] = {0, 0, -0.2}, g1[3] = {0, 0, -0.25 / 4};
  assert_int_equal(hf_system_add_fiber_fene(sys, 0, 14.544, 1.01, 0.01), HF_OK);
  assert_int_equal(hf_system_add_fiber_bending(sys, 0, 0.91809, 1.01), HF_OK);
  assert_int_equal(hf_system_add_fiber_constant_force(sys, 0, g0), HF_OK);
  assert_int_equal(hf_system_add_fiber_harmonic(sys, 1, 80.0, 1.2), HF_OK);
  assert_int_equal(hf_system_add_fiber_bending(sys, 1, 7.5, 1.2), HF_OK);
  assert_int_equal(hf_system_add_fiber_constant_force(sys, 1, g1), HF_OK);
  return sys;
}

/* The analytic Jacobian with two materials against central differences of the forces. */
static void test_fd_two_materials(void **state) {
  (void)state;
  double x[27];
  hf_system *sys = two_materials(x);
  const size_t n3 = 27;
  double *J = malloc(n3 * n3 * sizeof *J), fp[27], fm[27], xx[27], v[27], Jv[27];
  assert_int_equal(hf_system_force_jacobian(sys, x, J), HF_OK);
  memcpy(xx, x, sizeof xx);
  const double h = 1e-7;
  double err = 0.0, big = 0.0, cross = 0.0;
  for (size_t j = 0; j < n3; j++) {
    xx[j] = x[j] + h;
    assert_int_equal(hf_system_forces(sys, 0.0, xx, fp), HF_OK);
    xx[j] = x[j] - h;
    assert_int_equal(hf_system_forces(sys, 0.0, xx, fm), HF_OK);
    xx[j] = x[j];
    for (size_t i = 0; i < n3; i++) {
      err = fmax(err, fabs((fp[i] - fm[i]) / (2 * h) - J[i * n3 + j]));
      big = fmax(big, fabs(J[i * n3 + j]));
      if ((i < 15) != (j < 15)) cross = fmax(cross, fabs(J[i * n3 + j]));
    }
  }
  print_message("two materials: max |J - J_fd| = %.3g, max |J| = %.3g (relative %.3g)\n", err, big, err / big);
  assert_true(err / big < 1e-7);
  assert_true(cross == 0.0); /* no potential couples the two fibers */
  /* the two fibers' blocks differ as their materials do: fiber 1 is stiffer per bond */
  uint64_t s = 7;
  for (size_t i = 0; i < n3; i++) v[i] = t_rand(&s) - 0.5;
  assert_int_equal(hf_system_force_jvp(sys, x, v, Jv), HF_OK);
  for (size_t i = 0; i < n3; i++) {
    double r = 0.0;
    for (size_t j = 0; j < n3; j++) r += J[i * n3 + j] * v[j];
    assert_true(fabs(r - Jv[i]) <= 1e-10 * big);
  }
  free(J);
  hf_system_destroy(&sys);
}

/* Per-fiber potentials act on their fiber only: fiber 0's forces are those of a
 * system of fiber 0 alone with its material, fiber 1's of fiber 1 alone. */
static void test_per_fiber_forces(void **state) {
  (void)state;
  double x[27], f[27], f0[15], f1[12];
  hf_system *sys = two_materials(x);
  assert_int_equal(hf_system_forces(sys, 0.0, x, f), HF_OK);
  hf_system *a, *b;
  const double g0[3] = {0, 0, -0.2}, g1[3] = {0, 0, -0.25 / 4};
  assert_int_equal(hf_system_create(&a), HF_OK);
  assert_int_equal(hf_system_add_fiber(a, 5, x), HF_OK);
  assert_int_equal(hf_system_add_fene(a, 14.544, 1.01, 0.01), HF_OK);
  assert_int_equal(hf_system_add_bending(a, 0.91809, 1.01), HF_OK);
  assert_int_equal(hf_system_add_constant_force(a, g0), HF_OK);
  assert_int_equal(hf_system_create(&b), HF_OK);
  assert_int_equal(hf_system_add_fiber(b, 4, x + 15), HF_OK);
  assert_int_equal(hf_system_add_harmonic(b, 80.0, 1.2), HF_OK);
  assert_int_equal(hf_system_add_bending(b, 7.5, 1.2), HF_OK);
  assert_int_equal(hf_system_add_constant_force(b, g1), HF_OK);
  assert_int_equal(hf_system_forces(a, 0.0, NULL, f0), HF_OK);
  assert_int_equal(hf_system_forces(b, 0.0, NULL, f1), HF_OK);
  for (int i = 0; i < 15; i++) assert_true(f[i] == f0[i]);
  for (int i = 0; i < 12; i++) assert_true(f[15 + i] == f1[i]);
  /* a fiber that does not exist (yet) */
  assert_int_equal(hf_system_add_fiber_bending(a, 1, 1.0, 1.0), HF_EDIM);
  const char *msg;
  hf_system_last_error(a, &msg);
  assert_non_null(strstr(msg, "fiber 1 (from 0) does not exist"));
  hf_system_destroy(&a);
  hf_system_destroy(&b);
  hf_system_destroy(&sys);
}

/* The FENE window is coded once: forces and Jacobian fail with the same
 * message, fibers and beads numbered from 1. */
static void test_fene_message(void **state) {
  (void)state;
  double x[27], f[27], *J = malloc(27 * 27 * sizeof *J);
  hf_system *sys;
  const double p0[3] = {0, 0, 0}, p1[3] = {0, 3, 0};
  bent_chain(5, 1.01, p0, 0.0, 0.1, x);
  bent_chain(4, 1.01, p1, 0.0, 0.1, x + 15);
  x[15 + 3] += 0.05; /* fiber 2 (from 1), bond 1-2 out of its window */
  assert_int_equal(hf_system_create(&sys), HF_OK);
  assert_int_equal(hf_system_add_fiber(sys, 5, x), HF_OK);
  assert_int_equal(hf_system_add_fiber(sys, 4, x + 15), HF_OK);
  assert_int_equal(hf_system_add_fene(sys, 14.544, 1.01, 0.01), HF_OK);
  const char *msg;
  char m1[512];
  assert_int_equal(hf_system_forces(sys, 0.0, x, f), HF_EDOMAIN);
  hf_system_last_error(sys, &msg);
  snprintf(m1, sizeof m1, "%s", msg);
  assert_non_null(strstr(m1, "bond 1-2 of fiber 2 (beads and fibers from 1)"));
  assert_int_equal(hf_system_force_jacobian(sys, x, J), HF_EDOMAIN);
  hf_system_last_error(sys, &msg);
  assert_string_equal(msg, m1);
  free(J);
  hf_system_destroy(&sys);
}

/* No silent paper values: an unset system names what is missing; the
 * defaults of hf_system_create are reported as defaulted. */
static void test_unset_params(void **state) {
  (void)state;
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st = NULL;
  const char *msg;
  const double c[3] = {0, 0, 0};
  assert_int_equal(hf_mobility_create(&mob, "rp", 0.5, 1.0 / T_PI), HF_OK);
  assert_int_equal(hf_system_create_unset(&sys), HF_OK);
  assert_int_equal(hf_system_unset(sys), HF_SYSTEM_RADIUS | HF_SYSTEM_VISCOSITY);
  assert_int_equal(hf_system_defaulted(sys), 0);
  assert_true(hf_system_radius(sys) == 0.0 && hf_system_viscosity(sys) == 0.0);
  assert_int_equal(hf_system_add_straight_fiber(sys, c, 1.0, 0.0, 4, 1.01), HF_OK);
  char why[256];
  assert_int_equal(hf_stepper_create(&st, "dopri5", sys, mob), HF_EINVAL);
  assert_null(st);
  assert_int_equal(hf_stepper_create_ex(&st, "dopri5", sys, mob, why, sizeof why), HF_EINVAL);
  assert_null(st);
  assert_non_null(strstr(why, "no bead radius and no viscosity"));
  /* the contact repulsion reads the radius: the first force evaluation says so */
  assert_int_equal(hf_system_add_contact_repulsion(sys, 1.0, 0.01), HF_OK);
  double f[12];
  assert_int_equal(hf_system_forces(sys, 0.0, NULL, f), HF_EINVAL);
  hf_system_last_error(sys, &msg);
  assert_non_null(strstr(msg, "bead radius"));
  double J[144];
  assert_int_equal(hf_system_force_jacobian(sys, NULL, J), HF_EINVAL);
  hf_system_last_error(sys, &msg);
  assert_non_null(strstr(msg, "bead radius"));
  assert_int_equal(hf_system_set_radius(sys, 0.5), HF_OK);
  assert_int_equal(hf_system_forces(sys, 0.0, NULL, f), HF_OK);
  assert_int_equal(hf_stepper_create_ex(&st, "dopri5", sys, mob, why, sizeof why), HF_EINVAL);
  assert_null(strstr(why, "radius"));
  assert_non_null(strstr(why, "the system has no viscosity: set hf_system_set_viscosity()"));
  assert_int_equal(hf_system_set_viscosity(sys, 1.0 / T_PI), HF_OK);
  assert_int_equal(hf_system_unset(sys), 0);
  assert_int_equal(hf_stepper_create(&st, "dopri5", sys, mob), HF_OK);
  hf_stepper_destroy(&st);
  hf_system_destroy(&sys);
  /* 0.1 programs: hf_system_create keeps the paper's values, reported as defaulted */
  assert_int_equal(hf_system_create(&sys), HF_OK);
  assert_int_equal(hf_system_defaulted(sys), HF_SYSTEM_RADIUS | HF_SYSTEM_VISCOSITY);
  assert_int_equal(hf_system_unset(sys), 0);
  assert_true(hf_system_radius(sys) == 0.5);
  assert_int_equal(hf_system_set_radius(sys, 0.5), HF_OK);
  assert_int_equal(hf_system_defaulted(sys), HF_SYSTEM_VISCOSITY);
  assert_int_equal(hf_system_add_straight_fiber(sys, c, 1.0, 0.0, 4, 1.01), HF_OK);
  assert_int_equal(hf_stepper_create(&st, "dopri5", sys, mob), HF_OK);
  hf_stepper_destroy(&st);
  hf_system_destroy(&sys);
  hf_mobility_destroy(&mob);
}

static size_t warnings(hf_scene *sc, char *all, size_t len) {
  const size_t n = hf_scene_num_warnings(sc);
  all[0] = '\0';
  for (size_t i = 0; i < n; i++) {
    char w[256];
    assert_int_equal(hf_scene_warning(sc, i, w, sizeof w), HF_OK);
    strncat(all, w, len - strlen(all) - 2);
    strcat(all, "\n");
  }
  char w[8];
  assert_int_equal(hf_scene_warning(sc, n, w, sizeof w), HF_EDIM);
  return n;
}

/* Scenes: the keys of S1.scene give no warning; each paper value left out gives one. */
static void test_scene_warnings(void **state) {
  (void)state;
  hf_scene *sc;
  char all[2048];
  assert_int_equal(hf_scene_create(&sc), HF_OK);
  assert_int_equal(hf_scene_load_file(sc, HF_SOURCE_DIR "/examples/scenes/S1.scene"), HF_OK);
  assert_int_equal(warnings(sc, all, sizeof all), 0);
  hf_scene_destroy(&sc);
  assert_int_equal(hf_scene_create(&sc), HF_OK);
  assert_int_equal(hf_scene_parse_string(sc, "mobility = rp\nfiber 4 0 0 0 90 0\n", "w"), HF_OK);
  assert_int_equal(warnings(sc, all, sizeof all), 6);
  const char *names[] = {"'radius'", "'viscosity'", "'bead_weight'", "'k'", "'A'", "'l0'"};
  for (int i = 0; i < 6; i++) assert_non_null(strstr(all, names[i]));
  assert_non_null(strstr(all, "1/N"));
  /* given on the fiber line of every fiber: no longer a default */
  assert_int_equal(hf_scene_parse_string(sc, "radius = 0.5\nviscosity = 1\nfiber 4 0 5 0 90 0\n", "w2"), HF_OK);
  assert_int_equal(warnings(sc, all, sizeof all), 4);
  hf_scene_destroy(&sc);
  assert_int_equal(hf_scene_create(&sc), HF_OK);
  assert_int_equal(hf_scene_parse_string(sc, "fiber 4 0 0 0 90 0 k=10 A=1\nbeads 2 k=3 A=2\n0 0 3\n1.01 0 3\n", "w3"), HF_OK);
  assert_int_equal(warnings(sc, all, sizeof all), 4);
  assert_null(strstr(all, "'k'"));
  assert_null(strstr(all, "'A'"));
  assert_int_equal(hf_scene_set(sc, "l0", "1.01"), HF_OK);
  assert_int_equal(warnings(sc, all, sizeof all), 3);
  hf_scene_destroy(&sc);
}

/* Fiber lines with their own material build the potentials of hf_system_add_fiber_*. */
static void test_scene_fiber_materials(void **state) {
  (void)state;
  hf_scene *sc;
  hf_system *sys, *ref;
  assert_int_equal(hf_scene_create(&sc), HF_OK);
  const char *text =
      "radius = 0.5\nviscosity = 0.3\nbead_weight = 0.25\nk = 14.544\nA = 0.91809\nl0 = 1.01\n"
      "fiber 4 0 0 0 80 10\n"
      "fiber 6 0 -4 1 100 -20 k=40 A=3.5 l0=1.2 stretching=harmonic bead_weight=0.1\n"
      "fiber 5 0 4 1 95 0 delta=0.05 l0=1.03\n";
  assert_int_equal(hf_scene_parse_string(sc, text, "mat"), HF_OK);
  assert_int_equal(hf_scene_build_system(sc, &sys), HF_OK);
  assert_int_equal(hf_system_num_beads(sys), 15);
  /* fiber 2's straight placement uses its own bond length */
  const double *x = hf_system_positions(sys);
  const double d[3] = {x[15] - x[12], x[16] - x[13], x[17] - x[14]};
  assert_true(fabs(sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) - 1.2) < 1e-12);
  assert_int_equal(hf_system_create(&ref), HF_OK);
  for (size_t k = 0; k < 3; k++) {
    size_t first, count;
    hf_system_fiber_range(sys, k, &first, &count);
    assert_int_equal(hf_system_add_fiber(ref, count, x + 3 * first), HF_OK);
  }
  const double g[3] = {0, 0, -0.25}, g2[3] = {0, 0, -0.1};
  assert_int_equal(hf_system_add_fiber_fene(ref, 0, 14.544, 1.01, 0.01), HF_OK);
  assert_int_equal(hf_system_add_fiber_harmonic(ref, 1, 40, 1.2), HF_OK);
  assert_int_equal(hf_system_add_fiber_fene(ref, 2, 14.544, 1.03, 0.05), HF_OK);
  assert_int_equal(hf_system_add_fiber_bending(ref, 0, 0.91809, 1.01), HF_OK);
  assert_int_equal(hf_system_add_fiber_bending(ref, 1, 3.5, 1.2), HF_OK);
  assert_int_equal(hf_system_add_fiber_bending(ref, 2, 0.91809, 1.03), HF_OK);
  assert_int_equal(hf_system_add_fiber_constant_force(ref, 0, g), HF_OK);
  assert_int_equal(hf_system_add_fiber_constant_force(ref, 1, g2), HF_OK);
  assert_int_equal(hf_system_add_fiber_constant_force(ref, 2, g), HF_OK);
  /* a bent configuration, so bending and stretching act */
  double y[45], f[45], fr[45];
  uint64_t s = 3;
  for (int i = 0; i < 45; i++) y[i] = x[i] + 0.002 * (t_rand(&s) - 0.5);
  assert_int_equal(hf_system_forces(sys, 0.0, y, f), HF_OK);
  assert_int_equal(hf_system_forces(ref, 0.0, y, fr), HF_OK);
  for (int i = 0; i < 45; i++) assert_true(fabs(f[i] - fr[i]) <= 1e-12 * (1.0 + fabs(fr[i])));
  hf_system_destroy(&ref);
  hf_system_destroy(&sys);
  /* the fields survive writing the scene and reading it back */
  char path[] = "/tmp/hf_test_materials_XXXXXX";
  const int fd = mkstemp(path);
  assert_true(fd >= 0);
  close(fd);
  assert_int_equal(hf_scene_write_file(sc, path), HF_OK);
  hf_scene *back;
  assert_int_equal(hf_scene_create(&back), HF_OK);
  assert_int_equal(hf_scene_load_file(back, path), HF_OK);
  remove(path);
  assert_int_equal(hf_scene_build_system(back, &sys), HF_OK);
  assert_int_equal(hf_system_forces(sys, 0.0, y, fr), HF_OK);
  for (int i = 0; i < 45; i++) assert_true(f[i] == fr[i]);
  hf_system_destroy(&sys);
  hf_scene_destroy(&back);
  hf_scene_destroy(&sc);
  /* bad fields are refused, naming the problem */
  static const char *const bad[][2] = {
      {"fiber 4 0 0 0 90 0 radius=1\n", "cannot be given for one fiber"},
      {"fiber 4 0 0 0 90 0 A=\n", "needs a value"},
      {"fiber 4 0 0 0 90 0 A=-1\n", "'A' must be >= 0"},
      {"fiber 4 0 0 0 90 0 stretching=rubber\n", "unknown stretching"},
      {"fiber 4 0 0 0 90 A=1\n", "expected 'fiber N xc yc zc theta phi [key=value ...]'"},
      {"fiber 4 0 0 0 90 0 l0=0.9\n", "window delta = -0.1 of fiber 1"},
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    assert_int_equal(hf_scene_create(&sc), HF_OK);
    int rc = hf_scene_parse_string(sc, bad[i][0], "bad");
    if (rc == HF_OK) rc = hf_scene_build_system(sc, &sys);
    assert_int_not_equal(rc, HF_OK);
    const char *msg;
    hf_scene_last_error(sc, &msg);
    if (strstr(msg, bad[i][1]) == NULL) fail_msg("'%s': message '%s' lacks '%s'", bad[i][0], msg, bad[i][1]);
    hf_scene_destroy(&sc);
  }
}

/* Read a whole small file. */
static char *slurp(const char *path) {
  FILE *f = fopen(path, "rb");
  if (f == NULL) return NULL;
  fseek(f, 0, SEEK_END);
  const long n = ftell(f);
  fseek(f, 0, SEEK_SET);
  char *s = malloc((size_t)n + 1);
  assert_true(fread(s, 1, (size_t)n, f) == (size_t)n);
  s[n] = '\0';
  fclose(f);
  return s;
}

/* Remove a scene run's output folder (the files hf_scene_run writes). */
static void remove_run_dir(const char *dir) {
  static const char *const files[] = {"observables.csv", "run.txt", "final.scene", "trajectory.xyz", "pairs.csv", "checkpoint"};
  char path[4200];
  for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
    snprintf(path, sizeof path, "%s/%s", dir, files[i]);
    remove(path);
  }
  rmdir(dir);
}

static const char three[] =
    "radius = 0.5\nviscosity = 0.3183098861837907\nbead_weight = 0.25\nk = 14.544\nA = 0.91809\nl0 = 1.01\n"
    "mobility = rp\nt_end = 4\ndt_out = 1\ntrajectory = 1\n"
    "fiber 4 0 0 0 100 0\nfiber 4 0.5 -4 1 80 30 A=3\nfiber 5 3 2 -1 60 -40 bead_weight=0.2 l0=1.2\n";

/* pairs.csv for 3 fibers: every row against dH, dZ, dtheta, dend computed here
 * from the positions of trajectory.xyz (same output times). */
static void test_pairs_csv(void **state) {
  (void)state;
  char dir[] = "/tmp/hf_test_pairs_XXXXXX";
  assert_non_null(mkdtemp(dir));
  hf_scene *sc;
  assert_int_equal(hf_scene_create(&sc), HF_OK);
  assert_int_equal(hf_scene_parse_string(sc, three, "three"), HF_OK);
  double tf;
  int stop;
  assert_int_equal(hf_scene_run(sc, dir, NULL, NULL, &tf, &stop), HF_OK);
  size_t pi, pj;
  assert_int_equal(hf_scene_stop_pair(sc, &pi, &pj), HF_EUNDEFINED);
  char path[4200];
  snprintf(path, sizeof path, "%s/trajectory.xyz", dir);
  char *xyz = slurp(path);
  snprintf(path, sizeof path, "%s/pairs.csv", dir);
  char *csv = slurp(path);
  assert_non_null(xyz);
  assert_non_null(csv);
  const char *hdr = "t,i,j,dH,dZ,dtheta,dend,res_parallel,res_horizontal,res_perpendicular,res_level\n";
  assert_int_equal(strncmp(csv, hdr, strlen(hdr)), 0);
  const size_t nb[3] = {4, 4, 5}, off[3] = {0, 4, 8};
  const char *px = xyz, *pc = csv + strlen(hdr);
  size_t frames = 0, rows = 0;
  while (*px) {
    double x[13][3], t;
    size_t n;
    assert_int_equal(sscanf(px, "%zu", &n), 1);
    assert_int_equal(n, 13);
    px = strchr(px, '\n') + 1;
    assert_int_equal(sscanf(px, "Time=%lf", &t), 1);
    px = strchr(px, '\n') + 1;
    for (size_t b = 0; b < 13; b++) {
      assert_int_equal(sscanf(px, "B %lf %lf %lf", &x[b][0], &x[b][1], &x[b][2]), 3);
      px = strchr(px, '\n') + 1;
    }
    frames++;
    double c[3][3] = {{0}}, th[3];
    for (int k = 0; k < 3; k++) {
      for (size_t b = 0; b < nb[k]; b++)
        for (int a = 0; a < 3; a++) c[k][a] += x[off[k] + b][a] / (double)nb[k];
      const double *e0 = x[off[k]], *e1 = x[off[k] + nb[k] - 1];
      th[k] = atan2(hypot(e1[0] - e0[0], e1[1] - e0[1]), e1[2] - e0[2]) * 180.0 / T_PI;
    }
    for (size_t i = 0; i < 3; i++)
      for (size_t j = i + 1; j < 3; j++) {
        double row[11];
        size_t ri, rj;
        assert_int_equal(sscanf(pc, "%lf,%zu,%zu,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &row[0], &ri, &rj, &row[3],
                                &row[4], &row[5], &row[6], &row[7], &row[8], &row[9], &row[10]),
                         11);
        pc = strchr(pc, '\n') + 1;
        rows++;
        assert_int_equal(ri, i + 1);
        assert_int_equal(rj, j + 1);
        assert_true(row[0] == t);
        const double dH = hypot(c[i][0] - c[j][0], c[i][1] - c[j][1]), dZ = c[i][2] - c[j][2];
        double dend = INFINITY;
        const size_t ei[2] = {off[i], off[i] + nb[i] - 1}, ej[2] = {off[j], off[j] + nb[j] - 1};
        for (int a = 0; a < 2; a++)
          for (int b = 0; b < 2; b++) {
            const double *p = x[ei[a]], *q = x[ej[b]];
            dend = fmin(dend, sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                                   (p[2] - q[2]) * (p[2] - q[2])));
          }
        /* both files print 12 significant digits */
        assert_true(fabs(row[3] - dH) < 1e-9 * fmax(1.0, dH));
        assert_true(fabs(row[4] - dZ) < 1e-9 * fmax(1.0, fabs(dZ)));
        assert_true(fabs(row[5] - (th[i] - th[j])) < 1e-7);
        assert_true(fabs(row[6] - dend) < 1e-9 * fmax(1.0, dend));
        for (int r = 7; r < 11; r++) assert_true(row[r] >= 0.0 && row[r] <= 1.0);
      }
  }
  assert_int_equal(frames, 5); /* t = 0..4 */
  assert_int_equal(rows, 15);
  assert_int_equal(*pc, '\0');
  free(xyz);
  free(csv);
  /* observables.csv for 3 fibers keeps its per-fiber columns only */
  snprintf(path, sizeof path, "%s/observables.csv", dir);
  char *obs = slurp(path);
  assert_null(strstr(obs, "dH"));
  free(obs);
  /* a selection: only pair 3-1, written as 1 3 */
  assert_int_equal(hf_scene_set(sc, "pairs", "3-1"), HF_OK);
  assert_int_equal(hf_scene_run(sc, dir, NULL, NULL, &tf, &stop), HF_OK);
  snprintf(path, sizeof path, "%s/pairs.csv", dir);
  csv = slurp(path);
  size_t lines = 0;
  for (const char *q = strchr(csv, '\n') + 1; *q; q = strchr(q, '\n') + 1, lines++)
    assert_int_equal(strncmp(strchr(q, ',') + 1, "1,3,", 4), 0);
  assert_int_equal(lines, 5);
  free(csv);
  /* bad selections */
  assert_int_equal(hf_scene_set(sc, "pairs", "1-1"), HF_EPARSE);
  assert_int_equal(hf_scene_set(sc, "pairs", "1-2,"), HF_EPARSE);
  assert_int_equal(hf_scene_set(sc, "pairs", "some"), HF_EPARSE);
  assert_int_equal(hf_scene_set(sc, "pairs", "2-4"), HF_OK);
  assert_int_not_equal(hf_scene_run(sc, dir, NULL, NULL, &tf, &stop), HF_OK);
  const char *msg;
  hf_scene_last_error(sc, &msg);
  assert_non_null(strstr(msg, "names fiber 4, but the scene has 3 fibers"));
  /* none: no pairs.csv */
  assert_int_equal(hf_scene_set(sc, "pairs", "none"), HF_OK);
  remove(path);
  assert_int_equal(hf_scene_run(sc, dir, NULL, NULL, &tf, &stop), HF_OK);
  struct stat sb;
  assert_int_not_equal(stat(path, &sb), 0);
  /* the pair that reaches stop_dend is named (1 and 3 start closest: 2.2 apart) */
  assert_int_equal(hf_scene_set(sc, "stop_dend", "3.5"), HF_OK);
  assert_int_equal(hf_scene_run(sc, dir, NULL, NULL, &tf, &stop), HF_OK);
  assert_int_equal(stop, HF_STOP_EVENT);
  assert_int_equal(hf_scene_stop_pair(sc, &pi, &pj), HF_OK);
  hf_system *sys;
  assert_int_equal(hf_scene_build_system(sc, &sys), HF_OK);
  double best = INFINITY;
  size_t bi = 0, bj = 0;
  for (size_t i = 0; i < 3; i++)
    for (size_t j = i + 1; j < 3; j++) {
      double dd;
      assert_int_equal(hf_pair_end_distance(sys, i, j, &dd), HF_OK);
      if (dd < best) {
        best = dd;
        bi = i;
        bj = j;
      }
    }
  hf_system_destroy(&sys);
  assert_true(best < 3.5); /* stopped at t = 0 */
  assert_int_equal(pi, bi);
  assert_int_equal(pj, bj);
  snprintf(path, sizeof path, "%s/run.txt", dir);
  char *run = slurp(path), want[64];
  snprintf(want, sizeof want, "\nstop_pair = %zu %zu\n", bi + 1, bj + 1);
  assert_non_null(strstr(run, want));
  assert_non_null(strstr(run, "\nstop_reason = stop_dend\n"));
  assert_null(strstr(run, "warning = ")); /* the scene gives every paper value */
  assert_non_null(strstr(run, "\nfiber2_material = A=3\nfiber3_material = bead_weight=0.2 l0=1.2\n"));
  free(run);
  hf_scene_destroy(&sc);
  remove_run_dir(dir);
}

/* The default selection: all pairs up to 16 fibers, none above (pairs = all still writes them). */
static void test_pairs_default(void **state) {
  (void)state;
  char dir[] = "/tmp/hf_test_pairs_many_XXXXXX", path[4200];
  assert_non_null(mkdtemp(dir));
  snprintf(path, sizeof path, "%s/pairs.csv", dir);
  for (size_t nf = 16; nf <= 17; nf++)
    for (int all = 0; all < 2; all++) {
      hf_scene *sc;
      assert_int_equal(hf_scene_create(&sc), HF_OK);
      assert_int_equal(hf_scene_parse_string(sc, "mobility = rp\nt_end = 0\n", "many"), HF_OK);
      for (size_t f = 0; f < nf; f++) {
        char line[64];
        snprintf(line, sizeof line, "fiber 2 %zu 0 0 90 0\n", 3 * f);
        assert_int_equal(hf_scene_parse_string(sc, line, "many"), HF_OK);
      }
      if (all) assert_int_equal(hf_scene_set(sc, "pairs", "all"), HF_OK);
      remove(path);
      double tf;
      int stop;
      assert_int_equal(hf_scene_run(sc, dir, NULL, NULL, &tf, &stop), HF_OK);
      char *csv = slurp(path);
      if (nf == 17 && !all) {
        assert_null(csv);
      } else {
        size_t lines = 0;
        for (const char *q = csv; *q; q++) lines += *q == '\n';
        assert_int_equal(lines, 1 + nf * (nf - 1) / 2); /* header and one row per pair at t = 0 */
        free(csv);
      }
      hf_scene_destroy(&sc);
    }
  remove_run_dir(dir);
}

/* A resumed run continues pairs.csv where its checkpoint was: byte-identical
 * to the uninterrupted run's (rows after the checkpoint are cut and rewritten). */
static void test_pairs_resume(void **state) {
  (void)state;
  char dir[] = "/tmp/hf_test_pairs_resume_XXXXXX";
  assert_non_null(mkdtemp(dir));
  hf_scene *sc;
  assert_int_equal(hf_scene_create(&sc), HF_OK);
  assert_int_equal(hf_scene_parse_string(sc, three, "three"), HF_OK);
  assert_int_equal(hf_scene_set(sc, "t_end", "6"), HF_OK);
  assert_int_equal(hf_scene_set(sc, "dt_out", "0.5"), HF_OK);
  assert_int_equal(hf_scene_set(sc, "checkpoint_every", "2"), HF_OK);
  double tf;
  int stop;
  assert_int_equal(hf_scene_run(sc, dir, NULL, NULL, &tf, &stop), HF_OK);
  char path[4200];
  snprintf(path, sizeof path, "%s/pairs.csv", dir);
  char *full = slurp(path);
  /* the last checkpoint is at t = 6 (the end): resume from an earlier one by
   * running to t = 4.2 first (checkpoint at 4), then resuming to 6 */
  assert_int_equal(hf_scene_set(sc, "t_end", "4.2"), HF_OK);
  assert_int_equal(hf_scene_run(sc, dir, NULL, NULL, &tf, &stop), HF_OK);
  char *part = slurp(path);
  assert_true(strlen(part) < strlen(full));
  assert_int_equal(hf_scene_set(sc, "t_end", "6"), HF_OK);
  assert_int_equal(hf_scene_resume(sc, dir, NULL, NULL, &tf, &stop), HF_OK);
  char *resumed = slurp(path);
  assert_string_equal(resumed, full);
  free(full);
  free(part);
  free(resumed);
  hf_scene_destroy(&sc);
  remove_run_dir(dir);
}

/* Fibers of different materials in a run: ros34pw2 (implicit through the
 * per-fiber Jacobian) and dopri5 at a tight tolerance reach the same positions. */
static void test_materials_run(void **state) {
  (void)state;
  const char *text =
      "radius = 0.5\nviscosity = 0.3183098861837907\nbead_weight = 0.25\nk = 14.544\nA = 0.91809\nl0 = 1.01\n"
      "mobility = rp\nt_end = 20\n"
      "fiber 4 0 0 0 110 0\nfiber 6 0 -4 0 70 20 A=4 k=60 bead_weight=0.1666666667\n";
  double *x[2];
  size_t steps[2], jac = 0;
  for (int m = 0; m < 2; m++) {
    hf_scene *sc;
    hf_system *sys;
    hf_mobility *mob;
    hf_stepper *st;
    assert_int_equal(hf_scene_create(&sc), HF_OK);
    assert_int_equal(hf_scene_parse_string(sc, text, "run"), HF_OK);
    if (m == 1) {
      assert_int_equal(hf_scene_set(sc, "stepper", "dopri5"), HF_OK);
      assert_int_equal(hf_scene_set(sc, "rtol", "1e-10"), HF_OK);
      assert_int_equal(hf_scene_set(sc, "atol", "1e-12"), HF_OK);
    }
    assert_int_equal(hf_scene_build_system(sc, &sys), HF_OK);
    assert_int_equal(hf_scene_build_mobility(sc, &mob), HF_OK);
    assert_int_equal(hf_scene_build_stepper(sc, sys, mob, &st), HF_OK);
    double t = 0.0;
    assert_int_equal(hf_stepper_integrate(st, &t, 20.0, 20.0, NULL, NULL), HF_OK);
    x[m] = malloc(30 * sizeof(double));
    memcpy(x[m], hf_system_positions(sys), 30 * sizeof(double));
    steps[m] = hf_stepper_num_steps(st);
    if (m == 0) jac = hf_stepper_num_jacobian_evals(st);
    hf_stepper_destroy(&st);
    hf_mobility_destroy(&mob);
    hf_system_destroy(&sys);
    hf_scene_destroy(&sc);
  }
  double err = 0.0;
  for (int i = 0; i < 30; i++) err = fmax(err, fabs(x[0][i] - x[1][i]));
  print_message("two materials, 20 tau: ros34pw2 %zu steps (%zu Jacobians), dopri5 1e-10 %zu steps, max position difference %.3g\n",
                steps[0], jac, steps[1], err);
  assert_true(jac > 0);
  assert_true(steps[0] < steps[1]);
  assert_true(err < 1e-4);
  free(x[0]);
  free(x[1]);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_fd_two_materials),    cmocka_unit_test(test_per_fiber_forces),
      cmocka_unit_test(test_fene_message),        cmocka_unit_test(test_unset_params),
      cmocka_unit_test(test_scene_warnings),      cmocka_unit_test(test_scene_fiber_materials),
      cmocka_unit_test(test_pairs_csv),           cmocka_unit_test(test_pairs_resume),
      cmocka_unit_test(test_materials_run),       cmocka_unit_test(test_pairs_default),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
