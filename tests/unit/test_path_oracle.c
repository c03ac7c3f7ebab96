/* test_path_oracle.c: muscle path lengths and moment arms of the Rajagopal 2015 model against
 * OpenSim's MuscleAnalysis over a running trial (../shared/oracle case 04), straight-line and
 * cylinder-wrapped muscles; conditional/moving points on gait2392; bad-input messages. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>
#include "oracle_dir.h"

#include "hypoload/arena.h"
#include "hypoload/osim.h"
#include "hypoload/path.h"

static void near_at(double x, double ref, double tol, const char *what, int line) {
  if (!(fabs(x - ref) <= tol))
    fail_msg("line %d: %s = %.13g, expected %.13g (|diff| %.3g > %.3g)", line, what, x, ref,
             fabs(x - ref), tol);
}
#define NEAR(x, ref, tol) near_at((x), (ref), (tol), #x, __LINE__)

#define CASE04 "04_rajagopal2015_run_muscle_geometry/"

/* ---- a small .sto reader (header up to endheader, one label line, numeric rows) ---------- */
typedef struct {
  int nrow, ncol;
  char **labels; /* ncol */
  double *data;  /* nrow x ncol */
} Sto;

static char *read_all(const char *path) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  fseek(f, 0, SEEK_SET);
  char *buf = hl_malloc((size_t)n + 1);
  if (buf && fread(buf, 1, (size_t)n, f) != (size_t)n) {
    hl_free(buf);
    buf = NULL;
  }
  if (buf) buf[n] = 0;
  fclose(f);
  return buf;
}

static int sto_read(const char *path, Sto *s) {
  memset(s, 0, sizeof *s);
  char *buf = read_all(path);
  if (!buf) return -1;
  char *p = strstr(buf, "endheader");
  if (!p) return hl_free(buf), -1;
  p = strchr(p, '\n') + 1;
  char *eol = strchr(p, '\n');
  *eol = 0;
  int cap = 16;
  s->labels = hl_malloc(sizeof(char *) * (size_t)cap);
  for (char *tok = strtok(p, "\t\r"); tok; tok = strtok(NULL, "\t\r")) {
    if (s->ncol == cap) s->labels = hl_realloc(s->labels, sizeof(char *) * (size_t)(cap *= 2));
    size_t n = strlen(tok);
    s->labels[s->ncol] = hl_malloc(n + 1);
    memcpy(s->labels[s->ncol++], tok, n + 1);
  }
  p = eol + 1;
  int rcap = 64;
  s->data = hl_malloc(sizeof(double) * (size_t)rcap * (size_t)s->ncol);
  for (;;) {
    char *end;
    double v = strtod(p, &end);
    if (end == p) break;
    if (s->nrow == rcap) s->data = hl_realloc(s->data, sizeof(double) * (size_t)(rcap *= 2) * (size_t)s->ncol);
    double *row = s->data + (size_t)s->nrow * s->ncol;
    row[0] = v;
    p = end;
    for (int c = 1; c < s->ncol; c++) {
      row[c] = strtod(p, &end);
      p = end;
    }
    s->nrow++;
  }
  hl_free(buf);
  return 0;
}

static void sto_free(Sto *s) {
  for (int c = 0; c < s->ncol; c++) hl_free(s->labels[c]);
  hl_free(s->labels);
  hl_free(s->data);
}

static int sto_col(const Sto *s, const char *label) {
  for (int c = 0; c < s->ncol; c++)
    if (strcmp(s->labels[c], label) == 0) return c;
  return -1;
}

/* ---- forward kinematics from the reader's structs (test helper; the model module owns the
 * real multibody code). X_GB = X_GP X_PF X_FM X_BM^-1, conventions of osim.h. ------------- */
static void mat_mul(const double *a, const double *b, double *c) {
  double t[9];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) t[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
  memcpy(c, t, sizeof t);
}
static void mat_vec(const double *a, const double *x, double *y) {
  double t[3];
  for (int i = 0; i < 3; i++) t[i] = a[3 * i] * x[0] + a[3 * i + 1] * x[1] + a[3 * i + 2] * x[2];
  memcpy(y, t, sizeof t);
}
static void euler(const double r[3], double *R) {
  double c0 = cos(r[0]), s0 = sin(r[0]), c1 = cos(r[1]), s1 = sin(r[1]), c2 = cos(r[2]), s2 = sin(r[2]);
  double Rx[9] = {1, 0, 0, 0, c0, -s0, 0, s0, c0}, Ry[9] = {c1, 0, s1, 0, 1, 0, -s1, 0, c1},
         Rz[9] = {c2, -s2, 0, s2, c2, 0, 0, 0, 1};
  mat_mul(Rx, Ry, R);
  mat_mul(R, Rz, R);
}
static void axis_angle(const double *a, double th, double *R) {
  double c = cos(th), s = sin(th), v = 1 - c, x = a[0], y = a[1], z = a[2];
  double M[9] = {c + x * x * v, x * y * v - z * s, x * z * v + y * s,
                 y * x * v + z * s, c + y * y * v, y * z * v - x * s,
                 z * x * v - y * s, z * y * v + x * s, c + z * z * v};
  memcpy(R, M, sizeof M);
}

