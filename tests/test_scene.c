/* Scenes: parsing valid and malformed text (every error names its line),
 * overrides, building, running (the output files and their rows), resuming. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "hydrofiber.h"
#include "test_util.h"

static const char *good =
    "# a comment\n"
    "radius = 0.5\n"
    "viscosity = 0.3183098861837907   # 1/pi\n"
    "bead_weight = 0.25\n"
    "k = 14.544\nA = 0.91809\nl0 = 1.01\n"
    "\n"
    "fiber 4 0 0 0 110 0\n"
    "beads 2\n"
    "  0 -4 0\n"
    "\n"
    "  0 -4 1.01\n"
    "t_end = 5\n";

/* reals come back as the shortest decimal that reads back exactly */
static void test_get_shortest_real(void **state) {
  (void)state;
  hf_scene *sc;
  assert_int_equal(hf_scene_create(&sc), HF_OK);
  char v[64];
  assert_int_equal(hf_scene_get(sc, "rtol", v, sizeof v), HF_OK);
  assert_string_equal(v, "1e-06");
  assert_int_equal(hf_scene_set(sc, "A", "0.91809"), HF_OK);
  assert_int_equal(hf_scene_get(sc, "A", v, sizeof v), HF_OK);
  assert_string_equal(v, "0.91809");
  assert_int_equal(hf_scene_get(sc, "t_end", v, sizeof v), HF_OK);
  assert_string_equal(v, "1600");
  assert_int_equal(hf_scene_set(sc, "t_end", "2.5e20"), HF_OK);
  assert_int_equal(hf_scene_get(sc, "t_end", v, sizeof v), HF_OK);
  assert_string_equal(v, "2.5e+20");
  const double third = 1.0 / 3.0;
  char set[64];
  snprintf(set, sizeof set, "%.17g", third);
  assert_int_equal(hf_scene_set(sc, "k", set), HF_OK);
  assert_int_equal(hf_scene_get(sc, "k", v, sizeof v), HF_OK);
  assert_true(strtod(v, NULL) == third);
  hf_scene_destroy(&sc);
}

static void test_parse_valid(void **state) {
  (void)state;
  hf_scene *sc;
  assert_int_equal(hf_scene_create(&sc), HF_OK);
  assert_int_equal(hf_scene_parse_string(sc, good, "good"), HF_OK);
  assert_int_equal(hf_scene_num_fibers(sc), 2);
  char v[64];
  assert_int_equal(hf_scene_get(sc, "t_end", v, sizeof v), HF_OK);
  assert_string_equal(v, "5");
  assert_int_equal(hf_scene_get(sc, "mobility", v, sizeof v), HF_OK);
  assert_string_equal(v, "multipole");
  assert_int_equal(hf_scene_get(sc, "t_end", v, 1), HF_EDIM);
  assert_int_equal(hf_scene_get(sc, "nokey", v, sizeof v), HF_EINVAL);
  hf_system *sys;
  assert_int_equal(hf_scene_build_system(sc, &sys), HF_OK);
  assert_int_equal(hf_system_num_beads(sys), 6);
  assert_int_equal(hf_system_num_potentials(sys), 3);
  double theta, phi;
  hf_fiber_angles(sys, 0, &theta, &phi);
  assert_close(theta, 110 * T_PI / 180, 1e-14);
  assert_close(hf_system_positions(sys)[17], 1.01, 0);
  hf_system_destroy(&sys);
  hf_scene_destroy(&sc);
  assert_null(sc);
}

typedef struct bad_case {
  const char *text;
  const char *line; /* expected "name:LINE:" prefix */
  const char *words;
} bad_case;

