/* adapt_study.c: the adaptation parameters of a study's `adaptation` block (issue 8).
 *
 * The interpreter has already type- and unit-checked the block; here every field is mapped onto
 * AdaptParams / AdaptCalibSetup with the dimension adapt expects, and converted from SI to adapt's
 * units (cm^2 for areas, 1/day for the disuse rate). A field this module does not know, a value
 * of the wrong kind or dimension, and a record missing a needed field are HlErrors located at the
 * field in the study. Fields the block does not set keep the caller's values (flags or the
 * paper defaults). Field names are those of stdlib/adaptation/wisdom2015.study. */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "adapt_impl.h"
#include "hypoload/adapt_study.h"

/* ---- dimensions -------------------------------------------------------------------------------- */
typedef enum { D_NONE, D_TIME, D_AREA, D_RATE } Dim;
static const char *const dim_name[] = {"a plain number", "a time (e.g. 60 s)", "an area (e.g. 144.6 cm^2)",
                                       "a rate (e.g. 0.01 / 1 day)"};

static int dim_is(const HlDim *d, Dim want) {
  int m = 0, s = 0;
  if (want == D_TIME) s = 1;
  if (want == D_AREA) m = 2;
  if (want == D_RATE) s = -1;
  for (int k = 0; k < HL_NDIM; k++) {
    int e = k == HL_DIM_M ? m : k == HL_DIM_S ? s : 0;
    if (d->e[k] != e) return 0;
  }
  return 1;
}

