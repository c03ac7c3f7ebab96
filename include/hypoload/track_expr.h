/* track_expr.h: a problem block's cost terms and constraints (plan.h HlExpr) compiled to
 * expression-graph scalars (sx.h) at one point of the transcription.
 *
 * The tracking builder (track_nlp.c) makes the symbols of one mesh point and describes them in a
 * TrackExprVars; track_expr_cost() turns every `cost.NAME = ...` of the problem into one
 * integrand (the expression under `integral(...)`, times its factors) and track_expr_path()
 * turns every `constraints.NAME = lhs <= rhs` into a path constraint g with bounds. Sums over
 * sets (muscles, rotations, ...) are unrolled over the members the builder lists. A quantity
 * the builder does not have (q_ref of a coordinate without data, grf(3) on a one-foot model, a
 * muscle name not in the model) is an error naming the study file, line and what was expected.
 *
 * Units: every value is SI (plan.h stores SI); angles rad. */
#ifndef HYPOLOAD_TRACK_EXPR_H
#define HYPOLOAD_TRACK_EXPR_H

#include <stddef.h>

#include "hypoload/plan.h"
#include "hypoload/sx.h"

/* Symbols of one point. Arrays are indexed like the name arrays beside them. An entry whose
 * Sx is invalid (sx_valid() == 0) is "not available" (no reference data, no reserve there). */
typedef struct {
  SxGraph *g;
  /* coordinates (all of the model's, in model order) */
  int ncoords;
  const char *const *coord_name;
  const int *coord_translational; /* 1: translation (m), 0: rotation (rad) */
  const int *coord_pelvis;        /* 1: an unactuated (pelvis) coordinate */
  const Sx *q, *qdot, *qddot;
  const Sx *q_ref, *qdot_ref;
  const Sx *moment, *moment_ref;  /* net generalized force from the ID; its reference */
  /* muscles (those in the problem, in the builder's order) */
  int nmuscles;
  const char *const *muscle_name;
  const Sx *activation, *activation_dot;
  const Sx *tendon_force;         /* N */
  const Sx *tendon_force_norm, *tendon_force_norm_dot;
  const double *volume_fraction;  /* P_V, percent of the summed volume (docs/FORMULATION.md 7) */
  /* ground reaction: ngrf components, 0..5 = right AP, vertical, ML, left AP, vertical, ML */
  int ngrf;
  const Sx *grf, *grf_ref;
  /* reserve actuators: one per muscle-driven coordinate */
  int nreserves;
  const char *const *reserve_name; /* the coordinate's name */
  const Sx *reserve;
  /* bound_scale(x): max(|lower|, |upper|) of the variable x; returns 0 and sets *scale, or -1
   * when x is not a bounded variable of the problem. */
  int (*bound_scale)(void *ud, Sx x, double *scale);
  void *ud;
} TrackExprVars;

typedef struct {
  const char *name;  /* the term's name ("effort") */
  Sx integrand;      /* weight times the integrand: the term is the integral of this over time */
} TrackExprTerm;

typedef struct {
  const char *name;  /* the constraint's name */
  Sx g;              /* lb <= g <= ub at every mesh point */
  double lb, ub;
} TrackExprPath;

/* Compiles problem p's cost terms. Every term must be a sum of products of constants with
 * integral(...) (the only kind of term the transcription integrates). out has room for
 * p->ncosts terms; returns the number written, or < 0 (HL_ERR_INPUT) with err at the term's place
 * in the study ("cost.NAME: ..."). */
int track_expr_cost(const HlProblem *p, const TrackExprVars *v, TrackExprTerm *out, HlError *err);
/* Compiles problem p's constraints (an ==, <= or >= whose sides are point expressions).
 * out has room for p->nconstraints; returns the number written or < 0 (err). */
int track_expr_path(const HlProblem *p, const TrackExprVars *v, TrackExprPath *out, HlError *err);
/* One expression (no integral) at the point; for tests and for the analyses. Returns 0 or < 0. */
int track_expr_eval(const HlExpr *e, const TrackExprVars *v, Sx *out, HlError *err);

#endif
