/* scale_place.c: marker placement, the ScaleTool's MarkerPlacer: the static pose by inverse
 * kinematics, then the markers that are not fixed moved onto the measured ones (see scale.h). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hypoload/path.h"
#include "hypoload/scale.h"

void scale_placement_clear(ScalePlacement *p) {
  if (!p) return;
  hl_free(p->q);
  memset(p, 0, sizeof *p);
}

/* The trial's three columns of a marker, or -1 in col[0] when it lacks them. */
static void marker_cols(const DataTable *t, const char *name, long col[3]) {
  char buf[300];
  for (int k = 0; k < 3; k++) {
    snprintf(buf, sizeof buf, "%s_%c", name, "xyz"[k]);
    col[k] = data_table_find(t, buf);
    if (col[k] < 0) {
      col[0] = -1;
      return;
    }
  }
}

/* Mean of rows [first, last] of the marker's columns: rows with a gap left out (skip_gaps), or
 * NaN as soon as one row has a gap (!skip_gaps, as OpenSim's averageRow); NaN without a row. */
static void mean_pos(const DataTable *t, const long col[3], size_t first, size_t last, int skip_gaps, double out[3]) {
  double s[3] = {0, 0, 0};
  int n = 0;
  for (size_t i = first; i <= last; i++) {
    double v[3];
    for (int k = 0; k < 3; k++) v[k] = data_table_col(t, (size_t)col[k])[i];
    if (isnan(v[0] + v[1] + v[2])) {
      if (skip_gaps) continue;
      n = 0;
      break;
    }
    for (int k = 0; k < 3; k++) s[k] += v[k];
    n++;
  }
  for (int k = 0; k < 3; k++) out[k] = n > 0 ? s[k] / n : NAN;
}

