/* bench_ik.c: inverse-kinematics speed (make bench-ik): the 39-coordinate Rajagopal 2016 model
 * with its 66 markers, a 10 s motion at 100 Hz synthesised by the model's own forward kinematics
 * (smooth coordinate curves within the ranges, 1 mm marker noise), solved frame after frame;
 * CPU time per frame with the tape VM and with generated C. Needs the oracle ($HYPOLOAD_ORACLE,
 * default ../shared/oracle). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hypoload/ik.h"
#include "hypoload/model.h"
#include "hypoload/osim.h"

static double cpu_ms(void) {
  struct timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

/* uniform in [-0.5, 0.5], deterministic */
static double noise(unsigned *s) {
  *s = *s * 1103515245u + 12345u;
  return ((*s >> 8) & 0xffff) / 65535.0 - 0.5;
}

int main(int argc, char **argv) {
  const char *dir = getenv("HYPOLOAD_ORACLE");
  char path[4096];
  snprintf(path, sizeof path, "%s/models/Rajagopal2016.osim", dir && *dir ? dir : "../shared/oracle");
  OsimModel *m = NULL;
  ModelTree *t = NULL;
  HlError err;
  if (osim_read_file(path, &m, &err)) {
    printf("bench-ik: skipped (%s)\n", err.msg);
    return 0;
  }
  if (model_tree_new(m, &t, &err)) return printf("%s\n", err.msg), 1;
  int n = m->ncoords, nm = m->nmarkers;
  const int nfr = argc > 1 ? atoi(argv[1]) : 1000;
  IkMarkerTask *mt = calloc((size_t)nm, sizeof *mt);
  int *body = calloc((size_t)nm, sizeof *body);
  double *loc = calloc(3 * (size_t)nm, sizeof *loc);
  for (int i = 0; i < nm; i++) {
    mt[i] = (IkMarkerTask){m->markers[i].name, 1};
    body[i] = m->markers[i].body;
    memcpy(loc + 3 * i, m->markers[i].location, sizeof(double[3]));
  }
  double t0 = cpu_ms();
  IkSolver *s = NULL;
  IkTasks tk = {nm, mt, 0, NULL, 0, 0, 0};
  if (ik_new(t, &tk, &s, &err)) return printf("%s\n", err.msg), 1;
  double t_build = cpu_ms() - t0;
  SxFunc *fk = model_station_func_new(t, nm, body, loc, &err);
  double *w = malloc(sx_func_work(fk) * sizeof *w);
  /* the motion: each free coordinate a sum of two sines inside its range */
  double *qt = calloc((size_t)nfr * n, sizeof *qt), *mk = calloc((size_t)nfr * 3 * nm, sizeof *mk);
  double *q0 = calloc((size_t)n, sizeof *q0);
  ik_default_pose(s, q0);
  unsigned seed = 12345;
  for (int f = 0; f < nfr; f++) {
    double tt = 0.01 * f, *q = qt + (size_t)f * n;
    for (int c = 0; c < n; c++) {
      const OsimCoordinate *C = &m->coords[c];
      double mid = q0[c], amp = 0;
      if (ik_is_free(s, c)) {
        double lo = isfinite(C->range[0]) ? C->range[0] : mid - 1, hi = isfinite(C->range[1]) ? C->range[1] : mid + 1;
        mid = 0.5 * (lo + hi), amp = 0.3 * (hi - lo);
        if (C->motion == OSIM_MOTION_TRANSLATIONAL) mid = q0[c], amp = 0.2;
        if (c < 3) amp = 0.2; /* pelvis rotations: moderate */
      }
      q[c] = mid + amp * (0.7 * sin(2 * M_PI * 0.9 * tt + c) + 0.3 * sin(2 * M_PI * 2.3 * tt + 2 * c));
    }
    for (int k = 0; k < m->ncouplers; k++) {
      const OsimCoupler *K = &m->couplers[k];
      q[K->dependent] = K->scale_factor * osim_function_eval(K->fn, q[K->independent], NULL, NULL);
    }
    const double *in[3] = {q, NULL, NULL};
    double *out[3] = {mk + (size_t)f * 3 * nm, NULL, NULL};
    sx_func_eval(fk, in, out, w);
    for (int j = 0; j < 3 * nm; j++) mk[(size_t)f * 3 * nm + j] += 0.001 * noise(&seed);
  }
  printf("bench-ik: Rajagopal2016, %d coordinates (%d free), %d markers, %d frames; problem built in %.0f ms CPU\n", n,
         ik_nfree(s), nm, nfr, t_build);
  double *q = calloc((size_t)n, sizeof *q);
  for (int pass = 0; pass < 2; pass++) {
    if (pass == 1) {
      /* generated C for the residual function (compiled once, cached) */
      int st = ik_compile(s, NULL, &err);
      if (st != 0) {
        printf("  generated C: not available (%s)\n", err.msg);
        break;
      }
    }
    double c0 = cpu_ms(), worst = 0, rms = 0;
    long iters = 0;
    int bad = 0, wc = 0;
    for (int f = 0; f < nfr; f++) {
      IkFrameInfo info;
      if (ik_solve_frame(s, mk + (size_t)f * 3 * nm, NULL, q, f == 0, &info, &err)) return printf("%s\n", err.msg), 1;
      iters += info.iterations;
      rms += info.rms;
      bad += info.status != 0;
      for (int c = 0; c < n; c++) {
        double d = fabs(q[c] - qt[(size_t)f * n + c]);
        if (m->coords[c].motion != OSIM_MOTION_TRANSLATIONAL) d *= 180 / M_PI;
        else d *= 1000;
        if (d > worst) worst = d, wc = c;
      }
    }
    double ms = cpu_ms() - c0;
    printf("  %-12s %.3f ms CPU per frame (%.2f s for %d frames), %.1f iterations per frame, mean marker RMS %.2f mm, "
           "largest coordinate error %.3f (deg or mm, %s), %d flagged frames\n",
           pass ? "generated C:" : "tape VM:", ms / nfr, ms / 1000, nfr, (double)iters / nfr, 1000 * rms / nfr, worst, m->coords[wc].name, bad);
  }
  free(q), free(qt), free(mk), free(q0), free(w), free(mt), free(body), free(loc);
  sx_func_free(fk);
  ik_free(s);
  model_tree_free(t);
  osim_free(m);
  return 0;
}
