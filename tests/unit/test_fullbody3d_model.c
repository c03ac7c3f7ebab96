/* test_fullbody3d_model.c: the bundled 3-D full-body model stdlib/models/fullbody3d.osim, checked
 * with hypoload's own reader (osim.h), kinematics and inverse dynamics (model.h), muscle paths
 * (path.h), muscle model and Handsfield strengths (muscle.h) and contact (contact.h): degrees of
 * freedom, left-right mirror symmetry, muscles, actuators, mass, segment lengths, the standing
 * pose in equilibrium on its twelve contact spheres, moment arms and maximum isometric joint
 * moments against published ranges (docs/MODELS.md cites them). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "hypoload/arena.h"
#include "hypoload/contact.h"
#include "hypoload/model.h"
#include "hypoload/muscle.h"
#include "hypoload/osim.h"
#include "hypoload/path.h"
#include "hypoload/sx.h"
#include "muscle_isometric.h"

#define MODEL_FILE "stdlib/models/fullbody3d.osim"
#define HEIGHT 1.82
#define MASS 79.9
#define GRAVITY 9.81
#define DEG (M_PI / 180.0)

static const char *const COORDS[] = {
    "pelvis_tilt", "pelvis_list", "pelvis_rotation", "pelvis_tx", "pelvis_ty", "pelvis_tz",
    "hip_flexion_r", "hip_adduction_r", "hip_rotation_r", "knee_angle_r", "ankle_angle_r",
    "subtalar_angle_r", "mtp_angle_r", "hip_flexion_l", "hip_adduction_l", "hip_rotation_l",
    "knee_angle_l", "ankle_angle_l", "subtalar_angle_l", "mtp_angle_l", "lumbar_extension",
    "lumbar_bending", "lumbar_rotation", "arm_flex_r", "arm_add_r", "arm_rot_r", "elbow_flex_r",
    "pro_sup_r", "wrist_flex_r", "wrist_dev_r", "arm_flex_l", "arm_add_l", "arm_rot_l",
    "elbow_flex_l", "pro_sup_l", "wrist_flex_l", "wrist_dev_l"};
enum { NCOORD = 37, FIRST_LEG_R = 6, FIRST_LEG_L = 13, NLEG = 7, FIRST_ARM_R = 23, NARM = 7 };
/* the right leg's coordinates, in the order of COORDS */
enum { HIP_FLEX, HIP_ADD, HIP_ROT, KNEE, ANKLE, SUBTALAR, MTP };

static const char *const STEMS[] = {
    "glmed1", "glmed2", "glmed3", "glmin1", "glmin2", "glmin3", "semimem", "semiten", "bflh",
    "bfsh", "sart", "addlong", "addbrev", "addmagProx", "addmagMid", "addmagDist", "addmagIsch",
    "tfl", "grac", "glmax1", "glmax2", "glmax3", "iliacus", "psoas", "piri", "recfem", "vasmed",
    "vasint", "vaslat", "gasmed", "gaslat", "soleus", "tibpost", "fdl", "fhl", "tibant",
    "perbrev", "perlong", "edl", "ehl"};
enum { NSTEM = 40, NMUS = 80 };

typedef struct {
  OsimModel *m;
  PathSet *ps;
  PathModelFk *fk;
  PathFrame *frames;
  double *work, *len, *arm; /* arm: nmuscles x NLEG (right leg coordinates) */
  int leg[NLEG];            /* model indices of the right leg's coordinates */
} Full;

static int setup(void **state) {
  static Full h;
  memset(&h, 0, sizeof h);
  HlError e = {0};
  if (osim_read_file(MODEL_FILE, &h.m, &e) != HL_OK) {
    fprintf(stderr, "%s\n", e.msg);
    return -1;
  }
  if (path_set_new(h.m, 0, &h.ps, NULL, &e) != 0 || path_model_fk_new(h.m, &h.fk, &e) != 0) {
    fprintf(stderr, "%s\n", e.msg);
    return -1;
  }
  h.frames = hl_calloc((size_t)h.m->nbodies, sizeof(PathFrame));
  h.work = hl_calloc(path_eval_work(h.ps), sizeof(double));
  h.len = hl_calloc((size_t)h.m->nmuscles, sizeof(double));
  h.arm = hl_calloc((size_t)h.m->nmuscles * NLEG, sizeof(double));
  for (int i = 0; i < NLEG; i++) h.leg[i] = osim_find_coord(h.m, COORDS[FIRST_LEG_R + i]);
  *state = &h;
  return 0;
}

static int teardown(void **state) {
  Full *h = *state;
  hl_free(h->frames);
  hl_free(h->work);
  hl_free(h->len);
  hl_free(h->arm);
  path_model_fk_free(h->fk);
  path_set_free(h->ps);
  osim_free(h->m);
  return 0;
}

/* Default pose (standing) with the right leg's coordinates set to a[NLEG]. */
static void pose(const Full *h, const double a[NLEG], double *q) {
  for (int c = 0; c < h->m->ncoords; c++) q[c] = h->m->coords[c].default_value;
  for (int i = 0; i < NLEG; i++) q[h->leg[i]] = a[i];
}

