/* report_impl.h: helpers shared by the report module's files. */
#ifndef HYPOLOAD_REPORT_IMPL_H
#define HYPOLOAD_REPORT_IMPL_H

#include <cairo/cairo.h>

#include "hypoload/error.h"
#include "hypoload/report.h"

/* "0.17 g" for a condition with a gravity level, else its name. */
void report_condition_label(const ResultsCondition *c, char *buf, size_t n);
/* Writes "path: what: strerror" into err. */
int report_fail(HlError *err, int status, const char *path, const char *what);
/* 1 when some condition with a prescription has a band over the assumptions (check.sensitivity). */
int report_has_sens_band(const Results *r);
/* The prescription figure (report_prescription_plot.c): repetitions and sets per session per
 * level with the band over hops and over the assumptions, into dir/prescription.png/.svg;
 * drawn only when report_has_sens_band. */
int report_prescription_figure(const Results *r, const ReportOptions *o, const char *dir, ReportDrawn *out, HlError *err);
/* Plot helpers (report_plot.c): a round tick step giving about n ticks over span; text with
 * its anchor (ax, ay in 0..1 of its extent) at (x, y); a tick label with the decimals step needs. */
double report_nice_step(double span, int n);
void report_text_at(cairo_t *cr, const char *s, double x, double y, double ax, double ay);
void report_fmt_tick(char *b, size_t n, double v, double step);
/* err from a cairo status (HL_ERR_IO, HL_ERR_NOMEM or HL_ERR_TOOL) naming path; returns the code. */
int report_surface_fail(HlError *err, cairo_status_t st, const char *path);
/* HTML-escaped text. */
void report_html_text(FILE *f, const char *s);

/* More drawing helpers of report_plot.c, shared with report_mesh.c and
 * report_prescription_plot.c. The horizontal grid lines and tick labels of a panel's y axis
 * [lo, hi] every step: */
void report_y_grid(cairo_t *cr, double px, double py, double pw, double ph, double lo, double hi, double step);
/* Paints a w x h pt drawing (paint(cr, ud)) into dir/name.png and/or .svg as o asks. */
int report_render(const ReportOptions *o, const char *dir, const char *name, double w, double h,
                  void (*paint)(cairo_t *, const void *), const void *ud, HlError *err);
/* A panel's frame (px, py, pw, ph), its x label under it (NULL: none), its y label along the left
 * of the panel's box (x0, y0) and its bold title above it. */
void report_panel_frame(cairo_t *cr, double x0, double y0, double px, double py, double pw, double ph,
                        const char *xlabel, const char *ylabel, const char *title);

/* The mesh-check figure (report_mesh.c): kept jobs with a 2N re-solve, those with an output
 * beyond RESULTS_CHECK_MESH_CHANGE, those whose re-solve did not converge. */
typedef struct {
  size_t jobs, over, unconverged;
} ReportMeshSummary;
/* Draws dir/mesh.png and/or .svg when a kept job has mesh findings (out->drawn = 0 otherwise). */
int report_mesh_figure_write(const Results *r, const ReportOptions *o, const char *dir, ReportDrawn *out,
                             ReportMeshSummary *sum, HlError *err);

#endif
