/* ik_trial.c: inverse kinematics of a whole marker table, frame after frame, and the .mot and
 * marker-error files OpenSim's IK tool writes (see ik.h). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hypoload/arena.h"
#include "hypoload/ik.h"

IkResult *ik_result_free(IkResult *r) {
  if (!r) return NULL;
  hl_free(r->time);
  hl_free(r->q);
  hl_free(r->info);
  hl_free(r);
  return NULL;
}

/* Column of <marker>_<axis> in a marker table, -1 when absent. */
static long marker_col(const DataTable *t, const char *name, char axis) {
  char buf[512];
  snprintf(buf, sizeof buf, "%s_%c", name, axis);
  return data_table_find(t, buf);
}

/* Linear interpolation of column c of t at time x (held constant outside the table). */
static double interp(const DataTable *t, size_t c, double x) {
  const double *v = data_table_col(t, c), *tm = t->time;
  size_t n = t->nrows;
  if (n == 0) return NAN;
  if (x <= tm[0]) return v[0];
  if (x >= tm[n - 1]) return v[n - 1];
  size_t lo = 0, hi = n - 1;
  while (hi - lo > 1) {
    size_t mid = (lo + hi) / 2;
    if (tm[mid] <= x) lo = mid;
    else hi = mid;
  }
  double a = (x - tm[lo]) / (tm[hi] - tm[lo]);
  return v[lo] + a * (v[hi] - v[lo]);
}

int ik_solve_table(IkSolver *s, const DataTable *tab, const DataTable *coords, double t0, double t1,
                   IkResult **out, HlError *err) {
  *out = NULL;
  const OsimModel *m = NULL;
  int nm = ik_nmarkers(s);
  int n = -1;
  long *col = hl_calloc(3 * (size_t)nm + 1, sizeof *col);
  if (!col) return hl_error(err, HL_ERR_NOMEM, "out of memory");
  for (int i = 0; i < nm; i++)
    for (int a = 0; a < 3; a++)
      if ((col[3 * i + a] = marker_col(tab, ik_marker_name(s, i), "xyz"[a])) < 0) {
        hl_free(col);
        return hl_error_at(err, HL_ERR_REF, (HlLoc){tab->path, 0, 0},
                           "marker '%s' of the IK tasks is not in the marker file (%zu markers there); "
                           "leave it out of the tasks (<apply>false</apply>) or add it to the file",
                           ik_marker_name(s, i), tab->ncols / 3);
      }
  size_t first = tab->nrows, nfr = 0;
  for (size_t r = 0; r < tab->nrows; r++) {
    double t = tab->time[r];
    if (t0 <= t1 && (t < t0 - 1e-9 || t > t1 + 1e-9)) continue;
    if (first == tab->nrows) first = r;
    nfr++;
  }
  if (!nfr) {
    hl_free(col);
    return hl_error_at(err, HL_ERR_INPUT, (HlLoc){tab->path, 0, 0},
                       "no frame in the time range %g to %g s (the file has %g to %g s)", t0, t1,
                       tab->nrows ? tab->time[0] : 0, tab->nrows ? tab->time[tab->nrows - 1] : 0);
  }
  IkResult *res = hl_calloc(1, sizeof *res);
  double *mk = hl_calloc(3 * (size_t)nm + 1, sizeof *mk);
  double *cref = NULL;
  long *ccol = NULL;
  int st = HL_ERR_NOMEM;
  if (!res || !mk) goto fail;
  m = ik_tree(s)->osim;
  n = m->ncoords;
  res->ncoords = n;
  res->nframes = nfr;
  res->time = hl_calloc(nfr, sizeof *res->time);
  res->q = hl_calloc(nfr * (size_t)n + 1, sizeof *res->q);
  res->info = hl_calloc(nfr, sizeof *res->info);
  if (!res->time || !res->q || !res->info) goto fail;
  if (coords) {
    cref = hl_calloc((size_t)n + 1, sizeof *cref);
    ccol = hl_calloc((size_t)n + 1, sizeof *ccol);
    if (!cref || !ccol) goto fail;
    for (int c = 0; c < n; c++) ccol[c] = data_table_find(coords, m->coords[c].name);
  }
  size_t k = 0;
  for (size_t r = first; k < nfr; r++) {
    double t = tab->time[r];
    if (t0 <= t1 && (t < t0 - 1e-9 || t > t1 + 1e-9)) continue;
    for (int j = 0; j < 3 * nm; j++) mk[j] = data_table_col(tab, (size_t)col[j])[r];
    if (coords)
      for (int c = 0; c < n; c++) cref[c] = ccol[c] >= 0 ? interp(coords, (size_t)ccol[c], t) : NAN;
    double *q = res->q + k * (size_t)n;
    if (k > 0) memcpy(q, q - n, (size_t)n * sizeof *q);
    if ((st = ik_solve_frame(s, mk, cref, q, k == 0, &res->info[k], err)) != 0) {
      hl_error_prefix(err, "%s: frame %zu (t = %g s): ", tab->path, r + 1, t);
      goto fail;
    }
    res->time[k] = t;
    if (res->info[k].status & IK_FRAME_UNDETERMINED) res->nundetermined++;
    if (res->info[k].status & IK_FRAME_NOT_CONVERGED) res->nunconverged++;
    k++;
  }
  hl_free(col), hl_free(mk), hl_free(cref), hl_free(ccol);
  *out = res;
  return HL_OK;
fail:
  if (st == HL_ERR_NOMEM) hl_error(err, HL_ERR_NOMEM, "out of memory");
  hl_free(col), hl_free(mk), hl_free(cref), hl_free(ccol);
  ik_result_free(res);
  return st;
}

