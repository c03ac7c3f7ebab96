/* adapt_calib.c: calibration of an adaptation law to a training study with NLopt, the stimulus
 * assumption that turns it into seconds, and the +-20 % sensitivity of the prescription.
 * All NLopt calls of the module are in this file (so they can move to a shared NLP wrapper).
 *
 * Forward model: each session of the study is a unit stimulus (a constant force F0 + 1 held
 * for 1 s), sessions every session_interval, integrated by adapt_simulate (CVODES) with the
 * law itself, rest terms included; for a law with a closed form c(stimulus) and no active rest
 * term that closed form is used instead (same answer, 10^3 times cheaper; use_ode forces the
 * ODE, and the tests check that both agree). With sigma_s = 1 s the fitted tau is tau/sigma_s
 * (docs/FORMULATION.md 8.4: tau = 30.3146 sigma_s); the stimulus assumption then fixes sigma_s. */
#include <math.h>
#include <nlopt.h>
#include <stdio.h>
#include <string.h>

#include "adapt_impl.h"
#include "hypoload/arena.h"

#define MAX_FACTS 8

/* DeFreitas et al. 2011 (docs/FORMULATION.md 8.4): thigh lean CSA by pQCT in 25 untrained men training
 * 3 sessions a week; +5.0 cm^2 (+3.46 %) after week 1 (two sessions), +13.9 cm^2 (+9.60 %)
 * after week 8 (24 sessions). */
static const AdaptFact defreitas2011[] = {
    {.sessions = 2, .gain = 0.0346, .gain_abs = 5.0},
    {.sessions = 24, .gain = 0.0960, .gain_abs = 13.9},
};

const AdaptFact *adapt_defreitas2011(size_t *n) {
  *n = sizeof defreitas2011 / sizeof defreitas2011[0];
  return defreitas2011;
}

void adapt_calib_default(AdaptCalibSetup *s) {
  memset(s, 0, sizeof *s);
  s->facts = adapt_defreitas2011(&s->n_facts);
  s->session_interval = 7 * ADAPT_SECONDS_PER_DAY / 3;
  s->fit_c_max = 0;
  s->stimulus = ADAPT_STIM_ANCHORED;
  s->anchor_reps = 252; /* Cowburn et al. 2024: 252 +- 14 repetitions at 1 g */
  s->proto_sets = 6;    /* docs/FORMULATION.md 8.4 protocol mode: assumed, not given by the sources */
  s->proto_reps = 12;
  s->proto_force = 0.8;
  s->proto_rep_time = 2.0;
}

/* A unit session: F = F0 + 1 for 1 s (stimulus exactly 1 s). */
typedef struct {
  double t[2], f[2];
  AdaptCurve curve;
} UnitSession;

static void unit_session(UnitSession *u, double threshold) {
  u->t[0] = 0, u->t[1] = 1;
  u->f[0] = u->f[1] = threshold + 1;
  u->curve = (AdaptCurve){u->t, u->f, 2};
}

typedef struct {
  const AdaptParams *base;
  const AdaptCalibSetup *setup;
  UnitSession unit;
  long n_sessions;        /* last fact's session */
  double c_session[1024]; /* c after each session */
  int evaluations;
  int status;             /* first failure inside the objective */
  HlError err;            /* its message */
} Fit;

/* x = (ln tau, delta [, c_max]) -> parameters */
static void unpack(const Fit *fit, const double *x, AdaptParams *p) {
  *p = *fit->base;
  p->tau = exp(x[0]);
  p->delta = x[1];
  if (fit->setup->fit_c_max) p->c_max = x[2];
}

/* Gains of the model after each fact's session: the law's closed form when it has one and no
 * rest term is active (the stimulus then says everything), else CVODES over the sessions. */
static int model_gains(Fit *fit, const AdaptParams *p, double *gain) {
  const AdaptLaw *law = adapt_law_find(p->law);
  if (!fit->setup->use_ode && law->c_of_stimulus && !adapt_rest_is_active(law, p)) {
    for (size_t k = 0; k < fit->setup->n_facts; k++)
      gain[k] = law->c_of_stimulus(p, fit->setup->facts[k].sessions) - 1; /* 1 s per session */
    return ADAPT_OK;
  }
  AdaptSchedule s = {.reps_per_session = 1,
                     .max_sessions = fit->n_sessions,
                     .session_interval = fit->setup->session_interval,
                     .stop_at_target = 0,
                     .c_session = fit->c_session};
  AdaptRun run;
  int st = adapt_simulate(p, &fit->unit.curve, &s, &run, &fit->err);
  if (st < 0) return st;
  for (size_t k = 0; k < fit->setup->n_facts; k++)
    gain[k] = fit->c_session[(long)fit->setup->facts[k].sessions - 1] - 1;
  return ADAPT_OK;
}