static void eval_paths(Full *h, const double *q) {
  HlError he = {0};
  if (path_eval_all(h->ps, path_model_fk, h->fk, q, NLEG, h->leg, h->len, h->arm, NULL, NULL,
                    h->work, &he) != 0)
    fail_msg("%s", he.msg);
}

static int muscle(const Full *h, const char *name) {
  int k = osim_find_muscle(h->m, name);
  if (k < 0) fail_msg("no muscle %s", name);
  return k;
}

static void ground_point(const Full *h, int body, const double *local, double *out) {
  const PathFrame *f = &h->frames[body];
  for (int i = 0; i < 3; i++)
    out[i] = f->p[i] + f->R[3 * i] * local[0] + f->R[3 * i + 1] * local[1] + f->R[3 * i + 2] * local[2];
}

static double dist3(const double *a, const double *b) {
  return sqrt(pow(a[0] - b[0], 2) + pow(a[1] - b[1], 2) + pow(a[2] - b[2], 2));
}

/* Position (ground) of a joint's centre, from its child side. */
static void joint_centre(const Full *h, const char *joint, double *out) {
  int j = osim_find_joint(h->m, joint);
  if (j < 0) fail_msg("no joint %s", joint);
  ground_point(h, h->m->joints[j].child, h->m->joints[j].in_child.p, out);
}

/* Whole-body mass centre (ground) of the last path_model_fk pose. */
static void mass_centre(const Full *h, double *c) {
  c[0] = c[1] = c[2] = 0;
  for (int b = 1; b < h->m->nbodies; b++) {
    double p[3];
    ground_point(h, b, h->m->bodies[b].com, p);
    for (int i = 0; i < 3; i++) c[i] += h->m->bodies[b].mass * p[i] / MASS;
  }
}

/* ---- structure ------------------------------------------------------------------------- */
static void test_loads_without_warnings(void **state) {
  Full *h = *state;
  for (int i = 0; i < h->m->nwarnings; i++) print_message("warning: %s\n", h->m->warnings[i]);
  assert_int_equal(h->m->nwarnings, 0);
  assert_int_equal(h->m->version, 40000);
  assert_true(fabs(h->m->gravity[1] + GRAVITY) < 1e-12);
  assert_int_equal(h->m->nbodies, 21); /* ground + 20 */
}

static void test_degrees_of_freedom(void **state) {
  Full *h = *state;
  const OsimModel *m = h->m;
  assert_int_equal(m->ncoords, NCOORD);
  for (int c = 0; c < NCOORD; c++) {
    assert_int_equal(osim_find_coord(m, COORDS[c]), c);
    assert_false(m->coords[c].locked);
    assert_true(m->coords[c].range[0] < m->coords[c].range[1]);
  }
  const char *chain[][3] = {
      {"ground_pelvis", "ground", "pelvis"}, {"hip_r", "pelvis", "femur_r"},
      {"knee_r", "femur_r", "tibia_r"}, {"ankle_r", "tibia_r", "talus_r"},
      {"subtalar_r", "talus_r", "calcn_r"}, {"mtp_r", "calcn_r", "toes_r"},
      {"back", "pelvis", "torso"}, {"acromial_r", "torso", "humerus_r"},
      {"elbow_r", "humerus_r", "ulna_r"}, {"radioulnar_r", "ulna_r", "radius_r"},
      {"radius_hand_r", "radius_r", "hand_r"}, {"hip_l", "pelvis", "femur_l"},
      {"mtp_l", "calcn_l", "toes_l"}, {"radius_hand_l", "radius_l", "hand_l"}};
  for (size_t i = 0; i < sizeof chain / sizeof chain[0]; i++) {
    int j = osim_find_joint(m, chain[i][0]);
    assert_true(j >= 0);
    assert_int_equal(m->joints[j].parent, osim_find_body(m, chain[i][1]));
    assert_int_equal(m->joints[j].child, osim_find_body(m, chain[i][2]));
  }
  assert_int_equal(m->njoints, 20);
}

/* The left side mirrors the right through the pelvis' sagittal plane z = 0: with every left
 * coordinate equal to its right twin (pelvis, trunk at rest), each left body's origin is its
 * right twin's with z negated and its rotation is S R S (S = diag(1, 1, -1)). */
