/* trials_ik.c: a motion_capture trial's markers turned into coordinates by inverse kinematics
 * with its subject's model (see trials.h, "Marker trials"). */
#include "trials_impl.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hypoload/fs.h"
#include "hypoload/ik.h"
#include "hypoload/model.h"
#include "hypoload/osim.h"
#include "hypoload/osim_ik_setup.h"

/* err = the trial's error at loc, sub's text (with its file:line when it has one) as message. */
static int sub_error(HlError *err, const HlError *sub, const HlTrial *t, const char *cond, const HlLoc *loc,
                     const char *what) {
  if (sub->file[0] && sub->line)
    return trials_error(err, sub->code, t, cond, loc, "%s: %s:%d: %s", what, sub->file, sub->line, sub->msg);
  return trials_error(err, sub->code, t, cond, loc, "%s: %s", what, sub->msg);
}

/* Every model marker with x/y/z columns in the table, weight 1. */
const char *trials_model_file(const HlPlan *p, int subject) {
  if (subject < 0 && p->nsubjects) subject = 0;
  if (subject < 0 || (size_t)subject >= p->nsubjects) return NULL;
  int mi = p->subjects[subject].model;
  return mi >= 0 && (size_t)mi < p->nmodels ? p->models[mi].resolved : NULL;
}

int trials_ik_write_summary(const TrialsIk *ik, const char *dir, HlError *err) {
  char f[4200];
  snprintf(f, sizeof f, "%s/%s", dir, TRIALS_IK_SUMMARY);
  FILE *o = fopen(f, "w");
  if (!o) return hl_error(err, HL_ERR_IO, "%s: cannot write", f);
  fprintf(o, "nframes %zu\nnundetermined %zu\nnunconverged %zu\nnmarkers %d\nrms %.17g\nmax %.17g\nmax_time %.17g\nmax_marker %s\n",
          ik->nframes, ik->nundetermined, ik->nunconverged, ik->nmarkers, ik->rms, ik->max, ik->max_time, ik->max_marker);
  return fclose(o) == 0 ? HL_OK : hl_error(err, HL_ERR_IO, "%s: cannot write", f);
}

/* from/name copied to to/name. */
static int copy_into(const char *from, const char *to, const char *name, HlError *err) {
  char a[4200], b[4200];
  snprintf(a, sizeof a, "%s/%s", from, name);
  snprintf(b, sizeof b, "%s/%s", to, name);
  char *d = NULL;
  size_t n = 0;
  int st = fs_read_file(a, &(FsReadOpts){(size_t)1 << 30, false}, &d, &n, err);
  if (st != HL_OK) return st;
  FILE *o = fopen(b, "wb");
  st = o && fwrite(d, 1, n, o) == n ? HL_OK : HL_ERR_IO;
  if (o && fclose(o) != 0) st = HL_ERR_IO;
  hl_free(d);
  return st == HL_OK ? st : hl_error(err, st, "%s: cannot write", b);
}

/* The IK of a stage folder (trials_ik_write_summary's figures and the files) instead of solving. */
static int ik_from_stage(const char *stage, const char *dir, Arena *a, TrialsIk *out, HlError *err) {
  char f[4200], *text = NULL;
  size_t n = 0;
  snprintf(f, sizeof f, "%s/%s", stage, TRIALS_IK_SUMMARY);
  int st = fs_read_file(f, &(FsReadOpts){1 << 16, false}, &text, &n, err);
  if (st != HL_OK) return st;
  char marker[1024] = "";
  const char *mm = strstr(text, "\nmax_marker ");
  int k = sscanf(text, "nframes %zu\nnundetermined %zu\nnunconverged %zu\nnmarkers %d\nrms %lg\nmax %lg\nmax_time %lg\n",
                 &out->nframes, &out->nundetermined, &out->nunconverged, &out->nmarkers, &out->rms, &out->max,
                 &out->max_time);
  if (mm) sscanf(mm + 12, "%1023[^\n]", marker);
  hl_free(text);
  if (k != 7 || !mm) return hl_error(err, HL_ERR_INPUT, "%s: not an IK summary", f);
  if (strcmp(stage, dir) && ((st = copy_into(stage, dir, TRIALS_IK_MOT, err)) || (st = copy_into(stage, dir, TRIALS_IK_ERRORS, err))))
    return st;
  snprintf(f, sizeof f, "%s/%s", dir, TRIALS_IK_MOT);
  out->mot = arena_strdup(a, f);
  snprintf(f, sizeof f, "%s/%s", dir, TRIALS_IK_ERRORS);
  out->errors = arena_strdup(a, f);
  out->max_marker = arena_strdup(a, marker);
  if (!out->mot || !out->errors || !out->max_marker) return hl_error(err, HL_ERR_NOMEM, "out of memory");
  out->solved = 1;
  return HL_OK;
}

