/* libFuzzer harness: the data pipeline on a parsed table. The first 12 bytes are parameters
 * (pipeline kind, cut-off, order, force normalisation, event thresholds, crop margins, which
 * cycle, which column carries the vertical force, body weight); the rest is a table. It runs
 * event detection, cropping, the reference build and sampling on the table directly, then the
 * whole trial loader (data_trial_load) on the same bytes written as kinematics and GRF files. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "hypoload/arena.h"
#include "hypoload/data.h"

static double byte_scale(uint8_t b, double lo, double hi) { return lo + (hi - lo) * b / 255.0; }

/* Some parameters are sometimes hostile: 0xff gives NaN, 0xfe a negative, 0xfd infinity. */
static double param(uint8_t b, double lo, double hi) {
  if (b == 0xff) return NAN;
  if (b == 0xfe) return -1.0;
  if (b == 0xfd) return INFINITY;
  return byte_scale(b, lo, hi);
}

static int write_file(const char *path, const uint8_t *d, size_t n) {
  FILE *f = fopen(path, "wb");
  if (!f) return -1;
  fwrite(d, 1, n, f);
  return fclose(f);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  enum { NP = 12 };
  if (size < NP) return 0;
  const uint8_t *p = data;
  const uint8_t *text = data + NP;
  size_t len = size - NP;
  static const char *const kinds[] = {"cowburn2024", "opensim", "none", "paper"};
  DataPipeline pipe;
  if (data_pipeline_named(kinds[p[0] & 3], &pipe) != 0) __builtin_trap();
  pipe.cutoff = param(p[1], -5.0, 60.0);
  pipe.order = (int)(p[2] % 9) - 1; /* -1 .. 7 */
  pipe.normalise_forces = p[0] >> 7;
  DataEventOptions ev_opt;
  data_event_defaults(&ev_opt);
  ev_opt.threshold = param(p[3], -10.0, 200.0);
  ev_opt.hysteresis = param(p[4], -1.0, 50.0);
  ev_opt.min_contact = param(p[5], 0.0, 0.5);
  ev_opt.min_flight = param(p[6], 0.0, 0.5);
  DataCrop crop = data_crop_td_to_td(param(p[7], 0.0, 1.0), param(p[8], 0.0, 1.0));
  crop.which = p[9] % 4;
  if (p[0] & 0x40) crop.kind = DATA_CROP_NONE;
  double body_weight = param(p[11], 0.0, 2000.0);
  static const char *const names[] = {"fuzz.mot", "fuzz.sto", "fuzz.csv", "fuzz.trc"};
  const char *name = names[(p[0] >> 2) & 3];

  DataTable *t = NULL;
  HlError err;
  if (data_table_parse(name, (const char *)text, len, NULL, &t, &err) != 0) return 0;
  /* The filters and splines cost O(rows x columns); keep each run short. */
  if (t->nrows * (t->ncols + 1) > 20000) {
    data_table_free(t);
    return 0;
  }
  /* The "opensim" path resamples non-uniform times at the smallest step, capped like OpenSim
   * at 100000 intervals per column: correct but seconds per column under ASan, which reads
   * as a libFuzzer timeout. Keep that path to tables it resamples onto <= 20000 intervals. */
  if (pipe.kind == DATA_PIPE_OPENSIM && t->nrows > 1) {
    double dtmin = INFINITY;
    for (size_t r = 1; r < t->nrows; r++)
      if (t->time[r] - t->time[r - 1] < dtmin) dtmin = t->time[r] - t->time[r - 1];
    if ((t->time[t->nrows - 1] - t->time[0]) / dtmin > 20000.0) {
      data_table_free(t);
      return 0;
    }
  }
  if (t->ncols > 0 && t->nrows > 0) {
    Arena a;
    arena_init(&a);
    size_t c = p[10] % t->ncols;
    DataEvents ev;
    if (data_events_detect(t->time, data_table_col(t, c), t->nrows, &ev_opt, &a, &ev) == 0) {
      for (size_t k = 1; k < ev.ntd; k++)
        if (!(ev.td[k] > ev.td[k - 1])) __builtin_trap(); /* promised increasing */
      double t0, t1, a0, a1;
      if (data_crop_window(&crop, &ev, t->time[0], t->time[t->nrows - 1], &t0, &t1, &a0, &a1) == 0 &&
          crop.kind != DATA_CROP_NONE && !(t0 <= a0 && a0 < a1 && a1 <= t1))
        __builtin_trap();
    }
    arena_free(&a);
    DataReference *r = NULL;
    DataRole role = (DataRole)(p[9] >> 2) % 3;
    if (data_reference_build(t, NULL, 0, role, &pipe, body_weight, &r, &err) == 0) {
      double ts[5];
      for (int k = 0; k < 5; k++) ts[k] = r->t0 + (r->t1 - r->t0) * (k - 1) / 2.0; /* some outside */
      DataTable *q = NULL, *qd = NULL, *qdd = NULL;
      if (data_reference_sample(r, ts, 5, &q, &qd, &qdd) == 0) {
        data_table_free(q);
        data_table_free(qd);
        data_table_free(qdd);
      }
      double d[3];
      for (size_t k = 0; k < r->ncols; k++) data_reference_eval(r, k, 0.5 * (r->t0 + r->t1), 2, d);
      data_reference_free(r);
    }
  }
  data_table_free(t);

  /* The trial loader on the same bytes, as both kinematics and GRF. */
  char kin[64], grf[64];
  const char *ext = strrchr(name, '.');
  snprintf(kin, sizeof kin, "/tmp/hypoload_fuzz_kin_%ld%s", (long)getpid(), ext);
  snprintf(grf, sizeof grf, "/tmp/hypoload_fuzz_grf_%ld%s", (long)getpid(), ext);
  if (write_file(kin, text, len) == 0 && write_file(grf, text, len) == 0) {
    DataTrialSpec spec;
    data_trial_spec_defaults(&spec);
    spec.kinematics = kin;
    spec.grf = (p[10] & 0x80) ? grf : NULL;
    spec.foot = (p[10] & 0x40) ? "left" : NULL;
    spec.pipeline = pipe;
    spec.crop = crop;
    spec.events = ev_opt;
    spec.body_mass = body_weight / 9.81;
    DataTrial *tr = NULL;
    if (data_trial_load(&spec, &tr, &err) == 0) {
      char line[512];
      data_trial_summary_format(tr, line, sizeof line);
      data_trial_free(tr);
    }
  }
  unlink(kin);
  unlink(grf);
  return 0;
}
