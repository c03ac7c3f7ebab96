/* cmd_adapt.c: `hypoload adapt` — repetitions, sets and weekly volume for force curves.
 *
 *   hypoload adapt --force FILE [--force FILE ...] --column NAME[,NAME...] [options]
 *
 * Each --force file is one repetition (one hop, touchdown to touchdown) of one condition; the
 * named columns are summed and, with --fmax, divided by the summed maximal forces. Flags give
 * the adaptation parameters (paper defaults); `--study S` takes them from a study's `adaptation`
 * block (adapt_study_params). */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "cli_stdlib.h"
#include "hypoload/adapt.h"
#include "hypoload/adapt_study.h"
#include "hypoload/arena.h"
#include "hypoload/data.h"
#include "hypoload/lang.h"

#define MAX_HOPS 256
#define MAX_COLS 32
#define REF_SAMPLES 3001

static const char usage_text[] =
    "usage: hypoload adapt --force FILE [--force FILE ...] --column NAME[,NAME...] [options]\n"
    "  each --force file is one repetition (e.g. one hop, touchdown to touchdown)\n"
    "force curve:\n"
    "  --column A,B,...      columns summed into the force (required)\n"
    "  --fmax FA,FB,...      divide the sum by FA+FB+... (one per column; default: already normalised)\n"
    "  --from T --to T       use only this time window of each file (s)\n"
    "  --touchdowns T0,T1,.. split each file into repetitions T0-T1, T1-T2, ... (one hop each)\n"
    "calibration (default: DeFreitas 2011 facts, paper-anchored stimulus):\n"
    "  --anchor FILE         a 1 g hop the calibration is anchored to, read with the same --column,\n"
    "                        --fmax and window (repeatable; default: the reference hop of\n"
    "                        docs/FORMULATION.md 8.6, 0.7 sin over 0.3 s of a 0.5 s cycle)\n"
    "  --anchor-reps N       mean repetitions of the anchor hops (252)\n"
    "  --stimulus protocol   instead: one session = 6 sets x 12 reps x (0.8 - F0) x 2 s\n"
    "  --fit-cmax            fit c_max too (needs 3 or more facts to be determined; default fixed)\n"
    "  --tau S --delta D     use these instead of calibrating\n"
    "  --sensitivity         print how the prescription moves when each assumption moves +-20 %%\n"
    "model and prescription:\n"
    "  --law NAME            wisdom2015 (default) or wisdom2015_disuse\n"
    "  --cmax C --threshold F0 --target PCT --disuse-rate PER_DAY --disuse-floor C\n"
    "  --reps-per-set N (12) --sessions-per-week N (3) --weeks W (1)\n"
    "  --set-rest S (60) --session-budget MIN (60) --baseline-csa CM2 --max-reps N (1e5)\n"
    "  --program SETS        simulate SETS sets per session over --weeks, session by session\n"
    "  --study S             take the parameters from the study's adaptation block (its fields win\n"
    "                        over flags; fields it does not set keep the flags or paper defaults)\n"
    "  --adaptation NAME     which adaptation block, when the study declares several\n";

/* ---- printing ------------------------------------------------------------------------------ */
static int exit_code(int status) {
  if (status >= 0) return CLI_OK;
  if (status == ADAPT_INTEGRATOR_FAILED || status == ADAPT_OPTIMIZER_FAILED) return CLI_SOLVER_FAILURE;
  if (status == ADAPT_NO_MEMORY) return CLI_INTERNAL_ERROR;
  return CLI_USER_ERROR;
}

