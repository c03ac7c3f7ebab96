/* test_c3d.c: the C3D reader on files made by a small C3D writer below (all three processor
 * types, integer and float data, gaps, analog gains and offsets, force plates of types 2, 3 and 4
 * with known loads), the .trc/.mot round trip, bad input, and optionally the ezc3d project's
 * public test files (HYPOLOAD_C3D_TESTFILES=<dir with Vicon.c3d, Qualisys.c3d ...>). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "hypoload/arena.h"
#include "hypoload/c3d.h"
#include "hypoload/lang.h"
#include "hypoload/trials.h"

int cli_table(int argc, char **argv); /* app/cmd_table.c, linked into every test */

/* ---- a minimal C3D writer -------------------------------------------------------------- */

typedef struct {
  unsigned char *b;
  size_t n, cap;
  int proc;
} Buf;

static void put(Buf *B, const void *p, size_t n) {
  if (B->n + n > B->cap) {
    B->cap = (B->n + n) * 2 + 1024;
    B->b = realloc(B->b, B->cap);
    assert_non_null(B->b);
  }
  memcpy(B->b + B->n, p, n);
  B->n += n;
}
static void put8(Buf *B, int v) {
  unsigned char c = (unsigned char)v;
  put(B, &c, 1);
}
static void put16(Buf *B, int v) {
  unsigned u = (unsigned)v & 0xffff;
  unsigned char c[2] = {(unsigned char)(u & 0xff), (unsigned char)(u >> 8)};
  if (B->proc == 86) c[0] = (unsigned char)(u >> 8), c[1] = (unsigned char)(u & 0xff);
  put(B, c, 2);
}
/* IEEE single, or DEC F-float: the bits of 4 v as IEEE, 16-bit words swapped */
static void putf(Buf *B, double v) {
  float f = (float)(B->proc == 85 ? 4 * v : v);
  uint32_t u;
  memcpy(&u, &f, 4);
  unsigned char c[4];
  if (B->proc == 84) c[0] = u & 0xff, c[1] = (u >> 8) & 0xff, c[2] = (u >> 16) & 0xff, c[3] = u >> 24;
  else if (B->proc == 86) c[0] = u >> 24, c[1] = (u >> 16) & 0xff, c[2] = (u >> 8) & 0xff, c[3] = u & 0xff;
  else c[0] = (u >> 16) & 0xff, c[1] = u >> 24, c[2] = u & 0xff, c[3] = (u >> 8) & 0xff;
  put(B, c, 4);
}
static void pad(Buf *B) {
  while (B->n % 512) put8(B, 0);
}

/* A parameter record: type -1 (strings of length dims[0]), 2 or 4, numbers in v or text in s. */
static void param(Buf *B, int gid, const char *name, int type, int ndim, const int *dims, const double *v,
                  const char *s, int locked) {
  int nl = (int)strlen(name);
  put8(B, locked ? -nl : nl);
  put8(B, gid);
  put(B, name, (size_t)nl);
  size_t count = 1;
  for (int k = 0; k < ndim; k++) count *= (size_t)dims[k];
  size_t size = 2 + (size_t)ndim + count * (size_t)(type < 0 ? 1 : type) + 1;
  put16(B, (int)(size + 2));
  put8(B, type);
  put8(B, ndim);
  for (int k = 0; k < ndim; k++) put8(B, dims[k]);
  for (size_t k = 0; k < count; k++) {
    if (type == -1) put8(B, s[k]);
    else if (type == 2) put16(B, (int)v[k]);
    else putf(B, v[k]);
  }
  put8(B, 0); /* no description */
}
static void group(Buf *B, int id, const char *name) {
  int nl = (int)strlen(name);
  put8(B, nl);
  put8(B, -id);
  put(B, name, (size_t)nl);
  put16(B, 3);
  put8(B, 0);
}
static void pnum(Buf *B, int gid, const char *name, int type, double v) { param(B, gid, name, type, 0, NULL, &v, NULL, 0); }
static void pvec(Buf *B, int gid, const char *name, int type, int n, const double *v) {
  int d[1] = {n};
  param(B, gid, name, type, 1, d, v, NULL, 0);
}
/* n strings padded to len */
static void pstr(Buf *B, int gid, const char *name, int len, int n, const char *const *s) {
  char *t = calloc((size_t)(len * n) + 1, 1);
  for (int i = 0; i < n; i++) {
    memset(t + i * len, ' ', (size_t)len);
    memcpy(t + i * len, s[i], strlen(s[i]));
  }
  int d[2] = {len, n};
  param(B, gid, name, -1, 2, d, NULL, t, 0);
  free(t);
}

enum { MAXP = 8, MAXA = 24, MAXF = 8, MAXPL = 3 };
typedef struct {
  int proc, isf;
  double scale;           /* POINT:SCALE magnitude */
  int npoints, nframes, spf, nanalog;
  double rate;
  const char *units;      /* POINT:UNITS */
  const char *labels[MAXP];
  double pts[MAXF][MAXP][3]; /* in POINT:UNITS */
  int gap[MAXF][MAXP];
  double an[MAXF * 10][MAXA]; /* physical analog values */
  double gen, ascale[MAXA], aoff[MAXA];
  const char *aunits[MAXA];
  int nplates, ptype[MAXPL], pchan[MAXPL][8];
  double corners[MAXPL][12], origin[MAXPL][3], cal[MAXPL][36];
  int first;
} Spec;

