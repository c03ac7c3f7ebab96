/* adapt.c: adaptation parameters, force curves, Eq. 5 closed forms and prescriptions. */
#include "hypoload/adapt.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "adapt_impl.h"
#include "hypoload/arena.h"

#define ADAPT_STATUS_ROW(name, value, text) {value, #name, text},
static const struct {
  int value;
  const char *name, *text;
} status_table[] = {ADAPT_STATUS_LIST(ADAPT_STATUS_ROW)};
#undef ADAPT_STATUS_ROW

const char *adapt_status_name(int status) {
  for (size_t i = 0; i < sizeof status_table / sizeof status_table[0]; i++)
    if (status_table[i].value == status) return status_table[i].name;
  return "ADAPT_UNKNOWN_STATUS";
}

const char *adapt_status_message(int status) {
  for (size_t i = 0; i < sizeof status_table / sizeof status_table[0]; i++)
    if (status_table[i].value == status) return status_table[i].text;
  return "unknown status";
}

void adapt_params_default(AdaptParams *p) {
  memset(p, 0, sizeof *p);
  p->law = "wisdom2015";
  /* docs/FORMULATION.md 8.6: paper-anchored tau for the reference 1 g hop (0.7 sin, 0.3 s contact). */
  p->tau = 316.3175158905;
  p->delta = 33.5798916775; /* docs/FORMULATION.md 8.4 two-point fit with c_max = 2 */
  p->c_max = 2.0;           /* Wisdom et al. 2015: lifters can nearly double muscle size */
  p->threshold = 0.2;       /* 20 % 1RM */
  p->target = 0.0337;       /* DeFreitas 2011 minimal worthwhile increase */
  p->disuse_rate = 0.0;
  p->disuse_floor = 1.0;
  p->baseline_csa = 144.6;  /* DeFreitas 2011 implied baseline (144.5 to 144.8 cm^2) */
  p->reps_per_set = 12;
  p->sessions_per_week = 3;
  p->weeks = 1.0;
  p->set_rest = 60.0;       /* assumption: feasibility line only */
  p->session_budget = 3600.0;
  p->max_reps = 1e5;       /* ~2,800 sets a session: far past any prescription */
}

static int finite_pos(double x) { return isfinite(x) && x > 0; }

int adapt_params_check(const AdaptParams *p, HlError *err) {
  const AdaptLaw *law = adapt_law_find(p->law);
  if (!law)
    return hl_error(err, ADAPT_UNKNOWN_LAW,
                      "unknown adaptation law '%s' (known: wisdom2015, wisdom2015_disuse)", p->law);
  if (!finite_pos(p->tau))
    return hl_error(err, ADAPT_BAD_INPUT, "tau must be a positive number of seconds, got %g", p->tau);
  if (!isfinite(p->delta) || p->delta < 0)
    return hl_error(err, ADAPT_BAD_INPUT, "delta must be >= 0, got %g", p->delta);
  if (!isfinite(p->c_max) || p->c_max <= 1)
    return hl_error(err, ADAPT_BAD_INPUT, "c_max (CSAmax/CSA0) must be > 1, got %g", p->c_max);
  if (!isfinite(p->threshold) || p->threshold < 0)
    return hl_error(err, ADAPT_BAD_INPUT, "threshold must be >= 0, got %g", p->threshold);
  if (!finite_pos(p->target))
    return hl_error(err, ADAPT_BAD_INPUT, "target gain must be > 0, got %g", p->target);
  if (!isfinite(p->disuse_rate) || p->disuse_rate < 0)
    return hl_error(err, ADAPT_BAD_INPUT, "disuse rate must be >= 0 per day, got %g", p->disuse_rate);
  if (!finite_pos(p->disuse_floor))
    return hl_error(err, ADAPT_BAD_INPUT, "disuse floor must be > 0, got %g", p->disuse_floor);
  if (!finite_pos(p->baseline_csa))
    return hl_error(err, ADAPT_BAD_INPUT, "baseline CSA must be > 0 cm^2, got %g", p->baseline_csa);
  if (p->reps_per_set < 1 || p->sessions_per_week < 1)
    return hl_error(err, ADAPT_BAD_INPUT, "reps per set and sessions per week must be >= 1");
  if (!finite_pos(p->weeks) || p->weeks > 1000)
    return hl_error(err, ADAPT_BAD_INPUT, "weeks must be in (0, 1000], got %g", p->weeks);
  if (!isfinite(p->set_rest) || p->set_rest < 0 || !finite_pos(p->session_budget))
    return hl_error(err, ADAPT_BAD_INPUT, "set rest must be >= 0 s and the session budget > 0 s");
  if (!finite_pos(p->max_reps))
    return hl_error(err, ADAPT_BAD_INPUT, "max_reps must be > 0");
  if (law->check) return law->check(p, err);
  return ADAPT_OK;
}

