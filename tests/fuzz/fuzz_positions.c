/* libFuzzer target: the positions reader of `hydrofiber mobility`
 * (cli_parse_positions, lib/cli/positions.c) on arbitrary bytes; on success
 * with a few beads, the Rotne-Prager-Yamakawa mobility matrix of the result,
 * which must be finite and symmetric. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "hydrofiber.h"

#define MAX_MATRIX_BEADS 24

#define CHECK(cond)                                                     \
  do {                                                                  \
    if (!(cond)) {                                                      \
      fprintf(stderr, "fuzz_positions: check failed: %s (line %d)\n", #cond, __LINE__); \
      abort();                                                          \
    }                                                                   \
  } while (0)

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  double *x = (double *)&x; /* must be overwritten */
  size_t n = 12345;
  char err[256];
  err[0] = '\0';
  int rc = cli_parse_positions((const char *)data, size, &x, &n, err, sizeof err);
  if (rc != 0) {
    CHECK(rc == -1 && x == NULL && n == 0 && err[0] != '\0' && strlen(err) < sizeof err);
    return 0;
  }
  CHECK(x != NULL && n > 0);
  for (size_t i = 0; i < 3 * n; i++) CHECK(isfinite(x[i]));
  if (n <= MAX_MATRIX_BEADS) {
    hf_mobility *mob = NULL;
    CHECK(hf_mobility_create(&mob, "rp", 0.5, 1.0) == HF_OK);
    const size_t m = 3 * n;
    double *mat = malloc(m * m * sizeof *mat);
    CHECK(mat != NULL);
    rc = hf_mobility_matrix(mob, n, x, mat);
    if (rc == HF_OK) {
      for (size_t i = 0; i < m; i++)
        for (size_t j = 0; j < m; j++) {
          CHECK(isfinite(mat[i * m + j]));
          CHECK(mat[i * m + j] == mat[j * m + i]);
        }
    } else {
      const char *msg = NULL;
      CHECK(hf_mobility_last_error(mob, &msg) == rc && msg != NULL);
    }
    free(mat);
    hf_mobility_destroy(&mob);
  }
  free(x);
  return 0;
}
