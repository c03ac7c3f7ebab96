/* path_motion.c: a model's muscle paths along a motion — lengths and moment arms frame by frame,
 * and surrogates fitted over ranges widened to the motion, through a cache file. */
#include "hypoload/path.h"

#include <math.h>
#include <string.h>

#include "hypoload/arena.h"

void path_fit_ranges(const OsimModel *m, const PathMotion *mot, int nc, const int *coords,
                     double *lo, double *hi) {
  for (int j = 0; j < nc; j++) {
    const OsimCoordinate *c = &m->coords[coords[j]];
    double margin = c->motion == OSIM_MOTION_TRANSLATIONAL ? 0.02 : 10.0 * M_PI / 180.0;
    lo[j] = c->range[0], hi[j] = c->range[1];
    const double *x = mot ? mot->q[coords[j]] : NULL;
    for (size_t r = 0; x && r < mot->n_frames; r++) {
      if (x[r] - margin < lo[j]) lo[j] = x[r] - margin;
      if (x[r] + margin > hi[j]) hi[j] = x[r] + margin;
    }
  }
}

int path_fit_cached(const PathSet *ps, PathKinematicsFn fk, void *ctx, const double *q_default,
                    const PathFitSpec *spec, const char *cache, PathSurrogate *out,
                    PathFitCacheInfo *info, HlError *err) {
  const OsimModel *m = path_set_model(ps);
  PathFitCacheInfo none;
  if (!info) info = &none;
  memset(info, 0, sizeof *info);
  uint64_t key = 0;
  int loaded = PATH_CACHE_MISS;
  if (cache) {
    int rc = path_fit_key(m, spec, q_default, &key, err);
    if (rc != 0) return rc;
    loaded = path_surrogates_load(cache, key, m, m->nmuscles, out, &info->load_error);
  }
  if (loaded == 0) {
    info->from_cache = 1;
    return HL_OK;
  }
  int rc = path_fit_model(ps, fk, ctx, q_default, spec, m->nmuscles, NULL, NULL, out, err);
  if (rc != 0) return rc;
  if (cache) path_surrogates_save(cache, key, m, m->nmuscles, out, &info->save_error);
  return HL_OK;
}

int path_eval_motion(const PathSet *ps, PathKinematicsFn fk, void *ctx, const PathMotion *mot,
                     int nc, const int *coords, int path_forces, double *lengths, double *arms,
                     HlError *err) {
  const OsimModel *m = path_set_model(ps);
  const size_t nm = (size_t)m->nmuscles;
  double *q = hl_malloc(sizeof(double) * (size_t)(m->ncoords ? m->ncoords : 1));
  double *work = hl_malloc(sizeof(double) * path_force_work(ps)); /* >= path_eval_work */
  int rc = HL_OK;
  if (!q || !work) rc = hl_error(err, HL_ERR_NOMEM, "out of memory");
  HlError fe = {0};
  for (size_t r = 0; rc == HL_OK && r < mot->n_frames; r++) {
    for (int c = 0; c < m->ncoords; c++) q[c] = mot->q[c] ? mot->q[c][r] : m->coords[c].default_value;
    path_apply_couplers(m, q);
    double *l = lengths + r * nm, *a = nc ? arms + r * nm * (size_t)nc : NULL;
    rc = path_forces && nc ? path_eval_forces(ps, fk, ctx, q, nc, coords, l, a, work, &fe)
                           : path_eval_all(ps, fk, ctx, q, nc, coords, l, a, NULL, NULL, work, &fe);
    if (rc != 0) hl_error(err, rc, "%s (time %g s in %s)", fe.msg, mot->time[r], mot->name);
  }
  hl_free(q), hl_free(work);
  return rc;
}
