/* osim.h: the OpenSim model (.osim) and external-loads (.xml) reader and its data model.
 *
 * osim_read_file() turns an OpenSim document into plain C structs. It reads the 4.x layout
 * (Ground, BodySet, JointSet with PhysicalOffsetFrames, sockets) and the 2.x/3.x layout
 * (<Joint> inside each <Body>, location_in_parent/orientation_in_parent, <body> references).
 * Every joint type is stored in one form, the CustomJoint SpatialTransform (six TransformAxis,
 * rotation1..3 then translation1..3), so the multibody code (model.h) has one joint kind.
 * The multibody tree comes from the joint graph whichever way the joints are written, as OpenSim
 * builds it: from ground, a joint whose written child is reached before its written parent is
 * used reversed (OsimJoint.reversed); every body must be reached exactly once (a body that the
 * joints do not connect to ground, and a joint that closes a kinematic loop, are errors).
 *
 * Conventions (as OpenSim; see docs/MODELS_READER.md and the OpenSim oracle data's README):
 *   - lengths m, angles rad, masses kg, inertias kg m^2 about the body's mass centre in body axes;
 *   - a frame offset is {translation p, orientation r}: r are body-fixed X-Y-Z Euler angles,
 *     R = Rx(r0) Ry(r1) Rz(r2), and a point x in the offset frame is p + R x in its parent;
 *   - SpatialTransform: R_FM = R(a1, th1) R(a2, th2) R(a3, th3) (body-fixed successive
 *     rotations about axes given in F), then the translation sum_k t_k a_{3+k} along F axes:
 *     X_FM = [R_FM, p_FM]; X_GB = X_GP X_PF X_FM X_BM^-1.
 *
 * Ownership: an OsimModel owns everything it points to (one arena plus the element arrays);
 * osim_free() releases it. Strings are NUL-terminated and live as long as the model.
 * Index conventions: body 0 is ground; every index is -1 when absent. Numeric properties that a
 * file does not give (neither on the element nor in the document's <defaults>) are NaN, so a
 * consumer can apply the class default it prefers; osim_prop() gives any other numeric property.
 *
 * Errors: the reader never aborts or prints. It returns HL_OK or a negative status and fills
 * err with "file:line: message" naming the element, its name attribute and what was expected.
 * Safe-to-skip content (geometry, unknown forces, probes, controllers) becomes a warning,
 * kept in model->warnings as "file:line: warning: ...". */
#ifndef HYPOLOAD_OSIM_H
#define HYPOLOAD_OSIM_H

#include <stdbool.h>
#include <stddef.h>

#include "hypoload/error.h"
#include "hypoload/arena.h"

/* ---- functions of coordinates (TransformAxis, MovingPathPoint, couplers) ----------------- */
typedef enum {
  OSIM_FN_CONSTANT,         /* value */
  OSIM_FN_LINEAR,           /* coef[0] x + coef[1] */
  OSIM_FN_POLYNOMIAL,       /* coef[0] x^(n-1) + ... + coef[n-1] (highest order first) */
  OSIM_FN_SIMM_SPLINE,      /* cubic spline of Forsythe, Malcolm & Moler; linear extrapolation */
  OSIM_FN_NATURAL_SPLINE,   /* natural cubic spline (zero curvature at ends); linear extrapolation */
  OSIM_FN_PIECEWISE_LINEAR, /* linear interpolation, linear extrapolation with the end slopes */
  OSIM_FN_PIECEWISE_CONSTANT, /* y[k] on [x[k], x[k+1]); y[0] before, y[n-1] after */
  OSIM_FN_MULTIPLIER        /* scale * inner(x) */
} OsimFunctionKind;

typedef struct OsimFunction OsimFunction;
struct OsimFunction {
  OsimFunctionKind kind;
  int line;              /* source line of the function element */
  int n;                 /* knots (splines, piecewise) or coefficients (linear 2, polynomial) */
  double *x, *y;         /* knots, size n, x strictly increasing */
  double *b, *c, *d;     /* per-knot cubic coefficients, size n: on [x_k, x_k+1]
                            f = y_k + b_k dx + c_k dx^2 + d_k dx^3 (piecewise linear: b only) */
  double *coef;          /* linear / polynomial coefficients, size n */
  double value;          /* constant */
  double scale;          /* multiplier */
  const OsimFunction *inner; /* multiplier's function */
};

