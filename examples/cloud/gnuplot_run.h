/* Run gnuplot on a script file without a shell (posix_spawnp, argument vector:
 * no quoting, no injection through file names). Needs _POSIX_C_SOURCE >= 200809L. */
#ifndef HF_EXAMPLE_GNUPLOT_RUN_H
#define HF_EXAMPLE_GNUPLOT_RUN_H

#include <spawn.h>
#include <stdio.h>
#include <sys/wait.h>

extern char **environ;

/* 0 when gnuplot ran and exited 0; -1 (with a message on stderr) otherwise. */
static inline int gnuplot_run(const char *script) {
  char prog[] = "gnuplot", *argv[3];
  argv[0] = prog;
  argv[1] = (char *)script;
  argv[2] = NULL;
  pid_t pid;
  if (posix_spawnp(&pid, prog, NULL, NULL, argv, environ) != 0) {
    fprintf(stderr, "gnuplot not started (is it installed?); script left in %s\n", script);
    return -1;
  }
  int st = 0;
  if (waitpid(pid, &st, 0) < 0 || !WIFEXITED(st) || WEXITSTATUS(st) != 0) {
    fprintf(stderr, "gnuplot failed on %s\n", script);
    return -1;
  }
  return 0;
}

#endif
