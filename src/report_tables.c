/* report_tables.c: the report's tables in Markdown, CSV and HTML. Markdown and HTML show
 * "mean ± SD" in one cell (the paper's layout); CSV gives mean and SD their own columns and
 * full precision, for other tools. */
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "report_impl.h"
#include "results_impl.h"

typedef struct {
  FILE *f;
  ReportFormat fmt;
  int ncell;     /* cells written in the current row */
  int header;    /* the current row is the header */
  int ncols_md;  /* header cells, for the Markdown separator */
} E;

static void row_begin(E *e, int header) {
  e->ncell = 0;
  e->header = header;
  if (e->fmt == REPORT_HTML) fputs(header ? "<thead><tr>" : "<tr>", e->f);
}

/* A number as the CSV writes it ("-0.25", "1e-09", "-inf"): never guarded. */
static int csv_is_number(const char *s) {
  char *end;
  if (!*s) return 0;
  (void)strtod(s, &end);
  return *end == '\0';
}

/* A control character other than a line break or tab (an escape sequence in a name) as '?'. */
static void csv_char(FILE *f, char c) {
  unsigned char u = (unsigned char)c;
  fputc((u < 0x20 && u != '\n' && u != '\r' && u != '\t') || u == 0x7f ? '?' : c, f);
}

/* One CSV cell (RFC 4180): quoted when it holds a comma, quote or line break; a text cell that
 * a spreadsheet would run as a formula (starting with = + - @, a tab or CR) gets a leading
 * apostrophe, so a name like "=HYPERLINK(...)" stays text; escape characters show as '?'. */
static void csv_text(FILE *f, const char *s) {
  int guard = *s && strchr("=+-@\t\r", *s) && !csv_is_number(s);
  if (guard || strpbrk(s, ",\"\n\r")) {
    fputc('"', f);
    if (guard) fputc('\'', f);
    for (; *s; s++) {
      if (*s == '"') fputc('"', f);
      csv_char(f, *s);
    }
    fputc('"', f);
  } else {
    for (; *s; s++) csv_char(f, *s);
  }
}

/* One Markdown table cell: '|' escaped, line breaks as spaces, other control characters
 * (an escape sequence in a name) as '?'. */
static void md_text(FILE *f, const char *s) {
  for (; *s; s++) {
    unsigned char c = (unsigned char)*s;
    if (c == '|') fputs("\\|", f);
    else if (c == '\n' || c == '\r') fputc(' ', f);
    else if (c < 0x20 || c == 0x7f) fputc('?', f);
    else fputc(c, f);
  }
}

void report_html_text(FILE *f, const char *s) {
  for (; *s; s++) {
    switch (*s) {
    case '<': fputs("&lt;", f); break;
    case '>': fputs("&gt;", f); break;
    case '&': fputs("&amp;", f); break;
    case '"': fputs("&quot;", f); break;
    default: fputc(*s, f);
    }
  }
}

static void cell(E *e, const char *s) {
  switch (e->fmt) {
  case REPORT_MD:
    fputs(e->ncell ? " " : "| ", e->f);
    md_text(e->f, s);
    fputs(" |", e->f);
    break;
  case REPORT_CSV:
    if (e->ncell) fputc(',', e->f);
    csv_text(e->f, s);
    break;
  case REPORT_HTML:
    fputs(e->header ? "<th>" : "<td>", e->f);
    report_html_text(e->f, s);
    fputs(e->header ? "</th>" : "</td>", e->f);
    break;
  }
  e->ncell++;
}

static void row_end(E *e) {
  if (e->fmt == REPORT_HTML) {
    fputs(e->header ? "</tr></thead>\n<tbody>\n" : "</tr>\n", e->f);
    return;
  }
  fputc('\n', e->f);
  if (e->fmt == REPORT_MD && e->header) {
    fputc('|', e->f);
    for (int i = 0; i < e->ncell; i++) fputs("---|", e->f);
    fputc('\n', e->f);
  }
}

