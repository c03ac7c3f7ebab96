/* trials_scale.c: a subject's scaled(...) model: its generic model fitted by the ScaleTool run
 * (scale.h) to the subject's static trial, setup, measurements and factors (trials.h). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hypoload/trials.h"

/* err = what went wrong (sub, with its own file:line in the text when it has one) at loc. */
static int located(HlError *err, const HlError *sub, HlLoc loc, const HlSubject *s, const char *what) {
  if (sub->file[0] && sub->line)
    return hl_error_at(err, sub->code, loc, "subject '%s': %s%s:%d: %s", s->name, what, sub->file, sub->line, sub->msg);
  if (sub->file[0] && !strstr(sub->msg, sub->file))
    return hl_error_at(err, sub->code, loc, "subject '%s': %s%s: %s", s->name, what, sub->file, sub->msg);
  return hl_error_at(err, sub->code, loc, "subject '%s': %s%s", s->name, what, sub->msg);
}

/* The study's measurements in place of the setup's (OsimMeasurement lines are the study's, so
 * that an error of scale_compute can be put back at its measurement). */
static int set_measurements(OsimScaleSetup *su, const HlScaling *sc) {
  OsimMeasurement *ms = hl_calloc(sc->nmeasurements, sizeof *ms);
  if (!ms) return HL_ERR_NOMEM;
  hl_free(su->measurements);
  su->measurements = ms;
  su->nmeasurements = (int)sc->nmeasurements;
  for (size_t i = 0; i < sc->nmeasurements; i++) {
    const HlMeasurement *h = &sc->measurements[i];
    OsimMeasurement *m = &ms[i];
    m->name = h->name;
    m->line = h->loc.line;
    m->apply = true;
    m->npairs = (int)h->npairs;
    m->nbodies = (int)h->nbodies;
    m->pairs = arena_alloc(&su->arena, sizeof *m->pairs * (h->npairs ? h->npairs : 1));
    m->bodies = arena_alloc(&su->arena, sizeof *m->bodies * (h->nbodies ? h->nbodies : 1));
    if (!m->pairs || !m->bodies) return HL_ERR_NOMEM;
    for (size_t k = 0; k < h->npairs; k++) m->pairs[k] = (OsimMarkerPair){h->markers[2 * k], h->markers[2 * k + 1]};
    for (size_t k = 0; k < h->nbodies; k++) {
      m->bodies[k].body = h->bodies[k];
      for (int a = 0; a < 3; a++) m->bodies[k].axis[a] = h->axis[a] != 0;
    }
  }
  return HL_OK;
}

/* The study's factors: a body the setup's ScaleSet has is replaced, the others added. */
static int set_factors(OsimScaleSetup *su, const HlScaling *sc) {
  OsimScale *a = hl_realloc(su->scales, sizeof *a * ((size_t)su->nscales + sc->nfactors + 1));
  if (!a) return HL_ERR_NOMEM;
  su->scales = a;
  for (size_t i = 0; i < sc->nfactors; i++) {
    const HlScaleFactor *f = &sc->factors[i];
    int k = 0;
    while (k < su->nscales && strcmp(su->scales[k].segment, f->body)) k++;
    if (k == su->nscales) su->nscales++;
    su->scales[k] = (OsimScale){.segment = f->body, .line = f->loc.line, .apply = true};
    memcpy(su->scales[k].s, f->s, sizeof f->s);
  }
  return HL_OK;
}

static void add_step(OsimScaleSetup *su, OsimScaleStep k) {
  for (int i = 0; i < su->norder; i++)
    if (su->order[i] == k) return;
  if (su->norder < OSIM_SCALE_MAX_STEPS) su->order[su->norder++] = k;
}

/* Where a scale_compute error about the study's own measurement or factor belongs. */
static const HlLoc *own_place(const HlScaling *sc, const OsimScaleSetup *su, const char *msg, const char **rest) {
  char head[600];
  for (size_t i = 0; i < sc->nmeasurements; i++) {
    int n = snprintf(head, sizeof head, "%s:%d: <Measurement name=\"%s\">: ", su->file, sc->measurements[i].loc.line,
                     sc->measurements[i].name);
    if (n > 0 && !strncmp(msg, head, (size_t)n)) return *rest = msg + n, &sc->measurements[i].loc;
  }
  for (size_t i = 0; i < sc->nfactors; i++) {
    int n = snprintf(head, sizeof head, "%s:%d: <Scale>: unknown body '%s'", su->file, sc->factors[i].loc.line,
                     sc->factors[i].body);
    if (n > 0 && !strncmp(msg, head, (size_t)n)) return *rest = msg + n - strlen(sc->factors[i].body) - 15, &sc->factors[i].loc;
  }
  return NULL;
}

