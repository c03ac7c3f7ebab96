/* libFuzzer harness: the path surrogate cache reader (path_surrogates_load) on a file holding
 * the input bytes, against the arm26 model of ../shared/oracle (read once; run from the
 * project root). The header's key and count are taken from the input itself so that the
 * reader goes past the key check; every loaded surrogate is then evaluated. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "hypoload/osim.h"
#include "hypoload/path.h"

static OsimModel *model;
static char tmp_path[64];

int LLVMFuzzerInitialize(int *argc, char ***argv) {
  (void)argc; (void)argv;
  HlError err;
  const char *p = getenv("FUZZ_IO_MODEL");
  if (!p) p = "../shared/oracle/05_arm26_elbow_flex/model/arm26.osim";
  if (osim_read_file(p, &model, &err) != HL_OK) {
    fprintf(stderr, "fuzz_pathcache: %s\n", err.msg);
    exit(1);
  }
  snprintf(tmp_path, sizeof tmp_path, "/tmp/hypoload_fuzz_cache_%ld", (long)getpid());
  return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  FILE *f = fopen(tmp_path, "wb");
  if (!f) return 0;
  fwrite(data, 1, size, f);
  fclose(f);
  char head[128];
  size_t h = size < sizeof head - 1 ? size : sizeof head - 1;
  memcpy(head, data, h);
  head[h] = 0;
  unsigned long long key = 0;
  int n = 0;
  if (sscanf(head, "hypoload-surrogates 1 key %llx n %d", &key, &n) != 2 || n < 0 || n > 64) {
    key = 0;
    n = 2;
  }
  static PathSurrogate s[64];
  HlError he = {0};
  if (path_surrogates_load(tmp_path, key, model, n, s, &he) == 0) {
    for (int i = 0; i < n; i++) {
      if (s[i].muscle < 0 || s[i].muscle >= model->nmuscles) __builtin_trap();
      if (s[i].n_dof == 0) continue;
      double q[PATH_POLY_MAX_DOF] = {0.1, 0.2, 0.3, 0.4}, len, arm[PATH_POLY_MAX_DOF];
      for (int u = 0; u < s[i].n_dof; u++)
        if (s[i].coord[u] < 0 || s[i].coord[u] >= model->ncoords) __builtin_trap();
      (void)path_poly_eval(s[i].n_dof, s[i].fit.order, s[i].fit.coef, q, &len, arm);
    }
  }
  unlink(tmp_path);
  return 0;
}
