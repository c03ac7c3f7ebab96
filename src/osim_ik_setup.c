/* osim_ik_setup.c: OpenSim InverseKinematicsTool setup (.xml) reader: files, time range and the
 * IKTaskSet (marker and coordinate tasks). */
#include <libxml/parser.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hypoload/osim_ik_setup.h"
#include "osim_impl.h"

OsimIkSetup *osim_ik_setup_free(OsimIkSetup *s) {
  if (!s) return NULL;
  hl_free(s->tasks);
  hl_free(s->warnings);
  arena_free(&s->arena);
  hl_free(s);
  return NULL;
}

/* dir(xml_path)/file unless file is absolute or xml_path has no folder; NULL for absent or empty
 * names and OpenSim's "Unassigned". */
static const char *resolve(OsimRd *rd, const char *file) {
  if (!file || !*file || strcmp(file, "Unassigned") == 0) return NULL;
  const char *slash = strrchr(rd->file, '/');
  if (file[0] == '/' || !slash) return file;
  size_t d = (size_t)(slash - rd->file), n = d + 1 + strlen(file) + 1;
  char *s = arena_alloc(rd->arena, n);
  if (!s) return osim_fail(rd, NULL, HL_ERR_NOMEM, "out of memory"), NULL;
  snprintf(s, n, "%.*s/%s", (int)d, rd->file, file);
  return s;
}

/* The tasks of an <IKTaskSet> element (its <objects>). */
void osim_ik_tasks_parse(OsimRd *rd, const xmlNode *set, OsimIkTask **tasks, int *ntasks, int *cap) {
  xmlNode *objs = osim_child(set, "objects");
  for (xmlNode *e = osim_first_elem(objs); e && rd->status == 0; e = osim_next_elem(e)) {
    bool mk = osim_is(e, "IKMarkerTask"), co = osim_is(e, "IKCoordinateTask");
    if (!mk && !co) {
      osim_warn(rd, e, "not an IKMarkerTask or IKCoordinateTask; ignored");
      continue;
    }
    OsimIkTask *t = osim_push((void **)tasks, ntasks, cap, sizeof *t);
    if (!t) return (void)osim_fail(rd, e, HL_ERR_NOMEM, "out of memory");
    t->name = arena_strdup(rd->arena, osim_name_attr(e));
    if (!t->name) return (void)osim_fail(rd, e, HL_ERR_NOMEM, "out of memory");
    if (!*t->name) return (void)osim_fail(rd, e, HL_ERR_INPUT, "a task needs a name attribute (the marker or coordinate)");
    t->line = osim_line(e);
    t->is_marker = mk;
    t->apply = true;
    osim_child_bool(rd, e, "apply", &t->apply);
    osim_child_num(rd, e, "weight", &t->weight);
    if (rd->status) return;
    if (!(t->weight >= 0) || isinf(t->weight))
      return (void)osim_fail(rd, e, HL_ERR_INPUT, "weight %g: expected a finite number >= 0", t->weight);
    if (co) {
      const char *vt = osim_child_str(rd, e, "value_type");
      if (rd->status) return;
      if (!vt || !*vt || strcmp(vt, "default_value") == 0) t->value_type = OSIM_IK_DEFAULT_VALUE;
      else if (strcmp(vt, "manual_value") == 0) t->value_type = OSIM_IK_MANUAL_VALUE;
      else if (strcmp(vt, "from_file") == 0) t->value_type = OSIM_IK_FROM_FILE;
      else
        return (void)osim_fail(rd, e, HL_ERR_INPUT,
                               "value_type '%s': expected default_value, manual_value or from_file", vt);
      osim_child_num(rd, e, "value", &t->value);
    }
  }
}

static void parse_taskset(OsimRd *rd, OsimIkSetup *s, const xmlNode *set, int *cap) {
  const char *ref = (const char *)xmlGetProp(set, (const xmlChar *)"file");
  if (!ref || !*ref) {
    if (ref) xmlFree((void *)ref);
    osim_ik_tasks_parse(rd, set, &s->tasks, &s->ntasks, cap);
    return;
  }
  const char *path = resolve(rd, ref);
  xmlFree((void *)ref);
  if (!path) return;
  size_t len = 0;
  char *buf = osim_slurp(rd, path, &len);
  if (!buf) return;
  OsimRd sub = *rd;
  sub.file = path;
  xmlDoc *doc = osim_xml_parse(&sub, buf, len);
  hl_free(buf);
  if (doc) {
    xmlNode *root = xmlDocGetRootElement(doc);
    xmlNode *el = osim_is(root, "IKTaskSet") ? root : osim_child(root, "IKTaskSet");
    if (!el) osim_fail(&sub, root, HL_ERR_INPUT, "expected an <IKTaskSet> element");
    else osim_ik_tasks_parse(&sub, el, &s->tasks, &s->ntasks, cap);
    xmlFreeDoc(doc);
  }
  rd->status = sub.status;
  rd->wcap = sub.wcap;
}

