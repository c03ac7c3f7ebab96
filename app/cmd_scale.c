/* cmd_scale.c: `hypoload scale` — a generic model scaled to a subject from a static trial, like
 * OpenSim's ScaleTool: from its setup file (--setup) and/or explicit flags (docs/SCALE.md). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "hypoload/osim_scale.h"
#include "hypoload/scale.h"

static void usage(void) {
  fprintf(stderr,
          "usage: hypoload scale --setup SETUP_SCALE.xml [-o SCALED.osim] [--scale-set FACTORS.xml] [flags]\n"
          "       hypoload scale GENERIC.osim [--markers MARKERSET.xml] [--static STATIC.trc] [--time T0,T1]\n"
          "                      [--measurements FILE] [--scale BODY=S|BODY=SX,SY,SZ ...] [--mass KG]\n"
          "                      [--scale-masses] [--inertia-geometric] [--name NAME] [--no-placement]\n"
          "                      [-o SCALED.osim] [--scale-set FACTORS.xml]\n");
}

static int user_error(const HlError *e) {
  char buf[2048];
  hl_error_format(e, buf, sizeof buf);
  fprintf(stderr, "%s", buf);
  return e->code == HL_ERR_NOMEM || e->code == HL_ERR_INTERNAL ? CLI_INTERNAL_ERROR : CLI_USER_ERROR;
}

static int fail_msg(const char *fmt, const char *a) {
  fprintf(stderr, "hypoload scale: ");
  fprintf(stderr, fmt, a);
  fprintf(stderr, "\n");
  return CLI_USER_ERROR;
}

/* "BODY=S" or "BODY=SX,SY,SZ" appended to the setup's manual scales. */
static int add_manual(OsimScaleSetup *s, const char *arg, int *cap) {
  const char *eq = strchr(arg, '=');
  double v[3];
  int k = eq ? sscanf(eq + 1, "%lf,%lf,%lf", &v[0], &v[1], &v[2]) : 0;
  if (!eq || eq == arg || (k != 1 && k != 3)) return fail_msg("--scale '%s': expected BODY=S or BODY=SX,SY,SZ", arg);
  if (k == 1) v[1] = v[2] = v[0];
  for (int i = 0; i < 3; i++)
    if (!(v[i] > 0 && isfinite(v[i]))) return fail_msg("--scale '%s': factors must be finite and > 0", arg);
  if (s->nscales >= *cap) {
    int nc = *cap ? 2 * *cap : 8;
    OsimScale *na = hl_realloc(s->scales, sizeof *na * (size_t)nc);
    if (!na) return fail_msg("%s", "out of memory");
    s->scales = na, *cap = nc;
  }
  OsimScale *sc = &s->scales[s->nscales++];
  sc->segment = arena_strndup(&s->arena, arg, (size_t)(eq - arg));
  sc->line = 0;
  sc->apply = true;
  memcpy(sc->s, v, sizeof v);
  return sc->segment ? CLI_OK : fail_msg("%s", "out of memory");
}

static bool has_step(const OsimScaleSetup *s, OsimScaleStep k) {
  for (int i = 0; i < s->norder; i++)
    if (s->order[i] == k) return true;
  return false;
}

