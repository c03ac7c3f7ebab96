/* path.h: muscle paths — geometry from the model (path points, conditional and moving points,
 * wrapping over cylinders), lengths, lengthening velocities and moment arms; and the
 * polynomial surrogates of docs/FORMULATION.md section 5 that the optimal control problem uses.
 *
 * Geometry is numeric (double): it is evaluated at sample poses to fit the surrogates and to
 * compare with OpenSim. The surrogates are written on expression-graph scalars (sx.h).
 * Library code: no printing; failures return < 0 with a message naming the muscle and element. */
#ifndef HYPOLOAD_PATH_H
#define HYPOLOAD_PATH_H

#include <stddef.h>
#include <stdint.h>

#include "hypoload/osim.h"
#include "hypoload/sx.h"

/* ============================================================================================
 * Polynomial surrogates (section 5)
 * ========================================================================================== */
enum { PATH_POLY_MAX_DOF = 4, PATH_POLY_MAX_ORDER = 9, PATH_POLY_MAX_COEF = 715 };

/* Number of monomials of total degree <= order in n_dof variables: binom(order + n, n);
 * 0 when out of range. */
int path_poly_n_coef(int n_dof, int order);
/* Exponents in the coefficient order of the spec (ORDER POLY_EXPONENTS: e1 outermost):
 * exps[k*n_dof + i] is the exponent of q_i in monomial k. Returns the count, 0 if invalid. */
int path_poly_exponents(int n_dof, int order, unsigned char *exps /* n_coef * n_dof */);
/* l = sum_k c_k phi_k(q) and moment arms d_i = -dl/dq_i (moment_arm may be NULL). */
int path_poly_eval(int n_dof, int order, const double *coef, const double *q, double *length,
                   double *moment_arm);
/* The same on sx scalars: length, moment arms (n_dof) and lengthening velocity
 * v = -sum_i d_i qdot_i (any output pointer may be NULL; qdot may be NULL if velocity is). */
void path_poly_sx(int n_dof, int order, const double *coef, const Sx *q, const Sx *qdot,
                  Sx *length, Sx *moment_arm, Sx *velocity);

typedef struct {
  int n_dof, order, n_coef;
  double coef[PATH_POLY_MAX_COEF];
  double rms_length, max_length;                  /* m, on the fitting samples */
  double rms_arm[PATH_POLY_MAX_DOF], max_arm[PATH_POLY_MAX_DOF]; /* m */
  int accepted;                                   /* thresholds met at this order */
} PathPolyFit;

typedef struct {
  int min_order, max_order; /* 3, 9 */
  double tol_length;        /* RMS length error accepted, m (0.003) */
  double tol_moment_arm;    /* RMS moment-arm error accepted, m (0.003) */
  double span_threshold;    /* |sum over samples of d_i| above which DOF i is spanned (1e-4 m) */
} PathPolyOptions;
PathPolyOptions path_poly_default_options(void);

/* Least squares [A; G_1..G_n] c = [l; d_1..d_n] at one order (dense Householder QR, LAPACK),
 * over S samples: q (S x n_dof, row-major), length (S), moment_arm (S x n_dof). */
int path_poly_fit(int n_samples, int n_dof, const double *q, const double *length,
                  const double *moment_arm, int order, PathPolyFit *fit, HlError *err);
/* Positive (information) results of the fitting and cache functions below. */
enum {
  PATH_FIT_UNMET = 1, /* path_poly_fit_auto: max_order kept without meeting the thresholds */
  PATH_CACHE_MISS = 1 /* path_surrogates_load: no cache, or one keyed differently: fit again */
};

/* Lowest order in [min_order, max_order] meeting the thresholds: 0; PATH_FIT_UNMET when
 * max_order is kept without meeting them (a warning for the caller); < 0 on failure. */
int path_poly_fit_auto(int n_samples, int n_dof, const double *q, const double *length,
                       const double *moment_arm, const PathPolyOptions *opt, PathPolyFit *fit,
                       HlError *err);