static Buf write_c3d(const Spec *S) {
  Buf B = {0};
  B.proc = S->proc;
  /* parameters first, to know their size */
  Buf P = {0};
  P.proc = S->proc;
  put8(&P, 1);
  put8(&P, 0x50);
  put8(&P, 0); /* block count, patched */
  put8(&P, S->proc);
  double sc = S->isf ? -S->scale : S->scale;
  group(&P, 1, "POINT");
  pnum(&P, 1, "USED", 2, S->npoints);
  pnum(&P, 1, "SCALE", 4, sc);
  pnum(&P, 1, "RATE", 4, S->rate);
  pnum(&P, 1, "FRAMES", 2, S->nframes);
  if (S->npoints) pstr(&P, 1, "LABELS", 8, S->npoints, S->labels);
  const char *u[1] = {S->units};
  if (S->units) pstr(&P, 1, "UNITS", 4, 1, u);
  group(&P, 2, "ANALOG");
  pnum(&P, 2, "USED", 2, S->nanalog);
  if (S->nanalog) {
    pnum(&P, 2, "GEN_SCALE", 4, S->gen);
    pvec(&P, 2, "SCALE", 4, S->nanalog, S->ascale);
    pvec(&P, 2, "OFFSET", 2, S->nanalog, S->aoff);
    pnum(&P, 2, "RATE", 4, S->rate * S->spf);
    char *al[MAXA];
    for (int c = 0; c < S->nanalog; c++) {
      al[c] = malloc(16);
      snprintf(al[c], 16, "ch%d", c + 1);
    }
    pstr(&P, 2, "LABELS", 6, S->nanalog, (const char *const *)al);
    for (int c = 0; c < S->nanalog; c++) free(al[c]);
    pstr(&P, 2, "UNITS", 4, S->nanalog, S->aunits);
  }
  group(&P, 3, "FORCE_PLATFORM");
  pnum(&P, 3, "USED", 2, S->nplates);
  if (S->nplates) {
    double ty[MAXPL], ch[MAXPL * 8], co[MAXPL * 12], orig[MAXPL * 3], cal[MAXPL * 36];
    for (int i = 0; i < S->nplates; i++) {
      ty[i] = S->ptype[i];
      for (int k = 0; k < 8; k++) ch[8 * i + k] = S->pchan[i][k];
      for (int k = 0; k < 12; k++) co[12 * i + k] = S->corners[i][k];
      for (int k = 0; k < 3; k++) orig[3 * i + k] = S->origin[i][k];
      for (int k = 0; k < 36; k++) cal[36 * i + k] = S->cal[i][k];
    }
    pvec(&P, 3, "TYPE", 2, S->nplates, ty);
    int d2[2] = {8, S->nplates}, d3[3] = {3, 4, S->nplates}, d23[2] = {3, S->nplates}, d6[3] = {6, 6, S->nplates};
    param(&P, 3, "CHANNEL", 2, 2, d2, ch, NULL, 0);
    param(&P, 3, "CORNERS", 4, 3, d3, co, NULL, 1); /* a locked parameter */
    param(&P, 3, "ORIGIN", 4, 2, d23, orig, NULL, 0);
    param(&P, 3, "CAL_MATRIX", 4, 3, d6, cal, NULL, 0);
  }
  group(&P, 4, "TRIAL");
  double f0[2] = {S->first, 0}, f1[2] = {S->first + S->nframes - 1, 0};
  pvec(&P, 4, "ACTUAL_START_FIELD", 2, 2, f0);
  pvec(&P, 4, "ACTUAL_END_FIELD", 2, 2, f1);
  put16(&P, 0); /* an end record */
  pad(&P);
  size_t pblocks = P.n / 512;
  P.b[2] = (unsigned char)pblocks;
  /* header */
  put8(&B, 2);
  put8(&B, 0x50);
  put16(&B, S->npoints);
  put16(&B, S->nanalog * S->spf);
  put16(&B, S->first);
  put16(&B, S->first + S->nframes - 1);
  put16(&B, 0);
  putf(&B, sc);
  put16(&B, (int)(2 + pblocks));
  put16(&B, S->spf);
  putf(&B, S->rate);
  pad(&B);
  put(&B, P.b, P.n);
  free(P.b);
  for (int f = 0; f < S->nframes; f++) {
    for (int m = 0; m < S->npoints; m++) {
      for (int k = 0; k < 3; k++) {
        double v = S->gap[f][m] ? 0 : S->pts[f][m][k];
        if (S->isf) putf(&B, v);
        else put16(&B, (int)lround(v / S->scale));
      }
      int w = S->gap[f][m] ? -1 : 0x0102; /* camera byte, residual byte */
      if (S->isf) putf(&B, w);
      else put16(&B, w);
    }
    for (int s = 0; s < S->spf; s++)
      for (int c = 0; c < S->nanalog; c++) {
        double raw = S->an[f * S->spf + s][c] / (S->gen * S->ascale[c]) + S->aoff[c];
        if (S->isf) putf(&B, raw);
        else put16(&B, (int)lround(raw));
      }
  }
  pad(&B);
  return B;
}

static C3dData *parse_ok(const Buf *B, const C3dOptions *o) {
  C3dData *d = NULL;
  HlError err = {0};
  if (data_c3d_parse("mem.c3d", B->b, B->n, o, &d, &err)) fail_msg("%s", err.msg);
  return d;
}

/* Points of a small walk: marker m at frame f, mm */
static void marker_spec(Spec *S, int proc, int isf) {
  memset(S, 0, sizeof *S);
  S->proc = proc, S->isf = isf, S->scale = 0.1, S->npoints = 3, S->nframes = 5, S->rate = 100;
  S->units = "mm", S->first = 11;
  S->labels[0] = "LASI", S->labels[1] = "RASI", S->labels[2] = "LASI"; /* repeated on purpose */
  for (int f = 0; f < 5; f++)
    for (int m = 0; m < 3; m++)
      for (int k = 0; k < 3; k++) S->pts[f][m][k] = 100.0 * (m + 1) + 10.0 * k + 1.5 * f - (k == 1 ? 400 : 0);
  S->gap[2][1] = 1;
}

static void test_c3d_markers_every_processor(void **state) {
  (void)state;
  static const int procs[3] = {84, 85, 86};
  for (int p = 0; p < 3; p++)
    for (int isf = 0; isf < 2; isf++) {
      Spec S;
      marker_spec(&S, procs[p], isf);
      Buf B = write_c3d(&S);
      C3dData *d = parse_ok(&B, NULL);
      assert_int_equal(d->processor, procs[p]);
      assert_int_equal(d->is_float, isf);
      assert_int_equal(d->npoints, 3);
      assert_int_equal(d->nframes, 5);
      assert_int_equal(d->first_frame, 11);
      assert_true(fabs(d->point_rate - 100) < 1e-12);
      const DataTable *m = d->markers;
      assert_int_equal(m->ncols, 9);
      assert_string_equal(m->names[0], "LASI_x");
      assert_string_equal(m->names[3], "RASI_x");
      assert_string_equal(m->names[8], "LASI_2_z");
      assert_true(fabs(m->time[0] - 0.10) < 1e-12 && fabs(m->time[4] - 0.14) < 1e-12);
      assert_int_equal(m->ngaps, 1);
      for (int f = 0; f < 5; f++)
        for (int mk = 0; mk < 3; mk++)
          for (int k = 0; k < 3; k++) {
            double v = data_table_col(m, (size_t)(3 * mk + k))[f];
            if (f == 2 && mk == 1) assert_true(isnan(v));
            else if (fabs(v - S.pts[f][mk][k] * 1e-3) > 1e-7)
              fail_msg("proc %d float %d frame %d marker %d axis %d: %.9g, expected %.9g", procs[p], isf, f, mk, k, v,
                       S.pts[f][mk][k] * 1e-3);
          }
      data_c3d_free(d);
      free(B.b);
    }
}

static void test_c3d_units_and_rotation(void **state) {
  (void)state;
  Spec S;
  marker_spec(&S, 84, 1);
  S.units = "cm";
  Buf B = write_c3d(&S);
  C3dOptions o;
  data_c3d_defaults(&o);
  HlError err = {0};
  assert_int_equal(data_c3d_rotation("x-90", o.rot, &err), 0);
  C3dData *d = parse_ok(&B, &o);
  /* x-90: (x, y, z) -> (x, z, -y), cm -> m */
  const DataTable *m = d->markers;
  assert_true(fabs(data_table_col(m, 0)[0] - S.pts[0][0][0] * 1e-2) < 1e-7);
  assert_true(fabs(data_table_col(m, 1)[0] - S.pts[0][0][2] * 1e-2) < 1e-7);
  assert_true(fabs(data_table_col(m, 2)[0] + S.pts[0][0][1] * 1e-2) < 1e-7);
  data_c3d_free(d);
  free(B.b);
  double R[9];
  assert_int_equal(data_c3d_rotation("x-90,z90", R, &err), 0);
  /* Rz(90) Rx(-90): x -> y, y -> -z -> ... check e_x -> (0, 1, 0) */
  assert_true(R[0] == 0 && R[3] == 1 && R[6] == 0);
  assert_int_equal(data_c3d_rotation("w90", R, &err), HL_ERR_INPUT);
  assert_non_null(strstr(err.msg, "expected axis rotations"));
}

/* ---- force plates -------------------------------------------------------------------------- */

/* Plate of 400 x 600 mm centred at lab (200, 300, 0) mm: its x is the lab's x, its y the lab's
 * -y, its z the lab's -z (down). Corners 1..4 in the plate's (+,+), (-,+), (-,-), (+,-). */
