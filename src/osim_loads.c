/* osim_loads.c: OpenSim ExternalLoads (.xml) reader: which data columns act on which body. */
#include <libxml/parser.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "osim_impl.h"

OsimExternalLoads *osim_loads_free(OsimExternalLoads *l) {
  if (!l) return NULL;
  hl_free(l->forces);
  hl_free(l->warnings);
  arena_free(&l->arena);
  hl_free(l);
  return NULL;
}

/* dir(xml_path) + "/" + file, unless file is absolute. */
static const char *resolve(Arena *a, const char *xml_path, const char *file) {
  if (!file || file[0] == '/' || !strchr(xml_path, '/')) return arena_strdup(a, file ? file : "");
  size_t d = (size_t)(strrchr(xml_path, '/') - xml_path);
  size_t n = d + 1 + strlen(file) + 1;
  char *s = arena_alloc(a, n);
  if (s) snprintf(s, n, "%.*s/%s", (int)d, xml_path, file);
  return s;
}

static void parse_loads(OsimRd *rd, OsimExternalLoads *l, xmlNode *el, int *cap) {
  l->name = osim_child_str(rd, el, "name");
  l->name = arena_strdup(&l->arena, osim_name_attr(el));
  l->datafile = osim_child_str(rd, el, "datafile");
  l->kinematics_file = osim_child_str(rd, el, "external_loads_model_kinematics_file");
  if (l->kinematics_file && !*l->kinematics_file) l->kinematics_file = NULL;
  l->lowpass_cutoff = -1;
  osim_child_num(rd, el, "lowpass_cutoff_frequency_for_load_kinematics", &l->lowpass_cutoff);
  if (l->datafile) l->datafile_path = resolve(&l->arena, rd->file, l->datafile);
  xmlNode *objs = osim_child(el, "objects");
  for (xmlNode *f = osim_first_elem(objs); f && rd->status == 0; f = osim_next_elem(f)) {
    if (!osim_is(f, "ExternalForce")) {
      osim_fail(rd, f, HL_ERR_UNSUPPORTED, "expected <ExternalForce>");
      return;
    }
    OsimExternalForce *x = osim_push((void **)&l->forces, &l->nforces, cap, sizeof *x);
    if (!x) return (void)osim_fail(rd, f, HL_ERR_NOMEM, "out of memory");
    x->name = arena_strdup(&l->arena, osim_name_attr(f));
    x->line = osim_line(f);
    x->applies = true;
    bool dis;
    if (osim_child_bool(rd, f, "isDisabled", &dis) == 1) x->applies = !dis;
    osim_child_bool(rd, f, "appliesForce", &x->applies);
    x->body = osim_child_str(rd, f, "applied_to_body");
    x->force_frame = osim_child_str(rd, f, "force_expressed_in_body");
    x->point_frame = osim_child_str(rd, f, "point_expressed_in_body");
    x->force_id = osim_child_str(rd, f, "force_identifier");
    x->point_id = osim_child_str(rd, f, "point_identifier");
    x->torque_id = osim_child_str(rd, f, "torque_identifier");
    x->data_source = osim_child_str(rd, f, "data_source_name");
    if (rd->status) return;
    if (!x->body || !*x->body) return (void)osim_fail(rd, f, HL_ERR_INPUT, "missing <applied_to_body>");
    if (!x->force_frame || !*x->force_frame) x->force_frame = "ground";
    if (!x->point_frame || !*x->point_frame) x->point_frame = "ground";
    bool has_force = x->force_id && *x->force_id, has_torque = x->torque_id && *x->torque_id;
    if (!has_force && !has_torque)
      return (void)osim_fail(rd, f, HL_ERR_INPUT, "needs a <force_identifier> or a <torque_identifier>");
  }
}

int osim_loads_read_memory(const char *buf, size_t len, const char *name, OsimExternalLoads **out,
                           HlError *err) {
  *out = NULL;
  if (err) err->code = 0, err->msg[0] = 0;
  OsimExternalLoads *l = hl_calloc(1, sizeof *l);
  if (!l) return HL_ERR_NOMEM;
  arena_init(&l->arena);
  int cap = 0;
  OsimRd rd = {.arena = &l->arena, .file = name, .err = err, .warnings = &l->warnings,
               .nwarnings = &l->nwarnings};
  l->file = arena_strdup(&l->arena, name);
  if (!l->file) osim_fail(&rd, NULL, HL_ERR_NOMEM, "out of memory");
  else rd.file = l->file;
  xmlDoc *doc = rd.status ? NULL : osim_xml_parse(&rd, buf, len);
  if (doc) {
    xmlNode *root = xmlDocGetRootElement(doc);
    xmlNode *el = osim_is(root, "ExternalLoads") ? root : osim_child(root, "ExternalLoads");
    if (!el) osim_fail(&rd, root, HL_ERR_INPUT, "expected an <ExternalLoads> element");
    else parse_loads(&rd, l, el, &cap);
    xmlFreeDoc(doc);
  }
  if (rd.status) {
    osim_loads_free(l);
    return rd.status;
  }
  *out = l;
  return HL_OK;
}

int osim_loads_read_file(const char *path, OsimExternalLoads **out, HlError *err) {
  *out = NULL;
  char *buf;
  size_t len;
  int st = osim_slurp_file(path, &buf, &len, err);
  if (st) return st;
  st = osim_loads_read_memory(buf, len, path, out, err);
  hl_free(buf);
  return st;
}