/* Sample poses: S x n_coords row-major in [lo, hi]; coordinate c is stratified (one uniform
 * draw in each of S strata, then shuffled) when stratified[c], else i.i.d. uniform.
 * Deterministic for a given seed. Returns 0, or HL_ERR_INPUT for no samples or lo > hi. */
int path_poly_sample(int n_samples, int n_coords, const double *lo, const double *hi,
                     const unsigned char *stratified, uint64_t seed, double *q);
/* spanned[c] = |sum_s d(s, c)| > threshold; returns the number spanned. */
int path_poly_spanned(int n_samples, int n_coords, const double *moment_arm, double threshold,
                      unsigned char *spanned);

/* ============================================================================================
 * Wrapping over a cylinder (in the cylinder's own frame: axis z, centred at the origin)
 * ========================================================================================== */
enum { PATH_WRAP_NONE = 0, PATH_WRAP_INSIDE = 1, PATH_WRAP_WRAPPED = 2, PATH_WRAP_MANDATORY = 3 };

enum {
  PATH_CYLINDER_GEODESIC = 0, /* exact shortest path (default): smooth in the pose */
  PATH_CYLINDER_OPENSIM = 1   /* OpenSim's approximate spiral: its lengths to print precision */
};

typedef struct {
  double radius; /* m */
  double length; /* m, along z, centred */
  int axis;      /* quadrant axis 0, 1, 2 (x, y, z) */
  int sign;      /* quadrant sign: +1, -1, or 0 for "all" */
  int method;    /* PATH_CYLINDER_GEODESIC or PATH_CYLINDER_OPENSIM */
} PathCylinder;

/* Wraps the segment p1-p2 over the cylinder the way OpenSim's WrapCylinder decides it (inside
 * test, quadrant side, long or short way, cylinder length), with the exact geodesic (straight
 * line on the unrolled surface) or, with method PATH_CYLINDER_OPENSIM, OpenSim's approximate
 * spiral (tangent within 0.1 degree). On PATH_WRAP_WRAPPED or _MANDATORY, r1 and r2 are the
 * tangent points and wrap_length the length on the surface between them; otherwise no wrap. */
int path_wrap_cylinder(const PathCylinder *cyl, const double p1[3], const double p2[3],
                       double r1[3], double r2[3], double *wrap_length);
/* Sphere of the given radius centred at the origin of its frame; quadrant as for cylinders. */
typedef struct {
  double radius; /* m */
  int axis, sign;
} PathSphere;
/* As OpenSim's WrapSphere: wraps only a segment that cuts the sphere, along the great circle
 * in the plane of the centre and both ends (the geodesic), on the quadrant's side. */
int path_wrap_sphere(const PathSphere *sph, const double p1[3], const double p2[3], double r1[3],
                     double r2[3], double *wrap_length);

/* Ellipsoid with semi-axes dim along its frame's x, y, z, centred at the origin; quadrant as
 * for cylinders; method as the PathWrap's (hybrid, midpoint, axial). */
enum { PATH_ELLIPSOID_HYBRID = 0, PATH_ELLIPSOID_MIDPOINT = 1, PATH_ELLIPSOID_AXIAL = 2 };
typedef struct {
  double dim[3]; /* m, all > 0 */
  int axis, sign;
  int method;
} PathEllipsoid;
/* As OpenSim's WrapEllipsoid: wraps only a segment that cuts the ellipsoid (then
 * PATH_WRAP_MANDATORY), along the ellipse in which the plane through both ends and a surface
 * point c1 cuts it; c1 comes from OpenSim's axis/fan techniques and is mirrored to the
 * quadrant's side. Tangent points are closed-form and the arc length an accurate integral,
 * so the length is smooth wherever OpenSim's choices are. */
int path_wrap_ellipsoid(const PathEllipsoid *ell, const double p1[3], const double p2[3],
                        double r1[3], double r2[3], double *wrap_length);

/* Parses an OpenSim quadrant name ("+x", "-y", "all", ...) into axis and sign; -1 if unknown. */
int path_quadrant_parse(const char *name, int *axis, int *sign);

