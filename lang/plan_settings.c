/* plan_settings.c: the run settings `check` and the tracking executor both validate (mesh,
 * window, surrogate.samples, check.mesh), one rule each, so check refuses what a run would. */
#include <math.h>
#include <string.h>

#include "hypoload/c3d.h"
#include "hypoload/plan.h"

int plan_check_mesh(const char *problem, int mesh, HlError *err) {
  if (mesh >= PLAN_MESH_MIN) return 0;
  return hl_error(err, HL_ERR_INPUT,
                  "problem '%s': 'mesh' must be at least %d (the results are sampled at the start of each "
                  "interval, and the analyses need two samples)", problem, PLAN_MESH_MIN);
}

int plan_read_window(const char *condition, const HlPVal *win, PlanWindow *out, HlError *err) {
  *out = (PlanWindow){PLAN_WINDOW_TRIAL, NAN, NAN};
  if (!win) return 0;
  if (win->kind == HL_PV_STR) {
    if (strcmp(win->str, "cycle"))
      return hl_error(err, HL_ERR_INPUT, "condition '%s': window = \"%s\": expected \"cycle\" (touchdown to touchdown, for "
                      "a trial with a crop rule) or [start, end]", condition, win->str);
    out->kind = PLAN_WINDOW_CYCLE;
    return 0;
  }
  if (win->kind != HL_PV_LIST || win->n != 2 || win->items[0].kind != HL_PV_NUM || win->items[1].kind != HL_PV_NUM ||
      !(win->items[0].num < win->items[1].num))
    return hl_error(err, HL_ERR_INPUT, "condition '%s': window must be [start, end] in s with start < end", condition);
  *out = (PlanWindow){PLAN_WINDOW_SPAN, win->items[0].num, win->items[1].num};
  return 0;
}

int plan_read_samples(const char *condition, const HlPVal *ns, int *out, HlError *err) {
  *out = 0;
  if (!ns) return 0;
  if (ns->kind != HL_PV_NUM || !(ns->num >= PLAN_SAMPLES_MIN && ns->num <= PLAN_SAMPLES_MAX))
    return hl_error(err, HL_ERR_INPUT, "condition '%s': surrogate.samples must be a number of poses (10 to 1e6)", condition);
  *out = (int)ns->num;
  return 0;
}

/* a non-empty string, or a non-empty list of non-empty strings */
static int names_value(const HlPVal *v) {
  if (v->kind == HL_PV_STR) return v->str[0] != 0;
  if (v->kind != HL_PV_LIST || !v->n) return 0;
  for (size_t i = 0; i < v->n; i++)
    if (v->items[i].kind != HL_PV_STR || !v->items[i].str[0]) return 0;
  return 1;
}

int plan_read_lab_fields(const char *condition, const HlPVal *fields, PlanLabFields *out, const char **field,
                         HlError *err) {
  memset(out, 0, sizeof *out);
  *field = NULL;
  const HlPVal *ec = plan_field(fields, "event_column"), *ff = plan_field(fields, "foot_forces");
  const HlPVal *rot = plan_field(fields, "lab_rotation");
  if (ec && !names_value(ec)) {
    *field = "event_column";
    return hl_error(err, HL_ERR_INPUT, "condition '%s': event_column must be a column name of the force file, or a "
                    "list of them (their sum gives the events)", condition);
  }
  out->event_column = ec;
  if (ff) {
    static const char *const side[2] = {"right", "left"};
    int ok = ff->kind == HL_PV_REC && ff->n > 0;
    for (size_t i = 0; ok && i < ff->n; i++) ok = !strcmp(ff->keys[i], "right") || !strcmp(ff->keys[i], "left");
    if (!ok) {
      *field = "foot_forces";
      return hl_error(err, HL_ERR_INPUT, "condition '%s': foot_forces must be a record {right = ..., left = ...} of "
                      "force identifiers", condition);
    }
    for (int k = 0; k < 2; k++) {
      const HlPVal *v = plan_field(ff, side[k]);
      if (v && !names_value(v)) {
        *field = k ? "foot_forces.left" : "foot_forces.right";
        return hl_error(err, HL_ERR_INPUT, "condition '%s': foot_forces.%s must be a force identifier (the columns "
                        "ID + x, y, z, as in an ExternalLoads file) or a list of them", condition, side[k]);
      }
      out->foot_forces[k] = v;
    }
  }
  if (rot) {
    double R[9];
    HlError re;
    if (rot->kind != HL_PV_STR || data_c3d_rotation(rot->str, R, &re)) {
      *field = "lab_rotation";
      return hl_error(err, HL_ERR_INPUT, "condition '%s': lab_rotation must be axis rotations such as \"x-90\" or "
                      "\"x-90,y180\" (axis x, y or z, angle in degrees; \"none\")", condition);
    }
    out->lab_rotation = rot->str;
  }
  return 0;
}

