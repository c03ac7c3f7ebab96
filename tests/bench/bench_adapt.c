/* bench_adapt.c: timings of the adaptation module and the gravity table of docs/VALIDATION.md.
 * Built and run by `make bench-adapt` (mk/adapt.mk). */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "hypoload/adapt.h"

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double bt[6][4001], bf[6][4001];

/* Paper-shaped hops: contact time and hop frequency of Cowburn 2024 (FORMULATION 9). */
static const double g_level[5] = {0.17, 0.25, 0.37, 0.50, 1.00};
static const double contact[5] = {0.29, 0.27, 0.28, 0.32, 0.34};
static const double freq[5] = {1.88, 2.33, 2.03, 2.16, 1.85};
static const double paper_reps[5] = {1426, 1334, 1164, 1025, 252};
static const double grf_peak[5] = {0.67, 0.97, 1.37, 1.48, 2.76}; /* Table 1, BW */

static void gravity_table(const char *title, double (*peak)(int), const char *stim) {
  AdaptParams p;
  adapt_params_default(&p);
  AdaptCurve hops[5];
  for (int i = 0; i < 5; i++) hops[i] = adapt_synthetic_hop(bt[i], bf[i], 1001, peak(i), contact[i], 1 / freq[i]);
  AdaptCalibSetup s;
  adapt_calib_default(&s);
  s.anchor_hops = &hops[4];
  s.n_anchor_hops = 1;
  if (!strcmp(stim, "protocol")) s.stimulus = ADAPT_STIM_PROTOCOL;
  AdaptCalibResult cr;
  AdaptParams q;
  HlError err = {0};
  if (adapt_calibrate(&p, &s, &cr, &q, &err) < 0) {
    printf("calibration failed: %s\n", err.msg);
    return;
  }
  printf("\n%s (%s stimulus, tau = %.4g s)\n", title, stim, q.tau);
  printf("| gravity | peak F | S (s) | S/S_1g | reps | paper reps | sets/session | paper sets |\n");
  printf("|---|---|---|---|---|---|---|---|\n");
  double s1 = adapt_curve_stimulus(&hops[4], p.threshold);
  for (int i = 0; i < 5; i++) {
    AdaptPrescription rx;
    adapt_prescribe(&q, &hops[i], 1, &rx, NULL, &err);
    double S = adapt_curve_stimulus(&hops[i], p.threshold);
    printf("| %.2f g | %.3f | %.5f | %.4f | ", g_level[i], peak(i), S, S / s1);
    if (isfinite(rx.reps_mean))
      printf("%.0f | %.0f | %ld | %.0f |\n", rx.reps_mean, paper_reps[i], rx.sets_per_session, ceil(paper_reps[i] / 36));
    else
      printf("none (below threshold) | %.0f | - | %.0f |\n", paper_reps[i], ceil(paper_reps[i] / 36));
  }
}

static double peak_linear(int i) { return 0.30 + 0.40 * g_level[i]; }
static double peak_grf(int i) { return 0.7 * grf_peak[i] / grf_peak[4]; }

/* Peak of a half-sine hop of the paper's contact time whose stimulus is the paper's implied
 * S_g/S_1g = 252/N_g times that of the 0.7-peak 1 g hop (bisection). */
static double peak_paper_ratio(int i) {
  double s1t[1001], s1f[1001], t[1001], f[1001];
  AdaptCurve h1 = adapt_synthetic_hop(s1t, s1f, 1001, 0.7, contact[4], 1 / freq[4]);
  double want = adapt_curve_stimulus(&h1, 0.2) * 252 / paper_reps[i], lo = 0.2, hi = 2;
  for (int k = 0; k < 60; k++) {
    double m = 0.5 * (lo + hi);
    AdaptCurve h = adapt_synthetic_hop(t, f, 1001, m, contact[i], 1 / freq[i]);
    if (adapt_curve_stimulus(&h, 0.2) < want) lo = m;
    else hi = m;
  }
  return 0.5 * (lo + hi);
}

