/* osim.c: the .osim reader: OpenSim 4.x and 2.x/3.x documents into OsimModel (see osim.h). */
#include <libxml/parser.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "osim_impl.h"

/* Reader state: the model under construction and the capacities of its arrays. */
typedef struct {
  OsimRd rd;
  OsimModel *m;
  xmlNode *defaults;
  int cap_bodies, cap_joints, cap_coords, cap_couplers, cap_markers, cap_wraps, cap_muscles,
      cap_points, cap_pathwraps, cap_actuators, cap_body_actuators;
  const OsimFunction *identity; /* LinearFunction 1 x + 0, shared by the built-in joint types */
  xmlNode **body_node;          /* size nbodies: the Body (or Ground) element, for its <components> */
  int cap_body_node;
  xmlNode **joint_node;         /* size njoints: the joint element, for messages about the tree */
  int cap_joint_node;
} Rd;

#define PUSH(R, arr, cnt, cap) osim_push((void **)&(R)->m->arr, &(R)->m->cnt, &(R)->cap, sizeof *(R)->m->arr)
#define NOMEM(R, node) osim_fail(&(R)->rd, node, HL_ERR_NOMEM, "out of memory")

static const char *astr(Rd *r, const char *s) {
  char *c = arena_strdup(&r->m->arena, s ? s : "");
  if (!c) NOMEM(r, NULL);
  return c;
}

/* Last component of an OpenSim component path ("/bodyset/femur_r" -> "femur_r"), trimmed. */
void osim_path_leaf(const char *s, char *out, size_t len) {
  while (*s == ' ' || *s == '\t' || *s == '\n' || *s == '\r') s++;
  size_t k = strlen(s);
  while (k && (s[k - 1] == ' ' || s[k - 1] == '\t' || s[k - 1] == '\n' || s[k - 1] == '\r')) k--;
  const char *leaf = s;
  for (size_t i = 0; i < k; i++)
    if (s[i] == '/') leaf = s + i + 1;
  size_t n = (size_t)(s + k - leaf);
  if (n >= len) n = len - 1;
  memcpy(out, leaf, n);
  out[n] = 0;
}

/* Name lookups: one linear scan per element kind (models have tens of elements). */
#define OSIM_FIND(fn, arr, count)                                   \
  int fn(const OsimModel *m, const char *name) {                    \
    for (int i = 0; i < m->count; i++)                              \
      if (strcmp(m->arr[i].name, name) == 0) return i;              \
    return -1;                                                      \
  }
OSIM_FIND(osim_find_body, bodies, nbodies)
OSIM_FIND(osim_find_coord, coords, ncoords)
OSIM_FIND(osim_find_joint, joints, njoints)
OSIM_FIND(osim_find_muscle, muscles, nmuscles)
OSIM_FIND(osim_find_wrap, wraps, nwraps)
#undef OSIM_FIND

int osim_prop(const OsimMuscle *mu, const char *name, double *value) {
  for (int i = 0; i < mu->nprops; i++)
    if (strcmp(mu->props[i].name, name) == 0) {
      if (value) *value = mu->props[i].value;
      return 1;
    }
  return 0;
}
double osim_total_mass(const OsimModel *m) {
  double s = 0;
  for (int i = 1; i < m->nbodies; i++) s += m->bodies[i].mass;
  return s;
}

