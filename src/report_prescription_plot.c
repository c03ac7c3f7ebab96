/* report_prescription_plot.c: the prescription figure: repetitions and sets per session per
 * level, with the band over hops (mean +- 1 SD through the rule) and the band over the model
 * assumptions tried (check.sensitivity), as PNG and SVG (cairo). */
#include <cairo/cairo-svg.h>
#include <cairo/cairo.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hypoload/adapt.h"
#include "hypoload/arena.h"
#include "report_impl.h"

/* One level's numbers in one panel: the prescription, the band over hops, over the assumptions. */
typedef struct {
  double v, hop_lo, hop_hi, as_lo, as_hi; /* NaN: none */
} Bar;

typedef struct {
  const Results *r;
  size_t n;          /* conditions with a prescription, in report order */
  size_t *cond;      /* their indices */
  Bar *bar[2];       /* [panel][i]: repetitions, sets per session */
} Rx;

static double finite_or_nan(double x) { return isfinite(x) ? x : NAN; }


static void bars_of(const Results *r, const ResultsCondition *c, Bar *reps, Bar *sets) {
  const AdaptPrescription *x = &c->rx;
  const ResultsSensBand *b = &c->band;
  double lo = fmax(0, x->reps_mean - x->reps_sd), hi = x->reps_mean + x->reps_sd;
  int hops = x->n_hops > 1 && isfinite(lo) && isfinite(hi);
  /* an end of the band at no growth stays +inf (drawn as an arrow to the top) */
  int band = b->present && isfinite(b->reps_low);
  *reps = (Bar){finite_or_nan(x->reps_mean), hops ? lo : NAN, hops ? hi : NAN, band ? b->reps_low : NAN,
                band ? b->reps_high : NAN};
  long slo = hops ? adapt_sets_for(&r->adapt, x->sessions, lo) : -1, shi = hops ? adapt_sets_for(&r->adapt, x->sessions, hi) : -1;
  *sets = (Bar){x->sets_per_session > 0 ? (double)x->sets_per_session : NAN, slo > 0 ? (double)slo : NAN,
                shi > 0 ? (double)shi : NAN, band && b->sets_low > 0 ? (double)b->sets_low : NAN,
                band && b->sets_low > 0 ? (isinf(b->reps_high) ? INFINITY : (double)b->sets_high) : NAN};
}

static const double blue[3] = {0.000, 0.447, 0.698}, orange[3] = {0.835, 0.369, 0.000};

/* The panel's value axis: linear from 0, or log10 when the values span more than a factor 20
 * (repetitions near a threshold run to tens of thousands beside a few hundred). */
typedef struct {
  int log;
  double lo, hi;   /* axis ends (log: exponents) */
  double t, bot;   /* pt */
} Axis;

static double axis_y(const Axis *A, double v) {
  if (isinf(v) && v > 0) return A->t;
  double u = A->log ? (log10(fmax(v, pow(10, A->lo))) - A->lo) / (A->hi - A->lo) : v / A->hi;
  return A->bot - fmin(fmax(u, 0), 1) * (A->bot - A->t);
}

/* An upward arrow at (x, y): the band goes on to no growth (infinitely many repetitions). */
static void arrow_up(cairo_t *cr, double x, double y) {
  cairo_move_to(cr, x - 4, y + 6), cairo_line_to(cr, x, y), cairo_line_to(cr, x + 4, y + 6);
  cairo_stroke(cr);
}

