/* muscle.c: De Groote et al. 2016 muscle-tendon equations on sx scalars, activation dynamics
 * constraints and torque actuators (docs/FORMULATION.md sections 1 and 2). */
#include "hypoload/muscle.h"

#include <math.h>
#include <stdio.h>

/* Active force-length: three Gaussians (Faparam.mat rows 1-2; row 3 fixed in the code). */
static const double fl_b[3][4] = {
    {0.8144834783430084, 1.0550334289705745, 0.16238457359957373, 0.06330344846546464},
    {0.43300498439264734, 0.7167754133977603, -0.02994711697069559, 0.20035684729618783},
    {0.1, 1.0, 0.35355339059327373 /* 0.5 sqrt(0.5) */, 0.0},
};
/* Passive force-length (Fpparam.mat) and force-velocity (Fvparam.mat). */
static const double pe_k = 4.0, pe_e0 = 0.6;
static const double pe_p1 = -0.9951720500061686, pe_p2 = 53.598150033144236;
static const double fv_e1 = -0.31832343689912745, fv_e2 = -8.14915604347525,
                    fv_e3 = -0.3741215086478631, fv_e4 = 0.8856440599150038;

int muscle_params_make(const char *name, double f_max, double l_opt, double l_slack,
                       double alpha_opt, double max_contraction_velocity, double k_tendon,
                       MuscleParams *p, HlError *err) {
  const char *bad = NULL;
  double val = 0;
  if (!(f_max > 0)) bad = "max_isometric_force", val = f_max;
  else if (!(l_opt > 0)) bad = "optimal_fiber_length", val = l_opt;
  else if (!(l_slack > 0)) bad = "tendon_slack_length", val = l_slack;
  else if (!(alpha_opt >= 0 && alpha_opt < M_PI / 2)) bad = "pennation_angle_at_optimal", val = alpha_opt;
  else if (!isfinite(max_contraction_velocity)) bad = "max_contraction_velocity", val = max_contraction_velocity;
  else if (!isfinite(k_tendon)) bad = "tendon stiffness", val = k_tendon;
  if (bad) {
    return hl_error(err, HL_ERR_INPUT, "muscle '%s': %s = %g (expected %s)", name ? name : "?", bad,
                    val, bad[0] == 'p' ? "an angle in [0, pi/2) rad" : "a positive finite value");
  }
  double vm = max_contraction_velocity > 0 ? max_contraction_velocity : MUSCLE_V_MAX_PER_L_OPT;
  p->f_max = f_max;
  p->l_opt = l_opt;
  p->l_slack = l_slack;
  p->alpha_opt = alpha_opt;
  p->v_max = vm * l_opt;
  p->k_tendon = k_tendon > 0 ? k_tendon : MUSCLE_K_TENDON;
  return 0;
}

Sx muscle_curve_active_length(Sx lm) {
  Sx terms[3];
  for (int i = 0; i < 3; i++) {
    Sx num = sx_sq(sx_addc(lm, -fl_b[i][1]));
    Sx den = sx_sq(sx_addc(sx_mulc(lm, fl_b[i][3]), fl_b[i][2]));
    terms[i] = sx_mulc(sx_exp(sx_mulc(sx_div(num, den), -0.5)), fl_b[i][0]);
  }
  return sx_add(sx_add(terms[0], terms[1]), terms[2]);
}

Sx muscle_curve_passive_length(Sx lm) {
  Sx e = sx_exp(sx_mulc(sx_addc(lm, -1.0), pe_k / pe_e0));
  return sx_mulc(sx_addc(e, -1.0 - pe_p1), 1.0 / pe_p2);
}

Sx muscle_curve_velocity(Sx vm) {
  return sx_addc(sx_mulc(sx_asinh(sx_addc(sx_mulc(vm, fv_e2), fv_e3)), fv_e1), fv_e4);
}

double muscle_tendon_shift(double kt) { return (exp(35.0 * 0.005) - exp(kt * 0.005)) / 5.0; }

Sx muscle_curve_tendon(Sx lt, double kt) {
  Sx e = sx_exp(sx_mulc(sx_addc(lt, -0.995), kt));
  return sx_addc(sx_mulc(e, 0.2), -0.25 + muscle_tendon_shift(kt));
}