static int io_fail(HlError *err, const char *path, const char *what) {
  return hl_error_at(err, HL_ERR_IO, (HlLoc){path, 0, 0}, "%s: %s", what, strerror(errno));
}

int ik_write_mot(const IkSolver *s, const IkResult *r, const char *path, HlError *err) {
  const OsimModel *m = ik_tree(s)->osim;
  FILE *f = fopen(path, "w");
  if (!f) return io_fail(err, path, "cannot create");
  fprintf(f, "Coordinates\nversion=1\nnRows=%zu\nnColumns=%d\ninDegrees=yes\n\n", r->nframes, r->ncoords + 1);
  fprintf(f, "Units are S.I. units (second, meters, Newtons, ...)\nAngles are in degrees.\n\nendheader\ntime");
  for (int c = 0; c < r->ncoords; c++) fprintf(f, "\t%s", m->coords[c].name);
  fputc('\n', f);
  for (size_t k = 0; k < r->nframes; k++) {
    fprintf(f, "%16.8f", r->time[k]);
    for (int c = 0; c < r->ncoords; c++) {
      double v = r->q[k * (size_t)r->ncoords + c];
      if (m->coords[c].motion == OSIM_MOTION_ROTATIONAL) v *= 180 / M_PI;
      fprintf(f, "\t%16.8f", v);
    }
    fputc('\n', f);
  }
  int bad = ferror(f);
  if (fclose(f) != 0 || bad) return io_fail(err, path, "write error");
  return HL_OK;
}

int ik_write_errors(const IkSolver *s, const IkResult *r, const char *path, HlError *err) {
  FILE *f = fopen(path, "w");
  if (!f) return io_fail(err, path, "cannot create");
  fprintf(f, "Model Marker Errors from IK\nversion=1\nnRows=%zu\nnColumns=7\ninDegrees=no\n", r->nframes);
  for (int i = 0; i < ik_nmarkers(s); i++) fprintf(f, "marker%d=%s\n", i + 1, ik_marker_name(s, i));
  fprintf(f, "endheader\ntime\ttotal_squared_error\tmarker_error_RMS\tmarker_error_max\t"
             "marker_error_max_index\tmarker_count\tstatus\n");
  for (size_t k = 0; k < r->nframes; k++) {
    const IkFrameInfo *in = &r->info[k];
    fprintf(f, "%.8f\t%.10g\t%.10g\t%.10g\t%d\t%d\t%d\n", r->time[k], in->sq_error, in->rms, in->max,
            in->max_marker + 1, in->nmarkers, in->status);
  }
  int bad = ferror(f);
  if (fclose(f) != 0 || bad) return io_fail(err, path, "write error");
  return HL_OK;
}
