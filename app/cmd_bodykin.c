/* cmd_bodykin.c: `hypoload bodykin MODEL.osim --coordinates Q.sto [--speeds U.sto
 * --accelerations UDOT.sto] -o OUT.sto`: OpenSim's BodyKinematics analysis (expressed in ground):
 * per body <body>_X/_Y/_Z (mass centre, m) and _Ox/_Oy/_Oz (body-fixed X-Y-Z angles, deg), then
 * center_of_mass_X/Y/Z (whole body). With --speeds, OUT_vel.sto (mass-centre velocity, angular
 * velocity in deg/s); with --accelerations too, OUT_acc.sto. Values are taken at the rows of
 * the files as given (no splines, no filter); speeds/accelerations must have the same rows. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "cmd_id.h"
#include "hypoload/arena.h"
#include "hypoload/data.h"
#include "hypoload/model.h"
#include "hypoload/osim.h"

static const char *usage =
    "usage: hypoload bodykin MODEL.osim --coordinates Q.sto [--speeds U.sto [--accelerations UDOT.sto]] -o OUT.sto\n";

#include <stdarg.h>
__attribute__((format(printf, 1, 2))) static int ERR(const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  fputs("hypoload bodykin: ", stderr);
  vfprintf(stderr, fmt, ap);
  fputc('\n', stderr);
  va_end(ap);
  return CLI_USER_ERROR;
}

/* Column of a coordinate in a q table, or of its speed in a speeds table (cmd_id.h's rule). */
static long column(const DataTable *t, const char *name, int speed) {
  return speed ? model_cli_speed_column(t, name) : model_cli_coord_column(t, name);
}

/* Fill x[r*n + c] from table t (SI units); returns nonzero after printing an error. */
static int load(const char *path, const OsimModel *m, const ModelTree *tr, size_t nrows_want, DataTable **tp,
                double **xp) {
  HlError de;
  DataReadOptions ro = {DATA_FMT_AUTO, 1};
  if (data_table_read(path, &ro, tp, &de)) return ERR("%s", de.msg);
  const DataTable *t = *tp;
  if (nrows_want && t->nrows != nrows_want)
    return ERR("%s: %zu rows, expected %zu (the rows of the coordinates file)", path, t->nrows, nrows_want);
  int n = m->ncoords, missing = 0;
  double *x = hl_calloc(t->nrows * (size_t)n + 1, sizeof *x);
  if (!x) return ERR("out of memory");
  *xp = x;
  for (int c = 0; c < n; c++) {
    long k = column(t, m->coords[c].name, nrows_want != 0);
    if (k < 0 && !m->coords[c].locked && tr->coupled[c] < 0) {
      fprintf(stderr, "hypoload bodykin: %s: no column for coordinate '%s' of the model\n", path, m->coords[c].name);
      missing++;
      continue;
    }
    double s = model_cli_coord_scale(t, &m->coords[c]);
    for (size_t r = 0; r < t->nrows; r++)
      x[r * n + c] = k >= 0 ? data_table_col(t, (size_t)k)[r] * s : nrows_want ? 0 : m->coords[c].default_value;
  }
  if (missing) return ERR("%s: %d coordinate column(s) missing", path, missing);
  return 0;
}

static int write_table(const char *path, const char *title, const ModelTree *tr, const DataTable *q, const double *v,
                       int is_pos, const char *lin, const char *ang) {
  const OsimModel *m = tr->osim;
  int nb = tr->nbodies - 1, nc = 6 * nb + 3;
  const char **names = hl_calloc((size_t)nc, sizeof *names), **units = hl_calloc((size_t)nc, sizeof *units);
  char(*buf)[300] = hl_calloc((size_t)nc, sizeof *buf);
  if (!names || !units || !buf) return hl_free(names), hl_free(units), hl_free(buf), ERR("out of memory");
  static const char *sfx[6] = {"X", "Y", "Z", "Ox", "Oy", "Oz"};
  for (int i = 0; i < nc; i++) {
    if (i < 6 * nb) snprintf(buf[i], sizeof buf[i], "%s_%s", m->bodies[tr->order[i / 6]].name, sfx[i % 6]);
    else snprintf(buf[i], sizeof buf[i], "center_of_mass_%s", sfx[i - 6 * nb]);
    names[i] = buf[i];
    units[i] = i % 6 < 3 || i >= 6 * nb ? lin : ang;
  }
  DataTable *o = data_table_new(q->nrows, (size_t)nc, names, units);
  hl_free(names), hl_free(units), hl_free(buf);
  if (!o) return ERR("out of memory");
  o->title = title;
  for (size_t r = 0; r < q->nrows; r++) {
    o->time[r] = q->time[r];
    const double *row = v + r * (size_t)(6 * (nb + 1));
    for (int i = 0; i < nc; i++) {
      double x = row[i];
      if (i < 6 * nb && i % 6 >= 3) x *= 180 / M_PI;
      data_table_col(o, (size_t)i)[r] = x;
    }
  }
  (void)is_pos;
  HlError de;
  int rc = data_table_write(o, path, 1, &de);
  data_table_free(o);
  return rc ? ERR("%s", de.msg) : 0;
}

