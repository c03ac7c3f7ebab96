/* plan_settings.c: the run settings `check` and the tracking executor both validate (mesh,
 * window, surrogate.samples, check.mesh), one rule each, so check refuses what a run would. */
#include <math.h>
#include <string.h>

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

int plan_read_check_mesh(const char *condition, const HlPVal *v, int dflt, int *out, HlError *err) {
  *out = dflt;
  if (!v) return 0;
  if (v->kind != HL_PV_BOOL) return hl_error(err, HL_ERR_INPUT, "condition '%s': check.mesh must be true or false", condition);
  *out = v->boolean != 0;
  return 0;
}
