/* report_plot.c: the report's figures (cairo): one panel per series column of a group, one
 * curve per condition (mean over its kept trials, with a band of +- 1 SD), against % of the
 * hop cycle [TD1, TD2]. The same drawing goes to a PNG and an SVG surface. */
#include <cairo/cairo-svg.h>
#include <cairo/cairo.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "report_impl.h"
#include "results_impl.h"

#define PI 3.14159265358979323846

/* ORDER REPORT_FIGURES */
static const ReportFigure figures[] = {
    {"grf", "grf", "Vertical ground reaction force", "Vertical ground reaction force over the hop cycle (Figure 3 of the paper)."},
    {"angles", "angle", "Joint angles", "Sagittal joint angles (Figure 4, top)."},
    {"moments", "moment", "Net joint moments", "Net joint moments normalised to body mass (Figure 4, bottom); extension and plantarflexion positive."},
    {"jrf", "jrf", "Vertical joint reaction forces", "Vertical joint reaction forces, compression positive."},
    {"activations", "activation", "Muscle activations", "Muscle activations (Figure 5)."},
    {"quadriceps", "quad", "Quadriceps forces", "Quadriceps muscle forces and their sum (Figure 6)."},
};

size_t report_figure_count(void) { return sizeof figures / sizeof figures[0]; }
const ReportFigure *report_figure_at(size_t i) { return i < report_figure_count() ? &figures[i] : NULL; }

/* Okabe-Ito colours (distinguishable with colour-vision deficiency), in condition order. */
static const double palette[][3] = {
    {0.000, 0.447, 0.698}, {0.835, 0.369, 0.000}, {0.000, 0.620, 0.451}, {0.800, 0.475, 0.655},
    {0.902, 0.624, 0.000}, {0.337, 0.706, 0.914}, {0.000, 0.000, 0.000}, {0.941, 0.894, 0.259}};
#define NPALETTE (sizeof palette / sizeof palette[0])

typedef struct {
  const char *name;   /* column name, or "sum" */
  double *mean, *sd;  /* [cond][pt]: ncond * npts */
  size_t *n;          /* [cond]: trials averaged */
} Panel;

typedef struct {
  const Results *r;
  const ReportFigure *fig;
  size_t npts, ncond, npanels;
  size_t *order;      /* conditions in report order */
  Panel *panels;
  const char *ylabel;
  double scale_unit;  /* rad -> deg etc. */
  int per_kg;         /* divide by body mass */
  double *buf;        /* npts scratch */
} Fig;

static int job_used(const ResultsJob *j) {
  return j->kept && j->status == RESULTS_JOB_CONVERGED && j->series.nrows >= 2 && j->t0 < j->t1;
}

static void axis_label(Fig *f) {
  const char *g = f->fig->group;
  f->scale_unit = 1;
  f->per_kg = 0;
  if (strcmp(g, "angle") == 0) { f->ylabel = "angle (deg)"; f->scale_unit = 180 / PI; }
  else if (strcmp(g, "moment") == 0) { f->ylabel = "moment (N·m/kg)"; f->per_kg = 1; }
  else if (strcmp(g, "grf") == 0) f->ylabel = "force (BW)";
  else if (strcmp(g, "jrf") == 0) f->ylabel = "force (BW)";
  else if (strcmp(g, "activation") == 0) f->ylabel = "activation (0-1)";
  else if (strcmp(g, "quad") == 0) f->ylabel = "force (N)";
  else f->ylabel = g;
}

static Panel *panel_find(Fig *f, const char *name) {
  for (size_t p = 0; p < f->npanels; p++)
    if (strcmp(f->panels[p].name, name) == 0) return &f->panels[p];
  return NULL;
}

/* Adds trial sample x[npts] to the running sums of panel p, condition ci (Welford). */
static void accumulate(Fig *f, Panel *p, size_t ci, const double *x) {
  size_t n = ++p->n[ci];
  double *m = p->mean + ci * f->npts, *s = p->sd + ci * f->npts;
  for (size_t k = 0; k < f->npts; k++) {
    double d = x[k] - m[k];
    m[k] += d / (double)n;
    s[k] += d * (x[k] - m[k]); /* sum of squares until finish() */
  }
}

static void finish(Fig *f) {
  for (size_t p = 0; p < f->npanels; p++)
    for (size_t c = 0; c < f->ncond; c++) {
      size_t n = f->panels[p].n[c];
      double *s = f->panels[p].sd + c * f->npts;
      for (size_t k = 0; k < f->npts; k++) s[k] = n > 1 ? sqrt(s[k] / (double)(n - 1)) : 0;
    }
}

