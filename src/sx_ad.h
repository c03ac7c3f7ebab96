/* sx_ad.h: the symbolic AD sweeps shared by sx_ad.c and sx_deriv.c (module-private). */
#ifndef HYPOLOAD_SX_AD_H
#define HYPOLOAD_SX_AD_H

#include "sx_impl.h"

/* Sweep context over the nodes reachable from some roots. Partial derivatives are cached per
 * node so repeated sweeps (one per colour) build each partial once. t[] holds the tangents
 * (forward) or adjoints (reverse) of the last sweep, SX_NONE meaning structurally zero, for
 * node ids below n (nodes made by the sweeps themselves are not part of it). */
typedef struct {
  SxGraph *g;
  uint32_t n;       /* graph size when created */
  uint32_t *order;  /* topological order, size norder */
  long norder;
  uint32_t *pa, *pb; /* cached partials, size n */
  uint32_t *t;       /* size n */
} SxAd;

SxAd *sx_ad_new(SxGraph *g, uint32_t nroots, const uint32_t *roots);
SxAd *sx_ad_free(SxAd *ad);
/* tangents: t[seed_node[k]] = seed_t[k] */
int sx_ad_forward(SxAd *ad, uint32_t nseed, const uint32_t *seed_node, const uint32_t *seed_t);
/* adjoints: t[seed_node[k]] += seed_bar[k] */
int sx_ad_reverse(SxAd *ad, uint32_t nseed, const uint32_t *seed_node, const uint32_t *seed_bar);

#endif
