/* muscle.h: Hill-type muscle-tendon model (De Groote et al. 2016), activation dynamics, torque
 * actuators and strength scaling, written on expression-graph scalars (sx.h).
 *
 * Equations and constants: docs/FORMULATION.md sections 1 (muscle), 2 (activation), 7 (strength).
 * Everything is in SI units. Expressions are built in the graph of the inputs; nothing here
 * allocates outside that graph, and nothing prints. Invalid inputs (an invalid Sx) propagate as
 * invalid outputs, as everywhere in sx. */
#ifndef HYPOLOAD_MUSCLE_H
#define HYPOLOAD_MUSCLE_H

#include <stddef.h>

#include "hypoload/osim.h"
#include "hypoload/sx.h"

/* ---- parameters ---------------------------------------------------------------------------- */
typedef struct {
  double f_max;     /* N, maximal isometric force F_M0 */
  double l_opt;     /* m, optimal fibre length l_M0 */
  double l_slack;   /* m, tendon slack length l_Ts */
  double alpha_opt; /* rad, pennation angle at optimal fibre length */
  double v_max;     /* m/s, maximal contraction velocity (10 l_M0 by default) */
  double k_tendon;  /* tendon stiffness shape factor k_T (35 by default) */
} MuscleParams;

#define MUSCLE_K_TENDON 35.0          /* default tendon stiffness factor */
#define MUSCLE_V_MAX_PER_L_OPT 10.0   /* maximal contraction velocity, optimal lengths per s */
#define MUSCLE_DAMPING 0.01           /* fibre damping d (normalised) */
#define MUSCLE_SPECIFIC_TENSION 60.0  /* N/cm^2 */

/* Parameters from the values every OpenSim muscle class stores. max_contraction_velocity is in
 * optimal fibre lengths per second (<= 0 selects the default 10); k_tendon <= 0 selects 35.
 * Returns 0, or HL_ERR_INPUT with err naming the muscle and the bad value (non-positive force
 * or lengths, pennation outside [0, pi/2)). */
int muscle_params_make(const char *name, double f_max, double l_opt, double l_slack,
                       double alpha_opt, double max_contraction_velocity, double k_tendon,
                       MuscleParams *p, HlError *err);

/* Parameters of model muscle k from the properties every OpenSim muscle class stores
 * (max_isometric_force, optimal_fiber_length, tendon_slack_length, pennation_angle_at_optimal,
 * max_contraction_velocity), with k_T = 35. A study may then override any field. Missing
 * pennation is 0 and missing max_contraction_velocity 10 (OpenSim's class defaults); missing or
 * non-positive force and lengths are errors naming the file, line and muscle. */
int muscle_params_from_osim(const OsimModel *m, int k, MuscleParams *p, HlError *err);

/* ---- curves (normalised) ------------------------------------------------------------------- */
Sx muscle_curve_active_length(Sx lm_norm);   /* f_L: sum of three Gaussians */
Sx muscle_curve_passive_length(Sx lm_norm);  /* f_PE */
Sx muscle_curve_velocity(Sx vm_norm);        /* f_V, asinh form; vm_norm < 0 shortening */
Sx muscle_curve_tendon(Sx lt_norm, double k_tendon);     /* f_T(l~_T) */
Sx muscle_curve_tendon_inv(Sx ft_norm, double k_tendon); /* l~_T(F~_T) */
double muscle_tendon_shift(double k_tendon);             /* s(k_T); s(35) = 0 */

/* ---- muscle-tendon unit -------------------------------------------------------------------- */
typedef struct {
  Sx a;    /* activation (state), [0, 1] */
  Sx ft;   /* normalised tendon force F~_T (state) */
  Sx dft;  /* dF~_T/dt (control), 1/s */
  Sx lmt;  /* muscle-tendon length, m */
  Sx vmt;  /* muscle-tendon lengthening velocity, m/s */
} MuscleIn;

