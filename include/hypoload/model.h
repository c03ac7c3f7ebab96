/* model.h: multibody kinematics, inverse dynamics and joint reactions on expression graphs.
 *
 * A ModelTree is the kinematic tree of an OsimModel (osim.h): bodies ordered parents first,
 * each joint's spatial transform a function of the generalized coordinates q (one per model
 * coordinate, in model->coords order; generalized speeds are qdot, as OpenSim's CustomJoint).
 * Everything below is written once on Sx scalars (sx.h): build it in a graph with symbolic or
 * numeric q, qdot, qddot, and compile an SxFunc for numbers or call it inside a bigger graph.
 * model_*_func_new() build such functions; model_id_eval() is the plain-double shortcut.
 *
 * Frames and units: ground frame G, SI units, rotations R map body coordinates to ground
 * coordinates (x_G = o + R x_B). Gravity is an input vector (m/s^2 in G), so a study can set any
 * gravity level; external loads are point forces and free torques on bodies, in G.
 *
 * Inverse dynamics: tau = generalized forces such that the model, with the given gravity and
 * loads, has accelerations qddot. tau_i is N m for rotational coordinates, N for translational
 * ones; constraints are ignored (as OpenSim's InverseDynamicsTool: a coupled coordinate gets its
 * own generalized force). Recursive Newton-Euler in the ground frame.
 *
 * Joint reactions: the wrench that the joint transmits from parent to child (the force on the
 * child by the parent through the joint, and the moment about the child's joint-frame origin),
 * as OpenSim's JointReaction analysis reports it; any applied force (muscles as point forces
 * along their paths, contact, body-weight support) must be in the loads for it to count.
 *
 * Reversed joints (OsimJoint.reversed: the tree reaches the written child first): the joint
 * mobilizes its written parent, X_FM(q) and the coordinates keep their written meaning, so
 * kinematics, tau and the reaction on the written child at M are what the joint written the
 * other way round (with the inverse transform) gives (tests/models/knee_*.osim). */
#ifndef HYPOLOAD_MODEL_H
#define HYPOLOAD_MODEL_H

#include "hypoload/error.h"
#include "hypoload/osim.h"
#include "hypoload/sx.h"

typedef struct {
  const OsimModel *osim; /* borrowed: must outlive the tree */
  int nbodies;           /* including ground (body 0) */
  int ncoords;
  int *order;            /* size nbodies-1: non-ground bodies, each after its tree parent */
  int *joint_of;         /* size nbodies: the joint that mobilizes the body (OsimBody.joint: its
                            written child, or its written parent when the joint is reversed);
                            -1 for ground */
  int *coupled;          /* size ncoords: coupler index when the coordinate is dependent, else -1 */
  double fn_smooth;      /* 0 (model_tree_new): transform and coupler functions exactly as OpenSim;
                            > 0: their spline knots smoothed over this width, in the unit of the
                            function's coordinate (rad or m) -- see model_fn_smooth */
} ModelTree;

int model_tree_new(const OsimModel *m, ModelTree **out, HlError *err);
ModelTree *model_tree_free(ModelTree *t); /* takes NULL, returns NULL */

/* An OpenSim function of one variable on Sx: *v = f(x), *d1 = f'(x), *d2 = f''(x) (each may be
 * NULL). Piecewise functions become if_else chains; evaluation matches osim_function_eval. */
void model_fn(const OsimFunction *f, Sx x, Sx *v, Sx *d1, Sx *d2);
/* The same with the knots of splines and piecewise-linear functions smoothed over a width
 * eps (> 0; 0 is model_fn): each piece-to-piece step is blended by a logistic of width eps,
 * so the function is C-infinity instead of C2 at a spline's interior knots (C1 at its end
 * knots, where OpenSim's linear extrapolation starts), and its f'' (which the inverse dynamics
 * uses) has no kinks. Away from the knots (|x - knot| > 40 eps) the value is the exact one to
 * rounding. Near an interior knot where f''' jumps by J the value changes by at most
 * 0.22 |J| eps^3, f' by 0.13 |J| eps^2, f'' by 0.14 |J| eps; near an end knot where f'' jumps by
 * K (to the extrapolation line) by 0.25 |K| eps^2, 0.18 |K| eps and |K|/2 (for f'', which is
 * then blended over a few eps instead of jumping). Piecewise-constant functions stay exact. */
void model_fn_smooth(const OsimFunction *f, double eps, Sx x, Sx *v, Sx *d1, Sx *d2);

/* Replace the dependent coordinates of enforced CoordinateCouplerConstraints by
 * s f(q_indep) and its time derivatives (q, qd, qdd: size ncoords; qd/qdd may be NULL). */
void model_couple(const ModelTree *t, Sx *q, Sx *qd, Sx *qdd);

/* ---- kinematics --------------------------------------------------------------------- */
typedef struct {
  SxM33 R;     /* body -> ground rotation */
  SxV3 o;      /* body origin in ground, m */
  SxV3 w, v;   /* angular velocity, origin velocity (ground), rad/s, m/s */
  SxV3 al, a;  /* angular acceleration, origin acceleration (ground) */
} ModelBodyKin;

