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
          "  version    print the library version\n"
          "\n"
          "'hydrofiber COMMAND --help' describes each command. The paper's reproduction and\n"
          "the benchmarks are example programs of the source tree (build/bin/hf-paper, hf-bench).\n");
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
  if (strcmp(cmd, "bench") == 0 || strcmp(cmd, "paper") == 0) {
    fprintf(stderr, "hydrofiber: '%s' moved out of the installed tool: it is the example program hf-%s of\n"
                    "the source tree (examples/%s/, built as build/bin/hf-%s)\n", cmd, cmd, cmd, cmd);
    return 2;
  }
  fprintf(stderr, "hydrofiber: unknown command '%s'\n", cmd);
  usage(stderr);
  return 2;
}