static void draw_panel(cairo_t *cr, const Rx *x, int which, double px, double py, double pw, double ph) {
  const char *title = which ? "Sets per session" : "Repetitions to the target";
  double vmin = INFINITY, vmax = 0;
  for (size_t i = 0; i < x->n; i++) {
    const Bar *b = &x->bar[which][i];
    double v[5] = {b->v, b->hop_lo, b->hop_hi, b->as_lo, b->as_hi};
    for (int k = 0; k < 5; k++)
      if (isfinite(v[k]) && v[k] > 0) vmin = fmin(vmin, v[k]), vmax = fmax(vmax, v[k]);
  }
  if (!(vmax > 0)) vmin = vmax = 1;
  double l = px + 52, rgt = px + pw - 10;
  Axis A = {vmax / vmin > 20, 0, 0, py + 34, py + ph - 34};
  double step = 1;
  if (A.log) A.lo = floor(log10(vmin)), A.hi = ceil(log10(vmax * 1.1));
  else step = report_nice_step(vmax * 1.1, 5), A.hi = ceil(vmax * 1.1 / step) * step;
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_font_size(cr, 11);
  report_text_at(cr, title, (l + rgt) / 2, py + 6, 0.5, 1);
  cairo_set_font_size(cr, 9);
  cairo_set_line_width(cr, 0.5);
  for (double v = A.log ? A.lo : 0; v <= A.hi * (1 + 1e-9) + 1e-9; v += step) {
    char b[32];
    double y = axis_y(&A, A.log ? pow(10, v) : v);
    cairo_set_source_rgb(cr, 0.85, 0.85, 0.85);
    cairo_move_to(cr, l, y), cairo_line_to(cr, rgt, y), cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    if (A.log) snprintf(b, sizeof b, "%.0f", pow(10, v));
    else report_fmt_tick(b, sizeof b, v, step);
    report_text_at(cr, b, l - 4, y, 1, 0.5);
  }
  if (A.log) report_text_at(cr, "(log scale)", l, py + 20, 0, 1);
  cairo_set_line_width(cr, 1);
  cairo_rectangle(cr, l, A.t, rgt - l, A.bot - A.t), cairo_stroke(cr);
  double slot = (rgt - l) / (double)(x->n ? x->n : 1);
  for (size_t i = 0; i < x->n; i++) {
    const Bar *b = &x->bar[which][i];
    double cx = l + slot * ((double)i + 0.5), w = fmin(18, slot * 0.25);
    char lab[96];
    report_condition_label(&x->r->conditions[x->cond[i]], lab, sizeof lab);
    cairo_set_source_rgb(cr, 0, 0, 0);
    report_text_at(cr, lab, cx, A.bot + 5, 0.5, 1);
    if (isfinite(b->hop_lo) && isfinite(b->hop_hi)) { /* band over hops: a shaded box left of centre */
      cairo_set_source_rgba(cr, blue[0], blue[1], blue[2], 0.35);
      double y0 = axis_y(&A, b->hop_hi), y1 = axis_y(&A, b->hop_lo);
      cairo_rectangle(cr, cx - w - 2, y0, w, fmax(y1 - y0, 1));
      cairo_fill(cr);
    }
    if (!isnan(b->as_lo) && !isnan(b->as_hi)) { /* band over the assumptions: a capped bar right of centre */
      double ax = cx + 2 + w / 2, y0 = axis_y(&A, b->as_lo), y1 = axis_y(&A, b->as_hi);
      cairo_set_source_rgb(cr, orange[0], orange[1], orange[2]);
      cairo_set_line_width(cr, 1.5);
      cairo_move_to(cr, ax, y0), cairo_line_to(cr, ax, y1);
      cairo_move_to(cr, ax - w / 2, y0), cairo_line_to(cr, ax + w / 2, y0);
      if (isinf(b->as_hi)) {
        cairo_stroke(cr);
        arrow_up(cr, ax, y1);
      } else {
        cairo_move_to(cr, ax - w / 2, y1), cairo_line_to(cr, ax + w / 2, y1);
      }
      cairo_stroke(cr);
    }
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1);
    if (isfinite(b->v)) { /* the prescription: a dot across both bands */
      double y = axis_y(&A, b->v);
      cairo_move_to(cr, cx - w - 4, y), cairo_line_to(cr, cx + w + 4, y), cairo_stroke(cr);
      cairo_arc(cr, cx, y, 3, 0, 2 * 3.14159265358979323846);
      cairo_fill(cr);
    } else {
      report_text_at(cr, "none", cx, A.t - 3, 0.5, 0);
    }
  }
}

