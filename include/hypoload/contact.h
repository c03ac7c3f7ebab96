/* contact.h: smooth Hunt-Crossley foot-ground contact spheres (Serrancoli et al. 2019
 * smoothing, as in Falisse et al. 2019), on expression-graph scalars (sx.h).
 *
 * Equations and constants: docs/FORMULATION.md section 3. The ground is the plane y = 0 with normal
 * (0, 1, 0). Sphere stiffness, dissipation, radius and centre are expressions, so they can be
 * optimisation parameters; the friction and smoothing constants are numbers. */
#ifndef HYPOLOAD_CONTACT_H
#define HYPOLOAD_CONTACT_H

#include "hypoload/sx.h"

typedef struct {
  double mu_static;   /* 0.8 */
  double mu_dynamic;  /* 0.8 */
  double mu_viscous;  /* 0.5 s/m */
  double v_trans;     /* m/s, transition velocity 0.2 */
  double eps;         /* m^2 (and m^2/s^2): smoothing of |delta| and of the slip speed, 1e-5 */
  double eps2;        /* floor of the tanh switches, 1e-16 */
  double b_rate;      /* s/m, sharpness of the dissipation switch, 50 */
  double b_depth;     /* 1/m, sharpness of the penetration switch, 300 */
} ContactConsts;

ContactConsts contact_default_consts(void);

typedef struct {
  Sx stiffness;   /* K, N/m^2 (1e6) */
  Sx dissipation; /* c, s/m (2) */
  Sx radius;      /* R, m */
  SxV3 centre;    /* sphere centre in the body frame, m */
} ContactSphere;

/* Kinematics of the body carrying the sphere, in the ground frame. */
typedef struct {
  SxM33 rot;   /* body-to-ground rotation: x_ground = rot x_body + origin */
  SxV3 origin; /* body origin, m */
  SxV3 vel;    /* velocity of the body origin, m/s */
  SxV3 omega;  /* angular velocity, rad/s */
} ContactBody;

typedef struct {
  Sx depth;      /* penetration delta = R - y_centre, m (positive in contact) */
  Sx depth_rate; /* d delta / dt, m/s */
  Sx f_elastic;  /* smoothed Hertz force f_H, N */
  Sx f_normal;   /* normal force after dissipation and the two switches, N */
  Sx mu;         /* friction coefficient */
  SxV3 point;    /* contact point p_c in ground, m: where `force` acts */
  SxV3 force;    /* force on the body, ground frame, N */
  SxV3 moment;   /* moment of `force` about the body origin, ground frame, N m */
} ContactOut;

/* The Hertz coefficient a of one sphere's elastic force a * depth^1.5 (N/m^1.5, step 5 of
 * contact_sphere without the smoothing): a = 4/3 k sqrt(R k), k = K^(2/3) / 2. */
double contact_hertz_coeff(double stiffness, double radius);

/* Builds the contact force of one sphere in the graph of its inputs. */
void contact_sphere(const ContactConsts *k, const ContactSphere *s, const ContactBody *b,
                    ContactOut *out);

/* Initial sphere layout of docs/FORMULATION.md section 3 (the code's values) for one foot: spheres
 * 1, 2, 3, 5 on calcn_<side>, 4 and 6 on toes_<side>, centres in the body frame (m); the left
 * foot mirrors z. side is 'r' or 'l'; returns 6, or 0 for another side. */
typedef struct {
  const char *body;  /* "calcn_r", "toes_l", ... */
  double centre[3];  /* m, body frame */
} ContactSite;
enum { CONTACT_SPHERES_PER_FOOT = 6 };
#define CONTACT_PAPER_RADIUS 0.02 /* m, fixed in the paper (the code used 0.032) */
int contact_foot_layout(char side, ContactSite out[CONTACT_SPHERES_PER_FOOT]);

#endif