/* f(x), and f'(x), f''(x) when d1/d2 are non-NULL (as OpenSim: outside the knots the value is
 * extrapolated linearly with the end slope and f'' = 0). */
double osim_function_eval(const OsimFunction *f, double x, double *d1, double *d2);
/* Coefficients of a spline or piecewise-linear function from x, y (size n >= 2; for splines
 * n >= 2 as OpenSim: 2 knots give a line). Fills f->b, f->c, f->d (arena). */
int osim_function_fit(OsimFunction *f, Arena *a);

/* ---- bodies, joints, coordinates ------------------------------------------------------- */
typedef struct {
  const char *name;
  int line;
  double mass;           /* kg */
  double com[3];         /* mass centre in the body frame, m */
  double inertia[6];     /* about the mass centre, body axes: xx yy zz xy xz yz, kg m^2 */
  /* the multibody tree, built from the joint graph as OpenSim builds it (osim.c): */
  int joint;             /* the joint that reaches the body from ground's side (its mobilizer);
                            -1 for ground */
  int parent;            /* the body it is reached from (tree parent); -1 for ground */
} OsimBody;

/* R = Rx(r0) Ry(r1) Rz(r2) (row-major) of body-fixed X-Y-Z Euler angles r, rad. */
void osim_rotation_xyz(const double r[3], double M[9]);

typedef struct {
  double p[3];           /* translation of the offset frame in its body, m */
  double r[3];           /* body-fixed X-Y-Z Euler angles of the offset frame, rad */
} OsimOffset;

/* ORDER OsimJointKind (osim.c builtin_axes counts coordinates per kind). Gimbal: body-fixed
 * X-Y-Z rotations with speeds qdot, as OpenSim. Ball and Free are read the same way (rotations
 * X-Y-Z); OpenSim uses angular velocity as their speeds, see docs/MODELS_READER.md. */
typedef enum {
  OSIM_JOINT_WELD, OSIM_JOINT_PIN, OSIM_JOINT_SLIDER, OSIM_JOINT_PLANAR, OSIM_JOINT_UNIVERSAL,
  OSIM_JOINT_BALL, OSIM_JOINT_FREE, OSIM_JOINT_CUSTOM, OSIM_JOINT_GIMBAL
} OsimJointKind;

/* One axis of the spatial transform: the angle (rotations) or displacement (translations)
 * along `axis` (unit vector in the joint's parent frame F for translations; rotation axes are
 * in the frame produced by the previous rotations, i.e. body-fixed) is fn(q[coord]). */
typedef struct {
  double axis[3];         /* unit vector (normalised on reading) */
  int coord;              /* model coordinate index, -1 when the axis is not driven */
  const OsimFunction *fn; /* NULL: identically zero */
} OsimTransformAxis;

typedef struct {
  const char *name;
  const char *type;       /* element name: "CustomJoint", "PinJoint", ... */
  int line;
  OsimJointKind kind;
  int parent, child;      /* body indices (0 = ground), as written */
  bool reversed;          /* the tree runs through the joint from the written child to the written
                             parent (the child was reached from ground first): the joint mobilizes
                             its parent. X_FM(q) and the coordinates keep their written meaning. */
  OsimOffset in_parent;   /* joint frame F in the parent body */
  OsimOffset in_child;    /* joint frame M in the child body */
  int first_coord, ncoords; /* the joint's own coordinates, consecutive in model->coords */
  OsimTransformAxis axes[6]; /* rotation1..3, translation1..3 */
} OsimJoint;

typedef enum { OSIM_MOTION_ROTATIONAL, OSIM_MOTION_TRANSLATIONAL, OSIM_MOTION_COUPLED } OsimMotion;

typedef struct {
  const char *name;
  int line;
  int joint;              /* owning joint */
  OsimMotion motion;      /* given (2.x/3.x) or derived from the axes it drives (4.x) */
  double default_value;   /* rad or m */
  double default_speed;   /* rad/s or m/s */
  double range[2];        /* min, max */
  bool clamped, locked, prescribed;
  const OsimFunction *prescribed_fn; /* of time, NULL when absent */
} OsimCoordinate;

/* CoordinateCouplerConstraint: q[dependent] = scale_factor * fn(q[independent]). */
typedef struct {
  const char *name;
  int line;
  bool enforced;
  int independent;        /* coordinate index (one independent coordinate is supported) */
  int dependent;
  double scale_factor;
  const OsimFunction *fn;
} OsimCoupler;

