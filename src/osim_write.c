/* osim_write.c: a model written into the OpenSim document it came from, and a MarkerSet file
 * merged into a model's text (see osim_write.h). */
#include <libxml/parser.h>
#include <libxml/tree.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "osim_impl.h"
#include "hypoload/osim_write.h"

typedef struct {
  const OsimModel *m, *o;   /* the model to write, the source's own */
  const OsimWriteOptions *opt;
  xmlNode *model;
  xmlNode **body_node;      /* nbodies: Ground / Body elements */
  HlError *err;
  int status;
} Wr;

static int fail(Wr *w, const xmlNode *n, int code, const char *fmt, const char *what) {
  if (w->status) return w->status;
  w->status = hl_error(w->err, code, "%s:%d: %s%s", w->m->file, n ? osim_line(n) : 0, fmt, what ? what : "");
  return w->status;
}

/* ---- text of numbers ------------------------------------------------------------------ */
static void set_text(Wr *w, xmlNode *n, const char *s) {
  if (w->status) return;
  xmlChar *e = xmlEncodeSpecialChars(n->doc, (const xmlChar *)s);
  if (!e) {
    fail(w, n, HL_ERR_NOMEM, "out of memory", NULL);
    return;
  }
  xmlNodeSetContent(n, e);
  xmlFree(e);
}

static void fmt_nums(char *buf, size_t len, const double *v, int k) {
  size_t at = 0;
  buf[0] = 0;
  for (int i = 0; i < k && at < len; i++) at += (size_t)snprintf(buf + at, len - at, "%s%.17g", i ? " " : "", v[i]);
}

/* Child `name` of n (appended when absent) set to the k numbers v. */
static void put_vec(Wr *w, xmlNode *n, const char *name, const double *v, int k) {
  if (w->status || !n) return;
  char buf[16 * 32];
  fmt_nums(buf, sizeof buf, v, k);
  xmlNode *c = osim_child(n, name);
  if (!c) c = xmlNewChild(n, NULL, (const xmlChar *)name, NULL);
  if (!c) fail(w, n, HL_ERR_NOMEM, "out of memory", NULL);
  else set_text(w, c, buf);
}

static bool same(const double *a, const double *b, int k) {
  for (int i = 0; i < k; i++)
    if (!(a[i] == b[i]) && !(isnan(a[i]) && isnan(b[i]))) return false;
  return true;
}

/* Writes v into child `name` when it differs from the source's value o. */
static void upd_vec(Wr *w, xmlNode *n, const char *name, const double *v, const double *o, int k) {
  if (!same(v, o, k)) put_vec(w, n, name, v, k);
}
static void upd_num(Wr *w, xmlNode *n, const char *name, double v, double o) {
  if (!isnan(v)) upd_vec(w, n, name, &v, &o, 1);
}
static void upd_bool(Wr *w, xmlNode *n, const char *name, bool v, bool o) {
  if (v == o || w->status) return;
  xmlNode *c = osim_child(n, name);
  if (!c) c = xmlNewChild(n, NULL, (const xmlChar *)name, NULL);
  if (!c) fail(w, n, HL_ERR_NOMEM, "out of memory", NULL);
  else set_text(w, c, v ? "true" : "false");
}

/* ---- functions ------------------------------------------------------------------------- */
static bool fn_equal(const OsimFunction *a, const OsimFunction *b) {
  if (!a || !b) return a == b;
  if (a->kind != b->kind) return false;
  switch (a->kind) {
  case OSIM_FN_CONSTANT: return a->value == b->value;
  case OSIM_FN_MULTIPLIER: return a->scale == b->scale && fn_equal(a->inner, b->inner);
  case OSIM_FN_LINEAR:
  case OSIM_FN_POLYNOMIAL: return a->n == b->n && same(a->coef, b->coef, a->n);
  default: return a->n == b->n && same(a->x, b->x, a->n) && same(a->y, b->y, a->n);
  }
}

static xmlNode *fn_node(Wr *w, const OsimFunction *f);

static xmlNode *new_elem(Wr *w, const char *name) {
  xmlNode *n = xmlNewNode(NULL, (const xmlChar *)name);
  if (!n) fail(w, NULL, HL_ERR_NOMEM, "out of memory", NULL);
  return n;
}