static void table_begin(E *e, const char *id, const char *caption) {
  if (e->fmt == REPORT_HTML) {
    fprintf(e->f, "<table id=\"%s\">\n<caption>", id);
    report_html_text(e->f, caption);
    fputs("</caption>\n", e->f);
  } else if (e->fmt == REPORT_MD) {
    fprintf(e->f, "%s\n\n", caption);
  }
}

static void table_end(E *e) {
  if (e->fmt == REPORT_HTML) fputs("</tbody>\n</table>\n", e->f);
}

/* Markdown tables end with a blank line so that files can be concatenated. */
static void table_close(E *e) {
  table_end(e);
  if (e->fmt == REPORT_MD) fputc('\n', e->f);
}

static void num_cell(E *e, double x, int digits) {
  char b[64];
  if (isnan(x)) snprintf(b, sizeof b, "%s", e->fmt == REPORT_CSV ? "" : "–");
  else if (isinf(x)) snprintf(b, sizeof b, "%s", x > 0 ? "inf" : "-inf");
  else if (e->fmt == REPORT_CSV) snprintf(b, sizeof b, "%.10g", x);
  else snprintf(b, sizeof b, "%.*f", digits, x);
  cell(e, b);
}

static void int_cell(E *e, long x) {
  char b[32];
  snprintf(b, sizeof b, "%ld", x);
  cell(e, b);
}

/* One "mean ± SD" cell, or two CSV cells. */
static void stat_cell(E *e, ResultsStat s, int digits) {
  if (e->fmt == REPORT_CSV) {
    num_cell(e, s.mean, digits);
    num_cell(e, s.n ? s.sd : NAN, digits);
    return;
  }
  char b[96];
  if (s.n == 0 || isnan(s.mean)) snprintf(b, sizeof b, "–");
  else snprintf(b, sizeof b, "%.*f ± %.*f", digits, s.mean, digits, s.sd);
  cell(e, b);
}

static void stat_head(E *e, const char *label, const char *csv_stem) {
  if (e->fmt != REPORT_CSV) { cell(e, label); return; }
  char b[128];
  snprintf(b, sizeof b, "%s_mean", csv_stem);
  cell(e, b);
  snprintf(b, sizeof b, "%s_sd", csv_stem);
  cell(e, b);
}

void report_condition_label(const ResultsCondition *c, char *buf, size_t n) {
  if (isfinite(c->gravity)) snprintf(buf, n, "%g g", c->gravity);
  else snprintf(buf, n, "%s", c->name);
}

/* Report order: increasing gravity (NaN last), ties in file order. key_less(a, b): a before b. */
static int key_less(const Results *r, size_t a, size_t b) {
  double ga = r->conditions[a].gravity, gb = r->conditions[b].gravity;
  if (isnan(ga) != isnan(gb)) return isnan(gb);
  if (!isnan(ga) && ga != gb) return ga < gb;
  return a < b;
}

/* The condition after index prev in report order (prev = SIZE_MAX: the first); SIZE_MAX at
 * the end. Quadratic, without a buffer: conditions are few. */
static size_t next_condition(const Results *r, size_t prev) {
  size_t best = SIZE_MAX;
  for (size_t i = 0; i < r->nconditions; i++) {
    if (prev != SIZE_MAX && !key_less(r, prev, i)) continue;
    if (best == SIZE_MAX || key_less(r, i, best)) best = i;
  }
  return best;
}

#define FOR_CONDITIONS(r, c)                                                          \
  for (size_t ci_ = next_condition((r), SIZE_MAX);                                   \
       ci_ != SIZE_MAX && ((c) = &(r)->conditions[ci_], 1); ci_ = next_condition((r), ci_))

void report_condition_order(const Results *r, size_t *order) {
  size_t k = 0;
  for (size_t i = next_condition(r, SIZE_MAX); i != SIZE_MAX; i = next_condition(r, i)) order[k++] = i;
}

/* Leading columns of a per-condition row: label (MD/HTML) or name, gravity, n (CSV). */
static void cond_head(E *e) {
  if (e->fmt == REPORT_CSV) { cell(e, "condition"); cell(e, "gravity"); cell(e, "n"); }
  else { cell(e, "condition"); cell(e, "n"); }
}

