/* units_table.h: every unit name the study language knows — the one list.
 *
 * X(ident, "name", factor, m, kg, s, A, K, mol, cd, flags)
 *   factor: SI value of one unit (1 km = 1000 m); the exponents give its dimension in the SI
 *   base dimensions (metre, kilogram, second, ampere, kelvin, mole, candela).
 *   flags: UNIT_ANGLE for angles (dimensionless, but a number remembers it was written in the
 *   unit for printing), 0 otherwise.
 * Compound units are written by combining these with * / and integer powers: N/cm^2, N*m/kg,
 * m/s^2, km/h. Sources: SI Brochure 9th ed. (2019); g0 = 9.80665 m/s^2 exactly (CGPM 1901).
 * Editor grammars (docs/editors/) are generated from this file. */
#ifndef LANG_UNITS_TABLE_H
#define LANG_UNITS_TABLE_H

#define UNIT_ANGLE 1

/* X(ident, name, factor, m, kg, s, A, K, mol, cd, flags) */
#define LANG_UNITS(X)                                                  \
  /* length */                                                         \
  X(m,       "m",   1.0,          1, 0, 0, 0, 0, 0, 0, 0)              \
  X(km,      "km",  1000.0,       1, 0, 0, 0, 0, 0, 0, 0)              \
  X(cm,      "cm",  0.01,         1, 0, 0, 0, 0, 0, 0, 0)              \
  X(mm,      "mm",  0.001,        1, 0, 0, 0, 0, 0, 0, 0)              \
  X(um,      "um",  1e-6,         1, 0, 0, 0, 0, 0, 0, 0)              \
  /* mass */                                                           \
  X(kg,      "kg",  1.0,          0, 1, 0, 0, 0, 0, 0, 0)              \
  X(g,       "g",   0.001,        0, 1, 0, 0, 0, 0, 0, 0)              \
  X(mg,      "mg",  1e-6,         0, 1, 0, 0, 0, 0, 0, 0)              \
  /* time */                                                           \
  X(s,       "s",   1.0,          0, 0, 1, 0, 0, 0, 0, 0)              \
  X(ms,      "ms",  0.001,        0, 0, 1, 0, 0, 0, 0, 0)              \
  X(min,     "min", 60.0,         0, 0, 1, 0, 0, 0, 0, 0)              \
  X(h,       "h",   3600.0,       0, 0, 1, 0, 0, 0, 0, 0)              \
  X(day,     "day", 86400.0,      0, 0, 1, 0, 0, 0, 0, 0)              \
  X(week,    "week", 604800.0,    0, 0, 1, 0, 0, 0, 0, 0)              \
  X(Hz,      "Hz",  1.0,          0, 0, -1, 0, 0, 0, 0, 0)             \
  /* other SI base units */                                            \
  X(A,       "A",   1.0,          0, 0, 0, 1, 0, 0, 0, 0)              \
  X(K,       "K",   1.0,          0, 0, 0, 0, 1, 0, 0, 0)              \
  X(mol,     "mol", 1.0,          0, 0, 0, 0, 0, 1, 0, 0)              \
  X(cd,      "cd",  1.0,          0, 0, 0, 0, 0, 0, 1, 0)              \
  /* force, pressure/stress, energy, power */                          \
  X(N,       "N",   1.0,          1, 1, -2, 0, 0, 0, 0, 0)             \
  X(kN,      "kN",  1000.0,       1, 1, -2, 0, 0, 0, 0, 0)             \
  X(Pa,      "Pa",  1.0,          -1, 1, -2, 0, 0, 0, 0, 0)            \
  X(kPa,     "kPa", 1000.0,       -1, 1, -2, 0, 0, 0, 0, 0)            \
  X(MPa,     "MPa", 1e6,          -1, 1, -2, 0, 0, 0, 0, 0)            \
  X(J,       "J",   1.0,          2, 1, -2, 0, 0, 0, 0, 0)             \
  X(kJ,      "kJ",  1000.0,       2, 1, -2, 0, 0, 0, 0, 0)             \
  X(W,       "W",   1.0,          2, 1, -3, 0, 0, 0, 0, 0)             \
  /* acceleration: multiples of standard gravity */                    \
  X(g0,      "g0",  9.80665,      1, 0, -2, 0, 0, 0, 0, 0)             \
  /* dimensionless: angles and ratios */                               \
  X(rad,     "rad", 1.0,          0, 0, 0, 0, 0, 0, 0, UNIT_ANGLE)     \
  X(deg,     "deg", 0.017453292519943295, 0, 0, 0, 0, 0, 0, 0, UNIT_ANGLE) \
  X(percent, "%",   0.01,         0, 0, 0, 0, 0, 0, 0, 0)

#endif
