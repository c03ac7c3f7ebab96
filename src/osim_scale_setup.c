/* osim_scale_setup.c: OpenSim ScaleTool setup files and ScaleSet files (see osim_scale.h). */
#include <libxml/parser.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "osim_impl.h"
#include "hypoload/osim_scale.h"

typedef struct {
  OsimRd rd;
  OsimScaleSetup *s;
  const char **warnings;       /* the setup keeps none; OsimRd needs somewhere to put them */
  int nwarnings;
  xmlDoc *extra[8];            /* documents of <Set file="..."> references */
  int nextra;
  int cap_meas, cap_scales, cap_tasks;
} Rd;

#define NOMEM(R, node) osim_fail(&(R)->rd, node, HL_ERR_NOMEM, "out of memory")

/* A file name of the setup resolved against the setup's folder; NULL for "" and "Unassigned". */
static const char *resolve(Rd *r, const xmlNode *n, const char *name) {
  const char *v = osim_child_str(&r->rd, n, name);
  if (!v || !*v || strcmp(v, "Unassigned") == 0) return NULL;
  if (v[0] == '/') return v;
  const char *slash = strrchr(r->rd.file, '/');
  if (!slash) return v;
  size_t dl = (size_t)(slash - r->rd.file) + 1, vl = strlen(v);
  char *p = arena_alloc(r->rd.arena, dl + vl + 1);
  if (!p) return NOMEM(r, n), NULL;
  memcpy(p, r->rd.file, dl);
  memcpy(p + dl, v, vl + 1);
  return p;
}

/* A set property: inline, or a reference <Name file="x.xml"/> to a document holding one. */
static xmlNode *set_node(Rd *r, xmlNode *parent, const char *name) {
  xmlNode *n = osim_child(parent, name);
  if (!n) return NULL;
  xmlChar *f = xmlGetProp(n, (const xmlChar *)"file");
  if (!f || !*f || strcmp((const char *)f, "Unassigned") == 0) {
    xmlFree(f);
    return n;
  }
  char path[4096];
  const char *slash = strrchr(r->rd.file, '/');
  if (f[0] == '/' || !slash) snprintf(path, sizeof path, "%s", (const char *)f);
  else snprintf(path, sizeof path, "%.*s/%s", (int)(slash - r->rd.file), r->rd.file, (const char *)f);
  xmlFree(f);
  if (r->nextra >= (int)(sizeof r->extra / sizeof *r->extra)) {
    osim_fail(&r->rd, n, HL_ERR_LIMIT, "too many set files");
    return NULL;
  }
  OsimRd sub = r->rd;
  sub.file = path;
  size_t len = 0;
  char *buf = osim_slurp(&sub, path, &len);
  xmlDoc *doc = buf ? osim_xml_parse(&sub, buf, len) : NULL;
  hl_free(buf);
  if (!doc) {
    r->rd.status = sub.status;
    osim_fail(&r->rd, n, sub.status ? sub.status : HL_ERR_IO, "cannot read the set file '%s'", path);
    return NULL;
  }
  r->extra[r->nextra++] = doc;
  xmlNode *root = xmlDocGetRootElement(doc);
  if (osim_is(root, name)) return root;
  xmlNode *in = osim_child(root, name);
  if (!in) osim_fail(&r->rd, n, HL_ERR_INPUT, "the set file '%s' holds no <%s>", path, name);
  return in;
}

/* "a b" -> the two words, trimmed (arena). Returns the number of words found. */
static int words(Rd *r, const char *s, const char **out, int max) {
  int k = 0;
  while (*s) {
    while (*s == ' ' || *s == '\t' || *s == '\n' || *s == '\r') s++;
    if (!*s) break;
    const char *e = s;
    while (*e && *e != ' ' && *e != '\t' && *e != '\n' && *e != '\r') e++;
    if (k < max) {
      out[k] = arena_strndup(r->rd.arena, s, (size_t)(e - s));
      if (!out[k]) return NOMEM(r, NULL), -1;
    }
    k++;
    s = e;
  }
  return k;
}

