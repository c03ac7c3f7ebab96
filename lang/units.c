/* units.c: the unit table and dimension arithmetic (SI base dimensions). */
#include <stdio.h>
#include <string.h>

#include "lang_impl.h"

const UnitDef lang_units[] = {
#define UNIT_ENTRY(id, name, factor, m, kg, s, A, K, mol, cd, flags) \
  {name, factor, {{m, kg, s, A, K, mol, cd}}, flags},
    LANG_UNITS(UNIT_ENTRY)
#undef UNIT_ENTRY
};
const size_t lang_nunits = sizeof lang_units / sizeof lang_units[0];

int unit_lookup(const char *s, size_t len) {
  for (size_t i = 0; i < lang_nunits; i++)
    if (strlen(lang_units[i].name) == len && !memcmp(lang_units[i].name, s, len)) return (int)i;
  return -1;
}

bool dim_eq(HlDim a, HlDim b) { return !memcmp(a.e, b.e, sizeof a.e); }

bool dim_zero(HlDim a) {
  for (int i = 0; i < HL_NDIM; i++)
    if (a.e[i]) return false;
  return true;
}

static int8_t clamp8(int v, bool *of) {
  if (v > 120 || v < -120) {
    *of = true;
    return 0;
  }
  return (int8_t)v;
}

HlDim dim_add(HlDim a, HlDim b, bool *of) {
  HlDim r;
  for (int i = 0; i < HL_NDIM; i++) r.e[i] = clamp8(a.e[i] + b.e[i], of);
  return r;
}

HlDim dim_sub(HlDim a, HlDim b, bool *of) {
  HlDim r;
  for (int i = 0; i < HL_NDIM; i++) r.e[i] = clamp8(a.e[i] - b.e[i], of);
  return r;
}

HlDim dim_scale(HlDim a, int k, bool *of) {
  HlDim r;
  for (int i = 0; i < HL_NDIM; i++) r.e[i] = clamp8(a.e[i] * k, of);
  return r;
}

HlDim dim_make(int m, int kg, int s) {
  HlDim d = {{0}};
  d.e[HL_DIM_M] = (int8_t)m;
  d.e[HL_DIM_KG] = (int8_t)kg;
  d.e[HL_DIM_S] = (int8_t)s;
  return d;
}

/* Named dimensions, for messages and for printing SI values. ORDER: most specific first. */
static const struct {
  const char *what, *unit;
  int8_t e[HL_NDIM];
} named[] = {
    {"length", "m", {1}},
    {"mass", "kg", {0, 1}},
    {"time", "s", {0, 0, 1}},
    {"current", "A", {0, 0, 0, 1}},
    {"temperature", "K", {0, 0, 0, 0, 1}},
    {"amount", "mol", {0, 0, 0, 0, 0, 1}},
    {"luminous intensity", "cd", {0, 0, 0, 0, 0, 0, 1}},
    {"force", "N", {1, 1, -2}},
    {"pressure", "Pa", {-1, 1, -2}},
    {"moment", "N*m", {2, 1, -2}},
    {"power", "W", {2, 1, -3}},
    {"frequency", "s^-1", {0, 0, -1}},
    {"velocity", "m/s", {1, 0, -1}},
    {"acceleration", "m/s^2", {1, 0, -2}},
    {"area", "m^2", {2}},
    {"volume", "m^3", {3}},
    {"impulse", "N*s", {1, 1, -1}},
    {"force per mass", "N/kg", {1, 0, -2}},
    {"moment per mass", "N*m/kg", {2, 0, -2}},
};

static void append(char *buf, size_t n, size_t *k, const char *s) {
  size_t l = strlen(s);
  if (*k + l + 1 > n) l = n - *k - 1;
  memcpy(buf + *k, s, l);
  *k += l;
  buf[*k] = '\0';
}

const char *dim_si_text(HlDim d, char *buf, size_t n) {
  buf[0] = '\0';
  if (dim_zero(d)) return buf;
  for (size_t i = 0; i < sizeof named / sizeof named[0]; i++)
    if (!memcmp(named[i].e, d.e, HL_NDIM) && strcmp(named[i].what, "force per mass") &&
        strcmp(named[i].what, "moment per mass")) {
      snprintf(buf, n, "%s", named[i].unit);
      return buf;
    }
  static const char *const base[HL_NDIM] = {"kg", "m", "s", "A", "K", "mol", "cd"};
  static const int order[HL_NDIM] = {HL_DIM_KG, HL_DIM_M, HL_DIM_S, HL_DIM_A, HL_DIM_K, HL_DIM_MOL, HL_DIM_CD};
  size_t k = 0;
  char tmp[32];
  bool any = false;
  for (int pass = 0; pass < 2; pass++) {
    bool first_den = true;
    for (int j = 0; j < HL_NDIM; j++) {
      int i = order[j];
      int e = d.e[i];
      if ((pass == 0 && e <= 0) || (pass == 1 && e >= 0)) continue;
      if (pass == 1 && !any) { /* only negative powers: s^-1, m^-2 */
        if (!first_den) append(buf, n, &k, "*");
        first_den = false;
        append(buf, n, &k, base[j]);
        snprintf(tmp, sizeof tmp, "^%d", e);
        append(buf, n, &k, tmp);
        continue;
      }
      if (pass == 1) {
        append(buf, n, &k, "/");
        first_den = false;
        e = -e;
      } else if (any) {
        append(buf, n, &k, "*");
      }
      any = true;
      append(buf, n, &k, base[j]);
      if (e != 1) {
        snprintf(tmp, sizeof tmp, "^%d", e);
        append(buf, n, &k, tmp);
      }
    }
  }
  return buf;
}

const char *dim_describe(HlDim d, char *buf, size_t n) {
  if (dim_zero(d)) {
    snprintf(buf, n, "a plain number");
    return buf;
  }
  for (size_t i = 0; i < sizeof named / sizeof named[0]; i++)
    if (!memcmp(named[i].e, d.e, HL_NDIM)) {
      const char *w = named[i].what;
      bool vowel = w[0] == 'a' || w[0] == 'e' || w[0] == 'i' || w[0] == 'o' || w[0] == 'u';
      snprintf(buf, n, "%s %s (%s)", vowel ? "an" : "a", w, named[i].unit);
      return buf;
    }
  char t[96];
  snprintf(buf, n, "a quantity in %s", dim_si_text(d, t, sizeof t));
  return buf;
}
