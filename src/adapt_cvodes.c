/* adapt_cvodes.c: integrates an adaptation law over repetitions, sets and sessions with CVODES.
 * All SUNDIALS calls of the module are in this file (so they can move to a shared ODE wrapper).
 *
 * State y = g = c - 1, the gain of c = CSA/CSA_0 (integrating the gain rather than c makes
 * the relative tolerance apply to the few-percent change). Repetitions follow one another on
 * one time axis with a stop time at each repetition's end and at each threshold crossing; the
 * integrator restarts (CVodeReInit) where the forcing restarts: at the start of every
 * supra-threshold pulse, after a rest between sets or sessions, and at each repetition when
 * the curve jumps from its last sample back to its first. The target c = 1 + target is a CVODES root; the fractional
 * repetition there is the share of that repetition's stimulus spent before the root. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include "adapt_impl.h"
#include "hypoload/arena.h"

/* Tolerances: the gain g reaches a few percent over 10^2..10^4 repetitions. rtol 1e-9 on g
 * gives repetition counts within 5e-5 (relative; typically 1e-6) of the closed form for curves
 * of 30 to 4000 samples (docs/VALIDATION.md). The kinks of a piecewise-linear curve, not the
 * tolerance, limit it: restarting at every sample inside a pulse gives 3e-8 but costs 1.5 to
 * 4 times the steps, and tighter tolerances cost 4x the steps for little gain. */
#define ADAPT_RTOL 1e-9
#define ADAPT_ATOL 1e-14
#define ADAPT_MAX_STEPS 200000L
#define ADAPT_PULSE_STEPS 8.0

typedef struct {
  const AdaptLaw *law;
  const AdaptParams *p;
  const AdaptCurve *curve;
  int resting;     /* 1 between sessions: the law's rest term; 2 between sets: rate at F = 0 */
  double t_origin; /* s, integrator time at which the current repetition started */
  size_t hint;     /* segment of the last force look-up (times are nearly monotone) */
  int bad_value;   /* the law returned a non-finite rate */
  char err[256];   /* last CVODES error message */
} Ctx;

typedef struct {
  SUNContext sun;
  void *mem;
  N_Vector y;
  SUNNonlinearSolver nls;
  Ctx ctx;
  long steps, nrhs; /* counters of the runs before the last restart */
  double *cross;    /* size n_cross: local times where the curve crosses the threshold */
  size_t n_cross;
} Integrator;

static int integrate_to(Integrator *it, double *t, double t_end, int resting, int *hit, HlError *err);

/* Adds the counters of the run since the last restart to the totals. */
static void count(Integrator *it) {
  long ns = 0, nf = 0;
  CVodeGetNumSteps(it->mem, &ns);
  CVodeGetNumRhsEvals(it->mem, &nf);
  it->steps += ns;
  it->nrhs += nf;
}

/* F at local time tl (0 = the curve's first sample), linear between samples, held outside. */
static double force_at(Ctx *x, double tl) {
  const AdaptCurve *c = x->curve;
  double t = c->t[0] + (tl - x->t_origin);
  if (t <= c->t[0]) return c->f[0];
  if (t >= c->t[c->n - 1]) return c->f[c->n - 1];
  size_t i = x->hint < c->n - 1 ? x->hint : 0;
  while (i > 0 && c->t[i] > t) i--;
  while (i + 2 < c->n && c->t[i + 1] < t) i++;
  x->hint = i;
  double w = (t - c->t[i]) / (c->t[i + 1] - c->t[i]);
  return c->f[i] + w * (c->f[i + 1] - c->f[i]);
}

static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void *ud) {
  Ctx *x = ud;
  sunrealtype *Y = N_VGetArrayPointer(y), *D = N_VGetArrayPointer(ydot);
  double c = 1 + Y[0];
  if (x->resting == 2) {
    D[0] = x->law->rate(x->p, c, 0); /* relaxed between sets */
  } else if (x->resting) {
    D[0] = x->law->rest_rate ? x->law->rest_rate(x->p, c) : 0;
  } else {
    double f = force_at(x, t);
    D[0] = x->law->rate(x->p, c, f);
  }
  if (!isfinite(D[0])) {
    x->bad_value = 1;
    return 1; /* recoverable: CVODES retries with a smaller step */
  }
  return 0;
}

