/* path_poly_sx.c: the polynomial surrogate's length, moment arms and velocity on sx scalars. */
#include "hypoload/path.h"

void path_poly_sx(int n_dof, int order, const double *coef, const Sx *q, const Sx *qdot,
                  Sx *length, Sx *moment_arm, Sx *velocity) {
  unsigned char exps[PATH_POLY_MAX_COEF * PATH_POLY_MAX_DOF];
  int nc = path_poly_exponents(n_dof, order, exps);
  SxGraph *g = q[0].g;
  Sx bad = {NULL, SX_NONE};
  if (!nc) {
    if (length) *length = bad;
    for (int i = 0; moment_arm && i < n_dof && i < PATH_POLY_MAX_DOF; i++) moment_arm[i] = bad;
    if (velocity) *velocity = bad;
    return;
  }
  /* powers q_i^e, e = 0..order (hash-consing shares them across muscles) */
  Sx pw[PATH_POLY_MAX_DOF][PATH_POLY_MAX_ORDER + 1];
  for (int i = 0; i < n_dof; i++) {
    pw[i][0] = sx_num(g, 1.0);
    for (int e = 1; e <= order; e++) pw[i][e] = e == 1 ? q[i] : sx_mul(pw[i][e - 1], q[i]);
  }
  Sx terms[PATH_POLY_MAX_COEF];
  Sx dl[PATH_POLY_MAX_DOF];
  if (length) {
    for (int k = 0; k < nc; k++) {
      const unsigned char *e = exps + (size_t)k * n_dof;
      Sx m = pw[0][e[0]];
      for (int i = 1; i < n_dof; i++) m = sx_mul(m, pw[i][e[i]]);
      terms[k] = sx_mulc(m, coef[k]);
    }
    *length = sx_sum(g, (uint32_t)nc, terms);
  }
  if (!moment_arm && !velocity) return;
  for (int i = 0; i < n_dof; i++) {
    int nt = 0;
    for (int k = 0; k < nc; k++) {
      const unsigned char *e = exps + (size_t)k * n_dof;
      if (e[i] == 0 || coef[k] == 0.0) continue; /* d(q^0)/dq = 0, not 0 * q^-1 */
      Sx m = pw[i][e[i] - 1];
      for (int j = 0; j < n_dof; j++)
        if (j != i) m = sx_mul(m, pw[j][e[j]]);
      terms[nt++] = sx_mulc(m, coef[k] * e[i]);
    }
    dl[i] = sx_sum(g, (uint32_t)nt, terms);
    if (moment_arm) moment_arm[i] = sx_neg(dl[i]);
  }
  if (velocity) {
    Sx vt[PATH_POLY_MAX_DOF];
    for (int i = 0; i < n_dof; i++) vt[i] = sx_mul(dl[i], qdot[i]);
    *velocity = sx_sum(g, (uint32_t)n_dof, vt);
  }
}

void path_surrogate_sx(const PathSurrogate *s, const Sx *q, const Sx *qdot, Sx *length,
                       Sx *moment_arm, Sx *velocity) {
  Sx qs[PATH_POLY_MAX_DOF], qds[PATH_POLY_MAX_DOF];
  for (int u = 0; u < s->n_dof; u++) {
    qs[u] = q[s->coord[u]];
    if (qdot) qds[u] = qdot[s->coord[u]];
  }
  path_poly_sx(s->n_dof, s->fit.order, s->fit.coef, qs, qdot ? qds : NULL, length, moment_arm,
               velocity);
}
