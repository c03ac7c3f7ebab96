/* report_mesh.c: the report's mesh-check figure: per output of the 2N re-solve (knee JRF peak and
 * impulse, quadriceps peak, repetitions), the relative change of every kept job, by condition,
 * against the tolerance band (docs/RESULTS.md "Credibility checks"). */
#include <cairo/cairo.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "report_impl.h"

#define PI 3.14159265358979323846
enum { MESH_MAX_PANELS = 8 };

typedef struct {
  const Results *r;
  size_t order[64], ncond;   /* conditions in report order (at most 64 drawn) */
  const char *panel[MESH_MAX_PANELS];
  size_t npanels;
  ReportMeshSummary sum;
} MeshFig;

static int job_used(const ResultsJob *j) { return j->kept && j->status == RESULTS_JOB_CONVERGED && j->check.nmesh > 0; }

static size_t slot_of(const MeshFig *f, const char *cond) {
  for (size_t i = 0; i < f->ncond; i++)
    if (!strcmp(f->r->conditions[f->order[i]].name, cond)) return i;
  return SIZE_MAX;
}

/* The panels (output names, in first-seen order) and the counts of the caption. */
static void collect(MeshFig *f) {
  const Results *r = f->r;
  size_t all[256];
  size_t nc = r->nconditions < 256 ? r->nconditions : 256;
  report_condition_order(r, all);
  f->ncond = nc < 64 ? nc : 64;
  memcpy(f->order, all, f->ncond * sizeof *f->order);
  for (size_t i = 0; i < r->njobs; i++) {
    const ResultsJob *j = &r->jobs[i];
    if (!job_used(j) || slot_of(f, j->condition) == SIZE_MAX) continue;
    int over = 0, unconv = 0;
    for (size_t k = 0; k < j->check.nmesh; k++) {
      const ResultsFinding *m = &j->check.mesh[k];
      if (isnan(m->value)) { unconv = 1; continue; }
      over |= !(fabs(m->value) <= RESULTS_CHECK_MESH_CHANGE);
      size_t p = 0;
      while (p < f->npanels && strcmp(f->panel[p], m->name)) p++;
      if (p == f->npanels && p < MESH_MAX_PANELS) f->panel[f->npanels++] = m->name;
    }
    f->sum.jobs++;
    f->sum.over += over;
    f->sum.unconverged += unconv;
  }
}

/* |change| range of a panel in %, at least twice the tolerance, capped (an infinite change
 * is drawn at the edge). */
static double panel_span(const MeshFig *f, const char *name) {
  double m = 2 * 100 * RESULTS_CHECK_MESH_CHANGE;
  for (size_t i = 0; i < f->r->njobs; i++) {
    const ResultsJob *j = &f->r->jobs[i];
    if (!job_used(j)) continue;
    for (size_t k = 0; k < j->check.nmesh; k++)
      if (!strcmp(j->check.mesh[k].name, name) && isfinite(j->check.mesh[k].value))
        m = fmax(m, 100 * fabs(j->check.mesh[k].value) * 1.1);
  }
  return m > 1000 ? 1000 : m;
}