static void cond_cells(E *e, const ResultsCondition *c) {
  char lab[96];
  if (e->fmt == REPORT_CSV) {
    cell(e, c->name);
    num_cell(e, c->gravity, 2);
  } else {
    report_condition_label(c, lab, sizeof lab);
    cell(e, lab);
  }
  int_cell(e, (long)c->njobs);
}

void report_table1(FILE *f, const Results *r, ReportFormat fmt) {
  E e = {f, fmt, 0, 0, 0};
  const ResultsCondition *c;
  table_begin(&e, "table1", "Table 1. Vertical ground reaction force per hopping cycle (mean ± SD over trials).");
  row_begin(&e, 1);
  cond_head(&e);
  stat_head(&e, "peak (BW)", "grf_peak");
  stat_head(&e, "impulse (BW·s)", "grf_impulse");
  row_end(&e);
  FOR_CONDITIONS(r, c) {
    row_begin(&e, 0);
    cond_cells(&e, c);
    stat_cell(&e, c->grf_peak, 2);
    stat_cell(&e, c->grf_impulse, 2);
    row_end(&e);
  }
  table_close(&e);
}

void report_table2(FILE *f, const Results *r, ReportFormat fmt) {
  E e = {f, fmt, 0, 0, 0};
  const ResultsCondition *c;
  table_begin(&e, "table2",
              "Table 2. Net joint moments (peak N·m/kg, impulse N·m·s/kg) and vertical joint reaction forces "
              "(peak BW, impulse BW·s, compression positive) per hopping cycle (mean ± SD over trials).");
  row_begin(&e, 1);
  cell(&e, "quantity");
  cond_head(&e);
  for (size_t k = 0; k < r->njoints; k++) {
    char lab[96], stem[96];
    snprintf(lab, sizeof lab, "%s peak", r->joint_names[k]);
    snprintf(stem, sizeof stem, "%s_peak", r->joint_names[k]);
    stat_head(&e, lab, stem);
    snprintf(lab, sizeof lab, "%s impulse", r->joint_names[k]);
    snprintf(stem, sizeof stem, "%s_impulse", r->joint_names[k]);
    stat_head(&e, lab, stem);
  }
  row_end(&e);
  for (int q = 0; q < 2; q++) {
    FOR_CONDITIONS(r, c) {
      row_begin(&e, 0);
      cell(&e, q == 0 ? "NJM" : "JRF");
      cond_cells(&e, c);
      for (size_t k = 0; k < r->njoints; k++) {
        stat_cell(&e, q == 0 ? c->njm_peak[k] : c->jrf_peak[k], 2);
        stat_cell(&e, q == 0 ? c->njm_impulse[k] : c->jrf_impulse[k], 2);
      }
      row_end(&e);
    }
  }
  table_close(&e);
}

void report_quadriceps(FILE *f, const Results *r, ReportFormat fmt) {
  E e = {f, fmt, 0, 0, 0};
  const ResultsCondition *c;
  table_begin(&e, "quadriceps", "Peak quadriceps muscle forces per hopping cycle (N, mean ± SD over trials).");
  row_begin(&e, 1);
  cond_head(&e);
  for (size_t m = 0; r->nmuscles && m <= r->nmuscles; m++) {
    char stem[96];
    snprintf(stem, sizeof stem, "%s_peak", results_muscle_label(r, m));
    stat_head(&e, results_muscle_label(r, m), stem);
  }
  row_end(&e);
  FOR_CONDITIONS(r, c) {
    row_begin(&e, 0);
    cond_cells(&e, c);
    for (size_t m = 0; r->nmuscles && m <= r->nmuscles; m++) stat_cell(&e, c->quad_peak[m], 0);
    row_end(&e);
  }
  table_close(&e);
}

int report_has_sens_band(const Results *r) {
  for (size_t c = 0; c < r->nconditions; c++)
    if (r->conditions[c].has_prescription && r->conditions[c].band.present) return 1;
  return 0;
}

/* The band over the assumptions (check.sensitivity): "210–300 reps: 6–9 sets; dominated by
 * threshold (2 assumptions, 8 tried)". */
