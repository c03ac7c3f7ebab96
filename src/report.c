/* report.c: a study's report directory: tables, figures and the HTML page that shows them. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "report_impl.h"
#include "hypoload/fs.h"

void report_options_default(ReportOptions *o) {
  o->title = NULL;
  o->png = o->svg = 1;
  o->panel_width = 300;
  o->panel_height = 220;
  o->png_scale = 2;
  o->cycle_points = 101;
  o->figures = 1;
}

int report_fail(HlError *err, int status, const char *path, const char *what) {
  if (err) {
    err->code = status;
    if (status == HL_ERR_IO && errno)
      snprintf(err->msg, sizeof err->msg, "%.400s: %s: %s", path, what, strerror(errno));
    else
      snprintf(err->msg, sizeof err->msg, "%.400s: %s", path, what);
  }
  return status;
}

static int make_dir(const char *path, HlError *err) {
  struct stat st;
  if (stat(path, &st) == 0) {
    if (S_ISDIR(st.st_mode)) return HL_OK;
    errno = ENOTDIR;
    return report_fail(err, HL_ERR_IO, path, "cannot use as output directory");
  }
  HlError fe; /* create missing parents too (mkdir -p) */
  int rc = fs_mkdir_p(path, 0777, &fe);
  if (rc == HL_ERR_LIMIT) return report_fail(err, HL_ERR_INPUT, path, "path too long");
  if (rc != HL_OK) return report_fail(err, HL_ERR_IO, fe.file, "cannot create directory");
  return HL_OK;
}

typedef void (*TableFn)(FILE *f, const Results *r, ReportFormat fmt);

/* Writes dir/stem.ext through a temporary file renamed into place. */
static int write_file(const char *dir, const char *stem, const char *ext, TableFn fn, const Results *r,
                      ReportFormat fmt, HlError *err) {
  char path[4096];
  snprintf(path, sizeof path, "%s/%s.%s", dir, stem, ext);
  FsTmp t;
  errno = 0;
  if (fs_tmp_open(&t, path, NULL) != HL_OK) return report_fail(err, HL_ERR_IO, t.tmp, "cannot create");
  fn(t.f, r, fmt);
  if (fs_tmp_commit(&t, false, NULL) != HL_OK) return report_fail(err, HL_ERR_IO, path, "write failed");
  return HL_OK;
}

static const struct {
  const char *stem;
  TableFn fn;
} tables[] = {
    {"table1_grf", report_table1},       {"table2_joints", report_table2},
    {"quadriceps", report_quadriceps},   {"prescription", report_prescription},
    {"jobs", report_jobs},
};
#define NTABLES (sizeof tables / sizeof tables[0])

typedef struct {
  const Results *r;
  const ReportOptions *o;
  const ReportDrawn *drawn; /* per figure */
  const ReportDrawn *rx;    /* the prescription figure (drawn only with a band over the assumptions) */
  ReportDrawn mesh;         /* the mesh-check figure (report_mesh.c) */
  ReportMeshSummary mesh_sum;
} Page;

static const char css[] =
    "body{font-family:sans-serif;max-width:1100px;margin:1.5em auto;padding:0 1em;color:#222}"
    ".scroll{overflow-x:auto}table{border-collapse:collapse;margin:0.5em 0 1.5em;font-size:0.9em}"
    "caption{text-align:left;font-weight:bold;padding:0.3em 0}"
    "th,td{border:1px solid #bbb;padding:0.25em 0.6em;text-align:right}"
    "th{background:#eee}td:first-child,th:first-child{text-align:left}"
    "figure{margin:1em 0 2em}figure img{max-width:100%;height:auto;border:1px solid #ddd}"
    "figcaption{font-size:0.9em;color:#444}.fail{color:#b00;font-weight:bold}"
    "#figure-status{font-size:0.8em;color:#666}";

/* After every image has settled (load event), the page records how many figures decoded:
 * <p id="figure-status" data-loaded="k" data-total="n">. Tests read it back from the DOM. */