static const double corners_mm[12] = {400, 0, 0, 0, 0, 0, 0, 600, 0, 400, 600, 0};

/* A known load on the body, lab frame: force F (N), centre of pressure on the surface at lab
 * (250, 350, 0) mm, free moment 5 N*m about lab z, scaled by s (s = 0.005: below 20 N). The
 * channels carry it in the plate frame: F_p = (Fx, -Fy, -Fz), CoP (50, -50) mm from the centre,
 * Tz_p = -5 s. */
static void load_plate(double s, double Fp[3], double P[2], double *Tz) {
  Fp[0] = 10 * s, Fp[1] = -20 * s, Fp[2] = -700 * s;
  P[0] = 50, P[1] = -50; /* mm */
  *Tz = -5 * s;          /* N*m */
}

static void cross3(const double a[3], const double b[3], double c[3]) {
  c[0] = a[1] * b[2] - a[2] * b[1], c[1] = a[2] * b[0] - a[0] * b[2], c[2] = a[0] * b[1] - a[1] * b[0];
}

static const double loads[6] = {1, 0.5, 0.005, 1.2, 0.8, 1};

/* Plates: 0 AMTI-like type 2 (channels 1-6, moments in N*mm about a transducer 40 mm below the
 * surface, offset (1, 2) mm), 1 Kistler-like type 3 (channels 7-14, a = 120, b = 200, az0 = -45 mm),
 * 2 type 4 (channels 15-20, raw volts through a calibration matrix). */
static void plate_spec(Spec *S, int proc, int isf) {
  memset(S, 0, sizeof *S);
  S->proc = proc, S->isf = isf, S->scale = 0.1, S->npoints = 1, S->nframes = 3, S->spf = 2, S->rate = 100;
  S->nanalog = 20, S->units = "mm", S->first = 1, S->gen = 1;
  S->labels[0] = "HEEL";
  S->nplates = 3;
  S->ptype[0] = 2, S->ptype[1] = 3, S->ptype[2] = 4;
  for (int i = 0; i < 3; i++) memcpy(S->corners[i], corners_mm, sizeof corners_mm);
  S->origin[0][0] = 1, S->origin[0][1] = 2, S->origin[0][2] = -40;
  S->origin[1][0] = 120, S->origin[1][1] = 200, S->origin[1][2] = -45;
  S->origin[2][0] = 0, S->origin[2][1] = 0, S->origin[2][2] = -30;
  for (int k = 0; k < 8; k++) S->pchan[0][k] = k < 6 ? k + 1 : 0, S->pchan[1][k] = 7 + k, S->pchan[2][k] = k < 6 ? 15 + k : 0;
  /* type 4: loads (N, N*mm) = C volts, C upper triangular */
  static const double diag[6] = {500, 500, 1000, 200000, 200000, 100000};
  for (int k = 0; k < 6; k++) S->cal[2][k + 6 * k] = diag[k];
  S->cal[2][0 + 6 * 1] = 10; /* row 0, column 1: cross-talk */
  for (int c = 0; c < 20; c++) {
    S->ascale[c] = c < 14 ? 0.05 : 1e-4;
    S->aoff[c] = c % 3 ? 7 : -3;
    S->aunits[c] = c < 14 ? "N" : "V";
  }
  for (int c = 3; c < 6; c++) S->ascale[c] = 2, S->aunits[c] = "Nmm";
  for (int f = 0; f < 3; f++)
    for (int s = 0; s < 2; s++) {
      double *ch = S->an[f * 2 + s], Fp[3], P[2], Tz;
      load_plate(loads[f * 2 + s], Fp, P, &Tz);
      /* type 2: M about the transducer = r x F + Tz e_z, r = CoP from the transducer (mm) */
      double r[3] = {P[0] + 1, P[1] + 2, -40}, M[3];
      cross3(r, Fp, M);
      M[2] += Tz * 1000;
      for (int k = 0; k < 3; k++) ch[k] = Fp[k], ch[3 + k] = M[k];
      /* type 3: the sensor plane 45 mm below the surface; split F and M over the 8 channels */
      double a = 120, b = 200, rk[3] = {P[0], P[1], -45}, Mk[3];
      cross3(rk, Fp, Mk);
      Mk[2] += Tz * 1000;
      double dx = Mk[2] / (2 * b), s1 = Fp[2] / 2 + Mk[0] / (2 * b), s2 = Fp[2] / 2 - Mk[0] / (2 * b), e = Mk[1] / (4 * a);
      ch[6] = Fp[0] / 2 - dx, ch[7] = Fp[0] / 2 + dx, ch[8] = Fp[1] / 2, ch[9] = Fp[1] / 2;
      ch[10] = s1 / 2 - e, ch[11] = s1 / 2 + e, ch[12] = s2 / 2 + e, ch[13] = s2 / 2 - e;
      /* type 4: volts = C^-1 loads (surface 30 mm above the transducer), back substitution */
      double r4[3] = {P[0], P[1], -30}, M4[3], L[6], V[6];
      cross3(r4, Fp, M4);
      M4[2] += Tz * 1000;
      for (int k = 0; k < 3; k++) L[k] = Fp[k], L[3 + k] = M4[k];
      for (int k = 5; k >= 0; k--) {
        double acc = L[k];
        for (int j = k + 1; j < 6; j++) acc -= S->cal[2][k + 6 * j] * V[j];
        V[k] = acc / S->cal[2][k + 6 * k];
      }
      for (int k = 0; k < 6; k++) ch[14 + k] = V[k];
    }
}

static void check_plates(const C3dData *d, double tolF, double tolP, double tolT) {
  assert_int_equal(d->nplates, 3);
  const DataTable *F = d->forces;
  assert_non_null(F);
  assert_int_equal(F->ncols, 27);
  assert_int_equal(F->nrows, 6);
  assert_string_equal(F->names[1], "ground_force_vy");
  assert_string_equal(F->names[9 + 3], "1_ground_force_px");
  assert_string_equal(F->names[18 + 8], "2_ground_torque_z");
  assert_true(fabs(F->time[1] - 0.005) < 1e-12);
  for (int i = 0; i < 3; i++)
    for (size_t r = 0; r < 6; r++) {
      double s = loads[r], w[9];
      for (int k = 0; k < 9; k++) w[k] = data_table_col(F, (size_t)(9 * i + k))[r];
      double eF[3] = {10 * s, 20 * s, 700 * s}, eP[3] = {0.25, 0.35, 0}, eT[3] = {0, 0, 5 * s};
      for (int k = 0; k < 3; k++)
        if (fabs(w[k] - eF[k]) > tolF) fail_msg("plate %d row %zu force %d: %.9g, expected %.9g", i, r, k, w[k], eF[k]);
      if (s < 0.02) { /* 3.5 N: below the 20 N threshold */
        assert_true(isnan(w[3]) && isnan(w[4]) && isnan(w[5]));
        assert_true(w[6] == 0 && w[7] == 0 && w[8] == 0);
        continue;
      }
      for (int k = 0; k < 3; k++) {
        if (fabs(w[3 + k] - eP[k]) > tolP) fail_msg("plate %d row %zu CoP %d: %.9g, expected %.9g", i, r, k, w[3 + k], eP[k]);
        if (fabs(w[6 + k] - eT[k]) > tolT) fail_msg("plate %d row %zu moment %d: %.9g, expected %.9g", i, r, k, w[6 + k], eT[k]);
      }
    }
}

