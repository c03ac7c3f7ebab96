/* trials_grf.c: a trial's force file as the lab's files say: which force identifiers load which
 * foot (ExternalLoads, the condition's foot_forces, OpenSim's column names), the event columns,
 * C3D files and their plates given to the feet (trials_impl.h, docs/DATA.md "Feet and events"). */
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

#include "hypoload/c3d.h"
#include "hypoload/fs.h"
#include "hypoload/osim.h"
#include "trials_impl.h"

static int is_c3d(const char *path) {
  size_t n = path ? strlen(path) : 0;
  return n > 4 && strcasecmp(path + n - 4, ".c3d") == 0;
}

/* The side of the body an ExternalForce is applied to, from its name: 0 right ("calcn_r",
 * "r_foot", "RightFoot"), 1 left, -1 neither (a pelvis, a treadmill). */
static int body_side(const char *b) {
  size_t n = strlen(b);
  if (n >= 2 && b[n - 2] == '_' && (b[n - 1] == 'r' || b[n - 1] == 'R')) return 0;
  if (n >= 2 && b[n - 2] == '_' && (b[n - 1] == 'l' || b[n - 1] == 'L')) return 1;
  if (!strncasecmp(b, "r_", 2)) return 0;
  if (!strncasecmp(b, "l_", 2)) return 1;
  for (const char *q = b; *q; q++) {
    if (!strncasecmp(q, "right", 5)) return 0;
    if (!strncasecmp(q, "left", 4)) return 1;
  }
  return -1;
}

/* The x, y, z columns of force identifier id in g: id + "x", "y", "z"; else OpenSim's rule, the
 * three labels that start with id and have one character more, in the file's order. 0, or -1. */
static int id_columns(const DataTable *g, const char *id, long col[3]) {
  size_t l = strlen(id);
  char nm[512];
  int exact = l + 2 <= sizeof nm;
  for (int k = 0; k < 3 && exact; k++) {
    snprintf(nm, sizeof nm, "%s%c", id, 'x' + k);
    if ((col[k] = data_table_find(g, nm)) < 0) exact = 0;
  }
  if (exact) return 0;
  int n = 0;
  for (size_t c = 0; c < g->ncols; c++)
    if (strlen(g->names[c]) == l + 1 && !strncmp(g->names[c], id, l)) {
      if (n == 3) return -1;
      col[n++] = (long)c;
    }
  return n == 3 ? 0 : -1;
}

/* "... names no columns of 'f' (expected IDx, IDy, IDz)", with a hint when id is a column */
static void id_problem(char *buf, size_t n, const DataTable *g, const char *path, const char *id) {
  int k = snprintf(buf, n, "names no columns of '%s' (expected %sx, %sy, %sz)", path, id, id, id);
  if (k > 0 && (size_t)k < n && data_table_find(g, id) >= 0)
    snprintf(buf + k, n - (size_t)k, "; '%s' is a column: a force identifier is what its x, y, z columns start with", id);
}

typedef struct {
  const char **id;      /* force identifiers loading the foot */
  size_t n;
} FootIds;

static int push_id(Arena *a, FootIds *f, const char *id) {
  const char **v = arena_alloc(a, (f->n + 1) * sizeof *v);
  if (!v) return HL_ERR_NOMEM;
  if (f->n) memcpy(v, f->id, f->n * sizeof *v);
  if (!(v[f->n] = arena_strdup(a, id))) return HL_ERR_NOMEM; /* an ExternalLoads' string is freed with it */
  f->n++;
  f->id = v;
  return 0;
}

/* the strings of a string-or-list value */
static size_t pv_names(const HlPVal *v, size_t k, const char **out) {
  if (v->kind == HL_PV_STR) return k == 0 ? (*out = v->str, 1) : 0;
  return k < v->n ? (*out = v->items[k].str, 1) : 0;
}
static size_t pv_count(const HlPVal *v) { return v->kind == HL_PV_STR ? 1 : v->n; }

static const HlLoc *field_loc(const HlCondition *c, const char *path) {
  return c ? plan_field_loc(c->fields, path) : NULL;
}

/* A C3D force file: its plates (lab_rotation applied; they must lie in OpenSim's floor), given
 * to the feet by their markers unless the plates are named (ExternalLoads, foot_forces): *out the
 * table, *note what was done. */
