/* run_stage.c: the stages a study's jobs share, made once per run before the jobs: each scaled
 * subject's model, cached under DIR/stages/ by the hash of everything that makes it (RUNNER.md). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "hypoload/fs.h"
#include "hypoload/term.h"
#include "hypoload/results.h"
#include "hypoload/trials.h"
#include "hypoload/version.h"
#include "run.h"
#include "run_impl.h"

/* bump when what a scaling stage computes or writes changes */
#define RUN_SCALE_STAGE_VERSION "1"
#define RUN_SCALE_FIGURES "scale_figures.txt"

static void put_file_hash(RunBuf *b, const char *what, const char *path, int *bad, HlError *err) {
  char hex[65] = "-";
  if (path && !*bad && run_sha256_file(path, hex, err) != HL_OK) *bad = 1;
  runbuf_printf(b, "%s %s %s\n", what, path ? path : "-", hex);
}

/* The stage's key: the generic model, the static trial, the setup (and the files it names that
 * the study does not replace), the marker set, the subject's name and mass, the scaling as
 * written. */
static int scale_hash(const HlPlan *p, int si, char hash[65], HlError *err) {
  const HlSubject *s = &p->subjects[si];
  const HlModel *m = &p->models[s->model];
  const HlScaling *sc = m->scaling;
  RunBuf b = {0};
  int bad = 0;
  runbuf_printf(&b, "hypoload-scale-stage-%s %s\nsubject %s %.17g\n", RUN_SCALE_STAGE_VERSION, HYPOLOAD_VERSION, s->name,
                s->mass);
  put_file_hash(&b, "model", m->resolved, &bad, err);
  put_file_hash(&b, "static", sc->static_trial, &bad, err);
  put_file_hash(&b, "setup", sc->setup, &bad, err);
  put_file_hash(&b, "markers", sc->marker_set, &bad, err);
  if (sc->setup && !bad) {
    OsimScaleSetup *su = NULL;
    if (osim_scale_setup_read(sc->setup, &su, err) != HL_OK) bad = 1;
    else {
      if (!sc->marker_set) put_file_hash(&b, "setup.markers", su->marker_set_file, &bad, err);
      if (!sc->static_trial) {
        put_file_hash(&b, "setup.static", su->marker_file, &bad, err);
        put_file_hash(&b, "setup.placer_static", su->placer_marker_file, &bad, err);
      }
      osim_scale_setup_free(su);
    }
  }
  for (size_t i = 0; i < sc->nmeasurements; i++) {
    const HlMeasurement *ms = &sc->measurements[i];
    runbuf_printf(&b, "measure %s %d%d%d", ms->name, ms->axis[0], ms->axis[1], ms->axis[2]);
    for (size_t k = 0; k < 2 * ms->npairs; k++) runbuf_printf(&b, " %s", ms->markers[k]);
    runbuf_puts(&b, " |");
    for (size_t k = 0; k < ms->nbodies; k++) runbuf_printf(&b, " %s", ms->bodies[k]);
    runbuf_puts(&b, "\n");
  }
  for (size_t i = 0; i < sc->nfactors; i++)
    runbuf_printf(&b, "factor %s %.17g %.17g %.17g\n", sc->factors[i].body, sc->factors[i].s[0], sc->factors[i].s[1],
                  sc->factors[i].s[2]);
  runbuf_printf(&b, "time %.17g %.17g\nplace %d\n", sc->time[0], sc->time[1], sc->place_markers);
  int st = bad ? (err ? err->code : HL_ERR_IO) : b.oom ? hl_error(err, HL_ERR_NOMEM, "out of memory") : HL_OK;
  if (st == HL_OK) run_sha256_hex(b.s, b.n, hash);
  runbuf_free(&b);
  return st;
}

void run_scale_summary(const HlPlan *p, int si, const ScaleSubject *sub, RunBuf *b) {
  const HlSubject *s = &p->subjects[si];
  const ScaleResult *r = sub->res;
  const HlLoc *at = &p->models[s->model].scaling->loc;
  runbuf_printf(b, "subject %s (%s:%d:%d): %s scaled to %.4g kg (model mass %.4f -> %.4f kg)\n", s->name,
                at->file ? at->file : "", at->line, at->col, p->models[s->model].resolved, s->mass, r->mass_before,
                r->mass_after);
  for (int i = 0; i < r->nmeasured; i++)
    runbuf_printf(b, "  measurement %-12s factor %.6f  (%d pair%s, %d frames)\n", r->measured[i].name, r->measured[i].factor,
                  r->measured[i].npairs, r->measured[i].npairs == 1 ? "" : "s", r->measured[i].nframes);
  for (int k = 1; k < sub->model->nbodies; k++)
    runbuf_printf(b, "  %-16s %.6f %.6f %.6f\n", sub->model->bodies[k].name, r->s[3 * k], r->s[3 * k + 1], r->s[3 * k + 2]);
  if (sub->placed) {
    const ScalePlacement *pl = &sub->placement;
    runbuf_printf(b, "  static pose (%d markers): marker error RMS %.2f mm, max %.2f mm (%s); %d markers placed, largest move %.2f mm (%s)\n",
                  pl->info.nmarkers, 1e3 * pl->info.rms, 1e3 * pl->info.max, pl->max_marker ? pl->max_marker : "-",
                  pl->nmoved, 1e3 * pl->max_move, pl->max_move_marker ? pl->max_move_marker : "-");
  } else {
    runbuf_puts(b, "  markers not placed (no static pose)\n");
  }
  for (int i = 0; i < r->nwarnings; i++) runbuf_printf(b, "  warning: %s\n", r->warnings[i]);
}

