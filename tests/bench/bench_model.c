/* bench_model.c: timings of the .osim reader and of the model's expression graphs
 * (make bench-model). Reads every oracle model, a synthetic 3 MB model (the largest oracle
 * model with its ForceSet repeated under new names), builds the inverse-dynamics function of
 * the 39-coordinate Rajagopal model and evaluates it with the tape VM and generated C. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hypoload/model.h"
#include "hypoload/osim.h"

#define O "../shared/oracle/"

/* CPU time of this thread: on a shared, loaded machine it is steadier than wall time */
static double now_ms(void) {
  struct timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

static double wall_ms(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

static char *slurp(const char *path, size_t *n) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  long len = ftell(f);
  fseek(f, 0, SEEK_SET);
  char *b = malloc((size_t)len + 1);
  *n = fread(b, 1, (size_t)len, f);
  fclose(f);
  return b;
}

/* best of reps */
static double time_read(const char *buf, size_t n, const char *name, int reps, OsimModel **keep) {
  double best = 1e30;
  for (int r = 0; r < reps; r++) {
    OsimModel *m;
    HlError err;
    double t0 = now_ms();
    if (osim_read_memory(buf, n, name, &m, &err)) {
      fprintf(stderr, "%s\n", err.msg);
      exit(1);
    }
    double dt = now_ms() - t0;
    if (dt < best) best = dt;
    if (keep && r == reps - 1) *keep = m;
    else osim_free(m);
  }
  return best;
}

int main(void) {
  const char *models[] = {
    O "01_gait10dof18musc_walk/model/subject01_v40000.osim",
    O "03_joint_reaction_gait2392/model/subject01_simbody_adjusted_StaticOp.osim",
    O "04_rajagopal2015_run_muscle_geometry/model/subject01_RRA_Adjusted.osim",
    O "models/Rajagopal2016.osim",
    O "models/RajagopalLaiUhlrich2023.osim"};
  printf("| model | bytes | read (ms CPU, best of 5) | coordinates | muscles |\n|---|---:|---:|---:|---:|\n");
  for (size_t i = 0; i < sizeof models / sizeof *models; i++) {
    size_t n;
    char *b = slurp(models[i], &n);
    OsimModel *m = NULL;
    double ms = time_read(b, n, models[i], 5, &m);
    printf("| %s | %zu | %.1f | %d | %d |\n", strrchr(models[i], '/') + 1, n, ms, m->ncoords, m->nmuscles);
    osim_free(m);
    free(b);
  }
  /* synthetic 3 MB model: repeat the muscles of the ForceSet with renamed copies */
  {
    size_t n;
    char *b = slurp(O "models/RajagopalLaiUhlrich2023.osim", &n);
    char *fs = strstr(b, "<ForceSet"), *o = strstr(fs, "<objects>") + 9, *fe = strstr(fs, "</ForceSet>"), *e = o;
    for (char *x = o; (x = strstr(x, "</objects>")) && x < fe; x++) e = x; /* the ForceSet's own */
    size_t mid = (size_t)(e - o), cap = n + 5 * mid + 1000;
    char *big = malloc(cap), *w = big;
    memcpy(w, b, (size_t)(e - b)), w += e - b;
    for (int k = 1; k <= 4; k++) { /* copies: rename name="x" to name="x_cK" inside the objects */
      for (const char *p = o; p < e;) {
        const char *q = strstr(p, "name=\"");
        if (!q || q >= e) {
          memcpy(w, p, (size_t)(e - p)), w += e - p;
          break;
        }
        const char *end = strchr(q + 6, '"');
        memcpy(w, p, (size_t)(end - p)), w += end - p;
        w += sprintf(w, "_c%d", k);
        p = end;
      }
    }
    size_t rest = n - (size_t)(e - b);
    memcpy(w, e, rest), w += rest;
    OsimModel *m = NULL;
    double ms = time_read(big, (size_t)(w - big), "synthetic.osim", 5, &m);
    printf("| synthetic (RajagopalLaiUhlrich2023, ForceSet x5) | %zu | %.1f | %d | %d |\n", (size_t)(w - big), ms,
           m->ncoords, m->nmuscles);
    osim_free(m);
    free(big);
    free(b);
  }
  /* ID function of the 39-coordinate model */
  {
    OsimModel *m;
    HlError oe;
    ModelTree *t;
    HlError err;
    osim_read_file(O "models/Rajagopal2016.osim", &m, &oe);
    model_tree_new(m, &t, &err);
    ModelLoadSpec lb[3] = {{osim_find_body(m, "calcn_r"), 0, 0}, {osim_find_body(m, "calcn_l"), 0, 0},
                           {osim_find_body(m, "pelvis"), 0, 0}};
    double best = 1e30;
    SxFunc *f = NULL;
    for (int r = 0; r < 5; r++) {
      double t0 = now_ms();
      SxFunc *g = model_id_func_new(t, 3, lb, &err);
      double dt = now_ms() - t0;
      if (dt < best) best = dt;
      if (f) sx_func_free(f);
      f = g;
    }
    int n = m->ncoords;
    double q[64] = {0}, qd[64] = {0}, qdd[64] = {0}, grav[3] = {0, -9.81, 0}, loads[27] = {0}, tau[64];
    for (int i = 0; i < n; i++) q[i] = 0.1 * (i % 5), qd[i] = 0.3, qdd[i] = -0.5;
    double *w = malloc(sx_func_work(f) * sizeof *w);
    const double *in[5] = {q, qd, qdd, grav, loads};
    double *out[2] = {tau, NULL};
    int reps = 20000;
    double t0 = now_ms();
    for (int r = 0; r < reps; r++) sx_func_eval_vm(f, in, out, w);
    double vm_us = (now_ms() - t0) * 1e3 / reps;
    HlError se;
    double tc0 = wall_ms();
    int cst = sx_func_compile(f, NULL, &se);
    double compile_ms = wall_ms() - tc0;
    double c_us = -1;
    if (cst == 0) {
      t0 = now_ms();
      for (int r = 0; r < reps; r++) sx_func_eval(f, in, out, w);
      c_us = (now_ms() - t0) * 1e3 / reps;
    }
    printf("\nRajagopal2016 (39 coordinates, 3 loads) inverse dynamics + joint wrenches:\n");
    printf("- build graph and compile tape: %.1f ms (best of 5), %u instructions\n", best, sx_func_n_instr(f));
    printf("- evaluation, tape VM: %.2f us; generated C: %s%.2f us (compile or cache load %.0f ms wall)\n", vm_us,
           cst == 0 ? "" : "n/a ", c_us, compile_ms);
    free(w);
    sx_func_free(f);
    model_tree_free(t);
    osim_free(m);
  }
  return 0;
}