static void print_calibration(FILE *out, const AdaptCalibSetup *s, const AdaptCalibResult *r) {
  fprintf(out, "calibration      NLopt BOBYQA to %zu facts (%d evaluations), c_max %s\n", s->n_facts,
          r->evaluations, s->fit_c_max ? "fitted" : "fixed");
  fprintf(out, "  fitted         tau/sigma_s = %.6g, delta = %.6g, c_max = %.6g, baseline CSA = %.2f cm^2\n",
          r->tau_per_session, r->delta, r->c_max, r->baseline_csa);
  for (size_t k = 0; k < s->n_facts; k++) {
    const AdaptFact *a = &s->facts[k];
    fprintf(out, "  residual       after %2.0f sessions: gain %+.2e (model %.4f %%, fact %.4f %%)", a->sessions,
            r->residual[k], 100 * (a->gain + r->residual[k]), 100 * a->gain);
    if (a->gain_abs > 0)
      fprintf(out, "; %+.3f cm^2 (fact %.1f cm^2)", r->residual_abs[k], a->gain_abs);
    fputc('\n', out);
  }
  fprintf(out, "  to target      n* = %.6g sessions of the study\n", r->sessions_to_target);
  if (s->stimulus == ADAPT_STIM_ANCHORED)
    fprintf(out, "  stimulus       anchored: mean of %zu 1 g hop(s) = %.0f repetitions -> sigma_s = %.6g s\n",
            s->n_anchor_hops, s->anchor_reps, r->sigma_session);
  else
    fprintf(out, "  stimulus       protocol: %.0f sets x %.0f reps x (%.2f - F0) x %.2f s = sigma_s = %.6g s\n",
            s->proto_sets, s->proto_reps, s->proto_force, s->proto_rep_time, r->sigma_session);
  fprintf(out, "  result         tau = %.6g s, sigma* = %.6g s\n", r->tau, r->sigma_target);
}

static void print_params(FILE *out, const AdaptParams *p) {
  const AdaptLaw *law = adapt_law_find(p->law);
  fprintf(out, "law              %s: %s\n", law->name, law->summary);
  fprintf(out, "parameters       tau = %.6g s, delta = %.6g, c_max = %.6g, F0 = %.4g, target = +%.4g %%",
          p->tau, p->delta, p->c_max, p->threshold, 100 * p->target);
  if (adapt_rest_is_active(law, p))
    fprintf(out, ", disuse %.4g /day towards %.4g", p->disuse_rate, p->disuse_floor);
  fputc('\n', out);
}

static void print_sensitivity(FILE *out, const AdaptSensRow *rows, size_t nrows) {
  fprintf(out, "\nsensitivity      (each assumption x0.8 and x1.2; recalibrated; this condition)\n");
  fprintf(out, "  %-26s %10s %6s %14s %6s\n", "assumption", "value", "factor", "repetitions", "sets");
  for (size_t i = 0; i < nrows; i++) {
    const AdaptSensRow *r = &rows[i];
    if (i == 0)
      fprintf(out, "  %-26s %10s %6s", r->name, "", "");
    else
      fprintf(out, "  %-26s %10.4g %6.1f", r->name, r->base * r->factor, r->factor);
    if (isfinite(r->reps_mean[0]))
      fprintf(out, " %14.2f %6ld\n", r->reps_mean[0], r->sets[0]);
    else
      fprintf(out, " %14s %6s\n", "none", "-");
  }
}

/* What `hypoload adapt` does once its flags are parsed: prints the calibration, each hop's
 * repetitions and the prescription of the condition to out. */
typedef struct {
  const AdaptCurve *hops;  /* size n_hops: the repetitions of one condition */
  const char *const *hop_names; /* size n_hops, for printing (may be NULL) */
  size_t n_hops;
  int calibrate;           /* 1: calibrate tau/delta with calib; 0: use p as given */
  AdaptCalibSetup calib;
  int sensitivity;         /* 1: print the +-20 % table (needs calibrate) */
  long program_sets;       /* > 0: also simulate this many sets per session over p->weeks */
} AdaptCliRequest;

