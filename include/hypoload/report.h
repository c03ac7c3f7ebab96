/* report.h: a study's report from its results: the paper's Tables 1-2 (Markdown and CSV), the
 * quadriceps and prescription tables, a job summary, figures like the paper's Figures 3-6
 * (mean +- SD over each condition's trials, per gravity level, against % of the hop cycle;
 * PNG and SVG through cairo) and one HTML page that shows them all without network access.
 *
 * Files written into the output directory (created if absent):
 *   table1_grf.{md,csv}          vertical GRF peak (BW) and impulse (BW*s) per condition
 *   table2_joints.{md,csv}       NJM (N*m/kg, N*m*s/kg) and vertical JRF (BW, BW*s) per joint
 *   quadriceps.{md,csv}          peak quadriceps forces per muscle and their sum (N)
 *   prescription.{md,csv}        repetitions, sets per session, weekly volume, feasibility
 *   jobs.{md,csv}                per job: status, Ipopt status and iterations, cost, checks
 *   figures/<name>.{png,svg}     grf, angles, moments, jrf, activations, quadriceps
 *   report.html                  everything above; figures referenced relatively
 * Conditions appear in increasing gravity (then file order). Only kept, converged jobs enter
 * the statistics and the figures; a failed job is listed, with its message, in jobs.*.
 *
 * Nothing here prints; failures return an HL_* status (< 0) with a message naming the file. */
#ifndef HYPOLOAD_REPORT_H
#define HYPOLOAD_REPORT_H

#include <stddef.h>
#include <stdio.h>

#include "hypoload/error.h"
#include "hypoload/results.h"

typedef struct {
  const char *title;     /* page title; NULL: "hypoload report: <study>" */
  int png, svg;          /* write figures in these formats (default both) */
  double panel_width;    /* pt, one panel of a figure (default 300) */
  double panel_height;   /* pt (default 220) */
  double png_scale;      /* PNG pixels per pt (default 2) */
  size_t cycle_points;   /* samples of the normalised cycle, 0..100 % (default 101) */
  int figures;           /* 0: tables and HTML only (default 1) */
} ReportOptions;
void report_options_default(ReportOptions *o);

int report_write(const Results *r, const ReportOptions *o, const char *dir, HlError *err);

/* ---- the pieces (each also used by report_write) ------------------------------------------ */
typedef enum { REPORT_MD, REPORT_CSV, REPORT_HTML } ReportFormat;
/* Condition indices of r in report order (increasing gravity, then file order); order has
 * r->nconditions entries. */
void report_condition_order(const Results *r, size_t *order);
void report_table1(FILE *f, const Results *r, ReportFormat fmt);
void report_table2(FILE *f, const Results *r, ReportFormat fmt);
void report_quadriceps(FILE *f, const Results *r, ReportFormat fmt);
void report_prescription(FILE *f, const Results *r, ReportFormat fmt);
void report_jobs(FILE *f, const Results *r, ReportFormat fmt);
/* Scaling: one row per subject the run scaled (r->scalings): factors, masses, static marker errors. */
void report_scaling(FILE *f, const Results *r, ReportFormat fmt);
/* Prescriptions computed outside a Results (Markdown): condition, repetitions mean +- SD, sets
 * per session, weekly volume, feasibility line; names[i] labels rx[i], p gives the set size. */
void report_prescription_list(FILE *out, const AdaptParams *p, const char *const *names,
                              const AdaptPrescription *rx, size_t n);

/* The figures report_write draws, in order (ORDER REPORT_FIGURES). */
typedef struct {
  const char *name;    /* file stem: "grf" */
  const char *group;   /* series group plotted: "grf" */
  const char *title;   /* figure title: "Vertical ground reaction force" */
  const char *caption; /* one sentence for the HTML page */
} ReportFigure;
size_t report_figure_count(void);
const ReportFigure *report_figure_at(size_t i);
/* What report_figure_write drew: drawn = 0 (and nothing was written) when no kept job has a
 * column of the figure's group; width and height in pt (CSS px in the HTML page). */
typedef struct {
  int drawn;
  size_t panels;
  double width, height;
} ReportDrawn;
/* Draws figure fig of r into dir/<name>.png and/or .svg. */
int report_figure_write(const Results *r, const ReportOptions *o, const ReportFigure *fig,
                        const char *dir, ReportDrawn *out, HlError *err);

#endif
