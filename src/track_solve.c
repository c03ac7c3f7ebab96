/* track_solve.c: the transcribed problem, its guesses, the IPOPT solves and their diagnostics. */
#include "track_impl.h"

#include "hypoload/results.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The three largest constraint violations of the returned point, by name (track_check_rows).
 * Values are those of the scaled NLP rows. */
static void worst_rows(const Build *b, OcpProblem *O, const OcpSolution *sol, char *buf, size_t len) {
  TrackFinding f[3];
  int nf = track_check_rows(b, O, sol, 0, f, 3);
  size_t off = 0;
  buf[0] = 0;
  for (int t = 0; t < nf; t++) {
    int w = snprintf(buf + off, len - off, "%s%s at interval %d: %.3g", t ? "; " : "", f[t].name, f[t].interval, f[t].value);
    if (w < 0 || (size_t)w >= len - off) break;
    off += (size_t)w;
  }
}

/* The variable with the largest stationarity residual |df/dz + J^T lambda| among those strictly
 * inside their bounds (where no bound multiplier can balance it): where a solve that stalls
 * on dual infeasibility is stuck. Scaled NLP values. */
/* The kept solution into r (TrackResult.sol_*), for a warm start on another mesh. */
static int keep_solution(const OcpSolution *sol, TrackResult *r, HlError *err) {
  int npts = sol->N * sol->d + 1;
  Arena *A = &r->arena;
  r->sol_npts = npts, r->sol_nu = sol->nu, r->sol_np = sol->np;
  r->sol_t = arena_calloc(A, (size_t)npts, sizeof(double));
  r->sol_x = arena_calloc(A, (size_t)npts * (size_t)sol->nx + 1, sizeof(double));
  r->sol_u = arena_calloc(A, (size_t)sol->N * (size_t)sol->nu + 1, sizeof(double));
  r->sol_p = arena_calloc(A, (size_t)sol->np + 1, sizeof(double));
  if (!r->sol_t || !r->sol_x || !r->sol_u || !r->sol_p) return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  memcpy(r->sol_t, sol->t, sizeof(double) * (size_t)npts);
  memcpy(r->sol_x, sol->x, sizeof(double) * (size_t)npts * (size_t)sol->nx);
  memcpy(r->sol_u, sol->u, sizeof(double) * (size_t)sol->N * (size_t)sol->nu);
  if (sol->np) memcpy(r->sol_p, sol->p, sizeof(double) * (size_t)sol->np);
  return 0;
}

static void describe_var(const Build *b, const OcpSolution *sol, int i, char *buf, size_t len) {
  int nx = b->nx, nu = b->nu, d = sol->d;
  OcpLayout L;
  OcpPlace at;
  ocp_layout_init(&L, sol->N, d, nx, nu, sol->np, 0, 0);
  if (ocp_layout_var(&L, i, &at)) {
    snprintf(buf, len, "variable %d", i);
  } else if (at.kind == OCP_VAR_P) {
    snprintf(buf, len, "parameter %d (value %.6g)", at.i, sol->p[at.i]);
  } else if (at.kind == OCP_VAR_U) {
    snprintf(buf, len, "%s in interval %d (value %.6g)", b->uname[at.i], at.k, sol->u[(size_t)at.k * nu + at.i]);
  } else { /* a state at mesh point k (j = 0) or collocation point j of interval k */
    int pt = at.k * d + at.j;
    snprintf(buf, len, "%s at %s %d (t = %.4f s, value %.6g)", b->xname[at.i], at.j ? "collocation point of interval" : "mesh point",
             at.k, sol->t[pt], sol->x[(size_t)pt * nx + at.i]);
  }
}

