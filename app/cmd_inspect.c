/* cmd_inspect.c: `hypoload inspect MODEL.osim`: what hypoload reads from an OpenSim model. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "hypoload/osim.h"
#include "hypoload/term.h"

static const char *motion_name(OsimMotion m) {
  return m == OSIM_MOTION_TRANSLATIONAL ? "translational" : m == OSIM_MOTION_COUPLED ? "coupled" : "rotational";
}

/* Every name and text from the model file goes through term_name: it cannot drive the terminal. */
static void print_model(const OsimModel *m) {
  TermNames tn = {0}, *T = &tn;
  printf("model %s (%s, OpenSim XML version %d)\n", term_name(T, m->name), term_name(T, m->file), m->version);
  printf("gravity %g %g %g m/s^2; total mass %.4f kg\n", m->gravity[0], m->gravity[1], m->gravity[2],
         osim_total_mass(m));
  printf("\nbodies (%d, excluding ground)\n", m->nbodies - 1);
  for (int i = 1; i < m->nbodies; i++) {
    const OsimBody *b = &m->bodies[i];
    printf("  %-22s mass %9.4f kg  com % .5f % .5f % .5f m\n", term_name(T, b->name), b->mass, b->com[0], b->com[1], b->com[2]);
  }
  printf("\njoints (%d)\n", m->njoints);
  for (int i = 0; i < m->njoints; i++) {
    const OsimJoint *j = &m->joints[i];
    printf("  %-22s %-15s %s -> %s", term_name(T, j->name), term_name(T, j->type), term_name(T, m->bodies[j->parent].name),
           term_name(T, m->bodies[j->child].name));
    if (j->ncoords) {
      printf("  [");
      for (int c = 0; c < j->ncoords; c++) printf("%s%s", c ? " " : "", term_name(T, m->coords[j->first_coord + c].name));
      printf("]");
    }
    if (j->reversed)
      printf("  reversed (the tree runs %s -> %s)", term_name(T, m->bodies[j->child].name), term_name(T, m->bodies[j->parent].name));
    printf("\n");
  }
  printf("\ncoordinates (%d)\n", m->ncoords);
  int locked = 0, clamped = 0;
  for (int i = 0; i < m->ncoords; i++) {
    const OsimCoordinate *q = &m->coords[i];
    int rot = q->motion == OSIM_MOTION_ROTATIONAL;
    double s = rot ? 180.0 / M_PI : 1.0;
    printf("  %-22s %-13s range [% 9.3f, % 9.3f] %s  default % 8.3f%s%s\n", term_name(T, q->name), motion_name(q->motion),
           q->range[0] * s, q->range[1] * s, rot ? "deg" : q->motion == OSIM_MOTION_COUPLED ? "   " : "m  ", q->default_value * s,
           q->locked ? "  locked" : "", q->clamped ? "  clamped" : "");
    locked += q->locked;
    clamped += q->clamped;
  }
  printf("  (%d locked, %d clamped)\n", locked, clamped);
  if (m->ncouplers) {
    printf("\ncoordinate couplers (%d)\n", m->ncouplers);
    for (int i = 0; i < m->ncouplers; i++)
      printf("  %-30s %s = f(%s)%s\n", term_name(T, m->couplers[i].name), term_name(T, m->coords[m->couplers[i].dependent].name),
             term_name(T, m->coords[m->couplers[i].independent].name), m->couplers[i].enforced ? "" : "  (not enforced)");
  }
  printf("\nmuscles (%d)\n", m->nmuscles);
  for (int i = 0; i < m->nmuscles; i++) {
    const OsimMuscle *u = &m->muscles[i];
    printf("  %-16s %-30s F0 %8.2f N  lopt %.4f m  lts %.4f m  alpha %.3f rad  %d points, %d wraps\n", term_name(T, u->name),
           term_name(T, u->type), u->max_isometric_force, u->optimal_fiber_length, u->tendon_slack_length,
           u->pennation_angle_at_optimal, u->npoints, u->nwraps);
  }
  printf("\nwrap objects (%d)\n", m->nwraps);
  for (int i = 0; i < m->nwraps; i++) {
    static const char *k[] = {"cylinder", "sphere", "ellipsoid", "torus"};
    printf("  %-22s %-9s on %s\n", term_name(T, m->wraps[i].name), k[m->wraps[i].kind], term_name(T, m->bodies[m->wraps[i].body].name));
  }
  if (m->nactuators || m->nbody_actuators) {
    printf("\nactuators (%d coordinate, %d point/torque)\n", m->nactuators, m->nbody_actuators);
    for (int i = 0; i < m->nactuators; i++)
      printf("  %-22s CoordinateActuator on %s, optimal force %g\n", term_name(T, m->actuators[i].name),
             term_name(T, m->coords[m->actuators[i].coord].name), m->actuators[i].optimal_force);
    for (int i = 0; i < m->nbody_actuators; i++)
      printf("  %-22s %s on %s, optimal force %g\n", term_name(T, m->body_actuators[i].name),
             m->body_actuators[i].is_torque ? "TorqueActuator" : "PointActuator",
             term_name(T, m->bodies[m->body_actuators[i].body].name), m->body_actuators[i].optimal_force);
  }
  printf("\nmarkers (%d)\n", m->nmarkers);
  for (int i = 0; i < m->nmarkers; i++)
    printf("  %-22s on %-16s % .5f % .5f % .5f m\n", term_name(T, m->markers[i].name), term_name(T, m->bodies[m->markers[i].body].name),
           m->markers[i].location[0], m->markers[i].location[1], m->markers[i].location[2]);
  printf("\nwarnings (%d)\n", m->nwarnings);
  for (int i = 0; i < m->nwarnings; i++) {
    printf("  ");
    term_fputs(m->warnings[i], stdout);
    putchar('\n');
  }
}

int cli_inspect(int argc, char **argv) {
  const char *path = NULL;
  for (int i = 1; i < argc; i++) {
    if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) {
      printf("usage: hypoload inspect MODEL.osim\n");
      return CLI_OK;
    }
    if (path) {
      char a[512];
      fprintf(stderr, "hypoload inspect: one model file expected, got also '%s'\n", term_safe(argv[i], a, sizeof a));
      return CLI_USER_ERROR;
    }
    path = argv[i];
  }
  if (!path) {
    fprintf(stderr, "usage: hypoload inspect MODEL.osim\n");
    return CLI_USER_ERROR;
  }
  OsimModel *m;
  HlError err;
  int st = osim_read_file(path, &m, &err);
  if (st != HL_OK) {
    fprintf(stderr, "hypoload inspect: ");
    term_fputs(err.msg, stderr);
    fputc('\n', stderr);
    return st == HL_ERR_NOMEM ? CLI_INTERNAL_ERROR : CLI_USER_ERROR;
  }
  print_model(m);
  osim_free(m);
  return CLI_OK;
}
