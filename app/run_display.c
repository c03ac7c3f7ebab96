/* run_display.c: the run's progress on the terminal: a live area (one line per running job and a
 * progress bar) on a tty, plain event lines otherwise. */
#include <math.h>
#include <stdio.h>

#include "hypoload/term.h"
#include "run_state.h"

static void fmt_time(double s, char *out, size_t cap) {
  if (!isfinite(s) || s < 0) { snprintf(out, cap, "--:--"); return; }
  long t = (long)(s + 0.5);
  if (t >= 3600) snprintf(out, cap, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
  else snprintf(out, cap, "%ld:%02ld", t / 60, t % 60);
}

void run_bar_text(Run *r, char *out, size_t cap) {
  double frac = r->total ? (double)r->finished / (double)r->total : 1;
  int w = 24, fill = (int)(frac * w + 0.5);
  char bar[32], eta[32], el[32];
  for (int i = 0; i < w; i++) bar[i] = i < fill ? '#' : '.';
  bar[w] = 0;
  /* Left: unfinished jobs times the mean job time, spread over the workers in use. */
  double left = NAN;
  if (r->finished > 0 && r->work > 0) {
    int w2 = r->cfg->workers < 1 ? 1 : r->cfg->workers;
    left = (double)(r->total - r->finished) * (r->work / (double)r->finished) / w2;
  }
  fmt_time(left, eta, sizeof eta);
  fmt_time(run_now() - r->t0, el, sizeof el);
  snprintf(out, cap, "[%s] %zu/%zu jobs  %3.0f%%  elapsed %s  left ~%s", bar, r->finished, r->total,
           100 * frac, el, eta);
}

void run_prog_text(Run *r, const Slot *s, char *out, size_t cap) {
  char it[32] = "-", obj[32] = "-", inf[32] = "-";
  if (s->prog.iter >= 0) snprintf(it, sizeof it, "%d", s->prog.iter);
  if (isfinite(s->prog.objective)) snprintf(obj, sizeof obj, "%.6e", s->prog.objective);
  if (isfinite(s->prog.inf_pr)) snprintf(inf, sizeof inf, "%.2e", s->prog.inf_pr);
  char key[400]; /* the job key holds study names: no control characters on the terminal */
  snprintf(out, cap, "  %s  iter %s  obj %s  inf %s  %.1f s", term_safe(r->p->jobs[s->index].key, key, sizeof key), it, obj,
           inf, run_now() - s->t0);
}

void run_clear_area(Run *r) {
  if (r->cfg->tty && r->drawn) printf("\033[%dA\033[J", r->drawn);
  r->drawn = 0;
}

void run_draw_area(Run *r) {
  if (!r->cfg->tty) return;
  char line[600];
  for (size_t i = 0; i < r->nslots; i++) {
    if (!r->slots[i].pid) continue;
    run_prog_text(r, &r->slots[i], line, sizeof line);
    printf("%.*s\n", 150, line);
    r->drawn++;
  }
  run_bar_text(r, line, sizeof line);
  printf("%s\n", line);
  r->drawn++;
  fflush(stdout);
}

/* An event line (start, end): above the live area on a terminal, a plain line otherwise. */
void run_event(Run *r, const char *text) {
  run_clear_area(r);
  if (r->cfg->nranks > 1) printf("rank %d: ", r->cfg->rank);
  printf("%s\n", text);
  run_draw_area(r);
  if (!r->cfg->tty) fflush(stdout);
}