static void test_left_right_mirror(void **state) {
  Full *h = *state;
  double q[NCOORD];
  for (int c = 0; c < NCOORD; c++) q[c] = h->m->coords[c].default_value;
  const double leg[NLEG] = {35 * DEG, -12 * DEG, 17 * DEG, 52 * DEG, -21 * DEG, 9 * DEG, 25 * DEG};
  const double arm[NARM] = {40 * DEG, -25 * DEG, 30 * DEG, 70 * DEG, 60 * DEG, 20 * DEG, 10 * DEG};
  for (int i = 0; i < NLEG; i++) q[FIRST_LEG_R + i] = q[FIRST_LEG_L + i] = leg[i];
  for (int i = 0; i < NARM; i++) q[FIRST_ARM_R + i] = q[FIRST_ARM_R + NARM + i] = arm[i];
  assert_int_equal(path_model_fk(h->fk, q, h->frames), 0);
  int pairs = 0;
  double worst = 0;
  for (int b = 1; b < h->m->nbodies; b++) {
    const char *n = h->m->bodies[b].name;
    size_t len = strlen(n);
    if (len < 2 || strcmp(n + len - 2, "_r") != 0) continue;
    char twin[64];
    snprintf(twin, sizeof twin, "%.*s_l", (int)(len - 2), n);
    int l = osim_find_body(h->m, twin);
    assert_true(l > 0);
    const PathFrame *R = &h->frames[b], *L = &h->frames[l];
    worst = fmax(worst, fabs(L->p[0] - R->p[0]) + fabs(L->p[1] - R->p[1]) + fabs(L->p[2] + R->p[2]));
    for (int i = 0; i < 3; i++)
      for (int k = 0; k < 3; k++) {
        double s = (i == 2) != (k == 2) ? -1 : 1;
        worst = fmax(worst, fabs(L->R[3 * i + k] - s * R->R[3 * i + k]));
      }
    assert_true(fabs(h->m->bodies[l].mass - h->m->bodies[b].mass) < 1e-12);
    pairs++;
  }
  print_message("%d body pairs, worst mirror mismatch %.2e\n", pairs, worst);
  assert_int_equal(pairs, 9);
  assert_true(worst < 1e-12);
}

static void test_muscles(void **state) {
  Full *h = *state;
  const OsimModel *m = h->m;
  assert_int_equal(m->nmuscles, NMUS);
  const char *names[NMUS];
  double fg[NMUS], lo[NMUS], vol[NMUS], fs[NMUS], w[NMUS];
  char buf[NMUS][32];
  for (int s = 0; s < 2; s++)
    for (int k = 0; k < NSTEM; k++) {
      int i = s * NSTEM + k;
      snprintf(buf[i], sizeof buf[i], "%s_%c", STEMS[k], s ? 'l' : 'r');
      names[i] = buf[i];
      int mi = muscle(h, names[i]);
      const OsimMuscle *mu = &m->muscles[mi];
      assert_int_equal(mu->cls, OSIM_MUSCLE_DEGROOTE_FREGLY2016);
      MuscleParams p;
      HlError he = {0};
      if (muscle_params_from_osim(m, mi, &p, &he) != 0) fail_msg("%s", he.msg);
      assert_true(p.f_max > 100 && p.f_max < 5000);
      assert_true(p.l_opt > 0.02 && p.l_opt < 0.6);
      assert_true(p.l_slack > 0.01 && p.l_slack < 0.5);
      assert_true(p.alpha_opt >= 0 && p.alpha_opt < 0.5);
      fg[i] = mu->max_isometric_force;
      lo[i] = mu->optimal_fiber_length;
      if (s) { /* the left muscle is the right one's mirror */
        const OsimMuscle *r = &m->muscles[muscle(h, names[k])];
        assert_true(fabs(r->max_isometric_force - fg[i]) < 1e-9);
        assert_true(fabs(r->optimal_fiber_length - lo[i]) < 1e-12);
      }
    }
  /* every Handsfield group is present on each side, so by_volume strengths cover the model */
  int seen[64] = {0}, groups = 0;
  for (int k = 0; k < NSTEM; k++) {
    int g = muscle_volume_group(names[k]);
    assert_true(g >= 0 && g < 64);
    groups += !seen[g];
    seen[g] = 1;
  }
  int ngroups = 0;
  while (muscle_volume_group_name(ngroups)) ngroups++;
  assert_int_equal(groups, ngroups);
  HlError he = {0};
  if (muscle_strength_scale(NMUS, names, fg, lo, HEIGHT, MASS, MUSCLE_SPECIFIC_TENSION, vol, fs, w, &he) != 0)
    fail_msg("%s", he.msg);
  double sum_w = 0;
  for (int i = 0; i < NMUS; i++) {
    if (i < NSTEM)
      print_message("%-13s F_max %7.1f N (model), %7.1f N (Handsfield volume %6.1f cm^3, 60 N/cm^2)\n",
                    names[i], fg[i], fs[i], vol[i]);
    assert_true(fs[i] > 0 && vol[i] > 0);
    sum_w += w[i];
  }
  assert_true(fabs(sum_w - 100) < 1e-9);
}

/* 23 torque actuators: pelvis (6), lumbar (3) and arms (14); none on the muscle-driven legs. */
static void test_actuators(void **state) {
  Full *h = *state;
  const OsimModel *m = h->m;
  assert_int_equal(m->nactuators, 23);
  int on[NCOORD] = {0};
  for (int a = 0; a < m->nactuators; a++) {
    assert_true(m->actuators[a].coord >= 0);
    assert_true(m->actuators[a].optimal_force > 0);
    on[m->actuators[a].coord]++;
  }
  for (int c = 0; c < NCOORD; c++) {
    int leg = (c >= FIRST_LEG_R && c < FIRST_LEG_L + NLEG);
    assert_int_equal(on[c], leg ? 0 : 1);
  }
}

