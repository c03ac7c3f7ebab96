/* plan_build.c: turn the main file's evaluated blocks into the study plan (plan.h).
 *
 * Each block's fields are converted as written (HlPVal, plan_value.c); the fields the solver
 * uses are then read with their types and units checked, each error naming where the field was
 * set. Trials come from plan_trials.c; the jobs are the runner's (app/run_jobs.c). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "hypoload/fs.h"
#include "plan_impl.h"

static size_t ix_hash(int kind, const char *s) {
  size_t h = 1469598103934665603ull ^ (size_t)kind;
  for (; *s; s++) h = (h ^ (unsigned char)*s) * 1099511628211ull;
  return h;
}

/* the slot of (kind, name): a match or the empty slot where it would go */
static BlockIx *ix_slot(Pb *b, int kind, const char *name) {
  for (size_t i = ix_hash(kind, name) & (b->ix_cap - 1);; i = (i + 1) & (b->ix_cap - 1))
    if (!b->ix[i].name || (b->ix[i].kind == kind && !strcmp(b->ix[i].name, name))) return &b->ix[i];
}

/* index among the blocks of that kind, or -1 */
static int ix_find(Pb *b, int kind, const char *name) {
  if (!b->ix) return -1;
  BlockIx *e = ix_slot(b, kind, name);
  return e->name ? (int)e->ordinal : -1;
}

/* ---- errors ------------------------------------------------------------------------------------ */
bool pb_error(Pb *b, Span sp, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  diag_verror(b->ev->d, sp, fmt, ap);
  va_end(ap);
  b->ok = false;
  return false;
}