static int c3d_forces(const char *path, const PlanLabFields *lab, int named, const DataEventOptions *ev, Arena *a,
                      DataTable **out, const char **note, HlError *err) {
  C3dOptions co;
  data_c3d_defaults(&co);
  if (lab->lab_rotation && data_c3d_rotation(lab->lab_rotation, co.rot, err)) return err ? err->code : HL_ERR_INPUT;
  C3dData *d;
  int st = data_c3d_read(path, &co, &d, err);
  if (st) return st;
  if (!d->forces) {
    data_c3d_free(d);
    return hl_error(err, HL_ERR_INPUT, "ground reaction file '%s' is a C3D file without force platforms", path);
  }
  if ((st = data_c3d_check_vertical(d, err))) {
    data_c3d_free(d);
    return st;
  }
  C3dFeetInfo fi;
  HlError fe = {0};
  if (!named && (st = data_c3d_feet(d, ev, out, &fi, &fe)) == HL_OK) {
    char b[200];
    snprintf(b, sizeof b, "the plates' %zu contacts given to the feet by their markers (%zu right, %zu left)",
             fi.ncontacts, fi.nassigned[0], fi.nassigned[1]);
    *note = arena_strdup(a, b);
    data_c3d_free(d);
    return *note ? HL_OK : HL_ERR_NOMEM;
  }
  if (!named && (fi.nmarkers[0] || fi.nmarkers[1] || fe.code == HL_ERR_NOMEM)) {
    data_c3d_free(d);
    if (err) *err = fe;
    return st;
  }
  /* the plates as read (no foot markers: OpenSim's names, plate 1 the right foot, 2 the left) */
  DataTable *t = d->forces;
  d->forces = NULL;
  for (size_t k = 0; k < t->nrows * t->ncols; k++)
    if (isnan(t->data[k])) t->data[k] = 0; /* an undefined centre of pressure, as OpenSim's .mot */
  if (!named) *note = "no foot markers: plate 1 taken as the right foot, plate 2 as the left (OpenSim's column names)";
  data_c3d_free(d);
  *out = t;
  return HL_OK;
}