static void read_measurements(Rd *r, xmlNode *set) {
  for (xmlNode *m = osim_first_elem(osim_child(set, "objects")); m && !r->rd.status; m = osim_next_elem(m)) {
    if (!osim_is(m, "Measurement")) {
      osim_fail(&r->rd, m, HL_ERR_INPUT, "expected <Measurement>");
      return;
    }
    OsimMeasurement *ms = osim_push((void **)&r->s->measurements, &r->s->nmeasurements, &r->cap_meas, sizeof *ms);
    if (!ms) return (void)NOMEM(r, m);
    ms->name = arena_strdup(r->rd.arena, osim_name_attr(m));
    ms->line = osim_line(m);
    ms->apply = true;
    osim_child_bool(&r->rd, m, "apply", &ms->apply);
    xmlNode *pairs = osim_child(osim_child(m, "MarkerPairSet"), "objects");
    xmlNode *bodies = osim_child(osim_child(m, "BodyScaleSet"), "objects");
    int np = 0, nb = 0;
    for (xmlNode *p = osim_first_elem(pairs); p; p = osim_next_elem(p)) np++;
    for (xmlNode *b = osim_first_elem(bodies); b; b = osim_next_elem(b)) nb++;
    ms->pairs = arena_calloc(r->rd.arena, (size_t)(np ? np : 1), sizeof *ms->pairs);
    ms->bodies = arena_calloc(r->rd.arena, (size_t)(nb ? nb : 1), sizeof *ms->bodies);
    if (!ms->name || !ms->pairs || !ms->bodies) return (void)NOMEM(r, m);
    for (xmlNode *p = osim_first_elem(pairs); p && !r->rd.status; p = osim_next_elem(p)) {
      const char *w[2];
      xmlNode *mk = osim_child(p, "markers");
      int k = osim_is(p, "MarkerPair") && mk ? words(r, osim_text(mk), w, 2) : -2;
      if (k == -1) return;
      if (k != 2)
        return (void)osim_fail(&r->rd, mk ? mk : p, HL_ERR_INPUT,
                               "expected a <MarkerPair> with <markers> naming two markers");
      ms->pairs[ms->npairs].a = w[0];
      ms->pairs[ms->npairs++].b = w[1];
    }
    for (xmlNode *b = osim_first_elem(bodies); b && !r->rd.status; b = osim_next_elem(b)) {
      if (!osim_is(b, "BodyScale") || !*osim_name_attr(b))
        return (void)osim_fail(&r->rd, b, HL_ERR_INPUT, "expected a <BodyScale> with a body name");
      OsimBodyScale *bs = &ms->bodies[ms->nbodies++];
      bs->body = arena_strdup(r->rd.arena, osim_name_attr(b));
      if (!bs->body) return (void)NOMEM(r, b);
      const char *ax[4];
      xmlNode *an = osim_child(b, "axes");
      int k = an ? words(r, osim_text(an), ax, 4) : 0;
      if (k < 0) return;
      if (k < 1 || k > 3)
        return (void)osim_fail(&r->rd, an ? an : b, HL_ERR_INPUT, "expected <axes> with X, Y and/or Z");
      for (int i = 0; i < k; i++) {
        char c = ax[i][0];
        if ((c == 'X' || c == 'x' || c == 'Y' || c == 'y' || c == 'Z' || c == 'z') && !ax[i][1])
          bs->axis[(c | 0x20) - 'x'] = true;
        else
          return (void)osim_fail(&r->rd, an, HL_ERR_INPUT, "expected X, Y or Z, found '%s'", ax[i]);
      }
    }
    if (!r->rd.status && ms->apply && (ms->npairs == 0 || ms->nbodies == 0))
      osim_fail(&r->rd, m, HL_ERR_INPUT, "a measurement needs at least one marker pair and one body");
  }
}

static void read_scales(Rd *r, xmlNode *set, OsimScale **arr, int *n, int *cap) {
  for (xmlNode *c = osim_first_elem(osim_child(set, "objects")); c && !r->rd.status; c = osim_next_elem(c)) {
    if (!osim_is(c, "Scale")) {
      osim_fail(&r->rd, c, HL_ERR_INPUT, "expected <Scale>");
      return;
    }
    OsimScale *sc = osim_push((void **)arr, n, cap, sizeof *sc);
    if (!sc) return (void)NOMEM(r, c);
    sc->line = osim_line(c);
    sc->apply = true;
    sc->segment = osim_child_str(&r->rd, c, "segment");
    if (!r->rd.status && (!sc->segment || !*sc->segment))
      return (void)osim_fail(&r->rd, c, HL_ERR_INPUT, "missing <segment>");
    if (osim_child_vec(&r->rd, c, "scales", sc->s, 3) == 0)
      return (void)osim_fail(&r->rd, c, HL_ERR_INPUT, "missing <scales> (three factors)");
    osim_child_bool(&r->rd, c, "apply", &sc->apply);
    for (int i = 0; i < 3 && !r->rd.status; i++)
      if (!(sc->s[i] > 0))
        osim_fail(&r->rd, osim_child(c, "scales"), HL_ERR_INPUT, "scale factors must be > 0, found %g", sc->s[i]);
  }
}