static void draw(cairo_t *cr, const Rx *x, double pw, double ph) {
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  double lh = 22; /* legend line */
  cairo_set_font_size(cr, 10);
  double lx = 12;
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_arc(cr, lx + 4, lh / 2 + 2, 3, 0, 2 * 3.14159265358979323846), cairo_fill(cr);
  report_text_at(cr, "prescription", lx + 12, lh / 2 + 2, 0, 0.5);
  lx += 100;
  cairo_set_source_rgba(cr, blue[0], blue[1], blue[2], 0.35);
  cairo_rectangle(cr, lx, lh / 2 - 3, 10, 10), cairo_fill(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  report_text_at(cr, "band over hops (mean ± 1 SD)", lx + 14, lh / 2 + 2, 0, 0.5);
  lx += 190;
  cairo_set_source_rgb(cr, orange[0], orange[1], orange[2]);
  cairo_set_line_width(cr, 1.5);
  cairo_move_to(cr, lx + 5, lh / 2 - 4), cairo_line_to(cr, lx + 5, lh / 2 + 8), cairo_stroke(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  report_text_at(cr, "band over the assumptions tried", lx + 14, lh / 2 + 2, 0, 0.5);
  for (int k = 0; k < 2; k++) draw_panel(cr, x, k, (double)k * pw, lh, pw, ph);
}

int report_prescription_figure(const Results *r, const ReportOptions *o, const char *dir, ReportDrawn *out, HlError *err) {
  *out = (ReportDrawn){0, 0, 0, 0};
  if (!report_has_sens_band(r)) return HL_OK;
  if (!(o->panel_width > 100) || !(o->panel_height > 80) || !(o->png_scale > 0))
    return report_fail(err, HL_ERR_INPUT, "prescription", "figure options out of range");
  Arena a;
  arena_init(&a);
  size_t nc = r->nconditions;
  size_t *order = arena_calloc(&a, nc + 1, sizeof *order);
  Rx x = {r, 0, arena_calloc(&a, nc + 1, sizeof(size_t)), {arena_calloc(&a, nc + 1, sizeof(Bar)), arena_calloc(&a, nc + 1, sizeof(Bar))}};
  if (!order || !x.cond || !x.bar[0] || !x.bar[1]) {
    arena_free(&a);
    return report_fail(err, HL_ERR_NOMEM, "prescription", "out of memory");
  }
  report_condition_order(r, order);
  for (size_t i = 0; i < nc; i++) {
    const ResultsCondition *c = &r->conditions[order[i]];
    if (!c->has_prescription) continue;
    bars_of(r, c, &x.bar[0][x.n], &x.bar[1][x.n]);
    x.cond[x.n++] = order[i];
  }
  /* wide enough for the legend and a slot of 60 pt per level in each panel */
  double pw = fmax(o->panel_width * 1.2, 70.0 + 60.0 * (double)x.n), ph = o->panel_height * 1.2;
  double W = fmax(2 * pw, 480), H = ph + 22;
  pw = W / 2;
  char path[4096];
  cairo_status_t cs = CAIRO_STATUS_SUCCESS;
  if (o->png) {
    snprintf(path, sizeof path, "%s/prescription.png", dir);
    cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, (int)ceil(W * o->png_scale), (int)ceil(H * o->png_scale));
    cairo_t *cr = cairo_create(s);
    cairo_scale(cr, o->png_scale, o->png_scale);
    draw(cr, &x, pw, ph);
    cs = cairo_status(cr);
    cairo_destroy(cr);
    if (cs == CAIRO_STATUS_SUCCESS) cs = cairo_surface_write_to_png(s, path);
    cairo_surface_destroy(s);
  }
  if (cs == CAIRO_STATUS_SUCCESS && o->svg) {
    snprintf(path, sizeof path, "%s/prescription.svg", dir);
    cairo_surface_t *s = cairo_svg_surface_create(path, W, H);
    cairo_t *cr = cairo_create(s);
    draw(cr, &x, pw, ph);
    cs = cairo_status(cr);
    cairo_destroy(cr);
    cairo_surface_finish(s);
    if (cs == CAIRO_STATUS_SUCCESS) cs = cairo_surface_status(s);
    cairo_surface_destroy(s);
  }
  arena_free(&a);
  if (cs != CAIRO_STATUS_SUCCESS) return report_surface_fail(err, cs, path);
  *out = (ReportDrawn){1, 2, W, H};
  return HL_OK;
}
