/* cmd_id.c: `hypoload id MODEL.osim --coordinates IK.mot [--loads EL.xml] [--filter HZ]
 * [--from T0] [--to T1] [-o ID.sto]`: inverse dynamics like OpenSim's InverseDynamicsTool (same columns, units and
 * processing: OpenSim's padded 3rd-order IIR low-pass when --filter is given, quintic
 * interpolating splines for q, qd, qdd, cubic interpolating splines for the loads). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "cli_fail.h"
#include "cmd_id.h"
#include "hypoload/arena.h"
#include "hypoload/data.h"
#include "hypoload/model.h"
#include "hypoload/osim.h"
#include "hypoload/track.h"

int model_cli_loads_read(const OsimModel *m, const char *path, int max, ModelCliLoads *l, int *dropped,
                         HlError *err) {
  HlError oe;
  HlError de;
  memset(l, 0, sizeof *l);
  *dropped = 0;
  if (max > MODEL_CLI_MAX_LOADS) max = MODEL_CLI_MAX_LOADS;
  if (osim_loads_read_file(path, &l->L, &oe)) return hl_error(err, oe.code, "%s", oe.msg);
  if (!l->L->datafile_path || !*l->L->datafile_path) return hl_error(err, HL_ERR_INPUT, "%s: no <datafile>", path);
  DataReadOptions ro = {DATA_FMT_AUTO, 1};
  if (data_table_read(l->L->datafile_path, &ro, &l->grf, &de)) return hl_error(err, de.code, "%s", de.msg);
  const char *gnames[MODEL_CLI_MAX_LOADS * 9];
  int ng = 0;
  for (int i = 0; i < l->L->nforces; i++) {
    const OsimExternalForce *x = &l->L->forces[i];
    if (!x->applies) continue;
    if (l->n == max) {
      (*dropped)++;
      continue;
    }
    int b = osim_find_body(m, x->body), ff = osim_find_body(m, x->force_frame), pf = osim_find_body(m, x->point_frame);
    if (b < 0 || ff < 0 || pf < 0)
      return hl_error(err, HL_ERR_REF, "%s: ExternalForce names a body the model lacks ('%s')", path,
                      b < 0 ? x->body : ff < 0 ? x->force_frame : x->point_frame);
    const char *ids[3] = {x->point_id, x->force_id, x->torque_id};
    if (!ids[0] || !*ids[0]) pf = b; /* no point: the body origin */
    l->spec[l->n] = (ModelLoadSpec){b, ff, pf};
    for (int part = 0; part < 3; part++)
      for (int a = 0; a < 3; a++) {
        l->col[l->n][3 * part + a] = -1;
        if (!ids[part] || !*ids[part]) continue;
        char nm[256];
        snprintf(nm, sizeof nm, "%s%c", ids[part], 'x' + a);
        long c = data_table_find(l->grf, nm);
        if (c < 0)
          return hl_error(err, HL_ERR_REF, "%s: no column '%s' (ExternalForce in the loads file)", l->L->datafile_path,
                          nm);
        l->col[l->n][3 * part + a] = ng;
        gnames[ng++] = l->grf->names[c];
      }
    l->n++;
  }
  if (ng) {
    DataPipeline p;
    data_pipeline_named("opensim", &p);
    if (data_reference_build(l->grf, gnames, (size_t)ng, DATA_ROLE_FORCES, &p, 0, &l->gref, &de))
      return hl_error(err, de.code, "%s", de.msg);
  }
  return HL_OK;
}

void model_cli_loads_eval(const ModelCliLoads *l, double t, double *ld) {
  for (int i = 0; i < l->n; i++)
    for (int a = 0; a < 9; a++) {
      ld[9 * i + a] = 0;
      if (l->col[i][a] >= 0) {
        double d[3];
        data_reference_eval(l->gref, (size_t)l->col[i][a], t, 0, d);
        ld[9 * i + a] = d[0];
      }
    }
}

void model_cli_loads_free(ModelCliLoads *l) {
  data_reference_free(l->gref);
  data_table_free(l->grf);
  osim_loads_free(l->L);
  memset(l, 0, sizeof *l);
}

static const char *usage =
    "usage: hypoload id MODEL.osim --coordinates IK.mot [--loads ExternalLoads.xml] [--filter HZ]\n"
    "                   [--from T0] [--to T1] [-o ID.sto]   (without -o the table goes to standard output)\n";

