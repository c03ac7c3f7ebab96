/* plan_fields.c: typed reading of a block's plan fields: a consumer declares its fields (name,
 * kind, dimension, required or default) and gets typed values or an error at the field. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hypoload/plan.h"

/* The plan module's names of dimensions, with an example each (exponents of m, kg, s). */
static const struct {
  signed char m, kg, s;
  const char *name;
} dim_names[] = {
    {0, 0, 0, "a plain number"},
    {0, 0, 1, "a time (e.g. 60 s)"},
    {0, 0, -1, "a rate (e.g. 100 s^-1)"},
    {1, 0, 0, "a length (e.g. 20 mm)"},
    {2, 0, 0, "an area (e.g. 144.6 cm^2)"},
    {-1, 0, 0, "an inverse length (e.g. 300 m^-1)"},
    {1, 0, -1, "a speed (e.g. 0.2 m/s)"},
    {-1, 0, 1, "s/m (e.g. 2 s/m)"},
    {1, 0, -2, "an acceleration (e.g. 9.81 m/s^2)"},
    {0, 1, 0, "a mass (e.g. 80 kg)"},
    {1, 1, -2, "a force (e.g. 500 N)"},
    {2, 1, -2, "a torque (e.g. 150 N*m)"},
    {-1, 1, -2, "a stress (e.g. 60 N/cm^2)"},
};

static int only_mks(HlDim d) {
  for (int k = 0; k < HL_NDIM; k++)
    if (k != HL_DIM_M && k != HL_DIM_KG && k != HL_DIM_S && d.e[k]) return 0;
  return 1;
}

const char *plan_dim_name(HlDim d, char *buf, size_t n) {
  if (only_mks(d))
    for (size_t i = 0; i < sizeof dim_names / sizeof dim_names[0]; i++)
      if (dim_names[i].m == d.e[HL_DIM_M] && dim_names[i].kg == d.e[HL_DIM_KG] && dim_names[i].s == d.e[HL_DIM_S]) {
        snprintf(buf, n, "%s", dim_names[i].name);
        return buf;
      }
  static const char *const base[HL_NDIM] = {"m", "kg", "s", "A", "K", "mol", "cd"};
  size_t k = (size_t)snprintf(buf, n, "a quantity in");
  for (int i = 0; i < HL_NDIM && k < n; i++)
    if (d.e[i]) k += (size_t)snprintf(buf + k, n - k, d.e[i] == 1 ? " %s" : " %s^%d", base[i], d.e[i]);
  return buf;
}

static int same_dim(HlDim a, HlDim b) { return memcmp(a.e, b.e, sizeof a.e) == 0; }

static const char *pval_kind(const HlPVal *v) {
  switch (v->kind) {
  case HL_PV_NUM: return "a number";
  case HL_PV_BOOL: return "a boolean";
  case HL_PV_STR: return "a string";
  case HL_PV_LIST: return "a list";
  case HL_PV_REC: return "a record";
  case HL_PV_EXPR: return "a symbolic expression";
  case HL_PV_FUNC: return "a function";
  }
  return "a value";
}

static const char *want_text(const PlanField *f, char *buf, size_t n) {
  if (f->what) return f->what;
  switch (f->kind) {
  case PLAN_FIELD_NUM: return plan_dim_name(f->dim, buf, n);
  case PLAN_FIELD_INT: return "a whole number";
  case PLAN_FIELD_BOOL: return "true or false";
  case PLAN_FIELD_STR: return "a string";
  case PLAN_FIELD_STRS: return "a list of strings";
  case PLAN_FIELD_REC: return "a record";
  }
  return "a value";
}

static void set_default(const PlanField *f) {
  switch (f->kind) {
  case PLAN_FIELD_NUM: *(double *)f->out = f->dflt; break;
  case PLAN_FIELD_INT: case PLAN_FIELD_BOOL: *(int *)f->out = (int)f->dflt; break;
  case PLAN_FIELD_STR: *(const char **)f->out = f->dflt_str; break;
  case PLAN_FIELD_STRS: *(const HlPVal **)f->out = NULL; break;
  case PLAN_FIELD_REC: *(const HlPVal **)f->out = NULL; break;
  }
}