static void worst_dual(const Build *b, OcpProblem *O, const OcpSolution *sol, char *buf, size_t len) {
  NlpProblem *P = ocp_nlp(O);
  int n = nlp_n(P), nnz = nlp_jac_nnz(P);
  buf[0] = 0;
  if (!sol->nlp.z || !sol->nlp.lambda) return;
  double *r = hl_calloc((size_t)n + 1, sizeof(double)), *jv = hl_calloc((size_t)nnz + 1, sizeof(double));
  const int *jr, *jc;
  if (r && jv && nlp_eval_grad(P, sol->nlp.z, r) == 0 && nlp_eval_jac(P, sol->nlp.z, jv) == 0) {
    nlp_jac_pattern(P, &jr, &jc);
    for (int e = 0; e < nnz; e++) r[jc[e]] += jv[e] * sol->nlp.lambda[jr[e]];
    const double *zl = nlp_zl(P), *zu = nlp_zu(P);
    int worst = -1;
    double w = 0;
    for (int i = 0; i < n; i++) {
      double z = sol->nlp.z[i], gap = 1e-6 * fmax(1, zu[i] - zl[i]);
      if (z - zl[i] < gap || zu[i] - z < gap) continue;
      if (fabs(r[i]) > w) w = fabs(r[i]), worst = i;
    }
    if (worst >= 0) {
      char nm[160];
      describe_var(b, sol, worst, nm, sizeof nm);
      snprintf(buf, len, "%s: %.3g", nm, w);
    }
  }
  hl_free(r), hl_free(jv);
}

/* ---- guesses and solve ---------------------------------------------------------------------- */

static int guess_data(Build *b, OcpProblem *O, double *z) {
  const TrackSpec *s = b->s;
  int n = b->n, na = b->na, np = ocp_n_points(O);
  double *t = arena_calloc(&b->a, (size_t)np, sizeof(double));
  double *x = arena_calloc(&b->a, (size_t)np * b->nx, sizeof(double));
  double *u = arena_calloc(&b->a, (size_t)np * b->nu, sizeof(double));
  double *dv = arena_calloc(&b->a, (size_t)b->nd + 1, sizeof(double));
  if (!t || !x || !u || !dv) return HL_ERR_NOMEM;
  for (int i = 0; i < np; i++) {
    t[i] = ocp_point_time(O, i);
    double *xi = x + (size_t)i * b->nx, *ui = u + (size_t)i * b->nu;
    track_data_at(b, t[i], dv);
    for (int c = 0; c < n; c++) {
      double v[3] = {b->m->coords[c].default_value, 0, 0};
      if (b->qcol[c] >= 0) data_reference_eval(s->trial->angles, (size_t)b->qcol[c], t[i], 2, v);
      xi[c] = v[0], xi[n + c] = v[1], ui[c] = v[2];
      if (s->role[c] == TRACK_COUPLED) xi[c] = xi[n + c] = ui[c] = 0; /* held there (track_build_init) */
      int a = b->act_of[c];
      if (a >= 0) {
        double av = b->tcol[c] >= 0 ? dv[b->d_tau + c] / s->tmax[c] : 0;
        av = fmax(-1, fmin(1, av));
        xi[2 * n + a] = av, ui[n + a] = av;
      }
    }
    for (int k = 0; k < b->ngc / 3; k++)
      for (int a = 0; a < 3; a++) ui[n + na + 3 * k + a] = dv[b->d_grf + 9 * k + a];
    for (int k = 0; k < s->ngrf; k++) /* the CoP in the heel-toe span */
      if (b->cop_of[k] >= 0) {
        const double *L = dv + b->d_lock + 4 * b->lock_of[k];
        double c = dv[b->d_grf + 9 * k + 3];
        ui[b->ucop + b->cop_of[k]] = fmax(fmin(L[0], L[3]), fmin(fmax(L[0], L[3]), isfinite(c) ? c : L[0]));
      }
    /* the code's muscle guesses (docs/FORMULATION.md 6.7) */
    for (int j = 0; j < b->nm; j++) xi[b->xa + j] = 0.1, xi[b->xf + j] = 0.1, ui[b->uda + j] = 0.01, ui[b->udf + j] = 0.01;
  }
  return ocp_guess(O, np, t, x, u, b->p0, z);
}