static const char status_script[] =
    "<script>\nwindow.addEventListener('load', function () {\n"
    "  var imgs = document.querySelectorAll('img.figure'), ok = 0;\n"
    "  for (var i = 0; i < imgs.length; i++) if (imgs[i].complete && imgs[i].naturalWidth > 0) ok++;\n"
    "  var s = document.getElementById('figure-status');\n"
    "  s.setAttribute('data-loaded', ok); s.setAttribute('data-total', imgs.length);\n"
    "  s.textContent = ok + ' of ' + imgs.length + ' figures loaded';\n"
    "});\n</script>\n";

static int write_html(const Page *pg, const char *dir, HlError *err) {
  const Results *r = pg->r;
  char path[4096];
  snprintf(path, sizeof path, "%s/report.html", dir);
  FsTmp t;
  errno = 0;
  if (fs_tmp_open(&t, path, NULL) != HL_OK) return report_fail(err, HL_ERR_IO, t.tmp, "cannot create");
  FILE *f = t.f;
  char title[512];
  if (pg->o->title) snprintf(title, sizeof title, "%s", pg->o->title);
  else snprintf(title, sizeof title, "hypoload report: %s", r->study);
  fputs("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>", f);
  report_html_text(f, title);
  fprintf(f, "</title>\n<style>%s</style>\n</head>\n<body>\n<h1>", css);
  report_html_text(f, title);
  fputs("</h1>\n<p>", f);
  size_t conv = 0, failed = 0, kept = 0;
  for (size_t i = 0; i < r->njobs; i++) {
    conv += r->jobs[i].status == RESULTS_JOB_CONVERGED;
    failed += r->jobs[i].status == RESULTS_JOB_FAILED;
    kept += r->jobs[i].kept && r->jobs[i].status == RESULTS_JOB_CONVERGED;
  }
  fprintf(f, "%zu jobs: %zu converged, %zu kept (one per trial), ", r->njobs, conv, kept);
  if (failed) fprintf(f, "<span class=\"fail\">%zu failed</span>", failed);
  else fputs("none failed", f);
  fputs(". Written by hypoload ", f);
  report_html_text(f, r->version);
  fputs(".</p>\n<h2>Tables</h2>\n", f);
  for (size_t t = 0; t < NTABLES; t++) {
    if (tables[t].fn == report_jobs) continue; /* last, after the figures */
    fputs("<div class=\"scroll\">\n", f);
    tables[t].fn(f, r, REPORT_HTML);
    fputs("</div>\n", f);
    fprintf(f, "<p><a href=\"%s.csv\">CSV</a> · <a href=\"%s.md\">Markdown</a></p>\n", tables[t].stem, tables[t].stem);
  }
  fputs("<h2>Figures</h2>\n<p id=\"figure-status\" data-loaded=\"0\" data-total=\"0\">figures not checked</p>\n", f);
  for (size_t i = 0; i < report_figure_count(); i++) {
    if (!pg->drawn[i].drawn) continue;
    const ReportFigure *fig = report_figure_at(i);
    const char *ext = pg->o->png ? "png" : "svg";
    fprintf(f, "<figure id=\"fig-%s\">\n<img class=\"figure\" src=\"figures/%s.%s\" alt=\"%s\" width=\"%.0f\">\n<figcaption>",
            fig->name, fig->name, ext, fig->title, pg->drawn[i].width);
    report_html_text(f, fig->caption);
    fputs(" Mean (line) ± 1 SD (band) over each condition's trials; 0-100 % = touchdown to next touchdown.", f);
    if (pg->o->svg && pg->o->png) fprintf(f, " <a href=\"figures/%s.svg\">SVG</a>", fig->name);
    fputs("</figcaption>\n</figure>\n", f);
  }
  if (pg->rx->drawn) {
    const char *ext = pg->o->png ? "png" : "svg";
    fprintf(f, "<figure id=\"fig-prescription\">\n<img class=\"figure\" src=\"figures/prescription.%s\" "
               "alt=\"Prescription\" width=\"%.0f\">\n<figcaption>", ext, pg->rx->width);
    report_html_text(f, "Repetitions and sets per session per level: the prescription (dot), the band over hops "
                        "(mean ± 1 SD, thick bar) and the band over the model assumptions tried (thin bar with caps; "
                        "the prescription table names the assumption that dominates it).");
    if (pg->o->svg && pg->o->png) fputs(" <a href=\"figures/prescription.svg\">SVG</a>", f);
    fputs("</figcaption>\n</figure>\n", f);
  }
  if (pg->mesh.drawn) {
    const char *ext = pg->o->png ? "png" : "svg";
    fprintf(f, "<figure id=\"fig-mesh\">\n<img class=\"figure\" src=\"figures/mesh.%s\" alt=\"Mesh check\" width=\"%.0f\">\n"
               "<figcaption>Mesh check: each kept job re-solved on twice its mesh, warm-started from its solution; the "
               "relative change of each output (one dot per job, red beyond the %g %% tolerance, grey band). %zu kept jobs "
               "compared, %zu beyond the tolerance, %zu re-solves not converged (the mesh of those was not checked).",
            ext, pg->mesh.width, 100 * RESULTS_CHECK_MESH_CHANGE, pg->mesh_sum.jobs, pg->mesh_sum.over, pg->mesh_sum.unconverged);
    if (pg->o->svg && pg->o->png) fputs(" <a href=\"figures/mesh.svg\">SVG</a>", f);
    fputs("</figcaption>\n</figure>\n", f);
  }
  if (r->nscalings) { /* studies that scale a subject */
    fputs("<h2>Scaling</h2>\n<div class=\"scroll\">\n", f);
    report_scaling(f, r, REPORT_HTML);
    fputs("</div>\n<p><a href=\"scaling.csv\">CSV</a> · <a href=\"scaling.md\">Markdown</a></p>\n", f);
  }
  fputs("<h2>Jobs</h2>\n", f);
  fputs("<div class=\"scroll\">\n", f);
  report_jobs(f, r, REPORT_HTML);
  fputs("</div>\n", f);
  fputs("<p><a href=\"jobs.csv\">CSV</a> · <a href=\"jobs.md\">Markdown</a></p>\n", f);
  fputs(status_script, f);
  fputs("</body>\n</html>\n", f);
  if (fs_tmp_commit(&t, false, NULL) != HL_OK) return report_fail(err, HL_ERR_IO, path, "write failed");
  return HL_OK;
}