static void sens_cells(E *e, const ResultsCondition *c) {
  const ResultsSensBand *b = &c->band;
  if (e->fmt == REPORT_CSV) {
    if (!b->present) { for (int k = 0; k < 5; k++) cell(e, ""); return; }
    num_cell(e, b->reps_low, 0); num_cell(e, b->reps_high, 0);
    if (b->sets_low > 0) int_cell(e, b->sets_low); else cell(e, "");
    if (b->sets_high > 0) int_cell(e, b->sets_high); else cell(e, "");
    cell(e, b->dominant ? b->dominant : "");
    return;
  }
  if (!b->present) { cell(e, "–"); return; }
  char reps[96], sets[64], text[320];
  if (!isfinite(b->reps_low)) snprintf(reps, sizeof reps, "no growth under every assumption");
  else if (!isfinite(b->reps_high)) snprintf(reps, sizeof reps, "%.0f reps to no growth", b->reps_low);
  else if (floor(b->reps_low + 0.5) == floor(b->reps_high + 0.5)) snprintf(reps, sizeof reps, "%.0f reps", b->reps_low);
  else snprintf(reps, sizeof reps, "%.0f–%.0f reps", b->reps_low, b->reps_high);
  if (b->sets_low > 0 && !isfinite(b->reps_high)) snprintf(sets, sizeof sets, ": %ld sets to none", b->sets_low);
  else if (b->sets_low > 0 && b->sets_low == b->sets_high) snprintf(sets, sizeof sets, ": %ld sets", b->sets_low);
  else if (b->sets_low > 0) snprintf(sets, sizeof sets, ": %ld–%ld sets", b->sets_low, b->sets_high);
  else sets[0] = 0;
  int moved = b->dominant && !(floor(b->reps_low + 0.5) == floor(b->reps_high + 0.5));
  snprintf(text, sizeof text, "%s%s over the %zu tried%s%s", reps, sets, b->ntried, moved ? "; dominated by " : "",
           moved ? b->dominant : "");
  cell(e, text);
}