/* A function element for f (its own name attribute "function", as OpenSim writes them). */
static xmlNode *fn_node(Wr *w, const OsimFunction *f) {
  static const char *names[] = {"Constant", "LinearFunction", "PolynomialFunction", "SimmSpline",
                                "NaturalCubicSpline", "PiecewiseLinearFunction",
                                "PiecewiseConstantFunction", "MultiplierFunction"}; /* ORDER OsimFunctionKind */
  xmlNode *n = new_elem(w, names[f->kind]);
  if (!n) return NULL;
  xmlNewProp(n, (const xmlChar *)"name", (const xmlChar *)"function");
  switch (f->kind) {
  case OSIM_FN_CONSTANT: put_vec(w, n, "value", &f->value, 1); break;
  case OSIM_FN_LINEAR:
  case OSIM_FN_POLYNOMIAL: put_vec(w, n, "coefficients", f->coef, f->n); break;
  case OSIM_FN_MULTIPLIER: {
    xmlNode *in = xmlNewChild(n, NULL, (const xmlChar *)"function", NULL), *c = in ? fn_node(w, f->inner) : NULL;
    if (c) xmlAddChild(in, c);
    put_vec(w, n, "scale", &f->scale, 1);
    break;
  }
  default:
    put_vec(w, n, "x", f->x, f->n);
    put_vec(w, n, "y", f->y, f->n);
  }
  return n;
}

/* The function element held by a property (directly, or inside <function> wrappers), skipping
 * the TransformAxis's <coordinates> and <axis>. */
static xmlNode *held_fn(xmlNode *prop) {
  for (xmlNode *c = osim_first_elem(prop); c; c = osim_next_elem(c)) {
    if (osim_is(c, "coordinates") || osim_is(c, "axis")) continue;
    if (osim_is(c, "function")) return held_fn(c);
    return c;
  }
  return NULL;
}

/* Writes function f into property prop whose source function is o. */
static void upd_fn(Wr *w, xmlNode *prop, const OsimFunction *f, const OsimFunction *o) {
  if (w->status || !prop || fn_equal(f, o) || !f) return;
  xmlNode *cur = held_fn(prop);
  if (cur && f->kind == OSIM_FN_MULTIPLIER && o && o->kind != OSIM_FN_MULTIPLIER && fn_equal(f->inner, o)) {
    /* scale * original: the original element moves inside a MultiplierFunction */
    xmlNode *mf = new_elem(w, "MultiplierFunction");
    if (!mf) return;
    xmlNewProp(mf, (const xmlChar *)"name", (const xmlChar *)"function");
    xmlReplaceNode(cur, mf);
    xmlNode *in = xmlNewChild(mf, NULL, (const xmlChar *)"function", NULL);
    if (!in) return (void)fail(w, prop, HL_ERR_NOMEM, "out of memory", NULL);
    xmlAddChild(in, cur);
    put_vec(w, mf, "scale", &f->scale, 1);
    return;
  }
  if (cur && f->kind == OSIM_FN_MULTIPLIER && o && o->kind == OSIM_FN_MULTIPLIER && fn_equal(f->inner, o->inner)) {
    put_vec(w, cur, "scale", &f->scale, 1);
    return;
  }
  xmlNode *nn = fn_node(w, f);
  if (!nn) return;
  if (cur) {
    xmlReplaceNode(cur, nn);
    xmlFreeNode(cur);
  } else {
    xmlAddChild(prop, nn);
  }
}

/* ---- frames ----------------------------------------------------------------------------- */
/* The offset frame named by a reference among the bodies' <components>: its element and the body
 * it is fixed to (single level); NULL when the reference names a body (*body set) or is unknown. */
static xmlNode *component_frame(Wr *w, const char *ref, int *body) {
  char leaf[256];
  osim_path_leaf(ref, leaf, sizeof leaf);
  *body = osim_find_body(w->m, leaf);
  if (*body >= 0) return NULL;
  for (int b = 0; b < w->m->nbodies; b++)
    for (xmlNode *f = osim_first_elem(osim_child(w->body_node[b], "components")); f; f = osim_next_elem(f))
      if (osim_is(f, "PhysicalOffsetFrame") && strcmp(osim_name_attr(f), leaf) == 0) {
        xmlNode *sp = osim_socket(f, "socket_parent");
        char pl[256];
        osim_path_leaf(sp ? osim_text(sp) : "..", pl, sizeof pl);
        *body = (!*pl || strcmp(pl, "..") == 0 || strcmp(pl, w->m->bodies[b].name) == 0) ? b : -2;
        return f;
      }
  return NULL;
}

