/* synth_twin.c: the twin experiment of the synthetic participant (docs/VALIDATION.md, "Default
 * study"). For every trial DIR/hop_*.mot written by `hypoload synth` it tracks the lab files as
 * the default study does (cowburn2024 pipeline, touchdown-to-touchdown crop 0.15/0.15 s,
 * track_spec_defaults: contact spheres with free K, c and centres, muscles with F_M0 from volume
 * (by_volume, 60 N/cm^2), N mesh intervals, data-informed guess) and compares the tracked muscle forces, activations and joint reactions
 * with DIR/<trial>_truth.sto over the analysed cycle [TD1, TD2].
 *
 *   synth_twin DIR MODEL.osim [N [SAMPLES [MAX_TRIALS [CSV [GRF]]]]]
 *
 * GRF = contact (default: the model's spheres, K, c, centres free) or control (u_GRF controls at
 * the measured centre of pressure, as the synthetic solve used; no contact model).
 *
 * Prints one block per trial and, at the end, mean per gravity level; CSV (optional) gets one row
 * per trial and quantity. */
#include <glob.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hypoload/track.h"

#define MAXL 8

static const char *quads[4] = {"recfem_r", "vaslat_r", "vasint_r", "vasmed_r"};
static const char *joints[3] = {"hip_r", "knee_r", "ankle_r"};

/* linear interpolation of column c of table T at t */
static double at(const DataTable *T, long c, double t) {
  const double *x = data_table_col(T, (size_t)c);
  size_t n = T->nrows, k = 0;
  if (t <= T->time[0]) return x[0];
  if (t >= T->time[n - 1]) return x[n - 1];
  while (k + 2 < n && T->time[k + 1] <= t) k++;
  double u = (t - T->time[k]) / (T->time[k + 1] - T->time[k]);
  return (1 - u) * x[k] + u * x[k + 1];
}

typedef struct {
  double level;
  int n;
  double quad_pct[4], quad_rms[4], act_rms[4], jrf_rms[3], jrf_pk[3], all_pct_max;
  double qmax_pct;
} Level;

