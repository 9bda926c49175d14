/* Cell lists: all pairs of points closer than a cut-off in O(n) for bounded
 * density (cells of side >= cut-off, each point checked against its own and the
 * 13 forward neighbour cells). Internal API, never exported. */
#ifndef HF_INTERNAL_CELLS_H
#define HF_INTERNAL_CELLS_H

#include <stddef.h>

/* A growable list of pairs (i < j) with their distances. */
typedef struct hf__pairs {
  size_t n, cap;
  size_t *i, *j;
  double *r;
} hf__pairs;

/* Replace *out by the pairs of the n points x[3n] with distance < cutoff
 * (cutoff > 0, finite coordinates), sorted by (i, j). HF_OK, HF_EINVAL
 * (bad cut-off or non-finite coordinate) or HF_ENOMEM. Reuses out's storage. */
int hf__cell_pairs(size_t n, const double *x, double cutoff, hf__pairs *out);
void hf__pairs_free(hf__pairs *p);

#endif
