/* so_cli.c: `hypoload so MODEL.osim --coordinates IK.mot [--loads L.xml] -o SO.sto`: static
 * optimisation frame by frame like OpenSim's StaticOptimization analysis (activation exponent 2,
 * the model's force set plus any --actuators file, rigid-tendon muscles), written in its
 * _activation / _force layout. Kinematics as `hypoload id`: the data module's "opensim" pipeline
 * (OpenSim's padded low-pass when --filter is given, quintic splines for q, qd, qdd). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "cmd_id.h"
#include "hypoload/arena.h"
#include "hypoload/data.h"
#include "hypoload/model.h"
#include "hypoload/osim.h"
#include "hypoload/path.h"
#include "hypoload/so.h"

#define MAX_LOADS 64

static const char *usage =
    "usage: hypoload so MODEL.osim --coordinates IK.mot [--loads ExternalLoads.xml]\n"
    "                   [--actuators ForceSet.xml] [--filter HZ] [--from T0] [--to T1] [--step N]\n"
    "                   [--physiology degroote|thelen|off] [--moment-arms] [--compare REF.sto] -o SO.sto\n"
    "  writes the activations to SO.sto and the forces to SO_force.sto (OpenSim's\n"
    "  StaticOptimization _activation and _force layouts). --physiology off: F = a * F_M0;\n"
    "  otherwise F = a * F_M0 f_L f_V cos(alpha) with a rigid tendon (default degroote).\n"
    "  --filter: OpenSim's low-pass of the coordinates (default off, as OpenSim's AnalyzeTool).\n"
    "  --step N: every N-th frame (OpenSim's step_interval).\n"
    "  Muscle generalized forces come from the path's tension applied at its points, as OpenSim\n"
    "  applies it; --moment-arms uses -dl/dq instead (the same except over ellipsoids).\n"
    "  --compare REF.sto: an OpenSim _activation.sto of the same case; prints how well its\n"
    "  controls meet these constraints, its cost against ours, and the differences.\n"
    "  --compare-forces REF_force.sto: the same from its forces (controls = F / F_opt).\n";

typedef struct {
  int rc;
  char *merged;
  OsimModel *m;
  ModelTree *t;
  DataTable *kin, *act, *frc, *ref;
  DataReference *kref;
  ModelCliLoads loads;
  SxFunc *f;
  PathSet *ps;
  PathModelFk *fk;
  SoCurves *curves;
} Job;

static int fail(Job *j, int rc, const char *fmt, const char *a, const char *b) {
  fprintf(stderr, "hypoload so: ");
  fprintf(stderr, fmt, a, b);
  fprintf(stderr, "\n");
  j->rc = rc;
  return rc;
}

static void job_free(Job *j) {
  so_curves_free(j->curves);
  path_model_fk_free(j->fk);
  path_set_free(j->ps);
  sx_func_free(j->f);
  data_reference_free(j->kref);
  data_table_free(j->kin);
  data_table_free(j->act);
  data_table_free(j->frc);
  data_table_free(j->ref);
  model_cli_loads_free(&j->loads);
  model_tree_free(j->t);
  osim_free(j->m);
  hl_free(j->merged);
}

static char *slurp(const char *path, size_t *len) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  char *buf = NULL;
  if (fseek(f, 0, SEEK_END) == 0) {
    long n = ftell(f);
    if (n >= 0 && fseek(f, 0, SEEK_SET) == 0 && (buf = hl_malloc((size_t)n + 1))) {
      if (fread(buf, 1, (size_t)n, f) != (size_t)n) {
        hl_free(buf);
        buf = NULL;
      } else {
        buf[n] = 0;
        *len = (size_t)n;
      }
    }
  }
  fclose(f);
  return buf;
}

/* The model's text with the objects of a ForceSet file appended to its ForceSet (OpenSim's
 * force_set_files with replace_force_set false). */