int main(int argc, char **argv) {
  if (argc < 3) {
    fprintf(stderr, "usage: synth_twin DIR MODEL.osim [N [SAMPLES [MAX_TRIALS [CSV|- [contact|control]]]]]\n");
    return 1;
  }
  const char *dir = argv[1];
  int N = argc > 3 ? atoi(argv[3]) : 50, samples = argc > 4 ? atoi(argv[4]) : 2000;
  int max_trials = argc > 5 ? atoi(argv[5]) : 0;
  FILE *csv = argc > 6 && strcmp(argv[6], "-") ? fopen(argv[6], "w") : NULL;
  int control = argc > 7 && !strcmp(argv[7], "control");
  if (csv) fprintf(csv, "trial,level,quantity,rms,true_peak,rms_pct_of_peak,status,iterations,solve_s\n");
  OsimModel *m = NULL;
  HlError oe;
  if (osim_read_file(argv[2], &m, &oe)) {
    fprintf(stderr, "%s\n", oe.msg);
    return 1;
  }
  char pat[1024];
  snprintf(pat, sizeof pat, "%s/hop_*g_[0-9][0-9].mot", dir);
  glob_t gl;
  if (glob(pat, 0, NULL, &gl) || !gl.gl_pathc) {
    fprintf(stderr, "%s: no trial\n", pat);
    return 1;
  }
  Level lv[MAXL];
  int nl = 0, fails = 0;
  double bw = osim_total_mass(m) * 9.81;
  for (size_t i = 0; i < gl.gl_pathc && (!max_trials || (int)i < max_trials); i++) {
    const char *kin = gl.gl_pathv[i];
    char grf[1100], truth[1100], name[256];
    size_t len = strlen(kin) - 4;
    snprintf(grf, sizeof grf, "%.*s_grf.mot", (int)len, kin);
    snprintf(truth, sizeof truth, "%.*s_truth.sto", (int)len, kin);
    const char *b = strrchr(kin, '/');
    snprintf(name, sizeof name, "%.*s", (int)(kin + len - (b ? b + 1 : kin)), b ? b + 1 : kin);
    double level = atof(name + 4);
    DataTrialSpec ds;
    data_trial_spec_defaults(&ds);
    ds.name = name, ds.kinematics = kin, ds.grf = grf, ds.support = grf, ds.support_column = "bwss_force_vy";
    ds.body_mass = osim_total_mass(m);
    DataTrial *tr = NULL;
    HlError de;
    DataTable *T = NULL;
    if (data_trial_load(&ds, &tr, &de) || data_table_read(truth, NULL, &T, &de)) {
      fprintf(stderr, "%s\n", de.msg);
      return 1;
    }
    TrackSpec s;
    HlError err = {0};
    /* the strength of the synthetic participant's subject and the default study's: by_volume
     * with the paper's 60 N/cm^2 for the paper's subject (1.82 m; the model's mass, 79.9 kg) */
    if (track_spec_defaults(&s, m, tr, &err) || track_spec_add_muscles(&s, samples, &err) ||
        track_spec_strength_by_volume(&s, 1.82, osim_total_mass(m), 60e4, &err)) {
      fprintf(stderr, "%s: %s\n", name, err.msg);
      return 1;
    }
    s.solver.N = N, s.solver.guesses = TRACK_GUESS_DATA;
    if (control) s.grf_mode = TRACK_GRF_CONTROL, s.contact.nspheres = 0;
    TrackResult r;
    int rc = track_solve(&s, &r, &err);
    if (rc < 0) {
      fprintf(stderr, "%s: %s\n", name, err.msg);
      return 3;
    }
    double a0 = tr->summary.analysis0, a1 = tr->summary.analysis1;
    printf("%s: %s, %d iterations, %.1f s; window [%.3f, %.3f], analysis [%.3f, %.3f]; K %.3g c %.3g\n", name,
           rc == 0 ? "converged" : "NOT converged", r.iters[0], r.solve_s[0], s.t0, s.t1, a0, a1, r.contact_k, r.contact_c);
    if (rc) fails++;
    int L = 0;
    while (L < nl && fabs(lv[L].level - level) > 1e-6) L++;
    if (L == nl && nl < MAXL) memset(&lv[nl], 0, sizeof lv[nl]), lv[nl++].level = level;
    Level *P = &lv[L < MAXL ? L : MAXL - 1];
    P->n++;
    /* every muscle: force RMS in % of its true peak */
    double worst = 0;
    for (int j = 0; j < s.muscles.n; j++) {
      const char *mn = m->muscles[s.muscles.index[j]].name;
      char cf[128], ca[128];
      snprintf(cf, sizeof cf, "%s.tendon_force", mn);
      snprintf(ca, sizeof ca, "%s.activation", mn);
      long cF = data_table_find(T, cf), cA = data_table_find(T, ca);
      if (cF < 0 || cA < 0) continue;
      double se = 0, sa = 0, pk = 0;
      int n = 0;
      for (int k = 0; k < r.nt; k++) {
        double t = r.t[k];
        if (t < a0 - 1e-9 || t > a1 + 1e-9) continue;
        double f = at(T, cF, t), a = at(T, cA, t);
        se += pow(r.f_tendon[k * r.nmuscles + j] - f, 2), sa += pow(r.a[k * r.nmuscles + j] - a, 2), n++;
      }
      for (size_t k = 0; k < T->nrows; k++)
        if (T->time[k] >= a0 && T->time[k] <= a1) pk = fmax(pk, fabs(data_table_col(T, (size_t)cF)[k]));
      double rms = n ? sqrt(se / n) : NAN, rmsa = n ? sqrt(sa / n) : NAN, pct = pk > 0 ? 100 * rms / pk : NAN;
      if (pk > 100) worst = fmax(worst, pct);
      printf("  %-10s force RMS %7.1f N (%5.1f %% of true peak %7.1f N), activation RMS %.3f\n", mn, rms, pct, pk, rmsa);
      if (csv) {
        fprintf(csv, "%s,%.2f,%s.force,%.4g,%.4g,%.3g,%d,%d,%.1f\n", name, level, mn, rms, pk, pct, rc, r.iters[0], r.solve_s[0]);
        fprintf(csv, "%s,%.2f,%s.activation,%.4g,,,%d,%d,%.1f\n", name, level, mn, rmsa, rc, r.iters[0], r.solve_s[0]);
      }
      for (int q = 0; q < 4; q++)
        if (!strcmp(mn, quads[q])) P->quad_pct[q] += pct, P->quad_rms[q] += rms, P->act_rms[q] += rmsa, P->qmax_pct = fmax(P->qmax_pct, pct);
    }
    P->all_pct_max = fmax(P->all_pct_max, worst);
    /* joint reactions, vertical, compression positive (-f_y on the child), BW */
    for (int q = 0; q < 3; q++) {
      int j = osim_find_joint(m, joints[q]);
      char cn[128];
      snprintf(cn, sizeof cn, "%s.reaction_fy", joints[q]);
      long c = data_table_find(T, cn);
      if (j < 0 || c < 0) continue;
      double se = 0, pk = 0;
      int n = 0;
      for (int k = 0; k < r.nt; k++) {
        double t = r.t[k];
        if (t < a0 - 1e-9 || t > a1 + 1e-9) continue;
        double tv = -at(T, c, t) / bw, sv = -r.jrf[(size_t)k * 6 * r.njoints + 6 * (size_t)j + 1] / bw;
        se += (sv - tv) * (sv - tv), n++, pk = fmax(pk, fabs(tv));
      }
      double rms = n ? sqrt(se / n) : NAN;
      printf("  %-10s vertical JRF RMS %.3f BW (true peak %.2f BW)\n", joints[q], rms, pk);
      if (csv) fprintf(csv, "%s,%.2f,%s.jrf_bw,%.4g,%.4g,%.3g,%d,%d,%.1f\n", name, level, joints[q], rms, pk, 100 * rms / pk, rc, r.iters[0], r.solve_s[0]);
      P->jrf_rms[q] += rms, P->jrf_pk[q] += pk;
    }
    fflush(stdout);
    track_result_free(&r);
    track_spec_free(&s);
    data_table_free(T);
    data_trial_free(tr);
  }
  printf("\n| level | trials | RF | VL | VI | VM | worst quadriceps | worst muscle (peak > 100 N) | hip JRF | knee JRF | ankle JRF |\n");
  printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (int L = 0; L < nl; L++) {
    Level *P = &lv[L];
    double n = P->n;
    printf("| %.2f g | %d | %.1f %% | %.1f %% | %.1f %% | %.1f %% | %.1f %% | %.1f %% | %.3f BW | %.3f BW | %.3f BW |\n", P->level, P->n,
           P->quad_pct[0] / n, P->quad_pct[1] / n, P->quad_pct[2] / n, P->quad_pct[3] / n, P->qmax_pct, P->all_pct_max,
           P->jrf_rms[0] / n, P->jrf_rms[1] / n, P->jrf_rms[2] / n);
  }
  printf("(quadriceps: mean over trials of the force RMS error in %% of the true peak; JRF: mean RMS, vertical, BW)\n");
  printf("%d trials not converged\n", fails);
  if (csv) fclose(csv);
  globfree(&gl);
  osim_free(m);
  return fails ? 2 : 0;
}
