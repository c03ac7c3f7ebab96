/* run_echo.c: the built-in test executor "echo" (writes each job's description as its result). */
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "run.h"
#include "run_impl.h"

typedef struct {
  double delay;        /* s per job */
  char crash[128];     /* SIGSEGV when the key contains this ("" never) */
  char fail[128];      /* RUN_FAILED when the key contains this */
} EchoOptions;

/* The executor and its options, one allocation: the options travel as the executor's ud. */
typedef struct {
  RunExecutor ex;
  EchoOptions opt;
} Echo;

static RunStatus echo_run(const RunJob *job, RunProgressFn progress, void *pud, RunStats *stats,
                          HlError *err, void *ud) {
  const EchoOptions *o = ud;
  /* Three "iterations" spread over the delay, so the progress path is exercised; the numbers
   * are not a solve: objective and infeasibility stay unknown (NaN). */
  for (int it = 1; it <= 3; it++) {
    if (o->delay > 0) {
      double d = o->delay / 3;
      struct timespec ts = {(time_t)d, (long)((d - (double)(time_t)d) * 1e9)};
      while (nanosleep(&ts, &ts) != 0) {}
    }
    progress(&(RunProgress){it, stats->objective, stats->inf_pr}, pud);
  }
  if (o->crash[0] && strstr(job->key, o->crash)) {
    raise(SIGSEGV); /* a crashing solver, for the isolation test */
  }
  char path[4096];
  snprintf(path, sizeof path, "%s/result.json", job->out_dir);
  FILE *f = fopen(path, "wb");
  if (!f || fwrite(job->desc, 1, job->desc_len, f) != job->desc_len) {
    if (f) fclose(f);
    hl_error(err, HL_ERR_IO, "%s: cannot write", path);
    return RUN_ERROR;
  }
  if (fclose(f)) { hl_error(err, HL_ERR_IO, "%s: cannot write", path); return RUN_ERROR; }
  stats->iterations = 3;
  snprintf(stats->solver_status, sizeof stats->solver_status, "echo");
  if (o->fail[0] && strstr(job->key, o->fail)) {
    hl_error(err, HL_ERR_SOLVER, "echo executor: failure requested for this job");
    return RUN_FAILED;
  }
  return RUN_OK;
}

const RunExecutor *run_echo_executor(const char *spec, Arena *a, HlError *err) {
  if (strncmp(spec, "echo", 4) || (spec[4] && spec[4] != ':')) {
    hl_error(err, HL_ERR_INPUT, "unknown executor '%s' (built in: echo)", spec);
    return NULL;
  }
  Echo *echo = arena_calloc(a, 1, sizeof *echo);
  if (!echo) {
    hl_error(err, HL_ERR_NOMEM, "out of memory");
    return NULL;
  }
  EchoOptions *o = &echo->opt;
  echo->ex = (RunExecutor){"echo", "1", echo_run, o};
  const char *p = spec[4] ? spec + 5 : spec + 4;
  while (*p) {
    const char *end = strchr(p, ',');
    size_t n = end ? (size_t)(end - p) : strlen(p);
    char item[256];
    snprintf(item, sizeof item, "%.*s", (int)n, p);
    char *eq = strchr(item, '=');
    if (!eq) { hl_error(err, HL_ERR_INPUT, "executor option '%s': expected NAME=VALUE", item); return NULL; }
    *eq = 0;
    const char *v = eq + 1;
    if (!strcmp(item, "delay")) {
      char *e;
      o->delay = strtod(v, &e);
      if (e == v || *e || o->delay < 0 || o->delay > 3600) {
        hl_error(err, HL_ERR_INPUT, "executor option delay='%s': expected seconds (0 to 3600)", v);
        return NULL;
      }
    } else if (!strcmp(item, "crash")) {
      snprintf(o->crash, sizeof o->crash, "%s", v);
    } else if (!strcmp(item, "fail")) {
      snprintf(o->fail, sizeof o->fail, "%s", v);
    } else {
      hl_error(err, HL_ERR_INPUT, "unknown executor option '%s' (expected delay, crash or fail)", item);
      return NULL;
    }
    p += n;
    if (*p == ',') p++;
  }
  return &echo->ex;
}
