/* cmd_run.c: `hypoload run STUDY [-j N] [--only KEY=VALUE]... [--out DIR] [--mpi]`. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "cli_stdlib.h"
#include "hypoload/arena.h"
#include "hypoload/error.h"
#include "hypoload/lang.h"
#include "run.h"
#include "run_track.h"

static void to_stderr(const LangDiag *d, void *ud) {
  int *errors = ud;
  if (d->level == LANG_DIAG_ERROR) (*errors)++;
  fputs(d->rendered, stderr);
}

static void help(void) {
  printf("usage: hypoload run STUDY [-j N] [--only KEY=VALUE]... [--out DIR] [--force] [--mpi] [--plain] [--quiet]\n"
         "  solves the study's jobs (cached under DIR/cache), then writes DIR/results.json and the\n"
         "  report DIR/report/report.html (hypoload report STUDY redraws it)\n"
         "  -j N              worker processes (default: number of cores; 1 per rank under --mpi)\n"
         "  --only KEY=VALUE  run only matching jobs; KEY: subject condition trial problem guess key\n"
         "                    (repeatable: all must match), e.g. --only 'condition=0.17 g'\n"
         "  --out DIR         output folder (default: the study file without .study, plus .out)\n"
         "  --mpi             distribute jobs over MPI ranks (hypoload-mpi under mpirun)\n"
         "  --plain           plain progress lines even on a terminal\n"
         "  --quiet           only job ends and the summary\n"
         "  --force           write into an existing folder that hypoload did not make\n"
         "  --executor=echo[:delay=S,crash=SUBSTR,fail=SUBSTR]  built-in test executor (tests only:\n"
         "                    writes each job's description as its result; solves nothing)\n");
}

static int user_error(const char *fmt, const char *a) {
  fputs("hypoload run: ", stderr);
  fprintf(stderr, fmt, a);
  fputc('\n', stderr);
  return CLI_USER_ERROR;
}

/* The exit code of a run_plan status: a failed or crashed job is a solver failure, an
 * interrupted run or bad input a user error, memory or manifest trouble an internal error. */
static int exit_code(int st) {
  switch (st) {
  case HL_OK: return CLI_OK;
  case RUN_FAILED: return CLI_SOLVER_FAILURE;
  case HL_ERR_NOMEM:
  case HL_ERR_IO: return CLI_INTERNAL_ERROR;
  default: return CLI_USER_ERROR; /* RUN_INTERRUPTED, HL_ERR_INPUT */
  }
}

/* DIR/results.json and DIR/report/ from the cached jobs. */
static int publish(const HlPlan *p, const char *out) {
  Results *r = NULL;
  char rep[4200];
  HlError err;
  int st = track_run_collect(p, out, &r, &err);
  if (st == 0 && err.msg[0]) fprintf(stderr, "hypoload run: note: %s\n", err.msg);
  snprintf(rep, sizeof rep, "%s/report", out);
  if (st == 0) st = track_run_publish(r, out, rep, &err);
  results_free(r);
  if (st < 0) {
    fprintf(stderr, "hypoload run: %s\n", err.msg);
    return st == HL_ERR_NOMEM || st == HL_ERR_TOOL ? CLI_INTERNAL_ERROR : CLI_USER_ERROR;
  }
  printf("results: %s/results.json\nreport: %s/report.html\n", out, rep);
  return CLI_OK;
}