/* ---- curves ----------------------------------------------------------------------------- */
int adapt_curve_check(const AdaptCurve *c, HlError *err) {
  if (!c || !c->t || !c->f || c->n < 2)
    return hl_error(err, ADAPT_BAD_INPUT, "a force curve needs at least 2 samples");
  for (size_t i = 0; i < c->n; i++) {
    if (!isfinite(c->t[i]) || !isfinite(c->f[i]))
      return hl_error(err, ADAPT_BAD_INPUT, "force curve sample %zu is not a finite number", i + 1);
    if (i > 0 && !(c->t[i] > c->t[i - 1]))
      return hl_error(err, ADAPT_BAD_INPUT,
                        "force curve times must increase strictly (sample %zu: %g after %g)", i + 1,
                        c->t[i], c->t[i - 1]);
  }
  return ADAPT_OK;
}

/* Integral over one segment of (f - f0)+ for f linear from a to b over width h. */
static double segment_excess(double a, double b, double h) {
  if (a <= 0 && b <= 0) return 0;
  if (a >= 0 && b >= 0) return 0.5 * (a + b) * h;
  double pos = a > 0 ? a : b; /* one end above, one below: triangle up to the crossing */
  return 0.5 * pos * h * pos / (fabs(a) + fabs(b));
}

double adapt_curve_stimulus(const AdaptCurve *c, double threshold) {
  double s = 0;
  for (size_t i = 1; i < c->n; i++)
    s += segment_excess(c->f[i - 1] - threshold, c->f[i] - threshold, c->t[i] - c->t[i - 1]);
  return s;
}

double adapt_curve_stimulus_until(const AdaptCurve *c, double threshold, double tl) {
  double s = 0, end = c->t[0] + tl;
  for (size_t i = 1; i < c->n && c->t[i - 1] < end; i++) {
    double a = c->f[i - 1] - threshold, b = c->f[i] - threshold, h = c->t[i] - c->t[i - 1];
    if (c->t[i] > end) { /* partial last segment: cut it at end */
      double w = (end - c->t[i - 1]) / h;
      b = a + w * (b - a);
      h = end - c->t[i - 1];
    }
    s += segment_excess(a, b, h);
  }
  return s;
}

double adapt_curve_duration(const AdaptCurve *c) { return c->t[c->n - 1] - c->t[0]; }

double adapt_curve_peak(const AdaptCurve *c) {
  double m = c->f[0];
  for (size_t i = 1; i < c->n; i++)
    if (c->f[i] > m) m = c->f[i];
  return m;
}

AdaptCurve adapt_synthetic_hop(double *t, double *f, size_t n, double peak, double contact, double cycle) {
  /* uniform grid over the cycle, with the sample nearest to the end of contact moved onto it
   * so the kink of the half sine is a sample */
  size_t kc = (size_t)floor(contact / cycle * (double)(n - 1) + 0.5);
  if (kc < 1) kc = 1;
  if (kc > n - 2) kc = n - 2;
  for (size_t i = 0; i < n; i++) {
    if (i <= kc)
      t[i] = contact * (double)i / (double)kc;
    else
      t[i] = contact + (cycle - contact) * (double)(i - kc) / (double)(n - 1 - kc);
    f[i] = i <= kc ? peak * sin(3.14159265358979323846 * t[i] / contact) : 0;
  }
  f[kc] = 0;
  return (AdaptCurve){t, f, n};
}

