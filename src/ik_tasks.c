/* ik_tasks.c: IK tasks: from an OpenSim IKTaskSet (the IK setup's or the MarkerPlacer's), or every model marker of a table. */
#include <stdio.h>
#include <string.h>

#include "hypoload/arena.h"
#include "hypoload/ik.h"
#include "hypoload/osim_ik_setup.h"

int ik_tasks_from_osim(const OsimModel *m, const char *file, const OsimIkTask *t, int n, Arena *a, IkTasks *out,
                       const char ***skipped, int *nskipped, HlError *err) {
  memset(out, 0, sizeof *out);
  if (skipped) *skipped = NULL;
  if (nskipped) *nskipped = 0;
  IkMarkerTask *mk = arena_calloc(a, (size_t)n + 1, sizeof *mk);
  IkCoordTask *ct = arena_calloc(a, (size_t)n + 1, sizeof *ct);
  const char **sk = arena_calloc(a, (size_t)n + 1, sizeof *sk);
  if (!mk || !ct || !sk) return hl_error(err, HL_ERR_NOMEM, "out of memory");
  int nm = 0, nc = 0, ns = 0;
  for (int i = 0; i < n; i++) {
    if (!t[i].apply) continue;
    if (t[i].is_marker) {
      int found = 0;
      for (int k = 0; k < m->nmarkers && !found; k++) found = strcmp(m->markers[k].name, t[i].name) == 0;
      if (!found) {
        sk[ns++] = t[i].name;
        continue;
      }
      mk[nm].name = t[i].name, mk[nm].weight = t[i].weight, nm++;
    } else {
      if (osim_find_coord(m, t[i].name) < 0)
        return hl_error_at(err, HL_ERR_REF, (HlLoc){file, t[i].line, 0},
                           "<IKCoordinateTask name=\"%s\">: the model has no coordinate '%s'", t[i].name, t[i].name);
      ct[nc].name = t[i].name, ct[nc].weight = t[i].weight, ct[nc].value = t[i].value;
      ct[nc].kind = t[i].value_type == OSIM_IK_MANUAL_VALUE ? IK_VALUE_MANUAL
                    : t[i].value_type == OSIM_IK_FROM_FILE  ? IK_VALUE_FROM_FILE
                                                            : IK_VALUE_DEFAULT;
      nc++;
    }
  }
  out->nmarkers = nm, out->markers = mk, out->ncoords = nc, out->coords = ct;
  if (skipped) *skipped = sk;
  if (nskipped) *nskipped = ns;
  return HL_OK;
}

int ik_tasks_every_marker(const OsimModel *m, const DataTable *markers, Arena *a, IkTasks *out) {
  IkMarkerTask *mt = arena_calloc(a, (size_t)m->nmarkers + 1, sizeof *mt);
  if (!mt) return HL_ERR_NOMEM;
  int k = 0;
  for (int i = 0; i < m->nmarkers; i++) {
    char col[512];
    snprintf(col, sizeof col, "%s_x", m->markers[i].name);
    if (data_table_find(markers, col) >= 0) mt[k].name = m->markers[i].name, mt[k].weight = 1, k++;
  }
  out->markers = mt, out->nmarkers = k;
  return HL_OK;
}