static int merge_actuators(Job *j, const char *model, const char *acts, char **out, size_t *outlen) {
  size_t ml = 0, al = 0;
  char *mt = slurp(model, &ml), *at = slurp(acts, &al);
  if (!mt || !at) {
    hl_free(mt), hl_free(at);
    return fail(j, CLI_USER_ERROR, "cannot read '%s'%s", !mt ? model : acts, "");
  }
  const char *fs = strstr(at, "<ForceSet"), *ob = fs ? strstr(fs, "<objects>") : NULL;
  const char *oe = ob ? strstr(ob, "</objects>") : NULL;
  char *mfs = strstr(mt, "<ForceSet");
  char *mob = mfs ? strstr(mfs, "<objects") : NULL;
  if (!ob || !oe || !mob) {
    hl_free(mt), hl_free(at);
    return fail(j, CLI_USER_ERROR, "%s: expected a <ForceSet> with <objects> (and a ForceSet in "
                "the model)%s", acts, "");
  }
  const char *body = ob + strlen("<objects>");
  size_t blen = (size_t)(oe - body);
  int empty = strncmp(mob, "<objects/>", 10) == 0;
  size_t at_pos = (size_t)(mob - mt) + (empty ? 10 : strlen("<objects>"));
  size_t n = ml + blen + 32;
  char *res = hl_malloc(n);
  if (!res) {
    hl_free(mt), hl_free(at);
    return fail(j, CLI_INTERNAL_ERROR, "out of memory%s%s", "", "");
  }
  size_t k = 0;
  if (empty) {
    memcpy(res, mt, (size_t)(mob - mt));
    k = (size_t)(mob - mt);
    memcpy(res + k, "<objects>", 9), k += 9;
    memcpy(res + k, body, blen), k += blen;
    memcpy(res + k, "</objects>", 10), k += 10;
  } else {
    memcpy(res, mt, at_pos), k = at_pos;
    memcpy(res + k, body, blen), k += blen;
  }
  memcpy(res + k, mt + at_pos, ml - at_pos), k += ml - at_pos;
  res[k] = 0;
  hl_free(mt), hl_free(at);
  *out = res;
  *outlen = k;
  return 0;
}

typedef struct {
  const char *model, *coords, *loads, *acts, *outp;
  double filter, from, to;
  int step;
  SoMode mode;
  int arms; /* 0: generalized forces from the path's point forces (as OpenSim); 1: -dl/dq */
  const char *compare; /* a reference _activation.sto to check against our constraints */
  int compare_forces;  /* the reference holds forces (_force.sto): controls = F / F_opt */
} Args;

static double unit_or(double v, double d) { return isnan(v) ? d : v; }

