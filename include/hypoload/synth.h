/* synth.h: the synthetic participant — periodic single-leg hops of a planar model whose
 * "measured" data (IK, GRF, support force, ID) come from an optimal control solution.
 *
 * Two stages (docs/SYNTH.md):
 *  1. synth_template(): a spring-mass hop at gravity level g (vertical GRF a half sine over the
 *     contact time, ballistic flight at g_eff = g * 9.81 m/s^2, the rest of body weight carried by
 *     a constant vertical support force (1 - g) m 9.81 on the pelvis), mapped onto the model's
 *     coordinates: in stance the foot is flat with its heel sphere fixed on the ground and the
 *     hip and knee follow the pelvis height (planar two-link inverse kinematics on the model's
 *     own forward kinematics); in flight the leg keeps its touchdown shape with a plantarflexion
 *     and knee-extension bump. The centre of pressure lies under the whole-body mass centre.
 *  2. synth_solve(): the optimal control problem of track.h on that template. Periodic (the
 *     default): exactly one cycle from mid-flight to mid-flight, x(T) = x(0) for every state,
 *     cost muscle effort plus loose template terms (kinematics, and the GRF unless its scale is
 *     0). With the contact spheres (the default) the GRF is their force and the flight phase is
 *     prescribed by frequency and contact time; with GRF controls the contact phase is
 *     prescribed and the foot planted. Non-periodic: loose tracking of the template kinematics
 *     and GRF over the template's record. Pelvis unactuated, muscles and reserves. The solution is written as lab files with seeded
 *     measurement noise (synth_write; a periodic cycle tiled over the record), its muscle
 *     forces, activations and joint reactions as the truth of the twin experiment.
 * A 3-D model with two legs (synth_model_is_3d) is the 3-D participant (docs/SYNTH.md): the
 * other leg, arms, lumbar and mtp held (synth_model.h), the stance foot held in every axis by the
 * template, a sagittal stage and then a lifted one (SynthSolveOptions.lift); its lab files add
 * the second force plate, the free moment and the markers (.trc).
 * Library code never prints; errors come back in err. */
#ifndef HYPOLOAD_SYNTH_H
#define HYPOLOAD_SYNTH_H

#include <stddef.h>

#include "hypoload/data.h"
#include "hypoload/osim.h"
#include "hypoload/track.h"

typedef struct {
  double level;      /* gravity level as a fraction of 1 g (0.17 ... 1) */
  double freq;       /* hop frequency, Hz */
  double contact;    /* contact time, s */
  double mass;       /* body mass, kg */
  double g0;         /* 9.81 m/s^2 */
  double tilt;       /* pelvis tilt, rad (positive: the front of the pelvis rises) */
  double crouch;     /* knee flexion at touchdown, rad */
  double flight_pf;  /* plantarflexion added at mid-flight, rad */
  double flight_knee;/* knee extension at mid-flight, rad */
  double td0;        /* time of the first touchdown, s */
  double duration;   /* length of the record, s */
  double dt;         /* sample step of the template, s */
  double ground_k;   /* N/m^1.5: in stance the template's foot sinks (F / ground_k)^(2/3) into the
                        ground, as contact spheres of that total Hertz coefficient would under the
                        template force F; 0 = rigid ground (the default) */
  double grf_k;      /* shape of the template's vertical GRF, F = F_pk sin^k(pi t / t_c) with F_pk
                        from the impulse m g_eff T; 0 or 1 = the half sine (0) */
  double left_hip;   /* 3-D model: the held (non-hopping) leg's hip flexion, rad (30 deg) */
  double left_knee;  /* and its knee flexion, rad (110 deg): its spheres clear of the ground */
} SynthHop;

/* The exponent k of a sin^k stance force whose peak F_pk and impulse J over the contact t_c
 * have peak_ratio = F_pk t_c / J (pi/2 for the half sine, k = 1; larger is peakier), or NAN
 * when no k in (0, 200] gives it (peak_ratio <= 1, or above 1/mean(sin^200)). */