static size_t cond_slot(const Fig *f, const char *name) {
  for (size_t i = 0; i < f->ncond; i++)
    if (strcmp(f->r->conditions[f->order[i]].name, name) == 0) return i;
  return SIZE_MAX;
}

static int collect(Fig *f, Arena *a) {
  const Results *r = f->r;
  const char *g = f->fig->group;
  size_t cap = 0;
  for (size_t i = 0; i < r->njobs; i++)
    if (job_used(&r->jobs[i])) cap += r->jobs[i].series.ncols;
  int want_sum = strcmp(g, "quad") == 0 && r->nmuscles > 0;
  cap += (size_t)want_sum;
  f->panels = arena_calloc(a, cap ? cap : 1, sizeof *f->panels);
  f->buf = arena_calloc(a, f->npts, sizeof *f->buf);
  double *sum = arena_calloc(a, f->npts, sizeof *sum);
  if (!f->panels || !f->buf || !sum) return HL_ERR_NOMEM;
  for (int pass = 0; pass < 2; pass++) { /* pass 0 lists the panels, pass 1 fills them */
    for (size_t i = 0; i < r->njobs; i++) {
      const ResultsJob *j = &r->jobs[i];
      if (!job_used(j)) continue;
      size_t ci = cond_slot(f, j->condition);
      if (ci == SIZE_MAX) continue;
      const ResultsSeries *s = &j->series;
      size_t nq = 0;
      memset(sum, 0, f->npts * sizeof *sum);
      for (size_t c = 0; c < s->ncols; c++) {
        if (strcmp(s->groups[c], g) != 0) continue;
        Panel *p = panel_find(f, s->names[c]);
        if (pass == 0) {
          if (!p) f->panels[f->npanels++].name = s->names[c];
          continue;
        }
        if (results_series_cycle(s, c, j->t0, j->t1, f->npts, f->buf) < 0) continue;
        double k = f->scale_unit / (f->per_kg ? j->body_mass : 1);
        for (size_t q = 0; q < f->npts; q++) f->buf[q] *= k;
        accumulate(f, p, ci, f->buf);
        for (size_t m = 0; want_sum && m < r->nmuscles; m++)
          if (strcmp(s->names[c], r->muscle_names[m]) == 0) {
            nq++;
            for (size_t q = 0; q < f->npts; q++) sum[q] += f->buf[q];
          }
      }
      if (pass == 1 && want_sum && nq == r->nmuscles) accumulate(f, panel_find(f, "sum"), ci, sum);
    }
    if (pass == 0) {
      if (want_sum && f->npanels > 0) f->panels[f->npanels++].name = "sum";
      for (size_t p = 0; p < f->npanels; p++) {
        Panel *pn = &f->panels[p];
        pn->mean = arena_calloc(a, f->ncond * f->npts, sizeof *pn->mean);
        pn->sd = arena_calloc(a, f->ncond * f->npts, sizeof *pn->sd);
        pn->n = arena_calloc(a, f->ncond, sizeof *pn->n);
        if (!pn->mean || !pn->sd || !pn->n) return HL_ERR_NOMEM;
      }
    }
  }
  finish(f);
  return HL_OK;
}

/* ---- drawing ---------------------------------------------------------------------------------- */

/* A "nice" tick step (1, 2, 2.5 or 5 x 10^k) giving about n intervals over span. */
double report_nice_step(double span, int n) {
  double raw = span / n, p = pow(10, floor(log10(raw))), m = raw / p;
  double s = m < 1.5 ? 1 : m < 2.25 ? 2 : m < 3.5 ? 2.5 : m < 7.5 ? 5 : 10;
  return s * p;
}

void report_text_at(cairo_t *cr, const char *s, double x, double y, double ax, double ay) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, s, &e);
  cairo_move_to(cr, x - ax * e.width - e.x_bearing, y + ay * e.height - (e.height + e.y_bearing));
  cairo_show_text(cr, s);
}

/* Tick label with as many decimals as the step needs (2.5 -> "7.5", 0.025 -> "0.075"). */
void report_fmt_tick(char *b, size_t n, double v, double step) {
  int dec = 0;
  for (double k = step; dec < 8 && fabs(k - round(k)) > 1e-6 * fabs(k); k *= 10) dec++;
  if (fabs(v) < step * 1e-9) v = 0; /* no "-0.0" */
  snprintf(b, n, "%.*f", dec, v);
}

