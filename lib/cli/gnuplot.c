/* gnuplot for the demo's figures, started without a shell: the output folder
 * is the child's working folder (chdir), never part of a command line. */
#include <errno.h>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli.h"

static int run(const char *dir, const char *arg, int quiet) {
  const pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    if (quiet) {
      const int fd = open("/dev/null", O_WRONLY);
      if (fd >= 0) {
        dup2(fd, STDOUT_FILENO);
        dup2(fd, STDERR_FILENO);
        close(fd);
      }
    }
    if (dir && chdir(dir) != 0) _exit(126);
    char *const argv[] = {"gnuplot", (char *)arg, NULL};
    execvp("gnuplot", argv);
    _exit(127);
  }
  int st = 0;
  while (waitpid(pid, &st, 0) < 0)
    if (errno != EINTR) return -1;
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

int cli_gnuplot(const char *dir, const char *script) {
  fflush(NULL);
  if (run(NULL, "--version", 1) != 0) return 1;
  return run(dir, script, 0) == 0 ? 0 : -1;
}
