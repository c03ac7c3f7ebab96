/* knee_knot.c: evidence for the crop-window stall of case 01 (docs/TRACKING.md "Spline knots").
 * Usage (from the project root): knee_knot [T [KNOT [EPS]]]
 *   (defaults 0.6829 s, -0.174533 rad, EPS = TRACK_FN_SMOOTH, the tracking's smoothing width)
 *
 * 1. For every spline transform function of knee_r: the one-sided limits of f, f', f'', f'''
 *    at each interior knot, from the fitted pieces (double evaluator) and from the graph
 *    (model_fn with automatic differentiation), exact and smoothed (model_fn_smooth).
 * 2. Inverse dynamics of the model at the IK pose of time T with knee_angle_r moved to
 *    KNOT + delta: the generalized forces and their derivative with respect to knee_angle_r
 *    by automatic differentiation and by central differences, on both sides of the knot. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hypoload/data.h"
#include "hypoload/model.h"
#include "hypoload/track.h"

#define CASE "../shared/oracle/01_gait10dof18musc_walk/"

/* f, f', f'' from the graph and f''' by AD of f'' */
static SxFunc *fn_func(const OsimFunction *f, double eps) {
  SxGraph *g = sx_graph_new();
  Sx x = sx_sym(g, "x"), o[4];
  model_fn_smooth(f, eps, x, &o[0], &o[1], &o[2]);
  sx_gradient(o[2], 1, &x, &o[3]);
  SxVec in = {"x", 1, &x}, out = {"f", 4, o};
  HlError se;
  SxFunc *F = sx_func_new("f", 1, &in, 1, &out, &se);
  sx_graph_free(g);
  if (!F) fprintf(stderr, "%s\n", se.msg);
  return F;
}

static void fn_eval(const SxFunc *F, double x, double o[4]) {
  double w[4096];
  if (sx_func_work(F) > 4096) exit(3);
  const double *in[1] = {&x};
  double *out[1] = {o};
  sx_func_eval(F, in, out, w);
}