/* Column whose name is a path ending in "/<name><leaf>", where leaf ("/value", "/speed") is
 * the path's first occurrence of it; with bare, also a path ending in "/<name>". -1 if none. */
static long path_column(const DataTable *t, const char *name, const char *leaf, int bare) {
  size_t n = strlen(name), ll = strlen(leaf);
  for (size_t i = 0; i < t->ncols; i++) {
    const char *s = t->names[i], *v = strstr(s, leaf);
    int has_leaf = v && v[ll] == 0;
    if (!has_leaf && !bare) continue;
    size_t len = has_leaf ? (size_t)(v - s) : strlen(s);
    if (len > n && s[len - n - 1] == '/' && strncmp(s + len - n, name, n) == 0) return (long)i;
  }
  return -1;
}

long model_cli_coord_column(const DataTable *t, const char *name) {
  long c = data_table_find(t, name);
  return c >= 0 ? c : path_column(t, name, "/value", 1);
}

double model_cli_coord_scale(const DataTable *t, const OsimCoordinate *q) {
  return t->in_degrees == 1 && q->motion == OSIM_MOTION_ROTATIONAL ? M_PI / 180 : 1.0;
}

long model_cli_speed_column(const DataTable *t, const char *name) {
  char b[300];
  snprintf(b, sizeof b, "%s_u", name);
  long c = data_table_find(t, b);
  if (c < 0) c = path_column(t, name, "/speed", 0);
  return c >= 0 ? c : model_cli_coord_column(t, name);
}

typedef struct {
  OsimModel *m;
  ModelTree *t;
  DataTable *kin, *out;
  DataReference *kref;
  ModelCliLoads loads;
} Job;

static void job_free(Job *j) {
  data_reference_free(j->kref);
  data_table_free(j->kin);
  data_table_free(j->out);
  model_cli_loads_free(&j->loads);
  model_tree_free(j->t);
  osim_free(j->m);
}