static void read_offset(const xmlNode *f, double p[3], double R[9]) {
  double r[3] = {0, 0, 0};
  p[0] = p[1] = p[2] = 0;
  osim_nums(osim_text(osim_child(f, "translation")), p, 3);
  osim_nums(osim_text(osim_child(f, "orientation")), r, 3);
  osim_rotation_xyz(r, R);
}

/* A point in body coordinates written as the location its element's frame reference needs. */
static void upd_point(Wr *w, xmlNode *el, xmlNode *ref, const double *v, const double *o) {
  if (same(v, o, 3) || w->status) return;
  int body;
  xmlNode *f = ref ? component_frame(w, osim_text(ref), &body) : NULL;
  if (!f) {
    put_vec(w, el, "location", v, 3);
    return;
  }
  if (body < 0) return (void)fail(w, el, HL_ERR_UNSUPPORTED, "cannot write a point on a chain of offset frames", NULL);
  double p[3], R[9], d[3], loc[3];
  read_offset(f, p, R);
  for (int i = 0; i < 3; i++) d[i] = v[i] - p[i];
  for (int i = 0; i < 3; i++) loc[i] = R[i] * d[0] + R[3 + i] * d[1] + R[6 + i] * d[2];
  put_vec(w, el, "location", loc, 3);
}

/* A 4.x joint frame (socket sock of joint element jn) set to offset v (source offset o). */
static void upd_joint_frame(Wr *w, xmlNode *jn, const char *sock, const OsimOffset *v, const OsimOffset *o) {
  if ((same(v->p, o->p, 3) && same(v->r, o->r, 3)) || w->status) return;
  xmlNode *s = osim_socket(jn, sock);
  char leaf[256];
  osim_path_leaf(s ? osim_text(s) : "", leaf, sizeof leaf);
  for (xmlNode *f = osim_first_elem(osim_child(jn, "frames")); f; f = osim_next_elem(f)) {
    if (strcmp(osim_name_attr(f), leaf) != 0) continue;
    xmlNode *sp = osim_socket(f, "socket_parent");
    int body;
    if (!sp || component_frame(w, osim_text(sp), &body) || body < 0) break;
    put_vec(w, f, "translation", v->p, 3);
    put_vec(w, f, "orientation", v->r, 3);
    return;
  }
  fail(w, jn, HL_ERR_UNSUPPORTED, "cannot write a changed joint frame that is not one offset frame on a body: ", sock);
}

/* Display geometry and 4.x component frames of body b scaled by its factors. */
static void scale_display(Wr *w, xmlNode *bn, int b) {
  if (!w->opt || !w->opt->frame_scale || !bn) return;
  const double *s = w->opt->frame_scale + 3 * b;
  xmlNode *lists[2] = {osim_child(bn, "attached_geometry"), osim_child(bn, "VisibleObject")};
  for (int l = 0; l < 2; l++) {
    if (!lists[l]) continue;
    if (l == 1) { /* 2.x/3.x: the body's VisibleObject holds scale_factors itself */
      double v[3] = {1, 1, 1};
      xmlNode *c = osim_child(lists[l], "scale_factors");
      if (c && osim_nums(osim_text(c), v, 3) == 3) {
        for (int i = 0; i < 3; i++) v[i] *= s[i];
        put_vec(w, lists[l], "scale_factors", v, 3);
      }
      continue;
    }
    for (xmlNode *g = osim_first_elem(lists[l]); g; g = osim_next_elem(g)) {
      double v[3] = {1, 1, 1};
      xmlNode *c = osim_child(g, "scale_factors");
      if (c && osim_nums(osim_text(c), v, 3) != 3) continue;
      for (int i = 0; i < 3; i++) v[i] *= s[i];
      put_vec(w, g, "scale_factors", v, 3);
    }
  }
  for (xmlNode *f = osim_first_elem(osim_child(bn, "components")); f; f = osim_next_elem(f)) {
    if (!osim_is(f, "PhysicalOffsetFrame")) continue;
    double p[3] = {0, 0, 0};
    xmlNode *t = osim_child(f, "translation");
    if (t && osim_nums(osim_text(t), p, 3) == 3) {
      for (int i = 0; i < 3; i++) p[i] *= s[i];
      put_vec(w, f, "translation", p, 3);
    }
  }
}

