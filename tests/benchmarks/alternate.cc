// Whole-process figures for docs/performance.md (start-up, issue 15):
//   alternate N label1 cmd1 args... -- label2 cmd2 args... [-- ...]
// runs the commands alternately, N times each (fork + exec, output to /dev/null; the load of a
// shared machine then falls on all of them alike), and prints each one's median CPU time
// (user + sys, ms), median peak RSS (MiB) and last exit status, from wait4's rusage. Plain C, not a
// script: a forked interpreter's own pages would count in the child's peak RSS.
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
static int cmp(const void* a, const void* b) { const double x = *static_cast<const double*>(a), y = *static_cast<const double*>(b); return x < y ? -1 : x > y; }
int main(int argc, char** argv) {
  if (argc < 4) { fprintf(stderr, "usage: alternate N label cmd... [-- label cmd...]\n"); return 2; }
  int n = atoi(argv[1]); char** cmds[16]; const char* labels[16]; int k = 0;
  int i = 2;
  while (i < argc && k < 16) { labels[k] = argv[i++]; cmds[k] = argv + i; while (i < argc && strcmp(argv[i], "--")) ++i; if (i < argc) argv[i++] = NULL; ++k; }
  if (n < 1 || n > 200 || k > 16) { fprintf(stderr, "alternate: N in 1..200, at most 16 commands\n"); return 2; }
  static double cpu[16][200], rss[16][200]; int st_last[16];
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < k; ++c) {
      pid_t p = fork();
      if (p == 0) { int fd = open("/dev/null", O_WRONLY); dup2(fd, 1); dup2(fd, 2); execvp(cmds[c][0], cmds[c]); _exit(127); }
      int st; struct rusage ru; wait4(p, &st, 0, &ru);
      cpu[c][r] = (ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) * 1e3 + (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) / 1e3;
      rss[c][r] = ru.ru_maxrss / 1024.0; st_last[c] = WEXITSTATUS(st);
    }
  for (int c = 0; c < k; ++c) {
    qsort(cpu[c], n, sizeof(double), cmp); qsort(rss[c], n, sizeof(double), cmp);
    printf("%-28s cpu_ms %7.1f  rss_mib %5.1f  exit %d\n", labels[c], cpu[c][n / 2], rss[c][n / 2], st_last[c]);
  }
  return 0;
}