static void draw_panel(cairo_t *cr, const MeshFig *f, const char *name, double x0, double y0, double w, double h) {
  const double ml = 52, mr = 12, mt = 22, mb = 38;
  double px = x0 + ml, py = y0 + mt, pw = w - ml - mr, ph = h - mt - mb;
  double span = panel_span(f, name), step = report_nice_step(2 * span, 6);
  double hi = ceil(span / step) * step, lo = -hi, tol = 100 * RESULTS_CHECK_MESH_CHANGE;
#define Y(v) (py + ph - ((v) - lo) / (hi - lo) * ph)
  cairo_set_source_rgb(cr, 0.92, 0.92, 0.92); /* the tolerance band */
  cairo_rectangle(cr, px, Y(tol), pw, Y(-tol) - Y(tol));
  cairo_fill(cr);
  report_y_grid(cr, px, py, pw, ph, lo, hi, step);
  cairo_set_source_rgb(cr, 0.55, 0.55, 0.55); /* the zero line */
  cairo_move_to(cr, px, Y(0));
  cairo_line_to(cr, px + pw, Y(0));
  cairo_stroke(cr);
  double cw = f->ncond ? pw / (double)f->ncond : pw;
  for (size_t c = 0; c < f->ncond; c++) {
    char lab[96];
    report_condition_label(&f->r->conditions[f->order[c]], lab, sizeof lab);
    cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
    report_text_at(cr, lab, px + (c + 0.5) * cw, py + ph + 4, 0.5, 1);
  }
  /* one dot per kept job, spread across its condition's slot in job order */
  size_t seen[64] = {0}, count[64] = {0};
  for (size_t i = 0; i < f->r->njobs; i++) {
    size_t s = job_used(&f->r->jobs[i]) ? slot_of(f, f->r->jobs[i].condition) : SIZE_MAX;
    if (s != SIZE_MAX) count[s]++;
  }
  for (size_t i = 0; i < f->r->njobs; i++) {
    const ResultsJob *j = &f->r->jobs[i];
    size_t s = job_used(j) ? slot_of(f, j->condition) : SIZE_MAX;
    if (s == SIZE_MAX) continue;
    double x = px + (s + (seen[s] + 1.0) / (count[s] + 1.0)) * cw;
    seen[s]++;
    for (size_t k = 0; k < j->check.nmesh; k++) {
      const ResultsFinding *m = &j->check.mesh[k];
      if (strcmp(m->name, name)) continue;
      double v = 100 * m->value;
      if (isnan(v)) continue;
      v = v > hi ? hi : v < lo ? lo : v;
      int over = !(fabs(m->value) <= RESULTS_CHECK_MESH_CHANGE);
      cairo_arc(cr, x, Y(v), 3.2, 0, 2 * PI);
      if (over) cairo_set_source_rgb(cr, 0.80, 0.20, 0.10);
      else cairo_set_source_rgb(cr, 0.00, 0.45, 0.70);
      cairo_fill(cr);
    }
  }
  report_panel_frame(cr, x0, y0, px, py, pw, ph, NULL, "change on 2N (%)", name);
#undef Y
}

static void draw(cairo_t *cr, const MeshFig *f, size_t cols, double pw, double ph, double title_h) {
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
  cairo_set_font_size(cr, 13);
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  char title[200];
  snprintf(title, sizeof title, "Mesh check: change of each kept job's outputs on 2N intervals (tolerance %g %%)",
           100 * RESULTS_CHECK_MESH_CHANGE);
  report_text_at(cr, title, 10, 8, 0, 1);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  for (size_t p = 0; p < f->npanels; p++)
    draw_panel(cr, f, f->panel[p], (double)(p % cols) * pw, title_h + (double)(p / cols) * ph, pw, ph);
}

typedef struct {
  const MeshFig *f;
  size_t cols;
  double pw, ph, title_h;
} MeshPaint;

static void paint(cairo_t *cr, const void *ud) {
  const MeshPaint *m = ud;
  draw(cr, m->f, m->cols, m->pw, m->ph, m->title_h);
}

int report_mesh_figure_write(const Results *r, const ReportOptions *o, const char *dir, ReportDrawn *out,
                             ReportMeshSummary *sum, HlError *err) {
  *out = (ReportDrawn){0, 0, 0, 0};
  MeshFig f = {.r = r};
  collect(&f);
  if (sum) *sum = f.sum;
  if (f.npanels == 0) return HL_OK;
  size_t cols = f.npanels < 2 ? 1 : 2, rows = (f.npanels + cols - 1) / cols;
  double pw = fmax(o->panel_width, 60.0 * (double)f.ncond + 64), ph = o->panel_height, title_h = 28;
  double w = fmax((double)cols * pw, 620), h = title_h + (double)rows * ph;
  pw = w / (double)cols;
  MeshPaint mp = {&f, cols, pw, ph, title_h};
  int st = report_render(o, dir, "mesh", w, h, paint, &mp, err);
  if (st < 0) return st;
  *out = (ReportDrawn){1, f.npanels, w, h};
  return HL_OK;
}