static int root_fn(sunrealtype t, N_Vector y, sunrealtype *g, void *ud) {
  Ctx *x = ud;
  (void)t;
  g[0] = N_VGetArrayPointer(y)[0] - x->p->target;
  return 0;
}

static void err_handler(int code, const char *module, const char *fn, char *text, void *ud) {
  Ctx *x = ud;
  snprintf(x->err, sizeof x->err, "%s %s (%d): %s", module, fn, code, text);
}

static void integrator_free(Integrator *it) {
  hl_free(it->cross);
  if (it->mem) CVodeFree(&it->mem);
  if (it->nls) SUNNonlinSolFree(it->nls);
  if (it->y) N_VDestroy(it->y);
  if (it->sun) SUNContext_Free(&it->sun);
}

static int integrator_init(Integrator *it, int roots, HlError *err) {
  if (SUNContext_Create(NULL, &it->sun) != 0) goto fail;
  it->y = N_VNew_Serial(1, it->sun);
  if (!it->y) goto fail;
  N_VConst(0, it->y);
  it->mem = CVodeCreate(CV_ADAMS, it->sun);
  if (!it->mem) goto fail;
  if (CVodeSetErrHandlerFn(it->mem, err_handler, &it->ctx) != CV_SUCCESS) goto fail;
  if (CVodeInit(it->mem, rhs, 0, it->y) != CV_SUCCESS) goto fail;
  if (CVodeSStolerances(it->mem, ADAPT_RTOL, ADAPT_ATOL) != CV_SUCCESS) goto fail;
  if (CVodeSetUserData(it->mem, &it->ctx) != CV_SUCCESS) goto fail;
  if (CVodeSetMaxNumSteps(it->mem, ADAPT_MAX_STEPS) != CV_SUCCESS) goto fail;
  /* The law is not stiff (rates ~1e-3/s against steps of ms): Adams with fixed-point
   * iteration needs no Jacobian and no linear solve. */
  it->nls = SUNNonlinSol_FixedPoint(it->y, 0, it->sun);
  if (!it->nls || CVodeSetNonlinearSolver(it->mem, it->nls) != CV_SUCCESS) goto fail;
  if (roots && CVodeRootInit(it->mem, 1, root_fn) != CV_SUCCESS) goto fail;
  return ADAPT_OK;
fail:
  return hl_error(err, ADAPT_NO_MEMORY, "could not set up CVODES%s%s",
                    it->ctx.err[0] ? ": " : "", it->ctx.err);
}

/* Integrates one phase of length `len` from the integrator's current time *t. A restart
 * (CVodeReInit) is made when asked: after a rest, and at the start of each repetition when the
 * curve jumps from its last sample to its first (a discontinuous forcing); otherwise the
 * multistep history carries over from one repetition to the next. *hit = 1 if the target root
 * was crossed; *t is then its time. */
static int run_phase(Integrator *it, double *t, double len, int resting, int restart, int *hit,
                     HlError *err) {
  Ctx *x = &it->ctx;
  double t_phase = *t;
  x->resting = resting;
  x->t_origin = *t;
  x->hint = 0;
  *hit = 0;
  if (restart) count(it);
  if (restart && CVodeReInit(it->mem, *t, it->y) != CV_SUCCESS)
    return hl_error(err, ADAPT_INTEGRATOR_FAILED, "CVODES restart failed: %s", x->err);
  /* Stop at every threshold crossing: after a stretch below the threshold (zero rate) the step
   * size has grown past the whole supra-threshold pulse, which would otherwise be stepped over
   * unseen. Crossings are local times in (0, len) in it->cross. */
  size_t nb = resting ? 0 : it->n_cross;
  for (size_t b = 0; b <= nb; b++) {
    double t_end = b < nb ? t_phase + it->cross[b] : t_phase + len;
    if (t_end <= *t) continue;
    /* Both ends of a supra-threshold pulse have zero rate, and the step grown over the flight
     * before it would cross the pulse in one step that sees nothing. So each pulse starts
     * afresh (the rate also has a kink there) with steps of at most 1/ADAPT_PULSE_STEPS of
     * its length; the max step only bounds steps chosen after a restart. */
    int pulse = !resting && force_at(x, 0.5 * (*t + t_end)) > x->p->threshold;
    if (pulse && b > 0) {
      count(it);
      if (CVodeReInit(it->mem, *t, it->y) != CV_SUCCESS)
        return hl_error(err, ADAPT_INTEGRATOR_FAILED, "CVODES restart failed: %s", x->err);
    }
    if (CVodeSetMaxStep(it->mem, pulse ? (t_end - *t) / ADAPT_PULSE_STEPS : 0) != CV_SUCCESS)
      return hl_error(err, ADAPT_INTEGRATOR_FAILED, "CVODES max step failed: %s", x->err);
    int st = integrate_to(it, t, t_end, resting, hit, err);
    if (st < 0 || *hit) return st;
  }
  return ADAPT_OK;
}