/* ---- elements --------------------------------------------------------------------------- */
static void write_wraps(Wr *w, xmlNode *set) {
  for (xmlNode *e = osim_first_elem(osim_child(set, "objects")); e && !w->status; e = osim_next_elem(e)) {
    int i = osim_find_wrap(w->m, osim_name_attr(e));
    if (i < 0) continue;
    const OsimWrapObject *a = &w->m->wraps[i], *b = &w->o->wraps[i];
    upd_vec(w, e, "translation", a->translation, b->translation, 3);
    upd_vec(w, e, "xyz_body_rotation", a->xyz_body_rotation, b->xyz_body_rotation, 3);
    upd_num(w, e, "radius", a->radius, b->radius);
    upd_num(w, e, "length", a->length, b->length);
    if (!isnan(a->dimensions[0])) upd_vec(w, e, "dimensions", a->dimensions, b->dimensions, 3);
    upd_num(w, e, "inner_radius", a->inner_radius, b->inner_radius);
    upd_num(w, e, "outer_radius", a->outer_radius, b->outer_radius);
  }
}

static void write_coords(Wr *w, xmlNode *list) {
  for (xmlNode *c = osim_first_elem(list); c && !w->status; c = osim_next_elem(c)) {
    int i = osim_find_coord(w->m, osim_name_attr(c));
    if (i < 0) continue;
    const OsimCoordinate *a = &w->m->coords[i], *b = &w->o->coords[i];
    upd_num(w, c, "default_value", a->default_value, b->default_value);
    if (isfinite(a->range[0]) && isfinite(a->range[1])) upd_vec(w, c, "range", a->range, b->range, 2);
    upd_bool(w, c, "clamped", a->clamped, b->clamped);
    upd_bool(w, c, "locked", a->locked, b->locked);
  }
}

static void write_joint(Wr *w, xmlNode *jn, bool layout3) {
  int j = osim_find_joint(w->m, osim_name_attr(jn));
  if (j < 0) return;
  const OsimJoint *a = &w->m->joints[j], *b = &w->o->joints[j];
  if (layout3) {
    upd_vec(w, jn, "location_in_parent", a->in_parent.p, b->in_parent.p, 3);
    upd_vec(w, jn, "orientation_in_parent", a->in_parent.r, b->in_parent.r, 3);
    upd_vec(w, jn, "location", a->in_child.p, b->in_child.p, 3);
    upd_vec(w, jn, "orientation", a->in_child.r, b->in_child.r, 3);
  } else {
    upd_joint_frame(w, jn, "socket_parent_frame", &a->in_parent, &b->in_parent);
    upd_joint_frame(w, jn, "socket_child_frame", &a->in_child, &b->in_child);
  }
  xmlNode *cl = osim_child(jn, "coordinates");
  write_coords(w, cl ? cl : osim_child(osim_child(jn, "CoordinateSet"), "objects"));
  if (a->kind != OSIM_JOINT_CUSTOM) return;
  static const char *names[6] = {"rotation1", "rotation2", "rotation3", "translation1", "translation2", "translation3"};
  int k = 0;
  for (xmlNode *t = osim_first_elem(osim_child(jn, "SpatialTransform")); t && !w->status; t = osim_next_elem(t)) {
    int idx = k;
    for (int i = 0; i < 6; i++)
      if (strcmp(osim_name_attr(t), names[i]) == 0) idx = i;
    if (idx >= 6) break;
    k = idx + 1;
    upd_fn(w, t, a->axes[idx].fn, b->axes[idx].fn);
  }
}

static void write_markers(Wr *w, xmlNode *set) {
  for (xmlNode *e = osim_first_elem(osim_child(set, "objects")); e && !w->status; e = osim_next_elem(e)) {
    int i = -1;
    for (int k = 0; k < w->m->nmarkers && i < 0; k++)
      if (strcmp(w->m->markers[k].name, osim_name_attr(e)) == 0) i = k;
    if (i < 0) continue;
    const OsimMarker *a = &w->m->markers[i], *b = &w->o->markers[i];
    xmlNode *ref = osim_socket(e, "socket_parent_frame");
    upd_point(w, e, ref, a->location, b->location);
    upd_bool(w, e, "fixed", a->fixed, b->fixed);
  }
}