static void test_c3d_plates_float(void **state) {
  (void)state;
  Spec S;
  plate_spec(&S, 84, 1);
  Buf B = write_c3d(&S);
  C3dData *d = parse_ok(&B, NULL);
  assert_int_equal(d->nanalog, 20);
  assert_true(fabs(d->analog_rate - 200) < 1e-9);
  /* analog: (raw - offset) * GEN_SCALE * SCALE gives the physical values back */
  for (int c = 0; c < 20; c++)
    for (size_t r = 0; r < 6; r++)
      assert_true(fabs(data_table_col(d->analog, (size_t)c)[r] - S.an[r][c]) < 1e-4 * (1 + fabs(S.an[r][c])));
  assert_string_equal(d->analog->names[0], "ch1");
  assert_string_equal(d->analog->units[3], "Nmm");
  check_plates(d, 1e-3, 1e-6, 1e-4);
  data_c3d_free(d);
  free(B.b);
}

/* Integer data on the other processors: the channels are rounded to whole counts (0.05 N, 2 N*mm,
 * 1e-4 V), so the loads come back within those steps. */
static void test_c3d_plates_integer(void **state) {
  (void)state;
  for (int proc = 85; proc <= 86; proc++) {
    Spec S;
    plate_spec(&S, proc, 0);
    S.gen = 1;
    for (int c = 14; c < 20; c++) S.ascale[c] = 3e-5; /* volts are small */
    Buf B = write_c3d(&S);
    C3dData *d = parse_ok(&B, NULL);
    check_plates(d, 0.15, 5e-5, 0.03);
    data_c3d_free(d);
    free(B.b);
  }
}

/* The plates with the lab rotated to OpenSim's axes: lab z (up) becomes y. */
static void test_c3d_plates_rotated(void **state) {
  (void)state;
  Spec S;
  plate_spec(&S, 84, 1);
  Buf B = write_c3d(&S);
  C3dOptions o;
  data_c3d_defaults(&o);
  assert_int_equal(data_c3d_rotation("x-90", o.rot, NULL), 0);
  C3dData *d = parse_ok(&B, &o);
  const DataTable *F = d->forces;
  double s = loads[0];
  assert_true(fabs(data_table_col(F, 1)[0] - 700 * s) < 1e-3);  /* vy = lab z */
  assert_true(fabs(data_table_col(F, 2)[0] + 20 * s) < 1e-3);   /* vz = -lab y */
  assert_true(fabs(data_table_col(F, 4)[0] - 0) < 1e-6);        /* py = lab z */
  assert_true(fabs(data_table_col(F, 5)[0] + 0.35) < 1e-6);     /* pz = -lab y */
  assert_true(fabs(data_table_col(F, 7)[0] - 5 * s) < 1e-4);    /* torque about y */
  assert_int_equal(data_find_vertical_force(F, "right"), 1);
  data_c3d_free(d);
  free(B.b);
}

/* Markers to .trc and forces to .mot, read back by the table reader. */
static void test_c3d_roundtrip_trc_mot(void **state) {
  (void)state;
  Spec S;
  plate_spec(&S, 84, 1);
  S.npoints = 2, S.labels[1] = "TOE";
  for (int f = 0; f < 3; f++)
    for (int m = 0; m < 2; m++)
      for (int k = 0; k < 3; k++) S.pts[f][m][k] = 123.456 + 7.25 * f + 31 * m - 11 * k;
  S.gap[1][1] = 1;
  Buf B = write_c3d(&S);
  C3dData *d = parse_ok(&B, NULL);
  char trc[] = "/tmp/test_c3d_XXXXXX.trc", mot[] = "/tmp/test_c3d_XXXXXX.mot";
  int fd = mkstemps(trc, 4);
  assert_true(fd >= 0);
  close(fd);
  fd = mkstemps(mot, 4);
  assert_true(fd >= 0);
  close(fd);
  HlError err = {0};
  if (data_table_write(d->markers, trc, 0, &err)) fail_msg("%s", err.msg);
  if (data_c3d_write_forces(d, mot, &err)) fail_msg("%s", err.msg);
  DataTable *t = NULL, *g = NULL;
  if (data_table_read(trc, NULL, &t, &err)) fail_msg("%s", err.msg);
  if (data_table_read(mot, NULL, &g, &err)) fail_msg("%s", err.msg);
  unlink(trc);
  unlink(mot);
  assert_int_equal(t->nrows, 3);
  assert_int_equal(t->ncols, 6);
  assert_int_equal(t->ngaps, 3);
  for (size_t c = 0; c < 6; c++) {
    assert_string_equal(t->names[c], d->markers->names[c]);
    for (size_t r = 0; r < 3; r++) {
      double a = data_table_col(t, c)[r], b = data_table_col(d->markers, c)[r];
      assert_true((isnan(a) && isnan(b)) || fabs(a - b) <= 1e-15 * (1 + fabs(b)));
      assert_true(fabs(t->time[r] - d->markers->time[r]) < 1e-15);
    }
  }
  assert_int_equal(g->nrows, 6);
  assert_int_equal(g->ncols, 27);
  for (size_t c = 0; c < 27; c++) {
    assert_string_equal(g->names[c], d->forces->names[c]);
    assert_string_equal(g->units[c], d->forces->units[c]);
    for (size_t r = 0; r < 6; r++) {
      double a = data_table_col(g, c)[r], b = data_table_col(d->forces, c)[r];
      if (isnan(b)) b = 0; /* the CoP below the threshold is written as 0 */
      assert_true(a == b);  /* %.17g is exact */
    }
  }
  data_table_free(t);
  data_table_free(g);
  data_c3d_free(d);
  free(B.b);
}

/* ---- bad input ---------------------------------------------------------------------------- */

static void expect_fail(const unsigned char *b, size_t n, int code, const char *msg) {
  C3dData *d = (C3dData *)1;
  HlError err = {0};
  int st = data_c3d_parse("bad.c3d", b, n, NULL, &d, &err);
  assert_null(d);
  if (st != code) fail_msg("status %d, expected %d (%s)", st, code, err.msg);
  if (!strstr(err.msg, msg) || !strstr(err.msg, "bad.c3d")) fail_msg("message '%s' lacks '%s'", err.msg, msg);
}

