/* cmd_report.c: `hypoload report STUDY [--out DIR]` (the report of a study's output folder,
 * DIR/results.json -> DIR/report/, as `hypoload run` writes it) and
 * `hypoload report --results FILE --out DIR` (a report from any results.json). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "cli_stdlib.h"
#include "hypoload/arena.h"
#include "hypoload/report.h"
#include "hypoload/lang.h"
#include "hypoload/results.h"
#include "run.h"
#include "run_track.h"

static void to_stderr(const LangDiag *d, void *ud) {
  (void)ud;
  fputs(d->rendered, stderr);
}

static const char usage[] =
    "usage: hypoload report STUDY [--out DIR] [options]\n"
    "       hypoload report --results FILE --out DIR [options]\n"
    "  options: [--reanalyse] [--no-figures] [--no-png] [--no-svg] [--no-sto] [--title TEXT]\n"
    "  STUDY           a study file: reads DIR/results.json (DIR = --out, default: the study path\n"
    "                  without .study plus .out, as for hypoload run) and writes DIR/report/\n"
    "  --results FILE  a results.json (docs/RESULTS.md)\n"
    "  --out DIR       output directory (created): tables (.md, .csv), figures/, trials/, report.html\n"
    "  --reanalyse     recompute each job's peaks, impulses and checks from its series\n"
    "  --no-sto        do not write trials/<job>.sto (OpenSim Storage of each kept job's series)\n";

static int user_error(const char *msg, const char *arg) {
  fprintf(stderr, "hypoload report: %s%s%s\n%s", msg, arg ? " " : "", arg ? arg : "", usage);
  return CLI_USER_ERROR;
}

int cli_report(int argc, char **argv) {
  const char *in = NULL, *out = NULL, *study = NULL;
  int reanalyse = 0, sto = 1;
  ReportOptions o;
  report_options_default(&o);
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    if (strcmp(a, "--results") == 0 || strcmp(a, "--out") == 0 || strcmp(a, "--title") == 0) {
      if (i + 1 >= argc) return user_error("missing value after", a);
      const char *v = argv[++i];
      if (a[2] == 'r') in = v;
      else if (a[2] == 'o') out = v;
      else o.title = v;
    } else if (strcmp(a, "--reanalyse") == 0) reanalyse = 1;
    else if (strcmp(a, "--no-figures") == 0) o.figures = 0;
    else if (strcmp(a, "--no-png") == 0) o.png = 0;
    else if (strcmp(a, "--no-svg") == 0) o.svg = 0;
    else if (strcmp(a, "--no-sto") == 0) sto = 0;
    else if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) { fputs(usage, stdout); return CLI_OK; }
    else if (a[0] == '-') return user_error("unknown option", a);
    else if (study) return user_error("only one study file, got a second:", a);
    else study = a;
  }
  char inbuf[4400], outbuf[4200];
  if (study && in) return user_error("give a study or --results FILE, not both", NULL);
  if (study) {
    /* the study is loaded to check it and to find its output folder's default name */
    char stdlib_buf[CLI_STDLIB_PATH_MAX];
    LangOptions lo = cli_lang_options(stdlib_buf);
    lo.sink = to_stderr;
    LangStudy *ls = NULL;
    LangStatus lst = lang_load_file(study, &lo, &ls);
    if (lst == LANG_OK) { /* its jobs too: a study that run refuses has no report */
      HlPlan plan = *lang_study_plan(ls);
      Arena jobs;
      arena_init(&jobs);
      HlError je;
      int jst = run_jobs_expand(&plan, &jobs, &je);
      arena_free(&jobs);
      if (jst == HL_ERR_NOMEM) lst = LANG_ENOMEM;
      else if (jst < 0) {
        char text[2 * HL_ERROR_MSG_MAX];
        hl_error_format(&je, text, sizeof text);
        fputs(text, stderr);
        lst = LANG_EUSER;
      }
    }
    lang_study_free(ls);
    if (lst != LANG_OK) {
      fprintf(stderr, "hypoload report: %s has errors; no report written\n", study);
      return lst == LANG_ENOMEM ? CLI_INTERNAL_ERROR : CLI_USER_ERROR;
    }
    size_t n = strlen(study);
    if (n > 6 && !strcmp(study + n - 6, ".study")) n -= 6;
    if (!out) snprintf(outbuf, 4000, "%.*s.out", (int)n, study);
    else snprintf(outbuf, 4000, "%s", out);
    snprintf(inbuf, sizeof inbuf, "%s/results.json", outbuf);
    struct stat sb;
    if (stat(inbuf, &sb) != 0) {
      fprintf(stderr, "hypoload report: %s: no results yet (run `hypoload run %s%s%s` first)\n", inbuf, study,
              out ? " --out " : "", out ? out : "");
      return CLI_USER_ERROR;
    }
    in = inbuf;
    snprintf(outbuf + strlen(outbuf), sizeof outbuf - strlen(outbuf), "/report");
    out = outbuf;
  }
  if (!in) return user_error("a study file or --results FILE is required", NULL);
  if (!out) return user_error("--out DIR is required", NULL);
  Results *r = NULL;
  HlError rerr;
  int st = results_read_json(in, &r, &rerr);
  if (st < 0) {
    fprintf(stderr, "hypoload report: %s\n", rerr.msg);
    return st == HL_ERR_NOMEM ? CLI_INTERNAL_ERROR : CLI_USER_ERROR;
  }
  if (reanalyse)
    for (size_t i = 0; i < r->njobs; i++) {
      ResultsJob *j = &r->jobs[i];
      if (j->status != RESULTS_JOB_CONVERGED || j->series.nrows < 2) continue;
      if (results_analyse_job(r, j, &rerr) < 0) {
        fprintf(stderr, "hypoload report: %s: %s\n", in, rerr.msg);
        results_free(r);
        return CLI_USER_ERROR;
      }
    }
  /* condition statistics always follow the jobs (a file holding only summaries keeps them) */
  if (r->njobs && results_summarise(r) < 0) {
    fprintf(stderr, "hypoload report: out of memory\n");
    results_free(r);
    return CLI_INTERNAL_ERROR;
  }
  HlError err;
  st = track_run_report(r, &o, sto, out, &err);
  int rc = st == 0 ? CLI_OK : st == HL_ERR_NOMEM || st == HL_ERR_TOOL ? CLI_INTERNAL_ERROR : CLI_USER_ERROR;
  if (st < 0) fprintf(stderr, "hypoload report: %s\n", err.msg);
  if (rc == CLI_OK) {
    size_t failed = 0;
    for (size_t i = 0; i < r->njobs; i++) failed += r->jobs[i].status == RESULTS_JOB_FAILED;
    printf("report: %s/report.html (%zu jobs, %zu conditions%s)\n", out, r->njobs, r->nconditions,
           failed ? ", some jobs FAILED: see jobs.md" : "");
  }
  results_free(r);
  return rc;
}