static void test_total_mass(void **state) {
  Full *h = *state;
  print_message("total mass %.6f kg\n", osim_total_mass(h->m));
  assert_true(fabs(osim_total_mass(h->m) - MASS) < 1e-6);
  for (int b = 1; b < h->m->nbodies; b++) {
    const OsimBody *bd = &h->m->bodies[b];
    const double *I = bd->inertia;
    assert_true(bd->mass > 0);
    assert_true(I[0] > 0 && I[1] > 0 && I[2] > 0);
    assert_true(I[0] <= I[1] + I[2] + 1e-15 && I[1] <= I[0] + I[2] + 1e-15 && I[2] <= I[0] + I[1] + 1e-15);
  }
}

/* Segment lengths and heights at the standing pose vs Drillis & Contini (1966) fractions of
 * height (Winter 2009, Fig. 4.1): thigh 0.245 H, shank 0.246 H, hip (trochanter) height 0.530 H,
 * forearm 0.146 H, shoulder (acromion) height 0.818 H, elbow height 0.630 H, wrist height 0.485 H
 * (arms hanging; Drillis' upper arm, 0.186 H, is measured from the acromion, not the joint). */
static void test_segment_lengths(void **state) {
  Full *h = *state;
  double q[NCOORD];
  const double zero[NLEG] = {0};
  pose(h, zero, q);
  assert_int_equal(path_model_fk(h->fk, q, h->frames), 0);
  double hip[3], knee[3], ankle[3], sh[3], el[3], wr[3];
  joint_centre(h, "hip_r", hip);
  joint_centre(h, "knee_r", knee);
  joint_centre(h, "ankle_r", ankle);
  joint_centre(h, "acromial_r", sh);
  joint_centre(h, "elbow_r", el);
  joint_centre(h, "radius_hand_r", wr);
  double thigh = dist3(hip, knee), shank = dist3(knee, ankle), ua = dist3(sh, el), fa = dist3(el, wr);
  print_message("thigh %.4f m (%.4f H), shank %.4f (%.4f H), hip height %.4f (%.4f H)\n", thigh,
                thigh / HEIGHT, shank, shank / HEIGHT, hip[1], hip[1] / HEIGHT);
  print_message("upper arm %.4f m (%.4f H), forearm %.4f (%.4f H), shoulder centre %.4f m high "
                "(%.4f H), %.4f m apart (%.4f H)\n", ua, ua / HEIGHT, fa, fa / HEIGHT, sh[1],
                sh[1] / HEIGHT, 2 * sh[2], 2 * sh[2] / HEIGHT);
  assert_true(fabs(thigh / HEIGHT - 0.245) < 0.015);
  assert_true(fabs(shank / HEIGHT - 0.246) < 0.015);
  assert_true(fabs(hip[1] / HEIGHT - 0.530) < 0.03);
  double com[3];
  mass_centre(h, com);
  print_message("elbow %.4f H, wrist %.4f H high; mass centre %.4f m high, %.4f m in front of the "
                "ankle centre\n", el[1] / HEIGHT, wr[1] / HEIGHT, com[1], com[0] - ankle[0]);
  assert_true(fabs(com[2]) < 1e-12);
  assert_true(fabs(el[1] / HEIGHT - 0.630) < 0.03);
  assert_true(fabs(wr[1] / HEIGHT - 0.485) < 0.03);
  assert_true(fabs(fa / HEIGHT - 0.146) < 0.015);
  assert_true(sh[1] < 0.818 * HEIGHT && sh[1] > 0.818 * HEIGHT - 0.12); /* below the acromion */
  assert_true(ankle[1] > 0.05 && ankle[1] < 0.11);
}

/* ---- standing on the contact spheres ---------------------------------------------------- */
typedef struct {
  double fy, moment_z, share_r; /* N, N m about the mass centre, right foot's share */
  double depth[2 * CONTACT_SPHERES_PER_FOOT]; /* m */
  double point[2 * CONTACT_SPHERES_PER_FOOT][3], force[2 * CONTACT_SPHERES_PER_FOOT][3];
  int body[2 * CONTACT_SPHERES_PER_FOOT];
  double com[3];
} Stance;

/* Standing pose with pelvis height ty, leaning by `lean` about the ankles: pelvis_tilt = lean,
 * both ankle angles -lean (the feet stay flat), every other angle 0. */
static void stance_pose(const Full *h, double ty, double lean, double *q) {
  const double zero[NLEG] = {0};
  pose(h, zero, q);
  q[osim_find_coord(h->m, "pelvis_ty")] = ty;
  q[osim_find_coord(h->m, "pelvis_tilt")] = lean;
  q[osim_find_coord(h->m, "ankle_angle_r")] = q[osim_find_coord(h->m, "ankle_angle_l")] = -lean;
}

/* The twelve sphere forces (contact_sphere, the paper's K = 1e6 N/m^2, c = 2 s/m, R = 0.02 m)
 * at rest in stance_pose(ty, tilt). */