static void read_range(Rd *r, xmlNode *n, double out[2]) {
  if (osim_child_vec(&r->rd, n, "time_range", out, 2) == 1 && out[0] > out[1])
    osim_fail(&r->rd, osim_child(n, "time_range"), HL_ERR_INPUT,
              "the start time %g is after the end time %g", out[0], out[1]);
}

static void read_tool(Rd *r, xmlNode *tool) {
  OsimScaleSetup *s = r->s;
  s->name = arena_strdup(r->rd.arena, osim_name_attr(tool));
  if (!s->name) return (void)NOMEM(r, tool);
  osim_child_num(&r->rd, tool, "mass", &s->mass);
  osim_child_num(&r->rd, tool, "height", &s->height);
  osim_child_num(&r->rd, tool, "age", &s->age);
  xmlNode *gm = osim_child(tool, "GenericModelMaker");
  if (gm) {
    s->model_file = resolve(r, gm, "model_file");
    s->marker_set_file = resolve(r, gm, "marker_set_file");
  }
  xmlNode *ms = osim_child(tool, "ModelScaler");
  if (ms && !r->rd.status) {
    s->scaler_apply = true;
    osim_child_bool(&r->rd, ms, "apply", &s->scaler_apply);
    xmlNode *so = osim_child(ms, "scaling_order");
    const char *w[OSIM_SCALE_MAX_STEPS];
    int k = so ? words(r, osim_text(so), w, OSIM_SCALE_MAX_STEPS) : 0;
    if (k > OSIM_SCALE_MAX_STEPS) return (void)osim_fail(&r->rd, so, HL_ERR_LIMIT, "more than %d steps", OSIM_SCALE_MAX_STEPS);
    for (int i = 0; i < k; i++) {
      if (strcmp(w[i], "measurements") == 0) s->order[s->norder++] = OSIM_SCALE_MEASUREMENTS;
      else if (strcmp(w[i], "manualScale") == 0) s->order[s->norder++] = OSIM_SCALE_MANUAL;
      else return (void)osim_fail(&r->rd, so, HL_ERR_INPUT, "expected measurements or manualScale, found '%s'", w[i]);
    }
    xmlNode *mset = set_node(r, ms, "MeasurementSet");
    if (mset && !r->rd.status) read_measurements(r, mset);
    xmlNode *sset = set_node(r, ms, "ScaleSet");
    if (sset && !r->rd.status) read_scales(r, sset, &s->scales, &s->nscales, &r->cap_scales);
    s->marker_file = resolve(r, ms, "marker_file");
    read_range(r, ms, s->time_range);
    osim_child_bool(&r->rd, ms, "preserve_mass_distribution", &s->preserve_mass_distribution);
    s->output_model_file = resolve(r, ms, "output_model_file");
    s->output_scale_file = resolve(r, ms, "output_scale_file");
  }
  xmlNode *mp = osim_child(tool, "MarkerPlacer");
  if (mp && !r->rd.status) {
    s->placer_apply = true;
    osim_child_bool(&r->rd, mp, "apply", &s->placer_apply);
    xmlNode *ts = set_node(r, mp, "IKTaskSet");
    if (ts && !r->rd.status) osim_ik_tasks_parse(&r->rd, ts, &r->s->tasks, &r->s->ntasks, &r->cap_tasks);
    s->placer_marker_file = resolve(r, mp, "marker_file");
    s->coordinate_file = resolve(r, mp, "coordinate_file");
    read_range(r, mp, s->placer_time_range);
    s->output_motion_file = resolve(r, mp, "output_motion_file");
    s->placer_output_model_file = resolve(r, mp, "output_model_file");
    s->output_marker_file = resolve(r, mp, "output_marker_file");
    osim_child_num(&r->rd, mp, "max_marker_movement", &s->max_marker_movement);
  }
}

OsimScaleSetup *osim_scale_setup_free(OsimScaleSetup *s) {
  if (!s) return NULL;
  hl_free(s->measurements);
  hl_free(s->scales);
  hl_free(s->tasks);
  arena_free(&s->arena);
  hl_free(s);
  return NULL;
}