/* Returns a CLI exit code (0, 1 user error, 2 solver, 3 out of memory). */
static int run_request(const AdaptParams *p0, const AdaptCliRequest *rq, FILE *out, FILE *err) {
  HlError e = {0};
  AdaptParams p = *p0;
  int st;
  if ((st = adapt_params_check(&p, &e)) < 0) {
    fprintf(err, "hypoload adapt: %s\n", e.msg);
    return exit_code(st);
  }
  if (rq->calibrate) {
    AdaptCalibResult cr;
    AdaptParams fitted;
    st = adapt_calibrate(&p, &rq->calib, &cr, &fitted, &e);
    if (st < 0) {
      fprintf(err, "hypoload adapt: calibration: %s\n", e.msg);
      return exit_code(st);
    }
    print_calibration(out, &rq->calib, &cr);
    p = fitted;
  }
  print_params(out, &p);

  double *reps = hl_malloc((rq->n_hops ? rq->n_hops : 1) * sizeof *reps);
  if (!reps) {
    fprintf(err, "hypoload adapt: out of memory\n");
    return CLI_INTERNAL_ERROR;
  }
  AdaptPrescription rx;
  st = adapt_prescribe(&p, rq->hops, rq->n_hops, &rx, reps, &e);
  if (st < 0) {
    fprintf(err, "hypoload adapt: %s\n", e.msg);
    hl_free(reps);
    return exit_code(st);
  }
  fprintf(out, "\n  %-4s %-34s %8s %8s %12s %14s\n", "hop", "force curve", "duration", "peak F", "stimulus",
          "repetitions");
  for (size_t i = 0; i < rq->n_hops; i++) {
    const AdaptCurve *c = &rq->hops[i];
    const char *name = rq->hop_names ? rq->hop_names[i] : "";
    size_t len = strlen(name);
    fprintf(out, "  %-4zu %-34s %7.3fs %8.4f %11.6fs ", i + 1, len > 34 ? name + len - 34 : name,
            adapt_curve_duration(c), adapt_curve_peak(c), adapt_curve_stimulus(c, p.threshold));
    if (isfinite(reps[i]))
      fprintf(out, "%14.2f\n", reps[i]);
    else
      fprintf(out, "%14s\n", "never");
  }
  hl_free(reps);
  char line[400];
  adapt_feasibility_line(&p, &rx, line, sizeof line);
  if (isfinite(rx.reps_mean)) {
    fprintf(out, "\nrepetitions      %.2f +- %.2f (mean +- SD over %zu hop%s) to +%.4g %% CSA (%.2f cm^2)\n",
            rx.reps_mean, rx.reps_sd, rx.n_hops, rx.n_hops == 1 ? "" : "s", 100 * p.target,
            p.target * p.baseline_csa);
    fprintf(out, "sets per session %ld sets of %d, %d sessions a week for %g week%s\n", rx.sets_per_session,
            p.reps_per_set, p.sessions_per_week, p.weeks, p.weeks == 1 ? "" : "s");
    fprintf(out, "weekly volume    %ld sets = %ld repetitions\n", rx.weekly_sets, rx.weekly_reps);
    fprintf(out, "after program    CSA +%.3f %% (simulated, mean over hops)\n", 100 * (rx.c_end - 1));
  } else {
    fprintf(out, "\nrepetitions      none reach +%.4g %% CSA: %s\n", 100 * p.target,
            st == ADAPT_NO_STIMULUS ? "the force never exceeds the threshold" : "not within the repetition limit");
  }
  fprintf(out, "feasibility      %s\n", line);

  if (rq->program_sets > 0 && rq->n_hops > 0) {
    long sessions = (long)floor(p.sessions_per_week * p.weeks + 0.5);
    if (sessions < 1) sessions = 1;
    double *cs = hl_calloc((size_t)sessions, sizeof *cs);
    if (!cs) return CLI_INTERNAL_ERROR;
    AdaptSchedule sch = {.reps_per_session = rq->program_sets * p.reps_per_set,
                         .reps_per_set = p.reps_per_set,
                         .set_rest = p.set_rest,
                         .max_sessions = sessions,
                         .session_interval = 7 * ADAPT_SECONDS_PER_DAY / p.sessions_per_week,
                         .c_session = cs};
    AdaptRun run;
    st = adapt_simulate(&p, &rq->hops[0], &sch, &run, &e);
    if (st < 0) {
      fprintf(err, "hypoload adapt: program: %s\n", e.msg);
      hl_free(cs);
      return exit_code(st);
    }
    fprintf(out, "\nprogram          %ld sets of %d of hop 1, %d sessions a week (CVODES: %ld steps)\n",
            rq->program_sets, p.reps_per_set, p.sessions_per_week, run.steps);
    fprintf(out, "  %-8s %-6s %12s %12s\n", "session", "week", "CSA gain %", "CSA cm^2");
    for (long k = 0; k < sessions; k++)
      fprintf(out, "  %-8ld %-6ld %12.4f %12.2f%s\n", k + 1, k / p.sessions_per_week + 1, 100 * (cs[k] - 1),
              p.baseline_csa * cs[k], cs[k] >= 1 + p.target ? "  target reached" : "");
    hl_free(cs);
  }

  if (rq->sensitivity && rq->calibrate && rq->n_hops > 0) {
    size_t nrows = 1 + 2 * adapt_sensitivity_rows(&rq->calib);
    AdaptSensRow *rows = hl_calloc(nrows, sizeof *rows);
    if (!rows) return CLI_INTERNAL_ERROR;
    const AdaptCurve *conds[1] = {rq->hops};
    size_t nh[1] = {rq->n_hops};
    st = adapt_sensitivity(p0, &rq->calib, conds, nh, 1, rows, &e);
    if (st < 0) {
      fprintf(err, "hypoload adapt: sensitivity: %s\n", e.msg);
      hl_free(rows);
      return exit_code(st);
    }
    print_sensitivity(out, rows, nrows);
    hl_free(rows);
  } else if (rq->sensitivity) {
    fprintf(err, "hypoload adapt: --sensitivity needs the calibration (drop --tau/--delta)\n");
  }
  return CLI_OK;
}

