/* The hydrofiber CLI: mobility output format and values, run outputs and the
 * stop event, options before and after the scene, help and error exits. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli.h"
#include "test_util.h"

/* ASan reserves far more address space than ulimit -v allows */
#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define HF_TEST_ASAN 1
#endif
#endif
#ifndef HF_TEST_ASAN
#define HF_TEST_ASAN 0
#endif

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

static void write_tmp(char *path, const char *text) {
  int fd = mkstemp(path);
  assert_true(fd >= 0);
  FILE *f = fdopen(fd, "w");
  assert_non_null(f);
  fputs(text, f);
  fclose(f);
}

/* --apply FORCES: velocities equal to the matrix times the forces, for every
 * solver; --apply with --grand and a wrong number of forces are errors. */
static void test_mobility_apply(void **state) {
  (void)state;
  static char out[65536];
  char pos[] = "/tmp/hf_pos_XXXXXX", frc[] = "/tmp/hf_frc_XXXXXX", bad[] = "/tmp/hf_bad_XXXXXX";
  write_tmp(pos, "0 0 0\n1.02 0 0\n0.3 1.4 0.2\n-1 -0.5 1.3\n");
  write_tmp(frc, "# forces\n0 0 -1\n0.5 0 -1\n0 0.2 -1\n-0.1 0 -2\n");
  write_tmp(bad, "0 0 -1\n");
  char cmd[1024];
  snprintf(cmd, sizeof cmd, HF_CLI " mobility --model multipole %s", pos);
  assert_int_equal(run(cmd, out, sizeof out), 0);
  double M[144], f[12] = {0, 0, -1, 0.5, 0, -1, 0, 0.2, -1, -0.1, 0, -2}, ref[12];
  char *e = out;
  for (int i = 0; i < 144; i++) M[i] = strtod(e, &e);
  for (int i = 0; i < 12; i++) {
    ref[i] = 0.0;
    for (int j = 0; j < 12; j++) ref[i] += M[12 * i + j] * f[j];
  }
  const char *solvers[] = {"dense", "iterative", "auto"};
  for (int k = 0; k < 3; k++) {
    snprintf(cmd, sizeof cmd, HF_CLI " mobility --model multipole --solver %s --apply %s %s", solvers[k], frc, pos);
    assert_int_equal(run(cmd, out, sizeof out), 0);
    e = out;
    int lines = 0;
    for (char *c = out; *c; c++) lines += *c == '\n';
    assert_int_equal(lines, 4);
    for (int i = 0; i < 12; i++) assert_close(strtod(e, &e), ref[i], 1e-8 * 0.4);
  }
  snprintf(cmd, sizeof cmd, HF_CLI " mobility --model multipole --solver iterative --solver-tolerance 1e-12 --apply %s %s",
           frc, pos);
  assert_int_equal(run(cmd, out, sizeof out), 0);
  e = out;
  for (int i = 0; i < 12; i++) assert_close(strtod(e, &e), ref[i], 1e-11 * 0.4);
  const char *badtol[] = {"0.5", "0", "-1e-6", "abc"};
  for (int k = 0; k < 4; k++) {
    snprintf(cmd, sizeof cmd, HF_CLI " mobility --model multipole --solver-tolerance %s %s 2>&1", badtol[k], pos);
    assert_int_equal(run(cmd, out, sizeof out), 2);
    assert_true(strstr(out, "solver tolerance") != NULL || strstr(out, "--solver-tolerance") != NULL);
  }
  snprintf(cmd, sizeof cmd, HF_CLI " mobility --model rp --solver iterative --apply %s %s", frc, pos);
  assert_int_equal(run(cmd, out, sizeof out), 0); /* accepted and ignored by rp */
  snprintf(cmd, sizeof cmd, HF_CLI " mobility --model multipole --apply %s --grand %s 2>&1", frc, pos);
  assert_int_equal(run(cmd, out, sizeof out), 2);
  snprintf(cmd, sizeof cmd, HF_CLI " mobility --model multipole --apply %s %s 2>&1", bad, pos);
  assert_int_equal(run(cmd, out, sizeof out), 1);
  assert_non_null(strstr(out, "1 forces for 4 beads"));
  snprintf(cmd, sizeof cmd, HF_CLI " mobility --model multipole --solver fast %s 2>&1", pos);
  assert_int_equal(run(cmd, out, sizeof out), 2);
  snprintf(cmd, sizeof cmd, HF_CLI " mobility --model multipole --apply /nonexistent/forces %s 2>&1", pos);
  assert_int_equal(run(cmd, out, sizeof out), 1);
  remove(pos);
  remove(frc);
  remove(bad);
}

