/* results_json_write.c: results.json writer (schema in docs/RESULTS.md). Keys are written in
 * one fixed order; numbers in the shortest form that reads back to the same double; NaN as
 * null and infinities as the strings "Infinity" / "-Infinity". The file is written to a
 * temporary name beside the target, flushed, and renamed over it, so a reader never sees a
 * half-written results file. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "hypoload/fs.h"
#include "results_impl.h"

typedef struct {
  FILE *f;
  int depth;
  int first; /* no comma needed before the next member */
} W;

static void nl(W *w) {
  fputc('\n', w->f);
  for (int i = 0; i < w->depth; i++) fputs("  ", w->f);
}

static void sep(W *w) {
  if (!w->first) fputc(',', w->f);
  w->first = 0;
}

static void str(W *w, const char *s) {
  fputc('"', w->f);
  for (const unsigned char *p = (const unsigned char *)(s ? s : ""); *p; p++) {
    switch (*p) {
    case '"': fputs("\\\"", w->f); break;
    case '\\': fputs("\\\\", w->f); break;
    case '\n': fputs("\\n", w->f); break;
    case '\t': fputs("\\t", w->f); break;
    case '\r': fputs("\\r", w->f); break;
    default:
      if (*p < 0x20) fprintf(w->f, "\\u%04x", *p);
      else fputc(*p, w->f);
    }
  }
  fputc('"', w->f);
}

static void num(W *w, double x) {
  if (isnan(x)) { fputs("null", w->f); return; }
  if (isinf(x)) { fputs(x > 0 ? "\"Infinity\"" : "\"-Infinity\"", w->f); return; }
  char buf[40];
  for (int prec = 15; prec <= 17; prec++) { /* shortest of 15..17 digits that round-trips */
    snprintf(buf, sizeof buf, "%.*g", prec, x);
    if (strtod(buf, NULL) == x) break;
  }
  fputs(buf, w->f);
}

static void key(W *w, const char *k) {
  sep(w);
  nl(w);
  str(w, k);
  fputs(": ", w->f);
}

static void open(W *w, const char *k, char c) {
  if (k) key(w, k);
  else { sep(w); nl(w); }
  fputc(c, w->f);
  w->depth++;
  w->first = 1;
}

static void close_(W *w, char c) {
  w->depth--;
  if (!w->first) nl(w);
  fputc(c, w->f);
  w->first = 0;
}

static void kstr(W *w, const char *k, const char *s) { key(w, k); str(w, s); }
static void knum(W *w, const char *k, double x) { key(w, k); num(w, x); }
static void kint(W *w, const char *k, long x) { key(w, k); fprintf(w->f, "%ld", x); }
static void kbool(W *w, const char *k, int b) { key(w, k); fputs(b ? "true" : "false", w->f); }

/* A number array on one line (long series stay readable and compact). */
static void knums(W *w, const char *k, const double *x, size_t n) {
  key(w, k);
  fputc('[', w->f);
  for (size_t i = 0; i < n; i++) {
    if (i) fputs(", ", w->f);
    num(w, x[i]);
  }
  fputc(']', w->f);
}

static void stat(W *w, const char *k, ResultsStat s) {
  open(w, k, '{');
  knum(w, "mean", s.mean);
  knum(w, "sd", s.sd);
  kint(w, "n", (long)s.n);
  close_(w, '}');
}

static void peak_impulse(W *w, const char *k, ResultsPeakImpulse p) {
  open(w, k, '{');
  knum(w, "peak", p.peak);
  knum(w, "impulse", p.impulse);
  close_(w, '}');
}

static void adapt_params(W *w, const AdaptParams *p) {
  open(w, "adaptation", '{');
  kstr(w, "law", p->law ? p->law : "wisdom2015");
  knum(w, "tau", p->tau);
  knum(w, "delta", p->delta);
  knum(w, "c_max", p->c_max);
  knum(w, "threshold", p->threshold);
  knum(w, "target", p->target);
  knum(w, "disuse_rate", p->disuse_rate);
  knum(w, "disuse_floor", p->disuse_floor);
  knum(w, "baseline_csa", p->baseline_csa);
  kint(w, "reps_per_set", p->reps_per_set);
  kint(w, "sessions_per_week", p->sessions_per_week);
  knum(w, "weeks", p->weeks);
  knum(w, "set_rest", p->set_rest);
  knum(w, "session_budget", p->session_budget);
  knum(w, "max_reps", p->max_reps);
  close_(w, '}');
}