static void write_muscle(Wr *w, xmlNode *f, xmlNode *gp) {
  int i = osim_find_muscle(w->m, osim_name_attr(f));
  if (i < 0) return;
  const OsimMuscle *a = &w->m->muscles[i], *b = &w->o->muscles[i];
  upd_num(w, f, "max_isometric_force", a->max_isometric_force, b->max_isometric_force);
  upd_num(w, f, "optimal_fiber_length", a->optimal_fiber_length, b->optimal_fiber_length);
  upd_num(w, f, "tendon_slack_length", a->tendon_slack_length, b->tendon_slack_length);
  upd_num(w, f, "pennation_angle_at_optimal", a->pennation_angle_at_optimal, b->pennation_angle_at_optimal);
  upd_num(w, f, "max_contraction_velocity", a->max_contraction_velocity, b->max_contraction_velocity);
  int k = 0;
  for (xmlNode *p = osim_first_elem(osim_child(osim_child(gp, "PathPointSet"), "objects")); p && !w->status;
       p = osim_next_elem(p), k++) {
    if (k >= a->npoints) break;
    const OsimPathPoint *pa = &w->m->points[a->first_point + k], *pb = &w->o->points[b->first_point + k];
    if (pa->kind == OSIM_POINT_MOVING) {
      static const char *loc[3] = {"x_location", "y_location", "z_location"};
      for (int c = 0; c < 3; c++) upd_fn(w, osim_child(p, loc[c]), pa->moving_fn[c], pb->moving_fn[c]);
      if (!same(pa->location, pb->location, 3) && osim_child(p, "location")) put_vec(w, p, "location", pa->location, 3);
    } else {
      upd_point(w, p, osim_socket(p, "socket_parent_frame"), pa->location, pb->location);
    }
    if (pa->kind == OSIM_POINT_CONDITIONAL) upd_vec(w, p, "range", pa->range, pb->range, 2);
  }
}

static void write_model(Wr *w) {
  xmlNode *model = w->model;
  if (w->opt && w->opt->name) xmlSetProp(model, (const xmlChar *)"name", (const xmlChar *)w->opt->name);
  xmlNode *ground = osim_child(model, "Ground");
  xmlNode *bodies = osim_child(osim_child(model, "BodySet"), "objects");
  bool layout3 = osim_child(model, "JointSet") == NULL;
  w->body_node[0] = ground;
  for (xmlNode *b = osim_first_elem(bodies); b; b = osim_next_elem(b)) {
    int i = osim_find_body(w->m, osim_name_attr(b));
    if (i >= 0) w->body_node[i] = b;
  }
  for (int i = 0; i < w->m->nbodies && !w->status; i++) {
    xmlNode *bn = w->body_node[i];
    if (!bn) continue;
    const OsimBody *a = &w->m->bodies[i], *b = &w->o->bodies[i];
    write_wraps(w, osim_child(bn, "WrapObjectSet"));
    if (bn == ground || (i == 0 && layout3)) continue;
    upd_num(w, bn, "mass", a->mass, b->mass);
    upd_vec(w, bn, "mass_center", a->com, b->com, 3);
    if (!same(a->inertia, b->inertia, 6)) {
      if (osim_child(bn, "inertia") || !osim_child(bn, "inertia_xx")) {
        put_vec(w, bn, "inertia", a->inertia, 6);
      } else {
        static const char *nm[6] = {"inertia_xx", "inertia_yy", "inertia_zz", "inertia_xy", "inertia_xz", "inertia_yz"};
        for (int k = 0; k < 6; k++) put_vec(w, bn, nm[k], &a->inertia[k], 1);
      }
    }
    scale_display(w, bn, i);
    if (layout3) {
      xmlNode *j = osim_first_elem(osim_child(bn, "Joint"));
      if (j) write_joint(w, j, true);
    }
  }
  for (xmlNode *j = osim_first_elem(osim_child(osim_child(model, "JointSet"), "objects")); j && !w->status; j = osim_next_elem(j))
    write_joint(w, j, false);
  for (xmlNode *c = osim_first_elem(osim_child(osim_child(model, "ConstraintSet"), "objects")); c && !w->status; c = osim_next_elem(c)) {
    if (!osim_is(c, "CoordinateCouplerConstraint")) continue;
    for (int k = 0; k < w->m->ncouplers; k++)
      if (strcmp(w->m->couplers[k].name, osim_name_attr(c)) == 0)
        upd_num(w, c, "scale_factor", w->m->couplers[k].scale_factor, w->o->couplers[k].scale_factor);
  }
  write_markers(w, osim_child(model, "MarkerSet"));
  for (xmlNode *f = osim_first_elem(osim_child(osim_child(model, "ForceSet"), "objects")); f && !w->status; f = osim_next_elem(f)) {
    xmlNode *gp = osim_child(f, "GeometryPath");
    if (!gp) gp = osim_child(f, "path");
    if (gp && osim_child(gp, "PathPointSet")) write_muscle(w, f, gp);
  }
}