static void test_parse_errors_name_the_line(void **state) {
  (void)state;
  const bad_case cases[] = {
      {"radius = 0.5\nradius = -1\n", "t:2:", "> 0"},
      {"radius = abc\n", "t:1:", "finite number"},
      {"\n\nfoo = 1\n", "t:3:", "unknown key 'foo'"},
      {"k = 1 2\n", "t:1:", "exactly one value"},
      {"fiber 4 0 0 0 110\n", "t:1:", "fiber N xc yc zc theta phi"},
      {"fiber 0 0 0 0 110 0\n", "t:1:", "bead count"},
      {"fiber 2.5 0 0 0 110 0\n", "t:1:", "bead count"},
      {"fiber 4 0 nan 0 110 0\n", "t:1:", "not a finite number"},
      {"beads 2\n0 0 0\n", "t:2:", "end of input"},
      {"beads 2\n0 0 0\n1 1\n", "t:3:", "bead line"},
      {"beads x\n", "t:1:", "beads N"},
      {"mobility = magic\n", "t:1:", "known: multipole, rp"},
      {"stepper = leap\n", "t:1:", "unknown stepper"},
      {"trajectory = 2\n", "t:1:", "0 or 1"},
      {"wobble 3\n", "t:1:", "unknown statement"},
      {" = 3\n", "t:1:", "key = value"},
      {"t_end = 1e999\n", "t:1:", "finite number"},
  };
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    hf_scene *sc;
    hf_scene_create(&sc);
    hf_scene_set(sc, "t_end", "7");
    int rc = hf_scene_parse_string(sc, cases[i].text, "t");
    if (rc == HF_OK) fail_msg("case %zu parsed: %s", i, cases[i].text);
    const char *msg;
    hf_scene_last_error(sc, &msg);
    if (strncmp(msg, cases[i].line, strlen(cases[i].line)) != 0 || strstr(msg, cases[i].words) == NULL)
      fail_msg("case %zu: message '%s' lacks '%s' / '%s'", i, msg, cases[i].line, cases[i].words);
    /* the scene is unchanged on error */
    char v[64];
    hf_scene_get(sc, "t_end", v, sizeof v);
    assert_string_equal(v, "7");
    assert_int_equal(hf_scene_num_fibers(sc), 0);
    hf_scene_destroy(&sc);
  }
}

static void test_load_file_errors(void **state) {
  (void)state;
  hf_scene *sc;
  hf_scene_create(&sc);
  const char *msg;
  assert_int_equal(hf_scene_load_file(sc, "/nonexistent/x.scene"), HF_EIO);
  hf_scene_last_error(sc, &msg);
  assert_non_null(strstr(msg, "/nonexistent/x.scene"));
  char path[] = "/tmp/hf_scene_XXXXXX";
  int fd = mkstemp(path);
  assert_true(fd >= 0);
  const char bad[] = "radius = 0.5\nl0 = 1.01\nl0 = =\n";
  assert_int_equal(write(fd, bad, sizeof bad - 1), (ssize_t)(sizeof bad - 1));
  close(fd);
  assert_int_equal(hf_scene_load_file(sc, path), HF_EPARSE);
  hf_scene_last_error(sc, &msg);
  char want[64];
  snprintf(want, sizeof want, "%s:3:", path);
  assert_non_null(strstr(msg, want));
  unlink(path);
  /* building needs fibers and a sensible window */
  hf_system *sys;
  assert_int_equal(hf_scene_build_system(sc, &sys), HF_EINVAL);
  assert_null(sys);
  hf_scene_parse_string(sc, "fiber 2 0 0 0 90 0\nl0 = 0.9\n", "s");
  assert_int_equal(hf_scene_build_system(sc, &sys), HF_EINVAL);
  hf_scene_last_error(sc, &msg);
  assert_non_null(strstr(msg, "window"));
  assert_int_equal(hf_scene_set(sc, "nokey", "1"), HF_EINVAL);
  assert_int_equal(hf_scene_set(sc, "rtol", "-1"), HF_EINVAL);
  hf_scene_destroy(&sc);
}

/* Read a CSV: header fields and the value of column `col` in every row. */
static size_t read_column(const char *path, const char *col, double *out, size_t max, char *header, size_t hlen) {
  FILE *f = fopen(path, "r");
  assert_non_null(f);
  char line[8192];
  assert_non_null(fgets(line, sizeof line, f));
  snprintf(header, hlen, "%s", line);
  int idx = -1, c = 0;
  for (char *s = NULL, *tok = strtok_r(line, ",\n", &s); tok; tok = strtok_r(NULL, ",\n", &s), c++)
    if (strcmp(tok, col) == 0) idx = c;
  assert_true(idx >= 0);
  size_t n = 0;
  while (fgets(line, sizeof line, f) && n < max) {
    c = 0;
    for (char *s = NULL, *tok = strtok_r(line, ",\n", &s); tok; tok = strtok_r(NULL, ",\n", &s), c++)
      if (c == idx) out[n] = strtod(tok, NULL);
    n++;
  }
  fclose(f);
  return n;
}

