/* track_opensim.c: a tracking solution in the files OpenSim users open: the motion (.mot,
 * coordinate names, degrees), the states (OpenSim 4 state paths) and the model's forces
 * (ForceReporter layout). */
#include "track_impl.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

typedef struct {
  size_t n, cap;
  const char **names, **units;
  double *data; /* column-major, nt rows */
} Tab;

static int tab_add(Tab *t, Arena *a, int nt, const char *name, const char *unit, const double *x, int stride, int off) {
  if (t->n == t->cap) {
    size_t cap = t->cap ? 2 * t->cap : 32;
    const char **nm = arena_calloc(a, cap, sizeof *nm), **un = arena_calloc(a, cap, sizeof *un);
    double *d = arena_calloc(a, cap * (size_t)nt + 1, sizeof *d);
    if (!nm || !un || !d) return HL_ERR_NOMEM;
    if (t->n) {
      memcpy(nm, t->names, t->n * sizeof *nm), memcpy(un, t->units, t->n * sizeof *un);
      memcpy(d, t->data, t->n * (size_t)nt * sizeof *d);
    }
    t->names = nm, t->units = un, t->data = d, t->cap = cap;
  }
  if (!(t->names[t->n] = arena_strdup(a, name))) return HL_ERR_NOMEM;
  t->units[t->n] = unit;
  for (int k = 0; k < nt; k++) t->data[t->n * (size_t)nt + k] = x[(size_t)k * stride + off];
  t->n++;
  return 0;
}

static int tab_write(const Tab *t, const TrackResult *r, const char *title, const char *header, int in_degrees,
                     const char *dir, const char *file, HlError *err) {
  DataTable *d = data_table_new((size_t)r->nt, t->n, t->names, t->units);
  if (!d) return hl_error(err, HL_ERR_NOMEM, "out of memory writing %s", file);
  d->title = title;
  d->extra_header = header;
  memcpy(d->time, r->t, (size_t)r->nt * sizeof *d->time);
  memcpy(d->data, t->data, t->n * (size_t)r->nt * sizeof *d->data);
  char path[4200];
  snprintf(path, sizeof path, "%s/%s", dir, file);
  int st = data_table_write(d, path, in_degrees, err);
  data_table_free(d);
  return st;
}

int track_write_opensim(const TrackSpec *s, const TrackResult *r, const char *dir, HlError *err) {
  const OsimModel *m = s->model;
  int nc = r->ncoords, nm = r->nmuscles, nt = r->nt, rc = 0;
  Arena a;
  arena_init(&a);
  Tab mot = {0}, st = {0}, fo = {0};
  char name[400];
  for (int c = 0; c < nc && !rc; c++) {
    const OsimCoordinate *co = &m->coords[c];
    int tr = co->motion == OSIM_MOTION_TRANSLATIONAL;
    const char *jn = co->joint >= 0 && co->joint < m->njoints ? m->joints[co->joint].name : "?";
    rc = tab_add(&mot, &a, nt, co->name, tr ? "m" : "rad", r->q, nc, c);
    snprintf(name, sizeof name, "/jointset/%s/%s/value", jn, co->name);
    if (!rc) rc = tab_add(&st, &a, nt, name, tr ? "m" : "rad", r->q, nc, c);
    snprintf(name, sizeof name, "/jointset/%s/%s/speed", jn, co->name);
    if (!rc) rc = tab_add(&st, &a, nt, name, tr ? "m/s" : "rad/s", r->qd, nc, c);
  }
  for (int j = 0; j < nm && !rc; j++) {
    const char *mn = m->muscles[s->muscles.index[j]].name;
    snprintf(name, sizeof name, "/forceset/%s/activation", mn);
    rc = tab_add(&st, &a, nt, name, "", r->a, nm, j);
    snprintf(name, sizeof name, "/forceset/%s/normalized_tendon_force", mn);
    if (!rc) rc = tab_add(&st, &a, nt, name, "", r->ft, nm, j);
    if (!rc) rc = tab_add(&fo, &a, nt, mn, "N", r->f_tendon, nm, j);
  }
  /* the actuators after the muscles, named by their coordinate as the model has none */
  for (int c = 0; c < nc && !rc; c++) {
    if (s->role[c] == TRACK_UNACTUATED) continue;
    int tr = m->coords[c].motion == OSIM_MOTION_TRANSLATIONAL;
    int muscle = s->role[c] == TRACK_MUSCLE && nm;
    snprintf(name, sizeof name, "%s_%s", m->coords[c].name, muscle ? "reserve" : "actuator");
    rc = tab_add(&fo, &a, nt, name, tr ? "N" : "N*m", muscle ? r->reserve : r->act, nc, c);
  }
  /* JointReaction's layout: loads on the child in ground, then the point (known with muscles) */
  Tab jr = {0};
  int have_pt = nm > 0 && r->jrf_point && r->njoints > 0;
  for (int jn = 0; jn < r->njoints && jn < m->njoints && have_pt && !rc; jn++) {
    const OsimJoint *J = &m->joints[jn];
    const char *child = J->child >= 0 && J->child < m->nbodies ? m->bodies[J->child].name : "?";
    for (int k = 0; k < 9 && !rc; k++) {
      snprintf(name, sizeof name, "%s_on_%s_in_ground_%c%c", J->name, child, "fmp"[k / 3], 'x' + k % 3);
      rc = k < 6 ? tab_add(&jr, &a, nt, name, k < 3 ? "N" : "N*m", r->jrf, 6 * r->njoints, 6 * jn + k)
                 : tab_add(&jr, &a, nt, name, "m", r->jrf_point, 3 * r->njoints, 3 * jn + k - 6);
    }
  }
  if (rc) rc = hl_error(err, HL_ERR_NOMEM, "out of memory writing the OpenSim files");
  /* .mot: the coordinates in degrees (translations in m), inDegrees=yes, as OpenSim's IK writes */
  if (!rc) rc = tab_write(&mot, r, "motion", NULL, 1, dir, "motion.mot", err);
  if (!rc) rc = tab_write(&st, r, "states", NULL, 0, dir, "states_opensim.sto", err);
  if (!rc && fo.n)
    rc = tab_write(&fo, r, "ModelForces",
                   "\nThis file contains the forces exerted on a model during a simulation (tendon forces of the "
                   "muscles, N; reserve and torque actuators, N*m or N).\n\nUnits are S.I. units (second, meters, Newtons, ...)\n",
                   0, dir, "forces.sto", err);
  if (!rc && jr.n)
    rc = tab_write(&jr, r, "Joint Reaction Loads",
                   "\nThis file contains the reaction forces and moments\napplied to the specified body of a joint pair and "
                   "expressed  in the specified reference frame.\n\nUnits are S.I. units (seconds, meters, Newtons, ...)\n",
                   0, dir, "joint_reaction_loads.sto", err);
  arena_free(&a);
  return rc;
}