static void parse_setup(OsimRd *rd, OsimIkSetup *s, const xmlNode *el, int *cap) {
  s->name = arena_strdup(&s->arena, osim_name_attr(el));
  s->model_file = resolve(rd, osim_child_str(rd, el, "model_file"));
  s->marker_file = resolve(rd, osim_child_str(rd, el, "marker_file"));
  s->coordinate_file = resolve(rd, osim_child_str(rd, el, "coordinate_file"));
  s->output_motion_file = resolve(rd, osim_child_str(rd, el, "output_motion_file"));
  s->results_directory = resolve(rd, osim_child_str(rd, el, "results_directory"));
  s->constraint_weight = INFINITY;
  s->accuracy = NAN;
  s->time_range[0] = s->time_range[1] = NAN;
  const char *cw = osim_child_str(rd, el, "constraint_weight"); /* "Inf" is OpenSim's infinity */
  if (cw && *cw) {
    char *end;
    double v = strtod(cw, &end);
    if (*end || !(v >= 0))
      return (void)osim_fail(rd, osim_child(el, "constraint_weight"), HL_ERR_INPUT,
                             "'%.40s': expected a number >= 0 or Inf", cw);
    s->constraint_weight = v;
  }
  osim_child_num(rd, el, "accuracy", &s->accuracy);
  osim_child_vec(rd, el, "time_range", s->time_range, 2);
  if (rd->status) return;
  if (!isnan(s->time_range[0]) && !(s->time_range[0] <= s->time_range[1]))
    return (void)osim_fail(rd, osim_child(el, "time_range"), HL_ERR_INPUT,
                           "time range %g %g: expected a start no later than the end", s->time_range[0],
                           s->time_range[1]);
  if (!isnan(s->accuracy) && !(s->accuracy > 0))
    return (void)osim_fail(rd, osim_child(el, "accuracy"), HL_ERR_INPUT, "accuracy %g: expected a number > 0",
                           s->accuracy);
  xmlNode *set = osim_child(el, "IKTaskSet");
  if (set) parse_taskset(rd, s, set, cap);
}

int osim_ik_setup_read_memory(const char *buf, size_t len, const char *name, OsimIkSetup **out, HlError *err) {
  *out = NULL;
  if (err) err->code = 0, err->msg[0] = 0;
  OsimIkSetup *s = hl_calloc(1, sizeof *s);
  if (!s) return hl_error(err, HL_ERR_NOMEM, "out of memory");
  arena_init(&s->arena);
  int cap = 0;
  OsimRd rd = {.arena = &s->arena, .file = name, .err = err, .warnings = &s->warnings, .nwarnings = &s->nwarnings};
  s->file = arena_strdup(&s->arena, name);
  if (!s->file) osim_fail(&rd, NULL, HL_ERR_NOMEM, "out of memory");
  else rd.file = s->file;
  xmlDoc *doc = rd.status ? NULL : osim_xml_parse(&rd, buf, len);
  if (doc) {
    xmlNode *root = xmlDocGetRootElement(doc);
    xmlNode *el = osim_is(root, "InverseKinematicsTool") ? root : osim_child(root, "InverseKinematicsTool");
    if (!el) osim_fail(&rd, root, HL_ERR_INPUT, "expected an <InverseKinematicsTool> element (an IK setup file)");
    else parse_setup(&rd, s, el, &cap);
    xmlFreeDoc(doc);
  }
  if (rd.status) {
    osim_ik_setup_free(s);
    return rd.status;
  }
  *out = s;
  return HL_OK;
}

int osim_ik_setup_read_file(const char *path, OsimIkSetup **out, HlError *err) {
  *out = NULL;
  char *buf;
  size_t len;
  int st = osim_slurp_file(path, &buf, &len, err);
  if (st) return st;
  st = osim_ik_setup_read_memory(buf, len, path, out, err);
  hl_free(buf);
  return st;
}