static void prescription(W *w, const ResultsCondition *c) {
  if (!c->has_prescription) { key(w, "prescription"); fputs("null", w->f); return; }
  const AdaptPrescription *x = &c->rx;
  open(w, "prescription", '{');
  kint(w, "n_hops", (long)x->n_hops);
  knum(w, "reps_mean", x->reps_mean);
  knum(w, "reps_sd", x->reps_sd);
  knum(w, "stimulus_mean", x->stimulus_mean);
  knum(w, "rep_duration", x->rep_duration);
  kint(w, "sets_per_session", x->sets_per_session);
  kint(w, "sessions", x->sessions);
  kint(w, "weekly_sets", x->weekly_sets);
  kint(w, "weekly_reps", x->weekly_reps);
  knum(w, "session_time", x->session_time);
  kbool(w, "feasible", x->feasible);
  knum(w, "c_end", x->c_end);
  kstr(w, "status", adapt_status_name(x->status));
  close_(w, '}');
}

/* The band over the assumptions (written only when the sensitivity ran). */
static void sens_band(W *w, const ResultsCondition *c) {
  const ResultsSensBand *b = &c->band;
  if (!c->has_prescription || !b->present) return;
  open(w, "sensitivity", '{');
  knum(w, "reps_low", b->reps_low);
  knum(w, "reps_high", b->reps_high);
  kint(w, "sets_low", b->sets_low);
  kint(w, "sets_high", b->sets_high);
  kstr(w, "dominant", b->dominant);
  open(w, "tried", '[');
  for (size_t i = 0; i < b->ntried; i++) {
    open(w, NULL, '{');
    kstr(w, "assumption", b->tried[i].assumption);
    knum(w, "change", b->tried[i].change);
    knum(w, "reps", b->tried[i].reps);
    kint(w, "sets", b->tried[i].sets);
    close_(w, '}');
  }
  close_(w, ']');
  close_(w, '}');
}

static void condition(W *w, const Results *r, const ResultsCondition *c) {
  open(w, NULL, '{');
  kstr(w, "name", c->name);
  knum(w, "gravity", c->gravity);
  kint(w, "n_jobs", (long)c->njobs);
  if (c->nwarnings || c->nfailures) {
    kint(w, "n_warnings", (long)c->nwarnings);
    kint(w, "n_failures", (long)c->nfailures);
  }
  open(w, "grf", '{');
  stat(w, "peak", c->grf_peak);
  stat(w, "impulse", c->grf_impulse);
  close_(w, '}');
  open(w, "joints", '[');
  for (size_t k = 0; k < r->njoints; k++) {
    open(w, NULL, '{');
    kstr(w, "joint", r->joint_names[k]);
    stat(w, "njm_peak", c->njm_peak[k]);
    stat(w, "njm_impulse", c->njm_impulse[k]);
    stat(w, "jrf_peak", c->jrf_peak[k]);
    stat(w, "jrf_impulse", c->jrf_impulse[k]);
    close_(w, '}');
  }
  close_(w, ']');
  open(w, "quadriceps", '[');
  for (size_t m = 0; r->nmuscles && m <= r->nmuscles; m++) {
    open(w, NULL, '{');
    kstr(w, "muscle", results_muscle_label(r, m));
    stat(w, "peak", c->quad_peak[m]);
    close_(w, '}');
  }
  close_(w, ']');
  prescription(w, c);
  sens_band(w, c);
  close_(w, '}');
}

static void findings(W *w, const char *k, const ResultsFinding *f, size_t n) {
  open(w, k, '[');
  for (size_t i = 0; i < n; i++) {
    open(w, NULL, '{');
    kstr(w, "name", f[i].name);
    kstr(w, "where", f[i].where);
    kint(w, "interval", f[i].interval);
    kint(w, "count", f[i].count);
    knum(w, "t0", f[i].t0);
    knum(w, "t1", f[i].t1);
    knum(w, "value", f[i].value);
    kbool(w, "warn", f[i].warn);
    close_(w, '}');
  }
  close_(w, ']');
}

