/* Clocks of the benchmarks built with the tests: CPU seconds of the process
 * (robust to other jobs on a shared machine) and its peak resident memory. */
#ifndef HF_TEST_BENCH_CLOCK_H
#define HF_TEST_BENCH_CLOCK_H

#include <sys/resource.h>
#include <time.h>

static inline double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static inline double rss_mb(void) {
  struct rusage r;
  getrusage(RUSAGE_SELF, &r);
  return (double)r.ru_maxrss / 1024.0; /* Linux: kilobytes */
}

#endif