typedef struct {
  Sx lt_norm;      /* l~_T */
  Sx l_tendon;     /* m */
  Sx l_fibre;      /* m */
  Sx lm_norm;      /* l~_M */
  Sx cos_alpha;    /* cosine of the pennation angle */
  Sx v_tendon;     /* tendon lengthening velocity, m/s */
  Sx v_fibre;      /* fibre velocity, m/s (negative shortening) */
  Sx vm_norm;      /* v~_M = v_M / v_max */
  Sx f_act_len;    /* f_L(l~_M) */
  Sx f_vel;        /* f_V(v~_M) */
  Sx fce_norm;     /* F~_ce = a f_L f_V + d v~_M */
  Sx fpe_norm;     /* F~_pe = f_PE(l~_M) */
  Sx hill;         /* Hill-equilibrium residual (F~_ce + F~_pe) cos(alpha) - F~_T, impose = 0 */
  Sx force_tendon; /* F_T = F_M0 F~_T, N */
  Sx force_ce;     /* N */
  Sx force_pass;   /* N */
} MuscleOut;

/* Builds every quantity of docs/FORMULATION.md section 1 in the graph of the inputs. */
void muscle_hill(const MuscleParams *p, const MuscleIn *in, MuscleOut *out);

/* ---- activation dynamics (section 2) ------------------------------------------------------- */
#define MUSCLE_TAU_ACT 0.015   /* s */
#define MUSCLE_TAU_DEACT 0.060 /* s */
#define MUSCLE_TAU_TORQUE 0.035 /* s, torque-actuator excitation delay */
#define MUSCLE_TORQUE_MAX 150.0 /* N m, torque-actuator scale */

/* Path constraints that keep the eliminated excitation in [0, 1]:
 *   act1 = da/dt + a/tau_d >= 0      and      act2 = da/dt + a/tau_a <= 1/tau_a. */
void muscle_activation_constraints(Sx a, Sx adot, Sx *act1, Sx *act2);
/* Bounds of those constraints, [lb, ub] each (1e19 = no bound, Ipopt's infinity). */
void muscle_activation_constraint_bounds(double lb[2], double ub[2]);
/* Bounds of the control da/dt: [-1/tau_d, 1/tau_a]. */
void muscle_activation_rate_bounds(double *lb, double *ub);
/* Excitation recovered from (a, da/dt) after the solve (Raasch model inverted). */
double muscle_excitation(double a, double adot);

/* Torque actuator: da_tau/dt = (e_tau - a_tau)/0.035, torque = a_tau * t_max. */
Sx muscle_torque_actuator_rate(Sx e, Sx a);
Sx muscle_torque_actuator_torque(Sx a, double t_max);

/* ---- strength scaling from muscle volume (section 7) --------------------------------------- */
/* Handsfield et al. 2014: total unilateral lower-limb muscle volume in cm^3 (h in m, m in kg). */
double muscle_volume_total(double height, double mass);
/* Volume group of a muscle (Rajagopal names, side suffix _r/_l ignored), -1 if none. */
int muscle_volume_group(const char *name);
const char *muscle_volume_group_name(int group); /* NULL if out of range */
double muscle_volume_fraction(int group);        /* fraction of V_tot, 0 if out of range */
/* For n muscles: volume V_j (cm^3), F_M0,j = sigma * V_j / l_M0,j (sigma = specific_tension in
 * N/cm^2, the paper's 60 = MUSCLE_SPECIFIC_TENSION) and effort weight
 * P_V,j = 100 V_j / sum_k V_k (percent). Groups spread over several MTUs (glmax1-3, addmag x4,
 * perbrev + perlong, edl + ehl, ...) are split in proportion to the generic F_M0 within one
 * side. l_opt in m. Returns 0, or < 0 with err naming the first muscle without a fraction or
 * with bad values. */
int muscle_strength_scale(int n, const char *const *names, const double *f_max_generic,
                          const double *l_opt, double height, double mass, double specific_tension,
                          double *volume, double *f_max, double *effort_weight, HlError *err);

#endif