static void test_run_and_resume(void **state) {
  (void)state;
  char dir[] = "/tmp/hf_run_XXXXXX";
  assert_non_null(mkdtemp(dir));
  hf_scene *sc;
  hf_scene_create(&sc);
  assert_int_equal(hf_scene_parse_string(sc,
                                         "fiber 4 0 0 0 110 0\nfiber 4 0 -4 0 110 0\n"
                                         "t_end = 2.5\ndt_out = 0.5\ntrajectory = 1\n",
                                         "s"),
                   HF_OK);
  double tf;
  int stop;
  assert_int_equal(hf_scene_run(sc, dir, NULL, NULL, &tf, &stop), HF_OK);
  assert_true(tf == 2.5);
  assert_int_equal(stop, HF_STOP_TEND);
  char path[1024], header[8192];
  double t[16];
  snprintf(path, sizeof path, "%s/observables.csv", dir);
  size_t n = read_column(path, "t", t, 16, header, sizeof header);
  assert_int_equal(n, 6);
  for (size_t i = 0; i < n; i++) assert_true(t[i] == 0.5 * (double)i);
  assert_non_null(strstr(header, "t,xc1,yc1,zc1,xc2,yc2,zc2,theta1,phi1,theta2,phi2,thetat1,thetat2,dH,dZ,dtheta,dend"));
  double dZ[16];
  read_column(path, "dZ", dZ, 16, header, sizeof header);
  assert_close(dZ[5], 0.0, 1e-12);
  /* run.txt records what was run; trajectory.xyz has one frame per row */
  snprintf(path, sizeof path, "%s/run.txt", dir);
  FILE *f = fopen(path, "r");
  assert_non_null(f);
  char buf[8192];
  size_t len = fread(buf, 1, sizeof buf - 1, f);
  buf[len] = '\0';
  fclose(f);
  assert_non_null(strstr(buf, "library_version = "));
  assert_non_null(strstr(buf, "stepper_name = ros34pw2"));
  assert_non_null(strstr(buf, "mobility_model = multipole"));
  assert_non_null(strstr(buf, "rtol"));
  assert_non_null(strstr(buf, "multipole_order = 3"));
  assert_non_null(strstr(buf, "lubrication_on = 1"));
  snprintf(path, sizeof path, "%s/trajectory.xyz", dir);
  f = fopen(path, "r");
  assert_non_null(f);
  int frames = 0;
  while (fgets(buf, sizeof buf, f))
    if (strncmp(buf, "Time=", 5) == 0) frames++;
  fclose(f);
  assert_int_equal(frames, 6);
  /* resume from final.scene to t = 5, compare with one uninterrupted run */
  hf_scene *res, *full;
  hf_scene_create(&res);
  snprintf(path, sizeof path, "%s/final.scene", dir);
  assert_int_equal(hf_scene_load_file(res, path), HF_OK);
  hf_scene_set(res, "t_end", "5");
  hf_scene_set(res, "trajectory", "0");
  char dir2[600];
  snprintf(dir2, sizeof dir2, "%s/resumed", dir);
  assert_int_equal(hf_scene_run(res, dir2, NULL, NULL, &tf, NULL), HF_OK);
  assert_true(tf == 5.0);
  snprintf(path, sizeof path, "%s/observables.csv", dir2);
  n = read_column(path, "t", t, 16, header, sizeof header);
  assert_int_equal(n, 6); /* 2.5 (the start, a multiple of dt_out) ... 5.0 */
  assert_true(t[0] == 2.5 && t[5] == 5.0);
  double z1[16], z2[16];
  read_column(path, "zc1", z1, 16, header, sizeof header);
  hf_scene_create(&full);
  hf_scene_parse_string(full, "fiber 4 0 0 0 110 0\nfiber 4 0 -4 0 110 0\nt_end = 5\ndt_out = 0.5\n", "s");
  char dir3[600];
  snprintf(dir3, sizeof dir3, "%s/full", dir);
  assert_int_equal(hf_scene_run(full, dir3, NULL, NULL, &tf, NULL), HF_OK);
  /* output nobody asked for is not written */
  snprintf(path, sizeof path, "%s/trajectory.xyz", dir3);
  assert_null(fopen(path, "r"));
  snprintf(path, sizeof path, "%s/observables.csv", dir3);
  n = read_column(path, "zc1", z2, 16, header, sizeof header);
  assert_int_equal(n, 11);
  /* not bit-identical (the restart forgets the step-size history) but within tolerance */
  assert_close(z1[5], z2[10], 1e-7);
  hf_scene_destroy(&res);
  hf_scene_destroy(&full);
  hf_scene_destroy(&sc);
  char cmd[700];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  assert_int_equal(system(cmd), 0);
}

