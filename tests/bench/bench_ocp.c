/* bench_ocp.c: the chain-tracking OCP of ../shared/bench/OCP.md, built exactly as defined there
 * (variables, order, cost, bounds, guess, IPOPT options) and solved; prints OCP.md's line.
 *
 *   bench_ocp [-n links] [-N intervals] [--gen [--cache DIR]] [--label text] [--opt key=value]...
 *
 * --gen compiles the per-point functions (not the whole NLP) to C; --opt adds an IPOPT option
 * (the second, labelled run of OCP.md, e.g. linear-solver settings). */
#include <math.h>
#include <stdio.h>
#include <sys/resource.h>
#include <stdlib.h>
#include <string.h>

#include "hypoload/arena.h"
#include "hypoload/ocp.h"
#include "nlp_impl.h" /* nlp_now: the same monotonic clock as the solver's timings */

#define LINK_L 0.4
#define LINK_M 3.0
#define GRAV 9.81

/* Inverse dynamics of the planar chain (CHAIN.md): relative joint angles q, rates qd,
 * accelerations qdd -> joint torques tau. Forward pass for absolute kinematics and centre-of-mass
 * accelerations, backward pass accumulating child forces and moments. */
static void chain_id(SxGraph *g, int n, const Sx *q, const Sx *qd, const Sx *qdd, Sx *tau) {
  const double L = LINK_L, m = LINK_M, I = m * L * L / 12;
  Sx *th = hl_malloc(sizeof(Sx) * (size_t)n), *al = hl_malloc(sizeof(Sx) * (size_t)n);
  Sx *ax = hl_malloc(sizeof(Sx) * (size_t)n), *ay = hl_malloc(sizeof(Sx) * (size_t)n);
  Sx zero = sx_num(g, 0), ang = zero, om = zero, acc = zero, jx = zero, jy = zero;
  for (int i = 0; i < n; i++) {
    ang = sx_add(ang, q[i]);
    om = sx_add(om, qd[i]);
    acc = sx_add(acc, qdd[i]);
    Sx c = sx_cos(ang), s = sx_sin(ang), om2 = sx_sq(om);
    Sx tx = sx_add(sx_mul(s, acc), sx_mul(c, om2)); /* tangential + centripetal, x part */
    Sx ty = sx_sub(sx_mul(c, acc), sx_mul(s, om2));
    ax[i] = sx_sub(jx, sx_mulc(tx, L / 2));
    ay[i] = sx_add(jy, sx_mulc(ty, L / 2));
    jx = sx_sub(jx, sx_mulc(tx, L));
    jy = sx_add(jy, sx_mulc(ty, L));
    th[i] = ang;
    al[i] = acc;
  }
  Sx fx = zero, fy = zero, M = zero;
  for (int i = n - 1; i >= 0; i--) {
    Sx c = sx_cos(th[i]), s = sx_sin(th[i]), ayg = sx_addc(ay[i], GRAV);
    Sx t = sx_mulc(al[i], I);
    t = sx_add(t, sx_mulc(sx_mul(c, ayg), L / 2 * m));
    t = sx_sub(t, sx_mulc(sx_mul(s, ax[i]), L / 2 * m));
    t = sx_add(t, sx_mulc(sx_sub(sx_mul(c, fy), sx_mul(s, fx)), L));
    M = sx_add(M, t);
    tau[i] = M;
    fx = sx_add(fx, sx_mulc(ax[i], m));
    fy = sx_add(fy, sx_mulc(ayg, m));
  }
  hl_free(th);
  hl_free(al);
  hl_free(ax);
  hl_free(ay);
}

static double qref(int i, double t) { return 0.2 * sin(2 * M_PI * t + 0.4 * i); }
static double qdref(int i, double t) { return 0.4 * M_PI * cos(2 * M_PI * t + 0.4 * i); }

static double loadavg(void) {
  double l = -1;
  FILE *f = fopen("/proc/loadavg", "r");
  if (f) {
    if (fscanf(f, "%lf", &l) != 1) l = -1;
    fclose(f);
  }
  return l;
}