static void stance_forces(Full *h, double ty, double tilt, Stance *st) {
  double q[NCOORD];
  stance_pose(h, ty, tilt, q);
  assert_int_equal(path_model_fk(h->fk, q, h->frames), 0);
  mass_centre(h, st->com);
  ContactConsts kc = contact_default_consts();
  st->fy = st->moment_z = 0;
  double right = 0;
  for (int s = 0; s < 2; s++) {
    ContactSite site[CONTACT_SPHERES_PER_FOOT];
    assert_int_equal(contact_foot_layout(s ? 'l' : 'r', site), CONTACT_SPHERES_PER_FOOT);
    for (int i = 0; i < CONTACT_SPHERES_PER_FOOT; i++) {
      int n = s * CONTACT_SPHERES_PER_FOOT + i, b = osim_find_body(h->m, site[i].body);
      assert_true(b > 0);
      SxGraph *g = sx_graph_new();
      assert_non_null(g);
      const PathFrame *f = &h->frames[b];
      ContactBody cb = {sx_m33_num(g, f->R), sx_v3_num(g, f->p[0], f->p[1], f->p[2]), sx_v3_zero(g), sx_v3_zero(g)};
      ContactSphere cs = {sx_num(g, 1e6), sx_num(g, 2), sx_num(g, CONTACT_PAPER_RADIUS),
                          sx_v3_num(g, site[i].centre[0], site[i].centre[1], site[i].centre[2])};
      ContactOut out;
      contact_sphere(&kc, &cs, &cb, &out);
      Sx v[7] = {out.depth, out.force.x, out.force.y, out.force.z, out.point.x, out.point.y, out.point.z};
      double d[7];
      for (int k = 0; k < 7; k++) assert_true(sx_is_const(v[k], &d[k]));
      sx_graph_free(g);
      st->depth[n] = d[0];
      st->body[n] = b;
      memcpy(st->force[n], d + 1, sizeof st->force[n]);
      memcpy(st->point[n], d + 4, sizeof st->point[n]);
      st->fy += d[2];
      st->moment_z += (d[4] - st->com[0]) * d[2] - (d[5] - st->com[1]) * d[1];
      if (!s) right += d[2];
    }
  }
  st->share_r = right / st->fy;
}

/* Pelvis height at which the sphere forces carry the weight W, leaning by tilt
 * (bisection: the total force grows monotonically as the body is lowered). */
static double stance_height(Full *h, double tilt, double W, Stance *st) {
  double ty0 = h->m->coords[osim_find_coord(h->m, "pelvis_ty")].default_value;
  double lo = ty0 - 0.05, hi = ty0 + 0.02;
  for (int it = 0; it < 50; it++) {
    double mid = 0.5 * (lo + hi);
    stance_forces(h, mid, tilt, st);
    if (st->fy > W) lo = mid;
    else hi = mid;
  }
  return 0.5 * (lo + hi);
}

/* Quiet standing on the twelve spheres: the pelvis height and the lean about the ankles at which
 * the sphere forces carry the body weight with no net moment about the mass centre (nested
 * bisections: height for the weight, lean for the moment: leaning forwards moves the mass
 * centre forwards over the fixed feet);
 * then the penetrations are plausible, both feet share the weight and the model's inverse
 * dynamics with those twelve forces as loads needs no pelvis residual. */