/* One fiber: no pair columns. */
static void test_single_fiber_columns(void **state) {
  (void)state;
  char dir[] = "/tmp/hf_one_XXXXXX";
  assert_non_null(mkdtemp(dir));
  hf_scene *sc;
  hf_scene_create(&sc);
  hf_scene_parse_string(sc, "fiber 4 0 0 0 110 0\nt_end = 1\nmobility = rp\n", "s");
  assert_int_equal(hf_scene_run(sc, dir, NULL, NULL, NULL, NULL), HF_OK);
  char path[64], header[8192];
  double t[4];
  snprintf(path, sizeof path, "%s/observables.csv", dir);
  read_column(path, "t", t, 4, header, sizeof header);
  assert_string_equal(header, "t,xc1,yc1,zc1,theta1,phi1,thetat1\n");
  hf_scene_destroy(&sc);
  char cmd[64];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  assert_int_equal(system(cmd), 0);
}

static int stop_progress(double t, double t_end, void *ud) {
  (void)t_end;
  (void)ud;
  return t > 1.0;
}

static void test_run_failures(void **state) {
  (void)state;
  hf_scene *sc;
  hf_scene_create(&sc);
  hf_scene_parse_string(sc, "fiber 4 0 0 0 110 0\nt_end = 3\n", "s");
  assert_int_equal(hf_scene_run(sc, "/proc/no/such/dir", NULL, NULL, NULL, NULL), HF_EIO);
  char dir[] = "/tmp/hf_run_XXXXXX";
  assert_non_null(mkdtemp(dir));
  assert_int_equal(hf_scene_run(sc, dir, stop_progress, NULL, NULL, NULL), HF_EUSER);
  /* a fixed-step stepper without dt is refused with a message */
  hf_scene_set(sc, "stepper", "rk4");
  assert_int_equal(hf_scene_run(sc, dir, NULL, NULL, NULL, NULL), HF_EINVAL);
  const char *msg;
  hf_scene_last_error(sc, &msg);
  assert_non_null(strstr(msg, "dt"));
  hf_scene_destroy(&sc);
  char cmd[64];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  assert_int_equal(system(cmd), 0);
}

static void test_shipped_scenes(void **state) {
  (void)state;
  const char *names[5] = {"S1", "S2", "S3", "S4", "single"};
  for (int i = 0; i < 5; i++) {
    char path[512];
    snprintf(path, sizeof path, "%s/examples/scenes/%s.scene", HF_SOURCE_DIR, names[i]);
    hf_scene *sc;
    hf_scene_create(&sc);
    if (hf_scene_load_file(sc, path) != HF_OK) {
      const char *msg;
      hf_scene_last_error(sc, &msg);
      fail_msg("%s", msg);
    }
    hf_system *sys;
    assert_int_equal(hf_scene_build_system(sc, &sys), HF_OK);
    assert_int_equal(hf_system_num_fibers(sys), i < 4 ? 2 : 1);
    hf_system_destroy(&sys);
    hf_scene_destroy(&sc);
  }
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_parse_valid),
      cmocka_unit_test(test_get_shortest_real),    cmocka_unit_test(test_parse_errors_name_the_line),
      cmocka_unit_test(test_load_file_errors), cmocka_unit_test(test_run_and_resume),
      cmocka_unit_test(test_run_failures),   cmocka_unit_test(test_shipped_scenes),
      cmocka_unit_test(test_single_fiber_columns),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