/* ---- closed forms (docs/FORMULATION.md 8.3) ---------------------------------------------- */
double adapt_wisdom_c(double tau, double delta, double c_max, double sigma) {
  double w = tau * (c_max - 1); /* stimulus scale of the saturation */
  if (sigma <= 0) return 1.0;
  if (delta == 1.0) return c_max - (c_max - 1) * exp(-sigma / w);
  double base = 1 + (delta - 1) * sigma / w;
  if (base <= 0) return c_max; /* delta < 1 reaches c_max after a finite stimulus, then stops */
  return c_max - (c_max - 1) * pow(base, -1 / (delta - 1));
}

double adapt_wisdom_sigma(double tau, double delta, double c_max, double target) {
  double u = (c_max - (1 + target)) / (c_max - 1);
  if (!(u > 0)) return INFINITY;
  double w = tau * (c_max - 1);
  if (delta == 1.0) return -w * log(u);
  return w * (pow(u, 1 - delta) - 1) / (delta - 1);
}

/* ---- prescription ------------------------------------------------------------------------- */
/* ceil with a tolerance: a count that is an integer up to the integrator's accuracy (< 5e-5
 * relative, docs/VALIDATION.md) must not round up to the next set (252 reps / 36 is 7 sets,
 * not 8); 1e-4 of a set is far below anything a prescription can resolve. */
static long ceil_tol(double x) { return (long)ceil(x * (1 - 1e-4)); }

long adapt_sets_for(const AdaptParams *p, long sessions, double reps) {
  if (!isfinite(reps) || sessions < 1 || p->reps_per_set < 1) return -1;
  long sets = ceil_tol(reps / ((double)p->reps_per_set * (double)sessions));
  return sets < 1 ? 1 : sets;
}

/* Simulates `sets` sets per session over the horizon for every hop; mean of c at the end. */
static int program_c_end(const AdaptParams *p, const AdaptCurve *hops, size_t n_hops, long sets,
                         long sessions, double *c_end, HlError *err) {
  double sum = 0;
  for (size_t i = 0; i < n_hops; i++) {
    /* sessions longer than their spacing are run back to back (the line says it is infeasible) */
    double interval = 7 * ADAPT_SECONDS_PER_DAY / p->sessions_per_week;
    double len = (double)(sets * p->reps_per_set) * adapt_curve_duration(&hops[i]) + (double)(sets - 1) * p->set_rest;
    AdaptSchedule s = {.reps_per_session = sets * p->reps_per_set,
                       .reps_per_set = p->reps_per_set,
                       .set_rest = p->set_rest,
                       .max_sessions = sessions,
                       .session_interval = len > interval ? len : interval,
                       .stop_at_target = 0};
    AdaptRun run;
    int st = adapt_simulate(p, &hops[i], &s, &run, err);
    if (st < 0) return st;
    sum += run.c_final;
  }
  *c_end = sum / (double)n_hops;
  return ADAPT_OK;
}

