/* results_analysis.c: post-processing of a solved trial (docs/FORMULATION.md section 9): RMSE, signed
 * peaks and impulses per cycle, body-weight normalisation, mean +- SD, the reserve rule. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hypoload/results.h"

#define G_EARTH 9.81 /* m/s^2: body weight = mass * 9.81 N, as the data module (spec: BW at 1 g) */

void results_rmse(const double *sim, const double *ref, size_t n, double *rmse, double *max_err) {
  double s = 0, m = 0;
  for (size_t k = 0; k < n; k++) {
    double e = fabs(sim[k] - ref[k]);
    s += e * e;
    if (e > m) m = e;
  }
  *rmse = n ? sqrt(s / (double)n) : NAN;
  *max_err = n ? m : NAN;
}

/* x at time u by linear interpolation inside segment k = [t[k], t[k+1]]. */
static double lerp(const double *t, const double *x, size_t k, double u) {
  double w = (u - t[k]) / (t[k + 1] - t[k]);
  return x[k] + w * (x[k + 1] - x[k]);
}

/* Walks the piecewise-linear signal over [a, b]: calls seg(ta, xa, tb, xb) per sub-segment. */
typedef void (*SegFn)(double ta, double xa, double tb, double xb, void *ud);
static int walk(const double *t, const double *x, size_t n, double a, double b, SegFn seg, void *ud) {
  if (n < 2) return HL_ERR_INPUT;
  if (a < t[0]) a = t[0];
  if (b > t[n - 1]) b = t[n - 1];
  if (!(a < b)) return HL_ERR_INPUT;
  for (size_t k = 0; k + 1 < n; k++) {
    if (t[k + 1] <= a || t[k] >= b) continue;
    double ta = t[k] < a ? a : t[k], tb = t[k + 1] > b ? b : t[k + 1];
    seg(ta, lerp(t, x, k, ta), tb, lerp(t, x, k, tb), ud);
  }
  return HL_OK;
}

typedef struct { double peak, absmax, impulse, absint; } Acc;

static void acc_point(Acc *s, double v) {
  if (fabs(v) > s->absmax) { s->absmax = fabs(v); s->peak = v; }
}

static void acc_seg(double ta, double xa, double tb, double xb, void *ud) {
  Acc *s = ud;
  double h = tb - ta;
  acc_point(s, xa);
  acc_point(s, xb);
  s->impulse += 0.5 * h * (xa + xb);
  if ((xa >= 0) == (xb >= 0)) {
    s->absint += 0.5 * h * fabs(xa + xb);
  } else { /* the zero crossing splits the segment into two triangles */
    double tz = h * fabs(xa) / (fabs(xa) + fabs(xb));
    s->absint += 0.5 * (tz * fabs(xa) + (h - tz) * fabs(xb));
  }
}

int results_peak_impulse(const double *t, const double *x, size_t n, double a, double b,
                         ResultsPeakImpulse *out) {
  Acc s = {0, -1, 0, 0};
  int st = walk(t, x, n, a, b, acc_seg, &s);
  if (st < 0) return st;
  out->peak = s.peak;
  out->impulse = s.impulse;
  return HL_OK;
}

double results_abs_integral(const double *t, const double *x, size_t n, double a, double b) {
  Acc s = {0, -1, 0, 0};
  return walk(t, x, n, a, b, acc_seg, &s) < 0 ? NAN : s.absint;
}

int results_cycles(const double *t, const double *x, size_t n, const double *td, size_t ntd,
                   ResultsPeakImpulse *out) {
  for (size_t i = 0; i + 1 < ntd; i++) {
    int st = results_peak_impulse(t, x, n, td[i], td[i + 1], &out[i]);
    if (st < 0) return st;
  }
  return HL_OK;
}

