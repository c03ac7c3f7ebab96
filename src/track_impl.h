/* track_impl.h: what the files of the track module share (not for callers): the problem being
 * built (Build) and the helpers one concept lends another. */
#ifndef HYPOLOAD_TRACK_IMPL_H
#define HYPOLOAD_TRACK_IMPL_H

#include <stdio.h>

#include "hypoload/track.h"
#include "hypoload/track_expr.h"

/* the paper's GRF scale factors, N (docs/FORMULATION.md 6.3: vertical, horizontal) */
static const double GRF_SCALE_V = 50, GRF_SCALE_H = 5.1;

#define NSAMPLE 201 /* reference samples used for bounds */

/* The code of an error a helper that returns a pointer has set (HL_ERR_INPUT when err is NULL). */
static inline int track_err_code(const HlError *err) { return err && err->code < 0 ? err->code : HL_ERR_INPUT; }

static inline int is_trans(const OsimModel *m, int c) { return m->coords[c].motion == OSIM_MOTION_TRANSLATIONAL; }

/* ---- the problem being built (track_nlp.c) ---- */
typedef struct {
  const TrackSpec *s;
  const OsimModel *m;
  ModelTree *tree;
  int n, na, ngc;        /* coordinates, actuators, GRF controls */
  int nm, nr;            /* muscles, reserves */
  int *res_of;           /* per coordinate: reserve index or -1 */
  int *res_coord;
  int xa, xf, uda, udf, ur; /* offsets: activations, tendon forces; their rates; reserves */
  int *act_of;           /* per coordinate: actuator index or -1 */
  int *act_coord;        /* per actuator: coordinate */
  int ndyn;              /* "dynamics" rows: one per coordinate that is not TRACK_COUPLED */
  int *dyn_coord;        /* ndyn: the coordinate of each row */
  long *qcol, *tcol;     /* reference columns (angles, moments) per coordinate, -1 absent */
  double *tscale;        /* moments column factor (BW -> N) */
  long gcol[TRACK_MAX_LOADS][9];
  double gscale[TRACK_MAX_LOADS][9]; /* BW -> N */
  double sup_scale;
  int nx, nu, nd;
  int d_q, d_tau, d_grf, d_sup; /* offsets in the data vector */
  /* contact (grf_mode TRACK_GRF_CONTACT) */
  int ns, ncr;           /* spheres; contact-consistency rows (3 per GRF load) */
  int npc;               /* path rows of the problem block's constraints (after the others) */
  int foot[TRACK_MAX_SPHERES];  /* GRF load of each sphere, -1 none */
  int np, pk, pc;        /* static parameters; index of K and c (-1 fixed) */
  int pcen[TRACK_MAX_SPHERES];  /* index of the sphere's centre parameters (-1 fixed) */
  double *plb, *pub, *p0;
  /* prescribed contact phases (stance_lock): per load the heel and toe sphere, -1 none */
  int lock[TRACK_MAX_LOADS][2];
  int nbnd;              /* boundary rows (periodicity), after every interval's rows */
  int *bnd_state;        /* nbnd: the state of each periodicity row */
  int nlock, d_lock;     /* rows (3 per locked load); data offset (4 per locked load: heel x,
                            heel y, toe y, toe x) */
  int lock_of[TRACK_MAX_LOADS]; /* per load: its index among the locked loads, -1 none */
  int nlocked;           /* locked loads */
  int cop_of[TRACK_MAX_LOADS]; /* per load: index of its CoP-x control after ucop, -1 none */
  int ncop, ucop;        /* CoP controls (one per locked load) and their offset */
  SxFunc *lockf;         /* x -> heel x, heel y, toe y of every locked load (ground) */
  double *lock_x, *lock_w; /* its scratch: a state, the work */
  const char **xname, **uname; /* state and control names (nx, nu) */
  double *xlb, *xub, *ulb, *uub;
  /* the cost's terms: each one's integrand at a point on the problem's graph (they add up to
   * the Lagrange integrand) and the quadrature that integrates them */
  int nterms;
  const char **term_name;
  Sx *term_L;
  OcpQuadrature quad;
  Arena a;
} Build;

struct TrackProblem {
  Build b;
  SxGraph *g;
  OcpProblem *O;
};