static void test_c3d_bad_input(void **state) {
  (void)state;
  Spec S;
  plate_spec(&S, 84, 0);
  Buf B = write_c3d(&S);
  unsigned char *c = malloc(B.n);
  /* truncated: mid-frame, and inside the header and parameters */
  size_t doff = ((size_t)(B.b[16] | B.b[17] << 8) - 1) * 512;
  expect_fail(B.b, doff + 100, HL_ERR_SYNTAX, "truncated"); /* 1 frame and 12 bytes */
  expect_fail(B.b, 100, HL_ERR_SYNTAX, "shorter than the 512-byte header");
  expect_fail(B.b, 700, HL_ERR_SYNTAX, "parameter section");
  /* the parameter section past the end */
  memcpy(c, B.b, B.n);
  c[0] = 200;
  expect_fail(c, B.n, HL_ERR_SYNTAX, "past the end of the file");
  memcpy(c, B.b, B.n);
  c[512 + 2] = 250;
  expect_fail(c, B.n, HL_ERR_SYNTAX, "runs past the end of the file");
  /* unknown processor type */
  memcpy(c, B.b, B.n);
  c[512 + 3] = 90;
  expect_fail(c, B.n, HL_ERR_UNSUPPORTED, "unknown processor type 90");
  /* absurd counts: 65535 points, 60000 frames, a parameter of 255^3 elements */
  memcpy(c, B.b, B.n);
  c[2] = c[3] = 0xff;
  expect_fail(c, B.n, HL_ERR_SYNTAX, "truncated");
  memcpy(c, B.b, B.n);
  c[8] = 0x60, c[9] = 0xea;
  expect_fail(c, B.n, HL_ERR_SYNTAX, "truncated");
  memcpy(c, B.b, B.n);
  /* POINT:USED is the second record: name 4 chars at 512+4+2+5+3 */
  size_t used = 512 + 4 + 2 + 5 + 3;
  assert_memory_equal(c + used + 2, "USED", 4);
  c[used + 9] = 3, c[used + 10] = c[used + 11] = c[used + 12] = 255; /* 255^3 int16 values */
  expect_fail(c, B.n, HL_ERR_SYNTAX, "runs past the end of the parameter section");
  /* a data section before the file's start, a zero rate, analog samples not a multiple */
  memcpy(c, B.b, B.n);
  c[12] = c[13] = c[14] = c[15] = 0;
  expect_fail(c, B.n, HL_ERR_SYNTAX, "scale factor");
  memcpy(c, B.b, B.n);
  c[18] = 3;
  expect_fail(c, B.n, HL_ERR_SYNTAX, "samples of each channel");
  /* a plate channel beyond the analog channels */
  Spec T = S;
  T.pchan[1][7] = 40;
  Buf B2 = write_c3d(&T);
  expect_fail(B2.b, B2.n, HL_ERR_SYNTAX, "names analog channel 40");
  free(B2.b);
  /* group id -128 (found by fuzz_c3d: the group-name table had 128 entries for ids 1..128) */
  memcpy(c, B.b, B.n);
  assert_memory_equal(c + 512 + 6, "POINT", 5);
  c[512 + 5] = 0x80;
  {
    C3dData *d = NULL;
    if (data_c3d_parse("g128.c3d", c, B.n, NULL, &d, NULL) == 0) data_c3d_free(d);
  }
  /* not a C3D file at all */
  memset(c, 'x', B.n);
  expect_fail(c, B.n, HL_ERR_SYNTAX, "not a C3D file");
  /* every prefix of the file fails cleanly or reads (the data ends at block boundaries) */
  for (size_t n = 0; n < B.n; n += 37) {
    C3dData *d = NULL;
    if (data_c3d_parse("cut.c3d", B.b, n, NULL, &d, NULL) == 0) data_c3d_free(d);
  }
  free(c);
  free(B.b);
  C3dData *d = NULL;
  HlError err = {0};
  assert_int_equal(data_c3d_read("/nonexistent/x.c3d", NULL, &d, &err), HL_ERR_IO);
  assert_non_null(strstr(err.msg, "/nonexistent/x.c3d"));
}

/* Allocation k = 1, 2, ... fails: a clean HL_ERR_NOMEM and no leak (ASan), until it succeeds. */
static void test_c3d_out_of_memory(void **state) {
  (void)state;
  Spec S;
  plate_spec(&S, 85, 1);
  Buf B = write_c3d(&S);
  int ok = 0;
  for (long k = 1; k < 10000 && !ok; k++) {
    C3dData *d = NULL;
    HlError err = {0};
    hl_alloc_fail_at(k);
    int st = data_c3d_parse("oom.c3d", B.b, B.n, NULL, &d, &err);
    hl_alloc_fail_at(0);
    if (st == 0) {
      ok = 1;
      assert_int_equal(d->nplates, 3);
      print_message("parse succeeds from allocation %ld on\n", k);
    } else {
      assert_int_equal(st, HL_ERR_NOMEM);
      assert_null(d);
    }
    data_c3d_free(d);
  }
  assert_true(ok);
  free(B.b);
}


/* `hypoload table X.c3d --rotate x-90 --trc out.trc --mot out.mot` writes files the table reader
 * takes back; a bad rotation is a user error. */
static void test_c3d_command_writes_opensim_files(void **state) {
  (void)state;
  Spec S;
  plate_spec(&S, 86, 0);
  for (int c = 14; c < 20; c++) S.ascale[c] = 3e-5;
  Buf B = write_c3d(&S);
  char c3d[] = "/tmp/test_c3d_cmd_XXXXXX.c3d";
  int fd = mkstemps(c3d, 4);
  assert_true(fd >= 0);
  assert_int_equal(write(fd, B.b, B.n), (long)B.n);
  close(fd);
  char trc[600], mot[600];
  snprintf(trc, sizeof trc, "%s.trc", c3d);
  snprintf(mot, sizeof mot, "%s.mot", c3d);
  char *argv[] = {"table", c3d, "--rotate", "x-90", "--trc", trc, "--mot", mot, NULL};
  assert_int_equal(cli_table(8, argv), 0);
  DataTable *t = NULL, *g = NULL;
  HlError err = {0};
  if (data_table_read(trc, NULL, &t, &err)) fail_msg("%s", err.msg);
  if (data_table_read(mot, NULL, &g, &err)) fail_msg("%s", err.msg);
  assert_int_equal(t->ncols, 3);
  assert_int_equal(g->ncols, 27);
  assert_true(fabs(data_table_col(g, 1)[0] - 700) < 0.2); /* vertical = y after x-90 */
  data_table_free(t);
  data_table_free(g);
  char *bad[] = {"table", c3d, "--rotate", "q12", NULL};
  assert_int_equal(cli_table(4, bad), 1);
  unlink(trc);
  unlink(mot);
  unlink(c3d);
  free(B.b);
}

/* The fuzz seeds under fuzz/io/seeds/c3d/ are made here: HYPOLOAD_C3D_SEEDS=<dir>. Each is the
 * harness's option byte (bit 0: threshold 0, bit 1: rotate x-90) followed by a C3D file. */
/* A seed of fuzz_c3d: the first byte (threshold, rotation), then the file of S. */
static void write_seed(const char *dir, const char *name, int first, const Spec *S) {
  Buf B = write_c3d(S);
  char path[512];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  FILE *f = fopen(path, "wb");
  assert_non_null(f);
  fputc(first, f);
  fwrite(B.b, 1, B.n, f);
  fclose(f);
  free(B.b);
}

static void two_plates_one_foot(Spec *S);

static void test_c3d_write_seeds(void **state) {
  (void)state;
  const char *dir = getenv("HYPOLOAD_C3D_SEEDS");
  if (!dir) skip();
  static const int procs[3] = {84, 85, 86};
  for (int p = 0; p < 3; p++)
    for (int kind = 0; kind < 2; kind++) {
      Spec S;
      if (kind) plate_spec(&S, procs[p], p == 0);
      else marker_spec(&S, procs[p], p != 0);
      char name[64];
      snprintf(name, sizeof name, "%s_%d.c3d", kind ? "plates" : "markers", procs[p]);
      write_seed(dir, name, kind ? 2 + p % 2 : p % 2, &S);
    }
  Spec S; /* two plates under the right foot, rotated: the feet */
  two_plates_one_foot(&S);
  write_seed(dir, "feet_84.c3d", 2, &S);
}

/* ---- ezc3d's public test files (optional) -------------------------------------------------- */

