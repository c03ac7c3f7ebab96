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

#endif