static int copy_file(const char *from, const char *to) {
  char *d = NULL;
  size_t n = 0;
  HlError e;
  if (fs_read_file(from, &(FsReadOpts){FS_MAX_MODEL_BYTES, false}, &d, &n, &e) != HL_OK) return -1;
  int rc = run_write_atomic(to, d, n);
  hl_free(d);
  return rc;
}

/* The subject's name as one folder name. */
static void folder_name(const char *name, char *out, size_t cap) {
  size_t k = 0;
  for (const char *c = name; *c && k + 1 < cap; c++) out[k++] = *c == '/' || (c == name && *c == '.') ? '_' : *c;
  out[k] = '\0';
}

/* Makes (or finds) subject si's stage in DIR/stages/scale-<hash>/. */
static int scale_stage(const HlPlan *p, int si, const char *dir, char *stage, size_t cap, int *cached, HlError *err) {
  char hash[65], stages[4200], tmp[4400];
  int st = scale_hash(p, si, hash, err);
  if (st != HL_OK) return st;
  snprintf(stages, sizeof stages, "%s/stages", dir);
  snprintf(stage, cap, "%s/scale-%s", stages, hash);
  char model[4600];
  snprintf(model, sizeof model, "%s/" TRIALS_SCALE_MODEL, stage);
  struct stat sb;
  *cached = stat(model, &sb) == 0 && S_ISREG(sb.st_mode);
  if (*cached) return HL_OK;
  if ((st = fs_mkdir_p(stages, 0777, err)) != HL_OK) return st;
  snprintf(tmp, sizeof tmp, "%s/.tmp-scale-%s-%ld", stages, hash, (long)getpid());
  run_rm_flat_dir(tmp);
  if (mkdir(tmp, 0777) != 0) return hl_error(err, HL_ERR_IO, "%s: cannot make the folder: %s", tmp, strerror(errno));
  ScaleSubject *sub = NULL;
  st = trials_scale(p, si, tmp, &sub, err);
  if (st == HL_OK) {
    RunBuf b = {0};
    run_scale_summary(p, si, sub, &b);
    char f[4600];
    snprintf(f, sizeof f, "%s/scaling.txt", tmp);
    if (b.oom || run_write_atomic(f, b.s, b.n) != 0) st = hl_error(err, HL_ERR_IO, "%s: cannot write", f);
    runbuf_free(&b);
    /* the figures the results and the report show (run_stage_scaling_read) */
    RunBuf k = {0};
    const ScalePlacement *pl = &sub->placement;
    runbuf_printf(&k, "model %s\nmass_before %.17g\nmass_after %.17g\nplaced %d\nmarkers %d\nrms %.17g\nmax %.17g\nmax_marker %s\n",
                  p->models[p->subjects[si].model].resolved, sub->res->mass_before, sub->res->mass_after, sub->placed,
                  sub->placed ? pl->info.nmarkers : 0, sub->placed ? pl->info.rms : NAN, sub->placed ? pl->info.max : NAN,
                  sub->placed && pl->max_marker ? pl->max_marker : "-");
    for (int bi = 1; bi < sub->model->nbodies; bi++) {
      const double *x = &sub->res->s[3 * bi];
      if (x[0] != 1 || x[1] != 1 || x[2] != 1)
        runbuf_printf(&k, "body %s %.17g %.17g %.17g\n", sub->model->bodies[bi].name, x[0], x[1], x[2]);
    }
    snprintf(f, sizeof f, "%s/" RUN_SCALE_FIGURES, tmp);
    if (st == HL_OK && (k.oom || run_write_atomic(f, k.s, k.n) != 0)) st = hl_error(err, HL_ERR_IO, "%s: cannot write", f);
    runbuf_free(&k);
  }
  scale_subject_free(sub);
  if (st == HL_OK && run_fsync_dir(tmp) != 0) st = hl_error(err, HL_ERR_IO, "%s: cannot sync", tmp);
  if (st == HL_OK && rename(tmp, stage) != 0) {
    if (errno != EEXIST && errno != ENOTEMPTY) st = hl_error(err, HL_ERR_IO, "%s: cannot rename to %s: %s", tmp, stage, strerror(errno));
  }
  run_rm_flat_dir(tmp); /* left only when another run put the same stage first */
  if (st == HL_OK) run_fsync_dir(stages);
  return st;
}

