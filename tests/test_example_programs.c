/* The example programs hf-paper and hf-bench (examples/paper, examples/bench):
 * their options and output folders, conclusions computed from the runs a
 * folder holds (synthetic runs: changing an input changes the sentence), and
 * gnuplot started without a shell (an output folder with a space and a quote). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "test_util.h"

/* Run a shell command; capture stdout into out (may be NULL); return the exit status. */
static int run(const char *cmd, char *out, size_t len) {
  FILE *p = popen(cmd, "r");
  assert_non_null(p);
  size_t n = 0, got;
  char tmp[4096];
  while ((got = fread(tmp, 1, sizeof tmp, p)) > 0)
    if (out && n + got < len) {
      memcpy(out + n, tmp, got);
      n += got;
    }
  if (out) out[n] = '\0';
  const int st = pclose(p);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static void slurp(const char *path, char *buf, size_t len) {
  FILE *f = fopen(path, "r");
  assert_non_null(f);
  const size_t n = fread(buf, 1, len - 1, f);
  buf[n] = '\0';
  fclose(f);
}

static void mkdir_p(const char *dir) {
  char cmd[1024];
  snprintf(cmd, sizeof cmd, "mkdir -p \"%s\"", dir);
  assert_int_equal(system(cmd), 0);
}

/* A synthetic observables.csv: the pair's centre falls at speed 250/t_fall
 * (so that it passes 250 d at t_fall); dH and dZ are bumps of height h and z
 * at t_peak (width 300 tau), dZ(t) ending at z_end after the bump. */
typedef struct synth {
  double t_fall, h, z, t_peak, z_end;
} synth;

static void write_run(const char *dir, synth s) {
  mkdir_p(dir);
  char path[1024];
  snprintf(path, sizeof path, "%s/observables.csv", dir);
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fprintf(f, "t,zc1,zc2,thetat1,thetat2,dH,dZ,dend\n");
  for (double t = 0.0; t <= 1700.0; t += 4.0) {
    const double z = -250.0 * t / s.t_fall, g = exp(-0.5 * pow((t - s.t_peak) / 300.0, 2));
    const double dz = s.z * g + (t > s.t_peak ? s.z_end * (1.0 - g) : 0.0);
    fprintf(f, "%g,%.9g,%.9g,10,20,%.9g,%.9g,3\n", t, z, z, s.h * g, dz);
  }
  fclose(f);
}

/* An unknown part is a usage error made before anything is written; --parts
 * pages runs nothing and writes the table from what the folder holds (here
 * nothing: every row "not reached", no figure script). */
static void test_paper_parts(void **state) {
  (void)state;
  static char out[16384];
  assert_int_equal(system("rm -rf hf_test_paper"), 0);
  assert_int_equal(run(HF_PAPER " --parts short,nonsense --out hf_test_paper 2>&1", out, sizeof out), 2);
  assert_non_null(strstr(out, "unknown part 'nonsense'"));
  assert_int_equal(access("hf_test_paper", F_OK), -1);
  assert_int_equal(run(HF_PAPER " --parts pages --out hf_test_paper 2>&1", out, sizeof out), 0);
  slurp("hf_test_paper/reproduction.md", out, sizeof out);
  assert_non_null(strstr(out, "| S1: time to fall 250 d | about 1400 tau | not reached |"));
  assert_null(strstr(out, "agree with")); /* no conclusion without runs */
  assert_int_equal(access("hf_test_paper/figures.gp", F_OK), -1);
  assert_int_equal(access("hf_test_paper/s2_readings.md", F_OK), -1);
  assert_int_equal(system("rm -rf hf_test_paper"), 0);
}

/* An output folder that cannot be made is refused before any run. */
static void test_unwritable_output(void **state) {
  (void)state;
  static char out[8192];
  FILE *f = fopen("hf_test_not_a_dir", "w");
  assert_non_null(f);
  fclose(f);
  const char *cmds[3] = {HF_BENCH " steppers --quick --out hf_test_not_a_dir/x 2>&1",
                         HF_BENCH " mobility --out hf_test_not_a_dir/x 2>&1",
                         HF_PAPER " --parts pages --out hf_test_not_a_dir/x 2>&1"};
  for (int i = 0; i < 3; i++) {
    assert_int_equal(run(cmds[i], out, sizeof out), 1);
    assert_non_null(strstr(out, "cannot write into hf_test_not_a_dir/x"));
    assert_null(strstr(out, "done")); /* no run was made */
  }
  remove("hf_test_not_a_dir");
  assert_int_equal(run(HF_BENCH " nonsense 2>&1", out, sizeof out), 2);
}

/* S2's readings page: the sentence about the printed condition and the
 * choice of reading follow the runs. */
static void test_s2_conclusion_follows_runs(void **state) {
  (void)state;
  static char out[16384];
  assert_int_equal(system("rm -rf hf_test_s2"), 0);
  /* as in the paper's runs: the printed condition peaks early at ~1.1 d and
   * stays there; the sign of phi gives ~2.2 d near 660 tau, back to ~0 */
  write_run("hf_test_s2/s2_readings/0", (synth){1258, 0, 1.1, 164, 1.0});
  write_run("hf_test_s2/s2_readings/1", (synth){1260, 0, 2.2, 660, 0.0});
  assert_int_equal(run(HF_PAPER " --parts pages --out hf_test_s2 2>&1", out, sizeof out), 0);
  slurp("hf_test_s2/s2_readings.md", out, sizeof out);
  assert_non_null(strstr(out, "is **phi2 = +45 (sign of phi)**"));
  assert_non_null(strstr(out, "(first row) peaks early, at 1.10 d (t = 164 tau), and does not come back"));
  assert_non_null(strstr(out, "may carry a different convention"));
  /* now the printed condition does what the paper says */
  write_run("hf_test_s2/s2_readings/0", (synth){1258, 0, 3.0, 600, 0.0});
  assert_int_equal(run(HF_PAPER " --parts pages --out hf_test_s2 2>&1", out, sizeof out), 0);
  slurp("hf_test_s2/s2_readings.md", out, sizeof out);
  assert_non_null(strstr(out, "is **as printed (phi2 = -45)**"));
  assert_non_null(strstr(out, "(first row) peaks at 3.00 d (t = 600 tau), and comes back"));
  assert_non_null(strstr(out, "The printed values are the closest reading"));
  assert_null(strstr(out, "different convention"));
  assert_int_equal(system("rm -rf hf_test_s2"), 0);
}

/* reproduction.md: "agree with" / "differ from" the paper and the S2
 * excursion sentence follow the short runs. */
static void test_reproduction_conclusion_follows_runs(void **state) {
  (void)state;
  static char out[32768];
  assert_int_equal(system("rm -rf hf_test_repro"), 0);
  /* within 1 % of the paper's fall times and maxima (S3 Delta H 20 d, S4 22 d and |dZ| 12 d) */
  write_run("hf_test_repro/short/S1", (synth){1400 * 1.01, 0, 0, 1000, 0});
  write_run("hf_test_repro/short/S2", (synth){1350 * 0.99, 0, 1.1, 164, 1.0});
  write_run("hf_test_repro/short/S3", (synth){1550, 20, 0, 1000, 0});
  write_run("hf_test_repro/short/S4", (synth){1550, 22, 12, 1000, 0});
  assert_int_equal(run(HF_PAPER " --parts pages --out hf_test_repro 2>&1", out, sizeof out), 0);
  slurp("hf_test_repro/reproduction.md", out, sizeof out);
  assert_non_null(strstr(out, "**Fall times and the S3/S4 separations** agree with"));
  assert_non_null(strstr(out, "agree with the paper's to within 10 % (they are at most\n1.0 % apart"));
  assert_non_null(strstr(out, "**S2's vertical excursion** is not there as printed: max |dZ| = 1.10 d"));
  /* S1 falls in 1000 tau, S2 has the paper's excursion */
  write_run("hf_test_repro/short/S1", (synth){1000, 0, 0, 1000, 0});
  write_run("hf_test_repro/short/S2", (synth){1350, 0, 2.9, 600, 0.0});
  assert_int_equal(run(HF_PAPER " --parts pages --out hf_test_repro 2>&1", out, sizeof out), 0);
  slurp("hf_test_repro/reproduction.md", out, sizeof out);
  assert_non_null(strstr(out, "**Fall times and the S3/S4 separations** differ from"));
  assert_non_null(strstr(out, "differ from the paper's by more than 10 % (they are at most\n28.6 % apart"));
  assert_non_null(strstr(out, "**S2's vertical excursion** is there as printed: max |dZ| = 2.90 d"));
  assert_int_equal(system("rm -rf hf_test_repro"), 0);
}

static int is_png(const char *path) {
  FILE *f = fopen(path, "rb");
  if (f == NULL) return 0;
  unsigned char m[4] = {0};
  const int ok = fread(m, 1, 4, f) == 4 && memcmp(m, "\x89PNG", 4) == 0;
  fclose(f);
  return ok;
}

/* gnuplot without a shell: an output folder with a space and a quote gets
 * the figures of hf-paper (from synthetic runs) and of hf-bench steppers. */
static void test_figures_in_odd_folder(void **state) {
  (void)state;
  if (system("gnuplot --version >/dev/null 2>&1") != 0) skip();
  static char out[16384];
  assert_int_equal(system("rm -rf \"hf_test a'b\""), 0);
  const char *s[4] = {"hf_test a'b/short/S1", "hf_test a'b/short/S2", "hf_test a'b/short/S3", "hf_test a'b/short/S4"};
  for (int k = 0; k < 4; k++) write_run(s[k], (synth){1400, 20, 3, 1000, 0});
  run(HF_PAPER " --parts pages --out \"hf_test a'b\" 2>&1", out, sizeof out); /* no snapshots: gnuplot stops there */
  assert_true(is_png("hf_test a'b/short_thetat.png"));
  assert_true(is_png("hf_test a'b/short_dH_dZ.png"));
  assert_int_equal(run(HF_BENCH " steppers --quick --out \"hf_test a'b/bench\" 2>&1", out, sizeof out), 0);
  assert_true(is_png("hf_test a'b/bench/accuracy-steppers.png"));
  assert_int_equal(system("rm -rf \"hf_test a'b\""), 0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_paper_parts),
      cmocka_unit_test(test_unwritable_output),
      cmocka_unit_test(test_s2_conclusion_follows_runs),
      cmocka_unit_test(test_reproduction_conclusion_follows_runs),
      cmocka_unit_test(test_figures_in_odd_folder),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