ResultsStat results_stat(const double *x, size_t n) {
  ResultsStat s = {NAN, NAN, 0};
  double sum = 0;
  for (size_t i = 0; i < n; i++)
    if (!isnan(x[i])) { sum += x[i]; s.n++; }
  if (s.n == 0) return s;
  s.mean = sum / (double)s.n;
  double ss = 0; /* two-pass: no cancellation for nearly equal values */
  for (size_t i = 0; i < n; i++)
    if (!isnan(x[i])) ss += (x[i] - s.mean) * (x[i] - s.mean);
  s.sd = s.n > 1 ? sqrt(ss / (double)(s.n - 1)) : 0;
  return s;
}

void results_reserve_check(ResultsReserve *r) {
  double rel = 0.1 * fabs(r->peak_njm);
  r->limit = rel > 5.0 ? rel : 5.0;
  r->pass = fabs(r->peak_reserve) <= r->limit;
}

/* The default RMSE limits (RESULTS_THRESHOLD_LIST): the upper ends of Hicks et al. 2015 for
 * rotations and translations, the project's defaults for GRF and moments. */
double results_tracking_threshold(const char *kind) {
  if (strcmp(kind, "rotation") == 0) return RESULTS_RMS_ROTATION;
  if (strcmp(kind, "translation") == 0) return RESULTS_RMS_TRANSLATION;
  if (strcmp(kind, "grf") == 0) return RESULTS_RMS_GRF;
  if (strcmp(kind, "moment") == 0) return RESULTS_RMS_MOMENT;
  return NAN;
}

double results_to_bw(double newtons, double mass) { return newtons / (mass * G_EARTH); }
double results_per_kg(double value, double mass) { return value / mass; }

int results_series_cycle(const ResultsSeries *s, size_t c, double a, double b, size_t npts,
                         double *out) {
  if (c >= s->ncols || s->nrows < 2 || npts < 2 || !(a < b)) return HL_ERR_INPUT;
  const double *t = s->time, *x = s->data + c * s->nrows;
  size_t k = 0, n = s->nrows;
  for (size_t i = 0; i < npts; i++) {
    double u = a + (b - a) * (double)i / (double)(npts - 1);
    if (u <= t[0]) { out[i] = x[0]; continue; }
    if (u >= t[n - 1]) { out[i] = x[n - 1]; continue; }
    while (k + 2 < n && t[k + 1] < u) k++;
    out[i] = lerp(t, x, k, u);
  }
  return HL_OK;
}

static int fail(HlError *err, int st, const ResultsJob *j, const char *what) {
  if (err) {
    err->code = st;
    snprintf(err->msg, sizeof err->msg, "job %s/%s/%s/%s: %s", j->subject, j->condition,
             j->trial, j->guess, what);
  }
  return st;
}

static int window(const ResultsSeries *s, long c, double a, double b, ResultsPeakImpulse *pi) {
  return results_peak_impulse(s->time, s->data + (size_t)c * s->nrows, s->nrows, a, b, pi);
}

