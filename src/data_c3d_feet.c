/* data_c3d_feet.c: the load on each foot from a C3D file's plates, each plate contact given to the
 * foot whose markers are nearest its centre of pressure (c3d.h, docs/DATA.md "Feet"). */
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

#include "data_impl.h"
#include "hypoload/c3d.h"

int data_c3d_foot_marker(const char *label) {
  const char *colon = strrchr(label, ':');
  if (colon) label = colon + 1;
  char s[64];
  size_t n = 0;
  for (; label[n] && n + 1 < sizeof s; n++) s[n] = (char)tolower((unsigned char)label[n]);
  s[n] = 0;
  if (label[n] || n < 3) return -1;
  int side = -1;
  const char *rest = s;
  if (!strncmp(s, "right", 5)) side = 0, rest = s + 5;
  else if (!strncmp(s, "left", 4)) side = 1, rest = s + 4;
  else if (n > 2 && s[n - 2] == '_' && (s[n - 1] == 'r' || s[n - 1] == 'l')) side = s[n - 1] == 'l', s[n - 2] = 0;
  else if (n > 6 && !strcmp(s + n - 6, "_right")) side = 0, s[n - 6] = 0;
  else if (n > 5 && !strcmp(s + n - 5, "_left")) side = 1, s[n - 5] = 0;
  else if (s[0] == 'r' || s[0] == 'l') side = s[0] == 'l', rest = s + 1;
  if (side < 0) return -1;
  while (*rest == '_' || *rest == '.' || *rest == '-' || *rest == ' ') rest++;
  static const char *const part[] = {"hee", "toe", "ank", "mal", "mt", "met", "fm", "cal", "fcc", "foot"};
  for (size_t k = 0; k < sizeof part / sizeof *part; k++)
    if (!strncmp(rest, part[k], strlen(part[k]))) return side;
  return -1;
}

/* Mean horizontal position (x, z of the y-up output frame) of the foot markers of one side over
 * [a, b]; 0 when no marker of that side is seen in the period. */
static int foot_position(const DataTable *mk, const int *side_of, int side, double a, double b, double out[2]) {
  double sx = 0, sz = 0;
  size_t k = 0;
  for (size_t m = 0; m + 2 < mk->ncols; m += 3) {
    if (side_of[m / 3] != side) continue;
    const double *x = data_table_col(mk, m), *z = data_table_col(mk, m + 2);
    for (size_t r = 0; r < mk->nrows; r++) {
      if (mk->time[r] < a || mk->time[r] > b || isnan(x[r]) || isnan(z[r])) continue;
      sx += x[r], sz += z[r], k++;
    }
  }
  if (!k) return 0;
  out[0] = sx / (double)k, out[1] = sz / (double)k;
  return 1;
}

/* Plate i's contact periods by the stance rule, as [start, end] pairs (a contact under way at
 * the first or last sample starts or ends there). */
static size_t plate_periods(const DataTable *F, size_t i, const DataEventOptions *o, Arena *a, double **per) {
  DataEvents ev;
  *per = NULL;
  if (data_events_detect(F->time, data_table_col(F, 9 * i + 1), F->nrows, o, a, &ev)) return (size_t)-1;
  double t0 = F->time[0], t1 = F->time[F->nrows - 1];
  double *p = arena_alloc(a, 2 * (ev.ntd + ev.nto + 2) * sizeof *p);
  if (!p) return (size_t)-1;
  size_t n = 0, j = 0;
  if (ev.nto && (!ev.ntd || ev.to[0] < ev.td[0])) p[2 * n] = t0, p[2 * n + 1] = ev.to[j++], n++;
  for (size_t k = 0; k < ev.ntd; k++) {
    while (j < ev.nto && ev.to[j] <= ev.td[k]) j++;
    p[2 * n] = ev.td[k];
    p[2 * n + 1] = j < ev.nto ? ev.to[j++] : t1;
    n++;
  }
  *per = p;
  return n;
}