static void timing(size_t n, double peak) {
  AdaptParams p;
  adapt_params_default(&p);
  AdaptCurve h = adapt_synthetic_hop(bt[5], bf[5], n, peak, 0.3, 0.5);
  AdaptSchedule s = {.reps_per_session = 0, .stop_at_target = 1};
  AdaptRun run;
  HlError err = {0};
  int reps_runs = 0;
  double t0 = now(), t1;
  do {
    adapt_simulate(&p, &h, &s, &run, &err);
    reps_runs++;
    t1 = now();
  } while (t1 - t0 < 0.5);
  double exact = adapt_wisdom_sigma(p.tau, p.delta, p.c_max, p.target) / adapt_curve_stimulus(&h, p.threshold);
  printf("| %zu | %.2f | %.1f | %.0f | %.3f | %.1e |\n", n, peak, run.reps, (double)run.steps / run.reps,
         1e3 * (t1 - t0) / reps_runs, fabs(run.reps - exact) / exact);
}

/* +-20 % table for the five conditions of family A, under one stimulus assumption. */
static void sensitivity_table(const char *stim) {
  AdaptParams p;
  adapt_params_default(&p);
  AdaptCurve hops[5];
  const AdaptCurve *conds[5];
  size_t nh[5];
  for (int i = 0; i < 5; i++) {
    hops[i] = adapt_synthetic_hop(bt[i], bf[i], 1001, peak_linear(i), contact[i], 1 / freq[i]);
    conds[i] = &hops[i];
    nh[i] = 1;
  }
  AdaptCalibSetup s;
  adapt_calib_default(&s);
  s.anchor_hops = &hops[4];
  s.n_anchor_hops = 1;
  if (!strcmp(stim, "protocol")) s.stimulus = ADAPT_STIM_PROTOCOL;
  AdaptSensRow rows[1 + 2 * 8];
  HlError err = {0};
  double t0 = now();
  if (adapt_sensitivity(&p, &s, conds, nh, 5, rows, &err) < 0) {
    printf("sensitivity failed: %s\n", err.msg);
    return;
  }
  double dt = now() - t0;
  printf("\nSensitivity, family A, %s stimulus: repetitions (sets per session) [%.1f s]\n", stim, dt);
  printf("| assumption | value | 0.17 g | 0.25 g | 0.37 g | 0.50 g | 1 g |\n|---|---|---|---|---|---|---|\n");
  for (size_t r = 0; r < 1 + 2 * adapt_sensitivity_rows(&s); r++) {
    if (r == 0) printf("| baseline | |");
    else printf("| %s x%.1f | %.4g |", rows[r].name, rows[r].factor, rows[r].base * rows[r].factor);
    for (int c = 0; c < 5; c++) printf(" %.0f (%ld) |", rows[r].reps_mean[c], rows[r].sets[c]);
    printf("\n");
  }
}

int main(void) {
  printf("Repetitions to +3.37 %% for the synthetic hop (one unbroken series, paper tau):\n");
  printf("| samples | peak | reps | CVODES steps/rep | ms per count | rel. error vs closed form |\n");
  printf("|---|---|---|---|---|---|\n");
  size_t sizes[] = {31, 101, 301, 1001, 4001};
  for (size_t i = 0; i < 5; i++) timing(sizes[i], 0.7);
  for (size_t i = 0; i < 5; i++) timing(sizes[i], 0.3);

  AdaptParams p, q;
  adapt_params_default(&p);
  AdaptCalibSetup s;
  adapt_calib_default(&s);
  AdaptCurve ref = adapt_synthetic_hop(bt[0], bf[0], 3001, 0.7, 0.3, 0.5);
  s.anchor_hops = &ref;
  s.n_anchor_hops = 1;
  AdaptCalibResult cr;
  HlError err = {0};
  double t0 = now();
  int runs = 0;
  while (now() - t0 < 0.5) adapt_calibrate(&p, &s, &cr, &q, &err), runs++;
  printf("\ncalibration (closed-form forward model + anchoring, 3001-sample hop): %.2f ms, %d evaluations\n",
         1e3 * (now() - t0) / runs, cr.evaluations);
  s.use_ode = 1;
  t0 = now();
  adapt_calibrate(&p, &s, &cr, &q, &err);
  printf("calibration (CVODES forward model): %.2f ms, %d evaluations\n", 1e3 * (now() - t0), cr.evaluations);

  gravity_table("A. peak = 0.30 + 0.40 g", peak_linear, "anchored");
  gravity_table("B. peak proportional to the vertical GRF peak (0.7 at 1 g)", peak_grf, "anchored");
  gravity_table("C. peak matched to the paper's implied S_g/S_1g", peak_paper_ratio, "anchored");
  gravity_table("A. peak = 0.30 + 0.40 g", peak_linear, "protocol");
  sensitivity_table("anchored");
  sensitivity_table("protocol");
  return 0;
}