int cli_scale(int argc, char **argv) {
  const char *setup_path = NULL, *model_path = NULL, *markers = NULL, *trc_path = NULL, *meas = NULL;
  const char *out = NULL, *set_out = NULL, *name = NULL, *time = NULL;
  double mass = NAN;
  int scale_masses = 0, inertia_geometric = 0, no_place = 0;
  const char *manual[256];
  int nmanual = 0;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    const char **dst = !strcmp(a, "--setup") ? &setup_path : !strcmp(a, "--markers") ? &markers
                     : !strcmp(a, "--static") ? &trc_path : !strcmp(a, "--measurements") ? &meas
                     : (!strcmp(a, "-o") || !strcmp(a, "--output")) ? &out : !strcmp(a, "--scale-set") ? &set_out
                     : !strcmp(a, "--name") ? &name : !strcmp(a, "--time") ? &time : NULL;
    if (dst || !strcmp(a, "--mass") || !strcmp(a, "--scale")) {
      if (i + 1 >= argc) return usage(), fail_msg("%s needs a value", a);
      const char *v = argv[++i];
      if (dst) *dst = v;
      else if (!strcmp(a, "--scale")) {
        if (nmanual >= 256) return fail_msg("%s", "at most 256 --scale options");
        manual[nmanual++] = v;
      } else {
        char *end;
        mass = strtod(v, &end);
        if (*end || !(mass > 0) || !isfinite(mass)) return fail_msg("--mass '%s': expected a mass in kg > 0", v);
      }
    } else if (!strcmp(a, "--scale-masses")) {
      scale_masses = 1;
    } else if (!strcmp(a, "--no-placement")) {
      no_place = 1;
    } else if (!strcmp(a, "--inertia-geometric")) {
      inertia_geometric = 1;
    } else if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      usage();
      return CLI_OK;
    } else if (a[0] == '-' || model_path) {
      usage();
      return fail_msg("unexpected argument '%s'", a);
    } else {
      model_path = a;
    }
  }
  if (!setup_path && !model_path) return usage(), fail_msg("%s", "give a generic model or --setup");

  HlError e = {0};
  OsimScaleSetup *su = NULL;
  ScaleSubject *sub = NULL;
  int rc = CLI_OK, cap = 0;
  if (setup_path) {
    if (osim_scale_setup_read(setup_path, &su, &e) != HL_OK) return user_error(&e);
  } else {
    su = scale_setup_new("command line");
    if (!su) return fail_msg("%s", "out of memory");
  }
  cap = su->nscales;
  if (model_path) su->model_file = model_path;
  if (markers) su->marker_set_file = markers;
  if (trc_path) su->marker_file = trc_path;
  if (!isnan(mass)) su->mass = mass;
  if (scale_masses) su->preserve_mass_distribution = false;
  if (out) su->output_model_file = out;
  if (set_out) su->output_scale_file = set_out;
  if (name) su->name = name;
  if (time && sscanf(time, "%lf,%lf", &su->time_range[0], &su->time_range[1]) != 2) {
    rc = fail_msg("--time '%s': expected T0,T1 in s", time);
    goto done;
  }
  if (meas && osim_measurement_set_read(meas, su, &e) != HL_OK) goto user;
  for (int i = 0; i < nmanual; i++)
    if ((rc = add_manual(su, manual[i], &cap)) != CLI_OK) goto done;
  if (!setup_path) { /* flags: measurements (when any) first, then the manual factors */
    su->norder = 0;
    if (su->nmeasurements) su->order[su->norder++] = OSIM_SCALE_MEASUREMENTS;
    if (su->nscales) su->order[su->norder++] = OSIM_SCALE_MANUAL;
  } else if (nmanual && !has_step(su, OSIM_SCALE_MANUAL) && su->norder < OSIM_SCALE_MAX_STEPS) {
    su->order[su->norder++] = OSIM_SCALE_MANUAL;
  }
  if (!su->model_file) {
    rc = fail_msg("%s: no generic model (GenericModelMaker model_file)", setup_path);
    goto done;
  }
  if (!su->scaler_apply)
    fprintf(stderr, "hypoload scale: the setup's ModelScaler has apply false: the model is written unscaled\n");
  ScaleSubjectOptions so = {.inertia_geometric = inertia_geometric, .place = !no_place, .write_outputs = true};
  if (scale_subject(su, &so, &sub, &e) != HL_OK) goto user;
  const OsimModel *m = sub->model;
  const ScaleResult *res = sub->res;
  printf("scaled %s: %d bodies, mass %.4f -> %.4f kg%s\n", su->model_file, m->nbodies - 1, res->mass_before,
         res->mass_after, su->preserve_mass_distribution ? " (mass distribution kept)" : "");
  for (int i = 0; i < res->nmeasured; i++) {
    const ScaleMeasured *ms = &res->measured[i];
    printf("  measurement %-12s factor %.6f  (%d pair%s, %d frames)\n", ms->name, ms->factor, ms->npairs,
           ms->npairs == 1 ? "" : "s", ms->nframes);
  }
  for (int b = 0; b < m->nbodies; b++)
    printf("  %-16s %.6f %.6f %.6f\n", m->bodies[b].name, res->s[3 * b], res->s[3 * b + 1], res->s[3 * b + 2]);
  for (int i = 0; i < res->nwarnings; i++) fprintf(stderr, "%s\n", res->warnings[i]);
  if (res->skipped_wraps)
    fprintf(stderr, "hypoload scale: warning: %d wrap object(s) of kinds hypoload does not wrap over were left out of the muscle-length ratios\n",
            res->skipped_wraps);
  if (su->output_model_file) printf("wrote %s\n", su->output_model_file);
  if (su->output_scale_file) printf("wrote %s\n", su->output_scale_file);
  if (sub->placed) {
    const ScalePlacement *pl = &sub->placement;
    printf("placed %d markers: static pose at %g s, marker error RMS %.2f mm, max %.2f mm (%s); largest move %.2f mm (%s)\n",
           pl->nmoved, pl->time, 1e3 * pl->info.rms, 1e3 * pl->info.max,
           pl->max_marker ? pl->max_marker : "-", 1e3 * pl->max_move,
           pl->max_move_marker ? pl->max_move_marker : "-");
    if (pl->info.status & IK_FRAME_UNDETERMINED)
      fprintf(stderr, "hypoload scale: warning: the IKTaskSet's %d markers and coordinate tasks do not determine every coordinate of the static pose; the others stay at their defaults\n", pl->info.nmarkers);
    if (pl->nskipped) fprintf(stderr, "hypoload scale: warning: %d marker task(s) name markers the model lacks; left out\n", pl->nskipped);
    if (pl->nfrom_file) fprintf(stderr, "hypoload scale: warning: %d coordinate task(s) from_file left out (coordinate files are not read)\n", pl->nfrom_file);
    if (su->output_motion_file) printf("wrote %s\n", su->output_motion_file);
    if (su->placer_output_model_file) printf("wrote %s\n", su->placer_output_model_file);
  }
  goto done;
user:
  rc = user_error(&e);
done:
  scale_subject_free(sub);
  osim_scale_setup_free(su);
  return rc;
}