/* ============================================================================================
 * Path geometry from a model
 * ========================================================================================== */
enum { PATH_MAX_VERTICES = 64 };

/* A body's frame in ground: x_ground = R x_body + p (R row-major). */
typedef struct {
  double R[9];
  double p[3]; /* m */
} PathFrame;

/* Pose of every body (indexed as OsimModel bodies, 0 = ground) for coordinates q (all model
 * coordinates, rad or m). Supplied by the multibody code; returns 0 or < 0 on failure. */
typedef int (*PathKinematicsFn)(void *ctx, const double *q, PathFrame *frames);

/* One vertex of a computed path: a path point or a wrap tangent point. */
typedef struct {
  int body;         /* body the point moves with */
  double local[3];  /* in that body, m */
  double ground[3]; /* in ground, m */
  int wrap;         /* -1 for path points; the wrap object for tangent points */
  double wrap_length; /* on the second tangent point: length on the surface from the first */
  int point;        /* index in model->points for path points, -1 for tangent points */
} PathVertex;

typedef struct PathSet PathSet;

enum {
  PATH_SKIP_UNSUPPORTED_WRAPS = 1, /* treat unsupported wrap objects as absent (else an error) */
  PATH_OPENSIM_CYLINDERS = 2       /* OpenSim's approximate cylinder spiral (PATH_CYLINDER_OPENSIM)
                                      instead of the geodesic: lengths as OpenSim prints them,
                                      but only piecewise smooth in the pose */
};

/* Resolves every muscle's path of model m (which must outlive the set). Errors name the muscle
 * and the element: a path with fewer than two points, more than PATH_MAX_VERTICES vertices, a
 * wrap object of a kind not supported (torus) unless flags say skip, a
 * moving point without functions. Returns 0 (skipped wraps are counted in *n_skipped when
 * non-NULL) or < 0 with err. */
int path_set_new(const OsimModel *m, int flags, PathSet **out, int *n_skipped, HlError *err);
PathSet *path_set_free(PathSet *ps); /* takes NULL, returns NULL */
const OsimModel *path_set_model(const PathSet *ps);

/* Length of muscle k at a pose (frames of every body, q every coordinate), following
 * OpenSim's GeometryPath: active points (conditional points by their coordinate range, moving
 * points by their functions), then each wrap object on the path segment it changes least (a
 * segment that cuts the object must wrap), iterated when a path has several wraps. verts (room
 * for PATH_MAX_VERTICES) receives the path when non-NULL. Returns 0, or < 0 with err naming the
 * muscle when the path degenerates (fewer than two active points, zero length). */
int path_length(const PathSet *ps, int k, const PathFrame *frames, const double *q,
                double *length, PathVertex *verts, int *nverts, HlError *err);

/* Forces that a path under tension T (N) applies to the bodies, one per vertex (ground frame,
 * acting at verts[i].ground on body verts[i].body): each straight segment pulls its two end
 * vertices towards each other; a wrap pair (first and second tangent point of one object)
 * passes the tension over the surface, so the wrap body receives the pulls of the segments
 * entering and leaving it. The forces sum to zero with zero net moment; their virtual work
 * gives the generalized force T * moment arm. force: nverts x 3. */
void path_point_forces(const PathVertex *verts, int nverts, double tension, double *force);

/* Lengths of all muscles (size nmuscles) and moment arms -dl/dq_c for the coordinates
 * coords[0..nc-1] (arms: nmuscles x nc, row-major; may be NULL), at q. Moment arms are central
 * differences of the length in q_c with every CoordinateCouplerConstraint driven by q_c
 * following it (so knee_angle_r moves knee_angle_r_beta). Optional lengthening velocities
 * v = sum_c (dl/dq_c) qdot_c over the given coordinates (qdot indexed by model coordinate).
 * work: (ncoords + nbodies * 12) doubles. */
int path_eval_all(const PathSet *ps, PathKinematicsFn fk, void *ctx, const double *q, int nc,
                  const int *coords, double *lengths, double *arms, const double *qdot,
                  double *velocities, double *work, HlError *err);
