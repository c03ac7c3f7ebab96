/* synth_model.h: a model with some coordinates held at fixed values (welded), for the 3-D
 * synthetic participant's solve (docs/SYNTH.md "The 3-D participant").
 *
 * synth_model_freeze() derives from a model m a model whose coordinate list holds only the
 * coordinates marked free; every other coordinate is held at its value in q (rad or m): each
 * transform axis it drives becomes a constant axis of value fn(q), a conditional path point it
 * controls is kept or dropped as its range says at q (dropped: never active), a moving path
 * point it drives is fixed where it is at q, and its coordinate actuators are dropped. Bodies,
 * joints, markers and muscles keep their indices (a muscle that now spans no free coordinate is
 * left for the solve to skip). The derived model borrows m's names, functions and arrays it does
 * not change: m must outlive it. Nothing is printed. */
#ifndef HYPOLOAD_SYNTH_MODEL_H
#define HYPOLOAD_SYNTH_MODEL_H

#include "hypoload/arena.h"
#include "hypoload/error.h"
#include "hypoload/osim.h"

typedef struct {
  OsimModel model;      /* the derived model (its own arena is unused: free with synth_frozen_free) */
  const OsimModel *full;
  int *full_of;         /* model.ncoords: index in full of each free coordinate */
  int *reduced_of;      /* full->ncoords: index in model of each coordinate, -1 when held */
  double *q_held;       /* full->ncoords: the values held (a free coordinate's entry is unused) */
  Arena a;
} SynthFrozen;

/* free: size m->ncoords, nonzero = the coordinate stays free; q: size m->ncoords. Returns 0, or
 * a negative HL_ERR_* code with err (no free coordinate, a coupler between a free and a held
 * coordinate, out of memory). On failure f is left empty (synth_frozen_free is still safe). */
int synth_model_freeze(const OsimModel *m, const unsigned char *free, const double *q, SynthFrozen *f, HlError *err);
void synth_frozen_free(SynthFrozen *f);

#endif