Sx muscle_curve_tendon_inv(Sx ft, double kt) {
  /* defined for F~_T + 0.25 - s > 0; F~_T >= 0 by its bounds */
  Sx arg = sx_mulc(sx_addc(ft, 0.25 - muscle_tendon_shift(kt)), 5.0);
  return sx_addc(sx_mulc(sx_log(arg), 1.0 / kt), 0.995);
}

void muscle_hill(const MuscleParams *p, const MuscleIn *in, MuscleOut *o) {
  double kt = p->k_tendon;
  double w = p->l_opt * sin(p->alpha_opt); /* constant fibre width */
  o->lt_norm = muscle_curve_tendon_inv(in->ft, kt);
  o->l_tendon = sx_mulc(o->lt_norm, p->l_slack);
  Sx proj = sx_sub(in->lmt, o->l_tendon); /* fibre projection on the tendon line */
  o->l_fibre = sx_sqrt(sx_addc(sx_sq(proj), w * w));
  o->lm_norm = sx_mulc(o->l_fibre, 1.0 / p->l_opt);
  o->cos_alpha = sx_div(proj, o->l_fibre);
  /* v_T from dF~_T/dt and the tendon slope df_T/dl~_T = 0.2 k_T exp(k_T (l~_T - 0.995)) */
  Sx slope = sx_mulc(sx_exp(sx_mulc(sx_addc(o->lt_norm, -0.995), kt)), 0.2 * kt);
  o->v_tendon = sx_div(sx_mulc(in->dft, p->l_slack), slope);
  o->v_fibre = sx_mul(sx_sub(in->vmt, o->v_tendon), o->cos_alpha);
  o->vm_norm = sx_mulc(o->v_fibre, 1.0 / p->v_max);
  o->f_act_len = muscle_curve_active_length(o->lm_norm);
  o->f_vel = muscle_curve_velocity(o->vm_norm);
  o->fce_norm = sx_add(sx_mul(sx_mul(in->a, o->f_act_len), o->f_vel),
                       sx_mulc(o->vm_norm, MUSCLE_DAMPING));
  o->fpe_norm = muscle_curve_passive_length(o->lm_norm);
  o->hill = sx_sub(sx_mul(sx_add(o->fce_norm, o->fpe_norm), o->cos_alpha), in->ft);
  o->force_tendon = sx_mulc(in->ft, p->f_max);
  o->force_ce = sx_mulc(o->fce_norm, p->f_max);
  o->force_pass = sx_mulc(o->fpe_norm, p->f_max);
}

void muscle_activation_constraints(Sx a, Sx adot, Sx *act1, Sx *act2) {
  *act1 = sx_add(adot, sx_mulc(a, 1.0 / MUSCLE_TAU_DEACT));
  *act2 = sx_add(adot, sx_mulc(a, 1.0 / MUSCLE_TAU_ACT));
}

void muscle_activation_constraint_bounds(double lb[2], double ub[2]) {
  lb[0] = 0.0;  /* act1 >= 0: excitation >= 0 */
  ub[0] = 1e19; /* Ipopt's infinity */
  lb[1] = -1e19;
  ub[1] = 1.0 / MUSCLE_TAU_ACT; /* act2 <= 1/tau_a: excitation <= 1 */
}

void muscle_activation_rate_bounds(double *lb, double *ub) {
  *lb = -1.0 / MUSCLE_TAU_DEACT;
  *ub = 1.0 / MUSCLE_TAU_ACT;
}

double muscle_excitation(double a, double adot) {
  double c1 = 1.0 / MUSCLE_TAU_ACT - 1.0 / MUSCLE_TAU_DEACT, c2 = 1.0 / MUSCLE_TAU_DEACT;
  if (adot <= 0) return MUSCLE_TAU_DEACT * adot + a;
  return (a * c1 - c2 + sqrt((c2 + c1 * a) * (c2 + c1 * a) + 4.0 * c1 * adot)) / (2.0 * c1);
}

Sx muscle_torque_actuator_rate(Sx e, Sx a) {
  return sx_mulc(sx_sub(e, a), 1.0 / MUSCLE_TAU_TORQUE);
}

Sx muscle_torque_actuator_torque(Sx a, double t_max) { return sx_mulc(a, t_max); }