typedef struct {
  const char *name;
  int line;
  int body;
  double location[3];     /* in the body frame, m */
  bool fixed;
} OsimMarker;

/* ---- forces: muscles and their paths, actuators ---------------------------------------- */
typedef enum { OSIM_WRAP_CYLINDER, OSIM_WRAP_SPHERE, OSIM_WRAP_ELLIPSOID, OSIM_WRAP_TORUS } OsimWrapKind;

typedef struct {
  const char *name;
  int line;
  OsimWrapKind kind;
  int body;
  double xyz_body_rotation[3]; /* orientation in the body, body-fixed XYZ, rad */
  double translation[3];       /* origin in the body, m */
  bool active;
  int quadrant_axis;      /* -1: "all"; 0, 1, 2: x, y, z */
  int quadrant_sign;      /* +1 or -1 when quadrant_axis >= 0 */
  double radius;          /* cylinder, sphere (m) */
  double length;          /* cylinder (m) */
  double dimensions[3];   /* ellipsoid semi-axes (m) */
  double inner_radius, outer_radius; /* torus (m) */
} OsimWrapObject;

typedef enum { OSIM_POINT_FIXED, OSIM_POINT_CONDITIONAL, OSIM_POINT_MOVING } OsimPointKind;

typedef struct {
  const char *name;
  int line;
  OsimPointKind kind;
  int body;
  double location[3];     /* fixed / conditional location in the body, m */
  int coord;              /* conditional: active while range[0] <= q[coord] <= range[1] */
  double range[2];
  int moving_coord[3];    /* moving: location[k] = moving_fn[k](q[moving_coord[k]]) */
  const OsimFunction *moving_fn[3];
} OsimPathPoint;

typedef enum { OSIM_WRAP_HYBRID, OSIM_WRAP_MIDPOINT, OSIM_WRAP_AXIAL } OsimWrapMethod;

typedef struct {
  int wrap;               /* index in model->wraps */
  OsimWrapMethod method;
  int range[2];           /* path-point range (1-based, -1 -1 = whole path), as in the file */
} OsimPathWrap;

typedef enum {
  OSIM_MUSCLE_THELEN2003, OSIM_MUSCLE_MILLARD2012_EQUILIBRIUM,
  OSIM_MUSCLE_MILLARD2012_ACCELERATION, OSIM_MUSCLE_DEGROOTE_FREGLY2016,
  OSIM_MUSCLE_RIGID_TENDON, OSIM_MUSCLE_SCHUTTE1993, OSIM_MUSCLE_DELP1990,
  OSIM_MUSCLE_OTHER /* any other force with a GeometryPath (PathActuator, ...) */
} OsimMuscleClass;

typedef struct { const char *name; double value; } OsimProp;

typedef struct {
  const char *name;
  const char *type;       /* element name, e.g. "Thelen2003Muscle" */
  int line;
  OsimMuscleClass cls;
  bool applies_force;     /* appliesForce, or !isDisabled (2.x/3.x) */
  /* common Muscle properties (NaN when not given) */
  double max_isometric_force;        /* N */
  double optimal_fiber_length;       /* m */
  double tendon_slack_length;        /* m */
  double pennation_angle_at_optimal; /* rad */
  double max_contraction_velocity;   /* optimal fibre lengths per s */
  double optimal_force;              /* actuator scale */
  double min_control, max_control;
  double activation_time_constant, deactivation_time_constant; /* s */
  bool ignore_tendon_compliance, ignore_activation_dynamics;
  /* path: points model->points[first_point .. first_point+npoints-1] in order, wraps likewise */
  int first_point, npoints;
  int first_wrap, nwraps;
  /* every other numeric property, including nested curve parameters as
   * "ActiveForceLengthCurve/min_norm_active_fiber_length" */
  int nprops;
  OsimProp *props;
} OsimMuscle;

typedef struct {
  const char *name;
  int line;
  int coord;
  double optimal_force;
  double min_control, max_control;
  bool applies_force;
} OsimCoordinateActuator;

/* PointActuator (point force on a body) and TorqueActuator (torque between two bodies). */
typedef struct {
  const char *name;
  int line;
  bool is_torque;
  int body, body_b;        /* point: body; torque: bodyA, bodyB (-1 when absent) */
  double point[3];         /* point actuator */
  double direction[3];     /* force direction or torque axis */
  bool point_is_global, force_is_global;
  double optimal_force, min_control, max_control;
  bool applies_force;
} OsimBodyActuator;

