/* so_trial.c: static optimisation over a motion, frame by frame, as OpenSim's StaticOptimization
 * analysis: inverse-dynamics forces of each frame, the actuators' generalized forces per unit
 * control (muscles through their paths, coordinate and body actuators), one QP per frame. */
#include <math.h>
#include <string.h>

#include "hypoload/arena.h"
#include "hypoload/path.h"
#include "hypoload/so.h"
#include "hypoload/sx.h"

struct SoTrial {
  const OsimModel *m;
  const ModelTree *t;
  SoMode mode;
  PathSet *ps;
  PathModelFk *fk;
  SoCurves *curves;
};

SoTrial *so_trial_new(const OsimModel *m, const ModelTree *t, SoMode mode, HlError *e) {
  HlError pe = {0};
  SoTrial *s = hl_calloc(1, sizeof *s);
  if (!s) return hl_error(e, HL_ERR_NOMEM, "out of memory"), NULL;
  s->m = m, s->t = t, s->mode = mode;
  if (path_set_new(m, 0, &s->ps, NULL, &pe)) {
    hl_error(e, HL_ERR_INPUT, "%s", pe.msg);
    return so_trial_free(s);
  }
  if (path_model_fk_new(m, &s->fk, &pe)) {
    hl_error(e, HL_ERR_INTERNAL, "%s", pe.msg);
    return so_trial_free(s);
  }
  HlError ce;
  if (mode == SO_DEGROOTE && !(s->curves = so_curves_new(&ce))) {
    hl_error(e, HL_ERR_INTERNAL, "%s", ce.msg);
    return so_trial_free(s);
  }
  return s;
}

SoTrial *so_trial_free(SoTrial *s) {
  if (!s) return NULL;
  so_curves_free(s->curves);
  path_model_fk_free(s->fk);
  path_set_free(s->ps);
  hl_free(s);
  return NULL;
}

void so_trial_result_free(SoTrialResult *r) {
  if (!r) return;
  data_table_free(r->act);
  data_table_free(r->frc);
  hl_free(r->names);
  hl_free(r->muscle);
  hl_free(r->slack_frames);
  hl_free(r->slack_t);
  hl_free(r->slack_l);
  hl_free(r->ref_missing);
  hl_free(r->diff2);
  hl_free(r->diff_max);
  memset(r, 0, sizeof *r);
}

static double unit_or(double v, double d) { return isnan(v) ? d : v; }

