/* libFuzzer harness: an ExternalLoads .xml from memory. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "hypoload/osim.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  OsimExternalLoads *l = NULL;
  HlError err;
  if (osim_loads_read_memory((const char *)data, size, "/tmp/fuzz/loads.xml", &l, &err) != HL_OK)
    return 0;
  if (!isfinite(l->lowpass_cutoff)) __builtin_trap(); /* a cut-off must be a number */
  volatile size_t s = 0;
  for (int i = 0; i < l->nforces; i++) {
    const OsimExternalForce *f = &l->forces[i];
    const char *strs[] = {f->name, f->body, f->force_frame, f->point_frame, f->force_id,
                          f->point_id, f->torque_id, f->data_source};
    for (size_t k = 0; k < sizeof strs / sizeof *strs; k++)
      if (strs[k]) s += (size_t)strs[k][0];
  }
  if (l->datafile_path) s += (size_t)l->datafile_path[0];
  (void)s;
  osim_loads_free(l);
  return 0;
}