void report_prescription(FILE *f, const Results *r, ReportFormat fmt) {
  E e = {f, fmt, 0, 0, 0};
  const ResultsCondition *c;
  char cap[256];
  snprintf(cap, sizeof cap,
           "Prescription: repetitions of the hop to reach +%.2f %% quadriceps CSA in %g week(s), "
           "in sets of %d, %d sessions per week (law %s).",
           100 * r->adapt.target, r->adapt.weeks, r->adapt.reps_per_set, r->adapt.sessions_per_week,
           r->adapt.law ? r->adapt.law : "wisdom2015");
  table_begin(&e, "prescription", cap);
  row_begin(&e, 1);
  cell(&e, "condition");
  if (fmt == REPORT_CSV) cell(&e, "gravity");
  cell(&e, "hops");
  if (fmt == REPORT_CSV) { cell(&e, "reps_mean"); cell(&e, "reps_sd"); }
  else cell(&e, "repetitions (mean ± SD)");
  cell(&e, fmt == REPORT_CSV ? "sets_per_session" : "sets per session");
  cell(&e, "sessions");
  cell(&e, fmt == REPORT_CSV ? "weekly_sets" : "weekly sets");
  cell(&e, fmt == REPORT_CSV ? "weekly_reps" : "weekly reps");
  cell(&e, fmt == REPORT_CSV ? "session_time_s" : "session time (min)");
  cell(&e, fmt == REPORT_CSV ? "c_end" : "CSA after (× baseline)");
  cell(&e, "feasible");
  if (fmt != REPORT_CSV) cell(&e, "feasibility");
  if (fmt == REPORT_CSV) { cell(&e, "reps_low"); cell(&e, "reps_high"); cell(&e, "sets_low"); cell(&e, "sets_high"); }
  else cell(&e, "band over hops (± 1 SD)");
  int bands = report_has_sens_band(r); /* the columns only when the study ran check.sensitivity */
  if (bands && fmt == REPORT_CSV) {
    cell(&e, "reps_assumed_low"); cell(&e, "reps_assumed_high"); cell(&e, "sets_assumed_low"); cell(&e, "sets_assumed_high");
    cell(&e, "dominant");
  } else if (bands) {
    cell(&e, "band over the assumptions");
  }
  row_end(&e);
  FOR_CONDITIONS(r, c) {
    if (!c->has_prescription) continue;
    const AdaptPrescription *x = &c->rx;
    row_begin(&e, 0);
    char lab[96];
    report_condition_label(c, lab, sizeof lab);
    cell(&e, fmt == REPORT_CSV ? c->name : lab);
    if (fmt == REPORT_CSV) num_cell(&e, c->gravity, 2);
    int_cell(&e, (long)x->n_hops);
    if (fmt == REPORT_CSV) { num_cell(&e, x->reps_mean, 0); num_cell(&e, x->reps_sd, 0); }
    else {
      char b[96];
      if (isfinite(x->reps_mean)) snprintf(b, sizeof b, "%.0f ± %.0f", x->reps_mean, x->reps_sd);
      else snprintf(b, sizeof b, "none (no growth)");
      cell(&e, b);
    }
    if (x->sets_per_session > 0) int_cell(&e, x->sets_per_session);
    else cell(&e, fmt == REPORT_CSV ? "" : "–");
    int_cell(&e, x->sessions);
    int_cell(&e, x->weekly_sets);
    int_cell(&e, x->weekly_reps);
    num_cell(&e, fmt == REPORT_CSV ? x->session_time : x->session_time / 60, 1);
    num_cell(&e, x->c_end, 4);
    cell(&e, x->feasible ? "yes" : "no");
    if (fmt != REPORT_CSV) {
      char line[400];
      adapt_feasibility_line(&r->adapt, x, line, sizeof line);
      cell(&e, line);
    }
    /* the spread over hops carried through the rule: mean - SD and mean + SD repetitions and
     * the sets per session each implies (docs/REPORT.md) */
    double lo = x->reps_mean - x->reps_sd, hi = x->reps_mean + x->reps_sd;
    if (lo < 0) lo = 0;
    long slo = adapt_sets_for(&r->adapt, x->sessions, lo), shi = adapt_sets_for(&r->adapt, x->sessions, hi);
    int ok = isfinite(lo) && isfinite(hi) && x->n_hops > 1 && slo > 0 && shi > 0;
    if (fmt == REPORT_CSV) {
      if (ok) { num_cell(&e, lo, 0); num_cell(&e, hi, 0); int_cell(&e, slo); int_cell(&e, shi); }
      else for (int k = 0; k < 4; k++) cell(&e, "");
    } else if (ok) {
      char b[160];
      if (slo == shi) snprintf(b, sizeof b, "%.0f–%.0f reps: %ld sets", lo, hi, slo);
      else snprintf(b, sizeof b, "%.0f–%.0f reps: %ld–%ld sets", lo, hi, slo, shi);
      cell(&e, b);
    } else {
      cell(&e, "–");
    }
    if (bands) sens_cells(&e, c);
    row_end(&e);
  }
  table_close(&e);
}