/* The credibility checks (docs/RESULTS.md "Credibility checks"); nothing when not checked. */
static void checks(W *w, const ResultsChecks *c) {
  if (!c->done) return;
  open(w, "checks", '{');
  kstr(w, "light", results_light_name(c->light));
  kstr(w, "reason", c->reason);
  kint(w, "bounds_total", c->bounds_total);
  findings(w, "bounds", c->bounds, c->nbounds);
  findings(w, "rows", c->rows, c->nrows);
  findings(w, "integration", c->integ, c->ninteg);
  knum(w, "max_residual", c->max_residual);
  kstr(w, "residual_at", c->residual_at);
  findings(w, "mesh", c->mesh, c->nmesh);
  knum(w, "seconds", c->seconds);
  knum(w, "mesh_seconds", c->mesh_seconds);
  if (c->nsens) {
    findings(w, "sensitivity", c->sens, c->nsens);
    knum(w, "sensitivity_seconds", c->sens_seconds);
  }
  close_(w, '}');
}

static void job(W *w, const Results *r, const ResultsJob *j) {
  open(w, NULL, '{');
  kstr(w, "subject", j->subject);
  kstr(w, "condition", j->condition);
  kstr(w, "trial", j->trial);
  kstr(w, "guess", j->guess);
  kstr(w, "status", results_job_status_name(j->status));
  kbool(w, "kept", j->kept);
  open(w, "ipopt", '{');
  kint(w, "status", j->ipopt_status);
  kstr(w, "message", j->ipopt_message);
  kint(w, "iterations", j->iterations);
  close_(w, '}');
  knum(w, "solve_time", j->solve_time);
  kstr(w, "message", j->message);
  knum(w, "cost", j->cost);
  open(w, "terms", '{');
  for (size_t i = 0; i < j->nterms; i++) knum(w, j->terms[i].name, j->terms[i].value);
  close_(w, '}');
  knum(w, "body_mass", j->body_mass);
  double win[2] = {j->t0, j->t1};
  knums(w, "window", win, 2);
  knums(w, "touchdowns", j->touchdowns, j->ntouchdowns);
  open(w, "grf", '{');
  knum(w, "peak", j->grf.peak);
  knum(w, "impulse", j->grf.impulse);
  open(w, "cycles", '[');
  for (size_t i = 0; i < j->ncycles; i++) peak_impulse(w, NULL, j->grf_cycles[i]);
  close_(w, ']');
  close_(w, '}');
  open(w, "tracking", '[');
  for (size_t i = 0; i < j->ntracking; i++) {
    const ResultsTracking *t = &j->tracking[i];
    open(w, NULL, '{');
    kstr(w, "signal", t->name);
    kstr(w, "kind", t->kind);
    kstr(w, "unit", t->unit);
    knum(w, "rmse", t->rmse);
    knum(w, "max_error", t->max_error);
    knum(w, "threshold", t->threshold);
    kbool(w, "pass", t->pass);
    close_(w, '}');
  }
  close_(w, ']');
  kbool(w, "tracking_pass", j->tracking_pass);
  if (j->marker_errors.present) { /* only for trials from motion capture */
    const ResultsMarkerErrors *me = &j->marker_errors;
    open(w, "marker_errors", '{');
    kint(w, "frames", me->frames);
    kint(w, "markers", me->markers);
    knum(w, "rms", me->rms);
    knum(w, "max", me->max);
    kstr(w, "max_marker", me->max_marker);
    knum(w, "max_time", me->max_time);
    close_(w, '}');
  }
  open(w, "reserves", '[');
  for (size_t i = 0; i < j->nreserves; i++) {
    const ResultsReserve *v = &j->reserves[i];
    open(w, NULL, '{');
    kstr(w, "dof", v->name);
    knum(w, "peak_reserve", v->peak_reserve);
    knum(w, "peak_njm", v->peak_njm);
    knum(w, "limit", v->limit);
    kbool(w, "pass", v->pass);
    close_(w, '}');
  }
  close_(w, ']');
  kbool(w, "reserves_pass", j->reserves_pass);
  checks(w, &j->check);
  open(w, "joints", '[');
  for (size_t k = 0; k < r->njoints; k++) {
    const ResultsJoint *jt = &j->joints[k];
    open(w, NULL, '{');
    kstr(w, "joint", r->joint_names[k]);
    knum(w, "njm_peak", jt->njm.peak);
    knum(w, "njm_impulse", jt->njm.impulse);
    knum(w, "njm_impulse_abs", jt->njm_impulse_abs);
    knum(w, "njm_impulse_raw", jt->njm_impulse_raw);
    knum(w, "jrf_peak", jt->jrf.peak);
    knum(w, "jrf_impulse", jt->jrf.impulse);
    close_(w, '}');
  }
  close_(w, ']');
  open(w, "quadriceps", '[');
  for (size_t m = 0; r->nmuscles && m <= r->nmuscles; m++) {
    open(w, NULL, '{');
    kstr(w, "muscle", results_muscle_label(r, m));
    knum(w, "peak", j->quads[m].peak);
    knum(w, "impulse", j->quads[m].impulse);
    close_(w, '}');
  }
  close_(w, ']');
  kstr(w, "sto", j->sto);
  const ResultsSeries *s = &j->series;
  open(w, "series", '{');
  knums(w, "time", s->time, s->nrows);
  open(w, "columns", '[');
  for (size_t c = 0; c < s->ncols; c++) {
    open(w, NULL, '{');
    kstr(w, "name", s->names[c]);
    kstr(w, "group", s->groups[c]);
    kstr(w, "unit", s->units[c]);
    knums(w, "values", s->data + c * s->nrows, s->nrows);
    close_(w, '}');
  }
  close_(w, ']');
  close_(w, '}');
  close_(w, '}');
}