int report_write(const Results *r, const ReportOptions *o, const char *dir, HlError *err) {
  ReportOptions def;
  if (!o) { report_options_default(&def); o = &def; }
  int st = make_dir(dir, err);
  if (st < 0) return st;
  for (size_t t = 0; t < NTABLES; t++) {
    if ((st = write_file(dir, tables[t].stem, "md", tables[t].fn, r, REPORT_MD, err)) < 0) return st;
    if ((st = write_file(dir, tables[t].stem, "csv", tables[t].fn, r, REPORT_CSV, err)) < 0) return st;
  }
  if (r->nscalings && ((st = write_file(dir, "scaling", "md", report_scaling, r, REPORT_MD, err)) < 0 ||
                        (st = write_file(dir, "scaling", "csv", report_scaling, r, REPORT_CSV, err)) < 0))
    return st;
  ReportDrawn drawn[16], rx = {0, 0, 0, 0};
  memset(drawn, 0, sizeof drawn);
  Page pg = {r, o, drawn, &rx, {0, 0, 0, 0}, {0, 0, 0}};
  if (o->figures && (o->png || o->svg)) {
    char figdir[4096];
    snprintf(figdir, sizeof figdir, "%s/figures", dir);
    if ((st = make_dir(figdir, err)) < 0) return st;
    for (size_t i = 0; i < report_figure_count() && i < 16; i++)
      if ((st = report_figure_write(r, o, report_figure_at(i), figdir, &drawn[i], err)) < 0) return st;
    if ((st = report_prescription_figure(r, o, figdir, &rx, err)) < 0) return st;
    if ((st = report_mesh_figure_write(r, o, figdir, &pg.mesh, &pg.mesh_sum, err)) < 0) return st;
  }
  return write_html(&pg, dir, err);
}