void report_jobs(FILE *f, const Results *r, ReportFormat fmt) {
  E e = {f, fmt, 0, 0, 0};
  size_t kept = 0, nwarn = 0, nfail = 0, nchecked = 0;
  for (size_t i = 0; i < r->njobs; i++) {
    const ResultsJob *j = &r->jobs[i];
    if (!j->kept || j->status != RESULTS_JOB_CONVERGED) continue;
    kept++;
    nchecked += j->check.done != 0;
    nwarn += j->check.light == RESULTS_LIGHT_WARNING;
    nfail += j->check.light == RESULTS_LIGHT_FAILURE;
  }
  char cap[700];
  snprintf(cap, sizeof cap,
           "Jobs: solver status, tracking (RMSE within Hicks et al. 2015 thresholds) and reserve checks "
           "(peak |reserve| ≤ max(5 N·m, 10 %% of peak |NJM|)), and the credibility check (bounds, constraint rows, "
           "re-integration, residuals, mesh: pass / warning / failure with the reason). "
           "Kept jobs: %zu, of which %zu checked: %zu carry warnings, %zu failures.",
           kept, nchecked, nwarn, nfail);
  table_begin(&e, "jobs", cap);
  static const char *const head[] = {"subject", "condition", "trial", "guess", "status", "kept",
                                     "ipopt_status", "iterations", "cost", "tracking", "reserves", "message",
                                     "check", "check_reason"};
  static const char *const head_md[] = {"subject", "condition", "trial", "guess", "status", "kept",
                                        "Ipopt status", "iterations", "cost", "tracking", "reserves", "check", "message"};
  /* trials from motion capture add their IK's marker errors (other studies' tables stay as they were) */
  int mk = 0;
  for (size_t i = 0; i < r->njobs; i++) mk |= r->jobs[i].marker_errors.present;
  row_begin(&e, 1);
  if (fmt == REPORT_CSV)
    for (size_t i = 0; i < sizeof head / sizeof head[0]; i++) cell(&e, head[i]);
  else
    for (size_t i = 0; i < sizeof head_md / sizeof head_md[0]; i++) cell(&e, head_md[i]);
  if (mk && fmt == REPORT_CSV) cell(&e, "ik_marker_rms_m"), cell(&e, "ik_marker_max_m"), cell(&e, "ik_marker_max_name");
  else if (mk) cell(&e, "IK marker errors");
  row_end(&e);
  for (size_t i = 0; i < r->njobs; i++) {
    const ResultsJob *j = &r->jobs[i];
    const ResultsMarkerErrors *me = &j->marker_errors;
    row_begin(&e, 0);
    cell(&e, j->subject);
    cell(&e, j->condition);
    cell(&e, j->trial);
    cell(&e, j->guess);
    cell(&e, results_job_status_name(j->status));
    cell(&e, j->kept ? "yes" : "no");
    char b[160];
    if (fmt == REPORT_CSV || !*j->ipopt_message) snprintf(b, sizeof b, "%d", j->ipopt_status);
    else snprintf(b, sizeof b, "%d (%s)", j->ipopt_status, j->ipopt_message);
    cell(&e, b);
    int_cell(&e, j->iterations);
    num_cell(&e, j->cost, 4);
    const char *tp = j->ntracking ? (j->tracking_pass ? "pass" : "FAIL") : "–";
    const char *rp = j->nreserves ? (j->reserves_pass ? "pass" : "FAIL") : "–";
    if (fmt == REPORT_CSV) {
      cell(&e, j->ntracking ? (j->tracking_pass ? "pass" : "fail") : "");
      cell(&e, j->nreserves ? (j->reserves_pass ? "pass" : "fail") : "");
    } else {
      cell(&e, tp);
      cell(&e, rp);
    }
    char ck[1400];
    if (!j->check.done) snprintf(ck, sizeof ck, "%s", fmt == REPORT_CSV ? "" : "–");
    else if (fmt == REPORT_CSV) snprintf(ck, sizeof ck, "%s", results_light_name(j->check.light));
    else snprintf(ck, sizeof ck, "%s: %s", j->check.light == RESULTS_LIGHT_PASS ? "pass" : j->check.light == RESULTS_LIGHT_WARNING ? "WARNING" : j->check.light == RESULTS_LIGHT_FAILURE ? "FAILURE" : "none",
                  j->check.reason ? j->check.reason : "");
    if (fmt != REPORT_CSV) cell(&e, ck);
    cell(&e, j->message);
    if (fmt == REPORT_CSV) {
      cell(&e, ck);
      cell(&e, j->check.done && j->check.reason ? j->check.reason : "");
    }
    if (mk && fmt == REPORT_CSV) {
      if (me->present) num_cell(&e, me->rms, 6), num_cell(&e, me->max, 6), cell(&e, me->max_marker);
      else cell(&e, ""), cell(&e, ""), cell(&e, "");
    } else if (mk) {
      char m[300] = "–";
      if (me->present)
        snprintf(m, sizeof m, "RMS %.2f mm, max %.2f mm (%s at %.3f s), %ld frames", 1e3 * me->rms, 1e3 * me->max,
                 me->max_marker, me->max_time, me->frames);
      cell(&e, m);
    }
    row_end(&e);
  }
  table_close(&e);
}

