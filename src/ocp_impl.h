/* ocp_impl.h: the OcpProblem record shared by the description (ocp.c), the Radau
 * transcription (ocp_radau.c) and the forward-simulation check (ocp_check.c). */
#ifndef HYPOLOAD_OCP_IMPL_H
#define HYPOLOAD_OCP_IMPL_H

#include "hypoload/ocp.h"

#include "hypoload/error.h"
#include "hypoload/sx.h"

enum { DYN_NONE, DYN_EXPLICIT, DYN_IMPLICIT };

struct OcpProblem {
  SxGraph *g;
  int nx, nu, np, nd;
  Sx *x, *xdot, *u, *p, *d, *x0, *xf, t, tf, *s, h; /* symbols (s, h internal) */
  OcpSyms syms;
  char **x_names, **u_names;
  int dyn_kind;
  Sx *dyn; /* nx */
  /* path constraints, all blocks concatenated */
  int m_path;
  Sx *path;
  double *path_lb, *path_ub, *path_scale;
  char **path_names; /* m_path labels "name[i]" */
  int has_L, has_M;
  Sx L, M;
  OcpQuadrature quad;
  int m_bnd;
  Sx *bnd;
  double *bnd_lb, *bnd_ub;
  char **bnd_names;
  double t0, tf_val, tf_lb, tf_ub;
  int free_tf;
  double *xlb, *xub, *x0lb, *x0ub, *xflb, *xfub, *ulb, *uub, *plb, *pub;
  int scaling;
  double *xs_user, *us_user, *ps_user, obj_scale;
  HlError err; /* the last failure (ocp_error) */
  /* transcription */
  int N, deg;
  OcpLayout layout; /* where the NLP's variables and rows are (ocp_layout.c) */
  double tau[OCP_MAX_DEGREE + 1], C[(OCP_MAX_DEGREE + 1) * (OCP_MAX_DEGREE + 1)],
      B[OCP_MAX_DEGREE + 1];
  double *xs, *us, *ps, tfs; /* variable scale factors */
  double *po;                /* parameter offsets: p = ps p~ + po (affine scaling) */
  int p_affine;
  NlpProblem *nlp;
  NlpSxFn *f_coll, *f_mesh, *f_quad, *f_bnd;
  SxFunc *f_ode; /* explicit dynamics [x | u | p | d | t] -> f, for verification */
  int blk_coll, blk_mesh, blk_quad, blk_bnd, blk_cont;
  int *quad_j;   /* the points j used by the Radau quadrature block, n_quad_j */
  int n_quad_j;
  double *data;  /* (N*d+1) x nd */
  int *used_coll, *used_mesh, *used_quad; /* per point-function input: does it matter */
  double build_s;
};

/* Records the failure in O->err; returns code (a negative HL_ERR_* code). */
int ocp_fail(OcpProblem *O, int code, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
/* n doubles set to v (one spare so n = 0 still allocates); NULL when out of memory. */
double *ocp_filled(int n, double v);

#endif