static xmlDoc *parse_keep(const char *buf, size_t len, const char *name, HlError *err) {
  if (len > (size_t)2147483647) return hl_error(err, HL_ERR_SYNTAX, "%s: document larger than 2 GB", name), NULL;
  /* whitespace and comments kept: the written file differs from the source only where m does */
  xmlDoc *doc = xmlReadMemory(buf, (int)len, name, NULL, XML_PARSE_NONET | XML_PARSE_NOERROR | XML_PARSE_NOWARNING | XML_PARSE_BIG_LINES);
  if (!doc) hl_error(err, HL_ERR_SYNTAX, "%s: malformed XML", name);
  return doc;
}

static int dump(xmlDoc *doc, char **out, size_t *outlen, HlError *err) {
  xmlChar *mem = NULL;
  int size = 0;
  xmlDocDumpMemoryEnc(doc, &mem, &size, "UTF-8");
  if (!mem) return hl_error(err, HL_ERR_NOMEM, "out of memory writing the model");
  *out = hl_malloc((size_t)size + 1);
  if (!*out) {
    xmlFree(mem);
    return hl_error(err, HL_ERR_NOMEM, "out of memory");
  }
  memcpy(*out, mem, (size_t)size);
  (*out)[size] = 0;
  *outlen = (size_t)size;
  xmlFree(mem);
  return HL_OK;
}

static xmlNode *model_elem(xmlDoc *doc) {
  xmlNode *root = xmlDocGetRootElement(doc);
  return osim_is(root, "Model") ? root : osim_child(root, "Model");
}

int osim_write_memory(const OsimModel *m, const char *src, size_t src_len,
                      const OsimWriteOptions *opt, char **out, size_t *outlen, HlError *err) {
  *out = NULL;
  *outlen = 0;
  OsimModel *o = NULL;
  int st = osim_read_memory(src, src_len, m->file, &o, err);
  if (st != HL_OK) return hl_error_prefix(err, "the source of the model: "), st;
  if (o->nbodies != m->nbodies || o->njoints != m->njoints || o->ncoords != m->ncoords ||
      o->nmarkers != m->nmarkers || o->nmuscles != m->nmuscles || o->npoints != m->npoints ||
      o->nwraps != m->nwraps || o->ncouplers != m->ncouplers) {
    osim_free(o);
    return hl_error(err, HL_ERR_INPUT, "%s: the model to write does not have the elements of its source document", m->file);
  }
  xmlDoc *doc = parse_keep(src, src_len, m->file, err);
  Wr w = {.m = m, .o = o, .opt = opt, .err = err};
  w.body_node = hl_calloc((size_t)m->nbodies, sizeof *w.body_node);
  if (!doc) st = HL_ERR_SYNTAX;
  else if (!w.body_node) st = hl_error(err, HL_ERR_NOMEM, "out of memory");
  else if (!(w.model = model_elem(doc))) st = hl_error(err, HL_ERR_INPUT, "%s: no <Model>", m->file);
  else {
    write_model(&w);
    st = w.status ? w.status : dump(doc, out, outlen, err);
  }
  hl_free(w.body_node);
  if (doc) xmlFreeDoc(doc);
  osim_free(o);
  return st;
}

int osim_write_file(const OsimModel *m, const char *src, size_t src_len,
                    const OsimWriteOptions *opt, const char *path, HlError *err) {
  char *buf;
  size_t len;
  int st = osim_write_memory(m, src, src_len, opt, &buf, &len, err);
  if (st != HL_OK) return st;
  FILE *f = fopen(path, "wb");
  if (!f) st = hl_error(err, HL_ERR_IO, "%s: cannot write the model", path);
  else {
    if (fwrite(buf, 1, len, f) != len) st = hl_error(err, HL_ERR_IO, "%s: cannot write the model", path);
    if (fclose(f) != 0 && st == HL_OK) st = hl_error(err, HL_ERR_IO, "%s: cannot write the model", path);
  }
  hl_free(buf);
  return st;
}