/* Sum of squared relative residuals of the fractional gains. The baseline CSA does not change
 * c(t), so it is fitted afterwards to the absolute gains (fit_baseline). */
static double objective(unsigned n, const double *x, double *grad, void *ud) {
  (void)n;
  (void)grad; /* derivative-free (BOBYQA) */
  Fit *fit = ud;
  AdaptParams p;
  unpack(fit, x, &p);
  fit->evaluations++;
  double gain[MAX_FACTS];
  int st = model_gains(fit, &p, gain);
  if (st < 0) {
    if (fit->status == ADAPT_OK) fit->status = st;
    return HUGE_VAL;
  }
  double f = 0;
  for (size_t k = 0; k < fit->setup->n_facts; k++) {
    const AdaptFact *a = &fit->setup->facts[k];
    double r = gain[k] / a->gain - 1;
    f += r * r;
  }
  return f;
}

/* Least squares of sum_k (CSA_0 g_k / A_k - 1)^2 over the facts with an absolute gain A_k:
 * CSA_0 = sum(g/A) / sum((g/A)^2). Without absolute gains the baseline is kept. */
static double fit_baseline(const AdaptCalibSetup *s, const double *gain, double keep) {
  double num = 0, den = 0;
  for (size_t k = 0; k < s->n_facts; k++)
    if (s->facts[k].gain_abs > 0) {
      double w = gain[k] / s->facts[k].gain_abs;
      num += w;
      den += w * w;
    }
  return den > 0 ? num / den : keep;
}

static int check_setup(const AdaptCalibSetup *s, HlError *err) {
  if (!s->facts || s->n_facts < 1 || s->n_facts > MAX_FACTS)
    return hl_error(err, ADAPT_BAD_INPUT, "calibration needs 1 to %d facts", MAX_FACTS);
  for (size_t k = 0; k < s->n_facts; k++) {
    const AdaptFact *a = &s->facts[k];
    if (!(a->sessions >= 1 && a->sessions <= 1024 && a->sessions == floor(a->sessions)))
      return hl_error(err, ADAPT_BAD_INPUT, "fact %zu: sessions must be a whole number in 1..1024", k + 1);
    if (!(a->gain > 0 && isfinite(a->gain)) || !isfinite(a->gain_abs))
      return hl_error(err, ADAPT_BAD_INPUT, "fact %zu: the gain must be > 0", k + 1);
    if (k > 0 && !(a->sessions > s->facts[k - 1].sessions))
      return hl_error(err, ADAPT_BAD_INPUT, "facts must be in increasing order of sessions");
  }
  if (!(s->session_interval > 1) || !isfinite(s->session_interval))
    return hl_error(err, ADAPT_BAD_INPUT, "the session interval must be more than 1 s");
  if (s->stimulus == ADAPT_STIM_ANCHORED) {
    if (!s->anchor_hops || s->n_anchor_hops == 0)
      return hl_error(err, ADAPT_BAD_INPUT,
                        "the anchored stimulus assumption needs the 1 g hops it is anchored to");
    if (!(s->anchor_reps > 0) || !isfinite(s->anchor_reps))
      return hl_error(err, ADAPT_BAD_INPUT, "the anchor repetitions must be > 0");
  } else {
    double sig = s->proto_sets * s->proto_reps * s->proto_rep_time;
    if (!(sig > 0) || !isfinite(sig) || !isfinite(s->proto_force))
      return hl_error(err, ADAPT_BAD_INPUT, "protocol sets, reps and rep time must be > 0");
  }
  return ADAPT_OK;
}

/* One BOBYQA run from x (in place); returns the objective at the optimum. */
static double run_bobyqa(Fit *fit, unsigned n, double *x, const double *lb, const double *ub) {
  nlopt_opt opt = nlopt_create(NLOPT_LN_BOBYQA, n);
  if (!opt) return HUGE_VAL;
  double f = HUGE_VAL;
  nlopt_set_lower_bounds(opt, lb);
  nlopt_set_upper_bounds(opt, ub);
  nlopt_set_min_objective(opt, objective, fit);
  /* the objective is a sum of squares that reaches ~0 on exact data: stop on x, not on f */
  nlopt_set_xtol_rel(opt, 1e-11);
  nlopt_set_ftol_abs(opt, 1e-26);
  nlopt_set_maxeval(opt, 4000);
  double step[3] = {0.5, 5, 0.2};
  nlopt_set_initial_step(opt, step);
  nlopt_result r = nlopt_optimize(opt, x, &f);
  nlopt_destroy(opt);
  return r > 0 || r == NLOPT_MAXEVAL_REACHED ? f : HUGE_VAL;
}

