/* hydrofiber run --checkpoint-every / --resume, as a user would use them: a
 * run killed with SIGKILL loses at most one checkpoint interval, and resumed
 * it writes the same observables.csv, trajectory.xyz, final.scene and run.txt
 * (but for its cpu_seconds line) as a run that was never interrupted. */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "hydrofiber.h"
#include "test_util.h"

#define T_CK 2.0    /* checkpoint interval */
#define DT_OUT 0.5  /* output interval */
#define T_END "12"  /* the end of the compared runs */

static void sleep_ms(long ms) {
  struct timespec ts = {ms / 1000, (ms % 1000) * 1000000L};
  nanosleep(&ts, NULL);
}

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Start `hydrofiber run S1 --out DIR --t-end T [--resume]` with the options of
 * this test, output to DIR.log; returns the pid. */
static pid_t start_run(const char *dir, const char *t_end, int resume) {
  char scene[1024], log[512];
  snprintf(scene, sizeof scene, "%s/examples/scenes/S1.scene", HF_SOURCE_DIR);
  snprintf(log, sizeof log, "%s.log", dir);
  const pid_t pid = fork();
  assert_true(pid >= 0);
  if (pid == 0) {
    if (freopen(log, resume ? "a" : "w", stderr) == NULL || freopen("/dev/null", "w", stdout) == NULL) _exit(127);
    char every[32], dtout[32];
    snprintf(every, sizeof every, "%g", T_CK);
    snprintf(dtout, sizeof dtout, "%g", DT_OUT);
    execl(HF_CLI, HF_CLI, "run", scene, "--out", dir, "--t-end", t_end, "--dt-out", dtout,
          "--checkpoint-every", every, "--trajectory", resume ? "--resume" : NULL, (char *)NULL);
    _exit(127);
  }
  return pid;
}

