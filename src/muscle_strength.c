/* muscle_strength.c: maximal isometric force from muscle volume (Handsfield et al. 2014) and
 * the volume-share effort weights (docs/FORMULATION.md section 7). */
#include "hypoload/muscle.h"

#include <stdio.h>
#include <string.h>

/* Handsfield et al. 2014 mean volume fractions of the total unilateral lower-limb muscle volume,
 * as transcribed in docs/FORMULATION.md section 7. A group represented by several MTUs lists each
 * member's name stem; the group volume is split in proportion to the members' generic F_M0. */
typedef struct {
  const char *group;
  double fraction;          /* of V_tot */
  const char *members[5];   /* name stems (side suffix removed), NULL-terminated */
} VolumeGroup;

static const VolumeGroup volume_groups[] = {
    {"glmax", 0.1193, {"glmax1", "glmax2", "glmax3", "glmax", NULL}},
    {"addmag", 0.0786, {"addmagDist", "addmagIsch", "addmagMid", "addmagProx", NULL}},
    {"glmed", 0.0454, {"glmed1", "glmed2", "glmed3", "glmed", NULL}},
    {"psoas", 0.0380, {"psoas", NULL}},
    {"iliacus", 0.0248, {"iliacus", NULL}},
    {"sart", 0.0229, {"sart", NULL}},
    {"addlong", 0.0226, {"addlong", NULL}},
    {"glmin", 0.0147, {"glmin1", "glmin2", "glmin3", "glmin", NULL}},
    {"addbrev", 0.0147, {"addbrev", NULL}},
    {"grac", 0.0146, {"grac", NULL}},
    {"tfl", 0.0089, {"tfl", NULL}},
    {"piri", 0.0061, {"piri", NULL}},
    {"vaslat", 0.1166, {"vaslat", NULL}},
    {"vasmed", 0.0606, {"vasmed", NULL}},
    {"vasint", 0.0384, {"vasint", NULL}},
    {"recfem", 0.0379, {"recfem", NULL}},
    {"semimem", 0.0346, {"semimem", NULL}},
    {"bflh", 0.0292, {"bflh", NULL}},
    {"semiten", 0.0260, {"semiten", NULL}},
    {"bfsh", 0.0140, {"bfsh", NULL}},
    {"soleus", 0.0621, {"soleus", NULL}},
    {"gasmed", 0.0362, {"gasmed", NULL}},
    {"gaslat", 0.0211, {"gaslat", NULL}},
    {"tibant", 0.0191, {"tibant", NULL}},
    {"peroneals", 0.0183, {"perbrev", "perlong", NULL}},
    {"tibpost", 0.0149, {"tibpost", NULL}},
    {"extensors", 0.0144, {"edl", "ehl", NULL}},
    {"fhl", 0.0109, {"fhl", NULL}},
    {"fdl", 0.0043, {"fdl", NULL}},
};
enum { N_VOLUME_GROUPS = sizeof volume_groups / sizeof volume_groups[0] };

double muscle_volume_total(double height, double mass) { return 47.0 * height * mass + 1285.0; }

/* Name stem and side: "glmax1_r" -> ("glmax1", 'r'); names without _r/_l get side 0. */
static size_t name_stem(const char *name, char *side) {
  size_t n = strlen(name);
  *side = 0;
  if (n > 2 && name[n - 2] == '_' && (name[n - 1] == 'r' || name[n - 1] == 'l')) {
    *side = name[n - 1];
    return n - 2;
  }
  return n;
}

int muscle_volume_group(const char *name) {
  char side;
  size_t n = name_stem(name, &side);
  for (int g = 0; g < N_VOLUME_GROUPS; g++)
    for (int k = 0; volume_groups[g].members[k]; k++) {
      const char *m = volume_groups[g].members[k];
      if (strlen(m) == n && strncmp(m, name, n) == 0) return g;
    }
  return -1;
}

const char *muscle_volume_group_name(int group) {
  return group >= 0 && group < N_VOLUME_GROUPS ? volume_groups[group].group : NULL;
}

double muscle_volume_fraction(int group) {
  return group >= 0 && group < N_VOLUME_GROUPS ? volume_groups[group].fraction : 0.0;
}

int muscle_strength_scale(int n, const char *const *names, const double *f_max_generic,
                          const double *l_opt, double height, double mass, double specific_tension,
                          double *volume, double *f_max, double *effort_weight, HlError *err) {
  if (!(height > 0) || !(mass > 0) || !(specific_tension > 0)) {
    return hl_error(
        err, HL_ERR_INPUT,
        "strength scaling: height %g m, mass %g kg and specific tension %g N/cm^2 must be positive",
        height, mass, specific_tension);
  }
  double v_tot = muscle_volume_total(height, mass);
  double sum_v = 0;
  for (int j = 0; j < n; j++) {
    int g = muscle_volume_group(names[j]);
    if (g < 0) {
      return hl_error(err, HL_ERR_REF,
                      "strength scaling: muscle '%s' has no Handsfield volume fraction "
                      "(expected a Rajagopal-style name such as recfem_r)",
                      names[j]);
    }
    if (!(f_max_generic[j] > 0) || !(l_opt[j] > 0)) {
      return hl_error(err, HL_ERR_INPUT,
                      "strength scaling: muscle '%s' needs positive max_isometric_force and "
                      "optimal_fiber_length (got %g N, %g m)",
                      names[j], f_max_generic[j], l_opt[j]);
    }
    /* Share of the group: this muscle's generic F_M0 over the group's on the same side. */
    char side;
    name_stem(names[j], &side);
    double group_f = 0;
    for (int k = 0; k < n; k++) {
      char side_k;
      name_stem(names[k], &side_k);
      if (side_k == side && muscle_volume_group(names[k]) == g) group_f += f_max_generic[k];
    }
    volume[j] = volume_groups[g].fraction * v_tot * f_max_generic[j] / group_f;
    sum_v += volume[j];
  }
  for (int j = 0; j < n; j++) {
    /* PCSA in cm^2 = volume (cm^3) / optimal fibre length (cm) */
    double pcsa = volume[j] / (100.0 * l_opt[j]);
    f_max[j] = specific_tension * pcsa;
    effort_weight[j] = 100.0 * volume[j] / sum_v;
  }
  return 0;
}