/* CVode from *t to t_end (a stop time), stopping early at the target root. */
static int integrate_to(Integrator *it, double *t, double t_end, int resting, int *hit, HlError *err) {
  Ctx *x = &it->ctx;
  if (CVodeSetStopTime(it->mem, t_end) != CV_SUCCESS)
    return hl_error(err, ADAPT_INTEGRATOR_FAILED, "CVODES stop time failed: %s", x->err);
  for (;;) {
    sunrealtype tr = *t;
    int flag = CVode(it->mem, t_end, it->y, &tr, CV_NORMAL);
    *t = tr;
    if (flag == CV_ROOT_RETURN) {
      *hit = 1;
      break;
    }
    if (flag == CV_TSTOP_RETURN || (flag >= 0 && tr >= t_end)) {
      *t = t_end; /* exact, so repetition origins do not drift */
      break;
    }
    if (flag < 0)
      return hl_error(err, ADAPT_INTEGRATOR_FAILED, "CVODES failed at t = %g s into a %s: %s%s",
                        tr - x->t_origin, resting ? "rest" : "repetition", x->err,
                        x->bad_value ? " (the adaptation law returned a non-finite rate)" : "");
  }
  return ADAPT_OK;
}


/* Local times (from the first sample) where the piecewise-linear curve crosses the threshold. */
static int find_crossings(Integrator *it, const AdaptCurve *c, double f0, HlError *err) {
  it->cross = hl_malloc(c->n * sizeof *it->cross);
  if (!it->cross) return hl_error(err, ADAPT_NO_MEMORY, "out of memory for %zu samples", c->n);
  it->n_cross = 0;
  for (size_t i = 1; i < c->n; i++) {
    double a = c->f[i - 1] - f0, b = c->f[i] - f0;
    if ((a > 0) == (b > 0)) continue;
    double w = a == b ? 0 : a / (a - b);
    double tc = c->t[i - 1] + w * (c->t[i] - c->t[i - 1]) - c->t[0];
    if (tc > 0 && tc < c->t[c->n - 1] - c->t[0]) it->cross[it->n_cross++] = tc;
  }
  return ADAPT_OK;
}