#define PLAN_SENS_ROW(id, name, dflt, what) {name, "check.sensitivity." name, dflt},
static const struct {
  const char *name, *field;
  double dflt;
} sens_table[] = {PLAN_SENS_LIST(PLAN_SENS_ROW)};
#undef PLAN_SENS_ROW

const char *plan_sens_name(int param) { return param >= 0 && param < PLAN_SENS_N ? sens_table[param].name : NULL; }

int plan_read_check_sensitivity(const char *condition, const HlPVal *v, PlanSensitivity *out, const char **field,
                                HlError *err) {
  memset(out, 0, sizeof *out);
  *field = "check.sensitivity";
  if (!v) return 0;
  if (v->kind == HL_PV_BOOL) {
    out->on = v->boolean != 0;
    for (int k = 0; k < PLAN_SENS_N && out->on; k++) out->change[k] = sens_table[k].dflt;
    return 0;
  }
  if (v->kind != HL_PV_REC || v->n == 0)
    return hl_error(err, HL_ERR_INPUT, "condition '%s': check.sensitivity must be true, false or a record such as "
                    "{max_isometric_force = 10 %%, tendon_stiffness = 20 %%, contact_stiffness = 50 %%, threshold = 10 %%}",
                    condition);
  for (size_t i = 0; i < v->n; i++) {
    int k = 0;
    while (k < PLAN_SENS_N && strcmp(v->keys[i], sens_table[k].name)) k++;
    if (k == PLAN_SENS_N)
      return hl_error(err, HL_ERR_INPUT, "condition '%s': check.sensitivity: unknown assumption '%s' (expected "
                      "max_isometric_force, tendon_stiffness, contact_stiffness, threshold)", condition, v->keys[i]);
    const HlPVal *x = &v->items[i];
    int plain = x->kind == HL_PV_NUM && (!x->unit || !strcmp(x->unit, "%"));
    for (int d = 0; d < HL_NDIM && plain; d++) plain = x->dim.e[d] == 0;
    if (!plain || !(x->num > 0 && x->num <= PLAN_SENS_MAX_CHANGE)) {
      *field = sens_table[k].field;
      if (!plain)
        return hl_error(err, HL_ERR_INPUT, "condition '%s': check.sensitivity.%s must be a relative change such as "
                        "%g %% (a plain fraction), not a quantity with a unit", condition, sens_table[k].name,
                        100 * sens_table[k].dflt);
      return hl_error(err, HL_ERR_INPUT, "condition '%s': check.sensitivity.%s must be a relative change in "
                      "(0, %g %%], got %g %%", condition, sens_table[k].name, 100 * PLAN_SENS_MAX_CHANGE,
                      100 * x->num);
    }
    out->change[k] = x->num;
  }
  out->on = 1;
  return 0;
}

int plan_read_check_mesh(const char *condition, const HlPVal *v, int dflt, int *out, HlError *err) {
  *out = dflt;
  if (!v) return 0;
  if (v->kind != HL_PV_BOOL) return hl_error(err, HL_ERR_INPUT, "condition '%s': check.mesh must be true or false", condition);
  *out = v->boolean != 0;
  return 0;
}