int trials_grf_prepare(const HlPlan *p, size_t i, DataTrialSpec *spec, Arena *a, DataTable **grf, const char **events_from,
                       HlError *err) {
  *grf = NULL;
  *events_from = NULL;
  const HlTrial *t = &p->trials[i];
  const HlCondition *c = t->condition >= 0 && (size_t)t->condition < p->nconditions ? &p->conditions[t->condition] : NULL;
  const char *cn = c ? c->name : NULL;
  PlanLabFields lab;
  const char *bad;
  HlError de = {0};
  if (plan_read_lab_fields(cn ? cn : "?", c ? c->fields : NULL, &lab, &bad, &de)) {
    *err = de;
    hl_error_locate(err, field_loc(c, bad) ? *field_loc(c, bad) : t->loc);
    return err->code;
  }
  if (is_c3d(t->motion))
    return trials_error(err, HL_ERR_INPUT, t, cn, NULL,
                        "motion file '%s' is a C3D file: its markers are not the joint angles a trial tracks; write "
                        "them out (hypoload table FILE.c3d --rotate x-90 --trc FILE.trc), run inverse kinematics "
                        "(hypoload ik) and name the resulting .mot (a C3D file can be the grf file)",
                        t->motion);
  if (!t->grf) return HL_OK;
  char xp[4096];
  int hx = trials_condition_file(p, i, "external_loads", xp, sizeof xp);
  const HlLoc *xloc = field_loc(c, "external_loads");
  if (hx < 0)
    return trials_error(err, HL_ERR_INPUT, t, cn, xloc,
                        "the condition's external_loads must be a file name (an OpenSim ExternalLoads .xml)");
  OsimExternalLoads *L = NULL;
  if (hx > 0 && osim_loads_read_file(xp, &L, &de))
    return trials_error(err, de.code, t, cn, xloc, "external_loads: %s", de.msg);
  /* plates named by the ExternalLoads or the study: a C3D's plate columns are kept as read */
  int named = L || lab.foot_forces[0] || lab.foot_forces[1] || lab.event_column;
  const char *note = NULL;
  DataTable *g = NULL;
  int st = is_c3d(t->grf) ? c3d_forces(t->grf, &lab, named, &spec->events, a, &g, &note, &de)
                          : data_table_read(t->grf, NULL, &g, &de);
  if (!st && is_c3d(t->grf)) g->format = DATA_FMT_C3D;
  if (st) {
    osim_loads_free(L);
    /* as data_trial_load reports a file it cannot read */
    return hl_error_at(err, st, t->loc, "condition '%s': %s", cn ? cn : "?", de.msg);
  }
  FootIds feet[2] = {{0}};
  const char *src = NULL;
  st = HL_OK;
  if (lab.foot_forces[0] || lab.foot_forces[1]) {
    src = "foot_forces";
    for (int k = 0; k < 2 && !st; k++) {
      const HlPVal *v = lab.foot_forces[k];
      const char *id;
      for (size_t j = 0; v && pv_names(v, j, &id) && !st; j++) {
        long col[3];
        if (id_columns(g, id, col)) {
          char why[1200];
          id_problem(why, sizeof why, g, t->grf, id);
          st = trials_error(err, HL_ERR_INPUT, t, cn, field_loc(c, k ? "foot_forces.left" : "foot_forces.right"),
                            "foot_forces.%s: force identifier '%s' %s", k ? "left" : "right", id, why);
        } else if (push_id(a, &feet[k], id)) {
          st = hl_error(err, HL_ERR_NOMEM, "out of memory");
        }
      }
    }
  } else if (L) {
    src = xp;
    for (int f = 0; f < L->nforces && !st; f++) {
      const OsimExternalForce *x = &L->forces[f];
      if (!x->applies) continue;
      const char *what[3] = {"force", "point", "torque"}, *ids[3] = {x->force_id, x->point_id, x->torque_id};
      for (int k = 0; k < 3 && !st; k++) {
        long col[3];
        if (!ids[k] || !*ids[k] || !id_columns(g, ids[k], col)) continue;
        char why[1200];
        id_problem(why, sizeof why, g, t->grf, ids[k]);
        st = trials_error(err, HL_ERR_INPUT, t, cn, xloc, "external_loads '%s': ExternalForce '%s' (line %d): %s_identifier "
                          "'%s' %s", xp, x->name ? x->name : "?", x->line, what[k], ids[k], why);
      }
      int side = x->body ? body_side(x->body) : -1;
      if (!st && side >= 0 && x->force_id && *x->force_id && push_id(a, &feet[side], x->force_id))
        st = hl_error(err, HL_ERR_NOMEM, "out of memory");
    }
  }
  osim_loads_free(L);
  int foot = spec->foot && (!strcmp(spec->foot, "left") || !strcmp(spec->foot, "l"));
  const char *side = foot ? "left" : "right";
  const char **ev = NULL;
  size_t nev = 0;
  if (!st && lab.event_column) { /* the study names the columns */
    nev = pv_count(lab.event_column);
    ev = arena_calloc(a, nev, sizeof *ev);
    if (!ev) st = hl_error(err, HL_ERR_NOMEM, "out of memory");
    for (size_t j = 0; !st && j < nev; j++) {
      pv_names(lab.event_column, j, &ev[j]);
      if (data_table_find(g, ev[j]) < 0) {
        char cand[400];
        size_t k = 0;
        cand[0] = 0;
        for (size_t q = 0; q < g->ncols && k + 80 < sizeof cand; q++)
          if (!strcmp(g->units[q], "N"))
            k += (size_t)snprintf(cand + k, sizeof cand - k, "%s%s", k ? ", " : "", g->names[q]);
        st = trials_error(err, HL_ERR_INPUT, t, cn, field_loc(c, "event_column"),
                          "event_column: no column '%s' in '%s'%s%s%s", ev[j], t->grf, k ? " (its force columns: " : "",
                          cand, k ? ")" : "");
      }
    }
    src = "event_column";
  } else if (!st && src) { /* the foot's force identifiers: their vertical (y) columns, summed */
    if (!feet[foot].n) {
      st = trials_error(err, HL_ERR_INPUT, t, cn, src == xp ? xloc : field_loc(c, "foot_forces"),
                        "%s names no force on the %s foot%s, whose events crop the trial", src == xp ? "external_loads" : "foot_forces",
                        side, src == xp ? " (no applied ExternalForce on a body named for that side, such as calcn_r or calcn_l)" : "");
    } else {
      nev = feet[foot].n;
      ev = arena_calloc(a, nev, sizeof *ev);
      if (!ev) st = hl_error(err, HL_ERR_NOMEM, "out of memory");
      for (size_t j = 0; !st && j < nev; j++) {
        long col[3];
        id_columns(g, feet[foot].id[j], col);
        ev[j] = g->names[col[1]];
      }
    }
  } else if (!st && data_find_vertical_force(g, foot ? "left" : "right") < 0) {
    st = trials_error(err, HL_ERR_INPUT, t, cn, NULL,
                      "no vertical force column (...force_vy) for the %s foot in '%s'; name it with the condition's "
                      "event_column, or the foot's force identifiers with foot_forces or an external_loads file", side, t->grf);
  }
  if (st) {
    data_table_free(g);
    return st;
  }
  if (ev) {
    spec->event_columns = ev;
    spec->nevent_columns = nev;
  }
  spec->grf_table = g;
  *grf = g;
  /* what the events come from, for check */
  char b[1024];
  size_t k = 0;
  long fc = ev ? -1 : data_find_vertical_force(g, foot ? "left" : "right");
  for (size_t j = 0; j < nev && k + 2 < sizeof b; j++) k += (size_t)snprintf(b + k, sizeof b - k, "%s%s", j ? " + " : "", ev[j]);
  if (!ev && fc >= 0) k = (size_t)snprintf(b, sizeof b, "%s", g->names[fc]);
  if (k >= sizeof b) k = sizeof b - 1;
  const char *how = src == xp ? "external_loads" : src;
  snprintf(b + k, sizeof b - k, " (%s foot%s%.40s%s%.200s)", side, how ? ", " : "", how ? how : "", note ? "; " : "",
           note ? note : "");
  *events_from = arena_strdup(a, b);
  return HL_OK;
}