static void names(W *w, const char *k, const char *const *v, size_t n) {
  key(w, k);
  fputc('[', w->f);
  for (size_t i = 0; i < n; i++) {
    if (i) fputs(", ", w->f);
    str(w, v[i]);
  }
  fputc(']', w->f);
}

static void document(W *w, const Results *r) {
  open(w, NULL, '{');
  kstr(w, "format", RESULTS_FORMAT);
  kint(w, "schema_version", RESULTS_SCHEMA_VERSION);
  kstr(w, "study", r->study);
  kstr(w, "hypoload_version", r->version);
  names(w, "joints", r->joint_names, r->njoints);
  names(w, "muscles", r->muscle_names, r->nmuscles);
  adapt_params(w, &r->adapt);
  open(w, "conditions", '[');
  for (size_t c = 0; c < r->nconditions; c++) condition(w, r, &r->conditions[c]);
  close_(w, ']');
  open(w, "jobs", '[');
  for (size_t i = 0; i < r->njobs; i++) job(w, r, &r->jobs[i]);
  close_(w, ']');
  if (r->nscalings) { /* only for studies that scale a subject */
    open(w, "scaling", '[');
    for (size_t i = 0; i < r->nscalings; i++) {
      const ResultsScaling *x = &r->scalings[i];
      open(w, NULL, '{');
      kstr(w, "subject", x->subject);
      kstr(w, "model", x->model);
      knum(w, "mass_before", x->mass_before);
      knum(w, "mass_after", x->mass_after);
      open(w, "factors", '[');
      for (size_t b = 0; b < x->nbodies; b++) {
        open(w, NULL, '{');
        kstr(w, "body", x->bodies[b]);
        for (int k = 0; k < 3; k++) knum(w, (const char *[]){"x", "y", "z"}[k], x->factors[3 * b + (size_t)k]);
        close_(w, '}');
      }
      close_(w, ']');
      kbool(w, "placed", x->placed);
      kint(w, "markers", x->markers);
      knum(w, "rms", x->rms);
      knum(w, "max", x->max);
      kstr(w, "max_marker", x->max_marker);
      close_(w, '}');
    }
    close_(w, ']');
  }
  close_(w, '}');
  fputc('\n', w->f);
}

static int io_fail(HlError *err, const char *path, const char *what) {
  if (err) {
    err->code = HL_ERR_IO;
    snprintf(err->msg, sizeof err->msg, "%.600s: %.100s: %s", path, what, strerror(errno));
  }
  return HL_ERR_IO;
}

int results_write_json(const Results *r, const char *path, HlError *err) {
  FsTmp t;
  if (fs_tmp_open(&t, path, NULL) != HL_OK) return io_fail(err, t.tmp, "cannot create");
  W w = {t.f, 0, 1};
  document(&w, r);
  HlError fe;
  if (fs_tmp_commit(&t, true, &fe) != HL_OK)
    return io_fail(err, path, strstr(fe.msg, "rename") ? "cannot rename the temporary file" : "write failed");
  return HL_OK;
}