size_t path_eval_work(const PathSet *ps);

/* Generalized forces per unit tension, as OpenSim applies a path's tension to the bodies:
 * gen[k*nc + j] = sum over the path's vertices of the point force (path_point_forces, T = 1)
 * times d(vertex position, fixed in its body)/d q_coords[j] (central differences, couplers
 * followed). Over cylinders and spheres (geodesics) this equals the moment arm -dl/dq; over an
 * ellipsoid OpenSim's planar path is not a geodesic, and this is what its dynamics (SO, joint
 * reactions) use. Also gives the lengths. work: path_force_work(ps) doubles. */
size_t path_force_work(const PathSet *ps);
int path_eval_forces(const PathSet *ps, PathKinematicsFn fk, void *ctx, const double *q, int nc,
                     const int *coords, double *lengths, double *gen, double *work, HlError *err);

/* q[dependent] = scale * fn(q[independent]) for every CoordinateCouplerConstraint. */
void path_apply_couplers(const OsimModel *m, double *q);

/* Body poses from the multibody code (model.h) compiled once as a function of q: a
 * PathKinematicsFn with ctx = the PathModelFk. q must already satisfy the couplers. One
 * PathModelFk holds one workspace: use one per thread. */
typedef struct PathModelFk PathModelFk;
int path_model_fk_new(const OsimModel *m, PathModelFk **out, HlError *err);
PathModelFk *path_model_fk_free(PathModelFk *fk); /* takes NULL, returns NULL */
int path_model_fk(void *ctx, const double *q, PathFrame *frames);

/* ============================================================================================
 * Surrogates for a model's muscles (section 5.3-5.4)
 * ========================================================================================== */
typedef struct {
  int n_coords;                    /* candidate coordinates the muscles may span */
  const int *coords;               /* model coordinate indices, size n_coords */
  const double *lo, *hi;           /* sampling range per candidate, rad or m */
  const unsigned char *stratified; /* per candidate (NULL: all i.i.d. uniform) */
  int n_samples;                   /* 5000 in the spec */
  uint64_t seed;
  PathPolyOptions poly;
} PathFitSpec;

typedef struct {
  int muscle;                       /* model muscle index */
  int n_dof;                        /* spanned coordinates (at most 4) */
  int coord[PATH_POLY_MAX_DOF];     /* their model indices, in candidate order */
  int n_spanned_all;                /* spanned before keeping the 4 largest (> 4: truncated) */
  double l_min, l_max;              /* sampled path length range, m */
  PathPolyFit fit;
  int status;                       /* PATH_SURROGATE_* */
} PathSurrogate;
enum {
  PATH_SURROGATE_OK = 0,    /* thresholds met */
  PATH_SURROGATE_UNMET = 1, /* max order kept without meeting them (= PATH_FIT_UNMET) */
  PATH_SURROGATE_NONE = 2   /* spans none of the candidates (n_dof 0, no fit) */
};

/* Samples poses (other coordinates at q_default, couplers applied), evaluates every listed
 * muscle's length and moment arms about the candidates, finds the spanned ones and fits the
 * lowest acceptable order (muscles NULL: muscle i is model muscle i). l_slack (per listed
 * muscle, may be NULL) is checked against the sampled lengths: a tendon slack length longer
 * than every sampled path is an error naming the muscle. Returns 0 (some fits may have status PATH_SURROGATE_UNMET), or < 0 with err. */
int path_fit_model(const PathSet *ps, PathKinematicsFn fk, void *ctx, const double *q_default,
                   const PathFitSpec *spec, int n_muscles, const int *muscles,
                   const double *l_slack, PathSurrogate *out, HlError *err);

/* The left-side twin of a right-side surrogate (or vice versa): the same coefficients on the
 * coordinates and muscle whose names swap the "_r"/"_l" suffix (docs/FORMULATION.md 5.3: fit the
 * right leg, use it for the left). Returns 0, or HL_ERR_REF with err naming the missing counterpart. */