/* An invalid field at loc: "adaptation 'name': " + message, located in the study. */
static int fail_at(const HlLoc *loc, const char *block, HlError *err, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static int fail_at(const HlLoc *loc, const char *block, HlError *err, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  hl_verror(err, ADAPT_BAD_INPUT, fmt, ap);
  va_end(ap);
  hl_error_prefix(err, "adaptation '%s': ", block);
  hl_error_locate(err, *loc);
  return ADAPT_BAD_INPUT;
}

/* A number of the given dimension, multiplied by scale (SI -> adapt's unit). */
static int get_num(const HlPVal *v, const HlLoc *loc, const char *block, const char *key, Dim want, double scale,
                   double *out, HlError *err) {
  if (v->kind != HL_PV_NUM)
    return fail_at(loc, block, err, "'%s' must be %s", key, dim_name[want]);
  if (!dim_is(&v->dim, want))
    return fail_at(loc, block, err, "'%s' must be %s, but its unit is %s", key, dim_name[want],
                   v->unit && *v->unit ? v->unit : "of another dimension");
  *out = v->num * scale;
  return ADAPT_OK;
}

static int get_int(const HlPVal *v, const HlLoc *loc, const char *block, const char *key, long lo, long hi, long *out,
                   HlError *err) {
  double x;
  int st = get_num(v, loc, block, key, D_NONE, 1, &x, err);
  if (st) return st;
  if (x != floor(x) || x < (double)lo || x > (double)hi)
    return fail_at(loc, block, err, "'%s' must be a whole number in %ld..%ld, got %g", key, lo, hi, x);
  *out = (long)x;
  return ADAPT_OK;
}

/* ---- the block's own fields -------------------------------------------------------------------- */
typedef struct {
  const char *key;
  Dim dim;
  double scale;  /* SI value x scale = adapt's unit */
  size_t offset; /* into AdaptParams, a double */
} NumField;

#define P(f) offsetof(AdaptParams, f)
static const NumField num_fields[] = {
    {"threshold", D_NONE, 1, P(threshold)},
    {"target", D_NONE, 1, P(target)},
    {"max_size", D_NONE, 1, P(c_max)},
    {"delta", D_NONE, 1, P(delta)},
    {"tau", D_TIME, 1, P(tau)},
    {"weeks", D_NONE, 1, P(weeks)},
    {"baseline_csa", D_AREA, 1e4, P(baseline_csa)},                  /* m^2 -> cm^2 */
    {"disuse_rate", D_RATE, ADAPT_SECONDS_PER_DAY, P(disuse_rate)},  /* 1/s -> 1/day */
    {"disuse_floor", D_NONE, 1, P(disuse_floor)},
    {"set_rest", D_TIME, 1, P(set_rest)},
    {"session_budget", D_TIME, 1, P(session_budget)},
    {"max_reps", D_NONE, 1, P(max_reps)},
};
#undef P
#define NUM_FIELDS (sizeof num_fields / sizeof num_fields[0])

static const char known_text[] =
    "model, muscles, threshold, target, max_size, delta, tau, reps_per_set, sessions_per_week, weeks, "
    "baseline_csa, disuse_rate, disuse_floor, set_rest, session_budget, max_reps, calibration";

/* ---- calibration.* ------------------------------------------------------------------------------ */
static int get_facts(const HlPVal *v, const HlLoc *loc, const char *block, Arena *a, AdaptCalibSetup *c, HlError *err) {
  if (v->kind != HL_PV_LIST || v->n == 0)
    return fail_at(loc, block, err, "'calibration.facts' must be a non-empty list of {sessions, gain, gain_abs}");
  if (v->n > 8) return fail_at(loc, block, err, "'calibration.facts': at most 8 facts, got %zu", v->n);
  AdaptFact *f = arena_calloc(a, v->n, sizeof *f);
  if (!f) return hl_error(err, ADAPT_NO_MEMORY, "out of memory");
  for (size_t i = 0; i < v->n; i++) {
    const HlPVal *r = &v->items[i];
    if (r->kind != HL_PV_REC)
      return fail_at(loc, block, err, "'calibration.facts' item %zu must be a record {sessions, gain, gain_abs}", i);
    const HlPVal *s = plan_field(r, "sessions"), *g = plan_field(r, "gain"), *ga = plan_field(r, "gain_abs");
    if (!s || !g)
      return fail_at(loc, block, err, "'calibration.facts' item %zu is missing '%s'", i, !s ? "sessions" : "gain");
    for (size_t k = 0; k < r->n; k++)
      if (strcmp(r->keys[k], "sessions") && strcmp(r->keys[k], "gain") && strcmp(r->keys[k], "gain_abs"))
        return fail_at(&r->locs[k], block, err, "unknown field '%s' in a calibration fact (expected sessions, gain, gain_abs)",
                       r->keys[k]);
    int st;
    f[i].gain_abs = 0;
    if ((st = get_num(s, loc, block, "sessions", D_NONE, 1, &f[i].sessions, err)) ||
        (st = get_num(g, loc, block, "gain", D_NONE, 1, &f[i].gain, err)) ||
        (ga && (st = get_num(ga, loc, block, "gain_abs", D_AREA, 1e4, &f[i].gain_abs, err))))
      return st;
  }
  c->facts = f;
  c->n_facts = v->n;
  return ADAPT_OK;
}

static int get_protocol(const HlPVal *v, const HlLoc *loc, const char *block, AdaptCalibSetup *c, HlError *err) {
  static const char *const keys[] = {"sets", "reps", "force", "rep_time"};
  double *dst[] = {&c->proto_sets, &c->proto_reps, &c->proto_force, &c->proto_rep_time};
  if (v->kind != HL_PV_REC)
    return fail_at(loc, block, err, "'calibration.protocol' must be a record {sets, reps, force, rep_time}");
  for (size_t k = 0; k < v->n; k++) {
    size_t j = 0;
    while (j < 4 && strcmp(v->keys[k], keys[j])) j++;
    if (j == 4)
      return fail_at(&v->locs[k], block, err, "unknown field '%s' in calibration.protocol (expected sets, reps, force, rep_time)",
                     v->keys[k]);
  }
  for (size_t j = 0; j < 4; j++) {
    const HlPVal *x = plan_field(v, keys[j]);
    if (!x) return fail_at(loc, block, err, "calibration.protocol is missing '%s'", keys[j]);
    int st = get_num(x, loc, block, keys[j], j == 3 ? D_TIME : D_NONE, 1, dst[j], err);
    if (st) return st;
  }
  return ADAPT_OK;
}

static int get_calibration(const HlPVal *v, const HlLoc *loc, const char *block, Arena *a, AdaptCalibSetup *c,
                           HlError *err) {
  if (v->kind != HL_PV_REC)
    return fail_at(loc, block, err, "'calibration' must be a record (calibration.facts = ..., ...)");
  for (size_t k = 0; k < v->n; k++) {
    const char *key = v->keys[k];
    const HlPVal *x = &v->items[k];
    const HlLoc *l = &v->locs[k];
    int st = ADAPT_OK;
    if (!strcmp(key, "facts")) st = get_facts(x, l, block, a, c, err);
    else if (!strcmp(key, "session_interval")) st = get_num(x, l, block, "calibration.session_interval", D_TIME, 1, &c->session_interval, err);
    else if (!strcmp(key, "anchor_reps")) st = get_num(x, l, block, "calibration.anchor_reps", D_NONE, 1, &c->anchor_reps, err);
    else if (!strcmp(key, "protocol")) st = get_protocol(x, l, block, c, err);
    else if (!strcmp(key, "fit_max_size")) {
      if (x->kind != HL_PV_BOOL) return fail_at(l, block, err, "'calibration.fit_max_size' must be true or false");
      c->fit_c_max = x->boolean;
    } else if (!strcmp(key, "stimulus")) {
      if (x->kind != HL_PV_STR || (strcmp(x->str, "anchored") && strcmp(x->str, "protocol")))
        return fail_at(l, block, err, "'calibration.stimulus' must be \"anchored\" or \"protocol\"");
      c->stimulus = !strcmp(x->str, "anchored") ? ADAPT_STIM_ANCHORED : ADAPT_STIM_PROTOCOL;
    } else {
      return fail_at(l, block, err,
                     "unknown field 'calibration.%s' (expected facts, session_interval, fit_max_size, stimulus, "
                     "anchor_reps, protocol)", key);
    }
    if (st) return st;
  }
  return ADAPT_OK;
}

int adapt_study_params(const HlAdaptation *blk, Arena *a, AdaptParams *p, AdaptCalibSetup *calib, int *calibrate,
                       HlError *err) {
  const HlPVal *rec = blk->fields;
  const char *name = blk->name ? blk->name : "?";
  if (!rec || rec->kind != HL_PV_REC) return fail_at(&blk->loc, name, err, "the block has no fields");
  int have_tau = 0, have_calibration = 0;
  for (size_t k = 0; k < rec->n; k++) {
    const char *key = rec->keys[k];
    const HlPVal *v = &rec->items[k];
    const HlLoc *loc = &rec->locs[k];
    int st = ADAPT_OK;
    size_t j = 0;
    while (j < NUM_FIELDS && strcmp(key, num_fields[j].key)) j++;
    if (j < NUM_FIELDS) {
      st = get_num(v, loc, name, key, num_fields[j].dim, num_fields[j].scale,
                   (double *)((char *)p + num_fields[j].offset), err);
      have_tau |= !strcmp(key, "tau") || !strcmp(key, "delta");
    } else if (!strcmp(key, "model")) {
      if (v->kind != HL_PV_STR) return fail_at(loc, name, err, "'model' must be a law name (\"wisdom2015\")");
      if (!adapt_law_find(v->str))
        return fail_at(loc, name, err, "unknown adaptation model '%s' (known: wisdom2015, wisdom2015_disuse)", v->str);
      p->law = arena_strdup(a, v->str);
      if (!p->law) return hl_error(err, ADAPT_NO_MEMORY, "out of memory");
    } else if (!strcmp(key, "reps_per_set") || !strcmp(key, "sessions_per_week")) {
      long x = 0;
      int per_set = !strcmp(key, "reps_per_set");
      st = get_int(v, loc, name, key, 1, per_set ? 100000 : 14, &x, err);
      if (!st) *(per_set ? &p->reps_per_set : &p->sessions_per_week) = (int)x;
    } else if (!strcmp(key, "muscles")) {
      /* which muscles make the force curve: the study runner's business; --column names it here */
    } else if (!strcmp(key, "calibration")) {
      st = get_calibration(v, loc, name, a, calib, err);
      have_calibration = 1;
    } else {
      return fail_at(loc, name, err, "unknown field '%s' (expected one of: %s)", key, known_text);
    }
    if (st) return st;
  }
  /* A block with calibration.* fields calibrates (tau, delta are its starting values); one
   * without uses its tau and delta as given. */
  if (have_calibration) *calibrate = 1;
  else if (have_tau) *calibrate = 0;
  int st = adapt_params_check(p, err);
  if (st < 0) {
    hl_error_prefix(err, "adaptation '%s': ", name);
    hl_error_locate(err, blk->loc);
    if (err) err->code = ADAPT_BAD_INPUT;
    return ADAPT_BAD_INPUT;
  }
  return ADAPT_OK;
}
