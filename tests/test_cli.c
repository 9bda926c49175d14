/* The hydrofiber CLI: mobility output format and values, run outputs and the
 * stop event, options before and after the scene, help and error exits. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli.h"
#include "test_util.h"

/* Run a shell command; capture stdout into out (may be NULL); return the exit status. */
static int run(const char *cmd, char *out, size_t len) {
  FILE *p = popen(cmd, "r");
  assert_non_null(p);
  size_t n = 0;
  char tmp[4096];
  size_t got;
  while ((got = fread(tmp, 1, sizeof tmp, p)) > 0) {
    if (out && n + got < len) {
      memcpy(out + n, tmp, got);
      n += got;
    }
  }
  if (out) out[n] = '\0';
  int st = pclose(p);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static void test_mobility_one_bead(void **state) {
  (void)state;
  char out[4096];
  assert_int_equal(run("printf '# one bead\\n\\n 1 2 3 # here\\n' | " HF_CLI " mobility --radius 2 --viscosity 3", out, sizeof out), 0);
  double m[9];
  int k = 0;
  char *save = NULL;
  int lines = 0;
  for (char *line = strtok_r(out, "\n", &save); line; line = strtok_r(NULL, "\n", &save), lines++) {
    char *e = line;
    for (int j = 0; j < 3; j++) m[k++] = strtod(e, &e);
    while (*e == ' ') e++;
    assert_true(*e == '\0'); /* exactly three numbers a row */
  }
  assert_int_equal(lines, 3);
  for (int i = 0; i < 9; i++) assert_close(m[i], i % 4 == 0 ? 1.0 / (36 * T_PI) : 0.0, 1e-17);
}

static void test_mobility_two_beads_rp_and_free(void **state) {
  (void)state;
  char out[8192];
  char path[] = "/tmp/hf_pos_XXXXXX";
  int fd = mkstemp(path);
  assert_true(fd >= 0);
  FILE *f = fdopen(fd, "w");
  fprintf(f, "0 0 0\n0 0 3\n");
  fclose(f);
  char cmd[512];
  snprintf(cmd, sizeof cmd, HF_CLI " mobility %s", path); /* defaults: a = 0.5, eta = 1/pi */
  assert_int_equal(run(cmd, out, sizeof out), 0);
  double m[36];
  char *e = out;
  for (int i = 0; i < 36; i++) m[i] = strtod(e, &e);
  const double mu0 = 1.0 / (6 * T_PI * (1 / T_PI) * 0.5), q = 0.5 / 3.0;
  assert_close(m[0], mu0, 1e-16);
  assert_close(m[2 * 6 + 5], mu0 * (1.5 * q - q * q * q), 1e-16); /* z of bead 0 per Fz on bead 1 */
  assert_close(m[0 * 6 + 3], mu0 * (0.75 * q + 0.5 * q * q * q), 1e-16);
  snprintf(cmd, sizeof cmd, HF_CLI " mobility --model free %s", path);
  assert_int_equal(run(cmd, out, sizeof out), 0);
  e = out;
  for (int i = 0; i < 36; i++) m[i] = strtod(e, &e);
  assert_close(m[2 * 6 + 5], 0.0, 0);
  unlink(path);
}

static void test_mobility_multipole(void **state) {
  (void)state;
  static char out[65536];
  /* one bead, grand: Stokes drag and rotation; radius 2, viscosity 3 */
  assert_int_equal(run("printf '1 2 3\\n' | " HF_CLI " mobility --model multipole --order 4 --lubrication off --grand --radius 2 --viscosity 3", out, sizeof out), 0);
  double g[36];
  char *e = out;
  for (int i = 0; i < 36; i++) g[i] = strtod(e, &e);
  assert_close(g[0], 1.0 / (6 * T_PI * 3 * 2), 1e-15);
  assert_close(g[3 * 6 + 3], 1.0 / (8 * T_PI * 3 * 8), 1e-15);
  assert_close(g[3], 0.0, 1e-17);
  /* two beads at s = 2.01 (radius 1) with lubrication: the exact x11a, x12a of the
   * corrected reference row C1 of docs/reference-values.md (0.7836863, 0.7649675) */
  assert_int_equal(run("printf '0 0 0\\n0 0 2.01\\n' | " HF_CLI " mobility --model multipole --order 3 --lubrication on --radius 1 --viscosity 1", out, sizeof out), 0);
  double m[36];
  e = out;
  for (int i = 0; i < 36; i++) m[i] = strtod(e, &e);
  assert_close(6 * T_PI * m[2 * 6 + 2], 0.7836863, 1e-7);
  assert_close(6 * T_PI * m[2 * 6 + 5], 0.7649675, 1e-7);
  /* overlap: a clear error, no numbers */
  assert_int_equal(run("printf '0 0 0\\n0 0 0.5\\n' | " HF_CLI " mobility --model multipole 2>&1", out, sizeof out), 1);
  assert_non_null(strstr(out, "overlap"));
  assert_int_equal(run("printf '0 0 0\\n' | " HF_CLI " mobility --model rp --order 3 2>&1", out, sizeof out), 2);
  assert_int_equal(run("printf '0 0 0\\n' | " HF_CLI " mobility --model multipole --order 99 2>&1", out, sizeof out), 2);
  assert_int_equal(run("printf '0 0 0\\n' | " HF_CLI " mobility --model rp --grand 2>&1", out, sizeof out), 1);
}

static void test_mobility_errors(void **state) {
  (void)state;
  char out[256];
  assert_int_equal(run("printf '0 0 0\\n1 2\\n' | " HF_CLI " mobility 2>&1", out, sizeof out), 1);
  assert_non_null(strstr(out, "line 2"));
  assert_int_equal(run("printf '0 0 0 4\\n' | " HF_CLI " mobility 2>&1", out, sizeof out), 1);
  assert_int_equal(run("printf '0 0 nan\\n' | " HF_CLI " mobility 2>&1", out, sizeof out), 1);
  assert_int_equal(run("printf '' | " HF_CLI " mobility 2>&1", out, sizeof out), 1);
  assert_non_null(strstr(out, "no bead"));
  assert_int_equal(run("printf '0 0 0\\n' | " HF_CLI " mobility --model magic 2>&1", out, sizeof out), 2);
  assert_int_equal(run("printf '0 0 0\\n' | " HF_CLI " mobility --radius -1 2>&1", out, sizeof out), 2);
  assert_int_equal(run("printf '0 0 0\\n' | " HF_CLI " mobility --bogus 1 2>&1", out, sizeof out), 2);
  assert_int_equal(run(HF_CLI " mobility /nonexistent 2>&1", out, sizeof out), 1);
  assert_int_equal(run(HF_CLI " frobnicate 2>&1", out, sizeof out), 2);
}

static void test_help_everywhere(void **state) {
  (void)state;
  static char out[8192];
  const char *cmds[4] = {HF_CLI " --help", HF_CLI " mobility --help", HF_CLI " run --help", HF_CLI " demo --help"};
  for (int i = 0; i < 4; i++) {
    assert_int_equal(run(cmds[i], out, sizeof out), 0);
    assert_non_null(strstr(out, "usage"));
  }
  assert_int_equal(run(HF_CLI " run --help", out, sizeof out), 0);
  assert_non_null(strstr(out, "default 1600")); /* --help prints the defaults */
  assert_int_equal(run(HF_CLI " --version", out, sizeof out), 0);
  assert_non_null(strstr(out, "hydrofiber"));
}

/* hydrofiber paper: an unknown part is a usage error; --parts pages runs
 * nothing and writes the table from what the folder holds (here nothing:
 * every row "not reached", no figure script). */
static void test_paper_parts(void **state) {
  (void)state;
  static char out[8192];
  assert_int_equal(run(HF_CLI " paper --parts short,nonsense --out hf_test_paper 2>&1", out, sizeof out), 2);
  assert_non_null(strstr(out, "unknown part 'nonsense'"));
  assert_int_equal(access("hf_test_paper", F_OK), -1); /* refused before writing anything */
  assert_int_equal(run(HF_CLI " paper --parts pages --out hf_test_paper 2>&1", out, sizeof out), 0);
  FILE *f = fopen("hf_test_paper/reproduction.md", "r");
  assert_non_null(f);
  size_t n = fread(out, 1, sizeof out - 1, f);
  out[n] = '\0';
  fclose(f);
  assert_non_null(strstr(out, "| S1: time to fall 250 d | about 1400 tau | not reached |"));
  assert_int_equal(access("hf_test_paper/figures.gp", F_OK), -1);
  assert_int_equal(system("rm -rf hf_test_paper"), 0);
}

/* An output folder that cannot be made is refused before any run (the bench
 * pages are written after minutes of runs). */
static void test_unwritable_output(void **state) {
  (void)state;
  static char out[8192];
  FILE *f = fopen("hf_test_not_a_dir", "w");
  assert_non_null(f);
  fclose(f);
  const char *cmds[4] = {HF_CLI " bench steppers --quick --out hf_test_not_a_dir/x 2>&1",
                         HF_CLI " bench mobility --out hf_test_not_a_dir/x 2>&1",
                         HF_CLI " paper --parts pages --out hf_test_not_a_dir/x 2>&1",
                         HF_CLI " demo --out hf_test_not_a_dir/x 2>&1"};
  for (int i = 0; i < 4; i++) {
    assert_int_equal(run(cmds[i], out, sizeof out), 1);
    assert_non_null(strstr(out, "cannot write into hf_test_not_a_dir/x"));
    assert_null(strstr(out, "bench: ")); /* no run was made */
  }
  remove("hf_test_not_a_dir");
}

/* Last row of a CSV column. */
static double last_value(const char *csv, const char *col, size_t *rows) {
  FILE *f = fopen(csv, "r");
  assert_non_null(f);
  char line[8192];
  assert_non_null(fgets(line, sizeof line, f));
  int idx = -1, c = 0;
  for (char *s = NULL, *tok = strtok_r(line, ",\n", &s); tok; tok = strtok_r(NULL, ",\n", &s), c++)
    if (strcmp(tok, col) == 0) idx = c;
  assert_true(idx >= 0);
  double v = NAN;
  *rows = 0;
  while (fgets(line, sizeof line, f)) {
    c = 0;
    for (char *s = NULL, *tok = strtok_r(line, ",\n", &s); tok; tok = strtok_r(NULL, ",\n", &s), c++)
      if (c == idx) v = strtod(tok, NULL);
    (*rows)++;
  }
  fclose(f);
  return v;
}

static void test_run_options_and_stop(void **state) {
  (void)state;
  char dir[] = "/tmp/hf_cli_XXXXXX";
  assert_non_null(mkdtemp(dir));
  char cmd[1024], csv[600], out[2048];
  /* options after and before the scene; command line beats scene file */
  snprintf(cmd, sizeof cmd, HF_CLI " run --t-end 2 %s/examples/scenes/S1.scene --out %s/a --dt-out 0.5 2>&1", HF_SOURCE_DIR, dir);
  assert_int_equal(run(cmd, out, sizeof out), 0);
  snprintf(csv, sizeof csv, "%s/a/observables.csv", dir);
  size_t rows;
  assert_close(last_value(csv, "t", &rows), 2.0, 0);
  assert_int_equal(rows, 5);
  /* the stop event: the end beads of S1 approach from 4 d */
  snprintf(cmd, sizeof cmd, HF_CLI " run %s/examples/scenes/S1.scene --out %s/b --stop-dend 3.99 --trajectory 2>&1", HF_SOURCE_DIR, dir);
  assert_int_equal(run(cmd, out, sizeof out), 0);
  snprintf(csv, sizeof csv, "%s/b/observables.csv", dir);
  assert_close(last_value(csv, "dend", &rows), 3.99, 1e-9);
  const double tstop = last_value(csv, "t", &rows);
  assert_true(tstop > 1.0 && tstop < 20.0 && tstop != floor(tstop));
  snprintf(csv, sizeof csv, "%s/b/trajectory.xyz", dir);
  FILE *f = fopen(csv, "r");
  assert_non_null(f);
  fclose(f);
  /* bad option values and a malformed scene name the problem */
  snprintf(cmd, sizeof cmd, HF_CLI " run %s/examples/scenes/S1.scene --out %s/c --rtol abc 2>&1", HF_SOURCE_DIR, dir);
  assert_int_equal(run(cmd, out, sizeof out), 2);
  assert_non_null(strstr(out, "rtol"));
  snprintf(cmd, sizeof cmd, "printf 'k = 1\\nfiber 4 0 0\\n' > %s/bad.scene && " HF_CLI " run %s/bad.scene 2>&1", dir, dir);
  assert_int_equal(run(cmd, out, sizeof out), 1);
  assert_non_null(strstr(out, "bad.scene:2:"));
  assert_int_equal(run(HF_CLI " run 2>&1", out, sizeof out), 2);
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  assert_int_equal(system(cmd), 0);
}

static void test_positions_parser(void **state) {
  (void)state;
  double *x;
  size_t n;
  char err[128];
  const char ok[] = "1 2 3\n\n# c\n4e0 -5 6.5   \n";
  assert_int_equal(cli_parse_positions(ok, sizeof ok - 1, &x, &n, err, sizeof err), 0);
  assert_int_equal(n, 2);
  assert_true(x[3] == 4.0 && x[5] == 6.5);
  free(x);
  const char nul[] = "1 2 3\n4 5\0 6\n";
  assert_int_equal(cli_parse_positions(nul, sizeof nul - 1, &x, &n, err, sizeof err), -1);
  assert_non_null(strstr(err, "line 2"));
  const char inf[] = "1 2 inf\n";
  assert_int_equal(cli_parse_positions(inf, sizeof inf - 1, &x, &n, err, sizeof err), -1);
  const char junk[] = "1 2 3x\n";
  assert_int_equal(cli_parse_positions(junk, sizeof junk - 1, &x, &n, err, sizeof err), -1);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_mobility_one_bead), cmocka_unit_test(test_mobility_two_beads_rp_and_free),
      cmocka_unit_test(test_mobility_errors),   cmocka_unit_test(test_help_everywhere),
      cmocka_unit_test(test_mobility_multipole),   cmocka_unit_test(test_paper_parts),
      cmocka_unit_test(test_unwritable_output),
      cmocka_unit_test(test_run_options_and_stop), cmocka_unit_test(test_positions_parser),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
