/* results_check.c: a job's credibility checks and its traffic light (pass / warning / failure)
 * with the reason in words (docs/RESULTS.md "Credibility checks"). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "hypoload/results.h"
#include "results_impl.h"

static const char *const light_names[] = {
#define RESULTS_LIGHT_NAME(name, text) text,
  RESULTS_LIGHT_LIST(RESULTS_LIGHT_NAME)
#undef RESULTS_LIGHT_NAME
};

const char *results_light_name(ResultsLight l) {
  return results_name_of(light_names, sizeof light_names / sizeof light_names[0], (size_t)l);
}

int results_light_parse(const char *name) {
  return results_name_parse(light_names, sizeof light_names / sizeof light_names[0], name);
}

int results_findings_set(Results *r, ResultsFinding **dst, size_t *ndst, const ResultsFinding *f, size_t n) {
  ResultsFinding *c = n ? arena_calloc(&r->arena, n, sizeof *c) : NULL;
  if (n && !c) return HL_ERR_NOMEM;
  for (size_t i = 0; i < n; i++) {
    c[i] = f[i];
    c[i].name = results_strdup(r, f[i].name);
    c[i].where = results_strdup(r, f[i].where);
    if (!c[i].name || !c[i].where) return HL_ERR_NOMEM;
  }
  *dst = c;
  *ndst = n;
  return HL_OK;
}

int results_checks_copy(Results *r, ResultsJob *j, const ResultsChecks *src) {
  ResultsChecks *c = &j->check;
  *c = *src;
  c->bounds = c->rows = c->integ = c->mesh = c->sens = NULL;
  c->residual_at = results_strdup(r, src->residual_at);
  c->reason = results_strdup(r, src->reason);
  if (!c->residual_at || !c->reason || results_findings_set(r, &c->bounds, &c->nbounds, src->bounds, src->nbounds) < 0 ||
      results_findings_set(r, &c->rows, &c->nrows, src->rows, src->nrows) < 0 ||
      results_findings_set(r, &c->integ, &c->ninteg, src->integ, src->ninteg) < 0 ||
      results_findings_set(r, &c->mesh, &c->nmesh, src->mesh, src->nmesh) < 0 ||
      results_findings_set(r, &c->sens, &c->nsens, src->sens, src->nsens) < 0)
    return HL_ERR_NOMEM;
  return HL_OK;
}

/* The reason being written: sentences joined by "; ", truncated (never overflowing). */
typedef struct {
  char buf[1024];
  size_t len;
} Why;

static void why_add(Why *w, const char *fmt, ...) {
  if (w->len >= sizeof w->buf - 1) return;
  int n = snprintf(w->buf + w->len, sizeof w->buf - w->len, "%s", w->len ? "; " : "");
  if (n > 0) w->len += (size_t)n;
  if (w->len >= sizeof w->buf - 1) return;
  va_list ap;
  va_start(ap, fmt);
  n = vsnprintf(w->buf + w->len, sizeof w->buf - w->len, fmt, ap);
  va_end(ap);
  if (n > 0) w->len = w->len + (size_t)n < sizeof w->buf - 1 ? w->len + (size_t)n : sizeof w->buf - 1;
}

/* Error and limit of integration finding f in the limits' units (deg, m, relative). */
static void integ_limits(const ResultsFinding *f, double *e, double *warn, double *fail, const char **unit) {
  if (strcmp(f->where, "rad") == 0) {
    *e = f->value * 180 / M_PI, *warn = RESULTS_CHECK_INTEG_ROT_WARN, *fail = RESULTS_CHECK_INTEG_ROT_FAIL, *unit = " deg";
  } else if (strcmp(f->where, "m") == 0) {
    *e = f->value, *warn = RESULTS_CHECK_INTEG_TR_WARN, *fail = RESULTS_CHECK_INTEG_TR_FAIL, *unit = " m";
  } else {
    *e = f->value, *warn = RESULTS_CHECK_INTEG_REL_WARN, *fail = RESULTS_CHECK_INTEG_REL_FAIL, *unit = " of its scale";
  }
}

