/* osim_force_set.c: a ForceSet file's forces added to a model's text (OpenSim's force_set_files). */
#include <string.h>

#include "hypoload/arena.h"
#include "hypoload/error.h"
#include "hypoload/osim.h"

int osim_merge_force_set(const char *model_xml, size_t model_len, const char *forces_xml,
                         const char *forces_name, char **out, size_t *outlen, HlError *err) {
  const char *fs = strstr(forces_xml, "<ForceSet"), *ob = fs ? strstr(fs, "<objects>") : NULL;
  const char *oe = ob ? strstr(ob, "</objects>") : NULL;
  const char *mfs = strstr(model_xml, "<ForceSet");
  const char *mob = mfs ? strstr(mfs, "<objects") : NULL;
  if (!ob || !oe || !mob)
    return hl_error(err, HL_ERR_INPUT,
                    "%s: expected a <ForceSet> with <objects> (and a ForceSet in the model)",
                    forces_name);
  const char *body = ob + strlen("<objects>");
  size_t blen = (size_t)(oe - body);
  /* the model's objects element: empty (<objects/>) becomes <objects>forces</objects>; otherwise
   * the forces go right after its opening tag, before the model's own */
  int empty = strncmp(mob, "<objects/>", 10) == 0;
  size_t head = (size_t)(mob - model_xml), at_pos = head + (empty ? 10 : strlen("<objects>"));
  char *res = hl_malloc(model_len + blen + 32);
  if (!res) return hl_error(err, HL_ERR_NOMEM, "out of memory");
  size_t k = 0;
  if (empty) {
    memcpy(res, model_xml, head), k = head;
    memcpy(res + k, "<objects>", 9), k += 9;
    memcpy(res + k, body, blen), k += blen;
    memcpy(res + k, "</objects>", 10), k += 10;
  } else {
    memcpy(res, model_xml, at_pos), k = at_pos;
    memcpy(res + k, body, blen), k += blen;
  }
  memcpy(res + k, model_xml + at_pos, model_len - at_pos), k += model_len - at_pos;
  res[k] = 0;
  *out = res;
  *outlen = k;
  return HL_OK;
}