int run_stage_scaling_read(const char *model, const char *subject, Results *r, HlError *err) {
  char f[4400], *text = NULL;
  size_t n = 0;
  const char *slash = strrchr(model, '/');
  snprintf(f, sizeof f, "%.*s/" RUN_SCALE_FIGURES, slash ? (int)(slash - model) : 1, slash ? model : ".");
  int st = fs_read_file(f, &(FsReadOpts){1 << 20, false}, &text, &n, err);
  if (st != HL_OK) return st;
  size_t nb = 0;
  for (const char *c = text; (c = strstr(c, "\nbody ")); c++) nb++;
  ResultsScaling *x = results_scaling_add(r, subject, nb);
  char name[1024], path[4096];
  int placed = 0, k = 0;
  if (x) k = sscanf(text, "model %4095[^\n]\nmass_before %lg\nmass_after %lg\nplaced %d\nmarkers %ld\nrms %lg\nmax %lg\nmax_marker %1023[^\n]",
                    path, &x->mass_before, &x->mass_after, &placed, &x->markers, &x->rms, &x->max, name);
  if (x && k == 8) {
    x->placed = placed;
    x->model = results_strdup(r, path);
    x->max_marker = results_strdup(r, name);
    const char *c = text;
    for (size_t b = 0; b < nb && x->model && x->max_marker; b++) {
      c = strstr(c, "\nbody ") + 1;
      double *v = &x->factors[3 * b];
      if (sscanf(c, "body %1023s %lg %lg %lg", name, &v[0], &v[1], &v[2]) != 4 || !(x->bodies[b] = results_strdup(r, name)))
        k = 0;
    }
  }
  hl_free(text);
  if (!x) return hl_error(err, HL_ERR_NOMEM, "out of memory");
  if (k != 8) return hl_error(err, HL_ERR_INPUT, "%s: not a scaling summary of this hypoload", f);
  return HL_OK;
}

int run_stage_scale(HlPlan *p, const char *dir, Arena *a, FILE *log, HlError *err) {
  HlModel *models = NULL;
  for (size_t si = 0; si < p->nsubjects; si++) {
    const HlSubject *s = &p->subjects[si];
    if (s->model < 0 || !p->models[s->model].scaling) continue;
    if (!models) { /* the study's models stay as written: the plan gets its own copy */
      models = arena_alloc(a, sizeof *models * p->nmodels);
      if (!models) return hl_error(err, HL_ERR_NOMEM, "out of memory");
      memcpy(models, p->models, sizeof *models * p->nmodels);
    }
    char stage[4400];
    int cached = 0;
    int st = scale_stage(p, (int)si, dir, stage, sizeof stage, &cached, err);
    if (st != HL_OK) return st;
    /* the subject's copy of the outputs: DIR/scaled/<subject>/ */
    char sub[4600], from[4800], to[4800], name[256];
    folder_name(s->name, name, sizeof name);
    snprintf(sub, sizeof sub, "%s/scaled/%s", dir, name);
    if ((st = fs_mkdir_p(sub, 0777, err)) != HL_OK) return st;
    static const char *const files[] = {TRIALS_SCALE_MODEL, TRIALS_SCALE_FACTORS, TRIALS_SCALE_POSE, "scaling.txt"};
    for (size_t k = 0; k < sizeof files / sizeof *files; k++) {
      snprintf(from, sizeof from, "%s/%s", stage, files[k]);
      snprintf(to, sizeof to, "%s/%s", sub, files[k]);
      struct stat sb;
      if (stat(from, &sb) == 0 && copy_file(from, to) != 0) return hl_error(err, HL_ERR_IO, "%s: cannot write", to);
    }
    snprintf(from, sizeof from, "%s/" TRIALS_SCALE_MODEL, stage);
    char *path = arena_strdup(a, from);
    if (!path) return hl_error(err, HL_ERR_NOMEM, "out of memory");
    models[s->model].resolved = path;
    if (log) {
      snprintf(from, sizeof from, "%s/scaling.txt", stage);
      char *text = NULL;
      size_t n = 0;
      HlError e;
      TermNames tn = {0};
      fprintf(log, "scaling %s%s (%s)\n", s->name, cached ? ": cached" : "", term_name(&tn, sub));
      if (fs_read_file(from, &(FsReadOpts){1 << 20, false}, &text, &n, &e) == HL_OK) term_fputs(text, log);
      hl_free(text);
    }
  }
  if (models) p->models = models;
  return HL_OK;
}

