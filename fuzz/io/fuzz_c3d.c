/* libFuzzer harness: the C3D reader on bytes in memory, and the feet from its plates. The first byte picks the force-plate
 * threshold (0 or 20 N) and whether the lab is rotated (x-90); the rest is the file. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "hypoload/c3d.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size < 1) return 0;
  C3dOptions o;
  data_c3d_defaults(&o);
  if (data[0] & 1) o.threshold = 0;
  if (data[0] & 2) data_c3d_rotation("x-90", o.rot, NULL);
  C3dData *d = NULL;
  HlError err;
  if (data_c3d_parse("fuzz.c3d", data + 1, size - 1, &o, &d, &err) != 0) {
    if (d) __builtin_trap(); /* promised NULL on failure */
    return 0;
  }
  /* Touch everything the reader promises, so a short array shows up under ASan. */
  volatile double s = 0;
  const DataTable *t[3] = {d->markers, d->analog, d->forces};
  for (int i = 0; i < 3; i++) {
    if (!t[i]) continue;
    for (size_t r = 0; r < t[i]->nrows; r++) s += t[i]->time[r];
    for (size_t k = 0; k < t[i]->nrows * t[i]->ncols; k++) s += t[i]->data[k];
    for (size_t c = 0; c < t[i]->ncols; c++) s += (double)(t[i]->names[c][0] + t[i]->units[c][0]);
  }
  if (d->markers->nrows != d->nframes || d->markers->ncols != 3 * d->npoints) __builtin_trap();
  if (d->nplates && (!d->forces || d->forces->ncols != 9 * d->nplates)) __builtin_trap();
  for (size_t k = 0; k < d->nnotes; k++) s += (double)d->notes[k][0];
  /* the feet from the plates: a table of 18 columns at the forces' rows, or a clean error */
  DataTable *feet = NULL;
  C3dFeetInfo fi;
  if (data_c3d_feet(d, NULL, &feet, &fi, &err) == 0) {
    if (!d->forces || feet->nrows != d->forces->nrows || feet->ncols != 18) __builtin_trap();
    for (size_t k = 0; k < feet->nrows * feet->ncols; k++) s += feet->data[k];
    data_table_free(feet);
  } else if (feet) {
    __builtin_trap();
  }
  (void)s;
  data_c3d_free(d);
  return 0;
}