static char *suffixed(const char *out, const char *sfx) {
  size_t n = strlen(out);
  const char *dot = strrchr(out, '.');
  size_t base = dot && !strchr(dot, '/') ? (size_t)(dot - out) : n;
  char *s = hl_malloc(n + strlen(sfx) + 8);
  if (s) sprintf(s, "%.*s%s%s", (int)base, out, sfx, dot && base < n ? dot : ".sto");
  return s;
}

int cli_bodykin(int argc, char **argv) {
  const char *model = NULL, *qf = NULL, *uf = NULL, *af = NULL, *outp = NULL;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    int has = i + 1 < argc;
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) return fputs(usage, stdout), CLI_OK;
    else if ((!strcmp(a, "--coordinates") || !strcmp(a, "-c")) && has) qf = argv[++i];
    else if (!strcmp(a, "--speeds") && has) uf = argv[++i];
    else if (!strcmp(a, "--accelerations") && has) af = argv[++i];
    else if (!strcmp(a, "-o") && has) outp = argv[++i];
    else if (a[0] == '-') return fprintf(stderr, "hypoload bodykin: unknown or incomplete option '%s'\n%s", a, usage), CLI_USER_ERROR;
    else if (!model) model = a;
    else return fprintf(stderr, "hypoload bodykin: unexpected argument '%s'\n%s", a, usage), CLI_USER_ERROR;
  }
  if (!model || !qf || !outp) return fputs(usage, stderr), CLI_USER_ERROR;
  if (af && !uf) return ERR("--accelerations needs --speeds");
  OsimModel *m = NULL;
  ModelTree *tr = NULL;
  DataTable *tq = NULL, *tu = NULL, *ta = NULL;
  double *q = NULL, *u = NULL, *ud = NULL, *pos = NULL, *vel = NULL, *acc = NULL, *w = NULL;
  SxFunc *f = NULL;
  char *vp = NULL, *ap = NULL;
  HlError oe;
  HlError me;
  int rc = CLI_USER_ERROR;
  if (osim_read_file(model, &m, &oe)) { ERR("%s", oe.msg); goto done; }
  for (int i = 0; i < m->nwarnings; i++) fprintf(stderr, "%s\n", m->warnings[i]);
  if (model_tree_new(m, &tr, &me)) { ERR("%s: %s", model, me.msg); goto done; }
  if (load(qf, m, tr, 0, &tq, &q)) goto done;
  if (uf && load(uf, m, tr, tq->nrows, &tu, &u)) goto done;
  if (af && load(af, m, tr, tq->nrows, &ta, &ud)) goto done;
  if (!(f = model_bodykin_func_new(tr, &me))) { ERR("%s", me.msg); rc = CLI_INTERNAL_ERROR; goto done; }
  int n = m->ncoords, no = 6 * tr->nbodies;
  size_t nr = tq->nrows;
  pos = hl_calloc(nr * (size_t)no, sizeof *pos), vel = hl_calloc(nr * (size_t)no, sizeof *vel),
  acc = hl_calloc(nr * (size_t)no, sizeof *acc), w = hl_malloc(sx_func_work(f) * sizeof *w);
  double *zero = hl_calloc((size_t)n + 1, sizeof *zero);
  if (!pos || !vel || !acc || !w || !zero) { hl_free(zero); ERR("out of memory"); rc = CLI_INTERNAL_ERROR; goto done; }
  for (size_t r = 0; r < nr; r++) {
    double *qr = q + r * n, *ur = u ? u + r * n : zero, *ar = ud ? ud + r * n : zero;
    /* dependent coordinates from their couplers when the file lacks them */
    for (int c = 0; c < n; c++) {
      int cp = tr->coupled[c];
      if (cp < 0 || column(tq, m->coords[c].name, 0) >= 0) continue;
      const OsimCoupler *K = &m->couplers[cp];
      double f1, f2, v = osim_function_eval(K->fn, qr[K->independent], &f1, &f2);
      qr[c] = K->scale_factor * v;
      if (u) ur[c] = K->scale_factor * f1 * ur[K->independent];
      if (ud) ar[c] = K->scale_factor * (f2 * ur[K->independent] * ur[K->independent] + f1 * ar[K->independent]);
    }
    const double *in[3] = {qr, ur, ar};
    double *o[3] = {pos + r * no, vel + r * no, acc + r * no};
    sx_func_eval(f, in, o, w);
  }
  hl_free(zero);
  if (write_table(outp, "Positions", tr, tq, pos, 1, "m", "deg")) goto done;
  if (uf) {
    if (!(vp = suffixed(outp, "_vel")) || write_table(vp, "Velocities", tr, tq, vel, 0, "m/s", "deg/s")) goto done;
  }
  if (af) {
    if (!(ap = suffixed(outp, "_acc")) || write_table(ap, "Accelerations", tr, tq, acc, 0, "m/s^2", "deg/s^2")) goto done;
  }
  rc = CLI_OK;
done:
  hl_free(vp), hl_free(ap), hl_free(q), hl_free(u), hl_free(ud), hl_free(pos), hl_free(vel), hl_free(acc), hl_free(w);
  sx_func_free(f);
  data_table_free(tq), data_table_free(tu), data_table_free(ta);
  model_tree_free(tr);
  osim_free(m);
  return rc;
}