static int run(Job *j, const char *model, const char *coords, const char *loads, double filter, const char *outp,
               double from, double to) {
  HlError oe;
  HlError me;
  HlError de;
  if (osim_read_file(model, &j->m, &oe)) return cli_fail("id", CLI_USER_ERROR, "%s", oe.msg);
  const OsimModel *m = j->m;
  for (int i = 0; i < m->nwarnings; i++) fprintf(stderr, "%s\n", m->warnings[i]);
  if (model_tree_new(m, &j->t, &me)) return cli_fail("id", CLI_USER_ERROR, "%s: %s", model, me.msg);
  DataReadOptions ro = {DATA_FMT_AUTO, 1};
  if (data_table_read(coords, &ro, &j->kin, &de)) return cli_fail("id", CLI_USER_ERROR, "%s", de.msg);
  const DataTable *k = j->kin;
  int n = m->ncoords;
  /* which model coordinate comes from which column */
  long *col = hl_calloc((size_t)(n ? n : 1), sizeof *col);
  if (!col) return cli_fail("id", CLI_INTERNAL_ERROR, "out of memory");
  int missing = 0;
  for (int c = 0; c < n; c++) {
    col[c] = model_cli_coord_column(k, m->coords[c].name);
    if (col[c] < 0 && !m->coords[c].locked && j->t->coupled[c] < 0) {
      fprintf(stderr, "hypoload id: %s: no column for coordinate '%s' of %s\n", coords, m->coords[c].name, model);
      missing++;
    } else if (col[c] < 0) {
      fprintf(stderr, "hypoload id: warning: %s: no column for '%s'; %s\n", coords, m->coords[c].name,
              j->t->coupled[c] >= 0 ? "computed from its coupler constraint" : "locked, held at its default value");
    }
  }
  if (missing) {
    hl_free(col);
    return cli_fail("id", CLI_USER_ERROR, "%s: %s coordinate column(s) missing", coords, missing == 1 ? "1" : "several");
  }
  int extra = 0;
  for (size_t i = 0; i < k->ncols; i++) {
    int used = 0;
    for (int c = 0; c < n; c++) used |= col[c] == (long)i;
    if (!used && extra++ < 5) fprintf(stderr, "hypoload id: warning: %s: column '%s' is not a coordinate of the model; ignored\n", coords, k->names[i]);
  }
  double *scale = hl_calloc((size_t)(n ? n : 1), sizeof *scale);
  if (!scale) {
    hl_free(col);
    return cli_fail("id", CLI_INTERNAL_ERROR, "out of memory");
  }
  for (int c = 0; c < n; c++) {
    scale[c] = model_cli_coord_scale(k, &m->coords[c]);
    if (k->in_degrees != 1 && col[c] >= 0 && m->coords[c].motion == OSIM_MOTION_ROTATIONAL)
      for (size_t r = 0; r < k->nrows; r++)
        if (fabs(data_table_col(k, (size_t)col[c])[r]) > 2 * M_PI + 1e-9) {
          fprintf(stderr, "hypoload id: warning: %s: '%s' reaches %g but the header does not say inDegrees=yes; read as radians\n",
                  coords, m->coords[c].name, data_table_col(k, (size_t)col[c])[r]);
          break;
        }
  }
  /* kinematics: splines of q (filtered or not) */
  const double *times = k->time;
  size_t nt = k->nrows;
  const char **names = hl_calloc((size_t)(n ? n : 1), sizeof *names);
  int nused = 0;
  for (int c = 0; c < n; c++)
    if (col[c] >= 0) names[nused++] = k->names[col[c]];
  /* the data module's "opensim" pipeline: filtered, or (cut-off <= 0) the quintic
   * interpolating GCV spline of the raw samples, as OpenSim's tool does without a filter */
  DataPipeline p;
  data_pipeline_named("opensim", &p);
  p.cutoff = filter > 0 ? filter : 0;
  if (data_reference_build(k, names, (size_t)nused, DATA_ROLE_KINEMATICS, &p, 0, &j->kref, &de)) {
    hl_free(col), hl_free(scale), hl_free(names);
    return cli_fail("id", CLI_USER_ERROR, "%s", de.msg);
  }
  times = j->kref->grid;
  nt = j->kref->ngrid;
  hl_free(names);
  /* loads */
  if (loads) {
    HlError le;
    int dropped, rc = model_cli_loads_read(m, loads, MODEL_CLI_MAX_LOADS, &j->loads, &dropped, &le);
    if (j->loads.L && j->loads.L->kinematics_file)
      fprintf(stderr, "hypoload id: warning: %s: external_loads_model_kinematics_file '%s' is not used; "
                      "points and forces are taken as given in their frames\n", loads, j->loads.L->kinematics_file);
    if (rc) {
      hl_free(col), hl_free(scale);
      return cli_fail("id", CLI_USER_ERROR, "%s", le.msg);
    }
  }
  const int nl = j->loads.n;
  /* output table */
  const char **onames = hl_calloc((size_t)(n ? n : 1), sizeof *onames);
  const char **units = hl_calloc((size_t)(n ? n : 1), sizeof *units);
  char (*buf)[200] = hl_calloc((size_t)(n ? n : 1), sizeof *buf);
  for (int c = 0; c < n; c++) {
    int tr = m->coords[c].motion == OSIM_MOTION_TRANSLATIONAL;
    snprintf(buf[c], sizeof buf[c], "%s_%s", m->coords[c].name, tr ? "force" : "moment");
    onames[c] = buf[c];
    units[c] = tr ? "N" : "N*m";
  }
  size_t r0 = 0, r1 = nt; /* output rows inside [from, to] (OpenSim's time_range) */
  while (r0 < nt && times[r0] < from - 1e-9) r0++;
  while (r1 > r0 && times[r1 - 1] > to + 1e-9) r1--;
  if (r1 == r0) {
    hl_free(onames), hl_free(units), hl_free(buf), hl_free(col), hl_free(scale);
    return cli_fail("id", CLI_USER_ERROR, "%s: no rows inside the requested time range", coords);
  }
  j->out = data_table_new(r1 - r0, (size_t)n, onames, units);
  hl_free(onames), hl_free(units), hl_free(buf);
  if (!j->out) {
    hl_free(col), hl_free(scale);
    return cli_fail("id", CLI_INTERNAL_ERROR, "out of memory");
  }
  j->out->title = "Inverse Dynamics Generalized Forces";
  /* the samples of rows r0..r1-1, then their inverse dynamics (track_id_eval) */
  const size_t nr = r1 - r0;
  double *q = hl_calloc(3 * nr * (size_t)n + 1, sizeof *q), *qd = q + nr * (size_t)n, *qdd = qd + nr * (size_t)n;
  double *ld = hl_calloc(nr * (size_t)(9 * nl) + 1, sizeof *ld), *tau = hl_calloc(nr * (size_t)n + 1, sizeof *tau);
  for (size_t r = r0; q && ld && tau && r < r1; r++) {
    double tm = times[r], d[6];
    double *qr = q + (r - r0) * (size_t)n, *qdr = qd + (r - r0) * (size_t)n, *qddr = qdd + (r - r0) * (size_t)n;
    int ki = 0;
    for (int c = 0; c < n; c++) {
      if (col[c] < 0) {
        qr[c] = m->coords[c].default_value, qdr[c] = qddr[c] = 0;
        continue;
      }
      data_reference_eval(j->kref, (size_t)ki, tm, 2, d);
      ki++;
      qr[c] = d[0] * scale[c], qdr[c] = d[1] * scale[c], qddr[c] = d[2] * scale[c];
    }
    for (int c = 0; c < n; c++) { /* couplers fill their dependents when the file lacks them */
      int cp = j->t->coupled[c];
      if (col[c] >= 0 || cp < 0) continue;
      const OsimCoupler *K = &m->couplers[cp];
      double f1, f2, v = osim_function_eval(K->fn, qr[K->independent], &f1, &f2);
      qr[c] = K->scale_factor * v;
      qdr[c] = K->scale_factor * f1 * qdr[K->independent];
      qddr[c] = K->scale_factor * (f2 * qdr[K->independent] * qdr[K->independent] + f1 * qddr[K->independent]);
    }
    model_cli_loads_eval(&j->loads, tm, ld + (r - r0) * (size_t)(9 * nl));
    j->out->time[r - r0] = tm;
  }
  int oom = !q || !ld || !tau;
  HlError ie;
  int rc = oom ? 0 : track_id_eval(j->t, nl, j->loads.spec, m->gravity, nr, q, qd, qdd, ld, tau, &ie);
  for (size_t r = 0; !oom && !rc && r < nr; r++)
    for (int c = 0; c < n; c++) data_table_col(j->out, (size_t)c)[r] = tau[r * (size_t)n + c];
  hl_free(q), hl_free(ld), hl_free(tau), hl_free(col), hl_free(scale);
  if (oom || rc == HL_ERR_NOMEM) return cli_fail("id", CLI_INTERNAL_ERROR, "out of memory");
  if (rc) return cli_fail("id", CLI_INTERNAL_ERROR, "%s", ie.msg);
  if (data_table_write(j->out, outp ? outp : "/dev/stdout", 0, &de)) return cli_fail("id", CLI_USER_ERROR, "%s", de.msg);
  return CLI_OK;
}

