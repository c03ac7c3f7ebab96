/* cli.h: the subcommands of the hypoload command line.
 *
 * Each subcommand is `int cli_<name>(int argc, char **argv)` with argv[0] the subcommand's
 * name; it returns the process exit code (CLI_OK, CLI_USER_ERROR, CLI_SOLVER_FAILURE,
 * CLI_INTERNAL_ERROR). Each subcommand lives in its own file app/cmd_<name>.c (check and plan
 * share cmd_check.c). */
#ifndef HYPOLOAD_CLI_H
#define HYPOLOAD_CLI_H

enum { CLI_OK = 0, CLI_USER_ERROR = 1, CLI_SOLVER_FAILURE = 2, CLI_INTERNAL_ERROR = 3 };

/* ORDER: the X-macro is the one list; main.c builds its table and help text from it. */
#define CLI_COMMANDS(X)                                                                  \
  X(check,   "STUDY",                "parse and evaluate a study; print its plan or errors") \
  X(plan,    "STUDY --json",         "print the evaluated plan as JSON")                 \
  X(run,     "STUDY [-j N] [--only KEY=VALUE]", "solve every job of a study")            \
  X(report,  "STUDY",                "regenerate tables, figures and prescriptions")    \
  X(table,   "FILE [--summary]",     "show what hypoload reads from a .mot/.sto/.trc/.csv") \
  X(adapt,   "--force FILE --column NAME [--study S]", "repetitions and sets for one force curve") \
  X(inspect, "MODEL.osim",           "show the bodies, joints, coordinates and muscles of a model") \
  X(id,      "MODEL.osim MOTION [--grf ...]", "inverse dynamics, like OpenSim's tool") \
  X(bodykin, "MODEL.osim --coordinates Q.sto [--speeds U.sto [--accelerations A.sto]] -o OUT.sto", "body mass-centre positions and orientations (BodyKinematics layout)") \
  X(paths,   "MODEL.osim --coordinates FILE -o OUT", "muscle-tendon lengths and moment arms (MuscleAnalysis layout)") \
  X(ik,      "MODEL.osim --markers X.trc [--setup S.xml] -o IK.mot", "inverse kinematics from markers, like OpenSim's tool") \
  X(so,      "MODEL.osim --coordinates IK.mot [--loads L.xml] -o SO.sto", "static optimisation, like OpenSim's tool") \
  X(synth,   "STUDY --out DIR",      "solve a predictive study and write its motions as lab data files")

#define CLI_DECLARE(name, args, help) int cli_##name(int argc, char **argv);
CLI_COMMANDS(CLI_DECLARE)
#undef CLI_DECLARE

#endif