int osim_scale_setup_read_memory(const char *buf, size_t len, const char *name,
                                 OsimScaleSetup **out, HlError *err) {
  *out = NULL;
  if (err) hl_error_clear(err);
  Rd r;
  memset(&r, 0, sizeof r);
  OsimScaleSetup *s = hl_calloc(1, sizeof *s);
  if (!s) return hl_error(err, HL_ERR_NOMEM, "%s: out of memory", name);
  arena_init(&s->arena);
  s->mass = -1;
  s->height = s->age = NAN;
  s->time_range[0] = s->placer_time_range[0] = -INFINITY;
  s->time_range[1] = s->placer_time_range[1] = INFINITY;
  s->max_marker_movement = -1;
  r.s = s;
  r.rd.arena = &s->arena;
  r.rd.err = err;
  r.rd.warnings = &r.warnings;
  r.rd.nwarnings = &r.nwarnings;
  s->file = arena_strdup(&s->arena, name);
  r.rd.file = s->file ? s->file : name;
  if (!s->file) osim_fail(&r.rd, NULL, HL_ERR_NOMEM, "out of memory");
  xmlDoc *doc = r.rd.status ? NULL : osim_xml_parse(&r.rd, buf, len);
  if (doc) {
    xmlNode *root = xmlDocGetRootElement(doc);
    xmlNode *tool = osim_is(root, "ScaleTool") ? root : osim_child(root, "ScaleTool");
    if (!tool) osim_fail(&r.rd, root, HL_ERR_INPUT, "expected an <OpenSimDocument> holding a <ScaleTool>");
    else read_tool(&r, tool);
    xmlFreeDoc(doc);
  }
  for (int i = 0; i < r.nextra; i++) xmlFreeDoc(r.extra[i]);
  hl_free(r.warnings);
  if (r.rd.status) {
    osim_scale_setup_free(s);
    return r.rd.status;
  }
  *out = s;
  return HL_OK;
}

int osim_scale_setup_read(const char *path, OsimScaleSetup **out, HlError *err) {
  *out = NULL;
  if (err) hl_error_clear(err);
  char *buf;
  size_t len;
  int st = osim_slurp_file(path, &buf, &len, err);
  if (st != HL_OK) return st;
  st = osim_scale_setup_read_memory(buf, len, path, out, err);
  hl_free(buf);
  return st;
}

int osim_scale_set_read(const char *path, Arena *a, OsimScale **out, int *n, HlError *err) {
  *out = NULL;
  *n = 0;
  if (err) hl_error_clear(err);
  Rd r;
  memset(&r, 0, sizeof r);
  r.rd.arena = a;
  r.rd.file = path;
  r.rd.err = err;
  r.rd.warnings = &r.warnings;
  r.rd.nwarnings = &r.nwarnings;
  size_t len = 0;
  char *buf = osim_slurp(&r.rd, path, &len);
  xmlDoc *doc = buf ? osim_xml_parse(&r.rd, buf, len) : NULL;
  hl_free(buf);
  OsimScale *arr = NULL;
  int cap = 0;
  if (doc) {
    xmlNode *root = xmlDocGetRootElement(doc);
    xmlNode *set = osim_is(root, "ScaleSet") ? root : osim_child(root, "ScaleSet");
    if (!set) osim_fail(&r.rd, root, HL_ERR_INPUT, "expected an <OpenSimDocument> holding a <ScaleSet>");
    else read_scales(&r, set, &arr, n, &cap);
    xmlFreeDoc(doc);
  }
  hl_free(r.warnings);
  if (!r.rd.status && *n) {
    *out = arena_alloc(a, (size_t)*n * sizeof **out);
    if (!*out) osim_fail(&r.rd, NULL, HL_ERR_NOMEM, "out of memory");
    else memcpy(*out, arr, (size_t)*n * sizeof **out);
  }
  hl_free(arr);
  if (r.rd.status) *n = 0, *out = NULL;
  return r.rd.status;
}

int osim_measurement_set_read(const char *path, OsimScaleSetup *into, HlError *err) {
  if (err) hl_error_clear(err);
  Rd r;
  memset(&r, 0, sizeof r);
  r.s = into;
  r.rd.arena = &into->arena;
  r.rd.file = path;
  r.rd.err = err;
  r.rd.warnings = &r.warnings;
  r.rd.nwarnings = &r.nwarnings;
  hl_free(into->measurements);
  into->measurements = NULL;
  into->nmeasurements = 0;
  size_t len = 0;
  char *buf = osim_slurp(&r.rd, path, &len);
  xmlDoc *doc = buf ? osim_xml_parse(&r.rd, buf, len) : NULL;
  hl_free(buf);
  if (doc) {
    xmlNode *root = xmlDocGetRootElement(doc);
    xmlNode *set = osim_is(root, "MeasurementSet") ? root : osim_child(root, "MeasurementSet");
    xmlNode *tool = osim_is(root, "ScaleTool") ? root : osim_child(root, "ScaleTool");
    if (!set && tool) set = osim_child(osim_child(tool, "ModelScaler"), "MeasurementSet");
    if (!set) osim_fail(&r.rd, root, HL_ERR_INPUT, "expected a <MeasurementSet> (or a <ScaleTool> holding one)");
    else read_measurements(&r, set);
    xmlFreeDoc(doc);
  }
  hl_free(r.warnings);
  return r.rd.status;
}