static void panel_range(const Fig *f, const Panel *p, double *lo, double *hi) {
  *lo = INFINITY;
  *hi = -INFINITY;
  for (size_t c = 0; c < f->ncond; c++) {
    if (!p->n[c]) continue;
    for (size_t k = 0; k < f->npts; k++) {
      double m = p->mean[c * f->npts + k], s = p->sd[c * f->npts + k];
      if (!isfinite(m)) continue;
      if (m - s < *lo) *lo = m - s;
      if (m + s > *hi) *hi = m + s;
    }
  }
  if (!(*lo <= *hi) || !isfinite(*hi - *lo)) { *lo = 0; *hi = 1; } /* no data, or beyond plotting */
  if (*hi - *lo < 1e-12 * (fabs(*hi) + 1)) { *lo -= 0.5 * (fabs(*lo) + 1e-3); *hi += 0.5 * (fabs(*hi) + 1e-3); }
  double pad = 0.05 * (*hi - *lo);
  /* a signal that never crosses zero keeps zero as its axis end (no band below a force of 0) */
  *lo = *lo >= 0 && *lo - pad < 0 ? 0 : *lo - pad;
  *hi = *hi <= 0 && *hi + pad > 0 ? 0 : *hi + pad;
}

/* Device coordinates stay finite and moderate: cairo's fixed-point paths overflow beyond
 * about 2^23, and the clip hides anything outside the panel anyway. */
static double clamp_y(double y) { return y < -1e5 ? -1e5 : y > 1e5 ? 1e5 : y; }

static int all_finite(const double *m, const double *s, size_t n) {
  for (size_t k = 0; k < n; k++)
    if (!isfinite(m[k]) || !isfinite(s[k])) return 0;
  return 1;
}

static void draw_panel(cairo_t *cr, const Fig *f, const Panel *p, double x0, double y0, double w, double h) {
  const double ml = 52, mr = 16, mt = 22, mb = 38; /* margins, pt */
  double px = x0 + ml, py = y0 + mt, pw = w - ml - mr, ph = h - mt - mb;
  double lo, hi;
  panel_range(f, p, &lo, &hi);
  double step = report_nice_step(hi - lo, 5);
  lo = floor(lo / step) * step;
  hi = ceil(hi / step) * step;
#define X(u) (px + (u) / 100.0 * pw)
#define Y(v) clamp_y(py + ph - ((v) - lo) / (hi - lo) * ph)
  /* grid and ticks */
  report_y_grid(cr, px, py, pw, ph, lo, hi, step);
  char b[32];
  for (int u = 0; u <= 100; u += 20) {
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    cairo_move_to(cr, X(u), py);
    cairo_line_to(cr, X(u), py + ph);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
    snprintf(b, sizeof b, "%d", u);
    report_text_at(cr, b, X(u), py + ph + 4, 0.5, 1);
  }
  if (lo < 0 && hi > 0) { /* the zero line */
    cairo_set_source_rgb(cr, 0.55, 0.55, 0.55);
    cairo_move_to(cr, px, Y(0));
    cairo_line_to(cr, px + pw, Y(0));
    cairo_stroke(cr);
  }
  /* bands, then mean lines on top */
  cairo_save(cr);
  cairo_rectangle(cr, px, py, pw, ph);
  cairo_clip(cr);
  for (int layer = 0; layer < 2; layer++)
    for (size_t c = 0; c < f->ncond; c++) {
      if (!p->n[c]) continue;
      const double *col = palette[c % NPALETTE];
      const double *m = p->mean + c * f->npts, *s = p->sd + c * f->npts;
      double du = 100.0 / (double)(f->npts - 1);
      if (layer == 0) {
        if (p->n[c] < 2 || !all_finite(m, s, f->npts)) continue;
        for (size_t k = 0; k < f->npts; k++) cairo_line_to(cr, X(k * du), Y(m[k] + s[k]));
        for (size_t k = f->npts; k-- > 0;) cairo_line_to(cr, X(k * du), Y(m[k] - s[k]));
        cairo_close_path(cr);
        cairo_set_source_rgba(cr, col[0], col[1], col[2], 0.22);
        cairo_fill(cr);
      } else {
        for (size_t k = 0; k < f->npts; k++) { /* a gap (NaN sample) breaks the line */
          if (isfinite(m[k])) cairo_line_to(cr, X(k * du), Y(m[k]));
          else cairo_new_sub_path(cr);
        }
        cairo_set_source_rgb(cr, col[0], col[1], col[2]);
        cairo_set_line_width(cr, 1.6);
        cairo_stroke(cr);
      }
    }
  cairo_restore(cr);
  report_panel_frame(cr, x0, y0, px, py, pw, ph, "hop cycle (%)", f->ylabel, p->name);
#undef X
#undef Y
}