/* track_spec.c */
/* 1 when body b is child or below it (walking up the joints) */
int track_in_subtree(const OsimModel *m, int b, int child);
/* track_refid.c */
/* The trial's kinematics column of every coordinate (-1: none, allowed for a locked one). */
int track_coord_columns(const OsimModel *m, const DataTrial *tr, long *qcol, HlError *err);
/* The trial's GRF columns of every load of s: per load force x/y/z, point x/y/z, torque x/y/z
 * (-1: none) and their factor to N / m / N m (body weight for a "BW" column). The force is
 * required, the point too unless need_point is 0, the free torque is optional. */
int track_grf_columns(const TrackSpec *s, int need_point, long gcol[][9], double gscale[][9], HlError *err);
/* The support force f (N, vertical, ground) at body B's mass centre, as a load of
 * model_id_func's layout (point in B's frame, force, torque). */
void track_support_load(const OsimBody *B, double f, double *L);
/* track_nlp.c */
/* the data vector at time t */
void track_data_at(const Build *b, double t, double *d);
void track_build_free(Build *b);
int track_build_init(Build *b, const TrackSpec *s, HlError *err);
/* q, qd, qdd (one per coordinate of m, numeric) with the dependent coordinate of every
 * enforced coupler (TRACK_COUPLED) replaced by s f(q_indep) and its time derivatives. */
void track_couple_values(const OsimModel *m, double *q, double *qd, double *qdd);
OcpProblem *track_build_ocp(Build *b, SxGraph *g, HlError *err);
/* track_contact.c */
/* Spheres, their feet and the static parameters K, c, centres with bounds (OPEN 8) and the
 * initial values of 6.7. Order: K, c (TRACK_FREE_KC), then x, y, z of every sphere that
 * mirrors none (TRACK_FREE_CENTRES). */
int track_contact_init(Build *b, HlError *err);
/* stance_lock: per GRF load the two spheres of its foot farthest apart (heel: lower body x);
 * the rows' data (reference positions) come from lockf at the reference kinematics. */
int track_lock_init(Build *b, HlError *err);
/* The heel and toe sphere centres of every locked foot (4 per load: heel x, heel y, toe y,
 * toe x, ground frame) at kinematics kin, into e. */
void track_lock_points(const Build *b, SxGraph *g, const ModelKin *kin, Sx *e);
/* The contact of every sphere at kinematics kin (level >= 1), K, c and centres from the
 * parameters p (NULL or fixed: the spec's values). */
void track_sphere_forces(const Build *b, SxGraph *g, const ModelKin *kin, const Sx *p, ContactOut *out);
/* The stance lock's bounds after transcription (see track_contact.c); dv: room for four data
 * samples. */
void track_lock_bounds(const Build *b, OcpProblem *O, const TrackProblem *P, double *dv);
/* track_post.c */
/* The cost's terms at the solution: each term's integrand (b->term_L, on the problem's graph,
 * which must still exist, over its symbols S) compiled into one function of (x, u, p, d) and
 * integrated with the quadrature of the objective (ocp.h): OCP_QUAD_MESH sum_k h L(X_k0, U_k,
 * d_k), OCP_QUAD_RADAU sum_k sum_j h B_j L(X_kj, U_k, d_kj), the data d as ocp_set_data got
 * them (data_at). The terms add up to the objective up to rounding. */
int track_cost_terms(const Build *b, const OcpSyms *S, const OcpSolution *sol, TrackResult *r, HlError *err);
/* Post-processes the solution sol of b's problem into r (track_solve's result pass). */
int track_post(const Build *b, const OcpSolution *sol, TrackResult *r, HlError *err);

/* track_check.c */
/* The max worst constraint rows of the solution (largest violation first; bounds of inequality
 * rows respected), named by block, coordinate, muscle or contact and interval; named = 0 labels
 * collocation and continuity rows by state index as track_solve's message always has. */
int track_check_rows(const Build *b, OcpProblem *O, const OcpSolution *sol, int named, TrackFinding *out, int max);
/* r->check: bounds, worst rows, re-integration (docs/RESULTS.md "Credibility checks"). */
int track_check(const Build *b, OcpProblem *O, const OcpSolution *sol, TrackResult *r, HlError *err);

#endif
