/* track_sens.c: the tracking problem with one model assumption changed, warm-started from a kept
 * solution (the sensitivity re-solves of docs/RESULTS.md "Sensitivity to the assumptions"). */
#include <math.h>
#include <string.h>

#include "hypoload/track.h"

int track_sens_spec(const TrackSpec *s, const TrackResult *r, TrackSensParam param, double change, TrackSens *out,
                    HlError *err) {
  memset(out, 0, sizeof *out);
  if (!isfinite(change) || change <= -1)
    return hl_error(err, HL_ERR_INPUT, "sensitivity: a relative change must be > -100 %%, got %g", change);
  if (!r->sol_x || r->sol_np < 0) return hl_error(err, HL_ERR_INPUT, "sensitivity: the result holds no solution");
  out->spec = *s; /* borrowed arrays, as the mesh check's copy */
  out->warm = *r; /* borrowed solution; only the parameter view may change */
  TrackSpec *sp = &out->spec;
  double f = 1 + change;
  switch (param) {
  case TRACK_SENS_F_MAX:
  case TRACK_SENS_K_TENDON: {
    if (s->muscles.n <= 0) return TRACK_SENS_NOT_APPLICABLE;
    out->mp = hl_calloc((size_t)s->muscles.n, sizeof *out->mp);
    if (!out->mp) return hl_error(err, HL_ERR_NOMEM, "sensitivity: out of memory");
    memcpy(out->mp, s->muscles.mp, (size_t)s->muscles.n * sizeof *out->mp);
    for (int j = 0; j < s->muscles.n; j++) {
      /* the effort weights (P_V, volumes) stay: the assumption is the force per volume */
      if (param == TRACK_SENS_F_MAX) out->mp[j].f_max *= f;
      else out->mp[j].k_tendon *= f;
    }
    sp->muscles.mp = out->mp;
    break;
  }
  case TRACK_SENS_K_CONTACT:
    if (s->grf_mode != TRACK_GRF_CONTACT || s->contact.nspheres <= 0) return TRACK_SENS_NOT_APPLICABLE;
    /* K (and c) held at the solved values, K changed: when they are free parameters of the
     * NLP their entries (the first two, track_contact.c) leave the warm start's parameters */
    sp->contact.k = r->contact_k * f;
    sp->contact.c = r->contact_c;
    sp->contact.free &= ~TRACK_FREE_KC;
    if (sp->contact.k < sp->contact.k_bounds[0]) sp->contact.k_bounds[0] = sp->contact.k;
    if (sp->contact.k > sp->contact.k_bounds[1]) sp->contact.k_bounds[1] = sp->contact.k;
    if (s->contact.free & TRACK_FREE_KC) {
      if (r->sol_np < 2) return hl_error(err, HL_ERR_INTERNAL, "sensitivity: the solution has no K, c parameters");
      out->warm.sol_p = r->sol_p + 2;
      out->warm.sol_np = r->sol_np - 2;
    }
    break;
  default:
    return hl_error(err, HL_ERR_INPUT, "sensitivity: unknown assumption %d", (int)param);
  }
  /* a warm solve takes Newton's steps from the nearby optimum (track_solve: the exact Hessian
   * whatever solver.lbfgs says; docs/PERFORMANCE.md "Sensitivity re-solves") */
  sp->solver.warm = &out->warm;
  return 0;
}

void track_sens_free(TrackSens *t) {
  if (!t) return;
  hl_free(t->mp);
  t->mp = NULL;
}