int so_trial_solve(const SoTrial *s, const SoTrialInput *in, SoTrialResult *r, HlError *e) {
  memset(r, 0, sizeof *r);
  r->short_coord = r->ref_resid_coord = -1;
  const OsimModel *m = s->m;
  const ModelTree *t = s->t;
  HlError me;
  HlError de;
  HlError pe = {0};
  const int n = m->ncoords;
  int rc = HL_OK;
  SxFunc *f = NULL;
  DataTable *ref = NULL;
  double *W = NULL;
  /* loads: the external ones, then one per body actuator (two for a torque between bodies) */
  int nl = 0;
  ModelLoadSpec spec[SO_TRIAL_MAX_LOADS];
  for (nl = 0; nl < in->nloads; nl++) spec[nl] = in->loads[nl];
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
    if (nl + 2 > SO_TRIAL_MAX_LOADS) return hl_error(e, HL_ERR_LIMIT, "%s: too many body actuators", m->file);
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
  if (na == 0) return hl_error(e, HL_ERR_INPUT, "%s: no muscles or actuators to optimise", m->file);
  const char *aunits[na], *funits[na];
  long refcol[na];
  /* constraint rows: the coordinates that are neither locked nor driven by a coupler */
  int rows[n > 0 ? n : 1], nr = 0, rowof[n > 0 ? n : 1];
  for (int c = 0; c < n; c++) {
    rowof[c] = -1;
    if (!m->coords[c].locked && t->coupled[c] < 0) rowof[c] = nr, rows[nr++] = c;
  }
  f = model_id_func_new(t, nl, spec, &me);
  if (!f) return hl_error(e, HL_ERR_INTERNAL, "%s", me.msg);
  /* output tables */
  const double *grid = in->kin->grid;
  size_t ng = in->kin->ngrid, r0 = 0, r1 = ng;
  while (r0 < ng && grid[r0] < in->from - 1e-9) r0++;
  while (r1 > r0 && grid[r1 - 1] > in->to + 1e-9) r1--;
  if (r1 == r0) {
    rc = hl_error(e, HL_ERR_INPUT, "%s: no frames inside the requested time range", in->kin_name);
    goto done;
  }
  size_t nout = (r1 - r0 + (size_t)in->step - 1) / (size_t)in->step;
  /* as OpenSim's AnalyzeTool, the last frame of the range is written even off the step grid */
  int last_extra = (r1 - r0 - 1) % (size_t)in->step != 0;
  nout += (size_t)last_extra;
  r->nact = na, r->nmus = nmus;
  r->names = hl_calloc((size_t)na, sizeof *r->names);
  r->muscle = hl_calloc((size_t)nmus + 1, sizeof *r->muscle);
  r->slack_frames = hl_calloc((size_t)nmus + 1, sizeof *r->slack_frames);
  r->slack_t = hl_calloc((size_t)nmus + 1, sizeof *r->slack_t);
  r->slack_l = hl_calloc((size_t)nmus + 1, sizeof *r->slack_l);
  r->ref_missing = hl_calloc((size_t)na, sizeof *r->ref_missing);
  r->diff2 = hl_calloc((size_t)na, sizeof *r->diff2);
  r->diff_max = hl_calloc((size_t)na, sizeof *r->diff_max);
  if (!r->names || !r->muscle || !r->slack_frames || !r->slack_t || !r->slack_l || !r->ref_missing || !r->diff2 ||
      !r->diff_max) {
    rc = hl_error(e, HL_ERR_NOMEM, "out of memory");
    goto done;
  }
  const char **onames = r->names;
  for (int i = 0; i < nmus; i++) onames[i] = m->muscles[mus[i]].name, funits[i] = "N", r->muscle[i] = mus[i];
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
  r->act = data_table_new(nout, (size_t)na, onames, aunits);
  r->frc = data_table_new(nout, (size_t)na, onames, funits);
  if (!r->act || !r->frc) {
    rc = hl_error(e, HL_ERR_NOMEM, "out of memory");
    goto done;
  }
  double *cmp_d2 = r->diff2, *cmp_dmax = r->diff_max;
  double cmp_res = 0, cmp_res_t = 0, cmp_ratio_min = INFINITY, cmp_ratio_max = 0, cmp_ratio_sum = 0;
  int cmp_n = 0, cmp_res_row = 0;
  if (in->compare) {
    DataReadOptions ro = {DATA_FMT_AUTO, 1};
    if (data_table_read(in->compare, &ro, &ref, &de)) {
      rc = hl_error(e, HL_ERR_IO, "%s", de.msg);
      goto done;
    }
    for (int i = 0; i < na; i++) {
      refcol[i] = data_table_find(ref, onames[i]);
      cmp_d2[i] = cmp_dmax[i] = 0;
      r->ref_missing[i] = refcol[i] < 0;
    }
  }
  r->act->title = "Static Optimization";
  r->frc->title = "Static Optimization";
  /* workspace */
  size_t nw = sx_func_work(f) + path_force_work(s->ps) + so_qp_work(na, nr) +
              (size_t)3 * n + (size_t)9 * nl + 2 * (size_t)n + (size_t)nr * na + 2 * (size_t)na +
              (size_t)m->nmuscles * (nr + 2) + 4 * (size_t)na + 2 * (size_t)nr + 16;
  W = hl_calloc(nw, sizeof(double));
  if (!W) {
    rc = hl_error(e, HL_ERR_NOMEM, "out of memory");
    goto done;
  }
  double *wf = W, *wp = wf + sx_func_work(f), *wq = wp + path_force_work(s->ps);
  double *q = wq + so_qp_work(na, nr), *qd = q + n, *qdd = qd + n, *ld = qdd + n;
  double *tau0 = ld + 9 * nl, *tau1 = tau0 + n, *Am = tau1 + n, *lo = Am + (size_t)nr * na, *hi = lo + na;
  double *len = hi + na, *vel = len + m->nmuscles, *arm = vel + m->nmuscles;
  double *x = arm + (size_t)m->nmuscles * nr, *fu = x + na, *b = fu + na, *lam = b + nr;
  int nbad = 0, worst_row = 0;
  double worst = 0, worst_t = 0;
  for (size_t o = 0; o < nout && rc == HL_OK; o++) {
    size_t rw0 = last_extra && o == nout - 1 ? r1 - 1 : r0 + o * (size_t)in->step;
    double tm = grid[rw0], d[6];
    int ki = 0;
    for (int c = 0; c < n; c++) {
      if (!in->kin_has[c]) {
        q[c] = m->coords[c].default_value, qd[c] = qdd[c] = 0;
        continue;
      }
      data_reference_eval(in->kin, (size_t)ki++, tm, 2, d);
      q[c] = d[0] * in->kin_scale[c], qd[c] = d[1] * in->kin_scale[c], qdd[c] = d[2] * in->kin_scale[c];
      if (m->coords[c].locked) qd[c] = qdd[c] = 0;
    }
    double dep_d[n > 0 ? n : 1]; /* d q_dep / d q_indep for coupled coordinates */
    for (int c = 0; c < n; c++) {
      dep_d[c] = 0;
      int cp = t->coupled[c];
      if (cp < 0) continue;
      const OsimCoupler *K = &m->couplers[cp];
      double f1, f2, v = osim_function_eval(K->fn, q[K->independent], &f1, &f2);
      q[c] = K->scale_factor * v;
      qd[c] = K->scale_factor * f1 * qd[K->independent];
      qdd[c] = K->scale_factor * (f2 * qd[K->independent] * qd[K->independent] + f1 * qdd[K->independent]);
      dep_d[c] = K->scale_factor * f1;
    }
    for (int i = 0; i < 9 * nl; i++) ld[i] = 0;
    if (in->loads_eval) in->loads_eval(tm, ld, in->loads_ud);
    const double *inp[5] = {q, qd, qdd, m->gravity, ld};
    double *outp[2] = {tau0, NULL};
    sx_func_eval(f, inp, outp, wf);
    /* reduce a generalized-force vector to the rows: a coupled coordinate's force acts on its
     * independent coordinate through the coupler's slope */
#define REDUCE(vec, dst, stride)                                                              \
  for (int c = 0; c < n; c++) {                                                               \
    int rr = rowof[c];                                                                        \
    if (rr < 0 && t->coupled[c] >= 0) rr = rowof[m->couplers[t->coupled[c]].independent];     \
    if (rr < 0) continue;                                                                     \
    double sc = rowof[c] >= 0 ? 1.0 : dep_d[c];                                               \
    (dst)[(size_t)rr * (stride)] += sc * (vec)[c];                                            \
  }
    for (int i = 0; i < nr; i++) b[i] = 0;
    for (size_t i = 0; i < (size_t)nr * na; i++) Am[i] = 0;
    REDUCE(tau0, b, 1);
    /* muscles: moment arms about the rows (couplers followed) and lengthening speeds */
    if (in->moment_arms == 0
            ? path_eval_forces(s->ps, path_model_fk, s->fk, q, nr, rows, len, arm, wp, &pe)
            : path_eval_all(s->ps, path_model_fk, s->fk, q, nr, rows, len, arm, NULL, NULL, wp, &pe)) {
      rc = hl_error(e, HL_ERR_INPUT, "%s", pe.msg);
      break;
    }
    if (s->mode != SO_NONPHYSIOLOGICAL) { /* lengthening speeds: dl/dq along qdot */
      for (int i = 0; i < m->nmuscles; i++) vel[i] = 0;
      if (path_eval_all(s->ps, path_model_fk, s->fk, q, nr, rows, len, NULL, qd, vel, wp, &pe)) {
        rc = hl_error(e, HL_ERR_INPUT, "%s", pe.msg);
        break;
      }
    }
    for (int i = 0; i < nmus; i++) {
      int mk = mus[i];
      const OsimMuscle *mu = &m->muscles[mk];
      if (mu->cls == OSIM_MUSCLE_OTHER) fu[i] = unit_or(mu->optimal_force, 1.0);
      else {
        int us = so_muscle_unit_force(m, mk, s->mode, s->curves, len[mk], vel[mk], &fu[i], &me);
        if (us < 0) {
          rc = hl_error(e, HL_ERR_INPUT, "%s", me.msg);
          break;
        }
        if (us == SO_UNIT_FORCE_SLACK && r->slack_frames[i]++ == 0) r->slack_t[i] = tm, r->slack_l[i] = len[mk];
      }
      for (int rr = 0; rr < nr; rr++) Am[(size_t)rr * na + i] = arm[(size_t)mk * nr + rr] * fu[i];
      lo[i] = unit_or(mu->min_control, 0.0), hi[i] = unit_or(mu->max_control, 1.0);
    }
    if (rc) break;
    for (int i = 0; i < ncact; i++) {
      const OsimCoordinateActuator *ca = &m->actuators[cact[i]];
      double ev[n > 0 ? n : 1];
      for (int c = 0; c < n; c++) ev[c] = c == ca->coord ? ca->optimal_force : 0;
      REDUCE(ev, Am + nmus + i, na);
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
      sx_func_eval(f, inp, o2, wf);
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
      rc = hl_error(e, HL_ERR_NUMERIC, "t = %.6g s: the problem has non-finite entries or empty bounds", tm);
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
    if (ref) { /* the reference's controls at this frame, against these constraints */
      size_t rr = 0;
      while (rr < ref->nrows && ref->time[rr] < tm - 1e-6) rr++;
      if (rr < ref->nrows && fabs(ref->time[rr] - tm) <= 1e-6) {
        double xr[na], jr = 0, jo = 0;
        for (int i = 0; i < na; i++) {
          xr[i] = refcol[i] >= 0 ? data_table_col(ref, (size_t)refcol[i])[rr] : 0;
          if (in->compare_forces) xr[i] = fu[i] != 0 ? xr[i] / fu[i] : 0;
          jr += xr[i] * xr[i], jo += x[i] * x[i];
          double dd = x[i] - xr[i];
          cmp_d2[i] += dd * dd;
          if (fabs(dd) > cmp_dmax[i]) cmp_dmax[i] = fabs(dd);
        }
        for (int rw = 0; rw < nr; rw++) {
          double sr = -b[rw];
          for (int i = 0; i < na; i++) sr += Am[(size_t)rw * na + i] * xr[i];
          if (fabs(sr) > cmp_res) cmp_res = fabs(sr), cmp_res_row = rw, cmp_res_t = tm;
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
    r->act->time[o] = r->frc->time[o] = tm;
    for (int i = 0; i < na; i++) {
      data_table_col(r->act, (size_t)i)[o] = x[i];
      data_table_col(r->frc, (size_t)i)[o] = x[i] * fu[i];
    }
  }
  r->nshort = nbad, r->short_max = worst, r->short_t = worst_t;
  r->short_coord = nr ? rows[worst_row] : -1;
  r->ref_frames = cmp_n, r->ref_resid = cmp_res, r->ref_resid_t = cmp_res_t;
  r->ref_resid_coord = nr ? rows[cmp_res_row] : -1;
  r->ratio_sum = cmp_ratio_sum, r->ratio_min = cmp_ratio_min, r->ratio_max = cmp_ratio_max;
done:
  hl_free(W);
  data_table_free(ref);
  sx_func_free(f);
  return rc;
}
