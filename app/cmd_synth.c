/* cmd_synth.c: `hypoload synth STUDY --out DIR` — the synthetic participant (docs/SYNTH.md). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "cli.h"
#include "cli_stdlib.h"
#include "hypoload/lang.h"
#include "hypoload/synth.h"

static void to_stderr(const LangDiag *d, void *ud) {
  fputs(d->rendered, stderr);
  if (d->level == LANG_DIAG_ERROR) ++*(int *)ud;
}

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}


/* a number field of rec (path "a.b" walks nested records); def when absent */
static double num_field(const HlPVal *rec, const char *path, double def) {
  const HlPVal *v = plan_field_path(rec, path);
  return v && v->kind == HL_PV_NUM ? v->num : def;
}


/* Prints a user error the way the language's diagnostics look (hl_error_format: place, "error: ",
 * message, the quoted line and a caret). Returns CLI_USER_ERROR. */
static int user_error(const HlError *e) {
  char buf[4096];
  hl_error_format(e, buf, sizeof buf);
  fputs(buf, stderr);
  return CLI_USER_ERROR;
}

/* A user error at field `path` of problem pr ("problem 'name': ..." at the field's place, the
 * problem's own when the field's is unknown). Returns CLI_USER_ERROR. */
static int field_error(const HlPVal *pf, const char *path, const char *study, const HlProblem *pr, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));
static int field_error(const HlPVal *pf, const char *path, const char *study, const HlProblem *pr, const char *fmt, ...) {
  const HlLoc *l = plan_field_loc(pf, path);
  HlLoc at = l ? *l : pr->loc;
  if (!at.file || !*at.file) at.file = study;
  HlError e;
  va_list ap;
  va_start(ap, fmt);
  hl_verror(&e, HL_ERR_INPUT, fmt, ap);
  va_end(ap);
  hl_error_prefix(&e, "problem '%s': ", pr->name ? pr->name : "?");
  hl_error_locate(&e, at);
  return user_error(&e);
}

/* A true / false field of problem pr, read by the plan's field reader (def when absent). */
static int bool_field(const HlProblem *pr, const char *study, const char *name, int *out) {
  char block[300];
  snprintf(block, sizeof block, "problem '%s'", pr->name ? pr->name : "?");
  const PlanField f = {.name = name, .kind = PLAN_FIELD_BOOL, .dflt = *out, .out = out};
  HlLoc at = pr->loc;
  if (!at.file || !*at.file) at.file = study;
  HlError e;
  if (plan_read_fields(pr->fields, at, block, &f, 1, &e) == HL_OK) return 0;
  if (!e.file[0]) hl_error_locate(&e, at);
  return user_error(&e);
}

static void file_stem(const char *cond, char *out, size_t n) {
  size_t k = 0;
  for (const char *p = cond; *p && k + 1 < n; p++) {
    char c = *p;
    if (c == ' ') continue;
    out[k++] = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '-' ? c : '_';
  }
  out[k] = 0;
}

/* contact time and peak / impulse of the vertical GRF over the first complete cycle */
static void grf_stats(const TrackResult *r, double bw, double *contact, double *freq, double *peak, double *impulse) {
  double td[8], to[8];
  int ntd = 0, nto = 0;
  for (int k = 1; k < r->nt; k++) {
    double a = r->grf[(size_t)(k - 1) * 3 * r->ngrf + 1], b = r->grf[(size_t)k * 3 * r->ngrf + 1];
    double tc = r->t[k - 1] + (20 - a) / (b - a) * (r->t[k] - r->t[k - 1]);
    if (a < TRACK_STANCE_N && b >= TRACK_STANCE_N && ntd < 8) td[ntd++] = tc;
    if (a >= TRACK_STANCE_N && b < TRACK_STANCE_N && nto < 8 && ntd > 0) to[nto++] = tc;
  }
  *contact = *freq = *peak = *impulse = NAN;
  if (ntd >= 1 && nto >= 1) *contact = to[0] - td[0];
  if (ntd >= 2) {
    *freq = 1 / (td[1] - td[0]);
    double pk = 0, imp = 0;
    for (int k = 0; k + 1 < r->nt; k++) {
      if (r->t[k] < td[0] || r->t[k + 1] > td[1]) continue;
      double a = r->grf[(size_t)k * 3 * r->ngrf + 1], b = r->grf[(size_t)(k + 1) * 3 * r->ngrf + 1];
      pk = fmax(pk, fmax(a, b));
      imp += 0.5 * (a + b) * (r->t[k + 1] - r->t[k]);
    }
    *peak = pk / bw, *impulse = imp / bw;
  }
}

