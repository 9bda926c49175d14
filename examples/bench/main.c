/* hf-bench: benchmarks of libhydrofiber, an example program on its public API. */
#include <stdio.h>
#include <string.h>

#include "bench.h"

static void usage(FILE *f) {
  fprintf(f, "usage: hf-bench mobility|steppers|long [options]   ('hf-bench SUBCOMMAND --help')\n"
             "  mobility   error against run time of the mobility models, cost against N and L\n"
             "  steppers   error against run time of the steppers on S2, and S1's long run\n"
             "  long       S1's long run to contact: the defaults against a baseline stepper\n");
}

int main(int argc, char **argv) {
  if (argc >= 2 && strcmp(argv[1], "mobility") == 0) return bench_mobility(argc - 1, argv + 1);
  if (argc >= 2 && strcmp(argv[1], "steppers") == 0) return bench_steppers(argc - 1, argv + 1);
  if (argc >= 2 && strcmp(argv[1], "long") == 0) return bench_long(argc - 1, argv + 1);
  if (argc >= 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
    usage(stdout);
    return 0;
  }
  usage(stderr);
  return 2;
}
