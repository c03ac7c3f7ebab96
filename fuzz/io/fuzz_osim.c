/* libFuzzer harness: an .osim model from memory, then the multibody tree and the muscle paths
 * built from it, so that semantic references (parents, coordinates, path points, wraps) are
 * followed and not only the XML syntax. Built by `make fuzz-io` (mk/fuzzio.mk). */
#include <stddef.h>
#include <stdint.h>

#include "hypoload/model.h"
#include "hypoload/osim.h"
#include "hypoload/path.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  OsimModel *m = NULL;
  HlError err;
  if (osim_read_memory((const char *)data, size, "fuzz.osim", &m, &err) != HL_OK) return 0;
  (void)osim_total_mass(m);
  ModelTree *t = NULL;
  HlError merr;
  if (model_tree_new(m, &t, &merr) == 0) model_tree_free(t);
  PathSet *ps = NULL;
  HlError he = {0};
  int skipped = 0;
  if (path_set_new(m, 0, &ps, &skipped, &he) == 0) path_set_free(ps);
  osim_free(m);
  return 0;
}