/* --threads N: the same printed velocities for any N (36 beads: 3 blocks of the
 * pair tiling); out-of-range or non-integer counts are usage errors. */
static void test_mobility_threads(void **state) {
  (void)state;
  static char out1[16384], out2[16384];
  char pos[] = "/tmp/hf_tpos_XXXXXX", frc[] = "/tmp/hf_tfrc_XXXXXX", text[4096], ftext[4096];
  size_t lp = 0, lf = 0;
  for (int i = 0; i < 36; i++) { /* a 6 x 6 x 1 grid, spacing 1.5 (radius 0.5), slightly perturbed */
    lp += (size_t)snprintf(text + lp, sizeof text - lp, "%g %g %g\n", 1.5 * (i % 6) + 0.01 * (i % 5), 1.5 * (i / 6), 0.1 * (i % 3));
    lf += (size_t)snprintf(ftext + lf, sizeof ftext - lf, "%g 0 -1\n", 0.1 * (i % 7) - 0.3);
  }
  write_tmp(pos, text);
  write_tmp(frc, ftext);
  char cmd[1024];
  snprintf(cmd, sizeof cmd, HF_CLI " mobility --model multipole --solver iterative --apply %s %s", frc, pos);
  assert_int_equal(run(cmd, out1, sizeof out1), 0);
  snprintf(cmd, sizeof cmd, HF_CLI " mobility --model multipole --solver iterative --threads 2 --apply %s %s", frc, pos);
  assert_int_equal(run(cmd, out2, sizeof out2), 0);
  assert_string_equal(out1, out2);
  snprintf(cmd, sizeof cmd, HF_CLI " mobility --model multipole --solver iterative --threads=3 --apply %s %s", frc, pos);
  assert_int_equal(run(cmd, out2, sizeof out2), 0);
  assert_string_equal(out1, out2);
  snprintf(cmd, sizeof cmd, HF_CLI " mobility --model rp --threads 2 %s", pos);
  assert_int_equal(run(cmd, out2, sizeof out2), 0); /* accepted and ignored by rp */
  const char *bad[] = {"0", "-1", "1.5", "257", "two"};
  for (int k = 0; k < 5; k++) {
    snprintf(cmd, sizeof cmd, HF_CLI " mobility --model multipole --threads %s %s 2>&1", bad[k], pos);
    assert_int_equal(run(cmd, out2, sizeof out2), 2);
    assert_non_null(strstr(out2, "--threads"));
  }
  remove(pos);
  remove(frc);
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

/* The paper and the benchmarks moved to example programs (hf-paper, hf-bench):
 * the installed tool says where, with a usage error. An output folder that
 * cannot be made is refused before any run. */
static void test_moved_commands_and_unwritable_output(void **state) {
  (void)state;
  static char out[8192];
  assert_int_equal(run(HF_CLI " paper --out hf_test_paper 2>&1", out, sizeof out), 2);
  assert_non_null(strstr(out, "hf-paper"));
  assert_int_equal(run(HF_CLI " bench steppers 2>&1", out, sizeof out), 2);
  assert_non_null(strstr(out, "hf-bench"));
  assert_int_equal(access("hf_test_paper", F_OK), -1);
  FILE *f = fopen("hf_test_not_a_dir", "w");
  assert_non_null(f);
  fclose(f);
  assert_int_equal(run(HF_CLI " demo --out hf_test_not_a_dir/x 2>&1", out, sizeof out), 1);
  assert_non_null(strstr(out, "cannot write into hf_test_not_a_dir/x"));
  remove("hf_test_not_a_dir");
}

/* gnuplot is started without a shell: an output folder with a space and a
 * quote gets its figures (through a shell, 'cd '...' && gnuplot' broke on the
 * quote and no figure was made). */
static void test_demo_figures_odd_folder(void **state) {
  (void)state;
  if (system("gnuplot --version >/dev/null 2>&1") != 0) skip();
  static char out[8192];
  assert_int_equal(system("rm -rf \"hf_test_demo a'b\""), 0);
  assert_int_equal(run(HF_CLI " demo --t-end 8 --mobility rp --out \"hf_test_demo a'b\" 2>&1", out, sizeof out), 0);
  assert_non_null(strstr(out, "figures:"));
  const char *figs[3] = {"hf_test_demo a'b/thetat.png", "hf_test_demo a'b/dZ.png", "hf_test_demo a'b/S4/observables.png"};
  for (int i = 0; i < 3; i++) {
    FILE *f = fopen(figs[i], "rb");
    assert_non_null(f);
    unsigned char magic[4] = {0};
    assert_int_equal(fread(magic, 1, 4, f), 4);
    assert_memory_equal(magic, "\x89PNG", 4);
    fclose(f);
  }
  assert_int_equal(system("rm -rf \"hf_test_demo a'b\""), 0);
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

/* Run `hydrofiber run` on a scene text in dir (scene file NAME.scene, output
 * dir/NAME) with extra options; stderr into out; the exit status. */
static int run_scene_text(const char *dir, const char *name, const char *text, const char *opts, char *out,
                          size_t len) {
  char path[600], cmd[2048];
  snprintf(path, sizeof path, "%s/%s.scene", dir, name);
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fputs(text, f);
  fclose(f);
  snprintf(cmd, sizeof cmd, HF_CLI " run %s --out %s/%s %s 2>&1", path, dir, name, opts);
  return run(cmd, out, len);
}

static void rm_dir(const char *dir) {
  char cmd[700];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  assert_int_equal(system(cmd), 0);
}

static int dir_has(const char *dir, const char *name, const char *file) {
  char path[700];
  snprintf(path, sizeof path, "%s/%s/%s", dir, name, file);
  return access(path, F_OK) == 0;
}

/* A previous run's files are never replaced without --overwrite or --resume;
 * --overwrite removes only them; final.scene says how to continue it. */
static void test_previous_run_kept(void **state) {
  (void)state;
  char dir[] = "/tmp/hf_cli_prev_XXXXXX";
  assert_non_null(mkdtemp(dir));
  static char out[8192];
  char cmd[2048], csv[600], mine[600];
  const char *scene = "mobility = rp\nt_end = 2\nfiber 4 0 0 0 90 0\nfiber 4 5 0 0 90 0\n";
  assert_int_equal(run_scene_text(dir, "a", scene, "", out, sizeof out), 0);
  snprintf(csv, sizeof csv, "%s/a/observables.csv", dir);
  size_t rows;
  last_value(csv, "t", &rows);
  assert_int_equal(rows, 3);
  /* the same command again: refused, naming both options, nothing changed */
  assert_int_equal(run_scene_text(dir, "a", "mobility = rp\nt_end = 1\nfiber 4 0 0 0 90 0\n", "", out, sizeof out), 2);
  assert_non_null(strstr(out, "--resume"));
  assert_non_null(strstr(out, "--overwrite"));
  assert_non_null(strstr(out, "observables.csv"));
  last_value(csv, "t", &rows);
  assert_int_equal(rows, 3);
  /* final.scene into the same folder, as the old help suggested: refused */
  snprintf(cmd, sizeof cmd, HF_CLI " run %s/a/final.scene --out %s/a --t-end 3 2>&1", dir, dir);
  assert_int_equal(run(cmd, out, sizeof out), 2);
  last_value(csv, "t", &rows);
  assert_int_equal(rows, 3);
  /* final.scene as printed: says what to do instead of doing nothing */
  snprintf(cmd, sizeof cmd, HF_CLI " run %s/a/final.scene --out %s/cont 2>&1", dir, dir);
  assert_int_equal(run(cmd, out, sizeof out), 2);
  assert_non_null(strstr(out, "--t-end"));
  snprintf(cmd, sizeof cmd, HF_CLI " run %s/a/final.scene --out %s/cont --t-end 3 2>&1", dir, dir);
  assert_int_equal(run(cmd, out, sizeof out), 0);
  snprintf(csv, sizeof csv, "%s/cont/observables.csv", dir);
  assert_close(last_value(csv, "t", &rows), 3.0, 0);
  /* --overwrite with an invalid scene: refused, the previous run kept */
  assert_int_equal(run_scene_text(dir, "a", "mobility = rp\nt_end = 1\nfiber 4 0 0 0 90 0\nfiber 4 0 0 0 90 0\n",
                                  "--overwrite", out, sizeof out), 1);
  snprintf(csv, sizeof csv, "%s/a/observables.csv", dir);
  last_value(csv, "t", &rows);
  assert_int_equal(rows, 3);
  /* --overwrite: the run's files replaced, the user's own file kept */
  snprintf(mine, sizeof mine, "%s/a/mine.txt", dir);
  FILE *f = fopen(mine, "w");
  assert_non_null(f);
  fclose(f);
  assert_int_equal(run_scene_text(dir, "a", "mobility = rp\nt_end = 1\nfiber 4 0 0 0 90 0\n", "--overwrite", out, sizeof out), 0);
  snprintf(csv, sizeof csv, "%s/a/observables.csv", dir);
  last_value(csv, "t", &rows);
  assert_int_equal(rows, 2);
  assert_int_equal(access(mine, F_OK), 0);
  /* an existing empty folder, or one with other files only, is fine */
  snprintf(cmd, sizeof cmd, "mkdir %s/empty && touch %s/empty/notes.txt", dir, dir);
  assert_int_equal(system(cmd), 0);
  assert_int_equal(run_scene_text(dir, "empty", scene, "", out, sizeof out), 0);
  assert_int_equal(run_scene_text(dir, "empty", scene, "--resume --overwrite", out, sizeof out), 2);
  rm_dir(dir);
}

/* Progress reaches logs (stderr not a terminal): t, steps, the stop distance
 * against its threshold, an ETA saying what it assumes; no "ETA 0.0 s". */
static void test_progress_in_logs(void **state) {
  (void)state;
  char dir[] = "/tmp/hf_cli_prog_XXXXXX";
  assert_non_null(mkdtemp(dir));
  static char out[1 << 16];
  char cmd[2048];
  /* S1's end beads approach from 4 d */
  snprintf(cmd, sizeof cmd, HF_CLI " run %s/examples/scenes/S1.scene --mobility rp --out %s/p --stop-dend 3.99 --progress-every 0 2>&1",
           HF_SOURCE_DIR, dir);
  assert_int_equal(run(cmd, out, sizeof out), 0);
  assert_non_null(strstr(out, ": t = "));
  assert_non_null(strstr(out, " steps, dend "));
  assert_non_null(strstr(out, "(stops at 3.99)"));
  assert_non_null(strstr(out, "ETA not known yet")); /* the first steps: no number yet */
  assert_null(strstr(out, "ETA 0.0 s"));
  assert_null(strstr(out, "\r"));
  assert_int_equal(run_scene_text(dir, "q", "fiber 4 0 0 0 90 0\n", "--progress-every -1", out, sizeof out), 2);
  rm_dir(dir);
}

/* Output that would fill the disk is refused up front with its size; ordinary output is not. */
static void test_output_size(void **state) {
  (void)state;
  char dir[] = "/tmp/hf_cli_size_XXXXXX";
  assert_non_null(mkdtemp(dir));
  static char out[8192];
  const char *scene = "mobility = rp\nt_end = 2\nfiber 4 0 0 0 90 0\nfiber 4 5 0 0 90 0\n";
  assert_int_equal(run_scene_text(dir, "tiny", scene, "--dt-out 1e-9", out, sizeof out), 2);
  assert_non_null(strstr(out, "2e+09 rows"));
  assert_non_null(strstr(out, "GB"));
  assert_non_null(strstr(out, "--force-output"));
  assert_false(dir_has(dir, "tiny", "observables.csv"));
  /* 100 000 rows (about 30 MB) are ordinary */
  assert_int_equal(run_scene_text(dir, "ok", scene, "--dt-out 1e-5 --t-end 1", out, sizeof out), 0);
  char csv[600];
  snprintf(csv, sizeof csv, "%s/ok/observables.csv", dir);
  size_t rows;
  assert_close(last_value(csv, "t", &rows), 1.0, 1e-12);
  assert_int_equal(rows, 100001);
  rm_dir(dir);
}

/* The newcomer battery's rows that pointed the wrong way. */
static void test_battery_messages(void **state) {
  (void)state;
  char dir[] = "/tmp/hf_cli_batt_XXXXXX";
  assert_non_null(mkdtemp(dir));
  static char out[8192];
  char cmd[2048];
  const char *base = "mobility = rp\nt_end = 2\n";
  char scene[1024];
#define SCENE(lines) (snprintf(scene, sizeof scene, "%s%s", base, lines), scene)
  /* invalid initial states: exit 1, named (1-based), no outputs */
  assert_int_equal(run_scene_text(dir, "same", SCENE("fiber 4 0 0 0 90 0\nfiber 4 0 0 0 90 0\n"), "", out, sizeof out), 1);
  assert_non_null(strstr(out, "fiber 1 bead 1 and fiber 2 bead 1 coincide"));
  assert_false(dir_has(dir, "same", "observables.csv"));
  assert_int_equal(run_scene_text(dir, "same0", SCENE("fiber 4 0 0 0 90 0\nfiber 4 0 0 0 90 0\n"), "--gap-floor 0", out, sizeof out), 1);
  assert_non_null(strstr(out, "coincide"));
  assert_int_equal(run_scene_text(dir, "ov", SCENE("fiber 4 0 0 0 90 0\nfiber 4 0 0.3 0 90 0\n"), "", out, sizeof out), 1);
  assert_non_null(strstr(out, "below the gap floor"));
  assert_null(strstr(out, "stopped at the gap floor"));
  assert_int_equal(run_scene_text(dir, "ovmp", SCENE("fiber 4 0 0 0 90 0\nfiber 4 0 0.3 0 90 0\n"),
                                  "--gap-floor 0 --mobility multipole", out, sizeof out), 1);
  assert_non_null(strstr(out, "multipole model needs separate spheres"));
  assert_non_null(strstr(out, "fiber 1 bead 1 and fiber 2 bead 1"));
  /* Rotne-Prager is defined for overlapping beads: allowed without a gap floor */
  assert_int_equal(run_scene_text(dir, "ovrp", SCENE("fiber 4 0 0 0 90 0\nfiber 4 0 0.3 0 90 0\n"), "--gap-floor 0", out, sizeof out), 0);
  assert_int_equal(run_scene_text(dir, "far", SCENE("fiber 4 1e200 0 0 90 0\n"), "", out, sizeof out), 1);
  assert_non_null(strstr(out, "fiber 1 bead 1 has a coordinate of 1e+200: too large"));
  assert_false(dir_has(dir, "far", "observables.csv"));
  assert_int_equal(run_scene_text(dir, "bond", SCENE("beads 3\n0 0 0\n1.01 0 0\n2.06 0 0\n"), "", out, sizeof out), 1);
  assert_non_null(strstr(out, "bond between beads 2 and 3 of fiber 1 (from 1) has length 1.05"));
  /* parameters named for what they are */
  assert_int_equal(run_scene_text(dir, "rad", SCENE("radius = 1e308\nfiber 4 0 0 0 90 0\n"), "", out, sizeof out), 1);
  assert_non_null(strstr(out, "radius = 1e+308 is too large"));
  assert_int_equal(run_scene_text(dir, "bw", SCENE("bead_weight = 1e308\nfiber 4 0 0 0 90 0\n"), "", out, sizeof out), 1);
  assert_non_null(strstr(out, "bead_weight = 1e+308"));
  assert_null(strstr(out, "step size"));
  assert_false(dir_has(dir, "bw", "run.txt"));
  /* files and folders */
  snprintf(cmd, sizeof cmd, "mkdir %s/d.scene && " HF_CLI " run %s/d.scene --out %s/x 2>&1", dir, dir, dir);
  assert_int_equal(run(cmd, out, sizeof out), 1);
  assert_non_null(strstr(out, "Is a directory"));
  assert_int_equal(run_scene_text(dir, "full", SCENE("fiber 4 0 0 0 90 0\n"), "--out /dev/full", out, sizeof out), 1);
  assert_non_null(strstr(out, "'/dev/full'"));
  assert_non_null(strstr(out, "not a directory"));
  assert_null(strstr(out, "File exists"));
  assert_int_equal(run(HF_CLI " mobility /nonexistent/pos.txt 2>&1", out, sizeof out), 1);
  assert_non_null(strstr(out, "hydrofiber mobility: cannot open /nonexistent/pos.txt"));
  snprintf(cmd, sizeof cmd, HF_CLI " mobility %s/d.scene 2>&1", dir);
  assert_int_equal(run(cmd, out, sizeof out), 1);
  assert_non_null(strstr(out, "hydrofiber mobility:"));
  assert_non_null(strstr(out, "Is a directory"));
  /* a finite 1e308 is not called non-finite */
  assert_int_equal(run("echo '1e308 0 0' | " HF_CLI " mobility --model multipole 2>&1", out, sizeof out), 1);
  assert_null(strstr(out, "non-finite"));
  assert_non_null(strstr(out, "cannot be resolved"));
#if !defined(__SANITIZE_ADDRESS__) && !HF_TEST_ASAN
  /* a stepper that does not fit says how much it needs and what needs none
   * (2 GB of address space; ros34pw2 needs 2.6 GB for 3000 beads) */
  snprintf(cmd, sizeof cmd, "ulimit -v 2000000 && printf 'mobility = rp\\nt_end = 0.01\\nfiber 3000 0 0 0 90 0\\n' > %s/big.scene && "
           "OPENBLAS_NUM_THREADS=1 " HF_CLI " run %s/big.scene --out %s/big 2>&1", dir, dir, dir);
  assert_int_equal(run(cmd, out, sizeof out), 1);
  assert_non_null(strstr(out, "2.59 GB"));
  assert_non_null(strstr(out, "--stepper dopri5"));
#endif
#undef SCENE
  rm_dir(dir);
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
      cmocka_unit_test(test_mobility_multipole),   cmocka_unit_test(test_mobility_apply), cmocka_unit_test(test_mobility_threads),
      cmocka_unit_test(test_moved_commands_and_unwritable_output),
      cmocka_unit_test(test_demo_figures_odd_folder),
      cmocka_unit_test(test_run_options_and_stop), cmocka_unit_test(test_positions_parser),
      cmocka_unit_test(test_previous_run_kept),    cmocka_unit_test(test_output_size),
      cmocka_unit_test(test_battery_messages),     cmocka_unit_test(test_progress_in_logs),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