typedef struct {
  size_t cols, rows;
  double pw, ph, legend_h, title_h, w, h;
} Layout;

#define LEGEND_ROW 18.0 /* pt per legend line */
#define MIN_WIDTH 560.0 /* pt: a one-panel figure still has room for its title and legend */

static void legend_label(const Fig *f, size_t c, char *lab, size_t n) {
  const ResultsCondition *cd = &f->r->conditions[f->order[c]];
  char name[96];
  report_condition_label(cd, name, sizeof name);
  size_t k = 0;
  for (size_t p = 0; p < f->npanels; p++) if (f->panels[p].n[c] > k) k = f->panels[p].n[c];
  snprintf(lab, n, "%s (n = %zu)", name, k);
}

/* Lays out the legend from x = 10 at width w: calls put(c, x, row) per entry; returns rows. */
static size_t legend_flow(cairo_t *cr, const Fig *f, double w, void (*put)(cairo_t *, const Fig *, size_t, double, double, const char *), double y0) {
  cairo_set_font_size(cr, 10);
  double x = 10;
  size_t row = 0;
  for (size_t c = 0; c < f->ncond; c++) {
    char lab[128];
    legend_label(f, c, lab, sizeof lab);
    cairo_text_extents_t e;
    cairo_text_extents(cr, lab, &e);
    double need = 27 + e.x_advance + 16;
    if (x > 10 && x + need > w) { row++; x = 10; }
    if (put) put(cr, f, c, x, y0 + (double)row * LEGEND_ROW + LEGEND_ROW / 2, lab);
    x += need;
  }
  return f->ncond ? row + 1 : 0;
}

static Layout layout(const Fig *f, const ReportOptions *o) {
  Layout L;
  L.cols = f->npanels < 3 ? f->npanels : 3;
  if (f->npanels == 4) L.cols = 2;
  L.rows = (f->npanels + L.cols - 1) / L.cols;
  L.pw = o->panel_width;
  L.ph = o->panel_height;
  L.w = (double)L.cols * L.pw;
  if (L.w < MIN_WIDTH) { L.w = MIN_WIDTH; L.pw = L.w / (double)L.cols; }
  L.title_h = 26;
  cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, 4, 4); /* to measure text */
  cairo_t *cr = cairo_create(s);
  L.legend_h = (double)legend_flow(cr, f, L.w, NULL, 0) * LEGEND_ROW + 6;
  cairo_destroy(cr);
  cairo_surface_destroy(s);
  L.h = L.title_h + L.legend_h + (double)L.rows * L.ph;
  return L;
}

static void legend_entry(cairo_t *cr, const Fig *f, size_t c, double x, double y, const char *lab) {
  (void)f;
  const double *col = palette[c % NPALETTE];
  cairo_set_source_rgba(cr, col[0], col[1], col[2], 0.22);
  cairo_rectangle(cr, x, y - 5, 22, 10);
  cairo_fill(cr);
  cairo_set_source_rgb(cr, col[0], col[1], col[2]);
  cairo_set_line_width(cr, 1.8);
  cairo_move_to(cr, x, y);
  cairo_line_to(cr, x + 22, y);
  cairo_stroke(cr);
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  report_text_at(cr, lab, x + 27, y, 0, 0.5);
}

static void draw(cairo_t *cr, const Fig *f, const Layout *L) {
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
  cairo_set_font_size(cr, 13);
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  char title[160];
  snprintf(title, sizeof title, "%s (mean ± SD over trials)", f->fig->title);
  report_text_at(cr, title, 10, 8, 0, 1);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  legend_flow(cr, f, L->w, legend_entry, L->title_h);
  for (size_t p = 0; p < f->npanels; p++) {
    double px = (double)(p % L->cols) * L->pw, py = L->title_h + L->legend_h + (double)(p / L->cols) * L->ph;
    draw_panel(cr, f, &f->panels[p], px, py, L->pw, L->ph);
  }
}

static void draw_fig(cairo_t *cr, const void *ud) {
  const struct { const Fig *f; const Layout *L; } *u = ud;
  draw(cr, u->f, u->L);
}

int report_surface_fail(HlError *err, cairo_status_t st, const char *path) {
  if (err) {
    err->code = st == CAIRO_STATUS_WRITE_ERROR ? HL_ERR_IO : st == CAIRO_STATUS_NO_MEMORY ? HL_ERR_NOMEM : HL_ERR_TOOL;
    snprintf(err->msg, sizeof err->msg, "%.500s: %s", path, cairo_status_to_string(st));
  }
  return err ? err->code : HL_ERR_TOOL;
}

