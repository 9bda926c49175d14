/* libFuzzer target: the scene parser on arbitrary bytes. On success the scene
 * is read back key by key, written out, built into a system (its forces,
 * energy and observables evaluated), a mobility and a stepper, and one step is
 * taken. Everything must fail cleanly or give finite numbers.
 *
 * A scene can ask for a huge system ("fiber 1000000 ..." many times): inputs
 * whose fiber and bead lines add up to more than MAX_BEADS beads are skipped
 * before parsing, so that the fuzzer explores the parser rather than malloc. */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hydrofiber.h"

#define MAX_INPUT 8192
#define MAX_BEADS 256
#define MAX_STEP_BEADS 32

#define CHECK(cond)                                                     \
  do {                                                                  \
    if (!(cond)) {                                                      \
      fprintf(stderr, "fuzz_scene: check failed: %s (line %d)\n", #cond, __LINE__); \
      abort();                                                          \
    }                                                                   \
  } while (0)

/* Upper bound of the beads the text asks for: every line whose first word is
 * "fiber" or "beads" counts its second word (as strtod reads it). */
static double requested_beads(const char *s) {
  double total = 0;
  while (*s) {
    const char *eol = strchr(s, '\n');
    size_t n = eol ? (size_t)(eol - s) : strlen(s);
    char line[64];
    size_t m = n < sizeof line - 1 ? n : sizeof line - 1;
    memcpy(line, s, m);
    line[m] = '\0';
    char *p = line;
    while (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\v' || *p == '\f') p++;
    if ((strncmp(p, "fiber", 5) == 0 || strncmp(p, "beads", 5) == 0) && p[5] != '\0' && strchr(" \t\r\v\f", p[5])) {
      double v = strtod(p + 6, NULL);
      total += (isfinite(v) && v > 0) ? v : 0;
      if (n >= sizeof line - 1) total += 1e9; /* a long line: count it as big */
    }
    s += n + (eol ? 1 : 0);
  }
  return total;
}

/* Known issues (tests/fuzz/known_issues/README.md): observables overflow for
 * beads near +-DBL_MAX, and hf_system_add_straight_fiber can make non-finite
 * beads. The finiteness of observables is checked only when every coordinate
 * is below this size. */
#ifndef HF_FUZZ_HUGE_COORD
#define HF_FUZZ_HUGE_COORD INFINITY /* the issues are fixed: no coordinate is exempt */
#endif

static int has_huge(const double *x, size_t n) {
  for (size_t i = 0; i < n; i++)
    if (!(fabs(x[i]) < HF_FUZZ_HUGE_COORD)) return 1;
  return 0;
}

/* Known issue (tests/fuzz/known_issues/README.md): subnormal values do not
 * round-trip through hf_scene_get / hf_scene_set. */
#ifndef HF_FUZZ_STRICT_SUBNORMAL
#define HF_FUZZ_STRICT_SUBNORMAL 1 /* fixed: subnormal values read back */
#endif

static int is_subnormal_text(const char *s) {
  char *end;
  double v = strtod(s, &end);
  return end != s && v != 0.0 && fabs(v) < DBL_MIN;
}

static void check_finite(const double *x, size_t n) {
  for (size_t i = 0; i < n; i++) CHECK(isfinite(x[i]));
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size > MAX_INPUT) return 0;
  char *text = malloc(size + 1);
  if (text == NULL) return 0;
  memcpy(text, data, size);
  text[size] = '\0'; /* the parser reads a C string: stop at the first NUL */
  if (requested_beads(text) > MAX_BEADS) {
    free(text);
    return 0;
  }
  hf_scene *sc = NULL;
  CHECK(hf_scene_create(&sc) == HF_OK);
  int rc = hf_scene_parse_string(sc, text, "fuzz");
  const char *msg = NULL;
  if (rc != HF_OK) {
    CHECK(rc == HF_EPARSE || rc == HF_ENOMEM);
    CHECK(hf_scene_last_error(sc, &msg) == rc && msg != NULL && strncmp(msg, "fuzz:", 5) == 0);
    CHECK(hf_scene_num_fibers(sc) == 0); /* unchanged on failure */
    hf_scene_destroy(&sc);
    free(text);
    return 0;
  }
  static const char *keys[] = {"radius", "viscosity", "bead_weight", "k", "l0", "A", "delta", "stretching",
                               "t_start", "t_end", "dt_out", "stop_dend", "mobility", "order", "lubrication",
                               "stepper", "rtol", "atol", "dt", "trajectory"};
  char buf[128], order[128] = "3", mobility[128] = "";
  for (size_t i = 0; i < sizeof keys / sizeof keys[0]; i++) {
    rc = hf_scene_get(sc, keys[i], buf, sizeof buf);
    CHECK(rc == HF_OK || rc == HF_EINVAL);
    /* what a key reads back as must parse again */
    if (rc == HF_OK && !(is_subnormal_text(buf) && !HF_FUZZ_STRICT_SUBNORMAL)) CHECK(hf_scene_set(sc, keys[i], buf) == HF_OK);
  }
  hf_scene_get(sc, "order", order, sizeof order);
  hf_scene_get(sc, "mobility", mobility, sizeof mobility);
  CHECK(hf_scene_write_file(sc, "/dev/null") == HF_OK);

  hf_system *sys = NULL;
  rc = hf_scene_build_system(sc, &sys);
  if (rc == HF_OK) {
    const size_t n = hf_system_num_beads(sys);
    CHECK(n <= MAX_BEADS && hf_system_num_fibers(sys) == hf_scene_num_fibers(sc));
    double *f = malloc((3 * n + 1) * sizeof *f), e;
    CHECK(f != NULL);
    if (hf_system_forces(sys, 0.0, NULL, f) == HF_OK) check_finite(f, 3 * n);
    if (hf_system_energy(sys, NULL, &e) == HF_OK) CHECK(isfinite(e));
    free(f);
    const int huge = n > 0 && has_huge(hf_system_positions(sys), 3 * n);
    for (size_t k = 0; k < hf_system_num_fibers(sys) && k < 4; k++) {
      double c[3], th, ph, tt;
      const int crc = hf_fiber_centre(sys, k, c);
      CHECK(crc == HF_OK || crc == HF_EDOMAIN);
      if (crc == HF_OK) check_finite(c, 3);
      if (hf_fiber_angles(sys, k, &th, &ph) == HF_OK) CHECK(huge || (isfinite(th) && isfinite(ph)));
      if (hf_fiber_theta_tilde(sys, k, &tt) == HF_OK) CHECK(huge || isfinite(tt));
      if (k > 0) {
        double dH, dZ, dth, dend, r[4];
        if (hf_pair_separation(sys, 0, k, &dH, &dZ, &dth) == HF_OK) CHECK(huge || (isfinite(dH) && isfinite(dZ) && isfinite(dth)));
        if (hf_pair_end_distance(sys, 0, k, &dend) == HF_OK) CHECK(huge || isfinite(dend));
        if (hf_pair_aligned_residuals(sys, 0, k, r) == HF_OK && !huge) check_finite(r, 4);
      }
    }
    /* a step, on small systems with cheap mobility models */
    hf_mobility *mob = NULL;
    const int cheap = strcmp(mobility, "multipole") != 0 || atoi(order) <= 2;
    if (n <= MAX_STEP_BEADS && cheap && hf_scene_build_mobility(sc, &mob) == HF_OK) {
      hf_stepper *st = NULL;
      if (hf_scene_build_stepper(sc, sys, mob, &st) == HF_OK) {
        double t = 0;
        CHECK(hf_stepper_set_max_steps(st, 20) == HF_OK);
        CHECK(hf_stepper_set_dt_limits(st, 1e-6, 0) == HF_OK);
        rc = hf_stepper_step(st, &t, 1.0);
        if (rc == HF_OK) {
          CHECK(t > 0 && t <= 1.0);
          check_finite(hf_system_positions(sys), 3 * n);
        } else {
          CHECK(hf_stepper_last_error(st, &msg) == rc && msg != NULL);
        }
        hf_stepper_destroy(&st);
      }
      hf_mobility_destroy(&mob);
    }
    hf_system_destroy(&sys);
  } else {
    CHECK(sys == NULL);
    CHECK(hf_scene_last_error(sc, &msg) == rc && msg != NULL);
  }
  hf_scene_destroy(&sc);
  free(text);
  return 0;
}