int data_c3d_check_vertical(const C3dData *d, HlError *err) {
  /* the plates must lie in OpenSim's floor: their normal along y in the output frame */
  for (size_t i = 0; i < d->nplates; i++) {
    const double *c = d->plates[i].corners;
    double ex[3], ey[3], nz[3], up[3];
    for (int k = 0; k < 3; k++) ex[k] = c[k] - c[3 + k] + c[9 + k] - c[6 + k], ey[k] = c[k] - c[9 + k] + c[3 + k] - c[6 + k];
    nz[0] = ex[1] * ey[2] - ex[2] * ey[1], nz[1] = ex[2] * ey[0] - ex[0] * ey[2], nz[2] = ex[0] * ey[1] - ex[1] * ey[0];
    double nn = sqrt(nz[0] * nz[0] + nz[1] * nz[1] + nz[2] * nz[2]);
    for (int k = 0; k < 3; k++) up[k] = (d->rot[3 * k] * nz[0] + d->rot[3 * k + 1] * nz[1] + d->rot[3 * k + 2] * nz[2]) / (nn > 0 ? nn : 1);
    if (!(fabs(up[1]) > 0.99))
      return data_fail(err, HL_ERR_INPUT, d->path, 0, 0,
                       "force plate %zu's normal is (%.3g, %.3g, %.3g) in the output frame, not along y (OpenSim's "
                       "vertical): give the lab-to-OpenSim rotation (x-90 for a lab whose z is up)", i + 1, up[0], up[1], up[2]);
  }
  return HL_OK;
}

