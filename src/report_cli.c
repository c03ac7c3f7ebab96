/* report_cli.c: `hypoload report --results FILE --out DIR`: a study's report from its
 * results.json. (`hypoload report STUDY` needs the study interpreter and comes with it.) */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "hypoload/report.h"
#include "hypoload/results.h"

static const char usage[] =
    "usage: hypoload report --results FILE --out DIR [--reanalyse] [--no-figures] [--no-png]\n"
    "                       [--no-svg] [--no-sto] [--title TEXT]\n"
    "  --results FILE  a results.json (docs/RESULTS.md)\n"
    "  --out DIR       output directory (created): tables (.md, .csv), figures/, trials/, report.html\n"
    "  --reanalyse     recompute each job's peaks, impulses and checks from its series\n"
    "  --no-sto        do not write trials/<job>.sto (OpenSim Storage of each kept job's series)\n";

static int user_error(const char *msg, const char *arg) {
  fprintf(stderr, "hypoload report: %s%s%s\n%s", msg, arg ? " " : "", arg ? arg : "", usage);
  return CLI_USER_ERROR;
}

/* trials/<subject>_<condition>_<trial>_<guess>.sto for each kept job with a series. */
static int write_trials(Results *r, const char *out) {
  char dir[4096];
  snprintf(dir, sizeof dir, "%s/trials", out);
  if (mkdir(dir, 0777) != 0) {
    struct stat st;
    if (stat(dir, &st) != 0 || !S_ISDIR(st.st_mode)) {
      fprintf(stderr, "hypoload report: %s: cannot create directory\n", dir);
      return CLI_USER_ERROR;
    }
  }
  for (size_t i = 0; i < r->njobs; i++) {
    ResultsJob *j = &r->jobs[i];
    if (!j->kept || j->series.nrows == 0 || j->series.ncols == 0) continue;
    char name[1024], path[5200];
    snprintf(name, sizeof name, "%s_%s_%s_%s.sto", j->subject, j->condition, j->trial, j->guess);
    for (char *p = name; *p; p++)
      if (*p == '/' || *p == ' ' || *p == '\\') *p = '_';
    snprintf(path, sizeof path, "%s/%s", dir, name);
    ResultsError err;
    if (results_write_sto(j, path, &err) < 0) {
      fprintf(stderr, "hypoload report: %s\n", err.msg);
      return err.status == RESULTS_ERR_NOMEM ? CLI_INTERNAL_ERROR : CLI_USER_ERROR;
    }
  }
  return CLI_OK;
}

int cli_report(int argc, char **argv) {
  const char *in = NULL, *out = NULL;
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
    else {
      fprintf(stderr, "hypoload report: reports from a study file (%s) need the study interpreter, "
                      "not in this build; give its results instead: --results DIR/results.json\n", a);
      return CLI_USER_ERROR;
    }
  }
  if (!in) return user_error("--results FILE is required", NULL);
  if (!out) return user_error("--out DIR is required", NULL);
  Results *r = NULL;
  ResultsError rerr;
  int st = results_read_json(in, &r, &rerr);
  if (st < 0) {
    fprintf(stderr, "hypoload report: %s\n", rerr.msg);
    return st == RESULTS_ERR_NOMEM ? CLI_INTERNAL_ERROR : CLI_USER_ERROR;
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
  ReportError err;
  st = report_write(r, &o, out, &err);
  if (st < 0) {
    fprintf(stderr, "hypoload report: %s\n", err.msg);
    results_free(r);
    return st == REPORT_ERR_NOMEM || st == REPORT_ERR_PLOT ? CLI_INTERNAL_ERROR : CLI_USER_ERROR;
  }
  int rc = sto ? write_trials(r, out) : CLI_OK;
  if (rc == CLI_OK) {
    size_t failed = 0;
    for (size_t i = 0; i < r->njobs; i++) failed += r->jobs[i].status == RESULTS_JOB_FAILED;
    printf("report: %s/report.html (%zu jobs, %zu conditions%s)\n", out, r->njobs, r->nconditions,
           failed ? ", some jobs FAILED: see jobs.md" : "");
  }
  results_free(r);
  return rc;
}