/* The NLP point from result W's solution, sampled at this problem's own state points: each
 * state from the collocation polynomial of W's interval holding the point (the Lagrange
 * polynomial through that interval's d + 1 stored state points, exact for a finer mesh that
 * splits W's intervals), each control W's piecewise-constant control of that interval. The
 * samples sit on the new state points, so ocp_guess's linear interpolation reproduces them. */
static int warm_guess(OcpProblem *O, const TrackResult *W, double *z) {
  int n = W->sol_npts, N = W->N, nx = W->nx, nu = W->sol_nu, np = ocp_n_points(O);
  int d = N > 0 ? (n - 1) / N : 0;
  if (N < 1 || d < 1 || d * N + 1 != n) return HL_ERR_INPUT;
  double *t = hl_calloc((size_t)np + 1, sizeof(double)), *x = hl_calloc((size_t)np * (size_t)nx + 1, sizeof(double));
  double *u = hl_calloc((size_t)np * (size_t)nu + 1, sizeof(double));
  int rc = HL_ERR_NOMEM;
  if (t && x && u) {
    double t0 = W->sol_t[0], tf = W->sol_t[n - 1], h = (tf - t0) / N;
    for (int i = 0; i < np; i++) {
      t[i] = ocp_point_time(O, i);
      /* W's interval: the one starting at or before t (a point on W's mesh point starts the next) */
      int k = (int)floor((t[i] - t0) / h + 1e-9);
      k = k < 0 ? 0 : k >= N ? N - 1 : k;
      const double *tk = W->sol_t + (size_t)k * d, *xk = W->sol_x + (size_t)k * d * nx;
      double *xi = x + (size_t)i * nx;
      for (int a = 0; a <= d; a++) {
        double l = 1;
        for (int b = 0; b <= d; b++)
          if (b != a) l *= (t[i] - tk[b]) / (tk[a] - tk[b]);
        for (int j = 0; j < nx; j++) xi[j] += l * xk[(size_t)a * nx + j];
      }
      memcpy(u + (size_t)i * nu, W->sol_u + (size_t)k * nu, sizeof(double) * (size_t)nu);
    }
    rc = ocp_guess(O, np, t, x, u, W->sol_p, z);
  }
  hl_free(t), hl_free(x), hl_free(u);
  return rc;
}

TrackProblem *track_problem_free(TrackProblem *P) {
  if (!P) return NULL;
  ocp_free(P->O);
  sx_graph_free(P->g);
  track_build_free(&P->b);
  hl_free(P);
  return NULL;
}

int track_problem_new(const TrackSpec *s, TrackProblem **out, HlError *err) {
  *out = NULL;
  if (!s || !s->model || !s->trial || !s->role || !s->tmax) return hl_error(err, HL_ERR_INTERNAL, "track: incomplete spec");
  TrackProblem *P = hl_calloc(1, sizeof *P);
  if (!P) return hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  Build *b = &P->b;
  int rc = track_build_init(b, s, err);
  if (rc) {
    track_problem_free(P);
    return rc;
  }
  P->g = sx_graph_new();
  P->O = P->g ? track_build_ocp(b, P->g, err) : NULL;
  if (!P->O) {
    rc = P->g ? track_err_code(err) : hl_error(err, HL_ERR_NOMEM, "track: out of memory");
    track_problem_free(P);
    return rc;
  }
  /* room for four samples: lock_bounds reads the data at a mesh point, both midpoints and (the
   * flight margin) farther midpoints */
  double *dv = arena_calloc(&b->a, 4 * ((size_t)b->nd + 1), sizeof(double));
  if (!dv || ocp_transcribe(P->O, s->solver.N, s->solver.degree)) {
    rc = hl_error(err, HL_ERR_INPUT, "track: transcription: %s", ocp_error(P->O));
    track_problem_free(P);
    return rc;
  }
  int np = ocp_n_points(P->O);
  for (int i = 0; i < np; i++) {
    track_data_at(b, ocp_point_time(P->O, i), dv);
    ocp_set_data(P->O, i, dv);
  }
  if (b->nlock) track_lock_bounds(b, P->O, P, dv);
  if (s->solver.codegen) ocp_codegen(P->O, NULL);
  *out = P;
  return 0;
}