int report_figure_write(const Results *r, const ReportOptions *o, const ReportFigure *fig,
                        const char *dir, ReportDrawn *out, HlError *err) {
  *out = (ReportDrawn){0, 0, 0, 0};
  if (o->cycle_points < 2 || !(o->panel_width > 100) || !(o->panel_height > 80) || !(o->png_scale > 0))
    return report_fail(err, HL_ERR_INPUT, fig->name, "figure options out of range");
  Arena a;
  arena_init(&a);
  Fig f = {r, fig, o->cycle_points, r->nconditions, 0, NULL, NULL, NULL, 1, 0, NULL};
  f.order = arena_calloc(&a, r->nconditions ? r->nconditions : 1, sizeof *f.order);
  if (!f.order) { arena_free(&a); return report_fail(err, HL_ERR_NOMEM, fig->name, "out of memory"); }
  report_condition_order(r, f.order);
  axis_label(&f);
  int st = collect(&f, &a);
  if (st < 0) { arena_free(&a); return report_fail(err, st, fig->name, "out of memory"); }
  if (f.npanels == 0) { arena_free(&a); return HL_OK; }
  Layout L = layout(&f, o);
  struct { const Fig *f; const Layout *L; } ud = {&f, &L};
  st = report_render(o, dir, fig->name, L.w, L.h, draw_fig, &ud, err);
  if (st < 0) { arena_free(&a); return st; }
  arena_free(&a);
  *out = (ReportDrawn){1, f.npanels, L.w, L.h};
  return HL_OK;
}

void report_panel_frame(cairo_t *cr, double x0, double y0, double px, double py, double pw, double ph,
                        const char *xlabel, const char *ylabel, const char *title) {
  cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
  cairo_set_line_width(cr, 0.8);
  cairo_rectangle(cr, px, py, pw, ph);
  cairo_stroke(cr);
  cairo_set_font_size(cr, 10);
  if (xlabel) report_text_at(cr, xlabel, px + pw / 2, py + ph + 18, 0.5, 1);
  cairo_save(cr);
  cairo_translate(cr, x0 + 12, py + ph / 2);
  cairo_rotate(cr, -PI / 2);
  report_text_at(cr, ylabel, 0, 0, 0.5, 0.5);
  cairo_restore(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
  cairo_set_font_size(cr, 11);
  report_text_at(cr, title, px + pw / 2, y0 + 6, 0.5, 1);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
}

void report_y_grid(cairo_t *cr, double px, double py, double pw, double ph, double lo, double hi, double step) {
  cairo_set_line_width(cr, 0.5);
  cairo_set_font_size(cr, 9);
  char b[32];
  /* ticks by index: v += step could stand still where step is below the spacing of doubles */
  double nt = round((hi - lo) / step);
  for (int i = 0; i <= (nt < 50 ? (int)nt : 50); i++) {
    double v = lo + i * step, y = clamp_y(py + ph - (v - lo) / (hi - lo) * ph);
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    cairo_move_to(cr, px, y);
    cairo_line_to(cr, px + pw, y);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
    report_fmt_tick(b, sizeof b, v, step);
    report_text_at(cr, b, px - 4, y, 1, 0.5);
  }
}

int report_render(const ReportOptions *o, const char *dir, const char *name, double w, double h,
                  void (*paint)(cairo_t *, const void *), const void *ud, HlError *err) {
  char path[4096];
  if (o->png) {
    snprintf(path, sizeof path, "%s/%s.png", dir, name);
    cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, (int)ceil(w * o->png_scale), (int)ceil(h * o->png_scale));
    cairo_t *cr = cairo_create(s);
    cairo_scale(cr, o->png_scale, o->png_scale);
    paint(cr, ud);
    cairo_status_t cs = cairo_status(cr);
    cairo_destroy(cr);
    if (cs == CAIRO_STATUS_SUCCESS) cs = cairo_surface_write_to_png(s, path);
    cairo_surface_destroy(s);
    if (cs != CAIRO_STATUS_SUCCESS) return report_surface_fail(err, cs, path);
  }
  if (o->svg) {
    snprintf(path, sizeof path, "%s/%s.svg", dir, name);
    cairo_surface_t *s = cairo_svg_surface_create(path, w, h);
    cairo_t *cr = cairo_create(s);
    paint(cr, ud);
    cairo_status_t cs = cairo_status(cr);
    cairo_destroy(cr);
    cairo_surface_finish(s);
    if (cs == CAIRO_STATUS_SUCCESS) cs = cairo_surface_status(s);
    cairo_surface_destroy(s);
    if (cs != CAIRO_STATUS_SUCCESS) return report_surface_fail(err, cs, path);
  }
  return HL_OK;
}