/* Reports a warning at sp (shown like an error, the build goes on). */
static void pb_warn(Pb *b, Span sp, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static void pb_warn(Pb *b, Span sp, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  diag_vwarning(b->ev->d, sp, fmt, ap);
  va_end(ap);
}

/* ---- physical ranges ----------------------------------------------------------------------------
 * The one table of the values a study may give a subject or a condition. Outside (lo, hi) (lo
 * itself allowed when lo_closed) the value is impossible or beyond what the method is built for:
 * an error. Outside [warn_lo, warn_hi] it is implausible for a human participant (a unit slip,
 * 1e-30 kg): a warning, the study still runs. Bounds in SI. */
typedef struct {
  int kind;              /* HL_BLOCK_SUBJECT, HL_BLOCK_CONDITION */
  const char *field;     /* as the message names it */
  const char *unit;      /* display unit of the message */
  double unit_si;        /* SI value of one display unit */
  double lo;             /* error below (at, unless lo_closed) */
  int lo_closed;
  double warn_lo, warn_hi;
  double hi;             /* error above */
  const char *why;       /* what the warning range is */
} PbRange;

#define G0 9.80665
static const PbRange pb_ranges[] = {
    {HL_BLOCK_SUBJECT, "mass", "kg", 1, 0, 0, 20, 300, INFINITY, "an adult or adolescent participant"},
    {HL_BLOCK_SUBJECT, "height", "m", 1, 0, 0, 0.5, 2.5, INFINITY, "a human participant"},
    {HL_BLOCK_SUBJECT, "specific_tension", "N/cm^2", 1e4, 0, 0, 10e4, 100e4, INFINITY, "the published values for human muscle"},
    /* 0 g0 is microgravity, solved as written (g = 0); the method is validated up to 1 g */
    {HL_BLOCK_CONDITION, "gravity", "g0", G0, 0, 1, 0, 1.5 * G0, 3 * G0, "hypogravity to moderate hypergravity"},
};
#undef G0

/* Checks value x of field (kind, field) of block name against its row of pb_ranges, at sp. */
static void pb_check_range(Pb *b, int kind, const char *block, const char *field, double x, Span sp) {
  if (isnan(x)) return;
  const PbRange *g = NULL;
  for (size_t i = 0; i < sizeof pb_ranges / sizeof pb_ranges[0]; i++)
    if (pb_ranges[i].kind == kind && !strcmp(pb_ranges[i].field, field)) g = &pb_ranges[i];
  if (!g) return;
  const char *kw = kind == HL_BLOCK_SUBJECT ? "subject" : "condition";
  char v[48], lo[48], hi[48];
  lang_fmt_num(x / g->unit_si, v, sizeof v);
  if (x < g->lo || (x == g->lo && !g->lo_closed)) {
    lang_fmt_num(g->lo / g->unit_si, lo, sizeof lo);
    if (g->lo == 0) pb_error(b, sp, "%s '%s': '%s' %s", kw, block, field, g->lo_closed ? "cannot be negative" : "must be positive");
    else pb_error(b, sp, "%s '%s': '%s' = %s %s is below what hypoload solves (at least %s %s)", kw, block, field, v, g->unit, lo, g->unit);
    return;
  }
  if (x > g->hi) {
    lang_fmt_num(g->hi / g->unit_si, hi, sizeof hi);
    pb_error(b, sp, "%s '%s': '%s' = %s %s is beyond what hypoload solves (at most %s %s)", kw, block, field, v, g->unit,
             hi, g->unit);
    return;
  }
  if (x < g->warn_lo || x > g->warn_hi) {
    lang_fmt_num(g->warn_lo / g->unit_si, lo, sizeof lo);
    lang_fmt_num(g->warn_hi / g->unit_si, hi, sizeof hi);
    pb_warn(b, sp, "%s '%s': '%s' = %s %s is implausible (expected %s to %s %s, %s); check the value and its unit", kw,
            block, field, v, g->unit, lo, hi, g->unit, g->why);
  }
}

/* ---- typed field access --------------------------------------------------------------------- */
Value *pb_field(Rec *r, Ev *ev, const char *key, Span *sp) {
  Name *k = intern(ev->in, key, strlen(key));
  int i = k ? rec_find(r, k) : -1;
  if (i < 0) return NULL;
  if (sp) *sp = r->spans[i];
  return &r->vals[i];
}

static const char *const kind_words[] = {"", "subject", "model", "condition", "trials", "problem", "adaptation", "report"};

bool pb_missing(Pb *b, Rec *r, const char *key, const char *what) {
  return pb_error(b, r->decl, "%s '%s' needs a field '%s' (%s)", kind_words[r->kind], r->name, key, what);
}

static bool get_dim(Pb *b, Rec *r, const char *key, HlDim want, bool required, double *out) {
  Span sp;
  Value *v = pb_field(r, b->ev, key, &sp);
  if (!v) {
    *out = NAN;
    if (!required) return true;
    char w[96];
    return pb_missing(b, r, key, dim_describe(want, w, sizeof w));
  }
  char x[96], y[96];
  if (v->kind != V_NUM || !dim_eq(v->dim, want)) {
    if (v->kind == V_NUM && dim_zero(v->dim))
      return pb_error(b, sp, "'%s' must be %s, found a plain number (write its unit, e.g. %s)", key,
                  dim_describe(want, x, sizeof x), dim_si_text(want, y, sizeof y));
    return pb_error(b, sp, "'%s' must be %s, found %s", key, dim_describe(want, x, sizeof x), v_describe(*v, y, sizeof y));
  }
  *out = v->num;
  return true;
}

static bool get_int(Pb *b, Rec *r, const char *key, bool required, int lo, int hi, int dflt, int *out) {
  Span sp;
  Value *v = pb_field(r, b->ev, key, &sp);
  *out = dflt;
  if (!v) return required ? pb_missing(b, r, key, "a whole number") : true;
  char x[96];
  if (v->kind == V_NUM && dim_zero(v->dim) && !v->u.du && v->num != floor(v->num)) {
    lang_fmt_num(v->num, x, sizeof x);
    return pb_error(b, sp, "'%s' must be a whole number, found %s", key, x);
  }
  if (v->kind != V_NUM || !dim_zero(v->dim) || v->u.du || v->num != floor(v->num))
    return pb_error(b, sp, "'%s' must be a whole number, found %s", key, v_describe(*v, x, sizeof x));
  if (v->num < lo || v->num > hi) return pb_error(b, sp, "'%s' must be between %d and %d", key, lo, hi);
  *out = (int)v->num;
  return true;
}

static bool get_str(Pb *b, Rec *r, const char *key, bool required, const char **out) {
  Span sp;
  Value *v = pb_field(r, b->ev, key, &sp);
  *out = NULL;
  if (!v) return required ? pb_missing(b, r, key, "a string") : true;
  char x[96];
  if (v->kind != V_STR) return pb_error(b, sp, "'%s' must be a string, found %s", key, v_describe(*v, x, sizeof x));
  *out = v->u.str.s;
  return true;
}

static bool get_str_list(Pb *b, Rec *r, const char *key, bool required, const char ***out, size_t *n) {
  Span sp;
  Value *v = pb_field(r, b->ev, key, &sp);
  *out = NULL;
  *n = 0;
  if (!v) return required ? pb_missing(b, r, key, "a list of strings") : true;
  char x[96];
  if (v->kind != V_LIST) return pb_error(b, sp, "'%s' must be a list of strings, found %s", key, v_describe(*v, x, sizeof x));
  const char **s = arena_calloc(b->ev->a, v->u.l->n ? v->u.l->n : 1, sizeof *s);
  if (!s) return ev_oom(b->ev);
  for (uint32_t i = 0; i < v->u.l->n; i++) {
    if (v->u.l->v[i].kind != V_STR)
      return pb_error(b, sp, "'%s' must be a list of strings, but item %u is %s", key, i, v_describe(v->u.l->v[i], x, sizeof x));
    s[i] = v->u.l->v[i].u.str.s;
  }
  *out = s;
  *n = v->u.l->n;
  return true;
}

static bool get_fraction(Pb *b, Rec *r, const char *key, bool required, double *out) {
  HlDim z = {{0}};
  Span sp;
  Value *v = pb_field(r, b->ev, key, &sp);
  if (v && v->kind == V_NUM && !dim_zero(v->dim)) {
    char x[96];
    return pb_error(b, sp, "'%s' must be a fraction or a percentage (e.g. 0.2 or 20 %%), found %s", key, v_describe(*v, x, sizeof x));
  }
  return get_dim(b, r, key, z, required, out);
}

static const HlPVal *fields_of(Pb *b, Rec *r, bool allow_expr) {
  HlPVal *pv = arena_calloc(b->ev->a, 1, sizeof *pv);
  if (!pv) {
    ev_oom(b->ev);
    return NULL;
  }
  if (!pb_conv_rec(b, r, pv, 0, allow_expr)) return NULL;
  pv->str = kind_words[r->kind];
  return pv;
}

char *pb_path_rel(Pb *b, const char *p) {
  const char *dir = b->ev->main_dir;
  if (p[0] == '/' || !dir || !strcmp(dir, ".")) return arena_strdup(b->ev->a, p);
  size_t n = strlen(dir) + strlen(p) + 2;
  char *s = arena_alloc(b->ev->a, n);
  if (s) snprintf(s, n, "%s/%s", dir, p);
  return s;
}

/* The file a model source names: osim("f") relative to the study file, bundled("name") in the
 * stdlib the interpreter found for imports ($HYPOLOAD_STDLIB, the nearest stdlib/ above). */
static char *model_file(Pb *b, HlModelKind kind, const char *p) {
  if (kind == HL_MODEL_OSIM) return pb_path_rel(b, p);
  size_t n = strlen(b->ev->stdlib_dir) + strlen(p) + 16;
  char *s = arena_alloc(b->ev->a, n);
  if (s) snprintf(s, n, "%s/models/%s.osim", b->ev->stdlib_dir, p);
  return s;
}

bool pb_file_exists(const char *p) {
  struct stat st;
  return stat(p, &st) == 0 && S_ISREG(st.st_mode);
}

/* ---- growable arrays ---------------------------------------------------------------------- */
bool pb_grow(Pb *b, void **arr, size_t *cap, size_t size, size_t n) {
  size_t nc = *cap ? *cap * 2 : 8;
  void *na = arena_alloc(b->ev->a, nc * size);
  if (!na) return ev_oom(b->ev);
  if (n) memcpy(na, *arr, n * size);
  *arr = na;
  *cap = nc;
  return true;
}

/* ---- models and subjects ------------------------------------------------------------------- */
static int model_from_value(Pb *b, Value *v, Span sp, const char *owner, size_t *cap);

/* "<subject>.model": the name of a model written in a subject's field (NULL: out of memory). */
static const char *owner_model_name(Pb *b, const char *owner) {
  size_t n = strlen(owner) + 8;
  char *nm = arena_alloc(b->ev->a, n);
  if (!nm) return ev_oom(b->ev), NULL;
  snprintf(nm, n, "%s.model", owner);
  return nm;
}

/* A file field of scaled(...): resolved like an osim path; in run mode it must exist. */
static const char *scaling_file(Pb *b, Rec *r, const char *key, HlLoc *loc, Span call) {
  Span sp = call;
  Value *v = pb_field(r, b->ev, key, &sp);
  *loc = diag_hlloc(sp);
  if (!v) return NULL;
  char *f = pb_path_rel(b, v->u.str.s);
  if (!f) return ev_oom(b->ev), NULL;
  char why[300];
  const char *what;
  if ((b->ev->flags & LANG_STRICT) && (what = fs_describe(f, why, sizeof why)))
    pb_error(b, sp, "scaled: the %s file '%s' %s", !strcmp(key, "static") ? "static trial" : !strcmp(key, "setup") ? "ScaleTool setup" : "marker set",
             f, what);
  return f;
}

static const char **str_array(Pb *b, const List *l, size_t *n) {
  const char **a = arena_alloc(b->ev->a, sizeof *a * (l->n ? l->n : 1));
  if (!a) return ev_oom(b->ev), NULL;
  for (uint32_t i = 0; i < l->n; i++) a[i] = l->v[i].u.str.s;
  *n = l->n;
  return a;
}

/* The HlScaling of a scaled(...) record (checked by the builtin: types, pairs, factors). */
static HlScaling *build_scaling(Pb *b, Rec *r) {
  HlScaling *sc = arena_calloc(b->ev->a, 1, sizeof *sc);
  if (!sc) return ev_oom(b->ev), NULL;
  sc->loc = diag_hlloc(r->decl);
  sc->static_trial = scaling_file(b, r, "static", &sc->static_loc, r->decl);
  sc->setup = scaling_file(b, r, "setup", &sc->setup_loc, r->decl);
  sc->marker_set = scaling_file(b, r, "markers", &sc->marker_set_loc, r->decl);
  sc->time[0] = sc->time[1] = NAN;
  Value *t = pb_field(r, b->ev, "time", NULL);
  if (t) sc->time[0] = t->u.l->v[0].num, sc->time[1] = t->u.l->v[1].num;
  Value *pm = pb_field(r, b->ev, "place_markers", NULL);
  sc->place_markers = pm ? pm->num != 0 : -1;
  Value *ms = pb_field(r, b->ev, "measurements", NULL);
  if (ms) {
    Rec *mr = ms->u.r;
    sc->measurements = arena_calloc(b->ev->a, mr->n, sizeof *sc->measurements);
    if (!sc->measurements) return ev_oom(b->ev), NULL;
    for (uint32_t i = 0; i < mr->n; i++) {
      HlMeasurement *m = &sc->measurements[sc->nmeasurements++];
      Rec *me = mr->vals[i].u.r;
      m->name = mr->keys[i]->s;
      m->loc = diag_hlloc(mr->spans[i]);
      const List *pairs = pb_field(me, b->ev, "pairs", NULL)->u.l;
      m->markers = arena_alloc(b->ev->a, sizeof *m->markers * 2 * pairs->n);
      if (!m->markers) return ev_oom(b->ev), NULL;
      for (uint32_t k = 0; k < pairs->n; k++)
        for (int j = 0; j < 2; j++) m->markers[2 * k + (uint32_t)j] = pairs->v[k].u.l->v[j].u.str.s;
      m->npairs = pairs->n;
      if (!(m->bodies = str_array(b, pb_field(me, b->ev, "bodies", NULL)->u.l, &m->nbodies))) return NULL;
      const char *ax = pb_field(me, b->ev, "axes", NULL)->u.str.s;
      for (int k = 0; k < 3; k++) m->axis[k] = strchr(ax, "XYZ"[k]) != NULL;
    }
  }
  Value *fs = pb_field(r, b->ev, "factors", NULL);
  if (fs) {
    Rec *fr = fs->u.r;
    sc->factors = arena_calloc(b->ev->a, fr->n, sizeof *sc->factors);
    if (!sc->factors) return ev_oom(b->ev), NULL;
    for (uint32_t i = 0; i < fr->n; i++) {
      HlScaleFactor *f = &sc->factors[sc->nfactors++];
      f->body = fr->keys[i]->s;
      f->loc = diag_hlloc(fr->spans[i]);
      Value v = fr->vals[i];
      for (int k = 0; k < 3; k++) f->s[k] = v.kind == V_LIST ? v.u.l->v[k].num : v.num;
    }
  }
  return sc;
}

static int model_from_value(Pb *b, Value *v, Span sp, const char *owner, size_t *cap) {
  HlPlan *p = b->p;
  if (v->kind == V_REC && v->u.r->tag && !strcmp(v->u.r->tag, "scaled")) {
    /* the generic model as its own entry, named after the subject, with the scaling on it */
    Span gsp = sp;
    Value *g = pb_field(v->u.r, b->ev, "model", &gsp);
    int gi = model_from_value(b, g, gsp, owner, cap);
    if (gi < 0) return -1;
    if (g->u.r->kind == HL_BLOCK_MODEL) { /* a declared block: the subject's copy of it */
      HlModel *m = PUSH(b, p->models, p->nmodels, *cap, HlModel);
      if (!m) return -1;
      *m = p->models[gi];
      if (!(m->name = owner_model_name(b, owner))) return -1;
      gi = (int)(p->nmodels - 1);
    }
    HlScaling *sc = build_scaling(b, v->u.r);
    if (!sc) return -1;
    p->models[gi].scaling = sc;
    return gi;
  }
  if (v->kind == V_REC && v->u.r->kind == HL_BLOCK_MODEL) {
    int i = ix_find(b, HL_BLOCK_MODEL, v->u.r->name);
    if (i >= 0 && (size_t)i < p->nmodels && !strcmp(p->models[i].name, v->u.r->name)) return i;
    pb_error(b, sp, "the model '%s' is not declared in this study file", v->u.r->name);
    return -1;
  }
  if (v->kind == V_REC && v->u.r->tag && (!strcmp(v->u.r->tag, "osim") || !strcmp(v->u.r->tag, "bundled"))) {
    HlModel *m = PUSH(b, p->models, p->nmodels, *cap, HlModel);
    if (!m) return -1;
    memset(m, 0, sizeof *m);
    if (!(m->name = owner_model_name(b, owner))) return -1;
    m->loc = diag_hlloc(sp);
    Rec *r = v->u.r;
    Value *pv = pb_field(r, b->ev, !strcmp(r->tag, "osim") ? "path" : "name", NULL);
    m->kind = !strcmp(r->tag, "osim") ? HL_MODEL_OSIM : HL_MODEL_BUNDLED;
    m->path = pv->u.str.s;
    m->resolved = model_file(b, m->kind, m->path);
    HlPVal *f = arena_calloc(b->ev->a, 1, sizeof *f);
    if (!f || !pb_conv_rec(b, r, f, 0, false)) return -1;
    m->fields = f;
    char why[300];
    const char *what;
    if ((b->ev->flags & LANG_STRICT) && (what = fs_describe(m->resolved, why, sizeof why)))
      pb_error(b, sp, "model file '%s' %s", m->resolved, what);
    return (int)(p->nmodels - 1);
  }
  char x[96];
  pb_error(b, sp, "'model' must be a model block, osim(\"file.osim\"), bundled(\"name\") or scaled(...), found %s", v_describe(*v, x, sizeof x));
  return -1;
}

static void build_model(Pb *b, Rec *r, size_t *cap) {
  HlPlan *p = b->p;
  Span sp;
  Value *src = pb_field(r, b->ev, "source", &sp);
  HlModel m;
  memset(&m, 0, sizeof m);
  m.name = r->name;
  m.loc = diag_hlloc(r->decl);
  m.fields = fields_of(b, r, false);
  if (!src) {
    pb_missing(b, r, "source", "osim(\"file.osim\") or bundled(\"name\")");
    return;
  }
  if (!(src->kind == V_REC && src->u.r->tag && (!strcmp(src->u.r->tag, "osim") || !strcmp(src->u.r->tag, "bundled")))) {
    char x[96];
    if (src->kind == V_REC && src->u.r->tag && !strcmp(src->u.r->tag, "scaled"))
      pb_error(b, sp, "'source' must be osim(\"file.osim\") or bundled(\"name\"): a scaled(...) model belongs to one subject, so write it in the subject's 'model' field");
    else
      pb_error(b, sp, "'source' must be osim(\"file.osim\") or bundled(\"name\"), found %s", v_describe(*src, x, sizeof x));
    return;
  }
  bool osim = !strcmp(src->u.r->tag, "osim");
  m.kind = osim ? HL_MODEL_OSIM : HL_MODEL_BUNDLED;
  m.path = pb_field(src->u.r, b->ev, osim ? "path" : "name", NULL)->u.str.s;
  m.resolved = model_file(b, m.kind, m.path);
  char why[300];
  const char *what;
  if ((b->ev->flags & LANG_STRICT) && (what = fs_describe(m.resolved, why, sizeof why)))
    pb_error(b, sp, "model file '%s' %s", m.resolved, what);
  HlModel *slot = PUSH(b, p->models, p->nmodels, *cap, HlModel);
  if (slot) *slot = m;
}

static void build_subject(Pb *b, Rec *r, size_t *cap, size_t *mcap) {
  HlPlan *p = b->p;
  HlSubject s;
  memset(&s, 0, sizeof s);
  s.name = r->name;
  s.loc = diag_hlloc(r->decl);
  s.model = -1;
  s.fields = fields_of(b, r, false);
  Span sp;
  if (get_dim(b, r, "mass", dim_make(0, 1, 0), true, &s.mass) && pb_field(r, b->ev, "mass", &sp))
    pb_check_range(b, HL_BLOCK_SUBJECT, r->name, "mass", s.mass, sp);
  if (get_dim(b, r, "height", dim_make(1, 0, 0), false, &s.height) && pb_field(r, b->ev, "height", &sp))
    pb_check_range(b, HL_BLOCK_SUBJECT, r->name, "height", s.height, sp);
  Value *mv = pb_field(r, b->ev, "model", &sp);
  if (mv) s.model = model_from_value(b, mv, sp, r->name, mcap);
  s.specific_tension = NAN;
  Value *st = pb_field(r, b->ev, "muscle_strength", &sp);
  if (st) {
    if (st->kind == V_REC && st->u.r->tag && !strcmp(st->u.r->tag, "by_volume")) {
      Span tsp;
      s.specific_tension = pb_field(st->u.r, b->ev, "specific_tension", &tsp)->num;
      pb_check_range(b, HL_BLOCK_SUBJECT, r->name, "specific_tension", s.specific_tension, tsp);
      /* Handsfield et al. 2014's total volume is a regression on height and mass (F section 7) */
      if (isnan(s.height)) pb_error(b, sp, "subject '%s': muscle_strength = by_volume(...) needs the subject's 'height' (the muscle volumes are a regression on height and mass)", r->name);
    } else {
      char x[96];
      pb_error(b, sp, "'muscle_strength' must be by_volume(specific_tension = ...), found %s", v_describe(*st, x, sizeof x));
    }
  }
  HlSubject *slot = PUSH(b, p->subjects, p->nsubjects, *cap, HlSubject);
  if (slot) *slot = s;
}

static void build_condition(Pb *b, Rec *r, size_t *cap) {
  HlPlan *p = b->p;
  HlCondition c;
  memset(&c, 0, sizeof c);
  c.name = r->name;
  c.loc = diag_hlloc(r->decl);
  c.fields = fields_of(b, r, false);
  Span sp;
  if (get_dim(b, r, "gravity", dim_make(1, 0, -2), true, &c.gravity) && pb_field(r, b->ev, "gravity", &sp))
    pb_check_range(b, HL_BLOCK_CONDITION, r->name, "gravity", c.gravity, sp);
  Value *sv = pb_field(r, b->ev, "support", &sp);
  if (sv) {
    if (sv->kind == V_REC && sv->u.r->tag && !strcmp(sv->u.r->tag, "vertical_force")) {
      c.support.kind = HL_SUPPORT_VERTICAL_FORCE;
      c.support.body = pb_field(sv->u.r, b->ev, "on", NULL)->u.str.s;
      Span fsp;
      c.support.force = pb_field(sv->u.r, b->ev, "size", &fsp)->num;
      /* a support beyond the weight would leave a negative effective gravity (g - F/m) */
      for (size_t i = 0; i < p->nsubjects && !isnan(c.gravity); i++) {
        const HlSubject *su = &p->subjects[i];
        if (!(su->mass > 0) || !(c.support.force > su->mass * c.gravity)) continue;
        char f[48], w[48];
        lang_fmt_num(c.support.force, f, sizeof f);
        lang_fmt_num(su->mass * c.gravity, w, sizeof w);
        pb_error(b, fsp, "condition '%s': the support (%s N) exceeds the weight of subject '%s' at this gravity (%s N): "
                 "the effective gravity would be negative", r->name, f, su->name, w);
        break;
      }
    } else {
      char x[96];
      pb_error(b, sp, "'support' must be vertical_force(on = ..., size = ...), found %s", v_describe(*sv, x, sizeof x));
    }
  }
  /* the run settings, by the executor's own rules */
  HlError e;
  PlanWindow win;
  int samples;
  if (plan_read_window(r->name, plan_field(c.fields, "window"), &win, &e) && pb_field(r, b->ev, "window", &sp))
    pb_error(b, sp, "%s", e.msg);
  Value *surr = pb_field(r, b->ev, "surrogate", NULL);
  Span ssp = r->decl;
  if (surr && surr->kind == V_REC) pb_field(surr->u.r, b->ev, "samples", &ssp);
  if (plan_read_samples(r->name, plan_field_path(c.fields, "surrogate.samples"), &samples, &e)) pb_error(b, ssp, "%s", e.msg);
  PlanLabFields lab;
  const char *bad;
  if (plan_read_lab_fields(r->name, c.fields, &lab, &bad, &e)) { /* at the field, or its foot_forces.side */
    Span fsp = r->decl;
    Value *fv = pb_field(r, b->ev, strncmp(bad, "foot_forces", 11) ? bad : "foot_forces", &fsp);
    if (fv && fv->kind == V_REC && bad[11] == '.') pb_field(fv->u.r, b->ev, bad + 12, &fsp);
    pb_error(b, fsp, "%s", e.msg);
  }

  int mesh_check;
  Value *chk = pb_field(r, b->ev, "check", NULL);
  Span csp = r->decl;
  if (chk && chk->kind == V_REC) pb_field(chk->u.r, b->ev, "mesh", &csp);
  if (plan_read_check_mesh(r->name, plan_field_path(c.fields, "check.mesh"), 0, &mesh_check, &e)) pb_error(b, csp, "%s", e.msg);
  PlanSensitivity sens;
  const char *sbad;
  if (plan_read_check_sensitivity(r->name, plan_field_path(c.fields, "check.sensitivity"), &sens, &sbad, &e)) {
    Span ssp = r->decl;
    Value *sv = chk && chk->kind == V_REC ? pb_field(chk->u.r, b->ev, "sensitivity", &ssp) : NULL;
    if (sv && sv->kind == V_REC && sbad[17] == '.') pb_field(sv->u.r, b->ev, sbad + 18, &ssp); /* at the assumption */
    pb_error(b, ssp, "%s", e.msg);
  }
  HlCondition *slot = PUSH(b, p->conditions, p->nconditions, *cap, HlCondition);
  if (slot) *slot = c;
}

/* ---- problems ---------------------------------------------------------------------------------- */
static void flatten_terms(Pb *b, Value v, Span sp, const char *prefix, bool constraints, HlProblem *pr,
                          size_t *cap, int depth) {
  if (depth > 32) {
    pb_error(b, sp, "cost records nested too deeply");
    return;
  }
  if (v.kind == V_REC && !v.u.r->kind && !v.u.r->tag) {
    for (uint32_t i = 0; i < v.u.r->n; i++) {
      size_t n = strlen(prefix) + v.u.r->keys[i]->len + 2;
      char *name = arena_alloc(b->ev->a, n);
      if (!name) {
        ev_oom(b->ev);
        return;
      }
      snprintf(name, n, "%s%s%s", prefix, prefix[0] ? "." : "", v.u.r->keys[i]->s);
      flatten_terms(b, v.u.r->vals[i], v.u.r->spans[i], name, constraints, pr, cap, depth + 1);
    }
    return;
  }
  const HlExpr *x = NULL;
  if (v.kind == V_EXPR) x = v.u.x;
  else if (v.kind == V_NUM && !constraints) x = sym_const(b->ev, v.num, v.dim, sp);
  else {
    char d[96];
    pb_error(b, sp, "%s '%s' must be a symbolic expression, found %s", constraints ? "constraint" : "cost term", prefix, v_describe(v, d, sizeof d));
    return;
  }
  if (!x) return;
  if (constraints) {
    if (x->op != HL_EX_LE && x->op != HL_EX_GE && x->op != HL_EX_EQ) {
      pb_error(b, sp, "constraint '%s' must be a comparison (a <= b, a >= b or a == b)", prefix);
      return;
    }
    HlConstraint *c = PUSH(b, pr->constraints, pr->nconstraints, *cap, HlConstraint);
    if (!c) return;
    c->name = prefix;
    c->expr = x;
    c->loc = diag_hlloc(sp);
    return;
  }
  HlDim time = dim_make(0, 0, 1);
  if (!dim_zero(x->dim) && !dim_eq(x->dim, time)) {
    char d[96];
    pb_error(b, sp, "cost term '%s' is %s; a cost term must be a plain number or the integral of one (unit s) - divide by a scale factor with the same unit",
         prefix, dim_describe(x->dim, d, sizeof d));
    return;
  }
  HlCostTerm *t = PUSH(b, pr->costs, pr->ncosts, *cap, HlCostTerm);
  if (!t) return;
  t->name = prefix;
  t->expr = x;
  t->loc = diag_hlloc(sp);
}

static void build_problem(Pb *b, Rec *r, size_t *cap) {
  HlPlan *p = b->p;
  HlProblem pr;
  memset(&pr, 0, sizeof pr);
  pr.name = r->name;
  pr.loc = diag_hlloc(r->decl);
  pr.fields = fields_of(b, r, true);
  HlError e;
  Span sp;
  if (get_int(b, r, "mesh", true, 1, 1000000, 0, &pr.mesh) && pr.mesh > 0 && plan_check_mesh(r->name, pr.mesh, &e) &&
      pb_field(r, b->ev, "mesh", &sp))
    pb_error(b, sp, "%s", e.msg);
  get_int(b, r, "degree", false, 1, 9, 3, &pr.degree);
  get_str(b, r, "scheme", false, &pr.scheme);
  if (!pr.scheme) pr.scheme = "radau";
  else if (strcmp(pr.scheme, "radau") && strcmp(pr.scheme, "legendre") && strcmp(pr.scheme, "trapezoidal")) {
    Span sp;
    pb_field(r, b->ev, "scheme", &sp);
    pb_error(b, sp, "'scheme' must be \"radau\", \"legendre\" or \"trapezoidal\"");
  }
  get_str_list(b, r, "guesses", false, &pr.guesses, &pr.nguesses);
  if (!pr.guesses) {
    static const char *dflt[] = {"data_informed"};
    pr.guesses = dflt;
    pr.nguesses = 1;
  }
  for (size_t i = 0; i < pr.nguesses; i++)
    if (strcmp(pr.guesses[i], "data_informed") && strcmp(pr.guesses[i], "zero")) {
      Span sp;
      pb_field(r, b->ev, "guesses", &sp);
      pb_error(b, sp, "unknown initial guess \"%s\" (expected \"data_informed\" or \"zero\")", pr.guesses[i]);
    }
  if (pr.nguesses == 0) {
    Span sp;
    pb_field(r, b->ev, "guesses", &sp);
    pb_error(b, sp, "'guesses' cannot be empty");
  }
  Value *cost = pb_field(r, b->ev, "cost", &sp);
  size_t ccap = 0, kcap = 0;
  if (!cost) pb_missing(b, r, "cost", "a record of cost terms: cost.effort = ...");
  else flatten_terms(b, *cost, sp, "", false, &pr, &ccap, 0);
  Value *cons = pb_field(r, b->ev, "constraints", &sp);
  if (cons) flatten_terms(b, *cons, sp, "", true, &pr, &kcap, 0);
  pr.tol = NAN;
  Value *solver = pb_field(r, b->ev, "solver", &sp);
  if (solver) {
    if (solver->kind != V_REC) pb_error(b, sp, "'solver' must be a record such as {tol = 1e-4, max_iter = 10000}");
    else {
      Rec *sr = solver->u.r;
      sr->kind = HL_BLOCK_PROBLEM;
      sr->name = r->name;
      HlDim z = {{0}};
      get_dim(b, sr, "tol", z, false, &pr.tol);
      if (!isnan(pr.tol) && pr.tol <= 0) pb_error(b, sp, "'tol' must be positive");
      get_int(b, sr, "max_iter", false, 1, 100000000, 0, &pr.max_iter);
      sr->kind = 0;
    }
  }
  HlProblem *slot = PUSH(b, p->problems, p->nproblems, *cap, HlProblem);
  if (slot) *slot = pr;
}

static void build_adaptation(Pb *b, Rec *r, size_t *cap) {
  HlPlan *p = b->p;
  HlAdaptation a;
  memset(&a, 0, sizeof a);
  a.name = r->name;
  a.loc = diag_hlloc(r->decl);
  a.fields = fields_of(b, r, false);
  get_str(b, r, "model", false, &a.model);
  get_fraction(b, r, "threshold", false, &a.threshold);
  get_fraction(b, r, "target", false, &a.target);
  get_int(b, r, "reps_per_set", false, 1, 100000, 0, &a.reps_per_set);
  get_int(b, r, "sessions_per_week", false, 1, 21, 0, &a.sessions_per_week);
  get_str_list(b, r, "muscles", true, &a.muscles, &a.nmuscles);
  if (a.muscles && a.nmuscles == 0) pb_missing(b, r, "muscles", "at least one muscle name");
  HlAdaptation *slot = PUSH(b, p->adaptations, p->nadaptations, *cap, HlAdaptation);
  if (slot) *slot = a;
}

static bool in_list(const char *s, const char *const *l) {
  for (; *l; l++)
    if (!strcmp(s, *l)) return true;
  return false;
}

static void build_report(Pb *b, Rec *r, size_t *cap) {
  static const char *const tables[] = {"grf", "moments", "joint_reactions", "muscle_forces", "activations",
                                       "reserves", "angles", "tracking_errors", NULL};
  static const char *const stats[] = {"peak", "impulse", "mean", "min", "max", "rms", "range", NULL};
  static const char *const series[] = {"angles", "velocities", "moments", "activations", "muscle_forces",
                                       "quadriceps_forces", "grf", "joint_reactions", "reserves", NULL};
  static const char *const bys[] = {"condition", "subject", "trial", NULL};
  HlPlan *p = b->p;
  HlReport rep;
  memset(&rep, 0, sizeof rep);
  rep.name = r->name;
  rep.loc = diag_hlloc(r->decl);
  rep.fields = fields_of(b, r, false);
  Value *dl = pb_field(r, b->ev, "directives", NULL);
  size_t icap = 0;
  for (uint32_t i = 0; dl && dl->kind == V_LIST && i < dl->u.l->n; i++) {
    Value *dv = &dl->u.l->v[i];
    if (dv->kind != V_REC || !dv->u.r->tag || strcmp(dv->u.r->tag, "directive")) {
      pb_error(b, r->decl, "report '%s': the field 'directives' is reserved for table/figure/prescription lines", r->name);
      break;
    }
    Rec *d = dv->u.r;
    Span sp = d->decl;
    HlReportItem it;
    memset(&it, 0, sizeof it);
    it.loc = diag_hlloc(sp);
    const char *kind = pb_field(d, b->ev, "kind", NULL)->u.str.s;
    Value *what = pb_field(d, b->ev, "what", NULL);
    Value *args = pb_field(d, b->ev, "args", NULL);
    Value *by = pb_field(d, b->ev, "by", NULL);
    if (what->kind != V_STR) {
      pb_error(b, sp, "expected a name after '%s'", kind);
      continue;
    }
    it.what = what->u.str.s;
    it.by = by ? by->u.str.s : NULL;
    if (it.by && !in_list(it.by, bys)) pb_error(b, sp, "unknown grouping 'by %s' (expected condition, subject or trial)", it.by);
    it.args = arena_calloc(b->ev->a, args->u.l->n ? args->u.l->n : 1, sizeof *it.args);
    if (!it.args) {
      ev_oom(b->ev);
      return;
    }
    /* flatten lists of strings: moments(["hip", "knee"], peak) */
    size_t na = 0, acap = args->u.l->n;
    for (uint32_t k = 0; k < args->u.l->n; k++) {
      Value *a = &args->u.l->v[k];
      if (a->kind == V_STR) {
        const char **s = PUSH(b, it.args, na, acap, const char *);
        if (s) *s = a->u.str.s;
      } else if (a->kind == V_LIST) {
        for (uint32_t j = 0; j < a->u.l->n; j++) {
          if (a->u.l->v[j].kind != V_STR) {
            pb_error(b, sp, "report arguments must be names or lists of strings");
            break;
          }
          const char **s = PUSH(b, it.args, na, acap, const char *);
          if (s) *s = a->u.l->v[j].u.str.s;
        }
      } else {
        char x[96];
        pb_error(b, sp, "report arguments must be names or lists of strings, found %s", v_describe(*a, x, sizeof x));
      }
    }
    it.nargs = na;
    if (!strcmp(kind, "table")) {
      it.kind = HL_REPORT_TABLE;
      if (!in_list(it.what, tables))
        pb_error(b, sp, "unknown table '%s' (expected grf, moments, joint_reactions, muscle_forces, activations, reserves, angles or tracking_errors)", it.what);
      bool any_stat = false;
      for (size_t k = 0; k < na; k++)
        if (in_list(it.args[k], stats)) any_stat = true;
      if (!any_stat && na) pb_error(b, sp, "table '%s' names no statistic (peak, impulse, mean, min, max, rms, range)", it.what);
    } else if (!strcmp(kind, "figure")) {
      it.kind = HL_REPORT_FIGURE;
      if (strcmp(it.what, "curves")) pb_error(b, sp, "unknown figure '%s' (expected curves(...))", it.what);
      for (size_t k = 0; k < na; k++)
        if (!in_list(it.args[k], series))
          pb_error(b, sp, "unknown curve '%s' (expected angles, velocities, moments, activations, muscle_forces, quadriceps_forces, grf, joint_reactions or reserves)", it.args[k]);
    } else if (!strcmp(kind, "prescription")) {
      it.kind = HL_REPORT_PRESCRIPTION;
      if (ix_find(b, HL_BLOCK_ADAPTATION, it.what) < 0) pb_error(b, sp, "prescription '%s' names no adaptation block of this study", it.what);
    } else {
      pb_error(b, sp, "unknown report line '%s' (expected table, figure or prescription)", kind);
      continue;
    }
    HlReportItem *slot = PUSH(b, rep.items, rep.nitems, icap, HlReportItem);
    if (slot) *slot = it;
  }
  HlReport *slot = PUSH(b, p->reports, p->nreports, *cap, HlReport);
  if (slot) *slot = rep;
}

/* trials blocks: condition = "name" (or a condition block or a list), files = motion_files(...) */
static void build_trials_block(Pb *b, Rec *r, size_t *tcap) {
  HlPlan *p = b->p;
  Span sp, fsp;
  Value *cv = pb_field(r, b->ev, "condition", &sp);
  Value *fv = pb_field(r, b->ev, "files", &fsp);
  if (!cv) {
    pb_missing(b, r, "condition", "the name of a condition, or a list of names");
    return;
  }
  if (!fv) {
    pb_missing(b, r, "files", "motion_files(...)");
    return;
  }
  uint32_t nc = cv->kind == V_LIST ? cv->u.l->n : 1;
  for (uint32_t i = 0; i < nc; i++) {
    Value *c = cv->kind == V_LIST ? &cv->u.l->v[i] : cv;
    const char *cname = c->kind == V_STR ? c->u.str.s : (c->kind == V_REC && c->u.r->kind == HL_BLOCK_CONDITION) ? c->u.r->name : NULL;
    if (!cname) {
      char x[96];
      pb_error(b, sp, "'condition' must name a condition, found %s", v_describe(*c, x, sizeof x));
      return;
    }
    int ci = ix_find(b, HL_BLOCK_CONDITION, cname);
    if (ci < 0 || (size_t)ci >= p->nconditions) {
      pb_error(b, sp, "unknown condition '%s'", cname);
      return;
    }
    pb_add_trials(b, fv, fsp, ci, tcap);
  }
}

static bool plain_data(Value v, int depth, long *budget) {
  if (--*budget < 0 || depth > 64) return false;
  if (v.kind == V_LIST) {
    for (uint32_t i = 0; i < v.u.l->n; i++)
      if (!plain_data(v.u.l->v[i], depth + 1, budget)) return false;
    return true;
  }
  if (v.kind == V_REC && !v.u.r->kind && !(v.u.r->tag && !strcmp(v.u.r->tag, "module"))) {
    for (uint32_t i = 0; i < v.u.r->n; i++)
      if (!plain_data(v.u.r->vals[i], depth + 1, budget)) return false;
    return true;
  }
  return v.kind == V_NUM || v.kind == V_BOOL || v.kind == V_STR;
}


bool plan_build(Ev *ev, const char *file, Scope *main_scope, HlPlan *p) {
  Pb b = {ev, p, NULL, 0, 50000000, true, NULL, 0, 0};
  memset(p, 0, sizeof *p);
  p->file = file;
  size_t cap[8] = {0}, tcap = 0;
  /* index the blocks by (kind, name); a second block with the same kind and name is an error */
  b.ix_cap = 16;
  while (b.ix_cap < 2 * (size_t)ev->ndecls + 2) b.ix_cap *= 2;
  b.ix = arena_calloc(ev->a, b.ix_cap, sizeof *b.ix);
  if (!b.ix) return ev_oom(ev);
  uint32_t per_kind[8] = {0};
  for (uint32_t i = 0; i < ev->ndecls; i++) {
    Rec *a = ev->decls[i].rec;
    BlockIx *e = ix_slot(&b, a->kind, a->name);
    if (e->name) {
      int line, col;
      diag_loc(ev->decls[e->decl].rec->decl, &line, &col);
      pb_error(&b, a->decl, "duplicate %s '%s' (first declared at line %d)", kind_words[a->kind], a->name, line);
      continue;
    }
    e->kind = a->kind;
    e->name = a->name;
    e->decl = i;
    e->ordinal = per_kind[a->kind]++;
  }
  if (!b.ok) return false;
  static const int order[] = {HL_BLOCK_MODEL, HL_BLOCK_SUBJECT, HL_BLOCK_CONDITION, HL_BLOCK_TRIALS,
                              HL_BLOCK_PROBLEM, HL_BLOCK_ADAPTATION, HL_BLOCK_REPORT};
  for (int o = 0; o < 7; o++)
    for (uint32_t i = 0; i < ev->ndecls && !ev->d->stopped && !ev->d->oom; i++) {
      Rec *r = ev->decls[i].rec;
      if (r->kind != order[o]) continue;
      switch (r->kind) {
      case HL_BLOCK_MODEL: build_model(&b, r, &cap[1]); break;
      case HL_BLOCK_SUBJECT: build_subject(&b, r, &cap[0], &cap[1]); break;
      case HL_BLOCK_CONDITION: {
        build_condition(&b, r, &cap[2]);
        Span sp;
        Value *tv = pb_field(r, ev, "trials", &sp);
        if (tv) pb_add_trials(&b, tv, sp, (int)p->nconditions - 1, &tcap);
        break;
      }
      case HL_BLOCK_TRIALS: build_trials_block(&b, r, &tcap); break;
      case HL_BLOCK_PROBLEM: build_problem(&b, r, &cap[4]); break;
      case HL_BLOCK_ADAPTATION: build_adaptation(&b, r, &cap[5]); break;
      case HL_BLOCK_REPORT: build_report(&b, r, &cap[6]); break;
      default: break;
      }
    }
  if (!b.ok || ev->d->nerrors) return false;
  /* trials grouped by condition, in declaration order within each (a counting sort) */
  for (size_t c = 0; c < p->nconditions; c++) {
    p->conditions[c].first_trial = 0;
    p->conditions[c].ntrials = 0;
  }
  for (size_t t = 0; t < p->ntrials; t++) p->conditions[p->trials[t].condition].ntrials++;
  size_t start = 0;
  for (size_t c = 0; c < p->nconditions; c++) {
    p->conditions[c].first_trial = start;
    start += p->conditions[c].ntrials;
  }
  if (p->ntrials > 1) {
    HlTrial *sorted = arena_alloc(ev->a, p->ntrials * sizeof *sorted);
    size_t *next = arena_alloc(ev->a, (p->nconditions ? p->nconditions : 1) * sizeof *next);
    if (!sorted || !next) return ev_oom(ev);
    for (size_t c = 0; c < p->nconditions; c++) next[c] = p->conditions[c].first_trial;
    for (size_t t = 0; t < p->ntrials; t++) sorted[next[p->trials[t].condition]++] = p->trials[t];
    p->trials = sorted;
  }
  /* each condition's problem: its `problem` field (a problem block or a name), else the last declared */
  for (size_t c = 0; c < p->nconditions; c++) {
    p->conditions[c].problem = (int)p->nproblems - 1;
    BlockIx *ce = ix_slot(&b, HL_BLOCK_CONDITION, p->conditions[c].name);
    Rec *cr = ce->name ? ev->decls[ce->decl].rec : NULL;
    Span sp;
    Value *pv = cr ? pb_field(cr, ev, "problem", &sp) : NULL;
    if (!pv) continue;
    const char *pname = pv->kind == V_STR ? pv->u.str.s : pv->kind == V_REC && pv->u.r->kind == HL_BLOCK_PROBLEM ? pv->u.r->name : NULL;
    int found = pname ? ix_find(&b, HL_BLOCK_PROBLEM, pname) : -1;
    if (found >= (int)p->nproblems) found = -1;
    if (found < 0) {
      char x[96];
      if (pname) pb_error(&b, sp, "'problem' names no problem block of this study: '%s'", pname);
      else pb_error(&b, sp, "'problem' must be a problem block or its name, found %s", v_describe(*pv, x, sizeof x));
    }
    p->conditions[c].problem = found;
  }
  if (!b.ok) return false;
  /* globals: the main file's top-level bindings that are plain data */
  HlPVal *g = arena_calloc(ev->a, 1, sizeof *g);
  if (!g) return ev_oom(ev);
  g->kind = HL_PV_REC;
  g->items = arena_calloc(ev->a, main_scope->n ? main_scope->n : 1, sizeof *g->items);
  g->keys = arena_calloc(ev->a, main_scope->n ? main_scope->n : 1, sizeof *g->keys);
  g->locs = arena_calloc(ev->a, main_scope->n ? main_scope->n : 1, sizeof *g->locs);
  if (!g->items || !g->keys || !g->locs) return ev_oom(ev);
  for (uint32_t i = 0; i < main_scope->n; i++) {
    Value v = main_scope->vals[i];
    if (v.kind != V_NUM && v.kind != V_BOOL && v.kind != V_STR && v.kind != V_LIST && v.kind != V_REC) continue;
    long budget = 100000;
    if (!plain_data(v, 0, &budget)) continue; /* lists of functions or expressions: not plan data */
    HlPVal tmp;
    if (!pb_conv(&b, v, &tmp, 0, false, main_scope->spans[i])) return false;
    g->keys[g->n] = main_scope->order[i]->s;
    g->locs[g->n] = diag_hlloc(main_scope->spans[i]);
    g->items[g->n++] = tmp;
  }
  p->globals = g;
  return b.ok && !ev->d->nerrors;
}