/* Scaling: one row per scaled subject (studies with scaled(...) subjects only). */
void report_scaling(FILE *f, const Results *r, ReportFormat fmt) {
  E e = {f, fmt, 0, 0, 0};
  table_begin(&e, "scaling",
              "Scaling: each subject's generic model fitted to the static trial (scale factors of the bodies that "
              "changed, X Y Z when not uniform; masses to the subject's) and the static pose's marker errors "
              "after inverse kinematics, before the markers were placed.");
  row_begin(&e, 1);
  if (fmt == REPORT_CSV) {
    static const char *const h[] = {"subject", "model", "mass_before_kg", "mass_after_kg", "factors", "static_rms_m",
                                    "static_max_m", "static_max_marker"};
    for (size_t i = 0; i < sizeof h / sizeof *h; i++) cell(&e, h[i]);
  } else {
    static const char *const h[] = {"subject", "generic model", "mass", "scale factors", "static pose marker errors"};
    for (size_t i = 0; i < sizeof h / sizeof *h; i++) cell(&e, h[i]);
  }
  row_end(&e);
  for (size_t i = 0; i < r->nscalings; i++) {
    const ResultsScaling *x = &r->scalings[i];
    row_begin(&e, 0);
    cell(&e, x->subject);
    cell(&e, x->model);
    char b[4096];
    if (fmt == REPORT_CSV) num_cell(&e, x->mass_before, 6), num_cell(&e, x->mass_after, 6);
    else snprintf(b, sizeof b, "%.4g -> %.4g kg", x->mass_before, x->mass_after), cell(&e, b);
    size_t n = 0;
    b[0] = 0;
    for (size_t k = 0; k < x->nbodies && n + 200 < sizeof b; k++) {
      const double *v = &x->factors[3 * k];
      if (v[0] == v[1] && v[1] == v[2]) n += (size_t)snprintf(b + n, sizeof b - n, "%s%s %.4g", k ? ", " : "", x->bodies[k], v[0]);
      else n += (size_t)snprintf(b + n, sizeof b - n, "%s%s %.4g %.4g %.4g", k ? ", " : "", x->bodies[k], v[0], v[1], v[2]);
    }
    cell(&e, x->nbodies ? b : (fmt == REPORT_CSV ? "" : "none (1 1 1)"));
    if (fmt == REPORT_CSV) {
      if (x->placed) num_cell(&e, x->rms, 6), num_cell(&e, x->max, 6), cell(&e, x->max_marker);
      else cell(&e, ""), cell(&e, ""), cell(&e, "");
    } else {
      if (x->placed)
        snprintf(b, sizeof b, "RMS %.2f mm, max %.2f mm (%s), %ld markers", 1e3 * x->rms, 1e3 * x->max, x->max_marker, x->markers);
      else
        snprintf(b, sizeof b, "–");
      cell(&e, b);
    }
    row_end(&e);
  }
  table_close(&e);
}

/* A list of prescriptions (Markdown), one row per condition: see report.h. */
void report_prescription_list(FILE *out, const AdaptParams *p, const char *const *names,
                              const AdaptPrescription *rx, size_t n) {
  fprintf(out, "| condition | repetitions (mean +- SD) | sets of %d per session | weekly volume | feasibility |\n",
          p->reps_per_set);
  fprintf(out, "|---|---|---|---|---|\n");
  for (size_t i = 0; i < n; i++) {
    char line[400];
    adapt_feasibility_line(p, &rx[i], line, sizeof line);
    fputs("| ", out);
    md_text(out, names[i]);
    if (isfinite(rx[i].reps_mean) && rx[i].sets_per_session > 0)
      fprintf(out, " | %.0f +- %.0f | %ld | %ld sets = %ld reps | %s |\n", rx[i].reps_mean,
              rx[i].reps_sd, rx[i].sets_per_session, rx[i].weekly_sets, rx[i].weekly_reps, line);
    else
      fprintf(out, " | none | - | - | %s |\n", line);
  }
}
