/* data_c3d_plate.c: force-platform loads (C3D plate types 1 to 4) and the lab-to-output axis
 * rotation of the C3D reader. */
#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "hypoload/c3d.h"

static void unit(double v[3]) {
  double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (n > 0) v[0] /= n, v[1] /= n, v[2] /= n;
}
static void cross(const double a[3], const double b[3], double c[3]) {
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

/* The plate frame from its corners: x from corner 2 to 1 (and 3 to 4), y from corner 4 to 1 (and
 * 3 to 2), z = x cross y (into the plate for the usual corner order), made orthonormal; the
 * centre of the working surface is the corners' mean. */
static void plate_frame(const double *c, double o[3], double ex[3], double ey[3], double ez[3]) {
  for (int k = 0; k < 3; k++) {
    o[k] = (c[k] + c[3 + k] + c[6 + k] + c[9 + k]) / 4;
    ex[k] = (c[k] - c[3 + k]) + (c[9 + k] - c[6 + k]);
    ey[k] = (c[k] - c[9 + k]) + (c[3 + k] - c[6 + k]);
  }
  unit(ex);
  cross(ex, ey, ez);
  unit(ez);
  cross(ez, ex, ey);
}

/* In the plate frame: F and M the load of the plate's channels, about the transducer origin
 * (types 2, 4) or the sensor plane's centre (type 3); with the surface at height zs in that
 * frame, M = P x F + Tz e_z gives the centre of pressure P = ((zs Fx - My)/Fz, (Mx + zs Fy)/Fz,
 * zs) and the free moment Tz = Mz - (Px Fy - Py Fx). The channels are taken to carry the load on
 * the body (what the C3D files of Qualisys, BTS, Vicon and Kistler systems show: an upward
 * vertical force in the lab during stance), so the lab values are R F and Tz e_z, unnegated. */
void data_c3d_plate_wrench(const C3dPlate *p, const double *ch, double threshold, double out[9]) {
  double F[3] = {0, 0, 0}, M[3] = {0, 0, 0}, P[2] = {NAN, NAN}, Tz = 0, zs = 0, off[2] = {0, 0};
  int have_m = 1;
  switch (p->type) {
  case 1: /* Fx Fy Fz, centre of pressure X Y (plate frame, from the surface centre), Tz */
    F[0] = ch[0], F[1] = ch[1], F[2] = ch[2];
    have_m = 0;
    if (fabs(F[2]) >= threshold) P[0] = ch[3], P[1] = ch[4], Tz = ch[5];
    break;
  case 2:
  case 4: { /* Fx Fy Fz Mx My Mz; type 4 through its calibration matrix */
    double L[6];
    for (int i = 0; i < 6; i++) {
      L[i] = p->type == 2 ? ch[i] : 0;
      if (p->type == 4)
        for (int j = 0; j < 6; j++) L[i] += p->cal[i + 6 * j] * ch[j];
    }
    for (int k = 0; k < 3; k++) F[k] = L[k], M[k] = L[3 + k];
    zs = p->origin[2];
    off[0] = -p->origin[0], off[1] = -p->origin[1]; /* the transducer origin from the centre */
    break;
  }
  case 3: { /* Kistler: fx12 fx34 fy14 fy23 fz1 fz2 fz3 fz4, sensors at (+-a, +-b) */
    double a = p->origin[0], b = p->origin[1];
    F[0] = ch[0] + ch[1];
    F[1] = ch[2] + ch[3];
    F[2] = ch[4] + ch[5] + ch[6] + ch[7];
    M[0] = b * (ch[4] + ch[5] - ch[6] - ch[7]);
    M[1] = a * (-ch[4] + ch[5] + ch[6] - ch[7]);
    M[2] = b * (-ch[0] + ch[1]) + a * (ch[2] - ch[3]);
    zs = p->origin[2];
    break;
  }
  default: break;
  }
  if (have_m && fabs(F[2]) >= threshold && F[2] != 0) {
    double px = (zs * F[0] - M[1]) / F[2], py = (M[0] + zs * F[1]) / F[2];
    Tz = M[2] - (px * F[1] - py * F[0]);
    P[0] = px + off[0], P[1] = py + off[1];
  }
  double c[3], ex[3], ey[3], ez[3];
  plate_frame(p->corners, c, ex, ey, ez);
  for (int k = 0; k < 3; k++) {
    out[k] = F[0] * ex[k] + F[1] * ey[k] + F[2] * ez[k];
    out[3 + k] = c[k] + P[0] * ex[k] + P[1] * ey[k];
    out[6 + k] = Tz * ez[k];
  }
}

static void matmul(const double A[9], const double B[9], double C[9]) {
  double T[9];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) T[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
  memcpy(C, T, sizeof T);
}

int data_c3d_rotation(const char *spec, double R[9], HlError *err) {
  static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  memcpy(R, I, sizeof I);
  if (!spec || !*spec || strcmp(spec, "none") == 0) return 0;
  const char *s = spec;
  while (*s) {
    while (*s == ',' || *s == ' ') s++;
    if (!*s) break;
    int ax = tolower((unsigned char)*s) - 'x';
    char *end;
    double deg = ax >= 0 && ax <= 2 ? strtod(s + 1, &end) : 0;
    if (ax < 0 || ax > 2 || end == s + 1 || !isfinite(deg) || (*end && *end != ',' && *end != ' '))
      return hl_error(err, HL_ERR_INPUT,
                      "rotation '%s': expected axis rotations such as x-90 or x-90,y180 (axis x, y or z, "
                      "angle in degrees)", spec);
    double a = deg * M_PI / 180, co = cos(a), si = sin(a), Q[9];
    /* exact quarter turns */
    if (fabs(co) < 1e-15) co = 0;
    if (fabs(si) < 1e-15) si = 0;
    if (fabs(fabs(co) - 1) < 1e-15) co = co > 0 ? 1 : -1;
    if (fabs(fabs(si) - 1) < 1e-15) si = si > 0 ? 1 : -1;
    int i = (ax + 1) % 3, j = (ax + 2) % 3;
    memcpy(Q, I, sizeof I);
    Q[3 * i + i] = co, Q[3 * i + j] = -si, Q[3 * j + i] = si, Q[3 * j + j] = co;
    matmul(Q, R, R);
    s = end;
  }
  return 0;
}

int data_c3d_write_forces(const C3dData *d, const char *path, HlError *err) {
  const DataTable *F = d->forces;
  if (!F) return hl_error(err, HL_ERR_INPUT, "%s: the file has no force platforms to write", d->path);
  DataTable *t = data_table_new(F->nrows, F->ncols, F->names, F->units);
  if (!t) return hl_error(err, HL_ERR_NOMEM, "out of memory");
  t->title = "ground reaction forces from a C3D file";
  memcpy(t->time, F->time, F->nrows * sizeof *t->time);
  for (size_t k = 0; k < F->nrows * F->ncols; k++) t->data[k] = isnan(F->data[k]) ? 0.0 : F->data[k];
  int st = data_table_write(t, path, 0, err);
  data_table_free(t);
  return st;
}