int adapt_prescribe(const AdaptParams *p, const AdaptCurve *hops, size_t n_hops,
                    AdaptPrescription *out, double *reps_out, HlError *err) {
  memset(out, 0, sizeof *out);
  out->sets_per_session = -1;
  int st = adapt_params_check(p, err);
  if (st < 0) return st;
  if (!hops || n_hops == 0) return hl_error(err, ADAPT_BAD_INPUT, "a condition needs at least one hop");
  for (size_t i = 0; i < n_hops; i++) {
    if (adapt_curve_check(&hops[i], err) < 0) {
      hl_error_prefix(err, "hop %zu: ", i + 1);
      return ADAPT_BAD_INPUT;
    }
  }
  out->n_hops = n_hops;
  out->sessions = (long)floor(p->sessions_per_week * p->weeks + 0.5);
  if (out->sessions < 1) out->sessions = 1;

  double *r = reps_out ? reps_out : hl_malloc(n_hops * sizeof *r);
  if (!r) return hl_error(err, ADAPT_NO_MEMORY, "out of memory for %zu hops", n_hops);
  int worst = ADAPT_OK;
  double sum = 0, sum_s = 0, sum_d = 0;
  for (size_t i = 0; i < n_hops && st >= 0; i++) {
    st = adapt_reps_to_target(p, &hops[i], &r[i], err);
    if (st > worst) worst = st;
    sum += r[i];
    sum_s += adapt_curve_stimulus(&hops[i], p->threshold);
    sum_d += adapt_curve_duration(&hops[i]);
  }
  double n = (double)n_hops, ss = 0;
  out->reps_mean = sum / n;
  for (size_t i = 0; i < n_hops && st >= 0; i++) ss += (r[i] - out->reps_mean) * (r[i] - out->reps_mean);
  out->reps_sd = n_hops > 1 ? sqrt(ss / (n - 1)) : 0;
  if (r != reps_out) hl_free(r);
  if (st < 0) return st;
  out->stimulus_mean = sum_s / n;
  out->rep_duration = sum_d / n;
  if (worst != ADAPT_OK) { /* some hop cannot reach the target: no prescription */
    out->reps_mean = INFINITY;
    out->reps_sd = INFINITY;
    out->c_end = 1.0;
    out->status = worst;
    return worst;
  }

  long sets = adapt_sets_for(p, out->sessions, out->reps_mean);
  st = program_c_end(p, hops, n_hops, sets, out->sessions, &out->c_end, err);
  if (st < 0) return st;
  /* A rest term (disuse) undoes part of each session's gain, so the paper's rule can fall
   * short: add sets until the mean hop's program reaches the target. Without a rest term the
   * rule is exact and this loop never runs (up to the integration tolerance). */
  const AdaptLaw *law = adapt_law_find(p->law);
  if (adapt_rest_is_active(law, p) && out->c_end < 1 + p->target) {
    /* c at the end grows with the sets: double until the target is reached, then bisect */
    long lo = sets, hi = sets, limit = sets * 64 + 1000;
    double c_hi = out->c_end;
    while (c_hi < 1 + p->target) {
      lo = hi;
      hi *= 2;
      if (hi > limit) {
        out->sets_per_session = -1;
        out->status = ADAPT_NOT_REACHED;
        return hl_error(err, ADAPT_NOT_REACHED,
                          "even %ld sets per session do not reach the target against disuse", limit);
      }
      st = program_c_end(p, hops, n_hops, hi, out->sessions, &c_hi, err);
      if (st < 0) return st;
    }
    while (hi - lo > 1) { /* invariant: lo falls short, hi reaches */
      long mid = lo + (hi - lo) / 2;
      double c_mid;
      st = program_c_end(p, hops, n_hops, mid, out->sessions, &c_mid, err);
      if (st < 0) return st;
      if (c_mid >= 1 + p->target) hi = mid, c_hi = c_mid;
      else lo = mid;
    }
    sets = hi;
    out->c_end = c_hi;
  }
  out->sets_per_session = sets;
  out->weekly_sets = sets * p->sessions_per_week;
  out->weekly_reps = out->weekly_sets * p->reps_per_set;
  out->session_time = (double)sets * p->reps_per_set * out->rep_duration + (double)(sets - 1) * p->set_rest;
  out->feasible = out->session_time <= p->session_budget;
  return ADAPT_OK;
}

void adapt_feasibility_line(const AdaptParams *p, const AdaptPrescription *rx, char *buf, size_t size) {
  if (!size) return;
  if (rx->status == ADAPT_NOT_REACHED) {
    snprintf(buf, size,
             "Not feasible: more than %.0f repetitions of this exercise would be needed to reach "
             "+%.2f %% CSA.",
             p->max_reps, 100 * p->target);
    return;
  }
  if (rx->sets_per_session < 0 || !isfinite(rx->reps_mean)) {
    snprintf(buf, size,
             "Not feasible: the force does not exceed the %.0f %% 1RM threshold often enough to "
             "reach +%.2f %% CSA with any number of repetitions.",
             100 * p->threshold, 100 * p->target);
    return;
  }
  double minutes = rx->session_time / 60, budget = p->session_budget / 60;
  long fit = (long)floor((p->session_budget + p->set_rest) /
                         (p->reps_per_set * rx->rep_duration + p->set_rest));
  if (rx->feasible)
    snprintf(buf, size,
             "Feasible: %ld sets of %d per session (%ld sessions) take about %.1f min each, within "
             "the %.0f min budget.",
             rx->sets_per_session, p->reps_per_set, rx->sessions, minutes, budget);
  else
    snprintf(buf, size,
             "Not feasible as one session: %ld sets of %d take about %.1f min, more than the %.0f "
             "min budget (about %ld sets fit with %.0f s rest between sets).",
             rx->sets_per_session, p->reps_per_set, minutes, budget, fit, p->set_rest);
}
