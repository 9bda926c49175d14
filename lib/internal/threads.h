/* The calling thread's number in its OpenMP team (0 outside a team or in a
 * build without OpenMP): the index of its scratch in per-thread buffers. */
#ifndef HF_INTERNAL_THREADS_H
#define HF_INTERNAL_THREADS_H

#ifdef _OPENMP
#include <omp.h>
#endif

static inline int hf__thread_id(void) {
#ifdef _OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}

#endif