int cli_run(int argc, char **argv) {
  const char *study = NULL, *out = NULL, *exec_spec = NULL;
  int workers = 0, mpi = 0, plain = 0, quiet = 0, force = 0, lock_fd = -1;
  const char **only = hl_calloc((size_t)argc + 1, sizeof *only);
  size_t nonly = 0;
  int rc = CLI_USER_ERROR;
  char *outbuf = NULL;
  LangStudy *s = NULL;
  Arena jobs; /* the plan's jobs (run_jobs_expand) */
  arena_init(&jobs);
  const RunMpi *backend = NULL;
  if (!only) { fprintf(stderr, "hypoload run: out of memory\n"); return CLI_INTERNAL_ERROR; }
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) { help(); rc = CLI_OK; goto done; }
    else if (!strcmp(a, "-j") || !strncmp(a, "-j", 2) || !strncmp(a, "--jobs=", 7)) {
      const char *v = !strcmp(a, "-j") ? (i + 1 < argc ? argv[++i] : NULL) : a[1] == 'j' ? a + 2 : a + 7;
      char *e;
      long n = v ? strtol(v, &e, 10) : 0;
      if (!v || !*v || *e || n < 1 || n > 1024) { rc = user_error("-j: expected a number of workers (1 to 1024), got '%s'", v ? v : ""); goto done; }
      workers = (int)n;
    } else if (!strcmp(a, "--only") || !strncmp(a, "--only=", 7)) {
      const char *v = a[6] == '=' ? a + 7 : (i + 1 < argc ? argv[++i] : NULL);
      if (!v) { rc = user_error("%s: expected KEY=VALUE", a); goto done; }
      only[nonly++] = v;
    } else if (!strcmp(a, "--out") || !strncmp(a, "--out=", 6)) {
      const char *v = a[5] == '=' ? a + 6 : (i + 1 < argc ? argv[++i] : NULL);
      if (!v || !*v) { rc = user_error("%s: expected a directory", a); goto done; }
      out = v;
    } else if (!strncmp(a, "--executor=", 11)) {
      exec_spec = a + 11;
    } else if (!strcmp(a, "--mpi")) mpi = 1;
    else if (!strcmp(a, "--plain")) plain = 1;
    else if (!strcmp(a, "--quiet")) quiet = 1;
    else if (!strcmp(a, "--force")) force = 1;
    else if (a[0] == '-' && a[1]) { rc = user_error("unknown option '%s' (see hypoload run --help)", a); goto done; }
    else if (study) { rc = user_error("only one study file, got a second: '%s'", a); goto done; }
    else study = a;
  }
  if (!study) { fprintf(stderr, "usage: hypoload run STUDY [-j N] [--only KEY=VALUE] [--out DIR] [--mpi]\n"); goto done; }
  if (mpi) {
    backend = run_mpi_backend();
    if (!backend) {
      rc = user_error("%s", "--mpi: this binary is built without MPI; run hypoload-mpi under mpirun "
                            "(make hypoload-mpi)");
      goto done;
    }
    if (backend->init(NULL, NULL)) { fprintf(stderr, "hypoload run: MPI_Init failed\n"); rc = CLI_INTERNAL_ERROR; backend = NULL; goto done; }
  }
  int rank = backend ? backend->rank() : 0, nranks = backend ? backend->size() : 1;
  int errors = 0;
  char stdlib_buf[CLI_STDLIB_PATH_MAX];
  LangOptions opt = cli_lang_options(stdlib_buf);
  opt.flags = LANG_STRICT;
  opt.sink = to_stderr;
  opt.sink_ud = &errors;
  LangStatus ls = lang_load_file(study, &opt, &s);
  if (ls != LANG_OK) {
    if (ls == LANG_ENOMEM) rc = CLI_INTERNAL_ERROR;
    else fprintf(stderr, "%d error%s; nothing was run\n", errors, errors == 1 ? "" : "s");
    goto done;
  }
  /* the jobs: the runner's expansion of the plan */
  HlPlan plan = *lang_study_plan(s);
  HlError je;
  int jst = run_jobs_expand(&plan, &jobs, &je);
  if (jst < 0) {
    if (jst == HL_ERR_NOMEM) {
      rc = CLI_INTERNAL_ERROR;
    } else {
      char text[2 * HL_ERROR_MSG_MAX];
      hl_error_format(&je, text, sizeof text);
      fprintf(stderr, "%s1 error; nothing was run\n", text);
      rc = CLI_USER_ERROR;
    }
    goto done;
  }
  const RunExecutor *ex;
  if (exec_spec) {
    HlError e;
    ex = run_echo_executor(exec_spec, &jobs, &e);
    if (!ex) { rc = user_error("--executor: %s", e.msg); goto done; }
  } else {
    ex = run_track_executor();
  }
  if (!out) {
    size_t n = strlen(study);
    if (n > 6 && !strcmp(study + n - 6, ".study")) n -= 6;
    outbuf = hl_malloc(n + 5);
    if (!outbuf) { rc = CLI_INTERNAL_ERROR; goto done; }
    memcpy(outbuf, study, n);
    memcpy(outbuf + n, ".out", 5);
    out = outbuf;
  }
  /* One run per folder, and only into a folder that is hypoload's (rank 0 speaks for all). */
  if (rank == 0) {
    HlError oe;
    if (run_out_claim(out, force, &lock_fd, &oe) != HL_OK) {
      fprintf(stderr, "hypoload run: %s\n", oe.msg);
      if (backend) backend->abort_all(CLI_USER_ERROR);
      rc = CLI_USER_ERROR;
      goto done;
    }
  }
  /* the stages the jobs share: each scaled subject's model (every rank, after rank 0's claim) */
  if (backend) backend->barrier();
  HlError se;
  int sst = run_stage_scale(&plan, out, &jobs, rank == 0 && !quiet ? stdout : NULL, &se);
  if (sst == HL_OK) sst = run_stage_ik(&plan, out, only, nonly, &jobs, rank == 0 && !quiet ? stdout : NULL, &se);
  if (sst != HL_OK) {
    char text[2 * HL_ERROR_MSG_MAX];
    hl_error_format(&se, text, sizeof text);
    fprintf(stderr, "%s1 error; nothing was run\n", text);
    rc = sst == HL_ERR_NOMEM ? CLI_INTERNAL_ERROR : CLI_USER_ERROR;
    goto done;
  }
  fflush(stdout);
  RunConfig cfg = {
      .study = study, .out_dir = out, .workers = workers ? workers : (backend ? 1 : 0),
      .only = only, .nonly = nonly, .executor = ex, .rank = rank, .nranks = nranks,
      .mpi = backend, .tty = !plain && !backend && isatty(STDOUT_FILENO), .quiet = quiet};
  int st = run_plan(&plan, &cfg);
  rc = exit_code(st);
  /* The study's results and report, from the cache (rank 0; not after Ctrl-C or a user error,
   * nor for the echo executor, whose jobs hold no results). */
  if (!exec_spec && rank == 0 && (st == HL_OK || st == RUN_FAILED)) {
    int prc = publish(&plan, out);
    if (prc != CLI_OK) rc = prc;
  }
done:
  run_out_release(lock_fd);
  if (backend) backend->finalize();
  lang_study_free(s);
  arena_free(&jobs);
  hl_free(outbuf);
  hl_free(only);
  return rc;
}