static int wait_exit(pid_t pid) {
  int st;
  assert_int_equal(waitpid(pid, &st, 0), pid);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static int exists(const char *path) {
  struct stat sb;
  return stat(path, &sb) == 0;
}

static char *slurp(const char *path, long *n) {
  FILE *f = fopen(path, "rb");
  if (f == NULL) return NULL;
  fseek(f, 0, SEEK_END);
  *n = ftell(f);
  fseek(f, 0, SEEK_SET);
  char *b = malloc((size_t)*n + 1);
  assert_non_null(b);
  assert_int_equal(fread(b, 1, (size_t)*n, f), (size_t)*n);
  b[*n] = '\0';
  fclose(f);
  return b;
}

/* Time of the last complete row of observables.csv (-1: no row yet). */
static double last_row_time(const char *dir) {
  char path[512];
  snprintf(path, sizeof path, "%s/observables.csv", dir);
  long n;
  char *s = slurp(path, &n);
  if (s == NULL) return -1.0;
  double t = -1.0;
  long end = n;
  while (end > 0 && s[end - 1] != '\n') end--; /* drop a partial row */
  if (end > 0) {
    long b = end - 1;
    while (b > 0 && s[b - 1] != '\n') b--;
    if (s[b] != 't') t = strtod(s + b, NULL); /* not the header */
  }
  free(s);
  return t;
}

/* The time stored in DIR/checkpoint, read back through the API. */
static double checkpoint_time(const char *dir) {
  char scene[1024], path[512];
  snprintf(scene, sizeof scene, "%s/examples/scenes/S1.scene", HF_SOURCE_DIR);
  snprintf(path, sizeof path, "%s/checkpoint", dir);
  hf_scene *sc;
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st;
  assert_int_equal(hf_scene_create(&sc), HF_OK);
  assert_int_equal(hf_scene_load_file(sc, scene), HF_OK);
  assert_int_equal(hf_scene_build_system(sc, &sys), HF_OK);
  assert_int_equal(hf_scene_build_mobility(sc, &mob), HF_OK);
  assert_int_equal(hf_scene_build_stepper(sc, sys, mob, &st), HF_OK);
  double t = -1.0;
  const int rc = hf_stepper_load_checkpoint(st, &t, path);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
  hf_scene_destroy(&sc);
  return rc == HF_OK ? t : -1.0;
}

static void expect_same(const char *d1, const char *d2, const char *name, int skip_cpu) {
  char p1[512], p2[512];
  snprintf(p1, sizeof p1, "%s/%s", d1, name);
  snprintf(p2, sizeof p2, "%s/%s", d2, name);
  long n1, n2;
  char *a = slurp(p1, &n1), *b = slurp(p2, &n2);
  assert_non_null(a);
  assert_non_null(b);
  if (skip_cpu) { /* run.txt: the CPU time is the one line that may differ */
    char *s[2] = {a, b};
    for (int i = 0; i < 2; i++) {
      char *c = strstr(s[i], "\ncpu_seconds = ");
      assert_non_null(c);
      char *e = strchr(c + 1, '\n');
      memmove(c, e, strlen(e) + 1);
    }
    n1 = (long)strlen(a);
    n2 = (long)strlen(b);
  }
  if (n1 != n2 || memcmp(a, b, (size_t)n1) != 0) fail_msg("%s differs between %s and %s", name, d1, d2);
  free(a);
  free(b);
}

/* Every output of the two runs the same (run.txt but for its CPU time). */
static void expect_same_run(const char *d1, const char *d2) {
  expect_same(d1, d2, "observables.csv", 0);
  expect_same(d1, d2, "trajectory.xyz", 0);
  expect_same(d1, d2, "final.scene", 0);
  expect_same(d1, d2, "run.txt", 1);
}

static void test_sigkill_and_resume(void **state) {
  (void)state;
  char dir[] = "/tmp/hf_cli_ckpt_XXXXXX";
  assert_non_null(mkdtemp(dir));
  char killed[128], full[128], ck[160];
  snprintf(killed, sizeof killed, "%s/killed", dir);
  snprintf(full, sizeof full, "%s/full", dir);
  snprintf(ck, sizeof ck, "%s/checkpoint", killed);

  /* Runs far longer than the test, killed three times, each once a newer
   * checkpoint exists and a row after it was written (so that the resume has
   * rows to cut), each resumed from the last checkpoint. */
  double prev = 0.0;
  for (int round = 0; round < 3; round++) {
    const pid_t pid = start_run(killed, "100000", round > 0);
    const double t0 = now();
    double tck = -1.0;
    int alive = 1;
    while (now() - t0 < 120.0) {
      int st;
      if (waitpid(pid, &st, WNOHANG) == pid) {
        alive = 0;
        break;
      }
      if (exists(ck) && tck <= prev) tck = checkpoint_time(killed);
      if (tck > prev && last_row_time(killed) > tck) break;
      sleep_ms(2);
    }
    assert_true(alive);
    assert_int_equal(kill(pid, SIGKILL), 0);
    int wst;
    assert_int_equal(waitpid(pid, &wst, 0), pid);
    assert_true(WIFSIGNALED(wst) && WTERMSIG(wst) == SIGKILL);

    /* at most one interval (and a step: checkpoints are taken at the end of
     * the first step after each multiple of T) lost: the last row is within
     * about T of the checkpoint (a newer checkpoint may have replaced the one
     * seen above) */
    tck = checkpoint_time(killed);
    const double tlast = last_row_time(killed);
    fprintf(stderr, "round %d: killed with the checkpoint at t = %g, the last row at t = %g\n", round, tck,
            tlast);
    assert_true(tck > prev);
    assert_true(tlast >= tck);
    assert_true(tlast - tck <= 2 * T_CK);
    prev = tck;
  }
  assert_true(prev < atof(T_END)); /* else the comparison below would be vacuous */
  char tmp[200];
  snprintf(tmp, sizeof tmp, "%s.tmp", ck);
  if (exists(tmp)) fprintf(stderr, "(killed while writing %s; the resume ignores it)\n", tmp);

  /* resume to T_END (t_end may change on resume), and the same run uninterrupted */
  assert_int_equal(wait_exit(start_run(killed, T_END, 1)), 0);
  assert_int_equal(wait_exit(start_run(full, T_END, 0)), 0);
  expect_same_run(killed, full);
  assert_true(last_row_time(full) == atof(T_END));

  /* refusals: another scene setting, no checkpoint */
  char scene[1024], cmd[2048], log[600];
  snprintf(scene, sizeof scene, "%s/examples/scenes/S1.scene", HF_SOURCE_DIR);
  snprintf(log, sizeof log, "%s/refused.log", dir);
  snprintf(cmd, sizeof cmd, HF_CLI " run %s --out %s --t-end " T_END " --dt-out 0.5 --trajectory --rtol 1e-7 --resume 2> %s",
           scene, killed, log);
  int rc = system(cmd);
  assert_true(WIFEXITED(rc) && WEXITSTATUS(rc) == 1);
  long n;
  char *msg = slurp(log, &n);
  assert_non_null(msg);
  assert_non_null(strstr(msg, "another scene"));
  free(msg);
  snprintf(cmd, sizeof cmd, HF_CLI " run %s --out %s/none --resume 2> %s", scene, dir, log);
  rc = system(cmd);
  assert_true(WIFEXITED(rc) && WEXITSTATUS(rc) == 1);
  msg = slurp(log, &n);
  assert_non_null(msg);
  assert_non_null(strstr(msg, "cannot resume"));
  free(msg);
  /* the refused resumes changed nothing */
  expect_same(killed, full, "observables.csv", 0);

  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  assert_int_equal(system(cmd), 0);
}

/* The value of KEY in DIR/run.txt (static buffer; "" when absent). */
static const char *run_key(const char *dir, const char *key) {
  static char val[256];
  char path[512], line[1024];
  snprintf(path, sizeof path, "%s/run.txt", dir);
  FILE *f = fopen(path, "r");
  val[0] = '\0';
  const size_t kl = strlen(key);
  while (f && fgets(line, sizeof line, f))
    if (strncmp(line, key, kl) == 0 && strncmp(line + kl, " = ", 3) == 0) {
      snprintf(val, sizeof val, "%s", line + kl + 3);
      val[strcspn(val, "\n")] = '\0';
    }
  if (f) fclose(f);
  return val;
}

/* SIGTERM (batch schedulers, timeout) and SIGINT (Ctrl-C): the run ends after
 * its current step with run.txt (stop_reason = signal), final.scene and a
 * checkpoint at that step's end, exit 128 + N; --resume continues it to the
 * same files as an uninterrupted run. */
static void test_signals_and_resume(void **state) {
  (void)state;
  char dir[] = "/tmp/hf_cli_sig_XXXXXX";
  assert_non_null(mkdtemp(dir));
  char sig[128], full[128], ck[160], path[200];
  snprintf(sig, sizeof sig, "%s/sig", dir);
  snprintf(full, sizeof full, "%s/full", dir);
  snprintf(ck, sizeof ck, "%s/checkpoint", sig);
  const int sigs[2] = {SIGTERM, SIGINT};
  double prev = -1.0;
  for (int round = 0; round < 2; round++) {
    const pid_t pid = start_run(sig, "100000", round > 0);
    const double t0 = now();
    /* a row beyond the last checkpoint, so that the signal's own checkpoint is newer */
    while (now() - t0 < 120.0 && !(last_row_time(sig) > prev + 1.0)) sleep_ms(2);
    assert_int_equal(kill(pid, sigs[round]), 0);
    assert_int_equal(wait_exit(pid), 128 + sigs[round]);
    assert_string_equal(run_key(sig, "stop_reason"), "signal");
    char want[16];
    snprintf(want, sizeof want, "%d", sigs[round]);
    assert_string_equal(run_key(sig, "interrupt"), want);
    const double tf = atof(run_key(sig, "t_final"));
    snprintf(path, sizeof path, "%s/final.scene", sig);
    assert_true(exists(path));
    /* the checkpoint is the state the run stopped at, and no row is lost */
    assert_true(checkpoint_time(sig) == tf);
    assert_true(last_row_time(sig) <= tf && last_row_time(sig) > tf - DT_OUT - 1e-9);
    fprintf(stderr, "signal %d: stopped at t = %.17g\n", sigs[round], tf);
    assert_true(tf > prev);
    prev = tf;
  }
  assert_true(prev < atof(T_END));
  assert_int_equal(wait_exit(start_run(sig, T_END, 1)), 0);
  assert_int_equal(wait_exit(start_run(full, T_END, 0)), 0);
  expect_same_run(sig, full);
  char cmd[300];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  assert_int_equal(system(cmd), 0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_sigkill_and_resume),
      cmocka_unit_test(test_signals_and_resume),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