int trials_scale(const HlPlan *p, int subject, const char *dir, ScaleSubject **out, HlError *err) {
  *out = NULL;
  const HlSubject *s = &p->subjects[subject];
  const HlModel *hm = s->model >= 0 ? &p->models[s->model] : NULL;
  const HlScaling *sc = hm ? hm->scaling : NULL;
  if (!sc) return hl_error_at(err, HL_ERR_INPUT, s->loc, "subject '%s' has no scaled(...) model", s->name);
  HlError e = {0};
  OsimScaleSetup *su = NULL;
  int st;
  if (sc->setup) {
    if ((st = osim_scale_setup_read(sc->setup, &su, &e)) != HL_OK) return located(err, &e, sc->setup_loc, s, "ScaleTool setup: ");
  } else if (!(su = scale_setup_new(p->file))) {
    return hl_error(err, HL_ERR_NOMEM, "out of memory");
  }
  /* the study names the model, the trial and the subject; the setup's output files are not used */
  su->model_file = hm->resolved;
  if (sc->marker_set) su->marker_set_file = sc->marker_set;
  if (sc->static_trial) su->marker_file = su->placer_marker_file = sc->static_trial;
  su->mass = s->mass;
  su->name = s->name;
  su->output_model_file = su->output_scale_file = su->output_motion_file = NULL;
  su->placer_output_model_file = su->output_marker_file = NULL;
  if (!isnan(sc->time[0]))
    for (int k = 0; k < 2; k++) su->time_range[k] = su->placer_time_range[k] = sc->time[k];
  st = HL_OK;
  if (sc->nmeasurements && (st = set_measurements(su, sc)) == HL_OK) add_step(su, OSIM_SCALE_MEASUREMENTS);
  if (st == HL_OK && sc->nfactors && (st = set_factors(su, sc)) == HL_OK) add_step(su, OSIM_SCALE_MANUAL);
  su->output_scale_file = su->output_motion_file = su->placer_output_model_file = NULL;
  if (st != HL_OK) {
    osim_scale_setup_free(su);
    return hl_error(err, st, "out of memory");
  }
  if (sc->place_markers >= 0) su->placer_apply = sc->place_markers == 1;
  else if (!sc->setup) su->placer_apply = sc->static_trial != NULL;
  char fsc[4200], fmot[4200], fmod[4200];
  if (dir) { /* the placed model is written by the placer, an unplaced one below */
    snprintf(fsc, sizeof fsc, "%s/" TRIALS_SCALE_FACTORS, dir);
    snprintf(fmot, sizeof fmot, "%s/" TRIALS_SCALE_POSE, dir);
    snprintf(fmod, sizeof fmod, "%s/" TRIALS_SCALE_MODEL, dir);
    su->output_scale_file = fsc;
    su->output_motion_file = fmot;
    su->placer_output_model_file = fmod;
  }
  ScaleSubject *sub = NULL;
  st = scale_subject(su, &(ScaleSubjectOptions){.place = true, .write_outputs = dir != NULL}, &sub, &e);
  if (st == HL_OK && dir && !sub->placed) st = scale_subject_write(sub, fmod, &e);
  if (st == HL_OK) { /* a body the study's measurement names must be the model's (a setup's may not be: OpenSim) */
    for (size_t i = 0; i < sc->nmeasurements && st == HL_OK; i++)
      for (size_t k = 0; k < sc->measurements[i].nbodies && st == HL_OK; k++) {
        const char *b = sc->measurements[i].bodies[k];
        if (osim_find_body(sub->model, b) < 0)
          st = hl_error_at(err, HL_ERR_REF, sc->measurements[i].loc, "subject '%s': measurement '%s': body '%s' is not in the model %s",
                           s->name, sc->measurements[i].name, b, hm->resolved);
      }
  } else {
    const char *rest = NULL;
    const HlLoc *at = e.line == 0 ? own_place(sc, su, e.msg, &rest) : NULL;
    if (at) {
      st = hl_error_at(err, e.code, *at, "subject '%s': %s", s->name, rest);
    } else {
      HlLoc loc = sc->loc;
      const char *msg = e.msg, *f = e.file;
      if (sc->static_trial && (strstr(msg, sc->static_trial) || !strcmp(f, sc->static_trial))) loc = sc->static_loc;
      else if (sc->marker_set && (strstr(msg, sc->marker_set) || !strcmp(f, sc->marker_set))) loc = sc->marker_set_loc;
      else if (sc->setup && (strstr(msg, sc->setup) || !strcmp(f, sc->setup))) loc = sc->setup_loc;
      st = located(err, &e, loc, s, "scaling: ");
    }
  }
  su->output_scale_file = su->output_motion_file = su->placer_output_model_file = NULL;
  if (st != HL_OK) {
    osim_scale_setup_free(su);
    return scale_subject_free(sub), st;
  }
  sub->setup = su; /* the measurements' names are the setup's */
  *out = sub;
  return HL_OK;
}
