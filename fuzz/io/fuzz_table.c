/* libFuzzer harness: the table reader (.mot/.sto/.trc/.csv) on bytes in memory. The first
 * byte picks the format (auto, sto, trc, csv) and whether degrees are kept; the rest is the
 * file. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "hypoload/data.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size < 1) return 0;
  static const char *const names[] = {"fuzz.mot", "fuzz.sto", "fuzz.trc", "fuzz.csv"};
  DataReadOptions opt = {.format = (DataFormat)(data[0] & 3), .keep_degrees = (data[0] >> 2) & 1};
  const char *name = names[(data[0] >> 3) & 3];
  DataTable *t = NULL;
  HlError err;
  if (data_table_parse(name, (const char *)data + 1, size - 1, &opt, &t, &err) != 0) return 0;
  /* Touch everything the reader promises, so a short array shows up under ASan. */
  volatile double s = 0;
  for (size_t r = 0; r < t->nrows; r++) s += t->time[r];
  for (size_t k = 0; k < t->nrows * t->ncols; k++) s += t->data[k];
  for (size_t c = 0; c < t->ncols; c++) s += (double)(t->names[c][0] + t->units[c][0]);
  for (size_t k = 0; k < t->nkeys; k++) s += (double)(t->keys[k][0] + t->values[k][0]);
  for (size_t k = 0; k < t->nnotes; k++) s += (double)t->notes[k][0];
  for (size_t r = 1; r < t->nrows; r++)
    if (!(t->time[r] > t->time[r - 1])) __builtin_trap(); /* promised strictly increasing */
  (void)s;
  data_table_free(t);
  return 0;
}