int adapt_calibrate(const AdaptParams *p, const AdaptCalibSetup *s, AdaptCalibResult *res,
                    AdaptParams *fitted, HlError *err) {
  memset(res, 0, sizeof *res);
  int st = adapt_params_check(p, err);
  if (st < 0) return st;
  if ((st = check_setup(s, err)) < 0) return st;

  Fit *fit = hl_calloc(1, sizeof *fit);
  if (!fit) return hl_error(err, ADAPT_NO_MEMORY, "out of memory for the calibration");
  /* The training study was on Earth: its participants did not decondition between sessions,
   * so the growth law is fitted with the disuse term off unless asked; predictions keep it. */
  AdaptParams base = *p;
  if (!s->rest_in_calibration) base.disuse_rate = 0;
  fit->base = &base;
  fit->setup = s;
  unit_session(&fit->unit, p->threshold);
  fit->n_sessions = (long)s->facts[s->n_facts - 1].sessions;

  unsigned n = s->fit_c_max ? 3 : 2;
  double lb[3] = {log(1e-3), 0, 1 + p->target + 1e-3};
  double ub[3] = {log(1e6), 200, 10};
  /* Multi-start in delta: the saturation exponent is badly scaled against tau (large delta
   * with small tau fits nearly as well as the reverse early on), so keep the best of a few. */
  static const double delta0[] = {1, 10, 30, 60};
  double best[3] = {0}, fbest = HUGE_VAL;
  for (size_t i = 0; i < sizeof delta0 / sizeof delta0[0]; i++) {
    double x[3] = {log(30), delta0[i], p->c_max};
    if (x[2] < lb[2]) x[2] = lb[2];
    double f = run_bobyqa(fit, n, x, lb, ub);
    if (f < fbest) {
      fbest = f;
      memcpy(best, x, sizeof best);
    }
    if (fbest < 1e-20) break; /* an exact fit (as many facts as unknowns): no better start */
  }
  if (fit->status < 0 && !(fbest < HUGE_VAL)) {
    st = hl_error(err, fit->status, "calibration: %s", fit->err.msg);
    goto done;
  }
  if (!(fbest < HUGE_VAL)) {
    st = hl_error(err, ADAPT_OPTIMIZER_FAILED, "NLopt BOBYQA found no feasible fit");
    goto done;
  }
  AdaptParams q;
  unpack(fit, best, &q);
  double gain[MAX_FACTS];
  if ((st = model_gains(fit, &q, gain)) < 0) {
    st = hl_error(err, st, "calibration: %s", fit->err.msg);
    goto done;
  }
  q.baseline_csa = fit_baseline(s, gain, p->baseline_csa);
  res->tau_per_session = q.tau;
  res->delta = q.delta;
  res->c_max = q.c_max;
  res->baseline_csa = q.baseline_csa;
  res->objective = fbest;
  res->evaluations = fit->evaluations;
  for (size_t k = 0; k < s->n_facts; k++) {
    res->residual[k] = gain[k] - s->facts[k].gain;
    res->residual_abs[k] = s->facts[k].gain_abs > 0 ? q.baseline_csa * gain[k] - s->facts[k].gain_abs : 0;
  }

  /* n*: sessions of the study to the target, by root finding on the calibrated law */
  AdaptSchedule to_target = {.reps_per_session = 1,
                             .max_sessions = 100000,
                             .session_interval = s->session_interval,
                             .stop_at_target = 1};
  AdaptRun run;
  HlError sub = {0};
  st = adapt_simulate(&q, &fit->unit.curve, &to_target, &run, &sub);
  if (st != ADAPT_OK) {
    if (st > 0) st = hl_error(err, ADAPT_UNREACHABLE, "the calibrated law does not reach the target: %s", sub.msg);
    else if (err) *err = sub;
    goto done;
  }
  res->sessions_to_target = run.sessions;

  /* the stimulus assumption: seconds of supra-threshold force in one study session */
  if (s->stimulus == ADAPT_STIM_PROTOCOL) {
    res->sigma_session = s->proto_sets * s->proto_reps * (s->proto_force - p->threshold) * s->proto_rep_time;
    if (!(res->sigma_session > 0)) {
      st = hl_error(err, ADAPT_BAD_INPUT,
                      "the protocol force %g does not exceed the threshold %g: no session stimulus",
                      s->proto_force, p->threshold);
      goto done;
    }
  } else {
    /* repetitions scale with tau (laws are 1/tau-homogeneous): count at tau/sigma_s, rescale */
    double sum = 0;
    for (size_t i = 0; i < s->n_anchor_hops; i++) {
      double r;
      st = adapt_reps_to_target(&q, &s->anchor_hops[i], &r, &sub);
      if (st != ADAPT_OK) {
        st = hl_error(err, st < 0 ? st : ADAPT_BAD_INPUT, "anchor hop %zu: %s", i + 1, sub.msg);
        goto done;
      }
      sum += r;
    }
    res->sigma_session = s->anchor_reps / (sum / (double)s->n_anchor_hops);
  }
  res->tau = res->tau_per_session * res->sigma_session;
  res->sigma_target = res->sessions_to_target * res->sigma_session;
  q.disuse_rate = p->disuse_rate;
  *fitted = q;
  fitted->tau = res->tau;
  st = ADAPT_OK;
done:
  hl_free(fit);
  return st;
}