/* ---- the IK of each marker trial, once per subject ------------------------------------------ */
#define RUN_IK_STAGE_VERSION "1"

static int ik_hash(const HlPlan *p, const HlJob *j, char hash[65], HlError *err) {
  const HlTrial *t = &p->trials[j->trial];
  const char *model = trials_model_file(p, j->subject);
  RunBuf b = {0};
  int bad = 0;
  runbuf_printf(&b, "hypoload-ik-stage-%s %s\n", RUN_IK_STAGE_VERSION, HYPOLOAD_VERSION);
  put_file_hash(&b, "model", model, &bad, err);
  put_file_hash(&b, "markers", t->motion, &bad, err);
  put_file_hash(&b, "setup", t->ik_setup, &bad, err);
  int st = bad ? (err ? err->code : HL_ERR_IO) : b.oom ? hl_error(err, HL_ERR_NOMEM, "out of memory") : HL_OK;
  if (st == HL_OK) run_sha256_hex(b.s, b.n, hash);
  runbuf_free(&b);
  return st;
}

int run_stage_ik(HlPlan *p, const char *dir, const char *const *only, size_t nonly, Arena *a, FILE *log, HlError *err) {
  const char **stages = NULL;
  for (size_t k = 0; k < p->njobs; k++) {
    const HlJob *j = &p->jobs[k];
    const HlTrial *t = &p->trials[j->trial];
    if (!t->markers || !t->matched || j->subject < 0 || !trials_model_file(p, j->subject)) continue;
    if (run_job_matches(p, j, only, nonly, NULL) != 1) continue;
    if (!stages && !(stages = arena_calloc(a, p->nsubjects * p->ntrials, sizeof *stages)))
      return hl_error(err, HL_ERR_NOMEM, "out of memory");
    size_t at = (size_t)j->subject * p->ntrials + (size_t)j->trial;
    if (stages[at]) continue; /* the trial's other guesses */
    char hash[65], st_dir[4400], tmp[4400], f[4600];
    HlError e = {0};
    if (ik_hash(p, j, hash, &e) != HL_OK) continue; /* the job reports an unreadable input */
    snprintf(st_dir, sizeof st_dir, "%s/stages/ik-%s", dir, hash);
    snprintf(f, sizeof f, "%s/" TRIALS_IK_SUMMARY, st_dir);
    struct stat sb;
    int cached = stat(f, &sb) == 0 && S_ISREG(sb.st_mode), st = HL_OK;
    TrialsIk ik = {0};
    if (!cached) {
      snprintf(tmp, sizeof tmp, "%s/stages", dir);
      if ((st = fs_mkdir_p(tmp, 0777, err)) != HL_OK) return st;
      snprintf(tmp, sizeof tmp, "%s/stages/.tmp-ik-%s-%ld", dir, hash, (long)getpid());
      run_rm_flat_dir(tmp);
      if (mkdir(tmp, 0777) != 0) return hl_error(err, HL_ERR_IO, "%s: cannot make the folder: %s", tmp, strerror(errno));
      /* a trial whose IK fails gets no stage: its jobs solve it and report the error, as before */
      st = trials_ik(p, (size_t)j->trial, j->subject, tmp, a, &ik, &e);
      if (st == HL_OK) st = trials_ik_write_summary(&ik, tmp, &e);
      if (st == HL_OK && run_fsync_dir(tmp) == 0 && rename(tmp, st_dir) != 0 && errno != EEXIST && errno != ENOTEMPTY)
        st = HL_ERR_IO;
      run_rm_flat_dir(tmp);
      if (st != HL_OK) continue;
    }
    if (!(stages[at] = arena_strdup(a, st_dir))) return hl_error(err, HL_ERR_NOMEM, "out of memory");
    if (log) {
      TermNames tn = {0};
      if (cached) fprintf(log, "inverse kinematics %s %s: cached\n", p->subjects[j->subject].name, term_name(&tn, t->name));
      else
        fprintf(log, "inverse kinematics %s %s: %zu frames, %d markers, marker error RMS %.2f mm, max %.2f mm (%s at %.3f s)\n",
                p->subjects[j->subject].name, term_name(&tn, t->name), ik.nframes, ik.nmarkers, 1e3 * ik.rms, 1e3 * ik.max,
                term_name(&tn, ik.max_marker), ik.max_time);
    }
  }
  if (stages) p->ik_stages = stages;
  return HL_OK;
}