/* One field: value v set at loc. */
static int read_one(const PlanField *f, const HlPVal *v, HlLoc loc, const char *block, HlError *err) {
  char w[96], got[96];
  const char *want = want_text(f, w, sizeof w);
  const char *pre = block ? block : "", *sep = block ? ": " : "";
  int ok = 0;
  switch (f->kind) {
  case PLAN_FIELD_NUM:
    ok = v->kind == HL_PV_NUM && same_dim(v->dim, f->dim);
    if (ok && f->lo < f->hi && (v->num < f->lo || v->num > f->hi))
      return hl_error_at(err, HL_ERR_INPUT, loc, "%s%s'%s' must be between %g and %g, got %g", pre, sep, f->name,
                         f->lo, f->hi, v->num);
    if (ok) *(double *)f->out = v->num;
    break;
  case PLAN_FIELD_INT:
    ok = v->kind == HL_PV_NUM && same_dim(v->dim, (HlDim){{0}}) && v->num == floor(v->num) && fabs(v->num) < 2e9;
    if (ok && f->lo < f->hi && (v->num < f->lo || v->num > f->hi))
      return hl_error_at(err, HL_ERR_INPUT, loc, "%s%s'%s' must be a whole number in %g..%g, got %g", pre, sep,
                         f->name, f->lo, f->hi, v->num);
    if (ok) *(int *)f->out = (int)v->num;
    break;
  case PLAN_FIELD_BOOL:
    ok = v->kind == HL_PV_BOOL;
    if (ok) *(int *)f->out = v->boolean;
    break;
  case PLAN_FIELD_STR:
    ok = v->kind == HL_PV_STR;
    if (ok) *(const char **)f->out = v->str;
    break;
  case PLAN_FIELD_STRS:
    ok = v->kind == HL_PV_LIST;
    for (size_t i = 0; ok && i < v->n; i++) ok = v->items[i].kind == HL_PV_STR;
    if (ok) *(const HlPVal **)f->out = v;
    break;
  case PLAN_FIELD_REC:
    ok = v->kind == HL_PV_REC;
    if (ok) *(const HlPVal **)f->out = v;
    break;
  }
  if (ok) return HL_OK;
  if (v->kind == HL_PV_NUM && f->kind == PLAN_FIELD_NUM)
    plan_dim_name(v->dim, got, sizeof got);
  else
    snprintf(got, sizeof got, "%s", pval_kind(v));
  return hl_error_at(err, HL_ERR_INPUT, loc, "%s%s'%s' must be %s, found %s", pre, sep, f->name, want, got);
}

int plan_read_fields(const HlPVal *rec, HlLoc block_loc, const char *block, const PlanField *fields, size_t n,
                     HlError *err) {
  for (size_t i = 0; i < n; i++) {
    const PlanField *f = &fields[i];
    const HlPVal *v = plan_field_path(rec, f->name);
    if (!v || !*f->name) {
      set_default(f);
      if (!f->required) continue;
      char w[96];
      return hl_error_at(err, HL_ERR_INPUT, block_loc, "%s%sneeds a field '%s' (%s)", block ? block : "",
                         block ? " " : "", f->name, want_text(f, w, sizeof w));
    }
    const HlLoc *loc = plan_field_loc(rec, f->name);
    int st = read_one(f, v, loc ? *loc : block_loc, block, err);
    if (st) return st;
  }
  return HL_OK;
}

const char *plan_fields_unknown(const HlPVal *rec, const PlanField *fields, size_t n, const HlLoc **loc) {
  if (!rec || rec->kind != HL_PV_REC) return NULL;
  for (size_t k = 0; k < rec->n; k++) {
    size_t i = 0, len = strlen(rec->keys[k]);
    while (i < n && !(strncmp(fields[i].name, rec->keys[k], len) == 0 &&
                      (fields[i].name[len] == 0 || fields[i].name[len] == '.')))
      i++;
    if (i == n) {
      if (loc) *loc = rec->locs ? &rec->locs[k] : NULL;
      return rec->keys[k];
    }
  }
  return NULL;
}