static C3dData *ref_file(const char *dir, const char *name, double threshold) {
  char path[1024];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  C3dOptions o;
  data_c3d_defaults(&o);
  o.threshold = threshold;
  C3dData *d = NULL;
  HlError err = {0};
  if (data_c3d_read(path, &o, &d, &err)) fail_msg("%s", err.msg);
  return d;
}
#define NEAR(a, b, tol) \
  do { if (fabs((a) - (b)) > (tol)) fail_msg("%s = %.12g, expected %.12g", #a, (double)(a), (double)(b)); } while (0)

static void test_c3d_ezc3d_files(void **state) {
  (void)state;
  const char *dir = getenv("HYPOLOAD_C3D_TESTFILES");
  if (!dir) skip();
  /* values asserted by ezc3d's test_ezc3d.cpp / test_modules.cpp (frames there are 0-based) */
  C3dData *d = ref_file(dir, "Vicon.c3d", 0);
  assert_int_equal(d->npoints, 51);
  assert_int_equal(d->nanalog, 38);
  assert_int_equal(d->analog_per_frame, 20);
  assert_int_equal(d->nframes, 580);
  NEAR(d->point_rate, 100, 0);
  NEAR(d->analog_rate, 2000, 0);
  NEAR(d->point_scale, -0.01, 1e-9);
  NEAR(data_table_col(d->markers, 0)[0] * 1000, 44.16278839111328, 1e-9);
  NEAR(data_table_col(d->markers, 3 * 50 + 2)[579] * 1000, 99.682586669921875, 1e-9);
  double sum = 0;
  for (size_t k = 0; k < d->markers->nrows * d->markers->ncols; k++)
    if (!isnan(d->markers->data[k])) sum += d->markers->data[k] * 1000;
  NEAR(sum, 42506014.918278672, 1e-4);
  data_c3d_free(d);
  d = ref_file(dir, "Qualisys.c3d", 0);
  assert_int_equal(d->npoints, 55);
  assert_int_equal(d->nanalog, 69);
  assert_int_equal(d->first_frame, 705);
  assert_int_equal(d->last_frame, 1044);
  assert_int_equal(d->nplates, 2);
  assert_int_equal(d->forces->nrows, 3400);
  const DataTable *F = d->forces;
  NEAR(data_table_col(F, 0)[0], 0.13992118835449219, 1e-9);
  NEAR(data_table_col(F, 2)[0], -0.18352508544921872, 1e-9);
  NEAR(data_table_col(F, 3)[0] * 1000, 228.81266090518048, 1e-6);
  NEAR(data_table_col(F, 4)[0] * 1000, 118.29556977523387, 1e-6);
  NEAR(data_table_col(F, 8)[0] * 1000, -44.140528790099872, 1e-6);
  data_c3d_free(d);
  d = ref_file(dir, "FP_Type1.c3d", 0);
  NEAR(data_table_col(d->forces, 0)[0], -0.90762400970256174, 1e-9);
  NEAR(data_table_col(d->forces, 1)[0], -4.3543128448608615, 1e-9);
  NEAR(data_table_col(d->forces, 3)[0], -0.38517721821998796, 1e-9);
  NEAR(data_table_col(d->forces, 4)[0], 0.019237327207317811, 1e-9);
  data_c3d_free(d);
  /* FP_Type3 (Kistler): its corners are not coplanar, and ezc3d fits the plate frame to the two
   * edges at corner 1 where we average opposite edges; with corner 3 moved to make the corners a
   * parallelogram both fits agree and the first sample's force is ezc3d's */
  d = ref_file(dir, "FP_Type3.c3d", 0);
  {
    C3dPlate p = d->plates[0];
    for (int k = 0; k < 3; k++) p.corners[6 + k] = p.corners[3 + k] + p.corners[9 + k] - p.corners[k];
    double ch[8], w[9];
    for (int k = 0; k < 8; k++) ch[k] = data_table_col(d->analog, p.channel[k])[0];
    data_c3d_plate_wrench(&p, ch, 0, w);
    NEAR(w[0], 1.872237068676853, 1e-8);
    NEAR(w[1], -2.862660636894518, 1e-8);
    NEAR(w[2], 886.3955055852457, 1e-8);
    NEAR(data_table_col(d->forces, 2)[0], 886.3955055852457, 2e-3); /* our own frame */
  }
  data_c3d_free(d);
  d = ref_file(dir, "Optotrak.c3d", 20);
  assert_int_equal(d->npoints, 54);
  assert_int_equal(d->nframes, 29);
  NEAR(d->point_rate, 30, 0);
  data_c3d_free(d);
  d = ref_file(dir, "Kistler.c3d", 20);
  assert_int_equal(d->npoints, 0);
  assert_int_equal(d->nanalog, 16);
  assert_int_equal(d->nframes, 3969);
  assert_int_equal(d->nplates, 2);
  data_c3d_free(d);
  d = ref_file(dir, "BTS.c3d", 20);
  assert_int_equal(d->npoints, 22);
  assert_int_equal(d->nanalog, 44);
  assert_int_equal(d->nframes, 675);
  NEAR(d->point_rate, 100, 0);
  data_c3d_free(d);
}

/* ---- the load on each foot (data_c3d_feet) ------------------------------------------------- */

/* Channels 6 p .. 6 p + 5 of a type-2 plate (corners_mm shifted by dx mm along lab x, transducer
 * 40 mm below the surface) carrying the body load: lab force (fx, fy, fz up) N at lab CoP
 * (cx, cy) mm, free moment tz N*m about lab z. The plate frame is (x, -y, -z) of the lab. */
static void plate_load(double *ch, int p, double dx, double fx, double fy, double fz, double cx, double cy, double tz) {
  double Fp[3] = {fx, -fy, -fz}, r[3] = {cx - (200 + dx), -(cy - 300), -40}, M[3];
  cross3(r, Fp, M);
  M[2] += -tz * 1000;
  for (int k = 0; k < 3; k++) ch[6 * p + k] = Fp[k], ch[6 * p + 3 + k] = M[k];
}

/* One or two AMTI-like plates (the second 500 mm further along lab x), 8 frames at 100 Hz with
 * 10 analog samples each (1 kHz), markers RHEE and LHEE. */
static void feet_spec(Spec *S, int nplates) {
  memset(S, 0, sizeof *S);
  S->proc = 84, S->isf = 1, S->scale = 0.1, S->npoints = 2, S->nframes = 8, S->spf = 10, S->rate = 100;
  S->nanalog = 6 * nplates, S->units = "mm", S->first = 1, S->gen = 1;
  S->labels[0] = "RHEE", S->labels[1] = "LHEE";
  S->nplates = nplates;
  for (int i = 0; i < nplates; i++) {
    S->ptype[i] = 2;
    memcpy(S->corners[i], corners_mm, sizeof corners_mm);
    for (int c = 0; c < 4; c++) S->corners[i][3 * c] += 500 * i;
    S->origin[i][2] = -40;
    for (int k = 0; k < 6; k++) S->pchan[i][k] = 6 * i + k + 1;
  }
  for (int c = 0; c < S->nanalog; c++) S->ascale[c] = 1, S->aunits[c] = c % 6 < 3 ? "N" : "Nmm";
}

/* A stance over analog samples [a, a + 24]: 600 N half sine, with the -8 N lobes a filter leaves
 * over the 5 samples on each side. */
static double stance(int s, int a) {
  if (s >= a && s < a + 25) return 600 * sin(M_PI * (s - a) / 24.0);
  if ((s >= a - 5 && s < a) || (s >= a + 25 && s < a + 30)) return -8;
  return 0;
}

/* One plate stepped on by the right foot (samples 2-26) and then by the left (50-74): each
 * contact goes to the foot whose heel marker is over it; negative lobes make no contact. */
static void test_c3d_feet_plate_under_either_foot(void **state) {
  (void)state;
  Spec S;
  feet_spec(&S, 1);
  for (int sa = 0; sa < 80; sa++) {
    double fz = stance(sa, 2) + stance(sa, 50);
    plate_load(S.an[sa], 0, 0, 0.1 * fz, 0.05 * fz, fz, 250, 350, 2 * fz / 600);
  }
  for (int f = 0; f < 8; f++) {
    double r[3] = {f < 4 ? 260 : 1500, 340, 40}, l[3] = {f < 4 ? -900 : 240, 360, 40};
    memcpy(S.pts[f][0], r, sizeof r), memcpy(S.pts[f][1], l, sizeof l);
  }
  Buf B = write_c3d(&S);
  C3dOptions o;
  data_c3d_defaults(&o);
  HlError err = {0};
  C3dData *d = parse_ok(&B, &o);
  DataTable *T = NULL;
  C3dFeetInfo fi;
  /* the lab's z is up: refused until rotated into OpenSim's frame */
  assert_int_equal(data_c3d_feet(d, NULL, &T, &fi, &err), HL_ERR_INPUT);
  assert_non_null(strstr(err.msg, "not along y (OpenSim's vertical): give the lab-to-OpenSim rotation (x-90"));
  data_c3d_free(d);
  assert_int_equal(data_c3d_rotation("x-90", o.rot, NULL), 0);
  d = parse_ok(&B, &o);
  assert_int_equal(data_c3d_feet(d, NULL, &T, &fi, &err), HL_OK);
  assert_int_equal(fi.nmarkers[0], 1);
  assert_int_equal(fi.nmarkers[1], 1);
  assert_int_equal(fi.ncontacts, 2);
  assert_int_equal(fi.nassigned[0], 1);
  assert_int_equal(fi.nassigned[1], 1);
  assert_int_equal(T->ncols, 18);
  assert_string_equal(T->names[1], "ground_force_vy");
  assert_string_equal(T->names[10], "1_ground_force_vy");
  double fz = 600;
  const double *rv = data_table_col(T, 1), *lv = data_table_col(T, 10);
  NEAR(rv[14], fz, 1e-3);
  NEAR(lv[14], 0, 0);
  NEAR(lv[62], fz, 1e-3);
  NEAR(rv[62], 0, 0);
  NEAR(rv[47], 0, 0); /* the lobe before the second contact is nobody's */
  /* the right foot's centre of pressure and free moment in OpenSim's frame: (x, z, -y) of the lab */
  NEAR(data_table_col(T, 3)[14], 0.25, 1e-6);
  NEAR(data_table_col(T, 4)[14], 0, 1e-9);
  NEAR(data_table_col(T, 5)[14], -0.35, 1e-6);
  NEAR(data_table_col(T, 7)[14], 2 * fz / 600, 1e-4);
  NEAR(data_table_col(T, 9 + 3)[62], 0.25, 1e-6);
  /* the events of each foot: one stance each, as the plate shows */
  Arena a;
  arena_init(&a);
  DataEvents ev;
  assert_int_equal(data_events_detect(T->time, rv, T->nrows, NULL, &a, &ev), 0);
  assert_int_equal(ev.ntd, 1);
  assert_int_equal(ev.nto, 1);
  assert_true(ev.td[0] > 0.002 && ev.td[0] < 0.004 && ev.to[0] > 0.025 && ev.to[0] < 0.027);
  assert_int_equal(data_events_detect(T->time, lv, T->nrows, NULL, &a, &ev), 0);
  assert_true(ev.ntd == 1 && ev.td[0] > 0.050 && ev.td[0] < 0.052);
  arena_free(&a);
  data_table_free(T);
  data_c3d_free(d);
  /* without foot markers nobody can say which foot is on the plate */
  S.labels[0] = "RKNE", S.labels[1] = "LASI";
  free(B.b);
  B = write_c3d(&S);
  d = parse_ok(&B, &o);
  assert_int_equal(data_c3d_feet(d, NULL, &T, &fi, &err), HL_ERR_INPUT);
  assert_non_null(strstr(err.msg, "no foot markers"));
  assert_true(fi.nmarkers[0] == 0 && fi.nmarkers[1] == 0);
  data_c3d_free(d);
  free(B.b);
}

/* The right foot on two plates at once: one force, at the point of the floor that leaves the
 * summed moment of both plates with a vertical free moment only. */
static void two_plates_one_foot(Spec *S) {
  feet_spec(S, 2);
  for (int sa = 0; sa < 80; sa++) {
    double f1 = stance(sa, 10), f2 = 0.5 * stance(sa, 20);
    plate_load(S->an[sa], 0, 0, 0.2 * f1, -0.1 * f1, f1, 300, 250, 1.5 * f1 / 600);
    plate_load(S->an[sa], 1, 500, -0.1 * f2, 0.15 * f2, f2, 640, 330, -1 * f2 / 600);
  }
  for (int f = 0; f < 8; f++) {
    double r[3] = {450, 300, 40}, l[3] = {-900, 300, 40};
    memcpy(S->pts[f][0], r, sizeof r), memcpy(S->pts[f][1], l, sizeof l);
  }
}

static void test_c3d_feet_two_plates_one_foot(void **state) {
  (void)state;
  Spec S;
  two_plates_one_foot(&S);
  Buf B = write_c3d(&S);
  C3dOptions o;
  data_c3d_defaults(&o);
  assert_int_equal(data_c3d_rotation("x-90", o.rot, NULL), 0);
  C3dData *d = parse_ok(&B, &o);
  DataTable *T = NULL;
  C3dFeetInfo fi;
  HlError err = {0};
  assert_int_equal(data_c3d_feet(d, NULL, &T, &fi, &err), HL_OK);
  assert_int_equal(fi.ncontacts, 2);
  assert_int_equal(fi.nassigned[0], 2);
  const DataTable *F = d->forces;
  for (size_t r = 0; r < T->nrows; r++) {
    double Fs[3] = {0, 0, 0}, Ms[3] = {0, 0, 0};
    for (int i = 0; i < 2; i++) {
      double w[9];
      for (int k = 0; k < 9; k++) w[k] = data_table_col(F, (size_t)(9 * i + k))[r];
      if (isnan(w[3]) || w[1] < 20) continue; /* outside a contact, or below the threshold */
      double m[3];
      cross3(w + 3, w, m);
      for (int k = 0; k < 3; k++) Fs[k] += w[k], Ms[k] += m[k] + w[6 + k];
    }
    double o9[9];
    for (int k = 0; k < 9; k++) o9[k] = data_table_col(T, (size_t)k)[r];
    if (!(Fs[1] >= 20)) continue;
    double m[3];
    cross3(o9 + 3, o9, m);
    for (int k = 0; k < 3; k++) {
      NEAR(o9[k], Fs[k], 1e-6 * (1 + fabs(Fs[k])));
      NEAR(m[k] + o9[6 + k], Ms[k], 1e-6 * (1 + fabs(Ms[k])));
    }
    NEAR(o9[4], 0, 1e-9);           /* on the floor */
    NEAR(o9[6], 0, 0); /* a vertical free moment */
    NEAR(o9[8], 0, 0);
  }
  /* both plates loaded: between the two centres of pressure */
  double x = data_table_col(T, 3)[30];
  assert_true(x > 0.3 && x < 0.64);
  data_table_free(T);
  data_c3d_free(d);
  free(B.b);
}

/* foot markers by their labels */
static void test_c3d_foot_marker_names(void **state) {
  (void)state;
  static const char *const right[] = {"RHEE", "RTOE", "R_HEEL", "heel_r", "RightToe", "Subj:RANK", "RMT5", "r.fcc"};
  static const char *const left[] = {"LHEE", "LTOE", "L_Heel", "toe_l", "LeftFoot", "LMAL", "LCAL"};
  static const char *const none[] = {"RKNE", "LASI", "RTHI", "LTIB", "HEEL", "C7", "radius", "lateral"};
  for (size_t i = 0; i < sizeof right / sizeof *right; i++) assert_int_equal(data_c3d_foot_marker(right[i]), 0);
  for (size_t i = 0; i < sizeof left / sizeof *left; i++) assert_int_equal(data_c3d_foot_marker(left[i]), 1);
  for (size_t i = 0; i < sizeof none / sizeof *none; i++)
    if (data_c3d_foot_marker(none[i]) != -1) fail_msg("'%s' taken for a foot marker", none[i]);
}

/* A study naming a C3D force file: lab_rotation turns the lab, the plate's contacts go to the
 * feet by their markers, and the trial's events are the right foot's; the plate table as the
 * C3D gives it, and the markers, through data_table_read_c3d / data_table_read. */
static void test_c3d_in_a_study(void **state) {
  (void)state;
  Spec S;
  feet_spec(&S, 1);
  for (int sa = 0; sa < 80; sa++) {
    double fz = stance(sa, 2) + stance(sa, 50);
    plate_load(S.an[sa], 0, 0, 0.1 * fz, 0.05 * fz, fz, 250, 350, 0);
  }
  for (int f = 0; f < 8; f++) {
    double r[3] = {f < 4 ? 260 : 1500, 340, 40}, l[3] = {f < 4 ? -900 : 240, 360, 40};
    memcpy(S.pts[f][0], r, sizeof r), memcpy(S.pts[f][1], l, sizeof l);
  }
  Buf B = write_c3d(&S);
  char dir[] = "/tmp/hl_c3d_study_XXXXXX", path[256], kin[256];
  assert_non_null(mkdtemp(dir));
  snprintf(path, sizeof path, "%s/walk.c3d", dir);
  snprintf(kin, sizeof kin, "%s/walk.mot", dir);
  FILE *f = fopen(path, "wb");
  assert_non_null(f);
  assert_int_equal(fwrite(B.b, 1, B.n, f), B.n);
  fclose(f);
  f = fopen(kin, "w");
  assert_non_null(f);
  fprintf(f, "walk\nversion=1\nnRows=8\nnColumns=2\ninDegrees=yes\nendheader\ntime\tknee_angle_r\n");
  for (int r = 0; r < 8; r++) fprintf(f, "%.3f\t%.3f\n", 0.01 * r, 10.0 * r);
  fclose(f);
  char text[1024];
  for (int rotated = 0; rotated < 2; rotated++) {
    int n = snprintf(text, sizeof text,
                     "condition \"c\" {\n  gravity = 1 g0\n%s  trials = motion_files(\"%s\", grf = \"%s\")\n}\n",
                     rotated ? "  lab_rotation = \"x-90\"\n" : "", kin, path);
    LangStudy *ls;
    assert_int_equal(lang_load_buffer("mem.study", text, (size_t)n, NULL, &ls), LANG_OK);
    TrialsSet *ts;
    assert_int_equal(trials_load(lang_study_plan(ls), -1, &ts), HL_OK);
    const TrialsEntry *e = &ts->e[0];
    if (!rotated) { /* a Z-up lab is not OpenSim's frame */
      assert_int_equal(e->state, TRIALS_FAILED);
      assert_non_null(strstr(e->err.msg, "not along y (OpenSim's vertical)"));
      assert_int_equal(e->err.line, 3);
    } else {
      if (e->state != TRIALS_LOADED) fail_msg("%s", e->err.msg);
      assert_int_equal(e->data->summary.ntouchdowns, 1);
      NEAR(e->data->events.td[0], 0.003, 1e-3);
      assert_non_null(strstr(e->events_from, "ground_force_vy (right foot; the plates' 2 contacts given to the feet by "
                                             "their markers (1 right, 1 left))"));
      assert_true(data_reference_find(e->data->grf, "1_ground_force_vy") >= 0);
    }
    trials_free(ts);
    lang_study_free(ls);
  }
  DataTable *t = NULL;
  HlError err = {0};
  assert_int_equal(data_table_read_c3d(path, DATA_C3D_FORCES, "x-90", &t, &err), HL_OK);
  assert_int_equal(t->ncols, 9);
  NEAR(data_table_col(t, 3)[0], 0, 0); /* undefined centre of pressure: 0 */
  NEAR(data_table_col(t, 1)[14], 600, 1e-3);
  data_table_free(t);
  assert_int_equal(data_table_read(path, NULL, &t, &err), HL_OK); /* the markers */
  assert_int_equal(t->ncols, 6);
  assert_string_equal(t->names[0], "RHEE_x");
  data_table_free(t);
  assert_int_equal(data_table_read_c3d(path, DATA_C3D_ANALOG, NULL, &t, &err), HL_OK);
  assert_int_equal(t->ncols, 6);
  data_table_free(t);
  assert_int_equal(data_table_read_c3d(path, DATA_C3D_FORCES, "q9", &t, &err), HL_ERR_INPUT);
  assert_non_null(strstr(err.msg, "expected axis rotations"));
  /* hypoload table: --feet writes OpenSim's two-foot layout; --degrees is refused; --pipeline runs */
  char mot[300];
  snprintf(mot, sizeof mot, "%s/feet.mot", dir);
  char *feet[] = {"table", path, "--rotate", "x-90", "--feet", "--mot", mot, "--pipeline", "none", NULL};
  assert_int_equal(cli_table(9, feet), 0);
  assert_int_equal(data_table_read(mot, NULL, &t, &err), HL_OK);
  assert_int_equal(t->ncols, 18);
  NEAR(data_table_col(t, 1)[14], 600, 1e-2);  /* right foot, first contact */
  NEAR(data_table_col(t, 10)[62], 600, 1e-2); /* left foot, second */
  NEAR(data_table_col(t, 10)[14], 0, 0);
  data_table_free(t);
  char *deg[] = {"table", path, "--degrees", NULL};
  assert_int_equal(cli_table(3, deg), 1);
  char *up[] = {"table", path, "--feet", NULL}; /* the lab's z is up: --rotate is needed */
  assert_int_equal(cli_table(3, up), 1);
  unlink(mot);
  unlink(path);
  unlink(kin);
  rmdir(dir);
  free(B.b);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_c3d_markers_every_processor),
      cmocka_unit_test(test_c3d_units_and_rotation),
      cmocka_unit_test(test_c3d_plates_float),
      cmocka_unit_test(test_c3d_plates_integer),
      cmocka_unit_test(test_c3d_plates_rotated),
      cmocka_unit_test(test_c3d_roundtrip_trc_mot),
      cmocka_unit_test(test_c3d_bad_input),
      cmocka_unit_test(test_c3d_out_of_memory),
      cmocka_unit_test(test_c3d_command_writes_opensim_files),
      cmocka_unit_test(test_c3d_write_seeds),
      cmocka_unit_test(test_c3d_ezc3d_files),
      cmocka_unit_test(test_c3d_feet_plate_under_either_foot),
      cmocka_unit_test(test_c3d_feet_two_plates_one_foot),
      cmocka_unit_test(test_c3d_foot_marker_names),
      cmocka_unit_test(test_c3d_in_a_study),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
