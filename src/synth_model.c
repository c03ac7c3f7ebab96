/* synth_model.c: a model with some coordinates welded at fixed values (synth_model_freeze). */
#include "hypoload/synth_model.h"

#include <math.h>
#include <string.h>

void synth_frozen_free(SynthFrozen *f) {
  arena_free(&f->a);
  memset(f, 0, sizeof *f);
}

int synth_model_freeze(const OsimModel *m, const unsigned char *free, const double *q, SynthFrozen *f, HlError *err) {
  memset(f, 0, sizeof *f);
  arena_init(&f->a);
  f->full = m;
  int n = m->ncoords, nf = 0;
  f->reduced_of = arena_calloc(&f->a, (size_t)n + 1, sizeof(int));
  f->full_of = arena_calloc(&f->a, (size_t)n + 1, sizeof(int));
  f->q_held = arena_calloc(&f->a, (size_t)n + 1, sizeof(double));
  OsimModel *r = &f->model;
  *r = *m;
  memset(&r->arena, 0, sizeof r->arena);
  r->coords = arena_calloc(&f->a, (size_t)n + 1, sizeof *r->coords);
  r->joints = arena_calloc(&f->a, (size_t)m->njoints + 1, sizeof *r->joints);
  r->points = arena_calloc(&f->a, (size_t)m->npoints + 1, sizeof *r->points);
  r->couplers = arena_calloc(&f->a, (size_t)m->ncouplers + 1, sizeof *r->couplers);
  r->actuators = arena_calloc(&f->a, (size_t)m->nactuators + 1, sizeof *r->actuators);
  OsimFunction *cst = arena_calloc(&f->a, 6 * (size_t)m->njoints + 3 * (size_t)m->npoints + 1, sizeof *cst);
  if (!f->reduced_of || !f->full_of || !f->q_held || !r->coords || !r->joints || !r->points || !r->couplers || !r->actuators || !cst) {
    synth_frozen_free(f);
    return hl_error(err, HL_ERR_NOMEM, "synth: out of memory");
  }
  for (int c = 0; c < n; c++) {
    f->q_held[c] = q[c];
    f->reduced_of[c] = free[c] ? nf : -1;
    if (free[c]) f->full_of[nf] = c, r->coords[nf++] = m->coords[c];
  }
  if (!nf) {
    synth_frozen_free(f);
    return hl_error(err, HL_ERR_INPUT, "synth: every coordinate of %s would be held", m->file ? m->file : "the model");
  }
  r->ncoords = nf;
  int ncst = 0;
  for (int j = 0; j < m->njoints; j++) { /* held axes become constants; the rest renumbered */
    OsimJoint *J = &r->joints[j];
    *J = m->joints[j];
    J->first_coord = nf, J->ncoords = 0;
    for (int c = m->joints[j].first_coord; c < m->joints[j].first_coord + m->joints[j].ncoords; c++)
      if (f->reduced_of[c] >= 0) {
        if (!J->ncoords) J->first_coord = f->reduced_of[c];
        J->ncoords++;
      }
    for (int k = 0; k < 6; k++) {
      OsimTransformAxis *ax = &J->axes[k];
      if (ax->coord < 0) continue;
      if (f->reduced_of[ax->coord] >= 0) {
        ax->coord = f->reduced_of[ax->coord];
        continue;
      }
      OsimFunction *fc = &cst[ncst++];
      fc->kind = OSIM_FN_CONSTANT, fc->line = ax->fn ? ax->fn->line : 0;
      fc->value = ax->fn ? osim_function_eval(ax->fn, q[ax->coord], NULL, NULL) : 0;
      ax->fn = fc, ax->coord = -1;
    }
  }
  for (int p = 0; p < m->npoints; p++) {
    OsimPathPoint *pt = &r->points[p];
    *pt = m->points[p];
    if (pt->kind == OSIM_POINT_CONDITIONAL && pt->coord >= 0 && pt->coord < n) {
      if (f->reduced_of[pt->coord] >= 0) pt->coord = f->reduced_of[pt->coord];
      else if (q[pt->coord] >= pt->range[0] && q[pt->coord] <= pt->range[1]) pt->kind = OSIM_POINT_FIXED;
      else pt->coord = 0, pt->range[0] = INFINITY, pt->range[1] = -INFINITY; /* never active */
    }
    if (pt->kind == OSIM_POINT_MOVING)
      for (int a = 0; a < 3; a++) {
        if (!pt->moving_fn[a] || pt->moving_coord[a] < 0 || pt->moving_coord[a] >= n) continue;
        if (f->reduced_of[pt->moving_coord[a]] >= 0) {
          pt->moving_coord[a] = f->reduced_of[pt->moving_coord[a]];
          continue;
        }
        OsimFunction *fc = &cst[ncst++];
        fc->kind = OSIM_FN_CONSTANT, fc->line = pt->moving_fn[a]->line;
        fc->value = osim_function_eval(pt->moving_fn[a], q[pt->moving_coord[a]], NULL, NULL);
        pt->moving_fn[a] = fc, pt->moving_coord[a] = 0; /* a constant of any coordinate */
      }
  }
  r->ncouplers = 0;
  for (int k = 0; k < m->ncouplers; k++) {
    const OsimCoupler *cp = &m->couplers[k];
    int di = cp->dependent >= 0 ? f->reduced_of[cp->dependent] : -1, ii = cp->independent >= 0 ? f->reduced_of[cp->independent] : -1;
    if (di < 0 && ii < 0) continue;
    if (di < 0 || ii < 0) {
      const char *fname = m->coords[di < 0 ? cp->dependent : cp->independent].name;
      synth_frozen_free(f);
      return hl_error(err, HL_ERR_INPUT, "synth: coupler '%s' ties a held coordinate to a free one ('%s'): free or hold both", cp->name, fname);
    }
    r->couplers[r->ncouplers] = *cp;
    r->couplers[r->ncouplers].dependent = di, r->couplers[r->ncouplers].independent = ii;
    r->ncouplers++;
  }
  r->nactuators = 0;
  for (int k = 0; k < m->nactuators; k++)
    if (m->actuators[k].coord >= 0 && f->reduced_of[m->actuators[k].coord] >= 0) {
      r->actuators[r->nactuators] = m->actuators[k];
      r->actuators[r->nactuators++].coord = f->reduced_of[m->actuators[k].coord];
    }
  return 0;
}
