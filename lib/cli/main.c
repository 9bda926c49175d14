/* hydrofiber: the command-line tool of libhydrofiber. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "hydrofiber.h"

static void usage(FILE *f) {
  fprintf(f,
          "usage: hydrofiber COMMAND [options]\n"
          "\n"
          "commands:\n"
          "  mobility   print the 3M x 3M mobility matrix of bead centres read from a file\n"
          "  run        run a scene file and write observables, trajectory and final state\n"
          "  demo       run the paper's scenes S1-S4 and plot them\n"
          "  paper      reproduce the paper's numerical section (runs, figures, tables)\n"
          "  bench      benchmarks: 'bench mobility' (error against run time, cost against N, L),\n"
          "             'bench steppers' (error against run time of the steppers on S2)\n"
          "  version    print the library version\n"
          "\n"
          "'hydrofiber COMMAND --help' describes each command.\n");
}

int main(int argc, char **argv) {
  if (argc < 2) {
    usage(stderr);
    return 2;
  }
  const char *cmd = argv[1];
  if (strcmp(cmd, "--help") == 0 || strcmp(cmd, "-h") == 0 || strcmp(cmd, "help") == 0) {
    usage(stdout);
    return 0;
  }
  if (strcmp(cmd, "--version") == 0 || strcmp(cmd, "version") == 0) {
    printf("hydrofiber %s\n", hf_version_string());
    return 0;
  }
  if (strcmp(cmd, "mobility") == 0) return cmd_mobility(argc - 1, argv + 1);
  if (strcmp(cmd, "run") == 0) return cmd_run(argc - 1, argv + 1);
  if (strcmp(cmd, "demo") == 0) return cmd_demo(argc - 1, argv + 1);
  if (strcmp(cmd, "bench") == 0) return cmd_bench(argc - 1, argv + 1);
  if (strcmp(cmd, "paper") == 0) return cmd_paper(argc - 1, argv + 1);
  fprintf(stderr, "hydrofiber: unknown command '%s'\n", cmd);
  usage(stderr);
  return 2;
}