OcpProblem *track_problem_ocp(TrackProblem *P) { return P->O; }

int track_problem_guess(TrackProblem *P, int guess, double *z) {
  return guess == 0 ? guess_data(&P->b, P->O, z) : ocp_guess(P->O, 0, NULL, NULL, NULL, P->b.p0, z);
}

int track_problem_rows(const TrackProblem *P, const char *block, int k, int *count) {
  const Build *b = &P->b;
  int sizes[6] = {b->ndyn, b->nm, 2 * b->nm, b->ncr, b->npc, b->nlock};
  const char *names[6] = {"dynamics", "hill", "activation", "contact", "constraints", "stance"};
  OcpLayout L;
  ocp_layout_init(&L, b->s->solver.N, b->s->solver.degree, b->nx, b->nu, b->np, 0, b->ndyn + 3 * b->nm + b->ncr + b->npc + b->nlock);
  int off = 0;
  if (strcmp(block, "periodic") == 0) { /* one block after every interval's rows; k is ignored */
    *count = b->nbnd;
    return b->nbnd ? ocp_layout_boundary_row(&L, 0) : -1;
  }
  for (int i = 0; i < 6; i++) {
    if (strcmp(block, names[i]) == 0) {
      *count = sizes[i];
      return sizes[i] && k >= 0 && k < b->s->solver.N ? ocp_layout_path_row(&L, k, off) : -1;
    }
    off += sizes[i];
  }
  *count = 0;
  return -1;
}

