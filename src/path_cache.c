/* path_cache.c: fitted surrogates saved to and loaded from a text file, keyed by a hash of the
 * model file's bytes and the fit settings, so a scaled model is fitted once. */
#include "hypoload/fs.h"
#include "hypoload/path.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "hypoload/arena.h"

#define CACHE_MAGIC "hypoload-surrogates 1"

static uint64_t fnv(uint64_t h, const void *p, size_t n) {
  const unsigned char *b = p;
  for (size_t i = 0; i < n; i++) h = (h ^ b[i]) * 0x100000001b3ull;
  return h;
}

int path_fit_key(const OsimModel *m, const PathFitSpec *sp, const double *q_default, uint64_t *key,
                 HlError *err) {
  uint64_t h = 0xcbf29ce484222325ull;
  FILE *f = fopen(m->file, "rb");
  if (!f) {
    return hl_error(err, HL_ERR_IO, "%s: cannot read the model to key its surrogates: %s", m->file,
                    strerror(errno));
  }
  unsigned char buf[65536];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, f)) > 0) h = fnv(h, buf, n);
  fclose(f);
  h = fnv(h, &sp->n_coords, sizeof sp->n_coords);
  h = fnv(h, sp->coords, sizeof *sp->coords * (size_t)sp->n_coords);
  h = fnv(h, sp->lo, sizeof *sp->lo * (size_t)sp->n_coords);
  h = fnv(h, sp->hi, sizeof *sp->hi * (size_t)sp->n_coords);
  for (int j = 0; j < sp->n_coords; j++) {
    unsigned char s = sp->stratified ? sp->stratified[j] : 0;
    h = fnv(h, &s, 1);
  }
  h = fnv(h, &sp->n_samples, sizeof sp->n_samples);
  h = fnv(h, &sp->seed, sizeof sp->seed);
  const PathPolyOptions *o = &sp->poly;
  h = fnv(h, &o->min_order, sizeof o->min_order);
  h = fnv(h, &o->max_order, sizeof o->max_order);
  h = fnv(h, &o->tol_length, sizeof o->tol_length);
  h = fnv(h, &o->tol_moment_arm, sizeof o->tol_moment_arm);
  h = fnv(h, &o->span_threshold, sizeof o->span_threshold);
  if (q_default) h = fnv(h, q_default, sizeof *q_default * (size_t)m->ncoords);
  *key = h;
  return 0;
}

int path_surrogates_save(const char *path, uint64_t key, const OsimModel *m, int n,
                         const PathSurrogate *s, HlError *err) {
  FsTmp t;
  if (fs_tmp_open(&t, path, NULL) != HL_OK)
    return hl_error(err, HL_ERR_IO, "%s: cannot write surrogates: %s", path, strerror(errno));
  FILE *f = t.f;
  fprintf(f, "%s key %016llx n %d\n", CACHE_MAGIC, (unsigned long long)key, n);
  for (int i = 0; i < n; i++) {
    const PathSurrogate *o = &s[i];
    fprintf(f, "%s %d", m->muscles[o->muscle].name, o->n_dof);
    if (o->n_dof == 0) { /* spans none of the candidates */
      fputc('\n', f);
      continue;
    }
    for (int u = 0; u < o->n_dof; u++) fprintf(f, " %s", m->coords[o->coord[u]].name);
    fprintf(f, " %d %d %d %.17g %.17g %.17g %.17g", o->fit.order, o->status, o->n_spanned_all,
            o->l_min, o->l_max, o->fit.rms_length, o->fit.max_length);
    for (int u = 0; u < o->n_dof; u++) fprintf(f, " %.17g %.17g", o->fit.rms_arm[u], o->fit.max_arm[u]);
    fprintf(f, " %d", o->fit.n_coef);
    for (int k = 0; k < o->fit.n_coef; k++) fprintf(f, " %.17g", o->fit.coef[k]);
    fputc('\n', f);
  }
  if (fs_tmp_commit(&t, false, NULL) != HL_OK) return hl_error(err, HL_ERR_IO, "%s: cannot write surrogates", path);
  return 0;
}

