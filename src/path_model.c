/* path_model.c: body poses for path geometry from the multibody code (model.h), as a compiled
 * function of q — the PathKinematicsFn that path_eval_all and path_fit_model call. */
#include "hypoload/path.h"

#include <stdio.h>
#include <string.h>

#include "hypoload/arena.h"
#include "hypoload/model.h"

struct PathModelFk {
  ModelTree *tree;
  SxFunc *fn;   /* q (ncoords) -> poses (12 per body: R row-major, origin) */
  double *out;  /* 12 * nbodies */
  double *work;
};

int path_model_fk_new(const OsimModel *m, PathModelFk **out, HlError *err) {
  *out = NULL;
  PathModelFk *fk = hl_calloc(1, sizeof *fk);
  HlError me = {0};
  HlError se = {0};
  SxGraph *g = NULL;
  Arena a;
  arena_init(&a);
  int status = HL_ERR_INTERNAL;
  if (!fk) goto oom;
  if (model_tree_new(m, &fk->tree, &me) != 0) {
    status = hl_error(err, me.code, "%s", me.msg);
    goto done;
  }
  g = sx_graph_new();
  Sx *q = hl_malloc(sizeof(Sx) * (size_t)(m->ncoords ? m->ncoords : 1));
  Sx *y = hl_malloc(sizeof(Sx) * 12 * (size_t)m->nbodies);
  if (!g || !q || !y) {
    hl_free(q), hl_free(y);
    goto oom;
  }
  /* q is taken as given: the caller has applied the couplers (path_apply_couplers) */
  sx_sym_vec(g, "q", (uint32_t)m->ncoords, q);
  ModelKin kin;
  if (model_kin(fk->tree, g, q, NULL, NULL, &a, &kin, &me) != 0) {
    status = hl_error(err, me.code, "%s", me.msg);
    hl_free(q), hl_free(y);
    goto done;
  }
  for (int b = 0; b < m->nbodies; b++) {
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) y[12 * b + 3 * i + j] = kin.body[b].R.m[i][j];
    y[12 * b + 9] = kin.body[b].o.x, y[12 * b + 10] = kin.body[b].o.y, y[12 * b + 11] = kin.body[b].o.z;
  }
  SxVec vin = {"q", (uint32_t)m->ncoords, q}, vout = {"poses", 12 * (uint32_t)m->nbodies, y};
  fk->fn = sx_func_new("body_poses", 1, &vin, 1, &vout, &se);
  hl_free(q), hl_free(y);
  if (!fk->fn) {
    status = hl_error(err, se.code, "%s: body poses: %s", m->file, se.msg);
    goto done;
  }
  fk->out = hl_malloc(sizeof(double) * 12 * (size_t)m->nbodies);
  fk->work = hl_malloc(sizeof(double) * (sx_func_work(fk->fn) + 1));
  if (!fk->out || !fk->work) goto oom;
  status = 0;
  goto done;
oom:
  status = hl_error(err, HL_ERR_NOMEM, "%s: out of memory for body poses", m->file);
done:
  sx_graph_free(g);
  arena_free(&a);
  if (status != 0) path_model_fk_free(fk);
  else *out = fk;
  return status;
}

PathModelFk *path_model_fk_free(PathModelFk *fk) {
  if (fk) {
    sx_func_free(fk->fn);
    model_tree_free(fk->tree);
    hl_free(fk->out);
    hl_free(fk->work);
    hl_free(fk);
  }
  return NULL;
}

int path_model_fk(void *ctx, const double *q, PathFrame *frames) {
  PathModelFk *fk = ctx;
  const double *in[1] = {q};
  double *out[1] = {fk->out};
  sx_func_eval(fk->fn, in, out, fk->work);
  int nb = fk->tree->nbodies;
  for (int b = 0; b < nb; b++) {
    memcpy(frames[b].R, fk->out + 12 * b, sizeof frames[b].R);
    memcpy(frames[b].p, fk->out + 12 * b + 9, sizeof frames[b].p);
  }
  return 0;
}