static void test_standing_on_spheres(void **state) {
  Full *h = *state;
  const double W = MASS * GRAVITY;
  Stance st;
  double lo = -8 * DEG, hi = 8 * DEG, ty = 0, tilt = 0;
  stance_height(h, lo, W, &st);
  assert_true(st.moment_z < 0); /* leaning forwards... */
  stance_height(h, hi, W, &st);
  assert_true(st.moment_z > 0); /* ... and backwards bracket the balance */
  for (int it = 0; it < 40; it++) {
    tilt = 0.5 * (lo + hi);
    ty = stance_height(h, tilt, W, &st);
    if (st.moment_z > 0) hi = tilt;
    else lo = tilt;
  }
  stance_forces(h, ty, tilt, &st);
  print_message("standing equilibrium: pelvis_ty %.4f m (default %.4f), lean %+.3f deg, "
                "right foot %.1f %% of %.1f N, net moment %.2e N m\n", ty,
                h->m->coords[osim_find_coord(h->m, "pelvis_ty")].default_value, tilt / DEG,
                100 * st.share_r, st.fy, st.moment_z);
  assert_true(fabs(st.fy - W) < 1e-6 * W && fabs(st.moment_z) < 1e-6 * W);
  double dmin = 1, dmax = -1;
  for (int n = 0; n < 2 * CONTACT_SPHERES_PER_FOOT; n++) {
    print_message("  sphere %2d %-7s penetration %5.2f mm, normal force %6.1f N\n",
                  n % CONTACT_SPHERES_PER_FOOT + 1, h->m->bodies[st.body[n]].name,
                  st.depth[n] * 1e3, st.force[n][1]);
    dmin = fmin(dmin, st.depth[n]);
    dmax = fmax(dmax, st.depth[n]);
  }
  /* every sphere in contact, at a few millimetres (heel-pad compression under body weight is
   * of the order of 1 cm, e.g. Gefen A et al. 2001 J Biomech 34:1661-1665) */
  assert_true(dmin > 1e-3 && dmax < 0.02);
  assert_true(fabs(st.share_r - 0.5) < 1e-6);
  assert_true(fabs(tilt) < 6 * DEG);
  /* inverse dynamics with the twelve forces applied at their contact points: no pelvis residual */
  ModelTree *t = NULL;
  HlError err = {0};
  if (model_tree_new(h->m, &t, &err) != 0) fail_msg("%s", err.msg);
  enum { NS = 2 * CONTACT_SPHERES_PER_FOOT };
  ModelLoadSpec spec[NS];
  double loads[9 * NS] = {0};
  for (int n = 0; n < NS; n++) {
    spec[n] = (ModelLoadSpec){st.body[n], 0, 0};
    memcpy(loads + 9 * n, st.point[n], 3 * sizeof(double));
    memcpy(loads + 9 * n + 3, st.force[n], 3 * sizeof(double));
  }
  SxFunc *f = model_id_func_new(t, NS, spec, &err);
  if (!f) fail_msg("%s", err.msg);
  double q[NCOORD], qd[NCOORD] = {0}, qdd[NCOORD] = {0}, g[3] = {0, -GRAVITY, 0}, tau[NCOORD];
  stance_pose(h, ty, tilt, q);
  double *react = hl_calloc((size_t)h->m->njoints * 6, sizeof(double));
  double *w = hl_calloc(sx_func_work(f), sizeof(double));
  const double *in[5] = {q, qd, qdd, g, loads};
  double *out[2] = {tau, react};
  sx_func_eval(f, in, out, w);
  for (int c = 0; c < 6; c++) {
    print_message("  residual %-16s %+.2e\n", COORDS[c], tau[c]);
    assert_true(fabs(tau[c]) < 1e-4 * W);
  }
  int ankle = osim_find_coord(h->m, "ankle_angle_r");
  print_message("  ankle moment in quiet standing %+.2f N m (right), %+.2f (left)\n", tau[ankle],
                tau[osim_find_coord(h->m, "ankle_angle_l")]);
  hl_free(w);
  hl_free(react);
  sx_func_free(f);
  model_tree_free(t);
}

/* ---- moment arms ---------------------------------------------------------------------- */
typedef struct {
  const char *muscle;
  int coord;           /* HIP_FLEX ... MTP */
  double a0, a1;       /* sweep, rad */
  double lo, hi;       /* every moment arm over the sweep lies in [lo, hi], m */
  double peak_lo, peak_hi; /* the largest magnitude lies in [peak_lo, peak_hi] */
} ArmCheck;

/* Range of the moment arm of muscle mi about right-leg coordinate j while j sweeps [a0, a1]
 * (the others at 0); moment arm = -dl/dq (positive = moment in +q). */
static void sweep(Full *h, int mi, int j, double a0, double a1, double *mn, double *mx) {
  *mn = 1e9;
  *mx = -1e9;
  for (int s = 0; s <= 40; s++) {
    double a[NLEG] = {0};
    a[j] = a0 + (a1 - a0) * (s + 0.4137) / 40.83; /* off the round switch angles */
    double q[NCOORD];
    pose(h, a, q);
    eval_paths(h, q);
    double r = h->arm[NLEG * mi + j];
    *mn = fmin(*mn, r);
    *mx = fmax(*mx, r);
  }
}

/* Published ranges (docs/MODELS.md): knee extensors 3-5 cm (Herzog & Read 1993), Achilles 4-6 cm
 * (Rugg et al. 1990, Maganaris et al. 1998), tibialis anterior 3-5 cm (Maganaris et al. 1999),
 * hamstrings at the hip 5-8 cm (Nemeth & Ohlsen 1985), gluteus medius abduction 4-7 cm and
 * adductor longus adduction 4-8 cm at the hip (Dostal & Andrews 1981), subtalar: peronei
 * eversion, tibialis posterior inversion 1-4 cm (Klein et al. 1996; indicative). */
