/* contact.c: smooth Hunt-Crossley sphere-ground contact force (docs/FORMULATION.md section 3). */
#include "hypoload/contact.h"

#include <math.h>

ContactConsts contact_default_consts(void) {
  ContactConsts k = {.mu_static = 0.8, .mu_dynamic = 0.8, .mu_viscous = 0.5, .v_trans = 0.2,
                     .eps = 1e-5, .eps2 = 1e-16, .b_rate = 50.0, .b_depth = 300.0};
  return k;
}

double contact_hertz_coeff(double stiffness, double radius) {
  double kk = 0.5 * pow(stiffness, 2.0 / 3.0);
  return 4.0 / 3.0 * kk * sqrt(radius * kk);
}

/* 0.5 tanh(b x) + 0.5 + eps2: a smooth step from ~0 to 1 */
static Sx smooth_step(Sx x, double b, double eps2) {
  return sx_addc(sx_mulc(sx_tanh(sx_mulc(x, b)), 0.5), 0.5 + eps2);
}

void contact_sphere(const ContactConsts *k, const ContactSphere *s, const ContactBody *b,
                    ContactOut *o) {
  SxGraph *g = s->radius.g;
  Sx zero = sx_num(g, 0.0);
  Sx R = s->radius;
  /* 1-3: centre, penetration and contact point (normal n = +y) */
  SxV3 centre = sx_v3_add(sx_m33_mulv(b->rot, s->centre), b->origin);
  o->depth = sx_sub(R, centre.y);
  o->point = sx_v3(centre.x, sx_add(sx_sub(centre.y, R), sx_mulc(o->depth, 0.5)), centre.z);
  /* 4: velocity of the contact point; normal and tangential parts */
  SxV3 v = sx_v3_add(b->vel, sx_v3_cross(b->omega, sx_v3_sub(o->point, b->origin)));
  o->depth_rate = sx_neg(v.y);
  SxV3 vt = sx_v3(v.x, zero, v.z);
  /* 5: Hertz force with |delta| smoothed as sqrt(delta^2 + eps) */
  Sx kk = sx_mulc(sx_powc(s->stiffness, 2.0 / 3.0), 0.5);
  Sx depth_s = sx_sqrt(sx_addc(sx_sq(o->depth), k->eps));
  o->f_elastic = sx_mul(sx_mulc(kk, 4.0 / 3.0),
                        sx_mul(sx_sqrt(sx_mul(R, kk)), sx_powc(depth_s, 1.5)));
  /* 6-7: Hunt-Crossley dissipation; the first switch removes tension when 1 + 1.5 c ddelta < 0,
   * the second fades the force out above the ground. */
  Sx c15 = sx_mulc(s->dissipation, 1.5);
  Sx f_hd = sx_mul(o->f_elastic, sx_addc(sx_mul(c15, o->depth_rate), 1.0));
  Sx sw_rate = smooth_step(sx_add(o->depth_rate, sx_cdiv(1.0, c15)), k->b_rate, k->eps2);
  Sx sw_depth = smooth_step(o->depth, k->b_depth, k->eps2);
  o->f_normal = sx_mul(sx_mul(sw_rate, sw_depth), f_hd);
  /* 8-9: smoothed slip speed and Stribeck-like friction coefficient (min() is the code's C0
   * kink at the transition velocity) */
  Sx v_slip = sx_sqrt(sx_addc(sx_add(sx_sq(vt.x), sx_sq(vt.z)), k->eps));
  Sx v_rel = sx_mulc(v_slip, 1.0 / k->v_trans);
  Sx stribeck = sx_addc(sx_cdiv(2.0 * (k->mu_static - k->mu_dynamic), sx_addc(sx_sq(v_rel), 1.0)),
                        k->mu_dynamic);
  o->mu = sx_add(sx_mul(sx_fmin(v_rel, sx_num(g, 1.0)), stribeck), sx_mulc(v_slip, k->mu_viscous));
  /* 10: F = f_n n - f_n mu v_t / v_slip */
  Sx ft = sx_div(sx_mul(o->f_normal, o->mu), v_slip);
  o->force = sx_v3(sx_neg(sx_mul(ft, vt.x)), o->f_normal, sx_neg(sx_mul(ft, vt.z)));
  o->moment = sx_v3_cross(sx_v3_sub(o->point, b->origin), o->force);
}

int contact_foot_layout(char side, ContactSite out[CONTACT_SPHERES_PER_FOOT]) {
  /* ORDER SPHERES: sphere 1..6 of docs/FORMULATION.md section 3 (right foot). */
  static const double xz[CONTACT_SPHERES_PER_FOOT][2] = {
      {0.00190115788407966, -0.00382630379623308}, {0.148386399942063, -0.028713422052654},
      {0.133001170607051, 0.0516362473449566},     {0.06, -0.0187603084619177},
      {0.0662346661991635, 0.0263641606741698},    {0.045, 0.0618569567549652}};
  static const int on_toes[CONTACT_SPHERES_PER_FOOT] = {0, 0, 0, 1, 0, 1};
  if (side != 'r' && side != 'l') return 0;
  for (int i = 0; i < CONTACT_SPHERES_PER_FOOT; i++) {
    out[i].body = on_toes[i] ? (side == 'r' ? "toes_r" : "toes_l") : (side == 'r' ? "calcn_r" : "calcn_l");
    out[i].centre[0] = xz[i][0];
    out[i].centre[1] = on_toes[i] ? -0.0214476 : -0.021859;
    out[i].centre[2] = side == 'r' ? xz[i][1] : -xz[i][1];
  }
  return CONTACT_SPHERES_PER_FOOT;
}