/* ---- reading force curves -------------------------------------------------------------------- */
typedef struct {
  const char *columns[MAX_COLS];
  size_t n_cols;
  double fmax[MAX_COLS];
  size_t n_fmax;
  double from, to; /* window, -inf/inf when not given */
} CurveSpec;

/* Splits a comma list in place into parts (at most max). */
static size_t split_list(char *s, const char **part, size_t max) {
  size_t n = 0;
  for (char *tok = strtok(s, ","); tok; tok = strtok(NULL, ","))
    if (n < max) part[n++] = tok;
    else return max + 1;
  return n;
}

/* Reads one force curve: sum of the columns over sum of fmax, within the window. The data
 * module's reader checks the table (times increasing, no NaN); force columns stay as written
 * (keep_degrees: an inDegrees=yes header must not turn a force column into radians). */
static int load_curve(const char *path, const CurveSpec *cs, Arena *a, AdaptCurve *out, HlError *err) {
  DataReadOptions ro = {.format = DATA_FMT_AUTO, .keep_degrees = 1};
  DataTable *t = NULL;
  HlError de;
  if (data_table_read(path, &ro, &t, &de) != HL_OK)
    return hl_error(err, de.code == HL_ERR_NOMEM ? ADAPT_NO_MEMORY : ADAPT_BAD_INPUT, "%s", de.msg);
  int st = ADAPT_OK;
  long col[MAX_COLS];
  for (size_t j = 0; j < cs->n_cols; j++) {
    col[j] = data_table_find(t, cs->columns[j]);
    if (col[j] < 0) {
      char have[200] = "";
      for (size_t k = 0; k < t->ncols && strlen(have) < 150; k++) {
        strncat(have, k > 0 ? ", " : "", sizeof have - strlen(have) - 1);
        strncat(have, t->names[k], sizeof have - strlen(have) - 1);
      }
      st = hl_error(err, ADAPT_BAD_INPUT, "%s: no column '%s' (columns: %s%s)", path, cs->columns[j],
                      have, t->ncols > 12 ? ", ..." : "");
      data_table_free(t);
      return st;
    }
  }
  double scale = 1;
  if (cs->n_fmax) {
    scale = 0;
    for (size_t j = 0; j < cs->n_fmax; j++) scale += cs->fmax[j];
  }
  double *tt = arena_calloc(a, t->nrows + 2, sizeof *tt), *ff = arena_calloc(a, t->nrows + 2, sizeof *ff);
  if (!tt || !ff) {
    data_table_free(t);
    return hl_error(err, ADAPT_NO_MEMORY, "%s: out of memory", path);
  }
  size_t n = 0;
  double prev_t = -INFINITY, prev_f = 0;
  for (size_t i = 0; i < t->nrows; i++) {
    double ti = t->time[i], fi = 0;
    for (size_t j = 0; j < cs->n_cols; j++) fi += data_table_col(t, (size_t)col[j])[i];
    fi /= scale;
    /* window: interpolated end points */
    if (ti >= cs->from && prev_t < cs->from && i > 0 && n == 0) {
      double w = (cs->from - prev_t) / (ti - prev_t);
      tt[n] = cs->from, ff[n] = prev_f + w * (fi - prev_f), n++;
    }
    if (ti >= cs->from && ti <= cs->to && !(n > 0 && tt[n - 1] >= ti)) tt[n] = ti, ff[n] = fi, n++;
    if (ti > cs->to && prev_t < cs->to && i > 0 && n > 0) {
      double w = (cs->to - prev_t) / (ti - prev_t);
      tt[n] = cs->to, ff[n] = prev_f + w * (fi - prev_f), n++;
    }
    prev_t = ti, prev_f = fi;
  }
  data_table_free(t);
  if (n < 2)
    return hl_error(err, ADAPT_BAD_INPUT, "%s: fewer than 2 samples in the window [%g, %g] s", path,
                      cs->from, cs->to);
  *out = (AdaptCurve){tt, ff, n};
  if (adapt_curve_check(out, err) < 0) {
    hl_error_prefix(err, "%s: ", path);
    return ADAPT_BAD_INPUT;
  }
  return ADAPT_OK;
}