int scale_place_markers(OsimModel *m, const OsimScaleSetup *su, const DataTable *trc,
                        const char *mot_path, ScalePlacement *out, HlError *err) {
  memset(out, 0, sizeof *out);
  if (!trc || trc->nrows == 0)
    return hl_error(err, HL_ERR_INPUT, "%s: marker placement needs a static trial (the MarkerPlacer's marker_file)", su->file);
  Arena a;
  arena_init(&a);
  ModelTree *tree = NULL;
  IkSolver *ik = NULL;
  PathModelFk *fk = NULL;
  PathFrame *frames = NULL;
  double *target = NULL;
  IkTasks tasks = {0};
  const char **skipped = NULL;
  /* no IKTaskSet: every model marker of the trial, weight 1 (as IK without a setup) */
  int st = su->ntasks ? ik_tasks_from_osim(m, su->file, su->tasks, su->ntasks, &a, &tasks, &skipped, &out->nskipped, err)
         : ik_tasks_every_marker(m, trc, &a, &tasks);
  if (st == HL_ERR_NOMEM && !su->ntasks) st = hl_error(err, st, "out of memory");
  if (st == HL_OK && !su->ntasks && tasks.nmarkers == 0)
    st = hl_error(err, HL_ERR_INPUT, "%s: marker placement: no marker of the model '%s' is in the static trial %s", su->file,
                  m->file, trc->path);
  if (st != HL_OK) goto done;
  for (int i = 0; i < tasks.ncoords; i++) out->nfrom_file += tasks.coords[i].kind == IK_VALUE_FROM_FILE;
  if ((st = model_tree_new(m, &tree, err)) != HL_OK || (st = ik_new(tree, &tasks, &ik, err)) != HL_OK) goto done;
  out->ncoords = m->ncoords;
  out->q = hl_malloc(sizeof(double) * (size_t)(m->ncoords ? m->ncoords : 1));
  int nm = ik_nmarkers(ik);
  target = hl_malloc(sizeof(double) * 3 * (size_t)(nm ? nm : 1));
  frames = hl_malloc(sizeof *frames * (size_t)m->nbodies);
  if (!out->q || !target || !frames) {
    st = hl_error(err, HL_ERR_NOMEM, "out of memory");
    goto done;
  }
  /* the time range clamped to the trial; the IK targets: rows within it (OpenSim's averageRow) */
  size_t n = trc->nrows;
  double t0 = fmax(su->placer_time_range[0], trc->time[0]), t1 = fmin(su->placer_time_range[1], trc->time[n - 1]);
  size_t r0 = 0, r1;
  while (r0 < n && trc->time[r0] < t0) r0++;
  r1 = r0;
  while (r1 < n && trc->time[r1] <= t1) r1++;
  if (r1 == r0) {
    st = hl_error(err, HL_ERR_INPUT, "%s: no frame of the static trial %s within the MarkerPlacer's time range %g to %g s",
                  su->file, trc->path, su->placer_time_range[0], su->placer_time_range[1]);
    goto done;
  }
  out->time = t0;
  for (int i = 0; i < nm; i++) {
    long col[3];
    marker_cols(trc, ik_marker_name(ik, i), col);
    if (col[0] < 0) target[3 * i] = target[3 * i + 1] = target[3 * i + 2] = NAN; /* drops out of the problem */
    else mean_pos(trc, col, r0, r1 - 1, 0, target + 3 * i);
  }
  ik_default_pose(ik, out->q);
  if ((st = ik_solve_frame(ik, target, NULL, out->q, 0, &out->info, err)) != HL_OK) goto done;
  for (int k = 0; k < m->nmarkers && out->info.max_marker >= 0 && !out->max_marker; k++)
    if (strcmp(m->markers[k].name, ik_marker_name(ik, out->info.max_marker)) == 0) out->max_marker = m->markers[k].name;
  if (mot_path) {
    IkResult res = {.nframes = 1, .ncoords = m->ncoords, .time = &out->time, .q = out->q, .info = &out->info};
    if ((st = ik_write_mot(ik, &res, mot_path, err)) != HL_OK) goto done;
  }
  /* move the markers that are not fixed onto the averaged measured ones (OpenSim's
   * moveModelMarkersToPose over findFrameRange) */
  int first = 0, last = (int)n - 1;
  for (int i = (int)n - 1; i >= 0; i--)
    if (trc->time[i] <= su->placer_time_range[0]) {
      first = i;
      break;
    }
  for (int i = first; i < (int)n; i++)
    if (trc->time[i] >= su->placer_time_range[1]) {
      last = i;
      break;
    }
  if ((st = path_model_fk_new(m, &fk, err)) != HL_OK) goto done;
  if ((st = path_model_fk(fk, out->q, frames)) != HL_OK) {
    st = hl_error(err, st, "%s: kinematics of the static pose failed", m->file);
    goto done;
  }
  for (int k = 0; k < m->nmarkers; k++) {
    OsimMarker *mk = &m->markers[k];
    long col[3];
    if (mk->fixed) continue;
    marker_cols(trc, mk->name, col);
    if (col[0] < 0) continue;
    if (su->max_marker_movement > 0)
      for (int c = 0; c < 3; c++) {
        double lo = INFINITY, hi = -INFINITY;
        for (int i = first; i <= last; i++) {
          double v = data_table_col(trc, (size_t)col[c])[i];
          if (!isnan(v)) lo = fmin(lo, v), hi = fmax(hi, v);
        }
        if (hi - lo > su->max_marker_movement) {
          st = hl_error(err, HL_ERR_INPUT, "%s: marker '%s' moves %g m in the static trial %s between %g and %g s (max_marker_movement %g m)",
                        su->file, mk->name, hi - lo, trc->path, trc->time[first], trc->time[last], su->max_marker_movement);
          goto done;
        }
      }
    double g[3], loc[3], d[3];
    mean_pos(trc, col, (size_t)first, (size_t)last, 1, g);
    if (isnan(g[0])) continue;
    const PathFrame *f = &frames[mk->body];
    for (int i = 0; i < 3; i++) d[i] = g[i] - f->p[i];
    for (int i = 0; i < 3; i++) loc[i] = f->R[i] * d[0] + f->R[3 + i] * d[1] + f->R[6 + i] * d[2];
    double mv = sqrt((loc[0] - mk->location[0]) * (loc[0] - mk->location[0]) + (loc[1] - mk->location[1]) * (loc[1] - mk->location[1]) +
                     (loc[2] - mk->location[2]) * (loc[2] - mk->location[2]));
    if (mv > out->max_move) out->max_move = mv, out->max_move_marker = mk->name;
    memcpy(mk->location, loc, sizeof loc);
    out->nmoved++;
  }
done:
  path_model_fk_free(fk);
  ik_free(ik);
  model_tree_free(tree);
  hl_free(frames);
  hl_free(target);
  arena_free(&a);
  if (st != HL_OK) scale_placement_clear(out);
  return st;
}