/* Body-fixed X-Y-Z Euler angles <-> rotation matrix (row-major), the offset-frame convention. */
void osim_rotation_xyz(const double r[3], double M[9]) {
  double c1 = cos(r[0]), s1 = sin(r[0]), c2 = cos(r[1]), s2 = sin(r[1]), c3 = cos(r[2]), s3 = sin(r[2]);
  M[0] = c2 * c3;                M[1] = -c2 * s3;               M[2] = s2;
  M[3] = c1 * s3 + s1 * s2 * c3; M[4] = c1 * c3 - s1 * s2 * s3; M[5] = -s1 * c2;
  M[6] = s1 * s3 - c1 * s2 * c3; M[7] = s1 * c3 + c1 * s2 * s3; M[8] = c1 * c2;
}
static void m_to_euler(const double M[9], double r[3]) {
  double s2 = M[2] > 1 ? 1 : M[2] < -1 ? -1 : M[2];
  r[1] = asin(s2);
  r[0] = atan2(-M[5], M[8]);
  r[2] = atan2(-M[1], M[0]);
}
/* a := a * b (apply b inside a): p = pa + Ra pb, R = Ra Rb */
static void offset_compose(OsimOffset *a, const OsimOffset *b) {
  double A[9], B[9], C[9];
  osim_rotation_xyz(a->r, A);
  osim_rotation_xyz(b->r, B);
  for (int i = 0; i < 3; i++) {
    a->p[i] += A[3 * i] * b->p[0] + A[3 * i + 1] * b->p[1] + A[3 * i + 2] * b->p[2];
    for (int j = 0; j < 3; j++) C[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
  }
  m_to_euler(C, a->r);
}

/* A frame reference (a body name, a component path to a body, or to a PhysicalOffsetFrame in a
 * body's <components>): the body index, and the frame's offset in that body composed into *off
 * (identity for a body). Error when unknown. */
static int frame_at(Rd *r, const xmlNode *at, const char *text, OsimOffset *off, int depth) {
  char leaf[256];
  osim_path_leaf(text, leaf, sizeof leaf);
  int b = osim_find_body(r->m, leaf);
  if (b >= 0) return b;
  for (int i = 0; i < r->m->nbodies && depth < 8; i++) {
    xmlNode *comps = r->body_node ? osim_child(r->body_node[i], "components") : NULL;
    for (xmlNode *f = osim_first_elem(comps); f; f = osim_next_elem(f)) {
      if (!osim_is(f, "PhysicalOffsetFrame") || strcmp(osim_name_attr(f), leaf) != 0) continue;
      OsimOffset mine = {{0, 0, 0}, {0, 0, 0}}, parent = {{0, 0, 0}, {0, 0, 0}};
      osim_child_vec(&r->rd, f, "translation", mine.p, 3);
      osim_child_vec(&r->rd, f, "orientation", mine.r, 3);
      xmlNode *sp = osim_socket(f, "socket_parent");
      const char *pt = sp ? osim_text(sp) : "..";
      char pl[256];
      osim_path_leaf(pt, pl, sizeof pl);
      int pb = (!*pl || strcmp(pl, "..") == 0) ? i : frame_at(r, sp, pt, &parent, depth + 1);
      if (pb < 0) return -1;
      offset_compose(&parent, &mine);
      if (off) offset_compose(off, &parent);
      return pb;
    }
  }
  osim_fail(&r->rd, at, HL_ERR_REF, "unknown body or frame '%s'%s", leaf, *leaf ? "" : " (empty reference)");
  return -1;
}

/* Body index from a reference that must name a body itself (2.x/3.x references). */
static int body_ref(Rd *r, const xmlNode *at, const char *text) {
  char leaf[256];
  osim_path_leaf(text, leaf, sizeof leaf);
  int b = osim_find_body(r->m, leaf);
  if (b < 0)
    osim_fail(&r->rd, at, HL_ERR_REF, "unknown body or frame '%s'%s", leaf,
              *leaf ? "" : " (empty reference)");
  return b;
}

/* A point given in a referenced frame: body index, location converted to body coordinates. */
static int point_at(Rd *r, const xmlNode *at, const char *text, double loc[3]) {
  OsimOffset off = {{0, 0, 0}, {0, 0, 0}};
  int b = frame_at(r, at, text, &off, 0);
  if (b < 0) return b;
  double M[9], x[3] = {loc[0], loc[1], loc[2]};
  osim_rotation_xyz(off.r, M);
  for (int i = 0; i < 3; i++) loc[i] = off.p[i] + M[3 * i] * x[0] + M[3 * i + 1] * x[1] + M[3 * i + 2] * x[2];
  return b;
}

static int coord_ref(Rd *r, const xmlNode *at, const char *text) {
  char leaf[256];
  osim_path_leaf(text, leaf, sizeof leaf);
  int c = osim_find_coord(r->m, leaf);
  if (c < 0) osim_fail(&r->rd, at, HL_ERR_REF, "unknown coordinate '%s'", leaf);
  return c;
}

/* ---- functions ------------------------------------------------------------------------- */
static const OsimFunction *parse_function(Rd *r, xmlNode *n);

/* The function held by a property element (directly, or inside a <function> wrapper). */
static const OsimFunction *function_in(Rd *r, xmlNode *prop) {
  for (xmlNode *c = osim_first_elem(prop); c; c = osim_next_elem(c)) {
    if (osim_is(c, "function")) return function_in(r, c);
    return parse_function(r, c);
  }
  return NULL;
}

static int read_array(Rd *r, xmlNode *n, const char *name, double **out) {
  xmlNode *c = osim_child(n, name);
  if (!c) return osim_fail(&r->rd, n, HL_ERR_INPUT, "missing <%s>", name), -1;
  int k = osim_nums(osim_text(c), NULL, 0);
  if (k < 0) return osim_fail(&r->rd, c, HL_ERR_INPUT, "expected numbers, found '%.40s'", osim_text(c)), -1;
  double *v = arena_calloc(&r->m->arena, (size_t)(k ? k : 1), sizeof(double));
  if (!v) return NOMEM(r, c), -1;
  osim_nums(osim_text(c), v, k);
  for (int i = 0; i < k; i++)
    if (!isfinite(v[i]))
      return osim_fail(&r->rd, c, HL_ERR_INPUT, "must hold finite numbers, found '%.40s'", osim_text(c)), -1;
  *out = v;
  return k;
}

static const OsimFunction *parse_function(Rd *r, xmlNode *n) {
  OsimFunction *f = arena_calloc(&r->m->arena, 1, sizeof *f);
  if (!f) return NOMEM(r, n), NULL;
  f->line = osim_line(n);
  if (osim_is(n, "Constant")) {
    f->kind = OSIM_FN_CONSTANT;
    if (osim_child_num(&r->rd, n, "value", &f->value) == 0) f->value = 0;
    return f;
  }
  if (osim_is(n, "LinearFunction") || osim_is(n, "PolynomialFunction")) {
    bool lin = osim_is(n, "LinearFunction");
    f->kind = lin ? OSIM_FN_LINEAR : OSIM_FN_POLYNOMIAL;
    f->n = read_array(r, n, "coefficients", &f->coef);
    if (f->n < 0) return NULL;
    if (lin && f->n != 2)
      return osim_fail(&r->rd, n, HL_ERR_INPUT, "expected 2 coefficients (slope, intercept), found %d", f->n), NULL;
    if (!lin && f->n < 1)
      return osim_fail(&r->rd, n, HL_ERR_INPUT, "expected at least one coefficient"), NULL;
    return f;
  }
  if (osim_is(n, "SimmSpline") || osim_is(n, "NaturalCubicSpline") ||
      osim_is(n, "PiecewiseLinearFunction") || osim_is(n, "PiecewiseConstantFunction")) {
    /* OpenSim 4 converts 2.x NaturalCubicSpline to SimmSpline on loading; do the same so that
     * 2.x models give what OpenSim 4 computes. */
    if (osim_is(n, "SimmSpline") || (osim_is(n, "NaturalCubicSpline") && r->m->version < 30000))
      f->kind = OSIM_FN_SIMM_SPLINE;
    else if (osim_is(n, "NaturalCubicSpline")) f->kind = OSIM_FN_NATURAL_SPLINE;
    else if (osim_is(n, "PiecewiseLinearFunction")) f->kind = OSIM_FN_PIECEWISE_LINEAR;
    else f->kind = OSIM_FN_PIECEWISE_CONSTANT;
    int nx = read_array(r, n, "x", &f->x);
    if (nx < 0) return NULL;
    int ny = read_array(r, n, "y", &f->y);
    if (ny < 0) return NULL;
    if (nx != ny)
      return osim_fail(&r->rd, n, HL_ERR_INPUT, "<x> has %d values but <y> has %d", nx, ny), NULL;
    if (nx < (f->kind == OSIM_FN_PIECEWISE_CONSTANT ? 1 : 2))
      return osim_fail(&r->rd, n, HL_ERR_INPUT, "expected at least 2 knots, found %d", nx), NULL;
    for (int i = 1; i < nx; i++)
      if (!(f->x[i] > f->x[i - 1]))
        return osim_fail(&r->rd, n, HL_ERR_INPUT,
                         "knots must increase strictly (x[%d] = %g after x[%d] = %g)", i, f->x[i],
                         i - 1, f->x[i - 1]), NULL;
    f->n = nx;
    if (osim_function_fit(f, &r->m->arena) != HL_OK) return NOMEM(r, n), NULL;
    return f;
  }
  if (osim_is(n, "MultiplierFunction")) {
    f->kind = OSIM_FN_MULTIPLIER;
    f->scale = 1.0;
    if (osim_child_num(&r->rd, n, "scale", &f->scale) < 0) return NULL;
    xmlNode *fn = osim_child(n, "function");
    if (!fn) return osim_fail(&r->rd, n, HL_ERR_INPUT, "missing <function>"), NULL;
    f->inner = function_in(r, fn);
    if (!f->inner) {
      if (r->rd.status == 0) osim_fail(&r->rd, fn, HL_ERR_INPUT, "expected a function element");
      return NULL;
    }
    return f;
  }
  osim_fail(&r->rd, n, HL_ERR_UNSUPPORTED,
            "function type not supported (expected Constant, LinearFunction, PolynomialFunction, "
            "SimmSpline, NaturalCubicSpline, PiecewiseLinearFunction, PiecewiseConstantFunction "
            "or MultiplierFunction)");
  return NULL;
}

/* ---- bodies and wrap objects ----------------------------------------------------------- */
static void parse_wraps(Rd *r, xmlNode *set, int body) {
  xmlNode *objs = osim_child(set, "objects");
  for (xmlNode *w = osim_first_elem(objs); w && r->rd.status == 0; w = osim_next_elem(w)) {
    OsimWrapObject *o = PUSH(r, wraps, nwraps, cap_wraps);
    if (!o) return (void)NOMEM(r, w);
    o->name = astr(r, osim_name_attr(w));
    o->line = osim_line(w);
    o->body = body;
    o->active = true;
    o->quadrant_axis = -1;
    o->quadrant_sign = 1;
    o->radius = o->length = o->inner_radius = o->outer_radius = NAN;
    o->dimensions[0] = o->dimensions[1] = o->dimensions[2] = NAN;
    if (osim_is(w, "WrapCylinder")) o->kind = OSIM_WRAP_CYLINDER;
    else if (osim_is(w, "WrapSphere")) o->kind = OSIM_WRAP_SPHERE;
    else if (osim_is(w, "WrapEllipsoid")) o->kind = OSIM_WRAP_ELLIPSOID;
    else if (osim_is(w, "WrapTorus")) o->kind = OSIM_WRAP_TORUS;
    else {
      osim_fail(&r->rd, w, HL_ERR_UNSUPPORTED,
                "wrap object type not supported (expected WrapCylinder, WrapSphere, WrapEllipsoid or WrapTorus)");
      return;
    }
    osim_child_vec(&r->rd, w, "xyz_body_rotation", o->xyz_body_rotation, 3);
    osim_child_vec(&r->rd, w, "translation", o->translation, 3);
    osim_child_bool(&r->rd, w, "active", &o->active);
    osim_child_num(&r->rd, w, "radius", &o->radius);
    osim_child_num(&r->rd, w, "length", &o->length);
    osim_child_vec(&r->rd, w, "dimensions", o->dimensions, 3);
    osim_child_num(&r->rd, w, "inner_radius", &o->inner_radius);
    osim_child_num(&r->rd, w, "outer_radius", &o->outer_radius);
    xmlNode *q = osim_child(w, "quadrant");
    if (q) {
      char s[16];
      osim_path_leaf(osim_text(q), s, sizeof s);
      const char *p = s;
      if (strcmp(p, "all") == 0 || !*p) {
        o->quadrant_axis = -1;
      } else {
        o->quadrant_sign = 1;
        if (*p == '-') o->quadrant_sign = -1, p++;
        else if (*p == '+') p++;
        if ((*p == 'x' || *p == 'y' || *p == 'z') && !p[1]) o->quadrant_axis = *p - 'x';
        else osim_fail(&r->rd, q, HL_ERR_INPUT, "expected all, x, -x, y, -y, z or -z, found '%s'", s);
      }
    }
  }
}

static int add_body(Rd *r, xmlNode *b, const char *name) {
  xmlNode **slot = osim_push((void **)&r->body_node, &(int){r->m->nbodies}, &r->cap_body_node, sizeof *slot);
  OsimBody *o = slot ? PUSH(r, bodies, nbodies, cap_bodies) : NULL;
  if (!o) return NOMEM(r, b);
  *slot = b;
  o->name = astr(r, name);
  o->line = osim_line(b);
  if (!b) return 0;
  if (osim_child_num(&r->rd, b, "mass", &o->mass) < 0) return r->rd.status;
  osim_child_vec(&r->rd, b, "mass_center", o->com, 3);
  xmlNode *in = osim_child(b, "inertia");
  if (in) {
    double v[6];
    int k = osim_nums(osim_text(in), v, 6);
    if (k == 6) memcpy(o->inertia, v, sizeof v);
    else if (k == 3) memcpy(o->inertia, v, 3 * sizeof *v);
    else return osim_fail(&r->rd, in, HL_ERR_INPUT, "expected 6 numbers (Ixx Iyy Izz Ixy Ixz Iyz)");
    for (int i = 0; i < k; i++)
      if (!isfinite(v[i])) return osim_fail(&r->rd, in, HL_ERR_INPUT, "must hold finite numbers, found '%.40s'", osim_text(in));
  } else {
    static const char *names[6] = {"inertia_xx", "inertia_yy", "inertia_zz",
                                   "inertia_xy", "inertia_xz", "inertia_yz"};
    for (int i = 0; i < 6; i++) osim_child_num(&r->rd, b, names[i], &o->inertia[i]);
  }
  if (!(o->mass >= 0) || !isfinite(o->mass))
    return osim_fail(&r->rd, b, HL_ERR_INPUT, "mass must be a finite number >= 0, found %g", o->mass);
  return r->rd.status;
}

/* ---- joints ---------------------------------------------------------------------------- */
static bool is_joint_name(const xmlNode *n) {
  static const char *names[] = {"WeldJoint", "PinJoint", "SliderJoint", "PlanarJoint",
                                "UniversalJoint", "BallJoint", "FreeJoint", "CustomJoint",
                                "GimbalJoint", "EllipsoidJoint", "ScapulothoracicJoint",
                                "ConstantCurvatureJoint"};
  for (size_t i = 0; i < sizeof names / sizeof *names; i++)
    if (osim_is(n, names[i])) return true;
  return false;
}

static void parse_coords(Rd *r, OsimJoint *j, int ji, xmlNode *list) {
  j->first_coord = r->m->ncoords;
  for (xmlNode *c = osim_first_elem(list); c && r->rd.status == 0; c = osim_next_elem(c)) {
    if (!osim_is(c, "Coordinate")) {
      osim_fail(&r->rd, c, HL_ERR_INPUT, "expected <Coordinate>");
      return;
    }
    if (osim_find_coord(r->m, osim_name_attr(c)) >= 0) {
      osim_fail(&r->rd, c, HL_ERR_INPUT, "a coordinate named '%s' already exists", osim_name_attr(c));
      return;
    }
    OsimCoordinate *q = PUSH(r, coords, ncoords, cap_coords);
    if (!q) return (void)NOMEM(r, c);
    q->name = astr(r, osim_name_attr(c));
    if (!*q->name) {
      osim_fail(&r->rd, c, HL_ERR_INPUT, "a Coordinate needs a name attribute");
      return;
    }
    q->line = osim_line(c);
    q->joint = ji;
    q->motion = OSIM_MOTION_ROTATIONAL;
    q->range[0] = -INFINITY;
    q->range[1] = INFINITY;
    const char *mt = osim_child_str(&r->rd, c, "motion_type");
    if (mt) {
      if (strcmp(mt, "translational") == 0) q->motion = OSIM_MOTION_TRANSLATIONAL;
      else if (strcmp(mt, "coupled") == 0) q->motion = OSIM_MOTION_COUPLED;
      else if (strcmp(mt, "rotational") != 0)
        osim_fail(&r->rd, c, HL_ERR_INPUT, "motion_type must be rotational, translational or coupled, found '%s'", mt);
    }
    osim_child_num(&r->rd, c, "default_value", &q->default_value);
    osim_child_num(&r->rd, c, "default_speed_value", &q->default_speed);
    osim_child_vec(&r->rd, c, "range", q->range, 2);
    osim_child_bool(&r->rd, c, "clamped", &q->clamped);
    osim_child_bool(&r->rd, c, "locked", &q->locked);
    osim_child_bool(&r->rd, c, "prescribed", &q->prescribed);
    xmlNode *pf = osim_child(c, "prescribed_function");
    if (pf && osim_first_elem(pf)) q->prescribed_fn = function_in(r, pf);
    if (q->range[0] > q->range[1])
      osim_fail(&r->rd, c, HL_ERR_INPUT, "range minimum %g is above its maximum %g", q->range[0], q->range[1]);
  }
  j->ncoords = r->m->ncoords - j->first_coord;
}

static void set_axis(OsimTransformAxis *a, double x, double y, double z, int coord, const OsimFunction *fn) {
  a->axis[0] = x, a->axis[1] = y, a->axis[2] = z;
  a->coord = coord;
  a->fn = fn;
}

/* Built-in joint types as spatial transforms of their own coordinates. */
static void builtin_axes(Rd *r, OsimJoint *j, xmlNode *n) {
  int c0 = j->first_coord, nc = j->ncoords;
  static const int need[] = {0, 1, 1, 3, 2, 3, 6, -1, 3}; /* ORDER OsimJointKind */
  /* default axes: rotations z, x, y would not suit XYZ; each type sets what it uses */
  set_axis(&j->axes[0], 1, 0, 0, -1, NULL);
  set_axis(&j->axes[1], 0, 1, 0, -1, NULL);
  set_axis(&j->axes[2], 0, 0, 1, -1, NULL);
  set_axis(&j->axes[3], 1, 0, 0, -1, NULL);
  set_axis(&j->axes[4], 0, 1, 0, -1, NULL);
  set_axis(&j->axes[5], 0, 0, 1, -1, NULL);
  if (need[j->kind] >= 0 && nc != need[j->kind]) {
    osim_fail(&r->rd, n, HL_ERR_INPUT, "a %s has %d coordinate%s, found %d", j->type,
              need[j->kind], need[j->kind] == 1 ? "" : "s", nc);
    return;
  }
  const OsimFunction *id = r->identity;
  switch (j->kind) {
  case OSIM_JOINT_WELD: break;
  case OSIM_JOINT_PIN:
    set_axis(&j->axes[0], 0, 0, 1, c0, id);
    set_axis(&j->axes[2], 1, 0, 0, -1, NULL);
    break;
  case OSIM_JOINT_SLIDER: set_axis(&j->axes[3], 1, 0, 0, c0, id); break;
  case OSIM_JOINT_PLANAR:
    set_axis(&j->axes[0], 0, 0, 1, c0, id);
    set_axis(&j->axes[2], 1, 0, 0, -1, NULL);
    set_axis(&j->axes[3], 1, 0, 0, c0 + 1, id);
    set_axis(&j->axes[4], 0, 1, 0, c0 + 2, id);
    break;
  case OSIM_JOINT_UNIVERSAL:
    set_axis(&j->axes[0], 1, 0, 0, c0, id);
    set_axis(&j->axes[1], 0, 1, 0, c0 + 1, id);
    break;
  case OSIM_JOINT_FREE:
    set_axis(&j->axes[3], 1, 0, 0, c0 + 3, id);
    set_axis(&j->axes[4], 0, 1, 0, c0 + 4, id);
    set_axis(&j->axes[5], 0, 0, 1, c0 + 5, id);
    __attribute__((fallthrough)); /* rotations as a ball joint */
  case OSIM_JOINT_BALL:
  case OSIM_JOINT_GIMBAL:
    set_axis(&j->axes[0], 1, 0, 0, c0, id);
    set_axis(&j->axes[1], 0, 1, 0, c0 + 1, id);
    set_axis(&j->axes[2], 0, 0, 1, c0 + 2, id);
    break;
  case OSIM_JOINT_CUSTOM: break;
  }
}

static bool constant_like(const OsimFunction *f) {
  while (f->kind == OSIM_FN_MULTIPLIER) f = f->inner;
  return f->kind == OSIM_FN_CONSTANT;
}

static void custom_axes(Rd *r, OsimJoint *j, xmlNode *n) {
  xmlNode *st = osim_child(n, "SpatialTransform");
  if (!st) return (void)osim_fail(&r->rd, n, HL_ERR_INPUT, "a CustomJoint needs a <SpatialTransform>");
  static const char *names[6] = {"rotation1", "rotation2", "rotation3",
                                 "translation1", "translation2", "translation3"};
  int k = 0;
  for (xmlNode *t = osim_first_elem(st); t && r->rd.status == 0; t = osim_next_elem(t)) {
    if (!osim_is(t, "TransformAxis")) {
      osim_fail(&r->rd, t, HL_ERR_INPUT, "expected <TransformAxis>");
      return;
    }
    int idx = k;
    for (int i = 0; i < 6; i++)
      if (strcmp(osim_name_attr(t), names[i]) == 0) idx = i;
    if (idx >= 6) return (void)osim_fail(&r->rd, t, HL_ERR_INPUT, "more than six TransformAxis");
    k = idx + 1;
    OsimTransformAxis *a = &j->axes[idx];
    a->coord = -1;
    double ax[3] = {idx % 3 == 0, idx % 3 == 1, idx % 3 == 2};
    osim_child_vec(&r->rd, t, "axis", ax, 3);
    double nrm = sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
    if (!(nrm > 0)) return (void)osim_fail(&r->rd, t, HL_ERR_INPUT, "axis must not be zero");
    for (int i = 0; i < 3; i++) a->axis[i] = ax[i] / nrm;
    /* the function: 4.x holds it directly, 2.x/3.x inside <function> */
    const OsimFunction *fn = NULL;
    for (xmlNode *c = osim_first_elem(t); c && !fn && r->rd.status == 0; c = osim_next_elem(c)) {
      if (osim_is(c, "coordinates") || osim_is(c, "axis")) continue;
      fn = osim_is(c, "function") ? function_in(r, c) : parse_function(r, c);
    }
    if (r->rd.status) return;
    a->fn = fn;
    const char *cs = osim_child_str(&r->rd, t, "coordinates");
    if (cs && *cs) {
      char first[256];
      int nwords = 0;
      for (const char *p = cs; *p;) {
        while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r') p++;
        if (!*p) break;
        const char *e = p;
        while (*e && *e != ' ' && *e != '\t' && *e != '\n' && *e != '\r') e++;
        if (nwords == 0) {
          size_t len = (size_t)(e - p) < sizeof first ? (size_t)(e - p) : sizeof first - 1;
          memcpy(first, p, len);
          first[len] = 0;
        }
        nwords++;
        p = e;
      }
      if (nwords > 1)
        return (void)osim_fail(&r->rd, t, HL_ERR_UNSUPPORTED,
                               "a TransformAxis driven by %d coordinates is not supported (one expected)", nwords);
      a->coord = coord_ref(r, t, first);
      if (!fn) return (void)osim_fail(&r->rd, t, HL_ERR_INPUT, "a TransformAxis with a coordinate needs a function");
    } else if (fn && !constant_like(fn)) {
      return (void)osim_fail(&r->rd, t, HL_ERR_INPUT,
                             "a TransformAxis without coordinates must have a Constant function");
    }
  }
}

/* Offset of a joint frame: 4.x socket + PhysicalOffsetFrame list; returns the body index. */
static int frame_ref(Rd *r, xmlNode *jn, const char *socket, OsimOffset *off) {
  xmlNode *s = osim_socket(jn, socket);
  if (!s) return osim_fail(&r->rd, jn, HL_ERR_INPUT, "missing <%s>", socket), -1;
  char leaf[256];
  osim_path_leaf(osim_text(s), leaf, sizeof leaf);
  xmlNode *frames = osim_child(jn, "frames");
  for (xmlNode *f = osim_first_elem(frames); f; f = osim_next_elem(f)) {
    if (strcmp(osim_name_attr(f), leaf) != 0) continue;
    if (!osim_is(f, "PhysicalOffsetFrame"))
      return osim_fail(&r->rd, f, HL_ERR_UNSUPPORTED, "only PhysicalOffsetFrame frames are supported"), -1;
    xmlNode *sp = osim_socket(f, "socket_parent");
    if (!sp) return osim_fail(&r->rd, f, HL_ERR_INPUT, "missing <socket_parent>"), -1;
    OsimOffset local = {{0, 0, 0}, {0, 0, 0}};
    osim_child_vec(&r->rd, f, "translation", local.p, 3);
    osim_child_vec(&r->rd, f, "orientation", local.r, 3);
    int b = frame_at(r, sp, osim_text(sp), off, 0);
    offset_compose(off, &local);
    return b;
  }
  return frame_at(r, s, osim_text(s), off, 0);
}

static OsimJointKind joint_kind(const xmlNode *n) {
  if (osim_is(n, "WeldJoint")) return OSIM_JOINT_WELD;
  if (osim_is(n, "PinJoint")) return OSIM_JOINT_PIN;
  if (osim_is(n, "SliderJoint")) return OSIM_JOINT_SLIDER;
  if (osim_is(n, "PlanarJoint")) return OSIM_JOINT_PLANAR;
  if (osim_is(n, "UniversalJoint")) return OSIM_JOINT_UNIVERSAL;
  if (osim_is(n, "BallJoint")) return OSIM_JOINT_BALL;
  if (osim_is(n, "GimbalJoint")) return OSIM_JOINT_GIMBAL;
  if (osim_is(n, "FreeJoint")) return OSIM_JOINT_FREE;
  return OSIM_JOINT_CUSTOM;
}

/* One joint element; child_body >= 0 for the 2.x/3.x layout (joint inside its child body). */
static void parse_joint(Rd *r, xmlNode *n, int child_body) {
  if (!is_joint_name(n) || osim_is(n, "EllipsoidJoint") ||
      osim_is(n, "ScapulothoracicJoint") || osim_is(n, "ConstantCurvatureJoint")) {
    osim_fail(&r->rd, n, HL_ERR_UNSUPPORTED,
              "joint type not supported (expected WeldJoint, PinJoint, SliderJoint, PlanarJoint, "
              "UniversalJoint, GimbalJoint, BallJoint, FreeJoint or CustomJoint)");
    return;
  }
  int ji = r->m->njoints;
  xmlNode **slot = osim_push((void **)&r->joint_node, &(int){ji}, &r->cap_joint_node, sizeof *slot);
  OsimJoint *j = slot ? PUSH(r, joints, njoints, cap_joints) : NULL;
  if (!j) return (void)NOMEM(r, n);
  *slot = n;
  j->name = astr(r, osim_name_attr(n));
  j->type = astr(r, (const char *)n->name);
  j->line = osim_line(n);
  j->kind = joint_kind(n);
  /* <reverse>: OpenSim 3.x's "whether the joint transform defines parent->child or child->parent".
   * OpenSim 3.x builds the mobilizer of a reversed joint with Simbody's MobilizedBody::Reverse
   * from the parent (inboard) to the child (outboard), so X(q) runs from the child's joint frame
   * (<location>, <orientation>) to the parent's (<location_in_parent>, ...): the joint is the
   * one written with parent and child swapped, and is read so (the tree then runs through it
   * reversed, build_tree). OpenSim 4 builds its tree from the joint graph and has no such joint:
   * a 4.x joint with the flag set is refused rather than guessed. */
  bool rev = false;
  osim_child_bool(&r->rd, n, "reverse", &rev);
  if (r->rd.status) return;
  if (rev && child_body < 0) {
    osim_fail(&r->rd, n, HL_ERR_UNSUPPORTED,
              "<reverse>true</reverse> in an OpenSim 4 joint is not read: write the joint with its "
              "socket_parent_frame and socket_child_frame the other way round instead");
    return;
  }
  if (child_body >= 0) { /* 2.x / 3.x */
    j->child = child_body;
    const char *pb = osim_child_str(&r->rd, n, "parent_body");
    if (!pb) return (void)osim_fail(&r->rd, n, HL_ERR_INPUT, "missing <parent_body>");
    j->parent = body_ref(r, osim_child(n, "parent_body"), pb);
    osim_child_vec(&r->rd, n, "location_in_parent", j->in_parent.p, 3);
    osim_child_vec(&r->rd, n, "orientation_in_parent", j->in_parent.r, 3);
    osim_child_vec(&r->rd, n, "location", j->in_child.p, 3);
    osim_child_vec(&r->rd, n, "orientation", j->in_child.r, 3);
    if (rev && !r->rd.status) { /* the transform runs child -> parent: the roles swapped (above) */
      int b = j->parent;
      OsimOffset o = j->in_parent;
      j->parent = j->child, j->in_parent = j->in_child;
      j->child = b, j->in_child = o;
      osim_warn(&r->rd, n, "<reverse>true</reverse> (OpenSim 3.x): read as the joint from '%s' to '%s', "
                "its transform running from the child's joint frame to the parent's",
                r->m->bodies[j->parent].name, r->m->bodies[j->child].name);
    }
  } else {
    j->parent = frame_ref(r, n, "socket_parent_frame", &j->in_parent);
    if (r->rd.status) return;
    j->child = frame_ref(r, n, "socket_child_frame", &j->in_child);
  }
  if (r->rd.status) return;
  xmlNode *cl = osim_child(n, "coordinates");
  if (!cl) cl = osim_child(osim_child(n, "CoordinateSet"), "objects");
  /* j may move when coords grow? no: coords and joints are separate arrays */
  parse_coords(r, j, ji, cl);
  if (r->rd.status) return;
  j = &r->m->joints[ji];
  if (j->kind == OSIM_JOINT_CUSTOM) {
    for (int i = 0; i < 6; i++) set_axis(&j->axes[i], i % 3 == 0, i % 3 == 1, i % 3 == 2, -1, NULL);
    custom_axes(r, j, n);
  } else {
    builtin_axes(r, j, n);
  }
  if (r->rd.status) return;
  /* The motion type, as OpenSim 4 derives it (whatever an old file says): rotational when a
   * rotation axis is a LinearFunction of the coordinate, else translational when a translation
   * axis is, else coupled (Rajagopal's knee_angle_r_beta drives the patella only through
   * splines). It decides which columns of a motion file are in degrees; case 04's files confirm
   * it: hip_adduction_l (slope -1) is written in degrees, knee_angle_l_beta in radians. A
   * coordinate driving no axis keeps the file's value. */
  for (int c = j->first_coord; c < j->first_coord + j->ncoords; c++) {
    bool used = false, rot = false, tr = false;
    for (int i = 0; i < 6; i++) {
      const OsimTransformAxis *ax = &j->axes[i];
      if (ax->coord != c) continue;
      used = true;
      bool identity = ax->fn && ax->fn->kind == OSIM_FN_LINEAR && ax->fn->coef[0] != 0.0;
      if (identity && i < 3) rot = true;
      if (identity && i >= 3) tr = true;
    }
    if (used)
      r->m->coords[c].motion = rot ? OSIM_MOTION_ROTATIONAL : tr ? OSIM_MOTION_TRANSLATIONAL : OSIM_MOTION_COUPLED;
  }
}

/* ---- path points, muscles, actuators --------------------------------------------------- */
static void parse_path(Rd *r, OsimMuscle *mu, xmlNode *gp) {
  xmlNode *pps = osim_child(gp, "PathPointSet");
  xmlNode *objs = osim_child(pps, "objects");
  mu->first_point = r->m->npoints;
  for (xmlNode *p = osim_first_elem(objs); p && r->rd.status == 0; p = osim_next_elem(p)) {
    OsimPathPoint *pt = PUSH(r, points, npoints, cap_points);
    if (!pt) return (void)NOMEM(r, p);
    pt->name = astr(r, osim_name_attr(p));
    pt->line = osim_line(p);
    pt->coord = pt->moving_coord[0] = pt->moving_coord[1] = pt->moving_coord[2] = -1;
    if (osim_is(p, "PathPoint")) pt->kind = OSIM_POINT_FIXED;
    else if (osim_is(p, "ConditionalPathPoint")) pt->kind = OSIM_POINT_CONDITIONAL;
    else if (osim_is(p, "MovingPathPoint")) pt->kind = OSIM_POINT_MOVING;
    else
      return (void)osim_fail(&r->rd, p, HL_ERR_UNSUPPORTED,
                             "path point type not supported (expected PathPoint, ConditionalPathPoint or MovingPathPoint)");
    xmlNode *b = osim_socket(p, "socket_parent_frame");
    if (!b) b = osim_child(p, "body");
    if (!b) return (void)osim_fail(&r->rd, p, HL_ERR_INPUT, "missing <socket_parent_frame> or <body>");
    osim_child_vec(&r->rd, p, "location", pt->location, 3);
    if (pt->kind == OSIM_POINT_MOVING) pt->body = body_ref(r, b, osim_text(b)); /* functions stay in the body */
    else pt->body = point_at(r, b, osim_text(b), pt->location);
    if (pt->kind == OSIM_POINT_CONDITIONAL) {
      xmlNode *c = osim_socket(p, "socket_coordinate");
      if (!c) c = osim_child(p, "coordinate");
      if (!c) return (void)osim_fail(&r->rd, p, HL_ERR_INPUT, "missing <coordinate>");
      pt->coord = coord_ref(r, c, osim_text(c));
      if (osim_child_vec(&r->rd, p, "range", pt->range, 2) == 0)
        return (void)osim_fail(&r->rd, p, HL_ERR_INPUT, "missing <range>");
    }
    if (pt->kind == OSIM_POINT_MOVING) {
      static const char *loc[3] = {"x_location", "y_location", "z_location"};
      static const char *crd4[3] = {"socket_x_coordinate", "socket_y_coordinate", "socket_z_coordinate"};
      static const char *crd3[3] = {"x_coordinate", "y_coordinate", "z_coordinate"};
      for (int k = 0; k < 3 && r->rd.status == 0; k++) {
        xmlNode *l = osim_child(p, loc[k]);
        xmlNode *c = osim_socket(p, crd4[k]);
        if (!c) c = osim_child(p, crd3[k]);
        if (!l) continue; /* that component stays at location[k] */
        pt->moving_fn[k] = function_in(r, l);
        if (!pt->moving_fn[k]) {
          if (r->rd.status == 0) osim_fail(&r->rd, l, HL_ERR_INPUT, "expected a function");
          return;
        }
        if (!c) return (void)osim_fail(&r->rd, p, HL_ERR_INPUT, "missing <%s>", crd4[k]);
        pt->moving_coord[k] = coord_ref(r, c, osim_text(c));
      }
    }
  }
  mu->npoints = r->m->npoints - mu->first_point;
  if (r->rd.status == 0 && mu->npoints < 2)
    osim_fail(&r->rd, gp, HL_ERR_INPUT, "a path needs at least 2 points, found %d", mu->npoints);
  xmlNode *pws = osim_child(osim_child(gp, "PathWrapSet"), "objects");
  mu->first_wrap = r->m->npathwraps;
  for (xmlNode *w = osim_first_elem(pws); w && r->rd.status == 0; w = osim_next_elem(w)) {
    OsimPathWrap *pw = PUSH(r, pathwraps, npathwraps, cap_pathwraps);
    if (!pw) return (void)NOMEM(r, w);
    pw->range[0] = pw->range[1] = -1;
    const char *wo = osim_child_str(&r->rd, w, "wrap_object");
    if (!wo) return (void)osim_fail(&r->rd, w, HL_ERR_INPUT, "missing <wrap_object>");
    pw->wrap = osim_find_wrap(r->m, wo);
    if (pw->wrap < 0) return (void)osim_fail(&r->rd, w, HL_ERR_REF, "unknown wrap object '%s'", wo);
    const char *me = osim_child_str(&r->rd, w, "method");
    pw->method = OSIM_WRAP_HYBRID;
    if (me && strcmp(me, "midpoint") == 0) pw->method = OSIM_WRAP_MIDPOINT;
    else if (me && strcmp(me, "axial") == 0) pw->method = OSIM_WRAP_AXIAL;
    else if (me && *me && strcmp(me, "hybrid") != 0)
      return (void)osim_fail(&r->rd, w, HL_ERR_INPUT, "method must be hybrid, midpoint or axial, found '%s'", me);
    double rg[2];
    if (osim_child_vec(&r->rd, w, "range", rg, 2) == 1) {
      if (!(fabs(rg[0]) < 1e6 && fabs(rg[1]) < 1e6)) /* path point indices: the int cast must fit */
        return (void)osim_fail(&r->rd, w, HL_ERR_INPUT, "<range> must be two path point indices");
      pw->range[0] = (int)rg[0], pw->range[1] = (int)rg[1];
    }
  }
  mu->nwraps = r->m->npathwraps - mu->first_wrap;
}

typedef struct { OsimProp *v; int n, cap; } PropVec;

static void add_prop(Rd *r, PropVec *pv, const char *prefix, const xmlNode *c, double v) {
  char name[256];
  if (prefix) snprintf(name, sizeof name, "%s/%s", prefix, (const char *)c->name);
  else snprintf(name, sizeof name, "%s", (const char *)c->name);
  for (int i = 0; i < pv->n; i++)
    if (strcmp(pv->v[i].name, name) == 0) {
      pv->v[i].value = v; /* the instance overrides <defaults> */
      return;
    }
  OsimProp *p = osim_push((void **)&pv->v, &pv->n, &pv->cap, sizeof *p);
  if (!p) return (void)NOMEM(r, c);
  p->name = astr(r, name);
  p->value = v;
}

/* Numeric properties of a muscle element (and of its nested curve objects). */
static void muscle_props(Rd *r, OsimMuscle *mu, PropVec *pv, xmlNode *n, const char *prefix) {
  for (xmlNode *c = osim_first_elem(n); c && r->rd.status == 0; c = osim_next_elem(c)) {
    if (osim_is(c, "GeometryPath") || osim_is(c, "Appearance")) continue;
    if (osim_first_elem(c)) {
      if (!prefix) muscle_props(r, mu, pv, c, (const char *)c->name);
      continue;
    }
    const char *t = osim_text(c);
    double v;
    if (osim_nums(t, &v, 1) == 1) {
      add_prop(r, pv, prefix, c, v);
      continue;
    }
    bool bv;
    const char *s = t;
    while (*s == ' ' || *s == '\t' || *s == '\n' || *s == '\r') s++;
    if (strncmp(s, "true", 4) == 0 || strncmp(s, "false", 5) == 0) {
      bv = s[0] == 't';
      if (prefix) continue;
      if (osim_is(c, "isDisabled")) mu->applies_force = !bv;
      else if (osim_is(c, "appliesForce")) mu->applies_force = bv;
      else if (osim_is(c, "ignore_tendon_compliance")) mu->ignore_tendon_compliance = bv;
      else if (osim_is(c, "ignore_activation_dynamics")) mu->ignore_activation_dynamics = bv;
      add_prop(r, pv, prefix, c, bv ? 1.0 : 0.0);
    }
  }
}

static double prop_or_nan(const PropVec *pv, const char *name) {
  for (int i = 0; i < pv->n; i++)
    if (strcmp(pv->v[i].name, name) == 0) return pv->v[i].value;
  return NAN;
}

static xmlNode *default_for(Rd *r, const xmlNode *n) {
  for (xmlNode *d = osim_first_elem(r->defaults); d; d = osim_next_elem(d))
    if (strcmp((const char *)d->name, (const char *)n->name) == 0) return d;
  return NULL;
}

static OsimMuscleClass muscle_class(const xmlNode *n) {
  if (osim_is(n, "Thelen2003Muscle") || osim_is(n, "Thelen2003Muscle_Deprecated")) return OSIM_MUSCLE_THELEN2003;
  if (osim_is(n, "Millard2012EquilibriumMuscle")) return OSIM_MUSCLE_MILLARD2012_EQUILIBRIUM;
  if (osim_is(n, "Millard2012AccelerationMuscle")) return OSIM_MUSCLE_MILLARD2012_ACCELERATION;
  if (osim_is(n, "DeGrooteFregly2016Muscle")) return OSIM_MUSCLE_DEGROOTE_FREGLY2016;
  if (osim_is(n, "RigidTendonMuscle")) return OSIM_MUSCLE_RIGID_TENDON;
  if (osim_is(n, "Schutte1993Muscle_Deprecated") || osim_is(n, "Schutte1993Muscle")) return OSIM_MUSCLE_SCHUTTE1993;
  if (osim_is(n, "Delp1990Muscle_Deprecated") || osim_is(n, "Delp1990Muscle")) return OSIM_MUSCLE_DELP1990;
  return OSIM_MUSCLE_OTHER;
}

static void parse_muscle(Rd *r, xmlNode *n, xmlNode *gp) {
  OsimMuscle *mu = PUSH(r, muscles, nmuscles, cap_muscles);
  if (!mu) return (void)NOMEM(r, n);
  mu->name = astr(r, osim_name_attr(n));
  mu->type = astr(r, (const char *)n->name);
  mu->line = osim_line(n);
  mu->cls = muscle_class(n);
  mu->applies_force = true;
  if (mu->cls == OSIM_MUSCLE_OTHER)
    osim_warn(&r->rd, n, "path-based force of an unknown class: its path and numeric properties are kept");
  PropVec pv = {0};
  xmlNode *def = default_for(r, n);
  if (def) muscle_props(r, mu, &pv, def, NULL);
  muscle_props(r, mu, &pv, n, NULL);
  mu->max_isometric_force = prop_or_nan(&pv, "max_isometric_force");
  mu->optimal_fiber_length = prop_or_nan(&pv, "optimal_fiber_length");
  mu->tendon_slack_length = prop_or_nan(&pv, "tendon_slack_length");
  mu->pennation_angle_at_optimal = prop_or_nan(&pv, "pennation_angle_at_optimal");
  mu->max_contraction_velocity = prop_or_nan(&pv, "max_contraction_velocity");
  mu->optimal_force = prop_or_nan(&pv, "optimal_force");
  mu->min_control = prop_or_nan(&pv, "min_control");
  mu->max_control = prop_or_nan(&pv, "max_control");
  mu->activation_time_constant = prop_or_nan(&pv, "activation_time_constant");
  mu->deactivation_time_constant = prop_or_nan(&pv, "deactivation_time_constant");
  if (r->rd.status == 0 && pv.n) {
    mu->props = arena_alloc(&r->m->arena, (size_t)pv.n * sizeof *mu->props);
    if (!mu->props) NOMEM(r, n);
    else memcpy(mu->props, pv.v, (size_t)pv.n * sizeof *mu->props), mu->nprops = pv.n;
  }
  hl_free(pv.v);
  if (r->rd.status == 0) parse_path(r, mu, gp);
}

static void parse_coord_actuator(Rd *r, xmlNode *n) {
  OsimCoordinateActuator *a = PUSH(r, actuators, nactuators, cap_actuators);
  if (!a) return (void)NOMEM(r, n);
  a->name = astr(r, osim_name_attr(n));
  a->line = osim_line(n);
  a->optimal_force = 1.0;
  a->min_control = -INFINITY;
  a->max_control = INFINITY;
  a->applies_force = true;
  xmlNode *src[2] = {default_for(r, n), n};
  for (int s = 0; s < 2; s++) {
    if (!src[s]) continue;
    osim_child_num(&r->rd, src[s], "optimal_force", &a->optimal_force);
    osim_child_num(&r->rd, src[s], "min_control", &a->min_control);
    osim_child_num(&r->rd, src[s], "max_control", &a->max_control);
    bool dis;
    if (osim_child_bool(&r->rd, src[s], "isDisabled", &dis) == 1) a->applies_force = !dis;
    osim_child_bool(&r->rd, src[s], "appliesForce", &a->applies_force);
  }
  const char *c = osim_child_str(&r->rd, n, "coordinate");
  if (!c || !*c) return (void)osim_fail(&r->rd, n, HL_ERR_INPUT, "missing <coordinate>");
  a->coord = coord_ref(r, osim_child(n, "coordinate"), c);
}

static void parse_body_actuator(Rd *r, xmlNode *n, bool torque) {
  OsimBodyActuator *a = PUSH(r, body_actuators, nbody_actuators, cap_body_actuators);
  if (!a) return (void)NOMEM(r, n);
  a->name = astr(r, osim_name_attr(n));
  a->line = osim_line(n);
  a->is_torque = torque;
  a->optimal_force = 1.0;
  a->min_control = -INFINITY;
  a->max_control = INFINITY;
  a->applies_force = true;
  a->body = a->body_b = -1;
  a->force_is_global = false;
  a->direction[0] = 1;
  xmlNode *src[2] = {default_for(r, n), n};
  for (int s = 0; s < 2; s++) {
    if (!src[s]) continue;
    osim_child_num(&r->rd, src[s], "optimal_force", &a->optimal_force);
    osim_child_num(&r->rd, src[s], "min_control", &a->min_control);
    osim_child_num(&r->rd, src[s], "max_control", &a->max_control);
    osim_child_vec(&r->rd, src[s], "point", a->point, 3);
    osim_child_vec(&r->rd, src[s], torque ? "axis" : "direction", a->direction, 3);
    osim_child_bool(&r->rd, src[s], "point_is_global", &a->point_is_global);
    osim_child_bool(&r->rd, src[s], torque ? "torque_is_global" : "force_is_global", &a->force_is_global);
    bool dis;
    if (osim_child_bool(&r->rd, src[s], "isDisabled", &dis) == 1) a->applies_force = !dis;
    osim_child_bool(&r->rd, src[s], "appliesForce", &a->applies_force);
  }
  const char *names[2][2] = {{"body", "socket_body"}, {"bodyA", "socket_bodyA"}};
  for (int k = 0; k < 2; k++) {
    xmlNode *b = osim_socket(n, names[torque][k]);
    if (b && *osim_text(b)) a->body = body_ref(r, b, osim_text(b));
  }
  if (torque) {
    xmlNode *b = osim_child(n, "bodyB");
    if (!b) b = osim_socket(n, "socket_bodyB");
    if (b && *osim_text(b)) a->body_b = body_ref(r, b, osim_text(b));
  }
  if (r->rd.status == 0 && a->body < 0)
    osim_fail(&r->rd, n, HL_ERR_INPUT, "missing <%s>", torque ? "bodyA" : "body");
}

static void parse_forces(Rd *r, xmlNode *set) {
  xmlNode *objs = osim_child(set, "objects");
  for (xmlNode *f = osim_first_elem(objs); f && r->rd.status == 0; f = osim_next_elem(f)) {
    xmlNode *gp = osim_child(f, "GeometryPath");
    if (!gp) gp = osim_child(f, "path");
    if (gp && osim_child(gp, "PathPointSet")) parse_muscle(r, f, gp);
    else if (osim_is(f, "CoordinateActuator")) parse_coord_actuator(r, f);
    else if (osim_is(f, "PointActuator")) parse_body_actuator(r, f, false);
    else if (osim_is(f, "TorqueActuator")) parse_body_actuator(r, f, true);
    else osim_warn(&r->rd, f, "force type not used by hypoload; ignored");
  }
}

/* ---- constraints, markers -------------------------------------------------------------- */
static void parse_constraints(Rd *r, xmlNode *set) {
  xmlNode *objs = osim_child(set, "objects");
  for (xmlNode *c = osim_first_elem(objs); c && r->rd.status == 0; c = osim_next_elem(c)) {
    bool enforced = true, dis = false;
    osim_child_bool(&r->rd, c, "isEnforced", &enforced);
    if (osim_child_bool(&r->rd, c, "isDisabled", &dis) == 1) enforced = !dis;
    if (!osim_is(c, "CoordinateCouplerConstraint")) {
      /* An enforced constraint changes the motion and its forces: never dropped silently. */
      if (enforced)
        osim_fail(&r->rd, c, HL_ERR_UNSUPPORTED,
                  "%s is not supported yet: hypoload takes only CoordinateCouplerConstraint (as "
                  "coupled coordinates), and an enforced %s would change the motion and the "
                  "loads; set <isEnforced>false</isEnforced> to read the model without it",
                  (const char *)c->name, (const char *)c->name);
      else osim_warn(&r->rd, c, "disabled constraint ignored");
      continue;
    }
    OsimCoupler *k = PUSH(r, couplers, ncouplers, cap_couplers);
    if (!k) return (void)NOMEM(r, c);
    k->name = astr(r, osim_name_attr(c));
    k->line = osim_line(c);
    k->enforced = enforced;
    k->scale_factor = 1.0;
    osim_child_num(&r->rd, c, "scale_factor", &k->scale_factor);
    xmlNode *fn = osim_child(c, "coupled_coordinates_function");
    if (!fn) return (void)osim_fail(&r->rd, c, HL_ERR_INPUT, "missing <coupled_coordinates_function>");
    k->fn = function_in(r, fn);
    if (!k->fn) {
      if (r->rd.status == 0) osim_fail(&r->rd, fn, HL_ERR_INPUT, "expected a function");
      return;
    }
    const char *ind = osim_child_str(&r->rd, c, "independent_coordinate_names");
    const char *dep = osim_child_str(&r->rd, c, "dependent_coordinate_name");
    if (!ind || !*ind || !dep || !*dep)
      return (void)osim_fail(&r->rd, c, HL_ERR_INPUT,
                             "needs <independent_coordinate_names> and <dependent_coordinate_name>");
    if (strpbrk(ind, " \t\n"))
      return (void)osim_fail(&r->rd, c, HL_ERR_UNSUPPORTED, "more than one independent coordinate");
    k->independent = coord_ref(r, c, ind);
    k->dependent = coord_ref(r, c, dep);
    if (r->rd.status == 0 && k->independent == k->dependent)
      osim_fail(&r->rd, c, HL_ERR_INPUT, "a coordinate cannot be coupled to itself");
  }
}

static void parse_markers(Rd *r, xmlNode *set) {
  xmlNode *objs = osim_child(set, "objects");
  for (xmlNode *c = osim_first_elem(objs); c && r->rd.status == 0; c = osim_next_elem(c)) {
    if (!osim_is(c, "Marker")) {
      osim_warn(&r->rd, c, "expected <Marker>; ignored");
      continue;
    }
    OsimMarker *mk = PUSH(r, markers, nmarkers, cap_markers);
    if (!mk) return (void)NOMEM(r, c);
    mk->name = astr(r, osim_name_attr(c));
    mk->line = osim_line(c);
    xmlNode *b = osim_socket(c, "socket_parent_frame");
    if (!b) b = osim_child(c, "body");
    if (!b) return (void)osim_fail(&r->rd, c, HL_ERR_INPUT, "missing <socket_parent_frame> or <body>");
    osim_child_vec(&r->rd, c, "location", mk->location, 3);
    mk->body = point_at(r, b, osim_text(b), mk->location);
    osim_child_bool(&r->rd, c, "fixed", &mk->fixed);
  }
}

/* ---- the multibody tree ---------------------------------------------------------------- */
/* The tree from the joint graph, as OpenSim builds its multibody tree whichever way the joints
 * are written: breadth first from ground, joints in file order; a joint whose written child is
 * reached before its written parent is used reversed (it mobilizes the written parent). Every
 * body is reached exactly once: a joint between two bodies already reached closes a kinematic
 * loop (OpenSim closes it with a constraint; hypoload has no such constraints), and a body never
 * reached is not connected to ground (OpenSim gives it a FreeJoint to ground, coordinates the
 * model does not name: refused here too). No recursion; O(nbodies * njoints). */
static void build_tree(Rd *r) {
  OsimModel *m = r->m;
  for (int b = 0; b < m->nbodies; b++) m->bodies[b].joint = m->bodies[b].parent = -1;
  for (int j = 0; j < m->njoints; j++) {
    OsimJoint *J = &m->joints[j];
    J->reversed = false;
    if (J->parent == J->child)
      return (void)osim_fail(&r->rd, r->joint_node[j], HL_ERR_INPUT,
                             "the joint connects body '%s' to itself", m->bodies[J->child].name);
  }
  int *queue = hl_calloc((size_t)m->nbodies, sizeof *queue);
  char *used = hl_calloc((size_t)(m->njoints ? m->njoints : 1), 1);
  char *reached = hl_calloc((size_t)m->nbodies, 1);
  if (!queue || !used || !reached) {
    NOMEM(r, NULL);
    goto done;
  }
  int head = 0, tail = 0;
  queue[tail++] = 0;
  reached[0] = 1;
  while (head < tail && r->rd.status == 0) {
    int b = queue[head++];
    for (int j = 0; j < m->njoints && r->rd.status == 0; j++) {
      OsimJoint *J = &m->joints[j];
      if (used[j] || (J->parent != b && J->child != b)) continue;
      used[j] = 1;
      int other = J->parent == b ? J->child : J->parent;
      if (reached[other]) {
        char via[2][300];
        int ends[2] = {J->parent, J->child};
        for (int e = 0; e < 2; e++) {
          int jv = m->bodies[ends[e]].joint;
          if (jv < 0) snprintf(via[e], sizeof via[e], "'%s' (ground)", m->bodies[ends[e]].name);
          else snprintf(via[e], sizeof via[e], "'%s' (reached through joint '%s', line %d)",
                        m->bodies[ends[e]].name, m->joints[jv].name, m->joints[jv].line);
        }
        osim_fail(&r->rd, r->joint_node[j], HL_ERR_UNSUPPORTED,
                  "the joint closes a kinematic loop: its parent %s and its child %s are both "
                  "already connected to ground; loops are not supported (OpenSim closes a loop "
                  "with a constraint, which hypoload does not have)", via[0], via[1]);
        break;
      }
      reached[other] = 1;
      m->bodies[other].joint = j;
      m->bodies[other].parent = b;
      J->reversed = J->child == b;
      queue[tail++] = other;
    }
  }
  for (int b = 1; b < m->nbodies && r->rd.status == 0; b++) {
    if (reached[b]) continue;
    int jb = -1;
    for (int j = 0; j < m->njoints && jb < 0; j++)
      if (m->joints[j].parent == b || m->joints[j].child == b) jb = j;
    if (jb < 0)
      osim_fail(&r->rd, r->body_node[b], HL_ERR_INPUT,
                "the body is not connected to ground: no joint names it as parent or child "
                "(OpenSim would add a FreeJoint to ground, six coordinates the model does not name)");
    else
      osim_fail(&r->rd, r->body_node[b], HL_ERR_INPUT,
                "the body is not connected to ground: its joint '%s' (line %d) leads only to bodies "
                "that no chain of joints connects to ground (OpenSim would add a FreeJoint to ground, "
                "six coordinates the model does not name)", m->joints[jb].name, m->joints[jb].line);
  }
done:
  hl_free(queue);
  hl_free(used);
  hl_free(reached);
}

/* ---- the document ---------------------------------------------------------------------- */
static bool set_is_empty(const xmlNode *set) {
  xmlNode *o = osim_child(set, "objects");
  return !osim_first_elem(o ? o : set) || (!o && osim_is(osim_first_elem(set), "groups"));
}

static void parse_model(Rd *r, xmlNode *model) {
  OsimModel *m = r->m;
  m->name = astr(r, osim_name_attr(model));
  m->gravity[1] = -9.80665;
  osim_child_vec(&r->rd, model, "gravity", m->gravity, 3);
  r->defaults = osim_child(model, "defaults");
  const char *lu = osim_child_str(&r->rd, model, "length_units");
  if (lu && *lu && strcmp(lu, "meters") && strcmp(lu, "m"))
    osim_fail(&r->rd, osim_child(model, "length_units"), HL_ERR_UNSUPPORTED, "length units '%s' (expected meters)", lu);
  const char *fu = osim_child_str(&r->rd, model, "force_units");
  if (fu && *fu && strcmp(fu, "N") && strcmp(fu, "Newtons"))
    osim_fail(&r->rd, osim_child(model, "force_units"), HL_ERR_UNSUPPORTED, "force units '%s' (expected N)", fu);
  OsimFunction *id = arena_calloc(&m->arena, 1, sizeof *id);
  double *coef = arena_calloc(&m->arena, 2, sizeof *coef);
  if (!id || !coef) return (void)NOMEM(r, model);
  coef[0] = 1.0;
  id->kind = OSIM_FN_LINEAR;
  id->n = 2;
  id->coef = coef;
  r->identity = id;

  /* pass 1: bodies (ground first) and their wrap objects */
  xmlNode *ground = osim_child(model, "Ground");
  xmlNode *bodyset = osim_child(model, "BodySet");
  xmlNode *bodies = osim_child(bodyset, "objects");
  xmlNode *ground3 = NULL; /* 2.x/3.x: the Body named ground */
  if (!ground)
    for (xmlNode *b = osim_first_elem(bodies); b; b = osim_next_elem(b))
      if (osim_is(b, "Body") && strcmp(osim_name_attr(b), "ground") == 0) ground3 = b;
  if (!ground && !ground3) return (void)osim_fail(&r->rd, model, HL_ERR_INPUT, "no <Ground> and no Body named ground");
  if (add_body(r, NULL, ground ? (*osim_name_attr(ground) ? osim_name_attr(ground) : "ground") : "ground")) return;
  m->bodies[0].line = osim_line(ground ? ground : ground3);
  r->body_node[0] = ground ? ground : ground3;
  parse_wraps(r, osim_child(ground ? ground : ground3, "WrapObjectSet"), 0);
  for (xmlNode *b = osim_first_elem(bodies); b && r->rd.status == 0; b = osim_next_elem(b)) {
    if (b == ground3) continue;
    if (!osim_is(b, "Body")) {
      osim_fail(&r->rd, b, HL_ERR_UNSUPPORTED, "expected <Body> in the BodySet");
      return;
    }
    if (!*osim_name_attr(b)) return (void)osim_fail(&r->rd, b, HL_ERR_INPUT, "a Body needs a name attribute");
    if (osim_find_body(m, osim_name_attr(b)) >= 0)
      return (void)osim_fail(&r->rd, b, HL_ERR_INPUT, "a body named '%s' already exists", osim_name_attr(b));
    if (add_body(r, b, osim_name_attr(b))) return;
    parse_wraps(r, osim_child(b, "WrapObjectSet"), m->nbodies - 1);
  }
  if (r->rd.status) return;

  /* pass 2: joints and coordinates */
  xmlNode *jointset = osim_child(model, "JointSet");
  if (jointset) {
    for (xmlNode *j = osim_first_elem(osim_child(jointset, "objects")); j && r->rd.status == 0; j = osim_next_elem(j))
      parse_joint(r, j, -1);
  } else {
    int bi = 0;
    for (xmlNode *b = osim_first_elem(bodies); b && r->rd.status == 0; b = osim_next_elem(b)) {
      if (b == ground3) continue;
      bi++;
      xmlNode *jw = osim_child(b, "Joint");
      xmlNode *j = osim_first_elem(jw);
      if (!j) {
        osim_fail(&r->rd, b, HL_ERR_INPUT, "a Body needs a <Joint> to its parent");
        return;
      }
      parse_joint(r, j, bi);
    }
  }
  if (r->rd.status) return;
  build_tree(r);
  if (r->rd.status) return;

  /* pass 3: the rest */
  for (xmlNode *c = osim_first_elem(model); c && r->rd.status == 0; c = osim_next_elem(c)) {
    if (osim_is(c, "ConstraintSet")) parse_constraints(r, c);
    else if (osim_is(c, "MarkerSet")) parse_markers(r, c);
  }
  for (xmlNode *c = osim_first_elem(model); c && r->rd.status == 0; c = osim_next_elem(c)) {
    if (osim_is(c, "ForceSet")) parse_forces(r, c);
    else if (osim_is(c, "ContactGeometrySet") || osim_is(c, "ControllerSet") ||
             osim_is(c, "ProbeSet") || osim_is(c, "ComponentSet")) {
      if (!set_is_empty(c)) osim_warn(&r->rd, c, "not used by hypoload; ignored");
    } else if (!(osim_is(c, "Ground") || osim_is(c, "BodySet") || osim_is(c, "JointSet") ||
                 osim_is(c, "ConstraintSet") || osim_is(c, "MarkerSet") ||
                 osim_is(c, "defaults") || osim_is(c, "credits") || osim_is(c, "publications") ||
                 osim_is(c, "length_units") || osim_is(c, "force_units") ||
                 osim_is(c, "gravity") || osim_is(c, "assembly_accuracy") ||
                 osim_is(c, "validators") || osim_is(c, "ContactGeometries"))) {
      osim_warn(&r->rd, c, "unknown model element; ignored");
    }
  }
  /* couplers may name coordinates of later joints: checked here, all known */
  for (int i = 0; i < m->ncouplers && r->rd.status == 0; i++)
    for (int j = 0; j < m->ncouplers; j++)
      if (i != j && m->couplers[i].dependent == m->couplers[j].dependent)
        osim_fail(&r->rd, model, HL_ERR_INPUT, "coordinate '%s' is the dependent of two constraints",
                  m->coords[m->couplers[i].dependent].name);
}

static void free_arrays(OsimModel *m) {
  hl_free(m->bodies); hl_free(m->joints); hl_free(m->coords); hl_free(m->couplers);
  hl_free(m->markers); hl_free(m->wraps); hl_free(m->muscles); hl_free(m->points);
  hl_free(m->pathwraps); hl_free(m->actuators); hl_free(m->body_actuators); hl_free(m->warnings);
}

OsimModel *osim_free(OsimModel *m) {
  if (!m) return NULL;
  free_arrays(m);
  arena_free(&m->arena);
  hl_free(m);
  return NULL;
}

int osim_read_memory(const char *buf, size_t len, const char *name, OsimModel **out, HlError *err) {
  *out = NULL;
  if (err) err->code = 0, err->msg[0] = 0;
  Rd r;
  memset(&r, 0, sizeof r);
  r.m = hl_calloc(1, sizeof *r.m);
  if (!r.m) {
    if (err) err->code = HL_ERR_NOMEM, snprintf(err->msg, sizeof err->msg, "%s: out of memory", name);
    return HL_ERR_NOMEM;
  }
  arena_init(&r.m->arena);
  r.rd.arena = &r.m->arena;
  r.rd.file = name;
  r.rd.err = err;
  r.rd.warnings = &r.m->warnings;
  r.rd.nwarnings = &r.m->nwarnings;
  r.m->file = arena_strdup(&r.m->arena, name);
  if (!r.m->file) osim_fail(&r.rd, NULL, HL_ERR_NOMEM, "out of memory");
  xmlDoc *doc = r.rd.status ? NULL : osim_xml_parse(&r.rd, buf, len);
  if (doc) {
    r.rd.file = r.m->file;
    xmlNode *root = xmlDocGetRootElement(doc);
    xmlNode *model = NULL;
    if (osim_is(root, "OpenSimDocument")) {
      xmlChar *v = xmlGetProp(root, (const xmlChar *)"Version");
      r.m->version = v ? atoi((const char *)v) : 0;
      xmlFree(v);
      model = osim_child(root, "Model");
    } else if (osim_is(root, "Model")) {
      model = root;
    }
    if (!model)
      osim_fail(&r.rd, root, HL_ERR_INPUT, "expected an <OpenSimDocument> holding a <Model>");
    else
      parse_model(&r, model);
    xmlFreeDoc(doc);
  }
  hl_free(r.body_node);
  hl_free(r.joint_node);
  if (r.rd.status) {
    osim_free(r.m);
    return r.rd.status;
  }
  *out = r.m;
  return HL_OK;
}

int osim_read_file(const char *path, OsimModel **out, HlError *err) {
  *out = NULL;
  char *buf;
  size_t len;
  int st = osim_slurp_file(path, &buf, &len, err);
  if (st) return st;
  st = osim_read_memory(buf, len, path, out, err);
  hl_free(buf);
  return st;
}