int adapt_simulate(const AdaptParams *p, const AdaptCurve *rep, const AdaptSchedule *s, AdaptRun *out,
                   HlError *err) {
  memset(out, 0, sizeof *out);
  out->c_final = 1;
  int st = adapt_params_check(p, err);
  if (st < 0) return st;
  if ((st = adapt_curve_check(rep, err)) < 0) return st;
  const AdaptLaw *law = adapt_law_find(p->law);
  int series = s->reps_per_session <= 0;
  if (!series && (s->max_sessions < 1 || !(s->session_interval >= 0) || !isfinite(s->session_interval)))
    return hl_error(err, ADAPT_BAD_INPUT, "a schedule needs >= 1 session and an interval >= 0 s");
  double dur = adapt_curve_duration(rep), S = adapt_curve_stimulus(rep, p->threshold);
  long per_set = !series && s->reps_per_set > 0 ? s->reps_per_set : 0;
  double set_rest = per_set && s->set_rest > 0 && isfinite(s->set_rest) ? s->set_rest : 0;
  long n_sets = per_set ? (s->reps_per_session + per_set - 1) / per_set : 1;
  double session_len = series ? 0 : (double)s->reps_per_session * dur + (double)(n_sets - 1) * set_rest;
  double rest_len = series ? 0 : s->session_interval - session_len;
  if (!series && rest_len < 0)
    return hl_error(err, ADAPT_BAD_INPUT,
                      "a session of %ld repetitions (%.0f s with set rests) is longer than the %.0f s between sessions",
                      s->reps_per_session, session_len, s->session_interval);
  if (s->stop_at_target && S <= 0) {
    out->reps = INFINITY;
    return hl_error(err, ADAPT_NO_STIMULUS,
                      "the force (peak %.4g) never exceeds the threshold %.4g: no growth",
                      adapt_curve_peak(rep), p->threshold);
  }
  int rest = adapt_rest_is_active(law, p);
  if (series && s->stop_at_target && law->c_of_stimulus && /* a series has no rest */
      law->c_of_stimulus(p, floor(p->max_reps) * S) < 1 + p->target) {
    /* the closed form says max_reps repetitions fall short: do not integrate them to find out */
    out->reps = INFINITY;
    return hl_error(err, ADAPT_NOT_REACHED,
                      "more than %.0f repetitions would be needed (stimulus %.3g s per repetition)", p->max_reps, S);
  }

  Integrator it;
  memset(&it, 0, sizeof it);
  it.ctx = (Ctx){.law = law, .p = p, .curve = rep};
  if ((st = integrator_init(&it, s->stop_at_target, err)) < 0 ||
      (st = find_crossings(&it, rep, p->threshold, err)) < 0) {
    integrator_free(&it);
    return st;
  }
  sunrealtype *Y = N_VGetArrayPointer(it.y);
  long max_sessions = series ? 1 : s->max_sessions;
  double max_reps = series ? floor(p->max_reps) : (double)s->reps_per_session;
  /* a jump from the last sample back to the first needs a restart at every repetition */
  double jump = fabs(rep->f[rep->n - 1] - rep->f[0]);
  int jumps = jump > 1e-9 * (1 + fabs(rep->f[0]));
  double t = 0;
  int restart = 0; /* CVodeInit has just started the integrator at t = 0 */
  st = ADAPT_OK;
  for (long k = 0; k < max_sessions && st == ADAPT_OK && !out->reached; k++) {
    for (double r = 0; r < max_reps; r++) {
      int hit = 0;
      double t0 = t;
      st = run_phase(&it, &t, dur, 0, restart || (jumps && r > 0), &hit, err);
      if (st < 0) break;
      restart = 0;
      if (hit) {
        double frac = S > 0 ? adapt_curve_stimulus_until(rep, p->threshold, t - t0) / S : 1;
        out->reached = 1;
        out->reps += frac;
        out->t_final += t - t0;
        if (!series) out->sessions = (double)k + (r + frac) / max_reps;
        break;
      }
      out->reps += 1;
      out->t_final += dur;
      if (set_rest > 0 && (long)(r + 1) % per_set == 0 && r + 1 < max_reps) { /* rest between sets */
        int hit_rest = 0;
        st = run_phase(&it, &t, set_rest, 2, 1, &hit_rest, err);
        if (st < 0) break;
        out->t_final += set_rest;
        restart = 1; /* the force restarts from its first sample */
      }
    }
    if (st < 0 || out->reached) break;
    if (!series) {
      out->sessions = (double)(k + 1);
      if (s->c_session) s->c_session[k] = 1 + Y[0];
      if (k + 1 < max_sessions) { /* rest until the next session */
        if (rest && rest_len > 0) {
          int hit = 0;
          st = run_phase(&it, &t, rest_len, 1, 1, &hit, err);
          if (st < 0) break;
        } else {
          t += rest_len;
        }
        restart = 1;
        out->t_final += rest_len;
      }
    }
  }
  if (!series && s->c_session && out->reached) /* sessions after the target was hit: unchanged */
    for (long k = (long)floor(out->sessions); k < s->max_sessions; k++) s->c_session[k] = 1 + Y[0];
  out->c_final = 1 + Y[0];
  count(&it);
  out->steps = it.steps;
  out->rhs_evals = it.nrhs;
  integrator_free(&it);
  if (st < 0) return st;
  if (s->stop_at_target && !out->reached)
    return hl_error(err, ADAPT_NOT_REACHED,
                      "c reached only %.6f after %.0f repetitions (target %.6f)", out->c_final, out->reps,
                      1 + p->target);
  return ADAPT_OK;
}

int adapt_reps_to_target(const AdaptParams *p, const AdaptCurve *rep, double *reps, HlError *err) {
  AdaptSchedule s = {.reps_per_session = 0, .stop_at_target = 1};
  AdaptRun run;
  int st = adapt_simulate(p, rep, &s, &run, err);
  *reps = st == ADAPT_OK ? run.reps : INFINITY;
  return st;
}