int results_analyse_job(Results *r, ResultsJob *j, HlError *err) {
  const ResultsSeries *s = &j->series;
  if (s->nrows < 2) return fail(err, HL_ERR_INPUT, j, "series needs at least 2 samples");
  double a = j->t0, b = j->t1;
  if (!(a < b)) return fail(err, HL_ERR_INPUT, j, "analysis window t0 < t1 expected");
  if (!(j->body_mass > 0)) return fail(err, HL_ERR_INPUT, j, "body_mass > 0 expected");

  long g = results_series_find(s, "grf", "vertical");
  for (size_t c = 0; g < 0 && c < s->ncols; c++)
    if (strcmp(s->groups[c], "grf") == 0) g = (long)c;
  if (g >= 0) {
    if (j->ntouchdowns >= 2) {
      if (j->ncycles != j->ntouchdowns - 1) {
        j->grf_cycles = NULL; /* the old array lives in the arena; a new one is needed */
        j->ncycles = 0;
      }
      if (!j->grf_cycles) {
        Arena *ar = &r->arena;
        j->grf_cycles = arena_calloc(ar, j->ntouchdowns - 1, sizeof *j->grf_cycles);
        if (!j->grf_cycles) return fail(err, HL_ERR_NOMEM, j, "out of memory");
      }
      j->ncycles = j->ntouchdowns - 1;
      if (results_cycles(s->time, s->data + (size_t)g * s->nrows, s->nrows, j->touchdowns,
                         j->ntouchdowns, j->grf_cycles) < 0)
        return fail(err, HL_ERR_INPUT, j, "touchdowns outside the series");
      double pk = 0, im = 0;
      for (size_t i = 0; i < j->ncycles; i++) { pk += j->grf_cycles[i].peak; im += j->grf_cycles[i].impulse; }
      j->grf.peak = pk / (double)j->ncycles;
      j->grf.impulse = im / (double)j->ncycles;
    } else if (window(s, g, a, b, &j->grf) < 0) {
      return fail(err, HL_ERR_INPUT, j, "GRF window outside the series");
    }
  }
  for (size_t k = 0; k < r->njoints; k++) {
    ResultsJoint *jt = &j->joints[k];
    long c = results_series_find(s, "moment", r->joint_names[k]);
    if (c >= 0) {
      ResultsPeakImpulse raw;
      if (window(s, c, a, b, &raw) < 0) return fail(err, HL_ERR_INPUT, j, "moment window");
      jt->njm.peak = results_per_kg(raw.peak, j->body_mass);
      jt->njm.impulse = results_per_kg(raw.impulse, j->body_mass);
      jt->njm_impulse_raw = raw.impulse;
      jt->njm_impulse_abs = results_per_kg(
          results_abs_integral(s->time, s->data + (size_t)c * s->nrows, s->nrows, a, b), j->body_mass);
    }
    c = results_series_find(s, "jrf", r->joint_names[k]);
    if (c >= 0 && window(s, c, a, b, &jt->jrf) < 0) return fail(err, HL_ERR_INPUT, j, "JRF window");
  }
  /* quadriceps: each muscle, then the sum over the samples */
  long qc[RESULTS_MAX_MUSCLES];
  size_t nq = 0;
  for (size_t m = 0; m < r->nmuscles; m++) {
    qc[m] = results_series_find(s, "quad", r->muscle_names[m]);
    if (qc[m] >= 0) {
      nq++;
      if (window(s, qc[m], a, b, &j->quads[m]) < 0) return fail(err, HL_ERR_INPUT, j, "quad window");
    }
  }
  if (nq == r->nmuscles && nq > 0) {
    double *sum = hl_calloc(s->nrows, sizeof *sum);
    if (!sum) return fail(err, HL_ERR_NOMEM, j, "out of memory");
    for (size_t m = 0; m < nq; m++)
      for (size_t i = 0; i < s->nrows; i++) sum[i] += s->data[(size_t)qc[m] * s->nrows + i];
    int st = results_peak_impulse(s->time, sum, s->nrows, a, b, &j->quads[r->nmuscles]);
    hl_free(sum);
    if (st < 0) return fail(err, st, j, "quad window");
  }
  j->tracking_pass = 1;
  for (size_t i = 0; i < j->ntracking; i++) {
    ResultsTracking *t = &j->tracking[i];
    if (isnan(t->threshold)) t->threshold = results_tracking_threshold(t->kind);
    /* an unknown kind (no threshold) passes; a missing RMSE does not */
    t->pass = isnan(t->threshold) ? !isnan(t->rmse) : t->rmse <= t->threshold;
    j->tracking_pass &= t->pass;
  }
  j->reserves_pass = 1;
  for (size_t i = 0; i < j->nreserves; i++) {
    results_reserve_check(&j->reserves[i]);
    j->reserves_pass &= j->reserves[i].pass;
  }
  if (results_check_light(r, j) < 0) return fail(err, HL_ERR_NOMEM, j, "out of memory");
  return HL_OK;
}

static int same_trial(const ResultsJob *a, const ResultsJob *b) {
  return strcmp(a->subject, b->subject) == 0 && strcmp(a->condition, b->condition) == 0 &&
         strcmp(a->trial, b->trial) == 0;
}