int track_solve(const TrackSpec *s, TrackResult *res, HlError *err) {
  memset(res, 0, sizeof *res);
  arena_init(&res->arena);
  res->obj[0] = res->obj[1] = NAN;
  res->nlp_status[0] = res->nlp_status[1] = NLP_CANCELLED;
  TrackProblem *TP = NULL;
  int rc = track_problem_new(s, &TP, err);
  if (rc) return rc;
  Build *b = &TP->b;
  OcpProblem *O = TP->O;
  res->build_s = ocp_build_seconds(O);
  NlpProblem *P = ocp_nlp(O);
  size_t nz = (size_t)nlp_n(P);
  double *z = arena_calloc(&b->a, nz + 1, sizeof(double));
  char tol[32], it[32], pl[32];
  snprintf(tol, sizeof tol, "%g", s->solver.tol);
  snprintf(it, sizeof it, "%d", s->solver.max_iter);
  snprintf(pl, sizeof pl, "%d", s->solver.print_level);
  /* mumps_mem_percent: IPOPT's default 1000 makes MUMPS allocate (and the kernel zero) eleven
   * times its workspace estimate at every factorization, which was half of the solve time of
   * the hopper2d benchmark (docs/PERFORMANCE.md "Tracking"); IPOPT raises it by itself when a
   * factorization needs more. bound_mult_init_method mu-based (bound multipliers start at
   * mu / slack instead of 1) roughly halved the iterations there (145 -> 81). */
  enum { NOPT = 6, MAXOPT = 64 };
  NlpOption opts[MAXOPT] = {{"tol", tol}, {"max_iter", it}, {"print_level", pl}, {"mu_strategy", "adaptive"},
                            {"mumps_mem_percent", "300"}, {"bound_mult_init_method", "mu-based"}};
  int nopt = NOPT;
  char hist[16];
  const TrackResult *W = s->solver.warm;
  snprintf(hist, sizeof hist, "%d", s->solver.lbfgs_history);
  if (s->solver.lbfgs && !W) opts[nopt++] = (NlpOption){"hessian_approximation", "limited-memory"};
  if (s->solver.lbfgs && !W && s->solver.lbfgs_history > 0) opts[nopt++] = (NlpOption){"limited_memory_max_history", hist};
  /* a warm start sits next to an optimum: the exact Hessian (Newton's local convergence; L-BFGS
   * stalled there on the default study: 470 iterations without converging where these took 51),
   * the barrier started small and the point pushed little into its bounds, so that IPOPT does
   * not first walk away from it (docs/PERFORMANCE.md "Mesh check") */
  if (W) {
    opts[nopt++] = (NlpOption){"mu_init", TRACK_WARM_MU_INIT};
    opts[nopt++] = (NlpOption){"bound_push", TRACK_WARM_BOUND_PUSH};
    opts[nopt++] = (NlpOption){"bound_frac", TRACK_WARM_BOUND_PUSH};
  }
  /* MUMPS's permuting scaling (a maximum weighted matching that pairs the KKT system's rows for
   * 2x2 pivots before the ordering): at 3-D scale the ordering without it gave factorizations of
   * half the flops and 1.9 times less CPU, the same iterations and an optimum within the
   * tolerance (case 03, docs/PERFORMANCE.md "Where a 3-D iteration goes"); on the planar models
   * it saved nothing per factorization, so their solves keep IPOPT's default, as they were. */
  char perm[16];
  int ps = s->solver.permuting_scaling;
  if (ps < 0) ps = s->model->ncoords >= TRACK_NO_MATCHING_COORDS ? 0 : -1;
  snprintf(perm, sizeof perm, "%d", ps);
  if (ps >= 0) opts[nopt++] = (NlpOption){"mumps_permuting_scaling", perm};
  for (int i = 0; i < s->solver.n_ipopt_options && nopt < MAXOPT; i++) opts[nopt++] = s->solver.ipopt_options[i];
  NlpSolveOptions so = {.options = opts, .n_options = nopt, .max_wall_s = s->solver.max_wall_s,
                       .progress = s->solver.progress, .progress_ud = s->solver.progress_ud};
  OcpSolution best = {0};
  int have = 0, best_ok = 0;
  if (W && (!W->sol_x || W->nx != b->nx || W->sol_nu != b->nu || W->sol_np != b->np)) {
    rc = hl_error(err, HL_ERR_INPUT, "track: warm start: the result does not belong to this problem");
    goto done;
  }
  for (int gi = 0; gi < 2 && z; gi++) {
    if (W) {
      if (gi != W->guess) continue;
      if (warm_guess(O, W, z)) {
        rc = hl_error(err, HL_ERR_INPUT, "track: warm start: %s", ocp_error(O));
        goto done;
      }
    } else if (!(s->solver.guesses & (gi ? TRACK_GUESS_ZERO : TRACK_GUESS_DATA))) {
      continue;
    } else if (track_problem_guess(TP, gi, z)) {
      rc = hl_error(err, HL_ERR_INPUT, "track: guess: %s", ocp_error(O));
      goto done;
    }
    OcpSolution sol = {0};
    int st = ocp_solve(O, z, &so, &sol);
    /* the cost of the returned point: IPOPT reports the objective of its last iterate before it
     * moves the point back inside the original bounds (honor_original_bounds), up to ~1e-8
     * relative away; the terms (cost_terms) are those of the returned point. The objective is
     * not scaled here (no ocp_set_scaling), so the NLP's value is the cost. */
    double f;
    if (sol.nlp.z && nlp_eval_f(P, sol.nlp.z, &f) == 0 && isfinite(f)) sol.obj = f;
    res->nlp_status[gi] = st;
    res->ipopt_status[gi] = sol.nlp.status;
    snprintf(res->ipopt_message[gi], sizeof res->ipopt_message[gi], "%s", sol.nlp.message);
    res->iters[gi] = sol.nlp.iter;
    res->solve_s[gi] = sol.nlp.wall_s;
    res->eval_s[gi] = sol.nlp.eval_s;
    res->cpu_s[gi] = sol.nlp.cpu_s, res->eval_cpu_s[gi] = sol.nlp.eval_cpu_s;
    res->obj[gi] = sol.obj;
    int ok = st == NLP_CONVERGED || st == NLP_ACCEPTABLE;
    if (!sol.x) {
      ocp_solution_free(&sol);
      continue;
    }
    if (!have || (ok && !best_ok) || (ok == best_ok && sol.obj < best.obj)) {
      if (have) ocp_solution_free(&best);
      best = sol, have = 1, best_ok = ok, res->guess = gi;
    } else {
      ocp_solution_free(&sol);
    }
  }
  if (!have) {
    rc = hl_error(err, HL_ERR_INPUT, "track: no solve was run (guesses = %d)", s->solver.guesses);
    goto done;
  }
  res->status = best.nlp.status;
  rc = track_post(b, &best, res, err);
  if (rc == 0) rc = track_cost_terms(b, ocp_sym(O), &best, res, err);
  if (rc == 0) rc = track_check(b, O, &best, res, err);
  if (rc == 0) rc = keep_solution(&best, res, err);
  if (rc == 0) {
    char worst[400];
    char dual[200];
    worst_rows(b, O, &best, worst, sizeof worst);
    worst_dual(b, O, &best, dual, sizeof dual);
    snprintf(res->message, sizeof res->message,
             "%s (IPOPT status %d: %s); inf_pr %.3g; largest dynamics residual %.3g (%s); largest violations: %s; "
             "largest stationarity residual (free variables): %s",
             best_ok ? "converged" : "not converged", best.nlp.status, best.nlp.message, best.nlp.inf_pr, res->max_residual,
             res->worst, worst[0] ? worst : "(none)", dual[0] ? dual : "(none)");
    rc = best_ok ? HL_OK : TRACK_NOT_CONVERGED;
  }
  ocp_solution_free(&best);
done:
  track_problem_free(TP);
  return rc;
}