int main(int argc, char **argv) {
  double T = argc > 1 ? atof(argv[1]) : 0.6829, knot = argc > 2 ? atof(argv[2]) : -0.174533;
  double eps = argc > 3 ? atof(argv[3]) : TRACK_FN_SMOOTH;
  OsimModel *m = NULL;
  HlError oe;
  if (osim_read_file(CASE "model/subject01.osim", &m, &oe)) return fprintf(stderr, "%s\n", oe.msg), 1;
  int jk = osim_find_joint(m, "knee_r");
  printf("1. knee_r transform functions: one-sided limits at interior knots\n");
  for (int k = 0; k < 6; k++) {
    const OsimFunction *f = m->joints[jk].axes[k].fn;
    if (!f) continue;
    const OsimFunction *s = f->kind == OSIM_FN_MULTIPLIER ? f->inner : f;
    double sc = f->kind == OSIM_FN_MULTIPLIER ? f->scale : 1;
    if (s->kind != OSIM_FN_SIMM_SPLINE) continue;
    printf("axis %d (%s, scale %g), %d knots\n", k, k < 3 ? "rotation" : "translation", sc, s->n);
    printf("  %10s %11s %11s %11s %11s | %11s %11s %11s %11s\n", "knot", "df(-+)", "df'", "df''", "f'''-", "f'''+",
           "AD f'''-", "AD f'''+", "smooth df'''");
    SxFunc *E = fn_func(f, 0), *S = fn_func(f, eps);
    for (int i = 1; i < s->n - 1; i++) {
      double h = s->x[i] - s->x[i - 1];
      /* left piece at its right end vs right piece at its start */
      double vl = s->y[i - 1] + h * (s->b[i - 1] + h * (s->c[i - 1] + h * s->d[i - 1]));
      double gl = s->b[i - 1] + h * (2 * s->c[i - 1] + 3 * h * s->d[i - 1]);
      double hl = 2 * s->c[i - 1] + 6 * h * s->d[i - 1];
      double ol[4], or_[4], sl[4], sr[4], dx = 1e-9;
      fn_eval(E, s->x[i] - dx, ol);
      fn_eval(E, s->x[i] + dx, or_);
      fn_eval(S, s->x[i] - dx, sl);
      fn_eval(S, s->x[i] + dx, sr);
      printf("  %10.6f %11.3e %11.3e %11.3e %11.4f %11.4f | %11.4f %11.4f %11.3e\n", s->x[i],
             sc * (s->y[i] - vl), sc * (s->b[i] - gl), sc * (2 * s->c[i] - hl), sc * 6 * s->d[i - 1], sc * 6 * s->d[i],
             ol[3], or_[3], sr[3] - sl[3]);
    }
    /* largest differences smoothed - exact over the knee's range */
    double e[3] = {0};
    for (double x = -2.0944; x <= 0.1745; x += 1e-4) {
      double a[4], b[4];
      fn_eval(E, x, a);
      fn_eval(S, x, b);
      for (int r = 0; r < 3; r++) e[r] = fmax(e[r], fabs(a[r] - b[r]));
    }
    printf("  smoothing %g rad: max |diff| f %.3e m, f' %.3e m/rad, f'' %.3e m/rad^2 over [-120, 10] deg\n", eps, e[0], e[1], e[2]);
    sx_func_free(E);
    sx_func_free(S);
  }

  /* 2. inverse dynamics across the knot */
  DataTable *ik = NULL;
  HlError de;
  if (data_table_read(CASE "reference/IK/subject01_walk_IK.mot", NULL, &ik, &de)) return fprintf(stderr, "%s\n", de.msg), 1;
  size_t r = 1;
  while (r + 2 < ik->nrows && ik->time[r] < T) r++;
  int n = m->ncoords, ck = -1;
  double q[64], qd[64], qdd[64];
  for (int c = 0; c < n; c++) {
    long col = data_table_find(ik, m->coords[c].name);
    if (col < 0) return fprintf(stderr, "no column %s\n", m->coords[c].name), 1;
    const double *y = data_table_col(ik, (size_t)col), *t = ik->time;
    double h = t[r + 1] - t[r];
    q[c] = y[r];
    qd[c] = (y[r + 1] - y[r - 1]) / (t[r + 1] - t[r - 1]);
    qdd[c] = (y[r + 1] - 2 * y[r] + y[r - 1]) / (h * h);
    if (!strcmp(m->coords[c].name, "knee_angle_r")) ck = c;
  }
  printf("\n2. inverse dynamics at the IK pose of t = %.4f s, knee_angle_r moved to the knot %.6f + delta\n",
         ik->time[r], knot);
  printf("   (IK knee_angle_r there %.5f rad, knee speed %.3f rad/s, knee acceleration %.2f rad/s^2)\n", q[ck], qd[ck], qdd[ck]);
  ModelTree *t = NULL;
  HlError me;
  if (model_tree_new(m, &t, &me)) return fprintf(stderr, "%s\n", me.msg), 1;
  for (int pass = 0; pass < 2; pass++) {
    t->fn_smooth = pass ? eps : 0;
    SxFunc *F = model_id_func_new(t, 0, NULL, &me);
    if (!F) return fprintf(stderr, "%s\n", me.msg), 1;
    HlError se;
    SxFunc *J = sx_func_jacobian(F, 0, 0, &se);
    if (!J) return fprintf(stderr, "%s\n", se.msg), 1;
    const SxCsc *sp = sx_func_out_sparsity(J, 0);
    double *w = malloc((sx_func_work(F) + sx_func_work(J)) * sizeof *w), grav[3] = {0, -9.80665, 0};
    double *jac = malloc((sp->nnz + 1) * sizeof *jac);
    SxFunc *Hf = sx_func_hessian(F, 0, 0, &se);
    if (!Hf) return fprintf(stderr, "%s\n", se.msg), 1;
    printf("%s model functions (fn_smooth = %g rad): ID tape %u instructions, Jacobian %u, Hessian %u\n",
           pass ? "smoothed" : "exact", t->fn_smooth, sx_func_n_instr(F), sx_func_n_instr(J), sx_func_n_instr(Hf));
    sx_func_free(Hf);
    printf("   %10s %12s %12s %12s %12s %12s\n", "delta", "tau_knee", "dtau_hip/dq", "(FD)", "dtau_knee/dq", "(FD)");
    int ch = -1;
    for (int c = 0; c < n; c++)
      if (!strcmp(m->coords[c].name, "hip_flexion_r")) ch = c;
    const double deltas[] = {-2e-2, -5e-3, -1e-3, -1e-4, -1e-6, 1e-6, 1e-4, 1e-3, 5e-3, 2e-2};
    for (size_t i = 0; i < sizeof deltas / sizeof *deltas; i++) {
      double tau[64], tp[64], tm[64], hfd = 1e-7;
      q[ck] = knot + deltas[i];
      const double *in[5] = {q, qd, qdd, grav, NULL};
      double *out[2] = {tau, NULL};
      sx_func_eval(F, in, out, w);
      double *jo[1] = {jac};
      sx_func_eval(J, in, jo, w);
      double jh = 0, jkk = 0;
      for (uint32_t p = sp->colptr[ck]; p < sp->colptr[ck + 1]; p++) {
        if ((int)sp->row[p] == ch) jh = jac[p];
        if ((int)sp->row[p] == ck) jkk = jac[p];
      }
      q[ck] = knot + deltas[i] + hfd;
      out[0] = tp;
      sx_func_eval(F, in, out, w);
      q[ck] = knot + deltas[i] - hfd;
      out[0] = tm;
      sx_func_eval(F, in, out, w);
      printf("   %10.1e %12.6f %12.6f %12.6f %12.6f %12.6f\n", deltas[i], tau[ck], jh, (tp[ch] - tm[ch]) / (2 * hfd), jkk,
             (tp[ck] - tm[ck]) / (2 * hfd));
    }
    free(w);
    free(jac);
    sx_func_free(J);
    sx_func_free(F);
  }
  model_tree_free(t);
  data_table_free(ik);
  osim_free(m);
  return 0;
}