/* ---- sensitivity -------------------------------------------------------------------------- */
size_t adapt_sensitivity_rows(const AdaptCalibSetup *s) { return 4 + s->n_facts; }

/* Applies assumption a (0-based, order of adapt_sensitivity_rows) scaled by factor. */
static void perturb(size_t a, double factor, AdaptParams *p, AdaptCalibSetup *s, AdaptFact *facts,
                    AdaptSensRow *row) {
  double *base = &row->base;
  char *name = row->name;
  size_t name_size = sizeof row->name;
  size_t nf = s->n_facts;
  if (a == 0) {
    *base = p->c_max;
    p->c_max *= factor;
    snprintf(name, name_size, "%s", "c_max (CSAmax/CSA0)");
    return;
  }
  if (a <= nf) {
    AdaptFact *f = &facts[a - 1];
    *base = f->gain;
    f->gain *= factor;
    f->gain_abs *= factor;
    snprintf(name, name_size, "gain after %.0f sessions", f->sessions);
    return;
  }
  if (a == nf + 1) {
    *base = p->target;
    p->target *= factor;
    snprintf(name, name_size, "%s", "target gain");
    return;
  }
  if (a == nf + 2) {
    *base = p->threshold;
    p->threshold *= factor;
    snprintf(name, name_size, "%s", "threshold F0");
    return;
  }
  if (s->stimulus == ADAPT_STIM_ANCHORED) {
    *base = s->anchor_reps;
    s->anchor_reps *= factor;
    snprintf(name, name_size, "%s", "1 g anchor repetitions");
    return;
  }
  *base = s->proto_sets * s->proto_reps * (s->proto_force - p->threshold) * s->proto_rep_time;
  s->proto_rep_time *= factor;
  snprintf(name, name_size, "%s", "session stimulus sigma_s");
}

int adapt_sensitivity(const AdaptParams *p, const AdaptCalibSetup *s, const AdaptCurve *const *conditions,
                      const size_t *n_hops, size_t n_cond, AdaptSensRow *rows, HlError *err) {
  if (n_cond < 1 || n_cond > 8)
    return hl_error(err, ADAPT_BAD_INPUT, "sensitivity takes 1 to 8 conditions, got %zu", n_cond);
  if (s->n_facts > MAX_FACTS) return hl_error(err, ADAPT_BAD_INPUT, "too many facts");
  size_t na = adapt_sensitivity_rows(s);
  for (size_t r = 0; r < 1 + 2 * na; r++) {
    AdaptParams q = *p;
    AdaptCalibSetup t = *s;
    AdaptFact facts[MAX_FACTS];
    memcpy(facts, s->facts, s->n_facts * sizeof *facts);
    t.facts = facts;
    AdaptSensRow *row = &rows[r];
    memset(row, 0, sizeof *row);
    row->factor = 1;
    snprintf(row->name, sizeof row->name, "baseline");
    if (r > 0) {
      row->factor = (r % 2) ? 0.8 : 1.2;
      perturb((r - 1) / 2, row->factor, &q, &t, facts, row);
    }
    AdaptCalibResult cr;
    AdaptParams fitted;
    int st = adapt_calibrate(&q, &t, &cr, &fitted, err);
    if (st < 0) {
      hl_error_prefix(err, "sensitivity, %s x %.1f: ", row->name, row->factor);
      return st;
    }
    for (size_t c = 0; c < n_cond; c++) {
      AdaptPrescription rx;
      st = adapt_prescribe(&fitted, conditions[c], n_hops[c], &rx, NULL, err);
      if (st < 0) return st;
      row->reps_mean[c] = rx.reps_mean;
      row->sets[c] = rx.sets_per_session;
    }
  }
  return ADAPT_OK;
}
