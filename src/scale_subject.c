/* scale_subject.c: the whole ScaleTool run: generic model + marker set + static trial + setup ->
 * the scaled, marker-placed model in memory (scale.h, "the whole ScaleTool run"). */
#include <math.h>
#include <string.h>

#include "hypoload/fs.h"
#include "hypoload/osim_write.h"
#include "hypoload/scale.h"

OsimScaleSetup *scale_setup_new(const char *label) {
  OsimScaleSetup *su = hl_calloc(1, sizeof *su);
  if (!su) return NULL;
  arena_init(&su->arena);
  su->file = arena_strdup(&su->arena, label ? label : "setup");
  if (!su->file) return osim_scale_setup_free(su);
  su->mass = -1;
  su->height = su->age = NAN;
  su->scaler_apply = true;
  su->preserve_mass_distribution = true;
  su->time_range[0] = su->placer_time_range[0] = -INFINITY;
  su->time_range[1] = su->placer_time_range[1] = INFINITY;
  su->max_marker_movement = -1;
  return su;
}

ScaleSubject *scale_subject_free(ScaleSubject *s) {
  if (!s) return NULL;
  scale_placement_clear(&s->placement);
  scale_result_free(s->res);
  osim_free(s->model);
  hl_free(s->doc);
  osim_scale_setup_free(s->setup);
  hl_free(s);
  return NULL;
}

static bool has_step(const OsimScaleSetup *s, OsimScaleStep k) {
  for (int i = 0; i < s->norder; i++)
    if (s->order[i] == k) return true;
  return false;
}

static OsimWriteOptions write_options(const ScaleSubject *s) {
  return (OsimWriteOptions){.name = s->name, .frame_scale = s->res->s};
}

int scale_subject_write(const ScaleSubject *s, const char *path, HlError *err) {
  OsimWriteOptions wo = write_options(s);
  return osim_write_file(s->model, s->doc, s->doc_len, &wo, path, err);
}

int scale_subject_write_memory(const ScaleSubject *s, char **out, size_t *len, HlError *err) {
  OsimWriteOptions wo = write_options(s);
  return osim_write_memory(s->model, s->doc, s->doc_len, &wo, out, len, err);
}

/* The generic model's document with the marker set on it, and the model read from it. */
static int read_generic(const OsimScaleSetup *su, ScaleSubject *s, HlError *err) {
  char *mtext = NULL, *merged = NULL;
  size_t mlen = 0, len = 0;
  FsReadOpts ro = {FS_MAX_MODEL_BYTES, false};
  if (!su->model_file) return hl_error(err, HL_ERR_INPUT, "%s: no generic model (GenericModelMaker model_file)", su->file);
  int st = fs_read_file(su->model_file, &ro, &s->doc, &s->doc_len, err);
  if (st != HL_OK) return hl_error_prefix(err, "generic model: ");
  if (su->marker_set_file) {
    if ((st = fs_read_file(su->marker_set_file, &ro, &mtext, &mlen, err)) != HL_OK) return hl_error_prefix(err, "marker set: ");
    st = osim_merge_marker_set(s->doc, s->doc_len, mtext, mlen, su->marker_set_file, &merged, &len, err);
    hl_free(mtext);
    if (st != HL_OK) return st;
    hl_free(s->doc);
    s->doc = merged;
    s->doc_len = len;
  }
  return osim_read_memory(s->doc, s->doc_len, su->model_file, &s->model, err);
}

int scale_subject(const OsimScaleSetup *su, const ScaleSubjectOptions *opt, ScaleSubject **out, HlError *err) {
  *out = NULL;
  ScaleSubjectOptions o = opt ? *opt : (ScaleSubjectOptions){.place = true};
  ScaleSubject *s = hl_calloc(1, sizeof *s);
  if (!s) return hl_error(err, HL_ERR_NOMEM, "out of memory");
  DataTable *trc = NULL;
  int st = read_generic(su, s, err);
  if (st == HL_OK && su->marker_file && has_step(su, OSIM_SCALE_MEASUREMENTS))
    st = data_table_read(su->marker_file, NULL, &trc, err);
  s->scaled = su->scaler_apply;
  s->name = su->name && *su->name ? su->name : NULL;
  if (st == HL_OK) {
    OsimScaleSetup none = *su; /* an unapplied ModelScaler: factors 1 1 1 */
    if (!su->scaler_apply) none.norder = 0;
    st = scale_compute(s->model, &none, trc, &s->res, err);
  }
  ScaleOptions so = {.preserve_mass_distribution = su->preserve_mass_distribution, .mass = su->mass,
                     .inertia_geometric = o.inertia_geometric};
  if (st == HL_OK && su->scaler_apply) st = scale_model(s->model, s->res, &so, err);
  if (st == HL_OK && o.write_outputs && su->output_model_file) st = scale_subject_write(s, su->output_model_file, err);
  if (st == HL_OK && o.write_outputs && su->output_scale_file) st = scale_set_write(s->model, s->res, su->output_scale_file, err);
  if (st == HL_OK && su->placer_apply && o.place) {
    const char *pf = su->placer_marker_file ? su->placer_marker_file : su->marker_file;
    if (!pf) {
      st = hl_error(err, HL_ERR_INPUT, "%s: the MarkerPlacer has no marker_file (the static trial)", su->file);
    } else if (!trc || strcmp(pf, su->marker_file ? su->marker_file : "") != 0) {
      trc = data_table_free(trc);
      st = data_table_read(pf, NULL, &trc, err);
    }
    if (st == HL_OK)
      st = scale_place_markers(s->model, su, trc, o.write_outputs ? su->output_motion_file : NULL, &s->placement, err);
    s->placed = st == HL_OK;
    if (st == HL_OK && o.write_outputs && su->placer_output_model_file)
      st = scale_subject_write(s, su->placer_output_model_file, err);
  }
  data_table_free(trc);
  if (st != HL_OK) return scale_subject_free(s), st;
  *out = s;
  return HL_OK;
}