/* ---- the model -------------------------------------------------------------------------- */
typedef struct {
  Arena arena;
  const char *file;        /* as given to the reader */
  const char *name;
  int version;             /* OpenSimDocument Version, e.g. 30000, 40000 */
  double gravity[3];       /* m/s^2 in ground */
  int nbodies;   OsimBody *bodies;           /* [0] = ground */
  int njoints;   OsimJoint *joints;          /* in file order; bodies[].joint/.parent give the tree */
  int ncoords;   OsimCoordinate *coords;     /* grouped by joint, joints in file order */
  int ncouplers; OsimCoupler *couplers;
  int nmarkers;  OsimMarker *markers;
  int nwraps;    OsimWrapObject *wraps;
  int nmuscles;  OsimMuscle *muscles;
  int npoints;   OsimPathPoint *points;
  int npathwraps; OsimPathWrap *pathwraps;
  int nactuators; OsimCoordinateActuator *actuators;
  int nbody_actuators; OsimBodyActuator *body_actuators;
  int nwarnings; const char **warnings;
} OsimModel;

/* Read a model. On success *out owns the model (free with osim_free); on failure *out is NULL
 * and err says why. */
int osim_read_file(const char *path, OsimModel **out, HlError *err);
/* The same from memory; `name` is used in messages. */
int osim_read_memory(const char *buf, size_t len, const char *name, OsimModel **out,
                     HlError *err);
OsimModel *osim_free(OsimModel *m); /* takes NULL, returns NULL */
/* The model's text (model_len bytes, NUL-terminated) with the objects of a ForceSet document
 * (forces_xml, NUL-terminated; forces_name for messages) added to the model's ForceSet, first
 * (OpenSim's force_set_files with replace_force_set false); read the result with
 * osim_read_memory. HL_OK with *out (NUL-terminated, hl_free it) and *outlen; HL_ERR_INPUT when
 * either has no ForceSet objects, HL_ERR_NOMEM (osim_force_set.c). */
int osim_merge_force_set(const char *model_xml, size_t model_len, const char *forces_xml,
                         const char *forces_name, char **out, size_t *outlen, HlError *err);

int osim_find_body(const OsimModel *m, const char *name);  /* -1 if absent */
int osim_find_coord(const OsimModel *m, const char *name);
int osim_find_joint(const OsimModel *m, const char *name);
int osim_find_muscle(const OsimModel *m, const char *name);
int osim_find_wrap(const OsimModel *m, const char *name);
/* A muscle's numeric property by name (as in the file, e.g. "KshapeActive" or
 * "TendonForceLengthCurve/strain_at_one_norm_force"); 1 when found. */
int osim_prop(const OsimMuscle *mu, const char *name, double *value);
double osim_total_mass(const OsimModel *m);

/* ---- external loads (.xml ExternalLoads, mapping data columns to bodies) ---------------- */
typedef struct {
  const char *name;
  int line;
  bool applies;              /* !isDisabled / appliesForce */
  const char *body;          /* applied_to_body */
  const char *force_frame;   /* force_expressed_in_body ("ground" or a body name) */
  const char *point_frame;   /* point_expressed_in_body */
  const char *force_id;      /* column prefix: columns are <id>x, <id>y, <id>z */
  const char *point_id;      /* NULL or "" when the force acts at the body origin */
  const char *torque_id;     /* NULL or "" when there is no free torque */
  const char *data_source;
} OsimExternalForce;

typedef struct {
  Arena arena;
  const char *file;
  const char *name;
  const char *datafile;      /* as written in the file */
  const char *datafile_path; /* resolved relative to the .xml's directory */
  const char *kinematics_file; /* external_loads_model_kinematics_file, NULL when absent */
  double lowpass_cutoff;     /* Hz; -1 when absent */
  int nforces;
  OsimExternalForce *forces;
  int nwarnings; const char **warnings;
} OsimExternalLoads;

int osim_loads_read_file(const char *path, OsimExternalLoads **out, HlError *err);
int osim_loads_read_memory(const char *buf, size_t len, const char *name,
                           OsimExternalLoads **out, HlError *err);
OsimExternalLoads *osim_loads_free(OsimExternalLoads *l);

#endif