int path_surrogates_load(const char *path, uint64_t key, const OsimModel *m, int n,
                         PathSurrogate *s, HlError *err) {
  FILE *f = fopen(path, "r");
  if (!f) return PATH_CACHE_MISS; /* no cache yet */
  int status = HL_ERR_INTERNAL, line = 1;
  char name[512];
  unsigned long long k = 0;
  int count = 0;
  if (fscanf(f, "hypoload-surrogates 1 key %llx n %d", &k, &count) != 2) {
    status = hl_error(err, HL_ERR_SYNTAX,
                      "%s:%d: malformed surrogate cache (expected the header line)", path, line);
    goto done;
  }
  if (k != key || count != n) {
    status = PATH_CACHE_MISS; /* made for another model or settings: refit */
    goto done;
  }
  for (int i = 0; i < n; i++) {
    line++;
    PathSurrogate *o = &s[i];
    memset(o, 0, sizeof *o);
    if (fscanf(f, "%511s %d", name, &o->n_dof) != 2 || o->n_dof < 0 || o->n_dof > PATH_POLY_MAX_DOF) {
      status = hl_error(
          err, HL_ERR_SYNTAX,
          "%s:%d: malformed surrogate cache (expected a muscle name and 0 to 4 coordinates)", path,
          line);
      goto done;
    }
    if ((o->muscle = osim_find_muscle(m, name)) < 0) {
      status = hl_error(err, HL_ERR_SYNTAX,
                        "%s:%d: malformed surrogate cache (muscle not in the model)", path, line);
      goto done;
    }
    if (o->n_dof == 0) {
      o->status = PATH_SURROGATE_NONE;
      continue;
    }
    for (int u = 0; u < o->n_dof; u++) {
      if (fscanf(f, "%511s", name) != 1 || (o->coord[u] = osim_find_coord(m, name)) < 0) {
        status =
            hl_error(err, HL_ERR_SYNTAX,
                     "%s:%d: malformed surrogate cache (coordinate not in the model)", path, line);
        goto done;
      }
    }
    PathPolyFit *fit = &o->fit;
    if (fscanf(f, "%d %d %d %lf %lf %lf %lf", &fit->order, &o->status, &o->n_spanned_all,
               &o->l_min, &o->l_max, &fit->rms_length, &fit->max_length) != 7) {
      status = hl_error(err, HL_ERR_SYNTAX,
                        "%s:%d: malformed surrogate cache (expected order, status and errors)",
                        path, line);
      goto done;
    }
    for (int u = 0; u < o->n_dof; u++)
      if (fscanf(f, "%lf %lf", &fit->rms_arm[u], &fit->max_arm[u]) != 2) {
        status =
            hl_error(err, HL_ERR_SYNTAX,
                     "%s:%d: malformed surrogate cache (expected moment-arm errors)", path, line);
        goto done;
      }
    fit->n_dof = o->n_dof;
    int nc = path_poly_n_coef(o->n_dof, fit->order);
    if (fscanf(f, "%d", &fit->n_coef) != 1 || nc == 0 || fit->n_coef != nc) {
      status =
          hl_error(err, HL_ERR_SYNTAX,
                   "%s:%d: malformed surrogate cache (coefficient count does not match the order)",
                   path, line);
      goto done;
    }
    for (int c = 0; c < nc; c++)
      if (fscanf(f, "%lf", &fit->coef[c]) != 1 || !isfinite(fit->coef[c])) {
        status =
            hl_error(err, HL_ERR_SYNTAX,
                     "%s:%d: malformed surrogate cache (expected finite coefficients)", path, line);
        goto done;
      }
    fit->accepted = o->status == 0;
  }
  status = 0;
done:
  fclose(f);
  return status;
}