static int run(Job *j, const Args *A) {
  OsimErr oe;
  ModelErr me;
  DataError de;
  char msg[1024];
  if (A->acts) {
    size_t len = 0;
    if (merge_actuators(j, A->model, A->acts, &j->merged, &len)) return j->rc;
    if (osim_read_memory(j->merged, len, A->model, &j->m, &oe)) return fail(j, CLI_USER_ERROR, "%s (with the actuators of %s)", oe.msg, A->acts);
  } else if (osim_read_file(A->model, &j->m, &oe)) {
    return fail(j, CLI_USER_ERROR, "%s%s", oe.msg, "");
  }
  const OsimModel *m = j->m;
  if (model_tree_new(m, &j->t, &me)) return fail(j, CLI_USER_ERROR, "%s: %s", A->model, me.msg);
  if (path_set_new(m, 0, &j->ps, NULL, msg, sizeof msg)) return fail(j, CLI_USER_ERROR, "%s%s", msg, "");
  if (path_model_fk_new(m, &j->fk, msg, sizeof msg)) return fail(j, CLI_INTERNAL_ERROR, "%s%s", msg, "");
  if (A->mode == SO_DEGROOTE && !(j->curves = so_curves_new(msg, sizeof msg)))
    return fail(j, CLI_INTERNAL_ERROR, "%s%s", msg, "");
  DataReadOptions ro = {DATA_FMT_AUTO, 1};
  if (data_table_read(A->coords, &ro, &j->kin, &de)) return fail(j, CLI_USER_ERROR, "%s%s", de.msg, "");
  const DataTable *k = j->kin;
  const int n = m->ncoords;
  long col[n > 0 ? n : 1];
  double scale[n > 0 ? n : 1];
  const char *names[n > 0 ? n : 1];
  int nused = 0, missing = 0;
  for (int c = 0; c < n; c++) {
    col[c] = model_cli_coord_column(k, m->coords[c].name);
    if (col[c] < 0 && !m->coords[c].locked && j->t->coupled[c] < 0) {
      fprintf(stderr, "hypoload so: %s: no column for coordinate '%s' of %s\n", A->coords, m->coords[c].name, A->model);
      missing++;
    }
    scale[c] = (k->in_degrees == 1 && m->coords[c].motion == OSIM_MOTION_ROTATIONAL) ? M_PI / 180 : 1.0;
    if (col[c] >= 0) names[nused++] = k->names[col[c]];
  }
  if (missing) return fail(j, CLI_USER_ERROR, "%s: coordinate column(s) missing%s", A->coords, "");
  DataPipeline pl;
  data_pipeline_named("opensim", &pl);
  pl.cutoff = A->filter > 0 ? A->filter : 0;
  if (data_reference_build(k, names, (size_t)nused, DATA_ROLE_KINEMATICS, &pl, 0, &j->kref, &de))
    return fail(j, CLI_USER_ERROR, "%s%s", de.msg, "");
  /* loads: the external ones, then one per body actuator (two for a torque between bodies) */
  int nl = 0;
  ModelLoadSpec spec[MAX_LOADS];
  if (A->loads) {
    int dropped;
    if (model_cli_loads_read(m, A->loads, MAX_LOADS / 2, &j->loads, &dropped, msg, sizeof msg))
      return fail(j, CLI_USER_ERROR, "%s%s", msg, "");
    if (dropped) return fail(j, CLI_USER_ERROR, "%s: too many ExternalForces%s", A->loads, "");
    for (nl = 0; nl < j->loads.n; nl++) spec[nl] = j->loads.spec[nl];
  }
  /* actuators: muscles, coordinate actuators, body actuators (the model's force-set order
   * within each kind) */
  int nmus = 0, ncact = 0, nbact = 0;
  int mus[m->nmuscles + 1], cact[m->nactuators + 1], bact[m->nbody_actuators + 1];
  int bload[m->nbody_actuators + 1][2];
  for (int i = 0; i < m->nmuscles; i++)
    if (m->muscles[i].applies_force) mus[nmus++] = i;
  for (int i = 0; i < m->nactuators; i++)
    if (m->actuators[i].applies_force && m->actuators[i].coord >= 0) cact[ncact++] = i;
  for (int i = 0; i < m->nbody_actuators; i++) {
    const OsimBodyActuator *ba = &m->body_actuators[i];
    if (!ba->applies_force || ba->body < 0) continue;
    if (nl + 2 > MAX_LOADS) return fail(j, CLI_USER_ERROR, "%s: too many body actuators%s", A->model, "");
    int frame = ba->force_is_global ? 0 : ba->body;
    bload[nbact][0] = nl;
    spec[nl++] = (ModelLoadSpec){ba->body, frame, ba->is_torque ? ba->body : (ba->point_is_global ? 0 : ba->body)};
    bload[nbact][1] = -1;
    if (ba->is_torque && ba->body_b > 0) {
      bload[nbact][1] = nl;
      spec[nl++] = (ModelLoadSpec){ba->body_b, frame, ba->body_b};
    }
    bact[nbact++] = i;
  }
  const int na = nmus + ncact + nbact;
  if (na == 0) return fail(j, CLI_USER_ERROR, "%s: no muscles or actuators to optimise%s", A->model, "");
  /* constraint rows: the coordinates that are neither locked nor driven by a coupler */
  int rows[n > 0 ? n : 1], nr = 0, rowof[n > 0 ? n : 1];
  for (int c = 0; c < n; c++) {
    rowof[c] = -1;
    if (!m->coords[c].locked && j->t->coupled[c] < 0) rowof[c] = nr, rows[nr++] = c;
  }
  j->f = model_id_func_new(j->t, nl, spec, &me);
  if (!j->f) return fail(j, CLI_INTERNAL_ERROR, "%s%s", me.msg, "");
  /* output tables */
  const double *grid = j->kref->grid;
  size_t ng = j->kref->ngrid, r0 = 0, r1 = ng;
  while (r0 < ng && grid[r0] < A->from - 1e-9) r0++;
  while (r1 > r0 && grid[r1 - 1] > A->to + 1e-9) r1--;
  if (r1 == r0) return fail(j, CLI_USER_ERROR, "%s: no frames inside the requested time range%s", A->coords, "");
  size_t nout = (r1 - r0 + (size_t)A->step - 1) / (size_t)A->step;
  /* as OpenSim's AnalyzeTool, the last frame of the range is written even off the step grid */
  int last_extra = (r1 - r0 - 1) % (size_t)A->step != 0;
  nout += (size_t)last_extra;
  const char *onames[na], *aunits[na], *funits[na];
  for (int i = 0; i < nmus; i++) onames[i] = m->muscles[mus[i]].name, funits[i] = "N";
  for (int i = 0; i < ncact; i++) {
    const OsimCoordinateActuator *ca = &m->actuators[cact[i]];
    onames[nmus + i] = ca->name;
    funits[nmus + i] = m->coords[ca->coord].motion == OSIM_MOTION_TRANSLATIONAL ? "N" : "N*m";
  }
  for (int i = 0; i < nbact; i++) {
    const OsimBodyActuator *ba = &m->body_actuators[bact[i]];
    onames[nmus + ncact + i] = ba->name;
    funits[nmus + ncact + i] = ba->is_torque ? "N*m" : "N";
  }
  for (int i = 0; i < na; i++) aunits[i] = "";
  j->act = data_table_new(nout, (size_t)na, onames, aunits);
  j->frc = data_table_new(nout, (size_t)na, onames, funits);
  if (!j->act || !j->frc) return fail(j, CLI_INTERNAL_ERROR, "out of memory%s%s", "", "");
  long refcol[na];
  double cmp_res = 0, cmp_res_t = 0, cmp_ratio_min = INFINITY, cmp_ratio_max = 0, cmp_ratio_sum = 0, cmp_d2[na], cmp_dmax[na];
  int cmp_n = 0, cmp_res_row = 0;
  if (A->compare) {
    if (data_table_read(A->compare, &ro, &j->ref, &de)) return fail(j, CLI_USER_ERROR, "%s%s", de.msg, "");
    for (int i = 0; i < na; i++) {
      refcol[i] = data_table_find(j->ref, onames[i]);
      cmp_d2[i] = cmp_dmax[i] = 0;
      if (refcol[i] < 0) fprintf(stderr, "hypoload so: warning: %s has no column '%s' (taken as 0)\n", A->compare, onames[i]);
    }
  }
  j->act->title = "Static Optimization";
  j->frc->title = "Static Optimization";
  /* workspace */
  size_t nw = sx_func_work(j->f) + path_force_work(j->ps) + so_qp_work(na, nr) +
              (size_t)3 * n + (size_t)9 * nl + 2 * (size_t)n + (size_t)nr * na + 2 * (size_t)na +
              (size_t)m->nmuscles * (nr + 2) + 4 * (size_t)na + 2 * (size_t)nr + 16;
  double *W = hl_calloc(nw, sizeof(double));
  if (!W) return fail(j, CLI_INTERNAL_ERROR, "out of memory%s%s", "", "");
  double *wf = W, *wp = wf + sx_func_work(j->f), *wq = wp + path_force_work(j->ps);
  double *q = wq + so_qp_work(na, nr), *qd = q + n, *qdd = qd + n, *ld = qdd + n;
  double *tau0 = ld + 9 * nl, *tau1 = tau0 + n, *Am = tau1 + n, *lo = Am + (size_t)nr * na, *hi = lo + na;
  double *len = hi + na, *vel = len + m->nmuscles, *arm = vel + m->nmuscles;
  double *x = arm + (size_t)m->nmuscles * nr, *fu = x + na, *b = fu + na, *lam = b + nr;
  int nbad = 0, worst_row = 0, slack[na];
  double slack_t[na], slack_l[na];
  for (int i = 0; i < na; i++) slack[i] = 0, slack_t[i] = slack_l[i] = 0;
  double worst = 0, worst_t = 0;
  for (size_t o = 0; o < nout && j->rc == 0; o++) {
    size_t r = last_extra && o == nout - 1 ? r1 - 1 : r0 + o * (size_t)A->step;
    double tm = grid[r], d[6];
    int ki = 0;
    for (int c = 0; c < n; c++) {
      if (col[c] < 0) {
        q[c] = m->coords[c].default_value, qd[c] = qdd[c] = 0;
        continue;
      }
      data_reference_eval(j->kref, (size_t)ki++, tm, 2, d);
      q[c] = d[0] * scale[c], qd[c] = d[1] * scale[c], qdd[c] = d[2] * scale[c];
      if (m->coords[c].locked) qd[c] = qdd[c] = 0;
    }
    double dep_d[n > 0 ? n : 1]; /* d q_dep / d q_indep for coupled coordinates */
    for (int c = 0; c < n; c++) {
      dep_d[c] = 0;
      int cp = j->t->coupled[c];
      if (cp < 0) continue;
      const OsimCoupler *K = &m->couplers[cp];
      double f1, f2, v = osim_function_eval(K->fn, q[K->independent], &f1, &f2);
      q[c] = K->scale_factor * v;
      qd[c] = K->scale_factor * f1 * qd[K->independent];
      qdd[c] = K->scale_factor * (f2 * qd[K->independent] * qd[K->independent] + f1 * qdd[K->independent]);
      dep_d[c] = K->scale_factor * f1;
    }
    for (int i = 0; i < 9 * nl; i++) ld[i] = 0;
    model_cli_loads_eval(&j->loads, tm, ld);
    const double *in[5] = {q, qd, qdd, m->gravity, ld};
    double *outp[2] = {tau0, NULL};
    sx_func_eval(j->f, in, outp, wf);
    /* reduce a generalized-force vector to the rows: a coupled coordinate's force acts on its
     * independent coordinate through the coupler's slope */
#define REDUCE(vec, dst, stride)                                                              \
  for (int c = 0; c < n; c++) {                                                               \
    int rr = rowof[c];                                                                        \
    if (rr < 0 && j->t->coupled[c] >= 0) rr = rowof[m->couplers[j->t->coupled[c]].independent]; \
    if (rr < 0) continue;                                                                     \
    double s = rowof[c] >= 0 ? 1.0 : dep_d[c];                                                \
    (dst)[(size_t)rr * (stride)] += s * (vec)[c];                                             \
  }
    for (int i = 0; i < nr; i++) b[i] = 0;
    for (size_t i = 0; i < (size_t)nr * na; i++) Am[i] = 0;
    REDUCE(tau0, b, 1);
    /* muscles: moment arms about the rows (couplers followed) and lengthening speeds */
    if (A->arms == 0 ? path_eval_forces(j->ps, path_model_fk, j->fk, q, nr, rows, len, arm, wp, msg, sizeof msg)
                     : path_eval_all(j->ps, path_model_fk, j->fk, q, nr, rows, len, arm, NULL, NULL, wp, msg, sizeof msg)) {
      fail(j, CLI_USER_ERROR, "%s%s", msg, "");
      break;
    }
    if (A->mode != SO_NONPHYSIOLOGICAL) { /* lengthening speeds: dl/dq along qdot */
      for (int i = 0; i < m->nmuscles; i++) vel[i] = 0;
      if (path_eval_all(j->ps, path_model_fk, j->fk, q, nr, rows, len, NULL, qd, vel, wp, msg, sizeof msg)) {
        fail(j, CLI_USER_ERROR, "%s%s", msg, "");
        break;
      }
    }
    for (int i = 0; i < nmus; i++) {
      int mk = mus[i];
      const OsimMuscle *mu = &m->muscles[mk];
      if (mu->cls == OSIM_MUSCLE_OTHER) fu[i] = unit_or(mu->optimal_force, 1.0);
      else {
        int us = so_muscle_unit_force(m, mk, A->mode, j->curves, len[mk], vel[mk], &fu[i], msg, sizeof msg);
        if (us < 0) {
          fail(j, CLI_USER_ERROR, "%s%s", msg, "");
          break;
        }
        if (us == 1 && slack[i]++ == 0) slack_t[i] = tm, slack_l[i] = len[mk];
      }
      for (int rr = 0; rr < nr; rr++) Am[(size_t)rr * na + i] = arm[(size_t)mk * nr + rr] * fu[i];
      lo[i] = unit_or(mu->min_control, 0.0), hi[i] = unit_or(mu->max_control, 1.0);
    }
    if (j->rc) break;
    for (int i = 0; i < ncact; i++) {
      const OsimCoordinateActuator *ca = &m->actuators[cact[i]];
      double e[n > 0 ? n : 1];
      for (int c = 0; c < n; c++) e[c] = c == ca->coord ? ca->optimal_force : 0;
      REDUCE(e, Am + nmus + i, na);
      fu[nmus + i] = ca->optimal_force;
      lo[nmus + i] = unit_or(ca->min_control, -INFINITY), hi[nmus + i] = unit_or(ca->max_control, INFINITY);
    }
    for (int i = 0; i < nbact; i++) {
      const OsimBodyActuator *ba = &m->body_actuators[bact[i]];
      double dir[3], nd = sqrt(ba->direction[0] * ba->direction[0] + ba->direction[1] * ba->direction[1] +
                               ba->direction[2] * ba->direction[2]);
      for (int a = 0; a < 3; a++) dir[a] = nd > 0 ? ba->direction[a] / nd * ba->optimal_force : 0;
      double *L0 = ld + 9 * bload[i][0];
      for (int a = 0; a < 3; a++) {
        if (ba->is_torque) L0[6 + a] = dir[a];
        else L0[a] = ba->point[a], L0[3 + a] = dir[a];
      }
      if (bload[i][1] >= 0)
        for (int a = 0; a < 3; a++) ld[9 * bload[i][1] + 6 + a] = -dir[a];
      double *o2[2] = {tau1, NULL};
      sx_func_eval(j->f, in, o2, wf);
      for (int c = 0; c < n; c++) tau1[c] = tau0[c] - tau1[c]; /* J' f of the unit control */
      REDUCE(tau1, Am + nmus + ncact + i, na);
      for (int a = 0; a < 9; a++) L0[a] = 0;
      if (bload[i][1] >= 0)
        for (int a = 0; a < 9; a++) ld[9 * bload[i][1] + a] = 0;
      fu[nmus + ncact + i] = ba->optimal_force;
      lo[nmus + ncact + i] = unit_or(ba->min_control, -INFINITY), hi[nmus + ncact + i] = unit_or(ba->max_control, INFINITY);
    }
#undef REDUCE
    SoQp qp = {na, nr, Am, lo, hi};
    double res;
    if (o == 0)
      for (int i = 0; i < nr; i++) lam[i] = 0;
    int st = so_qp_solve(&qp, b, lam, x, &res, NULL, wq);
    if (st == SO_QP_BAD) {
      for (int i = 0; i < nr; i++) lam[i] = 0;
      st = so_qp_solve(&qp, b, lam, x, &res, NULL, wq);
    }
    if (st == SO_QP_BAD) {
      char tb[32];
      snprintf(tb, sizeof tb, "%.6g", tm);
      fail(j, CLI_SOLVER_FAILURE, "t = %s s: the problem has non-finite entries or empty bounds%s", tb, "");
      break;
    }
    if (st != SO_QP_OK) {
      nbad++;
      if (res > worst) {
        worst = res, worst_t = tm;
        for (int rw = 0; rw < nr; rw++) {
          double sres = -b[rw];
          for (int i = 0; i < na; i++) sres += Am[(size_t)rw * na + i] * x[i];
          if (fabs(sres) >= res * (1 - 1e-9)) worst_row = rw;
        }
      }
      for (int i = 0; i < nr; i++) lam[i] = 0; /* do not carry a diverged start */
    }
    if (j->ref) { /* the reference's controls at this frame, against these constraints */
      size_t rr = 0;
      while (rr < j->ref->nrows && j->ref->time[rr] < tm - 1e-6) rr++;
      if (rr < j->ref->nrows && fabs(j->ref->time[rr] - tm) <= 1e-6) {
        double xr[na], jr = 0, jo = 0;
        for (int i = 0; i < na; i++) {
          xr[i] = refcol[i] >= 0 ? data_table_col(j->ref, (size_t)refcol[i])[rr] : 0;
          if (A->compare_forces) xr[i] = fu[i] != 0 ? xr[i] / fu[i] : 0;
          jr += xr[i] * xr[i], jo += x[i] * x[i];
          double dd = x[i] - xr[i];
          cmp_d2[i] += dd * dd;
          if (fabs(dd) > cmp_dmax[i]) cmp_dmax[i] = fabs(dd);
        }
        for (int rw = 0; rw < nr; rw++) {
          double s = -b[rw];
          for (int i = 0; i < na; i++) s += Am[(size_t)rw * na + i] * xr[i];
          if (fabs(s) > cmp_res) cmp_res = fabs(s), cmp_res_row = rw, cmp_res_t = tm;
        }
        if (jr > 0) {
          double ratio = jo / jr;
          cmp_ratio_sum += ratio;
          if (ratio < cmp_ratio_min) cmp_ratio_min = ratio;
          if (ratio > cmp_ratio_max) cmp_ratio_max = ratio;
        }
        cmp_n++;
      }
    }
    j->act->time[o] = j->frc->time[o] = tm;
    for (int i = 0; i < na; i++) {
      data_table_col(j->act, (size_t)i)[o] = x[i];
      data_table_col(j->frc, (size_t)i)[o] = x[i] * fu[i];
    }
  }
  hl_free(W);
  if (j->rc) return j->rc;
  for (int i = 0; i < nmus; i++)
    if (slack[i]) {
      const OsimMuscle *mu = &m->muscles[mus[i]];
      fprintf(stderr, "hypoload so: warning: %s:%d: muscle '%s': tendon_slack_length %g m is longer than its "
              "path (%g m at t = %g s) in %d frame(s); it gives no force there\n", m->file, mu->line, mu->name,
              mu->tendon_slack_length, slack_l[i], slack_t[i], slack[i]);
    }
  if (nbad) {
    char a[32], bb[320];
    snprintf(a, sizeof a, "%d", nbad);
    snprintf(bb, sizeof bb, "%.3g on %s at t = %.6g s", worst, m->coords[rows[worst_row]].name, worst_t);
    fprintf(stderr, "hypoload so: warning: %s frame(s): the actuators cannot meet the inverse-dynamics "
            "forces within their bounds (largest shortfall %s); those rows hold the closest solution\n", a, bb);
  }
  if (j->ref) {
    printf("compare %s: %d frames matched by time\n", A->compare, cmp_n);
    printf("  reference controls against these constraints: largest residual %.3g (N*m or N), %s at t = %.6g s\n",
           cmp_res, nr ? m->coords[rows[cmp_res_row]].name : "-", cmp_res_t);
    printf("  cost sum(x^2) ours / reference: mean %.6f, min %.6f, max %.6f\n", cmp_n ? cmp_ratio_sum / cmp_n : NAN,
           cmp_ratio_min, cmp_ratio_max);
    for (int i = 0; i < na; i++)
      printf("  %-24s rms %.3e  max %.3e\n", onames[i], cmp_n ? sqrt(cmp_d2[i] / cmp_n) : NAN, cmp_dmax[i]);
  }
  char fpath[4096];
  size_t ol = strlen(A->outp);
  const char *dot = ol > 4 && strcmp(A->outp + ol - 4, ".sto") == 0 ? A->outp + ol - 4 : A->outp + ol;
  snprintf(fpath, sizeof fpath, "%.*s_force.sto", (int)(dot - A->outp), A->outp);
  if (data_table_write(j->act, A->outp, 0, &de) || data_table_write(j->frc, fpath, 0, &de))
    return fail(j, CLI_USER_ERROR, "%s%s", de.msg, "");
  return CLI_OK;
}