/* ---- flags ------------------------------------------------------------------------------------ */
static int parse_num(const char *flag, const char *s, double *v, FILE *err) {
  char *end;
  errno = 0;
  double x = s ? strtod(s, &end) : 0;
  if (!s || end == s || *end || errno == ERANGE || !isfinite(x)) {
    fprintf(err, "hypoload adapt: %s expects a number, got '%s'\n", flag, s ? s : "(nothing)");
    return 0;
  }
  *v = x;
  return 1;
}

static int parse_int(const char *flag, const char *s, long lo, long hi, long *v, FILE *err) {
  double x;
  if (!parse_num(flag, s, &x, err)) return 0;
  if (x != floor(x) || x < (double)lo || x > (double)hi) {
    fprintf(err, "hypoload adapt: %s expects a whole number in %ld..%ld, got '%s'\n", flag, lo, hi, s);
    return 0;
  }
  *v = (long)x;
  return 1;
}

/* ---- --study: the interpreter's plan, its adaptation block --------------------------------------- */
static void diag_to_stderr(const LangDiag *d, void *ud) {
  (void)ud;
  fputs(d->rendered, stderr);
}

/* Loads the study (diagnostics to stderr), picks the block (by name, or the only one) and maps
 * its fields over the flags. *out keeps the study alive (its strings are used). */
static int study_params(const char *path, const char *name, Arena *a, AdaptParams *p, AdaptCliRequest *rq,
                        LangStudy **out, FILE *err) {
  char stdlib_buf[CLI_STDLIB_PATH_MAX];
  LangOptions opt = cli_lang_options(stdlib_buf);
  opt.sink = diag_to_stderr;
  LangStatus ls = lang_load_file(path, &opt, out);
  if (ls != LANG_OK) {
    fprintf(err, "hypoload adapt: --study %s: the study has errors (above)\n", path);
    return ls == LANG_ENOMEM ? CLI_INTERNAL_ERROR : CLI_USER_ERROR;
  }
  const HlPlan *pl = lang_study_plan(*out);
  const HlAdaptation *blk = NULL;
  for (size_t i = 0; i < pl->nadaptations; i++)
    if (!name || !strcmp(pl->adaptations[i].name, name)) {
      if (blk && !name) {
        fprintf(err, "hypoload adapt: %s declares several adaptation blocks ('%s', '%s', ...): choose one with "
                     "--adaptation NAME\n", path, blk->name, pl->adaptations[i].name);
        return CLI_USER_ERROR;
      }
      blk = &pl->adaptations[i];
    }
  if (!blk) {
    if (name) fprintf(err, "hypoload adapt: %s: no adaptation block named '%s'\n", path, name);
    else fprintf(err, "hypoload adapt: %s: the study declares no adaptation block\n", path);
    return CLI_USER_ERROR;
  }
  HlError e = {0};
  int st = adapt_study_params(blk, a, p, &rq->calib, &rq->calibrate, &e);
  if (st < 0) {
    char text[2 * HL_ERROR_MSG_MAX];
    if (e.file[0]) hl_error_format(&e, text, sizeof text); /* in the study: place, line, caret */
    else snprintf(text, sizeof text, "%s\n", e.msg);
    fprintf(err, "hypoload adapt: %s", text);
    return exit_code(st);
  }
  printf("study            %s, adaptation '%s' (%s:%d)\n", path, blk->name, blk->loc.file, blk->loc.line);
  return CLI_OK;
}