int path_surrogate_mirror(const OsimModel *m, const PathSurrogate *s, PathSurrogate *out,
                          HlError *err);

/* A fitted surrogate on sx scalars, picking its coordinates out of the model-wide vectors q and
 * qdot (size ncoords; qdot may be NULL when velocity is): length, the moment arm about each of
 * its coordinates (moment_arm[u] is about s->coord[u]; NULL to skip) and the lengthening
 * velocity. The joint moment of muscle m about coordinate s->coord[u] is moment_arm[u] * F_T. */
void path_surrogate_sx(const PathSurrogate *s, const Sx *q, const Sx *qdot, Sx *length,
                       Sx *moment_arm, Sx *velocity);

/* Cache of fitted surrogates (text, one line per muscle, coefficients to 17 digits). The key
 * hashes the model file's bytes, the fit settings and q_default, so a re-scaled model or new
 * settings miss the cache. load returns 0 when loaded, PATH_CACHE_MISS when absent or keyed
 * differently (fit and save), HL_ERR_SYNTAX when the file is malformed (err names file and line). Saving writes a
 * temporary file and renames it into place. */
int path_fit_key(const OsimModel *m, const PathFitSpec *spec, const double *q_default,
                 uint64_t *key, HlError *err);
int path_surrogates_save(const char *path, uint64_t key, const OsimModel *m, int n,
                         const PathSurrogate *s, HlError *err);
int path_surrogates_load(const char *path, uint64_t key, const OsimModel *m, int n,
                         PathSurrogate *s, HlError *err);

/* ============================================================================================
 * A model's paths along a motion (`hypoload paths`)
 * ========================================================================================== */
/* A motion as the path module reads it: frames of every model coordinate's value. */
typedef struct {
  const char *name;        /* for messages (the motion file) */
  size_t n_frames;
  const double *time;      /* n_frames, s */
  const double *const *q;  /* per model coordinate: n_frames values, rad or m; NULL: the
                              coordinate stays at its default value */
} PathMotion;

/* Sampling ranges for surrogates over coords[0..nc-1]: each coordinate's model range, widened
 * to 10 degrees (0.02 m for a translation) beyond the motion where the motion comes closer than
 * that to a limit. mot may be NULL (the model ranges). lo, hi: nc each. */
void path_fit_ranges(const OsimModel *m, const PathMotion *mot, int nc, const int *coords,
                     double *lo, double *hi);

/* Surrogates of every model muscle (out: nmuscles) over spec, through a cache file: with cache
 * non-NULL they are loaded when the file holds them for this model, spec and q_default, else
 * fitted (path_fit_model) and saved. A cache that is malformed or cannot be written is no
 * failure: info says so (its load_error / save_error get the reason). Returns 0, or < 0 with
 * err (the fit, or the model file that cannot be read for the key). */
typedef struct {
  int from_cache;     /* 1: the surrogates were loaded from the cache */
  HlError load_error; /* code < 0: the cache was malformed (then fitted again) */
  HlError save_error; /* code < 0: the fitted surrogates could not be saved */
} PathFitCacheInfo;
int path_fit_cached(const PathSet *ps, PathKinematicsFn fk, void *ctx, const double *q_default,
                    const PathFitSpec *spec, const char *cache, PathSurrogate *out,
                    PathFitCacheInfo *info, HlError *err);

/* Lengths of every muscle at each frame of the motion (lengths: n_frames x nmuscles, row-major),
 * couplers applied, and with nc > 0 the moment arms about coords[0..nc-1] (arms: n_frames x
 * nmuscles x nc; -dl/dq as path_eval_all, or with path_forces the generalized force per unit
 * tension as path_eval_forces). Returns 0, or < 0 with err naming the frame's time and the
 * motion (HL_ERR_NOMEM: no workspace). */
int path_eval_motion(const PathSet *ps, PathKinematicsFn fk, void *ctx, const PathMotion *mot,
                     int nc, const int *coords, int path_forces, double *lengths, double *arms,
                     HlError *err);

#endif