int results_check_light(Results *r, ResultsJob *j) {
  ResultsChecks *c = &j->check;
  if (!c->done) return HL_OK;
  Why fail = {{0}, 0}, warn = {{0}, 0};
  if (j->status != RESULTS_JOB_CONVERGED)
    why_add(&fail, "the solver did not converge");
  for (size_t i = 0; i < c->nrows; i++) {
    const ResultsFinding *f = &c->rows[i];
    if (f->value > RESULTS_CHECK_ROW_FAIL) {
      why_add(&fail, "constraint %s (interval %ld) violated by %.3g (limit %g)", f->name, f->interval, f->value, RESULTS_CHECK_ROW_FAIL);
    } else if (f->value > RESULTS_CHECK_ROW_WARN && i == 0) {
      why_add(&warn, "constraint %s (interval %ld) violated by %.3g (solver tolerance %g)", f->name, f->interval, f->value,
              RESULTS_CHECK_ROW_WARN);
    }
  }
  for (size_t i = 0; i < c->ninteg; i++) {
    const ResultsFinding *f = &c->integ[i];
    double e, lw, lf;
    const char *unit;
    integ_limits(f, &e, &lw, &lf, &unit);
    if (!(e <= lf)) why_add(&fail, "re-integrated %s off the collocated state by %.3g (limit %g%s)", f->name, e, lf, unit);
    else if (e > lw) why_add(&warn, "re-integrated %s off the collocated state by %.3g (limit %g%s)", f->name, e, lw, unit);
  }
  if (isfinite(c->max_residual) && c->max_residual > RESULTS_CHECK_DYN_RESIDUAL)
    why_add(&warn, "dynamics residual of %.3g N*m at %s (limit %g N*m)", c->max_residual, c->residual_at ? c->residual_at : "?",
            RESULTS_CHECK_DYN_RESIDUAL);
  size_t nb = 0;
  for (size_t i = 0; i < c->nbounds; i++) nb += c->bounds[i].warn != 0;
  if (nb) { /* assumptions first, most points first: the first three by name */
    char list[600] = "";
    size_t off = 0;
    for (size_t i = 0; i < c->nbounds && i < 3 && c->bounds[i].warn; i++) {
      const ResultsFinding *f = &c->bounds[i];
      int w = f->count > 0 ? snprintf(list + off, sizeof list - off, "%s%s %s %.4g (%ld point%s, %.3f-%.3f s)", i ? ", " : "", f->name,
                                      f->where, f->value, f->count, f->count > 1 ? "s" : "", f->t0, f->t1)
                           : snprintf(list + off, sizeof list - off, "%s%s %s %.4g", i ? ", " : "", f->name, f->where, f->value);
      if (w < 0 || (size_t)w >= sizeof list - off) break;
      off += (size_t)w;
    }
    why_add(&warn, "%zu variable%s on an assumed bound: %s%s", nb, nb > 1 ? "s" : "", list, nb > 3 ? ", ..." : "");
  }
  if (j->ntracking && !j->tracking_pass) {
    for (size_t i = 0; i < j->ntracking; i++)
      if (!j->tracking[i].pass) {
        why_add(&warn, "tracking of %s: RMSE %.3g %s over its threshold %g", j->tracking[i].name, j->tracking[i].rmse,
                j->tracking[i].unit, j->tracking[i].threshold);
        break;
      }
  }
  if (j->nreserves && !j->reserves_pass) {
    for (size_t i = 0; i < j->nreserves; i++)
      if (!j->reserves[i].pass) {
        why_add(&warn, "reserve at %s: peak %.3g N*m over its limit %.3g N*m", j->reserves[i].name, j->reserves[i].peak_reserve,
                j->reserves[i].limit);
        break;
      }
  }
  for (size_t i = 0; i < c->nmesh; i++)
    if (isnan(c->mesh[i].value)) {
      why_add(&warn, "%s did not converge: the mesh was not checked", c->mesh[i].name);
    } else if (!(fabs(c->mesh[i].value) <= RESULTS_CHECK_MESH_CHANGE)) {
      why_add(&warn, "%s changes by %.1f %% on the %ld-interval mesh (tolerance %g %%)", c->mesh[i].name, 100 * c->mesh[i].value,
              c->mesh[i].count, 100 * RESULTS_CHECK_MESH_CHANGE);
    }
  for (size_t i = 0; i < c->nsens; i++) /* the outputs' changes are findings, not faults */
    if (isnan(c->sens[i].value))
      why_add(&warn, "the sensitivity re-solve with %s did not converge: the band leaves it out", c->sens[i].where);
  char text[2200];
  if (fail.len) {
    c->light = RESULTS_LIGHT_FAILURE;
    snprintf(text, sizeof text, "%s%s%s", fail.buf, warn.len ? "; " : "", warn.buf);
  } else if (warn.len) {
    c->light = RESULTS_LIGHT_WARNING;
    snprintf(text, sizeof text, "%s", warn.buf);
  } else {
    c->light = RESULTS_LIGHT_PASS;
    snprintf(text, sizeof text, "all checks pass");
  }
  c->reason = results_strdup(r, text);
  return c->reason ? HL_OK : HL_ERR_NOMEM;
}