double synth_grf_shape_exponent(double peak_ratio);

/* The template force of a hop with a peak target: the sin^k stance force carrying impulse (BW
 * s; level T for a periodic hop) whose peak (BW) and duration above thr (BW: the contact
 * threshold TRACK_STANCE_N / BW) are closest to peak and contact (s), the largest relative error
 * of the two least (a grid search over peaks within +-15 % and supports from contact to
 * min(1.4 contact, 0.85 period)): a sin^k force cannot in general meet both, its flanks lie
 * below the threshold. *k its exponent, *support its length (SynthHop.contact), *peak_out its
 * peak (may be NULL). Returns 0, or -1 when no sin^k force fits (bad arguments). */
int synth_grf_template(double peak, double impulse, double contact, double period, double thr, double *k, double *support,
                       double *peak_out);

/* 1 when m is a 3-D model with both legs (coordinates hip_flexion_l, knee_angle_l,
 * hip_adduction_r, subtalar_angle_r, pelvis_list): the 3-D participant of docs/SYNTH.md. */
int synth_model_is_3d(const OsimModel *m);

/* Defaults: 1 g, 2 Hz, 0.30 s, 79.9 kg, tilt 0, crouch 15 deg, 10 deg / 5 deg, first touchdown
 * 0.2 s, 2 cycles + 0.4 s, dt 0.005 s. */
void synth_hop_defaults(SynthHop *h);

/* The template of one trial as two tables: kin (time + every model coordinate, rad / m) and
 * grf (ground_force_vx/vy/vz N, ground_force_px/py/pz m, ground_torque_x/y/z N m,
 * bwss_force_vy N). The model needs a marker named contact_sphere1_r (heel). Returns 0, or a
 * negative HL_ERR_* code with err (HL_ERR_NUMERIC: no flat-foot pose for the template). */
int synth_template(const OsimModel *m, const SynthHop *h, DataTable **kin, DataTable **grf,
                   HlError *err);

enum { SYNTH_MAX_COORDS = 64 };

/* the sagittal stage of a lifted 3-D solve */
typedef struct {
  int iters;
  double cpu_s;
} SynthStage;

typedef struct {
  int N;               /* mesh intervals over the whole record (0: one per 10 ms) */
  double s_rot;        /* template tracking scale, rotations, rad (loose: 10 deg) */
  double s_tr;         /* translations, m (0.02) */
  double s_grf_v;      /* vertical GRF scale, N (50) */
  int n_samples;       /* surrogate poses (2000) */
  double tol;          /* IPOPT tolerance (1e-4) */
  int max_iter;        /* (1000) */
  double max_wall_s;   /* per solve (0: none) */
  int contact;         /* 1: the model's contact spheres (fixed K, c, centres) give the GRF;
                          0: GRF controls at the template's centre of pressure (1) */
  double acc_weight;   /* TrackSpec.acc_weight: weight of the accelerations term (1) */
  double flight_clearance; /* contact spheres, periodic: TrackSpec.stance.flight_clearance, m (0.005) */
  int flight_margin;       /* TrackSpec.stance.flight_margin, intervals (1) */
  int periodic;        /* 1: one periodic cycle [0, 1/freq] from mid-flight (the hop's td0 and
                          duration are replaced: first touchdown at (1/freq - contact) / 2);
                          0: the template's own record, no periodicity (1) */
  double specific_tension; /* Pa: the subject's muscle_strength = by_volume(...), F_M0 from
                              Handsfield volumes (track_spec_strength_by_volume); NaN = the
                              model's own F_M0 (NaN) */
  double height;       /* m, the subject's, for by_volume (NaN) */
  int lift;            /* 3-D model (synth_model_is_3d): 1 the sagittal stage, then the lifted
                          one (pelvis list, rotation, tz, hip adduction and rotation, subtalar
                          free too) on its solution; 0 the sagittal stage only (1) */
  SynthStage *first_stage; /* 3-D, lifted: receives the sagittal stage's iterations and CPU
                          seconds (may be NULL) */
} SynthSolveOptions;
/* s_grf_v = 0 drops the GRF template term (the predictive hop); the horizontal scale is then
 * dropped too. */