int data_c3d_feet(const C3dData *d, const DataEventOptions *evo, DataTable **out, C3dFeetInfo *info, HlError *err) {
  *out = NULL;
  C3dFeetInfo in;
  memset(&in, 0, sizeof in);
  if (info) *info = in;
  const DataTable *F = d->forces, *mk = d->markers;
  if (!F || !d->nplates || !F->nrows)
    return data_fail(err, HL_ERR_INPUT, d->path, 0, 0, "no force platforms to give to the feet");
  size_t nmk = mk ? mk->ncols / 3 : 0;
  Arena a;
  arena_init(&a);
  int *side_of = arena_calloc(&a, nmk + 1, sizeof *side_of);
  if (!side_of) goto oom;
  for (size_t m = 0; m < nmk; m++) {
    const char *nm = mk->names[3 * m];
    size_t l = strlen(nm);
    char label[64];
    snprintf(label, sizeof label, "%.*s", (int)(l > 2 ? l - 2 : l), nm); /* "<label>_x" */
    side_of[m] = d->npoints ? data_c3d_foot_marker(label) : -1;
    if (side_of[m] >= 0) in.nmarkers[side_of[m]]++;
  }
  int st = data_c3d_check_vertical(d, err);
  if (st || (!in.nmarkers[0] && !in.nmarkers[1])) {
    arena_free(&a);
    if (info) *info = in;
    if (st) return st;
    return data_fail(err, HL_ERR_INPUT, d->path, 0, 0,
                     "no foot markers (heel, toe, ankle... named with a side, e.g. RHEE, LTOE) to tell which foot "
                     "is on which plate");
  }
  DataEventOptions dflt;
  if (!evo) data_event_defaults(&dflt), evo = &dflt;
  static const char *const cols[9] = {"ground_force_vx", "ground_force_vy", "ground_force_vz",
                                      "ground_force_px", "ground_force_py", "ground_force_pz",
                                      "ground_torque_x", "ground_torque_y", "ground_torque_z"};
  static const char *const cu[9] = {"N", "N", "N", "m", "m", "m", "N*m", "N*m", "N*m"};
  const char *names[18], *units[18];
  char left[9][24];
  for (int k = 0; k < 9; k++) {
    snprintf(left[k], sizeof left[k], "1_%s", cols[k]);
    names[k] = cols[k], names[9 + k] = left[k], units[k] = units[9 + k] = cu[k];
  }
  size_t nr = F->nrows;
  DataTable *T = data_table_new(nr, 18, names, units);
  /* per foot and row: F (3), M about the origin (3), sum Fy * Py (1) */
  double *acc = arena_calloc(&a, 2 * 7 * nr, sizeof *acc);
  if (!T || !acc) {
    data_table_free(T);
    goto oom;
  }
  T->title = "ground reactions on each foot from a C3D file's force plates";
  memcpy(T->time, F->time, nr * sizeof *T->time);
  for (size_t i = 0; i < d->nplates; i++) {
    double *per;
    size_t np = plate_periods(F, i, evo, &a, &per);
    if (np == (size_t)-1) {
      data_table_free(T);
      goto oom;
    }
    const double *f[9];
    for (int k = 0; k < 9; k++) f[k] = data_table_col(F, 9 * i + (size_t)k);
    for (size_t q = 0; q < np; q++) {
      double t0 = per[2 * q], t1 = per[2 * q + 1], cop[2] = {0, 0}, hold[3] = {0, 0, 0};
      size_t nc = 0;
      for (size_t r = 0; r < nr; r++)
        if (F->time[r] >= t0 && F->time[r] <= t1 && !isnan(f[3][r]))
          cop[0] += f[3][r], cop[1] += f[5][r], hold[1] += f[4][r], nc++;
      if (!nc) continue; /* never above the threshold: no centre of pressure to place it */
      cop[0] /= (double)nc, cop[1] /= (double)nc;
      hold[0] = cop[0], hold[1] /= (double)nc, hold[2] = cop[1];
      double pr[2], pl[2];
      int hr = foot_position(mk, side_of, 0, t0, t1, pr), hlf = foot_position(mk, side_of, 1, t0, t1, pl);
      if (!hr && !hlf) continue; /* no foot seen during this contact */
      double dr = hr ? hypot(pr[0] - cop[0], pr[1] - cop[1]) : INFINITY;
      double dl = hlf ? hypot(pl[0] - cop[0], pl[1] - cop[1]) : INFINITY;
      int side = dl < dr;
      in.ncontacts++;
      in.nassigned[side]++;
      double *A = acc + (size_t)side * 7 * nr;
      for (size_t r = 0; r < nr; r++) {
        if (F->time[r] < t0 || F->time[r] > t1) continue;
        double Fv[3] = {f[0][r], f[1][r], f[2][r]};
        const double *P = hold; /* below the threshold: the period's mean centre of pressure */
        double Pr[3] = {f[3][r], f[4][r], f[5][r]};
        if (!isnan(Pr[0])) P = Pr;
        double Tv[3] = {f[6][r], f[7][r], f[8][r]};
        A[r] += Fv[0], A[nr + r] += Fv[1], A[2 * nr + r] += Fv[2];
        A[3 * nr + r] += P[1] * Fv[2] - P[2] * Fv[1] + Tv[0];
        A[4 * nr + r] += P[2] * Fv[0] - P[0] * Fv[2] + Tv[1];
        A[5 * nr + r] += P[0] * Fv[1] - P[1] * Fv[0] + Tv[2];
        A[6 * nr + r] += Fv[1] * P[1];
      }
    }
  }
  for (int side = 0; side < 2; side++) {
    const double *A = acc + (size_t)side * 7 * nr;
    double *o[9];
    for (int k = 0; k < 9; k++) o[k] = data_table_col(T, 9 * (size_t)side + (size_t)k);
    for (size_t r = 0; r < nr; r++) {
      double Fx = A[r], Fy = A[nr + r], Fz = A[2 * nr + r], Mx = A[3 * nr + r], My = A[4 * nr + r], Mz = A[5 * nr + r];
      o[0][r] = Fx, o[1][r] = Fy, o[2][r] = Fz;
      if (fabs(Fy) < d->threshold || !(fabs(Fy) > 0)) continue; /* CoP and free moment 0 */
      double h = A[6 * nr + r] / Fy, px = (Mz + h * Fx) / Fy, pz = (h * Fz - Mx) / Fy;
      o[3][r] = px, o[4][r] = h, o[5][r] = pz;
      o[7][r] = My - (pz * Fx - px * Fz);
    }
  }
  arena_free(&a);
  if (info) *info = in;
  *out = T;
  return HL_OK;
oom:
  arena_free(&a);
  return data_fail(err, HL_ERR_NOMEM, d->path, 0, 0, "out of memory");
}