int cli_id(int argc, char **argv) {
  const char *model = NULL, *coords = NULL, *loads = NULL, *outp = NULL;
  double filter = -1, from = -INFINITY, to = INFINITY;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    int has = i + 1 < argc;
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      fputs(usage, stdout);
      return CLI_OK;
    } else if ((!strcmp(a, "--coordinates") || !strcmp(a, "-c")) && has) coords = argv[++i];
    else if ((!strcmp(a, "--loads") || !strcmp(a, "--grf")) && has) loads = argv[++i];
    else if (!strcmp(a, "-o") && has) outp = argv[++i];
    else if ((!strcmp(a, "--from") || !strcmp(a, "--to")) && has) {
      char *end;
      double v = strtod(argv[++i], &end);
      if (*end || !isfinite(v)) {
        fprintf(stderr, "hypoload id: %s expects a time in s, got '%s'\n", a, argv[i]);
        return CLI_USER_ERROR;
      }
      if (a[2] == 'f') from = v;
      else to = v;
    }
    else if (!strcmp(a, "--filter") && has) {
      char *end;
      filter = strtod(argv[++i], &end);
      if (*end || !(filter > 0 || filter == -1)) {
        fprintf(stderr, "hypoload id: --filter expects a cut-off frequency in Hz (> 0) or -1 (off), got '%s'\n", argv[i]);
        return CLI_USER_ERROR;
      }
    } else if (a[0] == '-') {
      fprintf(stderr, "hypoload id: unknown or incomplete option '%s'\n%s", a, usage);
      return CLI_USER_ERROR;
    } else if (!model) model = a;
    else if (!coords) coords = a;
    else {
      fprintf(stderr, "hypoload id: unexpected argument '%s'\n%s", a, usage);
      return CLI_USER_ERROR;
    }
  }
  if (!model || !coords) {
    fputs(usage, stderr);
    return CLI_USER_ERROR;
  }
  Job j;
  memset(&j, 0, sizeof j);
  int rc = run(&j, model, coords, loads, filter, outp, from, to);
  job_free(&j);
  return rc;
}