int cli_adapt(int argc, char **argv) {
  FILE *err = stderr;
  AdaptParams p;
  adapt_params_default(&p);
  AdaptCliRequest rq;
  memset(&rq, 0, sizeof rq);
  rq.calibrate = 1;
  adapt_calib_default(&rq.calib);
  CurveSpec cs = {.from = -INFINITY, .to = INFINITY};
  const char *force[MAX_HOPS], *anchor[MAX_HOPS];
  size_t n_force = 0, n_anchor = 0;
  char *col_arg = NULL, *fmax_arg = NULL, *td_arg = NULL;
  const char *study = NULL, *block = NULL;
  int bad = 0, given_tau = 0, given_delta = 0;
  double target_pct = NAN, budget_min = NAN; /* flags in percent and minutes */

  for (int i = 1; i < argc && !bad; i++) {
    const char *a = argv[i];
    const char *v = i + 1 < argc ? argv[i + 1] : NULL;
    double x;
    long k;
#define NUM(flag, dst)                                        \
  if (!strcmp(a, flag)) {                                     \
    if (!parse_num(flag, v, &x, err)) { bad = 1; break; }     \
    dst = x;                                                  \
    i++;                                                      \
    continue;                                                 \
  }
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      fputs(usage_text, stdout);
      return CLI_OK;
    }
    if (!strcmp(a, "--force") || !strcmp(a, "--anchor")) {
      if (!v) { fprintf(err, "hypoload adapt: %s expects a file\n", a); bad = 1; break; }
      int is_force = !strcmp(a, "--force");
      if ((is_force ? n_force : n_anchor) >= MAX_HOPS) {
        fprintf(err, "hypoload adapt: at most %d %s files\n", MAX_HOPS, a);
        bad = 1;
        break;
      }
      if (is_force) force[n_force++] = v;
      else anchor[n_anchor++] = v;
      i++;
      continue;
    }
    if (!strcmp(a, "--column") || !strcmp(a, "--fmax") || !strcmp(a, "--law") || !strcmp(a, "--stimulus") ||
        !strcmp(a, "--study") || !strcmp(a, "--adaptation") || !strcmp(a, "--touchdowns")) {
      if (!v) { fprintf(err, "hypoload adapt: %s expects a value\n", a); bad = 1; break; }
      if (!strcmp(a, "--column")) col_arg = argv[i + 1];
      else if (!strcmp(a, "--touchdowns")) td_arg = argv[i + 1];
      else if (!strcmp(a, "--fmax")) fmax_arg = argv[i + 1];
      else if (!strcmp(a, "--law")) p.law = v;
      else if (!strcmp(a, "--stimulus")) {
        if (!strcmp(v, "anchored")) rq.calib.stimulus = ADAPT_STIM_ANCHORED;
        else if (!strcmp(v, "protocol")) rq.calib.stimulus = ADAPT_STIM_PROTOCOL;
        else { fprintf(err, "hypoload adapt: --stimulus expects 'anchored' or 'protocol', got '%s'\n", v); bad = 1; }
      } else if (!strcmp(a, "--study")) study = v;
      else block = v;
      i++;
      continue;
    }
    if (!strcmp(a, "--sensitivity")) { rq.sensitivity = 1; continue; }
    if (!strcmp(a, "--fit-cmax")) { rq.calib.fit_c_max = 1; continue; }
    if (!strcmp(a, "--tau")) { given_tau = 1; }
    if (!strcmp(a, "--delta")) { given_delta = 1; }
    NUM("--tau", p.tau)
    NUM("--delta", p.delta)
    NUM("--cmax", p.c_max)
    NUM("--threshold", p.threshold)
    NUM("--target", target_pct)
    NUM("--disuse-rate", p.disuse_rate)
    NUM("--disuse-floor", p.disuse_floor)
    NUM("--weeks", p.weeks)
    NUM("--set-rest", p.set_rest)
    NUM("--session-budget", budget_min)
    NUM("--baseline-csa", p.baseline_csa)
    NUM("--anchor-reps", rq.calib.anchor_reps)
    NUM("--max-reps", p.max_reps)
    NUM("--from", cs.from)
    NUM("--to", cs.to)
#undef NUM
    if (!strcmp(a, "--reps-per-set") || !strcmp(a, "--sessions-per-week") || !strcmp(a, "--program")) {
      if (!parse_int(a, v, 1, 100000, &k, err)) { bad = 1; break; }
      if (!strcmp(a, "--reps-per-set")) p.reps_per_set = (int)k;
      else if (!strcmp(a, "--sessions-per-week")) {
        if (k > 14) { fprintf(err, "hypoload adapt: --sessions-per-week expects 1..14\n"); bad = 1; break; }
        p.sessions_per_week = (int)k;
      } else rq.program_sets = k;
      i++;
      continue;
    }
    fprintf(err, "hypoload adapt: unknown option '%s' (try 'hypoload adapt --help')\n", a);
    bad = 1;
  }
  if (bad) return CLI_USER_ERROR;
  if (!isnan(target_pct)) p.target = target_pct / 100;
  if (!isnan(budget_min)) p.session_budget = budget_min * 60;
  if (!n_force) {
    fprintf(err, "hypoload adapt: --force FILE is required\n%s", usage_text);
    return CLI_USER_ERROR;
  }
  if (!col_arg) {
    fprintf(err, "hypoload adapt: --column NAME is required (e.g. --column quadriceps)\n");
    return CLI_USER_ERROR;
  }
  if (!(cs.from < cs.to)) {
    fprintf(err, "hypoload adapt: --from must be before --to\n");
    return CLI_USER_ERROR;
  }
  if (given_tau || given_delta) rq.calibrate = 0;
  if (block && !study) {
    fprintf(err, "hypoload adapt: --adaptation NAME needs --study S\n");
    return CLI_USER_ERROR;
  }

  Arena arena;
  arena_init(&arena);
  int rc = CLI_OK;
  HlError e = {0};
  LangStudy *ls = NULL;
  if (study && (rc = study_params(study, block, &arena, &p, &rq, &ls, err)) != CLI_OK) goto done;
  char *cols = arena_strdup(&arena, col_arg), *fm = fmax_arg ? arena_strdup(&arena, fmax_arg) : NULL;
  /* --touchdowns: each file gives n_td - 1 repetitions */
  double td[MAX_HOPS + 1];
  size_t n_td = 0;
  if (td_arg) {
    char *tds = arena_strdup(&arena, td_arg);
    const char *parts[MAX_HOPS + 1];
    n_td = tds ? split_list(tds, parts, MAX_HOPS + 1) : 0;
    int ok = n_td >= 2 && n_td <= MAX_HOPS + 1;
    for (size_t k = 0; ok && k < n_td; k++)
      ok = parse_num("--touchdowns", parts[k], &td[k], err) && (k == 0 || td[k] > td[k - 1]);
    if (!ok) {
      fprintf(err, "hypoload adapt: --touchdowns expects 2 to %d increasing times (s), comma-separated\n",
              MAX_HOPS + 1);
      rc = CLI_USER_ERROR;
      goto done;
    }
  }
  size_t per_file = n_td ? n_td - 1 : 1, n_hops = n_force * per_file;
  if (n_hops > MAX_HOPS) {
    fprintf(err, "hypoload adapt: at most %d repetitions in all (%zu files x %zu)\n", MAX_HOPS, n_force, per_file);
    rc = CLI_USER_ERROR;
    goto done;
  }
  AdaptCurve *hops = arena_calloc(&arena, n_hops, sizeof *hops);
  const char **hop_names = arena_calloc(&arena, n_hops, sizeof *hop_names);
  AdaptCurve *anchors = arena_calloc(&arena, n_anchor ? n_anchor : 1, sizeof *anchors);
  double *rt = arena_calloc(&arena, REF_SAMPLES, sizeof *rt), *rf = arena_calloc(&arena, REF_SAMPLES, sizeof *rf);
  if (!cols || (fmax_arg && !fm) || !hops || !hop_names || !anchors || !rt || !rf) {
    fprintf(err, "hypoload adapt: out of memory\n");
    rc = CLI_INTERNAL_ERROR;
    goto done;
  }
  cs.n_cols = split_list(cols, cs.columns, MAX_COLS);
  if (cs.n_cols == 0 || cs.n_cols > MAX_COLS) {
    fprintf(err, "hypoload adapt: --column expects 1 to %d comma-separated names\n", MAX_COLS);
    rc = CLI_USER_ERROR;
    goto done;
  }
  if (fm) {
    const char *parts[MAX_COLS];
    size_t n = split_list(fm, parts, MAX_COLS);
    if (n != cs.n_cols) {
      fprintf(err, "hypoload adapt: --fmax needs one value per column (%zu columns, %zu values)\n", cs.n_cols, n);
      rc = CLI_USER_ERROR;
      goto done;
    }
    for (size_t j = 0; j < n; j++) {
      if (!parse_num("--fmax", parts[j], &cs.fmax[j], err) || !(cs.fmax[j] > 0)) {
        if (cs.fmax[j] <= 0) fprintf(err, "hypoload adapt: --fmax values must be > 0 N\n");
        rc = CLI_USER_ERROR;
        goto done;
      }
    }
    cs.n_fmax = n;
  }
  for (size_t i = 0; i < n_force; i++)
    for (size_t k = 0; k < per_file; k++) {
      CurveSpec w = cs;
      size_t h = i * per_file + k;
      hop_names[h] = force[i];
      if (n_td) {
        w.from = td[k], w.to = td[k + 1];
        char name[300];
        snprintf(name, sizeof name, "%s [%g-%g]", force[i], td[k], td[k + 1]);
        hop_names[h] = arena_strdup(&arena, name);
        if (!hop_names[h]) hop_names[h] = force[i];
      }
      int st = load_curve(force[i], &w, &arena, &hops[h], &e);
      if (st != ADAPT_OK) {
        fprintf(err, "hypoload adapt: %s\n", e.msg);
        rc = exit_code(st < 0 ? st : ADAPT_BAD_INPUT);
        goto done;
      }
    }
  for (size_t i = 0; i < n_anchor; i++) {
    int st = load_curve(anchor[i], &cs, &arena, &anchors[i], &e);
    if (st != ADAPT_OK) {
      fprintf(err, "hypoload adapt: anchor: %s\n", e.msg);
      rc = exit_code(st < 0 ? st : ADAPT_BAD_INPUT);
      goto done;
    }
  }
  if (!n_anchor) { /* docs/FORMULATION.md 8.6 reference hop */
    anchors[0] = adapt_synthetic_hop(rt, rf, REF_SAMPLES, 0.7, 0.3, 0.5);
    n_anchor = 1;
    if (rq.calibrate && rq.calib.stimulus == ADAPT_STIM_ANCHORED)
      printf("note             no --anchor: anchored to the reference 1 g hop of docs/FORMULATION.md 8.6\n"
             "                 (0.7 sin(pi t/0.3 s) in contact, 0.5 s cycle)\n");
  }
  rq.calib.anchor_hops = anchors;
  rq.calib.n_anchor_hops = n_anchor;
  rq.hops = hops;
  rq.hop_names = hop_names;
  rq.n_hops = n_hops;
  rc = run_request(&p, &rq, stdout, err);
done:
  lang_study_free(ls);
  arena_free(&arena);
  return rc;
}