/* ---- marker sets ------------------------------------------------------------------------ */
int osim_merge_marker_set(const char *model_xml, size_t model_len, const char *markers_xml,
                          size_t markers_len, const char *markers_name, char **out,
                          size_t *outlen, HlError *err) {
  *out = NULL;
  *outlen = 0;
  xmlDoc *md = parse_keep(model_xml, model_len, "model", err);
  xmlDoc *kd = md ? parse_keep(markers_xml, markers_len, markers_name, err) : NULL;
  int st = HL_OK;
  if (!md || !kd) {
    st = HL_ERR_SYNTAX;
    goto done;
  }
  xmlNode *model = model_elem(md), *kroot = xmlDocGetRootElement(kd);
  xmlNode *kset = osim_is(kroot, "MarkerSet") ? kroot : osim_child(kroot, "MarkerSet");
  if (!model || !kset) {
    st = hl_error(err, HL_ERR_INPUT, "%s: expected an <OpenSimDocument> holding a <MarkerSet>%s", markers_name,
                  model ? "" : " (and a <Model> to put it on)");
    goto done;
  }
  bool v4 = osim_child(model, "Ground") != NULL;
  xmlNode *mset = osim_child(model, "MarkerSet");
  if (!mset) {
    mset = xmlNewChild(model, NULL, (const xmlChar *)"MarkerSet", NULL);
    if (mset) xmlNewProp(mset, (const xmlChar *)"name", (const xmlChar *)"markerset");
  }
  xmlNode *objs = mset ? osim_child(mset, "objects") : NULL;
  if (mset && !objs) objs = xmlNewChild(mset, NULL, (const xmlChar *)"objects", NULL);
  if (!objs) {
    st = hl_error(err, HL_ERR_NOMEM, "out of memory");
    goto done;
  }
  for (xmlNode *k = osim_first_elem(osim_child(kset, "objects")); k; k = osim_next_elem(k)) {
    if (!osim_is(k, "Marker")) continue;
    xmlNode *b = osim_socket(k, "socket_parent_frame");
    if (!b) b = osim_child(k, "body");
    if (!b || !*osim_name_attr(k)) {
      st = hl_error(err, HL_ERR_INPUT, "%s:%d: <Marker name=\"%s\">: expected a name and a <body> or <socket_parent_frame>",
                    markers_name, osim_line(k), osim_name_attr(k));
      goto done;
    }
    char leaf[256], ref[300];
    osim_path_leaf(osim_text(b), leaf, sizeof leaf);
    snprintf(ref, sizeof ref, "%s%s", strcmp(leaf, "ground") == 0 ? "/" : "/bodyset/", leaf);
    xmlNode *nm = xmlNewNode(NULL, (const xmlChar *)"Marker");
    if (!nm) {
      st = hl_error(err, HL_ERR_NOMEM, "out of memory");
      goto done;
    }
    xmlNewProp(nm, (const xmlChar *)"name", (const xmlChar *)osim_name_attr(k));
    xmlNewTextChild(nm, NULL, (const xmlChar *)(v4 ? "socket_parent_frame" : "body"), (const xmlChar *)(v4 ? ref : leaf));
    xmlNode *loc = osim_child(k, "location"), *fx = osim_child(k, "fixed");
    xmlNewTextChild(nm, NULL, (const xmlChar *)"location", (const xmlChar *)(loc ? osim_text(loc) : "0 0 0"));
    xmlNewTextChild(nm, NULL, (const xmlChar *)"fixed", (const xmlChar *)(fx ? osim_text(fx) : "false"));
    xmlNode *old = NULL;
    for (xmlNode *e = osim_first_elem(objs); e && !old; e = osim_next_elem(e))
      if (osim_is(e, "Marker") && strcmp(osim_name_attr(e), osim_name_attr(k)) == 0) old = e;
    if (old) {
      xmlReplaceNode(old, nm);
      xmlFreeNode(old);
    } else {
      xmlAddChild(objs, nm);
    }
  }
  st = dump(md, out, outlen, err);
done:
  if (kd) xmlFreeDoc(kd);
  if (md) xmlFreeDoc(md);
  return st;
}