int main(int argc, char **argv) {
  int n = 10, N = 50, gen = 0;
  const char *label = "", *cache = NULL;
  NlpOption opts[32] = {{"tol", "1e-8"}, {"linear_solver", "mumps"}};
  int nopt = 2;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "-n") && i + 1 < argc) n = atoi(argv[++i]);
    else if (!strcmp(argv[i], "-N") && i + 1 < argc) N = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--gen")) gen = 1;
    else if (!strcmp(argv[i], "--label") && i + 1 < argc) label = argv[++i];
    else if (!strcmp(argv[i], "--cache") && i + 1 < argc) cache = argv[++i];
    else if (!strcmp(argv[i], "--opt") && i + 1 < argc && nopt < 32) {
      char *kv = argv[++i], *eq = strchr(kv, '=');
      if (!eq) {
        fprintf(stderr, "bench_ocp: --opt expects key=value\n");
        return 1;
      }
      *eq = 0;
      opts[nopt++] = (NlpOption){kv, eq + 1};
    } else {
      fprintf(stderr, "usage: bench_ocp [-n links] [-N intervals] [--gen] [--label s] "
                      "[--opt key=value]...\n");
      return 1;
    }
  }
  if (n < 1 || n > 200 || N < 1) {
    fprintf(stderr, "bench_ocp: expected 1 <= n <= 200 and N >= 1\n");
    return 1;
  }
  double t_build = nlp_now(), c_build = nlp_cpu_now();
  SxGraph *g = sx_graph_new();
  HlError err = {0};
  OcpProblem *O = ocp_new(g, 2 * n, 2 * n, 0, n, NULL, NULL, &err);
  if (!O) {
    fprintf(stderr, "bench_ocp: %s\n", err.msg);
    return 3;
  }
  const OcpSyms *S = ocp_sym(O);
  const Sx *q = S->x, *qd = S->x + n, *qdd = S->u, *tau = S->u + n, *ref = S->d;
  /* dynamics: d/dt (q, qd) = (qd, qdd) */
  Sx *f = hl_malloc(sizeof(Sx) * (size_t)(2 * n)), *id = hl_malloc(sizeof(Sx) * (size_t)n);
  for (int i = 0; i < n; i++) {
    f[i] = qd[i];
    f[n + i] = qdd[i];
  }
  ocp_set_dynamics_explicit(O, f);
  /* path: ID(q, qd, qdd) - tau = 0 at mesh points */
  chain_id(g, n, q, qd, qdd, id);
  for (int i = 0; i < n; i++) id[i] = sx_sub(id[i], tau[i]);
  ocp_add_path(O, n, id, NULL, NULL, NULL, "id");
  /* cost: h * [sum (q - qref)^2 + 1e-4 sum tau^2 + 1e-3 sum qdd^2] at mesh points */
  Sx *terms = hl_malloc(sizeof(Sx) * (size_t)(3 * n));
  for (int i = 0; i < n; i++) {
    terms[i] = sx_sq(sx_sub(q[i], ref[i]));
    terms[n + i] = sx_mulc(sx_sq(tau[i]), 1e-4);
    terms[2 * n + i] = sx_mulc(sx_sq(qdd[i]), 1e-3);
  }
  ocp_set_lagrange(O, sx_sum(g, (uint32_t)(3 * n), terms), OCP_QUAD_MESH);
  double *xl = hl_malloc(sizeof(double) * (size_t)(2 * n)), *xu = hl_malloc(sizeof(double) * (size_t)(2 * n));
  double *ul = hl_malloc(sizeof(double) * (size_t)(2 * n)), *uu = hl_malloc(sizeof(double) * (size_t)(2 * n));
  for (int i = 0; i < n; i++) {
    xl[i] = -M_PI;
    xu[i] = M_PI;
    xl[n + i] = -20;
    xu[n + i] = 20;
    ul[i] = -500;
    uu[i] = 500;
    ul[n + i] = -5000;
    uu[n + i] = 5000;
  }
  ocp_bound_x(O, xl, xu);
  ocp_bound_u(O, ul, uu);
  ocp_set_time(O, 0, 1);
  ocp_set_scaling(O, 0, NULL, NULL, NULL, 1); /* OCP.md: no scaling beyond IPOPT's own */
  if (ocp_transcribe(O, N, 3)) {
    fprintf(stderr, "bench_ocp: %s\n", ocp_error(O));
    return 3;
  }
  SxCodegenOpts cg = {.cache_dir = cache};
  if (gen && ocp_codegen(O, &cg) != 0) {
    fprintf(stderr, "bench_ocp: code generation: %s\n", ocp_error(O));
    return 3;
  }
  double build_s = nlp_now() - t_build, build_cpu = nlp_cpu_now() - c_build;
  struct rusage ru;
  getrusage(RUSAGE_CHILDREN, &ru); /* the C compiler's CPU time */
  double cc_cpu = (double)ru.ru_utime.tv_sec + 1e-6 * (double)ru.ru_utime.tv_usec +
                  (double)ru.ru_stime.tv_sec + 1e-6 * (double)ru.ru_stime.tv_usec;
  /* data and guess at the state points */
  int np = ocp_n_points(O);
  double *tt = hl_malloc(sizeof(double) * (size_t)np);
  double *xg = hl_malloc(sizeof(double) * (size_t)np * (size_t)(2 * n));
  double *dv = hl_malloc(sizeof(double) * (size_t)n);
  for (int p = 0; p < np; p++) {
    double t = ocp_point_time(O, p);
    tt[p] = t;
    for (int i = 0; i < n; i++) {
      dv[i] = qref(i, t);
      xg[(size_t)p * 2 * n + i] = qref(i, t);
      xg[(size_t)p * 2 * n + n + i] = qdref(i, t);
    }
    ocp_set_data(O, p, dv);
  }
  NlpProblem *P = ocp_nlp(O);
  double *z = hl_malloc(sizeof(double) * (size_t)nlp_n(P));
  ocp_guess(O, np, tt, xg, NULL, NULL, z); /* controls: 0 (inside their bounds) */
  double load0 = loadavg();
  OcpSolution sol;
  NlpSolveOptions so = {.options = opts, .n_options = nopt};
  int st = ocp_solve(O, z, &so, &sol);
  double wall = sol.nlp.wall_s;
  printf("ocp n=%d N=%d vars=%d cons=%d iters=%d status=%s cost=%.10f wall_s=%.3f "
         "s_per_iter=%.4f eval_fraction=%.3f\n",
         n, N, nlp_n(P), nlp_m(P), sol.nlp.iter, st == NLP_CONVERGED ? "converged" : nlp_status_name(st),
         sol.obj, wall, sol.nlp.iter > 0 ? wall / sol.nlp.iter : 0, wall > 0 ? sol.nlp.eval_s / wall : 0);
  printf("# n=%d N=%d %s%sbuild_s=%.3f build_cpu_s=%.3f cc_cpu_s=%.2f (graphs, point functions, "
         "derivative tapes%s, sparsity) cpu_s=%.3f cpu_s_per_iter=%.4f eval_cpu_fraction=%.3f jac_nnz=%d "
         "hess_nnz=%d load=%.2f/%.2f\n",
         n, N, label, *label ? " " : "", build_s, build_cpu, cc_cpu, gen ? ", C code" : "", sol.nlp.cpu_s,
         sol.nlp.iter > 0 ? sol.nlp.cpu_s / sol.nlp.iter : 0,
         sol.nlp.cpu_s > 0 ? sol.nlp.eval_cpu_s / sol.nlp.cpu_s : 0, nlp_jac_nnz(P),
         nlp_hess_nnz(P), load0, loadavg());
  ocp_solution_free(&sol);
  ocp_free(O);
  sx_graph_free(g);
  hl_free(f);
  hl_free(id);
  hl_free(terms);
  hl_free(xl);
  hl_free(xu);
  hl_free(ul);
  hl_free(uu);
  hl_free(tt);
  hl_free(xg);
  hl_free(dv);
  hl_free(z);
  return st == NLP_CONVERGED ? 0 : 2;
}