static void test_moment_arms(void **state) {
  Full *h = *state;
  const ArmCheck checks[] = {
      {"vaslat_r", KNEE, 0, 100 * DEG, -0.06, -0.02, 0.03, 0.055},
      {"vasint_r", KNEE, 0, 100 * DEG, -0.06, -0.02, 0.03, 0.055},
      {"vasmed_r", KNEE, 0, 100 * DEG, -0.06, -0.02, 0.03, 0.055},
      {"recfem_r", KNEE, 0, 100 * DEG, -0.06, -0.02, 0.03, 0.055},
      {"bfsh_r", KNEE, 0, 100 * DEG, 0.005, 0.05, 0.02, 0.05},
      {"semimem_r", KNEE, 0, 100 * DEG, 0.005, 0.06, 0.025, 0.06},
      {"bflh_r", KNEE, 0, 100 * DEG, 0.005, 0.05, 0.02, 0.05},
      {"gasmed_r", KNEE, 0, 60 * DEG, 0.0, 0.04, 0.01, 0.04},
      {"semimem_r", HIP_FLEX, -10 * DEG, 90 * DEG, -0.09, -0.03, 0.05, 0.08},
      {"semiten_r", HIP_FLEX, -10 * DEG, 90 * DEG, -0.09, -0.03, 0.05, 0.08},
      {"bflh_r", HIP_FLEX, -10 * DEG, 90 * DEG, -0.09, -0.03, 0.05, 0.08},
      {"glmax2_r", HIP_FLEX, -10 * DEG, 90 * DEG, -0.10, -0.01, 0.04, 0.10},
      {"iliacus_r", HIP_FLEX, -10 * DEG, 60 * DEG, 0.005, 0.07, 0.02, 0.07},
      {"psoas_r", HIP_FLEX, -10 * DEG, 60 * DEG, 0.005, 0.07, 0.02, 0.07},
      {"recfem_r", HIP_FLEX, -10 * DEG, 60 * DEG, 0.01, 0.07, 0.03, 0.07},
      {"glmed2_r", HIP_ADD, -30 * DEG, 20 * DEG, -0.08, -0.02, 0.04, 0.07},
      {"glmin2_r", HIP_ADD, -30 * DEG, 20 * DEG, -0.08, -0.01, 0.03, 0.07},
      {"addlong_r", HIP_ADD, -30 * DEG, 20 * DEG, 0.02, 0.10, 0.04, 0.08},
      {"soleus_r", ANKLE, -30 * DEG, 15 * DEG, -0.065, -0.03, 0.04, 0.065},
      {"gasmed_r", ANKLE, -30 * DEG, 15 * DEG, -0.065, -0.03, 0.04, 0.065},
      {"gaslat_r", ANKLE, -30 * DEG, 15 * DEG, -0.065, -0.03, 0.04, 0.065},
      {"tibant_r", ANKLE, -30 * DEG, 15 * DEG, 0.015, 0.06, 0.03, 0.06},
      {"tibpost_r", SUBTALAR, -10 * DEG, 20 * DEG, 0.0, 0.04, 0.01, 0.04},
      {"perlong_r", SUBTALAR, -10 * DEG, 20 * DEG, -0.04, 0.0, 0.01, 0.04},
      {"perbrev_r", SUBTALAR, -10 * DEG, 20 * DEG, -0.04, 0.0, 0.01, 0.04},
  };
  const char *cn[NLEG] = {"hip flex", "hip add", "hip rot", "knee", "ankle", "subtalar", "mtp"};
  int bad = 0;
  for (size_t i = 0; i < sizeof checks / sizeof checks[0]; i++) {
    const ArmCheck *c = &checks[i];
    double mn, mx;
    sweep(h, muscle(h, c->muscle), c->coord, c->a0, c->a1, &mn, &mx);
    double peak = fmax(fabs(mn), fabs(mx));
    int ok = mn >= c->lo && mx <= c->hi && peak >= c->peak_lo && peak <= c->peak_hi;
    print_message("%-10s %-8s [%+.0f, %+.0f] deg: moment arm %+.4f .. %+.4f m, peak %.4f %s\n",
                  c->muscle, cn[c->coord], c->a0 / DEG, c->a1 / DEG, mn, mx, peak,
                  ok ? "ok" : "OUT OF RANGE");
    bad += !ok;
  }
  /* muscles have no moment arm about joints they do not cross */
  const struct { const char *muscle; int coord; } none[] = {
      {"vaslat_r", HIP_FLEX}, {"vasint_r", ANKLE}, {"bfsh_r", HIP_ADD}, {"soleus_r", KNEE},
      {"tibant_r", KNEE},     {"glmax1_r", KNEE},  {"glmed1_r", ANKLE}, {"psoas_r", KNEE},
      {"soleus_r", MTP},      {"perlong_r", HIP_ROT}};
  double q[NCOORD];
  const double a[NLEG] = {30 * DEG, 5 * DEG, 10 * DEG, 40 * DEG, 10 * DEG, 5 * DEG, 10 * DEG};
  pose(h, a, q);
  eval_paths(h, q);
  for (size_t i = 0; i < sizeof none / sizeof none[0]; i++)
    assert_true(fabs(h->arm[NLEG * muscle(h, none[i].muscle) + none[i].coord]) < 1e-9);
  /* and the left leg's muscles none about the right leg */
  for (int k = 0; k < NSTEM; k++) {
    char nm[32];
    snprintf(nm, sizeof nm, "%s_l", STEMS[k]);
    for (int j = 0; j < NLEG; j++) assert_true(fabs(h->arm[NLEG * muscle(h, nm) + j]) < 1e-12);
  }
  assert_int_equal(bad, 0);
}

/* gait2392's conditional via points switch at fixed angles; every path length stays continuous
 * over each leg coordinate's range (steps under 1 mm at 0.1 deg resolution). */
