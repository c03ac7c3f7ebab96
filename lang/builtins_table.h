/* builtins_table.h: the predefined functions and names of the study language — the one list.
 *
 * X(ident, "name", where) with where BI_ANY (everywhere) or BI_PROBLEM (model quantities and
 * sets, bound only inside `problem` blocks, where they build symbolic expressions). The
 * evaluator implements `bi_<ident>`; editor grammars may highlight these names. */
#ifndef LANG_BUILTINS_TABLE_H
#define LANG_BUILTINS_TABLE_H

#define LANG_BUILTINS(X)                            \
  /* general */                                     \
  X(len, "len", BI_ANY)                             \
  X(map, "map", BI_ANY)                             \
  X(filter, "filter", BI_ANY)                       \
  X(range, "range", BI_ANY)                         \
  X(str, "str", BI_ANY)                             \
  X(min, "min", BI_ANY)                             \
  X(max, "max", BI_ANY)                             \
  X(abs, "abs", BI_ANY)                             \
  X(sqrt, "sqrt", BI_ANY)                           \
  X(exp, "exp", BI_ANY)                             \
  X(log, "log", BI_ANY)                             \
  X(sin, "sin", BI_ANY)                             \
  X(cos, "cos", BI_ANY)                             \
  X(round, "round", BI_ANY)                         \
  X(floor, "floor", BI_ANY)                         \
  X(sum, "sum", BI_ANY)                             \
  X(join, "join", BI_ANY)                           \
  X(keys, "keys", BI_ANY)                           \
  X(has, "has", BI_ANY)                             \
  X(concat, "concat", BI_ANY)                       \
  X(file_exists, "file_exists", BI_ANY)             \
  X(basename, "basename", BI_ANY)                   \
  X(dirname, "dirname", BI_ANY)                     \
  X(path_join, "path_join", BI_ANY)                 \
  X(assert, "assert", BI_ANY)                       \
  /* declaration helpers: typed records for the plan */ \
  X(osim, "osim", BI_ANY)                           \
  X(bundled, "bundled", BI_ANY)                     \
  X(vertical_force, "vertical_force", BI_ANY)       \
  X(motion_files, "motion_files", BI_ANY)           \
  X(motion_capture, "motion_capture", BI_ANY)       \
  X(touchdown_to_touchdown, "touchdown_to_touchdown", BI_ANY) \
  X(by_volume, "by_volume", BI_ANY)                 \
  X(scaled, "scaled", BI_ANY)                       \
  X(measure, "measure", BI_ANY)                     \
  /* model quantities (problem blocks) */           \
  X(q, "q", BI_PROBLEM)                             \
  X(qdot, "qdot", BI_PROBLEM)                       \
  X(qddot, "qddot", BI_PROBLEM)                     \
  X(q_ref, "q_ref", BI_PROBLEM)                     \
  X(qdot_ref, "qdot_ref", BI_PROBLEM)               \
  X(activation, "activation", BI_PROBLEM)           \
  X(activation_dot, "activation_dot", BI_PROBLEM)   \
  X(tendon_force, "tendon_force", BI_PROBLEM)       \
  X(tendon_force_norm, "tendon_force_norm", BI_PROBLEM) \
  X(tendon_force_norm_dot, "tendon_force_norm_dot", BI_PROBLEM) \
  X(grf, "grf", BI_PROBLEM)                         \
  X(grf_ref, "grf_ref", BI_PROBLEM)                 \
  X(moment, "moment", BI_PROBLEM)                   \
  X(moment_ref, "moment_ref", BI_PROBLEM)           \
  X(reserve, "reserve", BI_PROBLEM)                 \
  X(volume_fraction, "volume_fraction", BI_PROBLEM) \
  X(integral, "integral", BI_PROBLEM)               \
  X(bound_scale, "bound_scale", BI_PROBLEM)         \
  /* symbolic sets for sum(x in SET: ...) (problem blocks) */ \
  X(muscles, "muscles", BI_PROBLEM)                 \
  X(coordinates, "coordinates", BI_PROBLEM)         \
  X(rotations, "rotations", BI_PROBLEM)             \
  X(translations, "translations", BI_PROBLEM)       \
  X(non_pelvis_coordinates, "non_pelvis_coordinates", BI_PROBLEM) \
  X(grf_components, "grf_components", BI_PROBLEM)   \
  X(reserves, "reserves", BI_PROBLEM)

#endif