int cli_so(int argc, char **argv) {
  Args A = {.filter = -1, .from = -INFINITY, .to = INFINITY, .step = 1, .mode = SO_DEGROOTE};
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    int has = i + 1 < argc;
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      fputs(usage, stdout);
      return CLI_OK;
    } else if ((!strcmp(a, "--coordinates") || !strcmp(a, "-c")) && has) A.coords = argv[++i];
    else if ((!strcmp(a, "--loads") || !strcmp(a, "--grf")) && has) A.loads = argv[++i];
    else if (!strcmp(a, "--actuators") && has) A.acts = argv[++i];
    else if (!strcmp(a, "-o") && has) A.outp = argv[++i];
    else if ((!strcmp(a, "--from") || !strcmp(a, "--to") || !strcmp(a, "--filter")) && has) {
      char *end;
      double v = strtod(argv[++i], &end);
      if (*end || !isfinite(v) || (a[2] == 'f' && a[3] == 'i' && !(v > 0 || v == -1))) {
        fprintf(stderr, "hypoload so: %s expects %s, got '%s'\n", a,
                a[3] == 'i' ? "a cut-off frequency in Hz (> 0) or -1 (off)" : "a time in s", argv[i]);
        return CLI_USER_ERROR;
      }
      if (a[3] == 'i') A.filter = v;
      else if (a[2] == 'f') A.from = v;
      else A.to = v;
    } else if (!strcmp(a, "--step") && has) {
      char *end;
      long v = strtol(argv[++i], &end, 10);
      if (*end || v < 1 || v > 1000000) {
        fprintf(stderr, "hypoload so: --step expects a positive whole number, got '%s'\n", argv[i]);
        return CLI_USER_ERROR;
      }
      A.step = (int)v;
    } else if ((!strcmp(a, "--compare") || !strcmp(a, "--compare-forces")) && has) {
      A.compare_forces = a[9] == '-';
      A.compare = argv[++i];
    } else if (!strcmp(a, "--moment-arms")) {
      A.arms = 1;
    } else if (!strcmp(a, "--physiology") && has) {
      const char *v = argv[++i];
      if (!strcmp(v, "degroote")) A.mode = SO_DEGROOTE;
      else if (!strcmp(v, "thelen")) A.mode = SO_THELEN;
      else if (!strcmp(v, "off")) A.mode = SO_NONPHYSIOLOGICAL;
      else {
        fprintf(stderr, "hypoload so: --physiology expects degroote, thelen or off, got '%s'\n", v);
        return CLI_USER_ERROR;
      }
    } else if (a[0] == '-') {
      fprintf(stderr, "hypoload so: unknown or incomplete option '%s'\n%s", a, usage);
      return CLI_USER_ERROR;
    } else if (!A.model) A.model = a;
    else if (!A.coords) A.coords = a;
    else {
      fprintf(stderr, "hypoload so: unexpected argument '%s'\n%s", a, usage);
      return CLI_USER_ERROR;
    }
  }
  if (!A.model || !A.coords || !A.outp) {
    fputs(usage, stderr);
    return CLI_USER_ERROR;
  }
  Job j;
  memset(&j, 0, sizeof j);
  int rc = run(&j, &A);
  job_free(&j);
  return rc;
}
