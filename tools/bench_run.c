/* bench_run.c: runs a command and prints its wall time (s) and peak RSS (KiB) on one line.
 *
 *   bench_run OUTFILE CMD ARGS...     stdout of CMD goes to /dev/null; "wall_s rss_kib cpu_s"
 *                                     is appended to OUTFILE (cpu = user + system time of CMD);
 *                                     the exit status is CMD's.
 * Used by tools/bench_lang.sh; finer than GNU time's centiseconds (clock_gettime, wait4). */
#define _GNU_SOURCE
#include <fcntl.h>
#include <stdio.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

int main(int argc, char **argv) {
  if (argc < 3) {
    fprintf(stderr, "usage: bench_run OUTFILE CMD ARGS...\n");
    return 2;
  }
  struct timespec t0, t1;
  clock_gettime(CLOCK_MONOTONIC, &t0);
  pid_t pid = fork();
  if (pid < 0) {
    perror("fork");
    return 2;
  }
  if (pid == 0) {
    int fd = open("/dev/null", O_WRONLY);
    if (fd >= 0) dup2(fd, 1);
    execvp(argv[2], argv + 2);
    perror(argv[2]);
    _exit(127);
  }
  int status = 0;
  struct rusage ru;
  if (wait4(pid, &status, 0, &ru) < 0) {
    perror("wait4");
    return 2;
  }
  clock_gettime(CLOCK_MONOTONIC, &t1);
  double wall = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
  FILE *f = fopen(argv[1], "a");
  if (!f) {
    perror(argv[1]);
    return 2;
  }
  double cpu = (double)ru.ru_utime.tv_sec + 1e-6 * (double)ru.ru_utime.tv_usec +
               (double)ru.ru_stime.tv_sec + 1e-6 * (double)ru.ru_stime.tv_usec;
  fprintf(f, "%.4f %ld %.4f\n", wall, ru.ru_maxrss, cpu);
  fclose(f);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 2;
}