void results_select_kept(Results *r) {
  for (size_t i = 0; i < r->njobs; i++) r->jobs[i].kept = 0;
  for (size_t i = 0; i < r->njobs; i++) {
    ResultsJob *j = &r->jobs[i], *best = NULL;
    if (j->status != RESULTS_JOB_CONVERGED) continue;
    for (size_t k = 0; k < r->njobs; k++) {
      ResultsJob *o = &r->jobs[k];
      if (o->status != RESULTS_JOB_CONVERGED || !same_trial(j, o)) continue;
      /* lower cost wins; NaN cost loses; ties go to the earlier job */
      if (!best || (o->cost < best->cost) || (isnan(best->cost) && !isnan(o->cost))) best = o;
    }
    best->kept = 1;
  }
}

typedef double (*Pick)(const ResultsJob *j, size_t k);
static double p_grf_peak(const ResultsJob *j, size_t k) { (void)k; return j->grf.peak; }
static double p_grf_imp(const ResultsJob *j, size_t k) { (void)k; return j->grf.impulse; }
static double p_njm_peak(const ResultsJob *j, size_t k) { return j->joints[k].njm.peak; }
static double p_njm_imp(const ResultsJob *j, size_t k) { return j->joints[k].njm.impulse; }
static double p_jrf_peak(const ResultsJob *j, size_t k) { return j->joints[k].jrf.peak; }
static double p_jrf_imp(const ResultsJob *j, size_t k) { return j->joints[k].jrf.impulse; }
static double p_quad(const ResultsJob *j, size_t k) { return j->quads[k].peak; }

static ResultsStat stat_of(const Results *r, const char *cond, Pick pick, size_t k, double *buf) {
  size_t n = 0;
  for (size_t i = 0; i < r->njobs; i++) {
    const ResultsJob *j = &r->jobs[i];
    if (j->kept && j->status == RESULTS_JOB_CONVERGED && strcmp(j->condition, cond) == 0)
      buf[n++] = pick(j, k);
  }
  return results_stat(buf, n);
}

int results_summarise(Results *r) {
  double *buf = hl_calloc(r->njobs ? r->njobs : 1, sizeof *buf);
  if (!buf) return HL_ERR_NOMEM;
  for (size_t i = 0; i < r->njobs; i++)
    if (!results_condition_get(r, r->jobs[i].condition, NAN)) { hl_free(buf); return HL_ERR_NOMEM; }
  for (size_t c = 0; c < r->nconditions; c++) {
    ResultsCondition *cd = &r->conditions[c];
    cd->njobs = cd->nwarnings = cd->nfailures = 0;
    for (size_t i = 0; i < r->njobs; i++) {
      const ResultsJob *j = &r->jobs[i];
      if (!j->kept || j->status != RESULTS_JOB_CONVERGED || strcmp(j->condition, cd->name) != 0) continue;
      cd->njobs++;
      cd->nwarnings += j->check.light == RESULTS_LIGHT_WARNING;
      cd->nfailures += j->check.light == RESULTS_LIGHT_FAILURE;
    }
    cd->grf_peak = stat_of(r, cd->name, p_grf_peak, 0, buf);
    cd->grf_impulse = stat_of(r, cd->name, p_grf_imp, 0, buf);
    for (size_t k = 0; k < r->njoints; k++) {
      cd->njm_peak[k] = stat_of(r, cd->name, p_njm_peak, k, buf);
      cd->njm_impulse[k] = stat_of(r, cd->name, p_njm_imp, k, buf);
      cd->jrf_peak[k] = stat_of(r, cd->name, p_jrf_peak, k, buf);
      cd->jrf_impulse[k] = stat_of(r, cd->name, p_jrf_imp, k, buf);
    }
    for (size_t m = 0; m <= r->nmuscles && r->nmuscles; m++)
      cd->quad_peak[m] = stat_of(r, cd->name, p_quad, m, buf);
  }
  hl_free(buf);
  return HL_OK;
}
