/* bench_scale.c: timings of the ScaleTool pipeline on oracle case 09 (make bench-scale): the
 * setup, the marker set merged into the generic model and the model read, the static trial read,
 * the scale factors, the scaled model (with the muscle-length ratios), the .osim written and the
 * marker placement (static pose by IK), in CPU seconds of this thread, best of 5. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hypoload/data.h"
#include "hypoload/fs.h"
#include "hypoload/osim.h"
#include "hypoload/osim_scale.h"
#include "hypoload/osim_write.h"
#include "hypoload/scale.h"

static double now_ms(void) {
  struct timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

static void die(const HlError *e) {
  fprintf(stderr, "bench_scale: %s\n", e->msg);
  exit(1);
}

int main(int argc, char **argv) {
  const char *o = argc > 1 ? argv[1] : getenv("HYPOLOAD_ORACLE");
  char setup[4096], trcp[4096];
  snprintf(setup, sizeof setup, "%s/09_gait2354_scale_ik/setup/subject01_Setup_Scale.xml", o ? o : "../shared/oracle");
  snprintf(trcp, sizeof trcp, "%s/09_gait2354_scale_ik/input/subject01_static.trc", o ? o : "../shared/oracle");
  char mdl[4096], mks[4096];
  snprintf(mdl, sizeof mdl, "%s/09_gait2354_scale_ik/model/gait2354_simbody.osim", o ? o : "../shared/oracle");
  snprintf(mks, sizeof mks, "%s/09_gait2354_scale_ik/input/gait2354_Scale_MarkerSet.xml", o ? o : "../shared/oracle");
  enum { STEPS = 7 };
  const char *what[STEPS] = {"setup read", "model + marker set read", "static trial read", "scale factors",
                             "model scaled (muscle lengths)", "model written", "markers placed (IK)"};
  double best[STEPS], total_best = 1e30;
  for (int i = 0; i < STEPS; i++) best[i] = 1e30;
  for (int rep = 0; rep < 5; rep++) {
    HlError e;
    double t[STEPS + 1];
    t[0] = now_ms();
    OsimScaleSetup *su = NULL;
    if (osim_scale_setup_read(setup, &su, &e)) die(&e);
    t[1] = now_ms();
    char *text = NULL, *mt = NULL, *merged = NULL;
    size_t len, mlen;
    if (fs_read_file(mdl, &(FsReadOpts){FS_MAX_MODEL_BYTES, false}, &text, &len, &e)) die(&e);
    if (fs_read_file(mks, &(FsReadOpts){FS_MAX_MODEL_BYTES, false}, &mt, &mlen, &e)) die(&e);
    if (osim_merge_marker_set(text, len, mt, mlen, mks, &merged, &len, &e)) die(&e);
    OsimModel *m = NULL;
    if (osim_read_memory(merged, len, mdl, &m, &e)) die(&e);
    t[2] = now_ms();
    DataTable *trc = NULL;
    if (data_table_read(trcp, NULL, &trc, &e)) die(&e);
    t[3] = now_ms();
    ScaleResult *r = NULL;
    if (scale_compute(m, su, trc, &r, &e)) die(&e);
    t[4] = now_ms();
    ScaleOptions opt = {.preserve_mass_distribution = true, .mass = su->mass};
    if (scale_model(m, r, &opt, &e)) die(&e);
    t[5] = now_ms();
    char *out = NULL;
    size_t olen;
    OsimWriteOptions wo = {.name = su->name, .frame_scale = r->s};
    if (osim_write_memory(m, merged, len, &wo, &out, &olen, &e)) die(&e);
    t[6] = now_ms();
    ScalePlacement pl;
    if (scale_place_markers(m, su, trc, NULL, &pl, &e)) die(&e);
    t[7] = now_ms();
    for (int i = 0; i < STEPS; i++)
      if (t[i + 1] - t[i] < best[i]) best[i] = t[i + 1] - t[i];
    if (t[7] - t[0] < total_best) total_best = t[7] - t[0];
    scale_placement_clear(&pl);
    hl_free(out);
    scale_result_free(r);
    data_table_free(trc);
    osim_free(m);
    hl_free(merged);
    hl_free(mt);
    hl_free(text);
    osim_scale_setup_free(su);
  }
  printf("ScaleTool pipeline, gait2354 (23 coordinates, 54 muscles, 39 markers), CPU ms, best of 5:\n");
  for (int i = 0; i < STEPS; i++) printf("  %-32s %8.2f\n", what[i], best[i]);
  printf("  %-32s %8.2f\n", "total", total_best);
  return 0;
}