static int fk_osim(void *ctx, const double *q, PathFrame *fr) {
  const OsimModel *m = ctx;
  char done[256] = {0};
  if (m->nbodies > 256) return -1;
  static const double eye[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  memcpy(fr[0].R, eye, sizeof eye);
  memset(fr[0].p, 0, sizeof fr[0].p);
  done[0] = 1;
  for (int pass = 0, left = m->njoints; left > 0; pass++) {
    if (pass > m->njoints) return -1;
    for (int j = 0; j < m->njoints; j++) {
      const OsimJoint *jt = &m->joints[j];
      if (done[jt->child] || !done[jt->parent]) continue;
      double Rpf[9], Rbm[9], Rfm[9], pfm[3] = {0, 0, 0};
      euler(jt->in_parent.r, Rpf);
      euler(jt->in_child.r, Rbm);
      memcpy(Rfm, eye, sizeof eye);
      for (int k = 0; k < 6; k++) {
        const OsimTransformAxis *ta = &jt->axes[k];
        double x = ta->coord >= 0 ? q[ta->coord] : 0.0;
        double v = ta->fn ? osim_function_eval(ta->fn, x, NULL, NULL) : 0.0;
        if (k < 3) {
          double Rk[9];
          axis_angle(ta->axis, v, Rk);
          mat_mul(Rfm, Rk, Rfm);
        } else {
          for (int i = 0; i < 3; i++) pfm[i] += v * ta->axis[i];
        }
      }
      /* X_BM^-1 = [R_BM^T, -R_BM^T p_BM] */
      double RbmT[9] = {Rbm[0], Rbm[3], Rbm[6], Rbm[1], Rbm[4], Rbm[7], Rbm[2], Rbm[5], Rbm[8]};
      double pmb[3];
      mat_vec(RbmT, jt->in_child.p, pmb);
      for (int i = 0; i < 3; i++) pmb[i] = -pmb[i];
      const PathFrame *P = &fr[jt->parent];
      PathFrame *C = &fr[jt->child];
      double Rgf[9], Rgm[9], t[3];
      mat_mul(P->R, Rpf, Rgf);
      mat_mul(Rgf, Rfm, Rgm);
      mat_mul(Rgm, RbmT, C->R);
      mat_vec(Rgm, pmb, t); /* p_GB = p_GP + R_GP p_PF + R_GF p_FM + R_GM p_MB */
      double a[3], b[3];
      mat_vec(P->R, jt->in_parent.p, a);
      mat_vec(Rgf, pfm, b);
      for (int i = 0; i < 3; i++) C->p[i] = P->p[i] + a[i] + b[i] + t[i];
      done[jt->child] = 1;
      left--;
    }
  }
  return 0;
}

/* ---- case 04 ------------------------------------------------------------------------------ */
static void test_path_rajagopal_matches_opensim(void **state) {
  (void)state;
  OsimModel *m = NULL;
  HlError oe = {0};
  if (osim_read_file(oracle_file(CASE04 "model/subject01_RRA_Adjusted.osim"), &m, &oe) != 0)
    fail_msg("osim: %s", oe.msg);
  PathSet *ps = NULL;
  HlError he = {0};
  if (path_set_new(m, 0, &ps, NULL, &he) != 0) fail_msg("%s", he.msg);
  Sto st, len, ma[3];
  assert_int_equal(sto_read(oracle_file(CASE04 "input/cmc_states.sto"), &st), 0);
  assert_int_equal(sto_read(oracle_file(CASE04 "reference/cmc_MuscleAnalysis_Length.sto"), &len), 0);
  const char *cn[3] = {"hip_flexion_r", "knee_angle_r", "ankle_angle_r"};
  for (int i = 0; i < 3; i++) {
    char p[256];
    snprintf(p, sizeof p, "%sreference/cmc_MuscleAnalysis_MomentArm_%s.sto", oracle_file(CASE04), cn[i]);
    assert_int_equal(sto_read(p, &ma[i]), 0);
  }
  assert_int_equal(st.nrow, len.nrow);
  /* state column of each coordinate: "<joint>/<coord>/value" */
  int *qcol = hl_malloc(sizeof(int) * (size_t)m->ncoords);
  for (int c = 0; c < m->ncoords; c++) {
    char lab[256];
    snprintf(lab, sizeof lab, "%s/%s/value", m->joints[m->coords[c].joint].name, m->coords[c].name);
    qcol[c] = sto_col(&st, lab);
    if (qcol[c] < 0) fail_msg("no state column %s", lab);
  }
  int coords[3];
  for (int i = 0; i < 3; i++) coords[i] = osim_find_coord(m, cn[i]);
  int nm = m->nmuscles;
  int *lcol = hl_malloc(sizeof(int) * (size_t)nm * 4);
  for (int k = 0; k < nm; k++) {
    lcol[4 * k] = sto_col(&len, m->muscles[k].name);
    for (int i = 0; i < 3; i++) lcol[4 * k + 1 + i] = sto_col(&ma[i], m->muscles[k].name);
    assert_true(lcol[4 * k] > 0);
  }
  /* body poses from the multibody module, cross-checked against this file's own kinematics */
  PathModelFk *mfk = NULL;
  if (path_model_fk_new(m, &mfk, &he) != 0) fail_msg("%s", he.msg);
  PathFrame *fa = hl_malloc(sizeof(PathFrame) * (size_t)m->nbodies);
  PathFrame *fb = hl_malloc(sizeof(PathFrame) * (size_t)m->nbodies);
  double fk_diff = 0;
  double *q = hl_malloc(sizeof(double) * (size_t)m->ncoords);
  double *work = hl_malloc(sizeof(double) * path_eval_work(ps));
  double *l = hl_malloc(sizeof(double) * (size_t)nm), *arm = hl_malloc(sizeof(double) * (size_t)nm * 3);
  double *se = hl_calloc((size_t)nm * 4, sizeof(double)), *mx = hl_calloc((size_t)nm * 4, sizeof(double));
  int rows = 0;
  for (int r = 0; r < st.nrow; r++, rows++) {
    assert_true(fabs(st.data[(size_t)r * st.ncol] - len.data[(size_t)r * len.ncol]) < 1e-9);
    for (int c = 0; c < m->ncoords; c++) q[c] = st.data[(size_t)r * st.ncol + qcol[c]];
    if (path_eval_all(ps, path_model_fk, mfk, q, 3, coords, l, arm, NULL, NULL, work, &he) != 0)
      fail_msg("%s", he.msg);
    fk_osim(m, q, fa);
    path_model_fk(mfk, q, fb);
    for (int b = 0; b < m->nbodies; b++) {
      for (int i = 0; i < 9; i++) fk_diff = fmax(fk_diff, fabs(fa[b].R[i] - fb[b].R[i]));
      for (int i = 0; i < 3; i++) fk_diff = fmax(fk_diff, fabs(fa[b].p[i] - fb[b].p[i]));
    }
    for (int k = 0; k < nm; k++) {
      double ref[4] = {len.data[(size_t)r * len.ncol + lcol[4 * k]]};
      double got[4] = {l[k], arm[3 * k], arm[3 * k + 1], arm[3 * k + 2]};
      for (int i = 0; i < 3; i++) ref[1 + i] = ma[i].data[(size_t)r * ma[i].ncol + lcol[4 * k + 1 + i]];
      for (int i = 0; i < 4; i++) {
        double e = fabs(got[i] - ref[i]);
        se[4 * k + i] += e * e;
        if (e > mx[4 * k + i]) mx[4 * k + i] = e;
      }
    }
  }
  /* report (the test log is the source of docs/VALIDATION.md) and check */
  double worst_straight[2] = {0, 0}, worst_wrap[2] = {0, 0};
  int n_wrap_1mm = 0, n_wrap = 0;
  printf("muscle            wraps  len RMS (m)  len max (m)  arm RMS hip/knee/ankle (m)         arm max (m)\n");
  for (int k = 0; k < nm; k++) {
    const OsimMuscle *mu = &m->muscles[k];
    double amax = fmax(mx[4 * k + 1], fmax(mx[4 * k + 2], mx[4 * k + 3]));
    printf("%-16s  %d      %.2e     %.2e     %.2e %.2e %.2e     %.2e\n", mu->name, mu->nwraps,
           sqrt(se[4 * k] / rows), mx[4 * k], sqrt(se[4 * k + 1] / rows), sqrt(se[4 * k + 2] / rows),
           sqrt(se[4 * k + 3] / rows), amax);
    double *w = mu->nwraps ? worst_wrap : worst_straight;
    if (mx[4 * k] > w[0]) w[0] = mx[4 * k];
    if (amax > w[1]) w[1] = amax;
    if (mu->nwraps) {
      n_wrap++;
      if (sqrt(se[4 * k] / rows) < 1e-3) n_wrap_1mm++;
    }
  }
  printf("rows %d; straight-line muscles: max length error %.2e m, max moment-arm error %.2e m\n",
         rows, worst_straight[0], worst_straight[1]);
  printf("wrapped muscles (%d): max length error %.2e m, max moment-arm error %.2e m; %d below 1 mm RMS\n",
         n_wrap, worst_wrap[0], worst_wrap[1], n_wrap_1mm);
  printf("body poses: model.h vs this test's kinematics differ by at most %.2e\n", fk_diff);
  /* OpenSim's approximate cylinder spiral instead of the geodesic: lengths only */
  {
    PathSet *po = NULL;
    if (path_set_new(m, PATH_OPENSIM_CYLINDERS, &po, NULL, &he) != 0) fail_msg("%s", he.msg);
    double worst1 = 0, worst2 = 0;
    for (int r = 0; r < st.nrow; r++) {
      for (int c = 0; c < m->ncoords; c++) q[c] = st.data[(size_t)r * st.ncol + qcol[c]];
      if (path_eval_all(po, path_model_fk, mfk, q, 0, coords, l, NULL, NULL, NULL, work, &he) != 0)
        fail_msg("%s", he.msg);
      for (int k = 0; k < nm; k++) {
        double e = fabs(l[k] - len.data[(size_t)r * len.ncol + lcol[4 * k]]);
        int nw = m->muscles[k].nwraps;
        if (nw == 1 && e > worst1) worst1 = e;
        if (nw == 2 && e > worst2) worst2 = e;
      }
    }
    printf("OpenSim-style cylinder spiral: one-wrap muscles max length error %.2e m; two-wrap %.2e m\n", worst1, worst2);
    assert_true(worst1 < 2e-8);
    path_set_free(po);
  }
  assert_true(fk_diff < 1e-12);
  assert_true(worst_straight[0] < 1e-7);
  assert_true(worst_straight[1] < 1e-6);
  assert_true(worst_wrap[0] < 3e-3);
  hl_free(q), hl_free(work), hl_free(l), hl_free(arm), hl_free(se), hl_free(mx), hl_free(qcol), hl_free(lcol);
  hl_free(fa), hl_free(fb);
  path_model_fk_free(mfk);
  sto_free(&st), sto_free(&len);
  for (int i = 0; i < 3; i++) sto_free(&ma[i]);
  path_set_free(ps);
  osim_free(m);
}

/* Surrogates of the 40 right-leg MTUs over the six right-leg coordinates (model ranges), then
 * evaluated along the running trial against OpenSim's lengths and moment arms. */
static void test_path_surrogates_rajagopal(void **state) {
  (void)state;
  OsimModel *m = NULL;
  HlError oe = {0};
  if (osim_read_file(oracle_file(CASE04 "model/subject01_RRA_Adjusted.osim"), &m, &oe) != 0) fail_msg("osim: %s", oe.msg);
  PathSet *ps = NULL;
  HlError he = {0};
  if (path_set_new(m, 0, &ps, NULL, &he) != 0) fail_msg("%s", he.msg);
  const char *cn[6] = {"hip_flexion_r", "hip_adduction_r", "hip_rotation_r", "knee_angle_r",
                       "ankle_angle_r", "subtalar_angle_r"};
  int coords[6];
  double lo[6], hi[6];
  unsigned char strat[6] = {1, 0, 0, 1, 1, 0};
  for (int i = 0; i < 6; i++) {
    coords[i] = osim_find_coord(m, cn[i]);
    assert_true(coords[i] >= 0);
    lo[i] = m->coords[coords[i]].range[0];
    hi[i] = m->coords[coords[i]].range[1];
  }
  /* subtalar is locked at 0 in this model; sample +-20 deg around it */
  lo[5] = -20 * M_PI / 180, hi[5] = 20 * M_PI / 180;
  int muscles[40], nmus = 0;
  for (int k = 0; k < m->nmuscles; k++) {
    size_t n = strlen(m->muscles[k].name);
    if (n > 2 && strcmp(m->muscles[k].name + n - 2, "_r") == 0) muscles[nmus++] = k;
  }
  assert_int_equal(nmus, 40);
  double *q0 = hl_calloc((size_t)m->ncoords, sizeof(double));
  for (int c = 0; c < m->ncoords; c++) q0[c] = m->coords[c].default_value;
  PathFitSpec spec = {.n_coords = 6, .coords = coords, .lo = lo, .hi = hi, .stratified = strat,
                      .n_samples = 1500, .seed = 2024, .poly = path_poly_default_options()};
  static PathSurrogate sur[40];
  PathModelFk *mfk = NULL;
  if (path_model_fk_new(m, &mfk, &he) != 0) fail_msg("%s", he.msg);
  if (path_fit_model(ps, path_model_fk, mfk, q0, &spec, nmus, muscles, NULL, sur, &he) != 0)
    fail_msg("%s", he.msg);
  path_model_fk_free(mfk);
  /* along the trial */
  Sto st, len, ma[3];
  assert_int_equal(sto_read(oracle_file(CASE04 "input/cmc_states.sto"), &st), 0);
  assert_int_equal(sto_read(oracle_file(CASE04 "reference/cmc_MuscleAnalysis_Length.sto"), &len), 0);
  for (int i = 0; i < 3; i++) {
    char p[256];
    snprintf(p, sizeof p, "%sreference/cmc_MuscleAnalysis_MomentArm_%s.sto", oracle_file(CASE04), cn[i == 0 ? 0 : i + 2]);
    assert_int_equal(sto_read(p, &ma[i]), 0);
  }
  int qcol[6];
  for (int i = 0; i < 6; i++) {
    char lab[256];
    snprintf(lab, sizeof lab, "%s/%s/value", m->joints[m->coords[coords[i]].joint].name, cn[i]);
    qcol[i] = sto_col(&st, lab);
    assert_true(qcol[i] > 0);
  }
  double worst_fit_l = 0, worst_fit_d = 0, worst_traj_l = 0, worst_traj_d = 0;
  int max_order = 0, n_unmet = 0;
  printf("muscle            dof order  fit RMS l (m)  fit RMS d (m)  trial RMS l (m)  trial RMS d hip/knee/ankle (m)\n");
  for (int i = 0; i < nmus; i++) {
    const PathSurrogate *o = &sur[i];
    const char *name = m->muscles[o->muscle].name;
    double fd = 0;
    for (int u = 0; u < o->n_dof; u++) fd = fmax(fd, o->fit.rms_arm[u]);
    double se_l = 0, se_d[3] = {0, 0, 0};
    int lc = sto_col(&len, name), mc[3];
    for (int a = 0; a < 3; a++) mc[a] = sto_col(&ma[a], name);
    for (int r = 0; r < st.nrow; r++) {
      double qq[PATH_POLY_MAX_DOF], l, d[PATH_POLY_MAX_DOF];
      for (int u = 0; u < o->n_dof; u++)
        for (int c = 0; c < 6; c++)
          if (coords[c] == o->coord[u]) qq[u] = st.data[(size_t)r * st.ncol + qcol[c]];
      path_poly_eval(o->n_dof, o->fit.order, o->fit.coef, qq, &l, d);
      double e = l - len.data[(size_t)r * len.ncol + lc];
      se_l += e * e;
      for (int a = 0; a < 3; a++) { /* hip flexion, knee, ankle */
        int c = a == 0 ? coords[0] : coords[a + 2];
        double dv = 0;
        for (int u = 0; u < o->n_dof; u++)
          if (o->coord[u] == c) dv = d[u];
        double ed = dv - ma[a].data[(size_t)r * ma[a].ncol + mc[a]];
        se_d[a] += ed * ed;
      }
    }
    double tl = sqrt(se_l / st.nrow), td[3];
    for (int a = 0; a < 3; a++) td[a] = sqrt(se_d[a] / st.nrow);
    printf("%-16s  %d   %d      %.2e       %.2e       %.2e         %.2e %.2e %.2e\n", name, o->n_dof,
           o->fit.order, o->fit.rms_length, fd, tl, td[0], td[1], td[2]);
    worst_fit_l = fmax(worst_fit_l, o->fit.rms_length);
    worst_fit_d = fmax(worst_fit_d, fd);
    worst_traj_l = fmax(worst_traj_l, tl);
    worst_traj_d = fmax(worst_traj_d, fmax(td[0], fmax(td[1], td[2])));
    if (o->fit.order > max_order) max_order = o->fit.order;
    n_unmet += o->status != 0; /* order 9 kept without meeting the 3 mm thresholds */
  }
  /* the right-leg fits mirrored onto the left muscles, along the trial */
  double worst_left = 0;
  int nleft = 0;
  for (int i = 0; i < nmus; i++) {
    PathSurrogate left;
    if (path_surrogate_mirror(m, &sur[i], &left, &he) != 0) fail_msg("%s", he.msg);
    int lc = sto_col(&len, m->muscles[left.muscle].name);
    assert_true(lc > 0);
    int qc[PATH_POLY_MAX_DOF];
    for (int u = 0; u < left.n_dof; u++) {
      char lab[256];
      snprintf(lab, sizeof lab, "%s/%s/value", m->joints[m->coords[left.coord[u]].joint].name, m->coords[left.coord[u]].name);
      qc[u] = sto_col(&st, lab);
      assert_true(qc[u] > 0);
    }
    double se = 0;
    for (int r = 0; r < st.nrow; r++) {
      double qq[PATH_POLY_MAX_DOF], l;
      for (int u = 0; u < left.n_dof; u++) qq[u] = st.data[(size_t)r * st.ncol + qc[u]];
      path_poly_eval(left.n_dof, left.fit.order, left.fit.coef, qq, &l, NULL);
      double e = l - len.data[(size_t)r * len.ncol + lc];
      se += e * e;
    }
    worst_left = fmax(worst_left, sqrt(se / st.nrow));
    nleft++;
  }
  printf("mirrored onto the %d left MTUs: worst RMS length error along the trial %.2e m\n", nleft, worst_left);
  assert_true(worst_left < 3e-3);
  printf("surrogates: worst fit RMS %.2e m (length), %.2e m (moment arm); along the trial vs "
         "OpenSim %.2e m, %.2e m; highest order %d; %d muscles kept order 9 above the thresholds\n", worst_fit_l,
         worst_fit_d, worst_traj_l, worst_traj_d, max_order, n_unmet);
  assert_true(n_unmet <= 4);
  assert_true(worst_traj_l < 3e-3 && worst_traj_d < 3e-3);
  sto_free(&st), sto_free(&len);
  for (int i = 0; i < 3; i++) sto_free(&ma[i]);
  hl_free(q0);
  path_set_free(ps);
  osim_free(m);
}

/* Conditional points are on the path only inside their coordinate range; moving points follow
 * their functions (gait10dof18musc, case 01: rect_fem_r P2 conditional and P3 moving on the
 * knee angle; iliopsoas_r P3 conditional on hip flexion). */
static void test_path_conditional_and_moving_points(void **state) {
  (void)state;
  OsimModel *m = NULL;
  HlError oe = {0};
  if (osim_read_file(oracle_file("01_gait10dof18musc_walk/model/subject01.osim"), &m, &oe) != 0)
    fail_msg("osim: %s", oe.msg);
  PathSet *ps = NULL;
  HlError he = {0};
  if (path_set_new(m, 0, &ps, NULL, &he) != 0) fail_msg("%s", he.msg);
  int rf = osim_find_muscle(m, "rect_fem_r"), knee = osim_find_coord(m, "knee_angle_r");
  int hip = osim_find_coord(m, "hip_flexion_r"), pso = osim_find_muscle(m, "iliopsoas_r");
  assert_true(rf >= 0 && knee >= 0 && hip >= 0 && pso >= 0);
  const OsimMuscle *mu = &m->muscles[rf];
  const OsimPathPoint *p2 = &m->points[mu->first_point + 1], *p3 = &m->points[mu->first_point + 2];
  assert_int_equal(p2->kind, OSIM_POINT_CONDITIONAL);
  assert_int_equal(p3->kind, OSIM_POINT_MOVING);
  double *q = hl_calloc((size_t)m->ncoords, sizeof(double));
  PathFrame *fr = hl_malloc(sizeof(PathFrame) * (size_t)m->nbodies);
  PathVertex v[PATH_MAX_VERTICES];
  int nv;
  double l_ext, l_flex;
  q[knee] = -0.5; /* nearly straight knee: P2 off */
  assert_int_equal(fk_osim(m, q, fr), 0);
  assert_int_equal(path_length(ps, rf, fr, q, &l_ext, v, &nv, &he), 0);
  assert_int_equal(nv, mu->npoints - 1);
  for (int i = 0; i < nv; i++) assert_true(v[i].local[1] != p2->location[1] || v[i].body != p2->body);
  double x3 = osim_function_eval(p3->moving_fn[0], -0.5, NULL, NULL);
  double y3 = osim_function_eval(p3->moving_fn[1], -0.5, NULL, NULL);
  assert_true(fabs(v[1].local[0] - x3) < 1e-15 && fabs(v[1].local[1] - y3) < 1e-15);
  q[knee] = -2.0; /* deep flexion: P2 wraps the quadriceps round the femoral condyles */
  assert_int_equal(fk_osim(m, q, fr), 0);
  assert_int_equal(path_length(ps, rf, fr, q, &l_flex, v, &nv, &he), 0);
  assert_int_equal(nv, mu->npoints);
  assert_true(fabs(v[1].local[0] - p2->location[0]) < 1e-15);
  assert_true(l_flex > l_ext); /* knee flexion stretches rectus femoris */
  /* knee moment arm: path_eval_all (central differences with couplers) against wider ones */
  double *work = hl_malloc(sizeof(double) * path_eval_work(ps));
  double *l = hl_malloc(sizeof(double) * (size_t)m->nmuscles), *arm = hl_malloc(sizeof(double) * (size_t)m->nmuscles);
  double *vel = hl_malloc(sizeof(double) * (size_t)m->nmuscles), *qd = hl_calloc((size_t)m->ncoords, sizeof(double));
  q[knee] = -1.0;
  qd[knee] = 2.0;
  assert_int_equal(path_eval_all(ps, fk_osim, m, q, 1, &knee, l, arm, qd, vel, work, &he), 0);
  double lp, lm, h = 1e-4;
  q[knee] = -1.0 + h;
  fk_osim(m, q, fr);
  path_length(ps, rf, fr, q, &lp, NULL, NULL, &he);
  q[knee] = -1.0 - h;
  fk_osim(m, q, fr);
  path_length(ps, rf, fr, q, &lm, NULL, NULL, &he);
  assert_true(fabs(arm[rf] + (lp - lm) / (2 * h)) < 1e-8);
  assert_true(arm[rf] > 0.02 && arm[rf] < 0.08); /* knee extensor: positive moment arm */
  assert_true(fabs(vel[rf] + arm[rf] * 2.0) < 1e-12);
  /* iliopsoas P3 is active for hip flexion in [-90, 45] deg only */
  q[knee] = 0;
  q[hip] = 1.0;
  fk_osim(m, q, fr);
  path_length(ps, pso, fr, q, &lp, v, &nv, &he);
  assert_int_equal(nv, m->muscles[pso].npoints - 1);
  q[hip] = 0.2;
  fk_osim(m, q, fr);
  path_length(ps, pso, fr, q, &lp, v, &nv, &he);
  assert_int_equal(nv, m->muscles[pso].npoints);
  hl_free(q), hl_free(fr), hl_free(work), hl_free(l), hl_free(arm), hl_free(vel), hl_free(qd);
  path_set_free(ps);
  osim_free(m);
}

/* Bad input: unsupported wrap objects, a one-point path, a slack length longer than the path. */
static void test_path_bad_input_names_muscle_and_element(void **state) {
  (void)state;
  OsimModel *m = NULL;
  HlError oe = {0};
  if (osim_read_file(oracle_file("05_arm26_elbow_flex/model/arm26.osim"), &m, &oe) != 0)
    fail_msg("osim: %s", oe.msg);
  PathSet *ps = NULL;
  HlError he = {0};
  int skipped = 0;
  /* ellipsoids are supported; the same model with its ellipsoids turned into tori is not */
  assert_int_equal(path_set_new(m, 0, &ps, &skipped, &he), 0);
  assert_int_equal(skipped, 0);
  path_set_free(ps);
  {
    char *txt = read_all(oracle_file("05_arm26_elbow_flex/model/arm26.osim"));
    assert_non_null(txt);
    for (char *p = txt; (p = strstr(p, "WrapEllipsoid")) != NULL; p += 13) memcpy(p, "WrapTorus    ", 13);
    OsimModel *mt = NULL;
    assert_int_equal(osim_read_memory(txt, strlen(txt), "torus.osim", &mt, &oe), 0);
    assert_int_equal(path_set_new(mt, 0, &ps, NULL, &he), HL_ERR_UNSUPPORTED);
    assert_null(ps);
    assert_non_null(strstr(he.msg, "torus.osim:"));
    assert_non_null(strstr(he.msg, "muscle 'TRIlong' wraps over WrapTorus 'TRIlonghh', which is not supported"));
    assert_int_equal(path_set_new(mt, PATH_SKIP_UNSUPPORTED_WRAPS, &ps, &skipped, &he), 0);
    assert_int_equal(skipped, 2);
    path_set_free(ps);
    osim_free(mt);
    hl_free(txt);
  }
  /* an ellipsoid with a zero semi-axis */
  {
    int w = osim_find_wrap(m, "BIClonghh");
    assert_true(w >= 0);
    double keep = m->wraps[w].dimensions[1];
    m->wraps[w].dimensions[1] = 0;
    assert_int_equal(path_set_new(m, 0, &ps, NULL, &he), HL_ERR_INPUT);
    assert_non_null(strstr(he.msg, "WrapEllipsoid 'BIClonghh'"));
    assert_non_null(strstr(he.msg, "positive semi-axes"));
    m->wraps[w].dimensions[1] = keep;
  }
  /* slack length longer than every sampled path */
  assert_int_equal(path_set_new(m, PATH_SKIP_UNSUPPORTED_WRAPS, &ps, NULL, &he), 0);
  int elbow = osim_find_coord(m, "r_elbow_flex"), tri = osim_find_muscle(m, "TRIlong");
  assert_true(elbow >= 0 && tri >= 0);
  double lo = 0, hi = 2.0, *q0 = hl_calloc((size_t)m->ncoords, sizeof(double));
  PathFitSpec spec = {.n_coords = 1, .coords = &elbow, .lo = &lo, .hi = &hi, .n_samples = 50,
                      .seed = 1, .poly = path_poly_default_options()};
  PathSurrogate sur;
  double slack = 2.0;
  assert_int_equal(path_fit_model(ps, fk_osim, m, q0, &spec, 1, &tri, &slack, &sur, &he), HL_ERR_INPUT);
  assert_non_null(strstr(he.msg, "TRIlong"));
  assert_non_null(strstr(he.msg, "tendon_slack_length"));
  slack = 0.1;
  assert_int_equal(path_fit_model(ps, fk_osim, m, q0, &spec, 1, &tri, &slack, &sur, &he), 0);
  assert_int_equal(sur.n_dof, 1);
  assert_int_equal(sur.coord[0], elbow);
  path_set_free(ps);
  hl_free(q0);
  /* a pose that is not finite */
  {
    PathModelFk *fk = NULL;
    assert_int_equal(path_model_fk_new(m, &fk, &he), 0);
    assert_int_equal(path_set_new(m, PATH_SKIP_UNSUPPORTED_WRAPS, &ps, NULL, &he), 0);
    double *qn = hl_calloc((size_t)m->ncoords, sizeof(double));
    double *work = hl_malloc(sizeof(double) * path_eval_work(ps)), l[6];
    qn[elbow] = NAN;
    assert_int_equal(path_eval_all(ps, path_model_fk, fk, qn, 0, NULL, l, NULL, NULL, NULL, work, &he), HL_ERR_NUMERIC);
    assert_non_null(strstr(he.msg, "not finite"));
    hl_free(qn), hl_free(work);
    path_set_free(ps);
    path_model_fk_free(fk);
  }
  /* allocation failures: a clean error and no leak, for every allocation */
  for (long k = 1; k < 8; k++) {
    hl_alloc_fail_at(k);
    int st = path_set_new(m, PATH_SKIP_UNSUPPORTED_WRAPS, &ps, NULL, &he);
    hl_alloc_fail_at(0);
    if (st == 0) {
      path_set_free(ps);
      break;
    }
    assert_null(ps);
    assert_non_null(strstr(he.msg, "out of memory"));
  }
  /* a path whose points coincide: zero length, named */
  {
    PathModelFk *fk = NULL;
    assert_int_equal(path_model_fk_new(m, &fk, &he), 0);
    int bra = osim_find_muscle(m, "BRA");
    OsimPathPoint *p0 = &m->points[m->muscles[bra].first_point], *p1 = p0 + 1;
    OsimPathPoint keep = *p1;
    p1->body = p0->body;
    memcpy(p1->location, p0->location, sizeof p1->location);
    assert_int_equal(path_set_new(m, 0, &ps, NULL, &he), 0);
    double *qz = hl_calloc((size_t)m->ncoords, sizeof(double)), lz;
    PathFrame *fz = hl_calloc((size_t)m->nbodies, sizeof *fz);
    assert_int_equal(path_model_fk(fk, qz, fz), 0);
    assert_int_equal(path_length(ps, bra, fz, qz, &lz, NULL, NULL, &he), HL_ERR_NUMERIC);
    assert_non_null(strstr(he.msg, "muscle 'BRA' has path length 0 m"));
    assert_non_null(strstr(he.msg, "arm26.osim:"));
    *p1 = keep;
    hl_free(qz), hl_free(fz);
    path_set_free(ps);
    path_model_fk_free(fk);
  }
  /* a path with a single point */
  m->muscles[tri].npoints = 1;
  assert_int_equal(path_set_new(m, PATH_SKIP_UNSUPPORTED_WRAPS, &ps, NULL, &he), HL_ERR_INPUT);
  assert_non_null(strstr(he.msg, "TRIlong"));
  assert_non_null(strstr(he.msg, "1 path point"));
  osim_free(m);
}

/* Surrogates of arm26 (cylinder wraps kept, ellipsoids skipped) saved and loaded back; another
 * setting misses the cache; a damaged file is an error naming its line. */
static void test_path_surrogate_cache_roundtrip(void **state) {
  (void)state;
  OsimModel *m = NULL;
  HlError oe = {0};
  if (osim_read_file(oracle_file("05_arm26_elbow_flex/model/arm26.osim"), &m, &oe) != 0) fail_msg("%s", oe.msg);
  PathSet *ps = NULL;
  PathModelFk *fk = NULL;
  HlError he = {0};
  assert_int_equal(path_set_new(m, PATH_SKIP_UNSUPPORTED_WRAPS, &ps, NULL, &he), 0);
  if (path_model_fk_new(m, &fk, &he) != 0) fail_msg("%s", he.msg);
  int coords[2] = {osim_find_coord(m, "r_shoulder_elev"), osim_find_coord(m, "r_elbow_flex")};
  double lo[2] = {-0.5, 0.0}, hi[2] = {1.5, 2.2}, *q0 = hl_calloc((size_t)m->ncoords, sizeof(double));
  PathFitSpec spec = {.n_coords = 2, .coords = coords, .lo = lo, .hi = hi, .n_samples = 300,
                      .seed = 5, .poly = path_poly_default_options()};
  int mus[6];
  for (int k = 0; k < 6; k++) mus[k] = k;
  assert_int_equal(m->nmuscles, 6);
  static PathSurrogate a[6], b[6];
  if (path_fit_model(ps, path_model_fk, fk, q0, &spec, 6, mus, NULL, a, &he) != 0) fail_msg("%s", he.msg);
  uint64_t key, key2;
  assert_int_equal(path_fit_key(m, &spec, q0, &key, &he), 0);
  char path[] = "/tmp/hypoload_cache_XXXXXX";
  int fd = mkstemp(path);
  assert_true(fd >= 0);
  close(fd);
  assert_int_equal(path_surrogates_save(path, key, m, 6, a, &he), 0);
  assert_int_equal(path_surrogates_load(path, key, m, 6, b, &he), 0);
  for (int i = 0; i < 6; i++) {
    assert_int_equal(a[i].muscle, b[i].muscle);
    assert_int_equal(a[i].n_dof, b[i].n_dof);
    assert_int_equal(a[i].fit.order, b[i].fit.order);
    for (int u = 0; u < a[i].n_dof; u++) assert_int_equal(a[i].coord[u], b[i].coord[u]);
    for (int c = 0; c < a[i].fit.n_coef; c++) assert_true(a[i].fit.coef[c] == b[i].fit.coef[c]);
    assert_true(a[i].fit.rms_length == b[i].fit.rms_length);
  }
  spec.seed = 6;
  assert_int_equal(path_fit_key(m, &spec, q0, &key2, &he), 0);
  assert_true(key2 != key);
  assert_int_equal(path_surrogates_load(path, key2, m, 6, b, &he), 1);
  assert_int_equal(path_surrogates_load("/nonexistent/cache.txt", key, m, 6, b, &he), 1);
  /* damage the third line */
  FILE *f = fopen(path, "r+");
  char text[65536];
  size_t n = fread(text, 1, sizeof text - 1, f);
  text[n] = 0;
  char *l3 = strchr(strchr(text, '\n') + 1, '\n') + 1;
  memcpy(l3, "nosuchmuscle", 12);
  rewind(f);
  fwrite(text, 1, n, f);
  fclose(f);
  assert_int_equal(path_surrogates_load(path, key, m, 6, b, &he), HL_ERR_SYNTAX);
  assert_non_null(strstr(he.msg, ":3: malformed"));
  unlink(path);
  hl_free(q0);
  path_model_fk_free(fk);
  path_set_free(ps);
  osim_free(m);
}

/* Path point forces (Rajagopal model, wrapped and straight muscles): zero net force and moment,
 * and their virtual work over a knee or hip motion equals tension x moment arm. */
static void test_path_point_forces_do_the_right_work(void **state) {
  (void)state;
  OsimModel *m = NULL;
  HlError oe = {0};
  if (osim_read_file(oracle_file(CASE04 "model/subject01_RRA_Adjusted.osim"), &m, &oe) != 0) fail_msg("%s", oe.msg);
  PathSet *ps = NULL;
  PathModelFk *fk = NULL;
  HlError he = {0};
  assert_int_equal(path_set_new(m, 0, &ps, NULL, &he), 0);
  if (path_model_fk_new(m, &fk, &he) != 0) fail_msg("%s", he.msg);
  double *q = hl_calloc((size_t)m->ncoords, sizeof(double));
  int knee = osim_find_coord(m, "knee_angle_r"), hip = osim_find_coord(m, "hip_flexion_r");
  q[knee] = 0.6, q[hip] = 0.4;
  path_apply_couplers(m, q);
  PathFrame *fr = hl_malloc(sizeof(PathFrame) * (size_t)m->nbodies);
  PathFrame *fp = hl_malloc(sizeof(PathFrame) * (size_t)m->nbodies);
  PathFrame *fm = hl_malloc(sizeof(PathFrame) * (size_t)m->nbodies);
  double *work = hl_malloc(sizeof(double) * path_eval_work(ps));
  double *l = hl_malloc(sizeof(double) * (size_t)m->nmuscles), *arm = hl_malloc(sizeof(double) * (size_t)m->nmuscles * 2);
  int coords[2] = {hip, knee};
  assert_int_equal(path_eval_all(ps, path_model_fk, fk, q, 2, coords, l, arm, NULL, NULL, work, &he), 0);
  path_model_fk(fk, q, fr);
  const char *names[] = {"recfem_r", "gasmed_r", "vaslat_r", "bflh_r", "glmax1_r", "semiten_r"};
  const double T = 1000.0, h = 1e-6;
  for (size_t i = 0; i < sizeof names / sizeof *names; i++) {
    int k = osim_find_muscle(m, names[i]);
    PathVertex v[PATH_MAX_VERTICES];
    int nv;
    double len, F[3 * PATH_MAX_VERTICES];
    assert_int_equal(path_length(ps, k, fr, q, &len, v, &nv, &he), 0);
    path_point_forces(v, nv, T, F);
    double net[3] = {0, 0, 0}, mom[3] = {0, 0, 0};
    for (int j = 0; j < nv; j++)
      for (int a = 0; a < 3; a++) {
        net[a] += F[3 * j + a];
        int b = (a + 1) % 3, c = (a + 2) % 3;
        mom[a] += v[j].ground[b] * F[3 * j + c] - v[j].ground[c] * F[3 * j + b];
      }
    for (int a = 0; a < 3; a++) {
      NEAR(net[a], 0.0, 1e-9);
      NEAR(mom[a], 0.0, 1e-9);
    }
    /* virtual work: sum F . d(point fixed in its body)/dq = T * moment arm */
    for (int c = 0; c < 2; c++) {
      double *qq = hl_malloc(sizeof(double) * (size_t)m->ncoords);
      memcpy(qq, q, sizeof(double) * (size_t)m->ncoords);
      qq[coords[c]] = q[coords[c]] + h;
      path_apply_couplers(m, qq);
      path_model_fk(fk, qq, fp);
      qq[coords[c]] = q[coords[c]] - h;
      path_apply_couplers(m, qq);
      path_model_fk(fk, qq, fm);
      hl_free(qq);
      double vw = 0;
      for (int j = 0; j < nv; j++) {
        const PathFrame *A = &fp[v[j].body], *B = &fm[v[j].body];
        for (int a = 0; a < 3; a++) {
          double pa = A->p[a], pb = B->p[a];
          for (int e = 0; e < 3; e++) pa += A->R[3 * a + e] * v[j].local[e], pb += B->R[3 * a + e] * v[j].local[e];
          vw += F[3 * j + a] * (pa - pb) / (2 * h);
        }
      }
      if (fabs(vw - T * arm[2 * k + c]) > 1e-4 * T * fmax(1e-3, fabs(arm[2 * k + c])))
        fail_msg("%s about %s: virtual work %.8g N m vs T x moment arm %.8g N m", names[i],
                 m->coords[coords[c]].name, vw, T * arm[2 * k + c]);
    }
  }
  hl_free(q), hl_free(fr), hl_free(fp), hl_free(fm), hl_free(work), hl_free(l), hl_free(arm);
  path_model_fk_free(fk);
  path_set_free(ps);
  osim_free(m);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_path_rajagopal_matches_opensim),
      cmocka_unit_test(test_path_surrogates_rajagopal),
      cmocka_unit_test(test_path_conditional_and_moving_points),
      cmocka_unit_test(test_path_bad_input_names_muscle_and_element),
      cmocka_unit_test(test_path_surrogate_cache_roundtrip),
      cmocka_unit_test(test_path_point_forces_do_the_right_work),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
