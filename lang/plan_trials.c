/* plan_trials.c: the trials of a condition from motion_files(...) or motion_capture(...): the
 * pattern expanded over the directory (wildcards in the file name only), the grf pattern filled
 * from each match; motion_capture's trials are marker files with an optional IK setup. */
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hypoload/data.h"
#include "hypoload/fs.h"
#include "plan_impl.h"

static bool is_trials(const Value *v) {
  return v->kind == V_REC && v->u.r->tag && (!strcmp(v->u.r->tag, "motion_files") || !strcmp(v->u.r->tag, "motion_capture"));
}

static int cmp_str(const void *a, const void *b) { return strcmp(*(const char *const *)a, *(const char *const *)b); }

static void add_trials_from(Pb *b, Rec *mf, Span sp, int cond, size_t *cap) {
  HlPlan *p = b->p;
  Ev *ev = b->ev;
  const char *pattern = pb_field(mf, ev, "pattern", NULL)->u.str.s;
  Value *gv = pb_field(mf, ev, "grf", NULL);
  const char *grf = gv ? gv->u.str.s : NULL;
  Value *cv = pb_field(mf, ev, "crop", NULL);
  bool mocap = mf->tag && !strcmp(mf->tag, "motion_capture");
  Span iksp = sp;
  Value *ikv = mocap ? pb_field(mf, ev, "ik", &iksp) : NULL;
  const char *ik = NULL;
  if (ikv && !(ik = pb_path_rel(b, ikv->u.str.s))) {
    ev_oom(ev);
    return;
  }
  bool strict0 = ev->flags & LANG_STRICT;
  if (ik && strict0) {
    char why0[300];
    const char *w0 = fs_describe(ik, why0, sizeof why0);
    if (w0) pb_error(b, iksp, "IK setup '%s' %s", ik, w0);
  }
  HlCrop crop = {HL_CROP_NONE, 0, 0, NULL};
  if (cv) {
    crop.kind = HL_CROP_TOUCHDOWN_TO_TOUCHDOWN;
    crop.before = pb_field(cv->u.r, ev, "before", NULL)->num;
    crop.after = pb_field(cv->u.r, ev, "after", NULL)->num;
    crop.foot = pb_field(cv->u.r, ev, "foot", NULL)->u.str.s;
  }
  char *full = pb_path_rel(b, pattern);
  if (!full) {
    ev_oom(ev);
    return;
  }
  const char *slash = strrchr(full, '/');
  char dir[4096];
  const char *fpat = slash ? slash + 1 : full;
  snprintf(dir, sizeof dir, "%.*s", slash ? (int)(slash - full) : 1, slash ? full : ".");
  bool wild = strchr(full, '*') || strchr(full, '?');
  if (wild && (strchr(dir, '*') || strchr(dir, '?'))) {
    pb_error(b, sp, "motion_files: wildcards are allowed in the file name only, not in directories ('%s')", pattern);
    return;
  }
  const char **names = NULL;
  size_t nn = 0, ncap = 0;
  if (!wild) {
    const char **slot = PUSH(b, names, nn, ncap, const char *);
    if (!slot) return;
    *slot = fpat;
  } else {
    DIR *d = opendir(dir);
    if (d) {
      struct dirent *e;
      while ((e = readdir(d))) {
        if (e->d_name[0] == '.' || !data_wild_match(fpat, e->d_name, NULL, 0)) continue;
        if (grf) { /* do not count the grf files as motions when both patterns match */
          const char *gs = strrchr(grf, '/');
          const char *gp = gs ? gs + 1 : grf;
          if (strcmp(gp, fpat) && data_wild_match(gp, e->d_name, NULL, 0)) continue;
        }
        const char **slot = PUSH(b, names, nn, ncap, const char *);
        char *c = slot ? arena_strdup(ev->a, e->d_name) : NULL;
        if (!c) {
          closedir(d);
          ev_oom(ev);
          return;
        }
        *slot = c;
      }
      closedir(d);
    }
    if (nn > 1) qsort(names, nn, sizeof *names, cmp_str);
  }
  bool strict = ev->flags & LANG_STRICT;
  if (wild && nn == 0) {
    if (strict) {
      pb_error(b, sp, "no files match '%s'", full);
      return;
    }
    HlTrial *t = PUSH(b, p->trials, p->ntrials, *cap, HlTrial);
    if (!t) return;
    memset(t, 0, sizeof *t);
    const char *dot = strrchr(fpat, '.');
    t->name = dot ? arena_strndup(ev->a, fpat, (size_t)(dot - fpat)) : fpat;
    if (!t->name) t->name = fpat;
    t->motion = full;
    t->grf = grf ? pb_path_rel(b, grf) : NULL;
    t->crop = crop;
    t->condition = cond;
    t->matched = 0;
    t->loc = diag_hlloc(sp);
    t->markers = mocap;
    t->ik_setup = ik;
    t->ik_loc = diag_hlloc(iksp);
    return;
  }
  for (size_t i = 0; i < nn; i++) {
    size_t n = strlen(dir) + strlen(names[i]) + 2;
    char *path = arena_alloc(ev->a, n);
    if (!path) {
      ev_oom(ev);
      return;
    }
    if (slash) snprintf(path, n, "%s/%s", dir, names[i]);
    else snprintf(path, n, "%s", names[i]);
    HlTrial *t = PUSH(b, p->trials, p->ntrials, *cap, HlTrial);
    if (!t) return;
    memset(t, 0, sizeof *t);
    const char *dot = strrchr(names[i], '.');
    t->name = dot ? arena_strndup(ev->a, names[i], (size_t)(dot - names[i])) : names[i];
    t->motion = path;
    t->crop = crop;
    t->condition = cond;
    t->matched = pb_file_exists(path);
    t->loc = diag_hlloc(sp);
    t->markers = mocap;
    t->ik_setup = ik;
    t->ik_loc = diag_hlloc(iksp);
    char why[300];
    const char *what;
    if (strict && !t->matched && (what = fs_describe(path, why, sizeof why)))
      pb_error(b, sp, "motion file '%s' %s", path, what);
    if (grf) {
      /* what the motion pattern's wildcards matched fills the grf pattern's, in order */
      const char *gfull = pb_path_rel(b, grf);
      char cap[DATA_WILD_CAP];
      char *g = NULL;
      if (gfull && data_wild_match(fpat, names[i], cap, sizeof cap) && cap[0]) {
        size_t gl = strlen(gfull) + strlen(cap) + 1;
        g = arena_alloc(ev->a, gl);
        if (g) data_wild_fill(gfull, cap, g, gl);
      } else if (gfull) {
        g = (char *)gfull;
      }
      if (!g) {
        ev_oom(ev);
        return;
      }
      t->grf = g;
      if (strict && (what = fs_describe(g, why, sizeof why))) pb_error(b, sp, "ground reaction file '%s' %s", g, what);
    }
  }
}

void pb_add_trials(Pb *b, Value *v, Span sp, int cond, size_t *cap) {
  if (is_trials(v)) {
    add_trials_from(b, v->u.r, v->u.r->decl, cond, cap);
    return;
  }
  if (v->kind == V_LIST) {
    for (uint32_t i = 0; i < v->u.l->n; i++) {
      Value *x = &v->u.l->v[i];
      if (!is_trials(x)) {
        char d[96];
        pb_error(b, sp, "'trials' must be motion_files(...), motion_capture(...) or a list of them, but item %u is %s", i, v_describe(*x, d, sizeof d));
        return;
      }
      add_trials_from(b, x->u.r, x->u.r->decl, cond, cap);
    }
    return;
  }
  char d[96];
  pb_error(b, sp, "'trials' must be motion_files(...), motion_capture(...) or a list of them, found %s", v_describe(*v, d, sizeof d));
}