/* A periodic cycle solved from mid-flight: its first touchdown in the cycle and the hop height
 * of a ballistic flight of T - contact at g_eff, g_eff (T - contact)^2 / 8. */
double synth_cycle_touchdown(const SynthHop *h);
double synth_hop_height(const SynthHop *h, double contact);

/* The written record of a periodic solve: the cycle tiled so that the record's first touchdown
 * is at `before`, followed by `cycles` complete cycles and `after` seconds. */
typedef struct {
  double before;       /* s (0.2) */
  int cycles;          /* complete cycles after the first touchdown (2) */
  double after;        /* s (0.2) */
} SynthRecord;
void synth_record_defaults(SynthRecord *r);
void synth_solve_defaults(SynthSolveOptions *o);

/* Measurement noise added to the written lab files (Gaussian, seeded, independent samples). */
typedef struct {
  unsigned long seed;
  double angle;        /* rad (0.5 deg) */
  double translation;  /* m (1 mm) */
  double force;        /* N, each GRF component (5 N) and the support force */
  double cop;          /* m, centre of pressure (2 mm) */
  double moment;       /* N m, added to the solution's generalized forces when lab_id = 0 (0) */
  double dt;           /* output sample step, s (0.01) */
  int lab_id;          /* 1: <name>_id.sto is a lab's inverse dynamics of the written (noisy) IK and
                          GRF files through the paper's pipeline (6 Hz Butterworth, the support
                          force at the pelvis mass centre; track_reference_id); 0: the solution's
                          own generalized forces plus `moment` noise (1) */
  double marker;       /* m, each coordinate of each marker of <name>.trc (1 mm) */
} SynthNoise;
void synth_noise_defaults(SynthNoise *n);

/* Template -> tracking problem -> solution. The template files are written to
 * dir/template/<name>.mot and <name>_grf.mot (the solve reads them through the data module).
 * res receives the track solution (track_result_free it), muscle[] (size model->nmuscles) the
 * model index of each of its res->nmuscles muscles. Returns track_solve's code (0 ok,
 * TRACK_NOT_CONVERGED, < 0 an HL_ERR_* code with err). */
int synth_solve(const OsimModel *m, const SynthHop *h, const SynthSolveOptions *o,
                const char *dir, const char *name, TrackResult *res, int *muscle, HlError *err);

/* Writes dir/<name>.mot (IK, degrees), <name>_grf.mot (GRF + bwss_force_vy; a 3-D model: both
 * plates, 1_ground_* the other foot's, and the free moment ground_torque_y), <name>_bwss.sto
 * (support force), <name>_id.sto (noise->lab_id: a lab's inverse dynamics of the files just
 * written; else the solution's generalized forces) with noise, sampled every noise->dt (cubic
 * Hermite in q, linear in forces), and <name>_truth.sto (mesh points, no noise: q, activations,
 * tendon forces, JRF per joint in ground, GRF, the solution's generalized forces). rec NULL: over the
 * solution's span; else r is one periodic cycle of a periodic solve (synth_solve with
 * periodic = 1, h as given to it) tiled over rec's record (truth at the tiled mesh points),
 * noise drawn after tiling. A model with markers other than the contact spheres also gets
 * <name>.trc (those markers at the noise-free kinematics plus noise->marker). A 3-D model's
 * files print 9 significant digits. Returns 0 or a negative HL_ERR_* code with err. */
int synth_write(const OsimModel *m, const SynthHop *h, const TrackResult *r, const int *muscle,
                const SynthNoise *noise, const SynthRecord *rec, const char *dir, const char *name,
                HlError *err);

#endif