void track_result_free(TrackResult *r) {
  if (!r) return;
  arena_free(&r->arena);
  memset(r, 0, sizeof *r);
}

int track_result_hicks(const TrackResult *r, const OsimModel *m) {
  int over = 0;
  for (int c = 0; c < r->ncoords; c++) over += r->rmse[c] > (is_trans(m, c) ? RESULTS_RMS_TRANSLATION : RESULTS_RMS_ROTATION_STRICT * M_PI / 180);
  return over;
}

int track_objective_sample(const TrackSpec *s, int npts, unsigned seed, double *obj, HlError *err) {
  TrackProblem *TP = NULL;
  int rc = track_problem_new(s, &TP, err);
  if (rc) return rc;
  NlpProblem *P = ocp_nlp(TP->O);
  int nz = nlp_n(P);
  double *z = arena_calloc(&TP->b.a, (size_t)nz + 1, sizeof(double));
  const double *zl = nlp_zl(P), *zu = nlp_zu(P);
  uint64_t r = seed * 2654435761u + 1;
  if (!z) rc = hl_error(err, HL_ERR_NOMEM, "track: out of memory");
  for (int k = 0; z && k < npts && !rc; k++) {
    for (int i = 0; i < nz; i++) {
      r = r * 6364136223846793005ull + 1442695040888963407ull;
      double u = (double)(r >> 11) / 9007199254740992.0, lo = zl[i], hi = zu[i];
      if (lo <= -NLP_INF && hi >= NLP_INF) lo = -1, hi = 1;
      else if (lo <= -NLP_INF) lo = hi - 1;
      else if (hi >= NLP_INF) hi = lo + 1;
      z[i] = lo + (hi - lo) * u;
    }
    if (nlp_eval_f(P, z, &obj[k])) rc = hl_error(err, HL_ERR_NUMERIC, "track: objective evaluation failed");
  }
  track_problem_free(TP);
  return rc;
}