int trials_ik(const HlPlan *p, size_t i, int subject, const char *dir, Arena *a, TrialsIk *out, HlError *err) {
  const HlTrial *t = &p->trials[i];
  const char *cond = t->condition >= 0 && (size_t)t->condition < p->nconditions ? p->conditions[t->condition].name : NULL;
  memset(out, 0, sizeof *out);
  out->max_marker = "";
  const char *stage = p->ik_stages && subject >= 0 ? p->ik_stages[(size_t)subject * p->ntrials + i] : NULL;
  if (stage) {
    HlError e = {0};
    int st = ik_from_stage(stage, dir, a, out, &e);
    if (st != HL_OK) {
      memset(out, 0, sizeof *out);
      out->max_marker = "";
      return sub_error(err, &e, t, cond, NULL, "inverse kinematics (the run's stage)");
    }
    return HL_OK;
  }
  const char *model = trials_model_file(p, subject);
  if (!model)
    return trials_error(err, HL_ERR_INPUT, t, cond, NULL,
                        "motion_capture needs the subject's model for inverse kinematics (give it `model = ...`)");
  OsimIkSetup *su = NULL;
  OsimModel *m = NULL;
  ModelTree *tr = NULL;
  DataTable *trc = NULL;
  IkSolver *s = NULL;
  IkResult *r = NULL;
  HlError e = {0};
  int st;
  Arena ta;
  arena_init(&ta);
  if (t->ik_setup && (st = osim_ik_setup_read_file(t->ik_setup, &su, &e))) {
    st = sub_error(err, &e, t, cond, &t->ik_loc, "IK setup");
    goto done;
  }
  if ((st = osim_read_file(model, &m, &e)) || (st = model_tree_new(m, &tr, &e))) {
    st = sub_error(err, &e, t, cond, NULL, model);
    goto done;
  }
  if ((st = data_table_read(t->motion, &(DataReadOptions){DATA_FMT_TRC, 0}, &trc, &e))) {
    st = sub_error(err, &e, t, cond, NULL, "marker file");
    goto done;
  }
  IkTasks tk = {0};
  double t0 = 1, t1 = 0; /* every frame */
  if (su) {
    const char **skipped;
    int nskipped;
    if ((st = ik_tasks_from_osim(m, su->file, su->tasks, su->ntasks, &ta, &tk, &skipped, &nskipped, &e))) {
      st = sub_error(err, &e, t, cond, &t->ik_loc, "IK setup");
      goto done;
    }
    for (int k = 0; k < tk.ncoords; k++)
      if (tk.coords[k].kind == IK_VALUE_FROM_FILE) {
        st = trials_error(err, HL_ERR_INPUT, t, cond, &t->ik_loc,
                          "IK setup '%s': coordinate task '%s' takes its value from a file, which a study does "
                          "not give (use default_value or manual_value)", t->ik_setup, tk.coords[k].name);
        goto done;
      }
    if (!isnan(su->time_range[0])) t0 = su->time_range[0], t1 = su->time_range[1];
  } else if ((st = ik_tasks_every_marker(m, trc, &ta, &tk))) {
    st = trials_error(err, st, t, cond, NULL, "out of memory");
    goto done;
  }
  if (tk.nmarkers == 0) {
    st = trials_error(err, HL_ERR_INPUT, t, cond, su ? &t->ik_loc : NULL, "no marker of the model '%s' is in '%s'%s",
                      model, t->motion, su ? " among the IK setup's tasks" : "");
    goto done;
  }
  if ((st = ik_new(tr, &tk, &s, &e)) || (st = ik_solve_table(s, trc, NULL, t0, t1, &r, &e))) {
    char what[4200];
    snprintf(what, sizeof what, "inverse kinematics of '%s'", t->motion);
    st = sub_error(err, &e, t, cond, su ? &t->ik_loc : NULL, what);
    goto done;
  }
  char mot[4096], ers[4096];
  snprintf(mot, sizeof mot, "%s/%s", dir, TRIALS_IK_MOT);
  snprintf(ers, sizeof ers, "%s/%s", dir, TRIALS_IK_ERRORS);
  if ((st = ik_write_mot(s, r, mot, &e)) || (st = ik_write_errors(s, r, ers, &e))) {
    st = sub_error(err, &e, t, cond, NULL, "inverse kinematics");
    goto done;
  }
  /* the trial's marker errors: RMS over every marker of every frame, the largest and where */
  double sq = 0;
  size_t nm = 0;
  out->max = 0;
  for (size_t k = 0; k < r->nframes; k++) {
    const IkFrameInfo *fi = &r->info[k];
    sq += fi->sq_error;
    nm += (size_t)fi->nmarkers;
    if (fi->max_marker >= 0 && fi->max > out->max) {
      out->max = fi->max;
      out->max_time = r->time[k];
      out->max_marker = arena_strdup(a, ik_marker_name(s, fi->max_marker));
    }
  }
  out->solved = 1;
  out->nframes = r->nframes;
  out->nundetermined = r->nundetermined;
  out->nunconverged = r->nunconverged;
  out->nmarkers = tk.nmarkers;
  out->rms = nm ? sqrt(sq / (double)nm) : NAN;
  out->mot = arena_strdup(a, mot);
  out->errors = arena_strdup(a, ers);
  if (!out->mot || !out->errors || !out->max_marker) {
    st = trials_error(err, HL_ERR_NOMEM, t, cond, NULL, "out of memory");
    goto done;
  }
  st = HL_OK;
done:
  ik_result_free(r);
  ik_free(s);
  data_table_free(trc);
  model_tree_free(tr);
  osim_free(m);
  osim_ik_setup_free(su);
  arena_free(&ta);
  return st;
}