/* one periodic cycle: contact time (the intervals whose vertical GRF control exceeds TRACK_STANCE_N; the
 * control is constant over its interval), peak and impulse (its integral) of the vertical GRF */
static void grf_stats_periodic(const TrackResult *r, double T, double bw, double *contact, double *peak, double *impulse) {
  int nt = r->nt;
  double h = T / nt, pk = 0, imp = 0, on = 0;
  for (int k = 0; k < nt; k++) {
    double a = r->grf[(size_t)k * 3 * r->ngrf + 1];
    pk = fmax(pk, a);
    imp += a * h;
    if (a > TRACK_STANCE_N) on += h;
  }
  *contact = on, *peak = pk / bw, *impulse = imp / bw;
}

int cli_synth(int argc, char **argv) {
  const char *study = NULL, *out = NULL, *only = NULL;
  int max_hops = 0, mesh = 0, one_hop = 0;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    if (!strcmp(a, "--out") && i + 1 < argc) out = argv[++i];
    else if (!strcmp(a, "--only") && i + 1 < argc) only = argv[++i];
    else if (!strcmp(a, "--hops") && i + 1 < argc) max_hops = atoi(argv[++i]);
    else if (!strcmp(a, "--mesh") && i + 1 < argc) mesh = atoi(argv[++i]);
    else if (!strcmp(a, "--hop") && i + 1 < argc) one_hop = atoi(argv[++i]);
    else if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
      printf("usage: hypoload synth STUDY --out DIR [--only CONDITION] [--hops N | --hop K] [--mesh N]\n"
             "Solves the synthetic participant's hops (docs/SYNTH.md) and writes lab files to DIR.\n");
      return CLI_OK;
    } else if (a[0] == '-') {
      fprintf(stderr, "hypoload synth: unknown option or missing value '%s'\n", a);
      return CLI_USER_ERROR;
    } else if (study) {
      fprintf(stderr, "hypoload synth: only one study file, got a second: '%s'\n", a);
      return CLI_USER_ERROR;
    } else study = a;
  }
  if (!study || !out) {
    fprintf(stderr, "usage: hypoload synth STUDY --out DIR [--only CONDITION] [--hops N | --hop K] [--mesh N]\n");
    return CLI_USER_ERROR;
  }
  int errors = 0;
  char stdlib_buf[CLI_STDLIB_PATH_MAX];
  LangOptions opt = cli_lang_options(stdlib_buf);
  opt.sink = to_stderr;
  opt.sink_ud = &errors;
  LangStudy *ls = NULL;
  LangStatus st = lang_load_file(study, &opt, &ls);
  if (st != LANG_OK) {
    fprintf(stderr, "%d error%s; nothing was solved\n", errors, errors == 1 ? "" : "s");
    return st == LANG_ENOMEM ? CLI_INTERNAL_ERROR : CLI_USER_ERROR;
  }
  const HlPlan *p = lang_study_plan(ls);
  int rc = CLI_OK;
  OsimModel *m = NULL;
  FILE *sum = NULL;
  if (!p->nsubjects || p->subjects[0].model < 0) {
    fprintf(stderr, "%s: the synthetic participant needs a subject with a model\n", study);
    rc = CLI_USER_ERROR;
    goto done;
  }
  const HlSubject *subj = &p->subjects[0];
  const HlModel *hm = &p->models[subj->model];
  HlError oe;
  memset(&oe, 0, sizeof oe);
  if (osim_read_file(hm->resolved, &m, &oe)) {
    fprintf(stderr, "%s\n", oe.msg);
    rc = CLI_USER_ERROR;
    goto done;
  }
  /* The lab's way: a gravity level is a support force under the model's gravity, g = 1 - support /
   * (m gravity) (docs/SYNTH.md). A condition at another gravity would be solved at the model's
   * all the same, and at 0 g0 (microgravity) g is 0/0 and no hop comes down again: refused,
   * before anything is solved. */
  for (size_t ci = 0; ci < p->nconditions; ci++) {
    const HlCondition *c = &p->conditions[ci];
    if ((only && strcmp(only, c->name)) || c->problem < 0) continue;
    double g0 = num_field(p->problems[c->problem].fields, "gravity", 9.81);
    if (c->gravity > 0 && fabs(c->gravity - g0) <= 0.01 * g0) continue;
    HlError e;
    hl_error_at(&e, HL_ERR_INPUT, c->loc,
                "condition '%s': gravity %g m/s^2%s: synth emulates a gravity level as the lab does, by a support force under "
                "the model's gravity (the problem's gravity, %g m/s^2); write gravity = 1 g0 and support = "
                "vertical_force(on = \"pelvis\", size = (1 g0 - LEVEL) * mass)",
                c->name, c->gravity, c->gravity == 0 ? " (microgravity: a hop would never come down)" : "", g0);
    rc = user_error(&e);
    goto done;
  }
  char path[1300];
  snprintf(path, sizeof path, "%s/synth_summary.csv", out);
  mkdir(out, 0777);
  if (!(sum = fopen(path, "w"))) {
    fprintf(stderr, "hypoload synth: cannot write '%s'\n", path);
    rc = CLI_USER_ERROR;
    goto done;
  }
  fprintf(sum, "trial,condition,level,target_frequency_hz,target_contact_s,status,iterations,solve_s,"
               "contact_s,frequency_hz,peak_grf_bw,impulse_bw_s,max_residual,impulse_ratio,hop_height_m,periodic_err\n");
  int ntot = 0, nfail = 0;
  double t_all = now_s();
  for (size_t ci = 0; ci < p->nconditions; ci++) {
    const HlCondition *c = &p->conditions[ci];
    if (only && strcmp(only, c->name)) continue;
    const HlPVal *hops = plan_field(c->fields, "hops");
    if (!hops || hops->kind != HL_PV_LIST || !hops->n) {
      HlError e;
      hl_error_at(&e, HL_ERR_INPUT, c->loc, "condition '%s': expected a field hops = [{frequency = ..., contact = ...}, ...]", c->name);
      rc = user_error(&e);
      goto done;
    }
    if (c->problem < 0) {
      HlError e;
      hl_error_at(&e, HL_ERR_INPUT, c->loc, "condition '%s' has no problem block", c->name);
      rc = user_error(&e);
      goto done;
    }
    const HlProblem *pr = &p->problems[c->problem];
    const HlPVal *pf = pr->fields;
    double g0 = num_field(pf, "gravity", 9.81);
    double level = 1 - (c->support.kind == HL_SUPPORT_VERTICAL_FORCE ? c->support.force : 0) / (subj->mass * c->gravity);
    SynthSolveOptions so;
    synth_solve_defaults(&so);
    so.specific_tension = subj->specific_tension, so.height = subj->height;
    so.s_rot = num_field(pf, "template.rotation_scale", so.s_rot);
    so.s_tr = num_field(pf, "template.translation_scale", so.s_tr);
    so.s_grf_v = num_field(pf, "template.grf_scale", so.s_grf_v);
    so.n_samples = (int)num_field(pf, "surrogate_samples", so.n_samples);
    so.acc_weight = num_field(pf, "regularisation.accelerations", so.acc_weight);
    so.flight_clearance = num_field(pf, "flight_clearance", so.flight_clearance);
    double margin = num_field(pf, "flight_margin", so.flight_margin); /* checked below */
    so.flight_margin = margin >= 0 && margin <= 1e6 ? (int)margin : -1;
    if ((rc = bool_field(pr, study, "periodic", &so.periodic))) goto done;
    so.contact = (int)num_field(pf, "contact_spheres", so.contact);
    if ((rc = bool_field(pr, study, "lift", &so.lift))) goto done;
    SynthStage stage1 = {0, NAN};
    so.first_stage = &stage1;
    /* the periodic problem solves one cycle and tiles it over record.*; the template's record
     * fields of the non-periodic problem would be ignored: say so */
    static const char *const nonper[] = {"template.first_touchdown", "template.cycles", "template.after"};
    static const char *const perf[] = {"record.first_touchdown", "record.cycles", "record.after"};
    for (int i = 0; i < 3; i++) {
      const char *bad = so.periodic ? nonper[i] : perf[i];
      if (plan_field_path(pf, bad)) {
        rc = field_error(pf, bad, study, pr, "'%s' is not used by the %s problem (%s)", bad, so.periodic ? "periodic" : "non-periodic",
                         so.periodic ? "one cycle is solved from mid-flight and tiled over record.first_touchdown, record.cycles, record.after"
                                     : "record.* tiles a periodic cycle: set periodic = true, or use template.first_touchdown, template.cycles, template.after");
        goto done;
      }
    }
    /* the prescribed flight of the contact-sphere hop: only there, and in range */
    static const char *const fl[] = {"flight_clearance", "flight_margin"};
    for (int i = 0; i < 2; i++) {
      if (!plan_field_path(pf, fl[i])) continue;
      double v = i ? margin : so.flight_clearance;
      const char *why = !(so.periodic && so.contact) ? "is used only by the periodic hop with contact_spheres = 1"
                        : !(v >= 0) || !isfinite(v) || (i && (v != floor(v) || so.flight_margin < 0))
                            ? (i ? "must be a whole number of mesh intervals >= 0" : "must be a length >= 0")
                            : NULL;
      if (!why) continue;
      rc = field_error(pf, fl[i], study, pr, "'%s' %s", fl[i], why);
      goto done;
    }
    /* the 3-D participant's fields on a planar model would be ignored: say so */
    static const char *const f3d[] = {"lift", "template.left_hip", "template.left_knee"};
    for (int i = 0; i < 3 && !synth_model_is_3d(m); i++)
      if (plan_field_path(pf, f3d[i])) {
        rc = field_error(pf, f3d[i], study, pr, "'%s' is used only by a 3-D model with two legs (docs/SYNTH.md \"The 3-D participant\"); %s is not one",
                         f3d[i], hm->resolved);
        goto done;
      }
    SynthRecord rec;
    synth_record_defaults(&rec);
    rec.before = num_field(pf, "record.first_touchdown", rec.before);
    rec.cycles = (int)num_field(pf, "record.cycles", rec.cycles);
    rec.after = num_field(pf, "record.after", rec.after);
    if (!isnan(pr->tol)) so.tol = pr->tol;
    if (pr->max_iter > 0) so.max_iter = pr->max_iter;
    double step = num_field(pf, "mesh_step", 0.01);
    SynthNoise nz;
    synth_noise_defaults(&nz);
    unsigned long seed0 = (unsigned long)num_field(pf, "noise.seed", (double)nz.seed);
    nz.angle = num_field(pf, "noise.angle", nz.angle);
    nz.translation = num_field(pf, "noise.translation", nz.translation);
    nz.force = num_field(pf, "noise.force", nz.force);
    nz.cop = num_field(pf, "noise.cop", nz.cop);
    nz.moment = num_field(pf, "noise.moment", nz.moment);
    nz.marker = num_field(pf, "noise.marker", nz.marker);
    nz.dt = 1 / num_field(pf, "noise.rate", 100);
    if ((rc = bool_field(pr, study, "lab_inverse_dynamics", &nz.lab_id))) goto done;
    char stem[128];
    file_stem(c->name, stem, sizeof stem);
    /* the level's GRF peak (body weights, Table 1 of the paper): the template's force is
     * sin^k with k from the peak over the impulse (docs/SYNTH.md); absent: the half sine */
    double peak_target = num_field(c->fields, "peak_grf", NAN);
    for (size_t hi = 0; hi < hops->n && (!max_hops || (int)hi < max_hops); hi++) {
      if (one_hop && (int)hi + 1 != one_hop) continue;
      const HlPVal *hv = &hops->items[hi];
      SynthHop h;
      synth_hop_defaults(&h);
      h.level = level, h.mass = subj->mass, h.g0 = g0;
      h.freq = num_field(hv, "frequency", NAN);
      h.contact = num_field(hv, "contact", NAN);
      h.crouch = num_field(hv, "crouch", num_field(pf, "template.crouch", h.crouch));
      h.tilt = num_field(pf, "template.tilt", h.tilt);
      h.flight_knee = num_field(pf, "template.flight_knee", h.flight_knee);
      double target_contact = h.contact;
      if (!isnan(peak_target)) {
        double support = NAN;
        if (synth_grf_template(peak_target, level / h.freq, h.contact, 1 / h.freq, TRACK_STANCE_N / (h.mass * g0), &h.grf_k, &support, NULL)) {
          HlError e;
          hl_error_at(&e, HL_ERR_INPUT, c->loc, "condition '%s': peak_grf = %g BW: no sin^k stance force of hop %zu carries its impulse %g BW s over about %g s with that peak",
                      c->name, peak_target, hi + 1, level / h.freq, h.contact);
          rc = user_error(&e);
          goto done;
        }
        h.contact = support;
      }
      h.left_hip = num_field(pf, "template.left_hip", h.left_hip);
      h.left_knee = num_field(pf, "template.left_knee", h.left_knee);
      h.td0 = num_field(pf, "template.first_touchdown", h.td0);
      double cycles = num_field(pf, "template.cycles", 2);
      h.duration = h.td0 + cycles / h.freq + num_field(pf, "template.after", 0.2);
      so.N = mesh > 0 ? mesh : (int)floor((so.periodic ? 1 / h.freq : h.duration) / step + 0.5);
      char name[200];
      snprintf(name, sizeof name, "hop_%s_%02zu", stem, hi + 1);
      TrackResult r;
      int muscle[256];
      HlError err = {0};
      double t = now_s();
      stage1.iters = 0, stage1.cpu_s = NAN;
      int sr = m->nmuscles <= 256 ? synth_solve(m, &h, &so, out, name, &r, muscle, &err) : HL_ERR_LIMIT;
      t = now_s() - t;
      ntot++;
      if (sr < 0) {
        fprintf(stderr, "%s: %s\n", name, err.msg);
        track_result_free(&r);
        rc = CLI_USER_ERROR;
        goto done;
      }
      /* a periodic contact-sphere cycle starts at mid-flight: a foot that carries weight there
       * never left the ground (the flight holds only heel and toe clear; a rolled foot can rest
       * on another sphere, docs/SYNTH.md): not a hop, like a failed solve */
      if (sr == 0 && so.periodic && so.contact && r.nt > 0 && r.grf[1] > TRACK_STANCE_N) {
        snprintf(r.message, sizeof r.message, "not a hop: the foot carries %.0f N at mid-flight (more than %g N)", r.grf[1], (double)TRACK_STANCE_N);
        sr = TRACK_NOT_CONVERGED;
      }
      double ct, fq, pk, imp;
      if (so.periodic) grf_stats_periodic(&r, 1 / h.freq, h.mass * g0, &ct, &pk, &imp), fq = h.freq;
      else grf_stats(&r, h.mass * g0, &ct, &fq, &pk, &imp);
      double ratio = imp / (level / fq), height = synth_hop_height(&h, ct); /* impulse / (level BW T) */
      printf("%s: %s, %d iterations, %.1f s; contact %.3f s, %.2f Hz, GRF peak %.2f BW, impulse %.3f BW s (%.4f of level BW T), "
             "hop height %.3f m, periodicity %.2g\n",
             name, sr == 0 ? "converged" : "NOT converged", r.iters[0], t, ct, fq, pk, imp, ratio, height, r.x0_periodic_err);
      if (synth_model_is_3d(m)) { /* the stages, and the held foot's spheres: clear of the ground? */
        double held = 0;
        for (int i = 0, s = 0; i < m->nmarkers && r.sphere_force; i++) {
          const char *mn = m->markers[i].name;
          size_t L = strlen(mn);
          if (strncmp(mn, "contact_sphere", 14)) continue;
          if (L > 2 && !strcmp(mn + L - 2, "_l"))
            for (int k = 0; k < r.nt; k++) held = fmax(held, fabs(r.sphere_force[(size_t)k * 3 * r.nspheres + 3 * s + 1]));
          s++;
        }
        if (stage1.iters > 0) printf("%s: sagittal stage %d iterations, %.1f s CPU; ", name, stage1.iters, stage1.cpu_s);
        else printf("%s: ", name);
        printf("%s stage %d iterations, %.1f s CPU; held foot's largest sphere force %.2g N\n", so.lift ? "lifted" : "sagittal", r.iters[0], r.cpu_s[0],
               held);
      }
      fflush(stdout);
      fprintf(sum, "%s,%s,%.4f,%.4f,%.4f,%s,%d,%.1f,%.4f,%.4f,%.4f,%.4f,%.3g,%.5f,%.4f,%.3g\n", name, c->name, level, h.freq, target_contact,
              sr == 0 ? "converged" : "failed", r.iters[0], t, ct, fq, pk, imp, r.max_residual, ratio, height, r.x0_periodic_err);
      fflush(sum); /* a long run's finished hops are readable while it goes on */
      if (sr == 0) {
        nz.seed = seed0 + hi + 1; /* per hop number: reproducible for a single hop (--hop) */
        if (synth_write(m, &h, &r, muscle, &nz, so.periodic ? &rec : NULL, out, name, &err)) {
          fprintf(stderr, "%s: %s\n", name, err.msg);
          rc = CLI_USER_ERROR;
        }
      } else {
        nfail++;
        fprintf(stderr, "%s: not converged, no data written: %s\n", name, r.message);
      }
      track_result_free(&r);
    }
  }
  printf("%d trials, %d not converged, %.0f s\n", ntot, nfail, now_s() - t_all);
  if (nfail && rc == CLI_OK) rc = CLI_SOLVER_FAILURE;
done:
  if (sum) fclose(sum);
  osim_free(m);
  lang_study_free(ls);
  return rc;
}