typedef struct {
  SxM33 RF;         /* joint parent frame F -> ground */
  SxV3 oF, oM;      /* origins of the joint frames F (on parent) and M (on child), ground */
  SxV3 axis[6];     /* the six transform axes in ground (rotation axes after the preceding
                       rotations; translations along F axes) */
  Sx dfdq[6];       /* d(angle or displacement of axis k)/d q[axes[k].coord]; 0 when undriven */
} ModelJointKin;

typedef struct {
  SxGraph *g;
  const ModelTree *t;
  int level;            /* 0 positions, 1 + velocities, 2 + accelerations */
  ModelBodyKin *body;   /* size nbodies (ground: identity, zero) */
  ModelJointKin *joint; /* size njoints */
} ModelKin;

/* Kinematics of every body from q (and qd, qdd when non-NULL). Arrays come from arena a. */
int model_kin(const ModelTree *t, SxGraph *g, const Sx *q, const Sx *qd, const Sx *qdd,
              Arena *a, ModelKin *out, HlError *err);

/* A point fixed in a body (p in body coordinates, m): position, velocity, acceleration in G. */
SxV3 model_station_pos(const ModelKin *k, int body, SxV3 p);
SxV3 model_station_vel(const ModelKin *k, int body, SxV3 p);
SxV3 model_station_acc(const ModelKin *k, int body, SxV3 p);
/* Station Jacobian d(position)/dq = d(velocity)/dqdot: J[3*ncoords], row-major (3 rows). */
void model_station_jac(const ModelKin *k, int body, SxV3 p, Sx *J);
/* Body-fixed X-Y-Z Euler angles (rad) of a rotation R = Rx(a[0]) Ry(a[1]) Rz(a[2]): the
 * orientation convention of OpenSim's offset frames and of its BodyKinematics analysis (which
 * reports them in degrees). a[1] in [-pi/2, pi/2]. */
void model_euler_xyz(SxM33 R, Sx a[3]);
/* Whole-body mass centre (position, velocity, acceleration as the level allows). */
void model_com(const ModelKin *k, SxV3 *pos, SxV3 *vel, SxV3 *acc);

/* ---- inverse dynamics and joint reactions ------------------------------------------- */
typedef struct {
  int body;
  SxV3 point;   /* point of application in ground, m */
  SxV3 force;   /* N, ground */
  SxV3 torque;  /* free moment, N m, ground */
} ModelLoad;

typedef struct {
  SxV3 f;       /* force on the written child by the written parent, ground, N (reversed
                   joints too) */
  SxV3 n;       /* moment about the joint's M origin (child side), ground, N m */
} ModelWrench;

/* A path force (a muscle's tension along its path) as point loads: the path runs through the
 * n points x[k] (ground) fixed to bodies body[k] (path points, and wrap-contact points on the
 * wrap object's body); each point gets tension times the unit vectors towards its neighbours.
 * Writes n loads to out; zero-length segments contribute nothing. */
void model_path_loads(SxGraph *g, int n, const int *body, const SxV3 *x, Sx tension, ModelLoad *out);

/* tau[ncoords]; wrench[njoints] (may be NULL). Needs model_kin at level 2. */
int model_id(const ModelKin *k, SxV3 gravity, int nloads, const ModelLoad *loads, Sx *tau,
             ModelWrench *wrench, HlError *err);

/* The JointReaction quantity: on_child != 0 gives the load on the child at the M origin,
 * otherwise the equal and opposite load on the parent at the F origin; `frame` is the body
 * (0 = ground) whose axes express f, m and the point p (p relative to that body's origin). */
void model_reaction(const ModelKin *k, const ModelWrench *w, int joint, int on_child, int frame,
                    SxV3 *f, SxV3 *m, SxV3 *p);

/* ---- compiled functions ------------------------------------------------------------- */
/* Where a load acts and in which frames its input columns are given (OpenSim ExternalForce):
 * the force and torque in force_frame's axes, the point in point_frame (0 = ground for both);
 * a point_frame equal to the body with point (0,0,0) applies the load at the body origin. */
typedef struct {
  int body;
  int force_frame;
  int point_frame;
} ModelLoadSpec;

/* Inverse dynamics as an SxFunc. Inputs: "q", "qd", "qdd" (ncoords each), "gravity" (3),
 * "loads" (9 per load: point, force, torque, in the frames of its spec). Outputs: "tau"
 * (ncoords) and "reaction" (6 per joint: f then n, ground, as ModelWrench). */
SxFunc *model_id_func_new(const ModelTree *t, int nloads, const ModelLoadSpec *loads, HlError *err);
/* Stations: inputs "q", "qd", "qdd"; outputs "pos", "vel", "acc" (3 per station, ground). */
SxFunc *model_station_func_new(const ModelTree *t, int n, const int *bodies,
                               const double *points /* 3n, body coordinates */, HlError *err);
/* BodyKinematics (OpenSim analysis): inputs "q", "qd", "qdd"; outputs "pos", "vel", "acc",
 * 6 per non-ground body in t->order then 6 for the whole-body mass centre: mass centre in
 * ground, then body-fixed X-Y-Z angles (rad; zeros for the whole body) for pos, angular
 * velocity / acceleration in ground for vel / acc. */
SxFunc *model_bodykin_func_new(const ModelTree *t, HlError *err);

#endif