static void test_path_length_continuity(void **state) {
  Full *h = *state;
  double worst = 0;
  int worst_m = -1, worst_c = -1;
  double *prev = hl_calloc((size_t)h->m->nmuscles, sizeof(double));
  for (int j = 0; j < NLEG; j++) {
    const double *rg = h->m->coords[h->leg[j]].range;
    int n = (int)((rg[1] - rg[0]) / (0.1 * DEG));
    for (int s = 0; s <= n; s++) {
      double a[NLEG] = {0}, q[NCOORD];
      a[j] = rg[0] + (rg[1] - rg[0]) * s / n;
      pose(h, a, q);
      HlError he = {0};
      if (path_eval_all(h->ps, path_model_fk, h->fk, q, 0, NULL, h->len, NULL, NULL, NULL, h->work, &he) != 0)
        fail_msg("%s", he.msg);
      for (int k = 0; k < h->m->nmuscles; k++) {
        if (s > 0 && fabs(h->len[k] - prev[k]) > worst) worst = fabs(h->len[k] - prev[k]), worst_m = k, worst_c = j;
        prev[k] = h->len[k];
      }
    }
  }
  hl_free(prev);
  print_message("largest length step %.3f mm (%s over %s)\n", worst * 1e3,
                h->m->muscles[worst_m].name, h->m->coords[h->leg[worst_c]].name);
  assert_true(worst < 1e-3);
}

/* ---- maximum isometric joint moments ---------------------------------------------------- */
/* Sum over the right leg's muscles with a moment arm of sign `sign` about coordinate j of the
 * active isometric force (compliant-tendon equilibrium, a = 1 minus a = 0) times the arm. */
static double joint_moment(Full *h, const double a[NLEG], int j, int sign) {
  double q[NCOORD];
  pose(h, a, q);
  eval_paths(h, q);
  double tot = 0;
  for (int k = 0; k < NSTEM; k++) {
    char nm[32];
    snprintf(nm, sizeof nm, "%s_r", STEMS[k]);
    int mi = muscle(h, nm);
    double r = h->arm[NLEG * mi + j];
    if (r * sign > 1e-6) tot += isometric_active_moment(h->m, mi, h->len[mi], r);
  }
  return tot * sign;
}

typedef struct {
  const char *what;
  int coord, sign;
  double a0, a1;
  double base[NLEG];
  double lo, hi; /* published range of the peak, N m */
} MomentCheck;

/* Published peak isometric moments of adult men (docs/MODELS.md): knee extension 200-300 N m,
 * plantarflexion 150-250 N m (Anderson et al. 2007), hip extension 150-350 N m, hip flexion
 * 100-250 N m, hip abduction 100-250 N m (Cahalan et al. 1989), knee flexion 100-200 N m,
 * dorsiflexion 30-70 N m. */
static void test_max_isometric_moments(void **state) {
  Full *h = *state;
  const MomentCheck checks[] = {
      {"knee extension (hip 80 deg)", KNEE, -1, 0, 110 * DEG, {80 * DEG}, 200, 300},
      {"knee flexion (hip 80 deg)", KNEE, +1, 0, 110 * DEG, {80 * DEG}, 100, 200},
      {"plantarflexion (knee 0)", ANKLE, -1, -40 * DEG, 20 * DEG, {0}, 150, 250},
      {"dorsiflexion (knee 0)", ANKLE, +1, -40 * DEG, 20 * DEG, {0}, 30, 70},
      {"hip extension (knee 0)", HIP_FLEX, -1, -10 * DEG, 100 * DEG, {0}, 150, 350},
      {"hip flexion (knee 0)", HIP_FLEX, +1, -10 * DEG, 100 * DEG, {0}, 100, 250},
      {"hip abduction (knee 0)", HIP_ADD, -1, -30 * DEG, 20 * DEG, {0}, 100, 250},
  };
  int bad = 0;
  for (size_t i = 0; i < sizeof checks / sizeof checks[0]; i++) {
    const MomentCheck *c = &checks[i];
    double best = -1, at = 0;
    for (int s = 0; s <= 30; s++) {
      double a[NLEG];
      memcpy(a, c->base, sizeof a);
      a[c->coord] = c->a0 + (c->a1 - c->a0) * (s + 0.4137) / 30.83;
      double M = joint_moment(h, a, c->coord, c->sign);
      if (M > best) best = M, at = a[c->coord];
    }
    int ok = best >= c->lo && best <= c->hi;
    print_message("%-28s %6.1f N m at %6.1f deg (range %g-%g) %s\n", c->what, best, at / DEG,
                  c->lo, c->hi, ok ? "ok" : "OUT OF RANGE");
    bad += !ok;
  }
  assert_int_equal(bad, 0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_loads_without_warnings),
      cmocka_unit_test(test_degrees_of_freedom),
      cmocka_unit_test(test_left_right_mirror),
      cmocka_unit_test(test_muscles),
      cmocka_unit_test(test_actuators),
      cmocka_unit_test(test_total_mass),
      cmocka_unit_test(test_segment_lengths),
      cmocka_unit_test(test_standing_on_spheres),
      cmocka_unit_test(test_moment_arms),
      cmocka_unit_test(test_path_length_continuity),
      cmocka_unit_test(test_max_isometric_moments),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
