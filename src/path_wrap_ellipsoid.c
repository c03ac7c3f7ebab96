/* path_wrap_ellipsoid.c: a straight path segment wrapped over an ellipsoid, decided the way
 * OpenSim's WrapEllipsoid decides it (van der Helm's planar method as kept in SIMM/OpenSim):
 * only a segment that cuts the ellipsoid wraps; a point c1 on the surface chosen from the cut
 * ("Frans" axis technique, "fan" technique or their blend, flipped to the quadrant's side)
 * fixes the plane through both ends and c1; the path then follows the ellipse in which that
 * plane cuts the ellipsoid, between the tangent points from the two ends.
 *
 * Our own computation of that path: the plane section is reduced to a unit circle by an
 * affine map, so the tangent points are closed-form, and the arc length is a Gauss-Legendre
 * integral (OpenSim iterates for the tangent points and sums ~1 mm chords; the difference is
 * of order 1e-6 m, and ours is smooth in the pose). */
#include "hypoload/path.h"

#include <math.h>
#include <string.h>

#define MU_BLEND_MIN 0.7073   /* below: the fan technique alone */
#define MU_BLEND_MAX 0.9      /* above: the axis technique alone */
#define NUM_FAN_SAMPLES 300
#define SV_BOUNDARY_BLEND 0.3
#define NEAR_ZERO 2e-13       /* a coordinate this close to 0 lies on the coordinate plane */

static double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static void cross3(const double *a, const double *b, double *c) {
  double t[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  memcpy(c, t, sizeof t);
}
static void unit3(const double *v, double *u) { /* zero stays zero */
  double n = sqrt(dot3(v, v));
  for (int i = 0; i < 3; i++) u[i] = n > 0 ? v[i] / n : 0.0;
}

/* Closest point x on the ellipsoid (or ellipse, n = 2) sum (x_i/a_i)^2 = 1 to the point u, for
 * u with every |u_i| > 0: x_i = a_i^2 u_i / (t + a_i^2) with t the largest root of
 * g(t) = sum (a_i u_i / (t + a_i^2))^2 - 1, which decreases from +inf to -1 on
 * (-min a_i^2, inf). Safeguarded Newton inside a bracket. */
static void closest_general(int n, const double *a, const double *u, double *x) {
  double amin2 = INFINITY, S = 0;
  for (int i = 0; i < n; i++) {
    if (a[i] * a[i] < amin2) amin2 = a[i] * a[i];
    S += a[i] * a[i] * u[i] * u[i];
  }
  double lo = -amin2, hi = sqrt(S) - amin2; /* g(hi) <= 0 */
  double t = hi;
  for (int it = 0; it < 200; it++) {
    double g = -1, dg = 0;
    for (int i = 0; i < n; i++) {
      double d = t + a[i] * a[i], r = a[i] * u[i] / d;
      g += r * r;
      dg -= 2 * r * r / d;
    }
    if (g > 0) lo = t;
    else hi = t;
    if (fabs(g) < 1e-15 || hi - lo <= 1e-16 * (fabs(lo) + fabs(hi))) break;
    double tn = dg < 0 ? t - g / dg : 0.5 * (lo + hi);
    t = tn > lo && tn < hi ? tn : 0.5 * (lo + hi);
  }
  for (int i = 0; i < n; i++) x[i] = a[i] * a[i] * u[i] / (t + a[i] * a[i]);
}

/* Closest point on the ellipse (x/a)^2 + (y/b)^2 = 1 to (u, v), with the special cases of a
 * point on an axis (where the general root is degenerate). */
static void closest_ellipse(double a, double b, double u, double v, double *x, double *y) {
  int u0 = fabs(u) <= NEAR_ZERO, v0 = fabs(v) <= NEAR_ZERO;
  if (u0 && v0) {
    if (a < b) *x = u < 0 ? -a : a, *y = v;
    else *x = u, *y = v < 0 ? -b : b;
    return;
  }
  if (u0) {
    if (a >= b || fabs(v) >= b - a * a / b) {
      *x = u, *y = v >= 0 ? b : -b;
    } else { /* inside, near the centre of a long ellipse: off the axis */
      *y = b * b * v / (b * b - a * a);
      double r = *y / b;
      *x = a * sqrt(fabs(1 - r * r));
    }
    return;
  }
  if (v0) {
    if (b >= a || fabs(u) >= a - b * b / a) {
      *x = u >= 0 ? a : -a, *y = v;
    } else {
      *x = a * a * u / (a * a - b * b);
      double r = *x / a;
      *y = b * sqrt(fabs(1 - r * r));
    }
    return;
  }
  double ab[2] = {a, b}, uv[2] = {u, v}, xy[2];
  closest_general(2, ab, uv, xy);
  *x = xy[0], *y = xy[1];
}

/* Closest point to p on the ellipsoid; plane_axis >= 0 keeps coordinate plane_axis of p and
 * solves in that cross-section; -1 picks such a plane only when p lies on one (the one with
 * the narrowest cross-section). */
static void closest_point(const double *a, const double *p, int plane_axis, double *x) {
  if (plane_axis < 0) {
    double best = INFINITY;
    for (int i = 0; i < 3; i++)
      if (fabs(p[i]) <= NEAR_ZERO) {
        double s = a[(i + 1) % 3] + a[(i + 2) % 3];
        if (s < best) best = s, plane_axis = i;
      }
  }
  if (plane_axis >= 0) {
    int j = (plane_axis + 1) % 3, k = (plane_axis + 2) % 3;
    x[plane_axis] = p[plane_axis];
    closest_ellipse(a[j], a[k], p[j], p[k], &x[j], &x[k]);
    return;
  }
  closest_general(3, a, p, x);
}

/* The ellipse in which the plane {x : n.x = h} cuts the ellipsoid, as an affine image of the
 * unit circle: x = o + E (c + Q diag(A, B) xi) with E the in-plane basis (3 x 2). */
typedef struct {
  double o[3], e1[3], e2[3]; /* plane origin and orthonormal basis */
  double c[2];               /* centre of the section, plane coordinates */
  double q1[2], q2[2];       /* principal directions (plane coordinates) */
  double A, B;               /* semi-axes along q1, q2 */
} Section;

static int section_make(const double *a, const double *n, double h, Section *s) {
  for (int i = 0; i < 3; i++) s->o[i] = h * n[i];
  double helper[3] = {0, 0, 0};
  int im = fabs(n[0]) < fabs(n[1]) ? (fabs(n[0]) < fabs(n[2]) ? 0 : 2) : (fabs(n[1]) < fabs(n[2]) ? 1 : 2);
  helper[im] = 1;
  double k = dot3(helper, n);
  for (int i = 0; i < 3; i++) helper[i] -= k * n[i];
  unit3(helper, s->e1);
  cross3(n, s->e1, s->e2);
  /* q(w) = w'Mw + 2 b'w + c0 on plane coordinates w */
  double M[3] = {0, 0, 0}, b[2] = {0, 0}, c0 = -1; /* M00, M01, M11 */
  for (int i = 0; i < 3; i++) {
    double ia = 1.0 / (a[i] * a[i]);
    M[0] += s->e1[i] * s->e1[i] * ia;
    M[1] += s->e1[i] * s->e2[i] * ia;
    M[2] += s->e2[i] * s->e2[i] * ia;
    b[0] += s->e1[i] * s->o[i] * ia;
    b[1] += s->e2[i] * s->o[i] * ia;
    c0 += s->o[i] * s->o[i] * ia;
  }
  double det = M[0] * M[2] - M[1] * M[1];
  if (!(det > 0)) return -1;
  s->c[0] = -(M[2] * b[0] - M[1] * b[1]) / det;
  s->c[1] = -(-M[1] * b[0] + M[0] * b[1]) / det;
  double K = -(b[0] * s->c[0] + b[1] * s->c[1]) - c0; /* b'M^-1 b - c0 */
  if (!(K > 0)) return -1;
  /* eigen-decomposition of the 2 x 2 symmetric M */
  double tr = M[0] + M[2], disc = sqrt(fmax(0.0, 0.25 * (M[0] - M[2]) * (M[0] - M[2]) + M[1] * M[1]));
  double l1 = 0.5 * tr - disc, l2 = 0.5 * tr + disc;
  if (!(l1 > 0)) return -1;
  double v[2];
  if (fabs(M[1]) > 1e-300) v[0] = l1 - M[2], v[1] = M[1];
  else if (M[0] <= M[2]) v[0] = 1, v[1] = 0;
  else v[0] = 0, v[1] = 1;
  double nv = hypot(v[0], v[1]);
  s->q1[0] = v[0] / nv, s->q1[1] = v[1] / nv;
  s->q2[0] = -s->q1[1], s->q2[1] = s->q1[0];
  s->A = sqrt(K / l1);
  s->B = sqrt(K / l2);
  return 0;
}

/* 3-D point (in the plane) to circle coordinates, and back */
static void to_circle(const Section *s, const double *x, double *xi) {
  double d[3] = {x[0] - s->o[0], x[1] - s->o[1], x[2] - s->o[2]};
  double w0 = dot3(d, s->e1) - s->c[0], w1 = dot3(d, s->e2) - s->c[1];
  xi[0] = (w0 * s->q1[0] + w1 * s->q1[1]) / s->A;
  xi[1] = (w0 * s->q2[0] + w1 * s->q2[1]) / s->B;
}
static void from_circle(const Section *s, double ang, double *x) {
  double z0 = s->A * cos(ang), z1 = s->B * sin(ang);
  double w0 = s->c[0] + z0 * s->q1[0] + z1 * s->q2[0], w1 = s->c[1] + z0 * s->q1[1] + z1 * s->q2[1];
  for (int i = 0; i < 3; i++) x[i] = s->o[i] + w0 * s->e1[i] + w1 * s->e2[i];
}
static double cross2(const double *a, const double *b) { return a[0] * b[1] - a[1] * b[0]; }

/* Length of the section's arc from angle e over signed sweep d: Gauss-Legendre, 16 panels of
 * 5 points on sqrt(A^2 sin^2 + B^2 cos^2). */
static double arc_length(const Section *s, double e, double d) {
  static const double xg[5] = {0.0, 0.5384693101056831, -0.5384693101056831, 0.9061798459386640,
                               -0.9061798459386640};
  static const double wg[5] = {0.5688888888888889, 0.4786286704993665, 0.4786286704993665,
                               0.2369268850561891, 0.2369268850561891};
  const int np = 16;
  double h = d / np, sum = 0;
  for (int p = 0; p < np; p++) {
    double mid = e + (p + 0.5) * h;
    for (int g = 0; g < 5; g++) {
      double t = mid + 0.5 * h * xg[g], st = sin(t), ct = cos(t);
      sum += wg[g] * sqrt(s->A * s->A * st * st + s->B * s->B * ct * ct);
    }
  }
  return fabs(0.5 * h * sum);
}

static int dsign(double x) { return x >= 0.0 ? 1 : -1; }

int path_wrap_ellipsoid(const PathEllipsoid *ell, const double p1in[3], const double p2in[3],
                        double r1[3], double r2[3], double *wrap_length) {
  *wrap_length = 0;
  /* OpenSim works in coordinates scaled so that the semi-axes are near 1 (the fan offset
   * below is one such unit), so do we */
  const double f = 3.0 / (ell->dim[0] + ell->dim[1] + ell->dim[2]);
  double p1[3], p2[3], a[3];
  for (int i = 0; i < 3; i++) p1[i] = p1in[i] * f, p2[i] = p2in[i] * f, a[i] = ell->dim[i] * f;
  double p1e = -1, p2e = -1;
  for (int i = 0; i < 3; i++) p1e += (p1[i] / a[i]) * (p1[i] / a[i]), p2e += (p2[i] / a[i]) * (p2[i] / a[i]);
  if (p1e < -0.0001 || p2e < -0.0001) return PATH_WRAP_INSIDE;
  double u1[3], u2[3];
  unit3(p1, u1);
  unit3(p2, u2);
  if (fabs(dot3(u1, u2) - 1.0) < 0.0001) return PATH_WRAP_NONE; /* ends in line with the centre */
  /* where the line p2 + l (p1 - p2) enters and leaves: both inside the segment, or no wrap */
  double p12[3], g1[3], g2[3];
  for (int i = 0; i < 3; i++) p12[i] = p1[i] - p2[i], g1[i] = p12[i] / a[i], g2[i] = p2[i] / a[i];
  double qa = dot3(g1, g1), qb = 2 * dot3(g1, g2), qc = dot3(g2, g2) - 1, disc = qb * qb - 4 * qa * qc;
  if (!(disc >= 0)) return PATH_WRAP_NONE;
  double l1 = (-qb + sqrt(disc)) / (2 * qa), l2 = (-qb - sqrt(disc)) / (2 * qa);
  if (!(l1 > 0 && l1 < 1) || !(l2 > 0 && l2 < 1)) return PATH_WRAP_NONE;
  double i1[3], i2[3], cut[3], mu[3];
  for (int i = 0; i < 3; i++) i1[i] = p2[i] + l1 * p12[i], i2[i] = p2[i] + l2 * p12[i], cut[i] = i2[i] - i1[i];
  unit3(p12, mu);
  int best = 0;
  for (int i = 0; i < 3; i++) {
    mu[i] = fabs(mu[i]);
    if (mu[i] > mu[best]) best = i;
  }
  /* the axis technique: where the cut crosses the coordinate plane normal to the axis most
   * parallel to it, and the closest surface point in that cross-section */
  double tb = cut[best] != 0 ? -i1[best] / cut[best] : 0.5;
  double sv_ax[3], c1_ax[3], c1[3], sv[3], mid[3];
  for (int i = 0; i < 3; i++) sv_ax[i] = i1[i] + tb * cut[i], mid[i] = i1[i] + 0.5 * cut[i];
  closest_point(a, sv_ax, best, c1_ax);
  double mub = mu[best], fan_weight = -INFINITY;
  memcpy(c1, c1_ax, sizeof c1);
  memcpy(sv, sv_ax, sizeof sv);
  if (ell->method == PATH_ELLIPSOID_MIDPOINT) {
    memcpy(sv, mid, sizeof sv);
    closest_point(a, mid, -1, c1);
  } else if (ell->method == PATH_ELLIPSOID_HYBRID) {
    if (mub > MU_BLEND_MIN) { /* fade the axis technique out when its point leaves the cut */
      double s = 1.0;
      if (tb < 0 || tb > 1) s = 0;
      else if (tb < SV_BOUNDARY_BLEND) s = tb / SV_BOUNDARY_BLEND;
      else if (tb > 1 - SV_BOUNDARY_BLEND) s = (1 - tb) / SV_BOUNDARY_BLEND;
      if (s < 1) mub = MU_BLEND_MIN + s * (mub - MU_BLEND_MIN);
    }
    if (mub < MU_BLEND_MAX) {
      /* the fan technique: mean direction from points along the cut to their closest
       * surface points, one unit from the middle of the cut */
      double vsum[3] = {0, 0, 0};
      for (int k = 1; k < NUM_FAN_SAMPLES - 1; k++) {
        double tt = (double)k / NUM_FAN_SAMPLES, x[3], c[3], v[3];
        for (int i = 0; i < 3; i++) x[i] = i1[i] + tt * cut[i];
        closest_point(a, x, -1, c);
        for (int i = 0; i < 3; i++) v[i] = c[i] - x[i];
        unit3(v, v);
        for (int i = 0; i < 3; i++) vsum[i] += v[i];
      }
      unit3(vsum, vsum);
      double tip[3], c_fan[3];
      for (int i = 0; i < 3; i++) tip[i] = mid[i] + vsum[i];
      closest_point(a, tip, -1, c_fan);
      if (mub <= MU_BLEND_MIN) {
        memcpy(c1, c_fan, sizeof c1);
        memcpy(sv, mid, sizeof sv);
        fan_weight = 1.0;
      } else {
        double tt = (mub - MU_BLEND_MIN) / (MU_BLEND_MAX - MU_BLEND_MIN), blend[3];
        for (int i = 0; i < 3; i++) {
          blend[i] = tt * c1_ax[i] + (1 - tt) * c_fan[i];
          sv[i] = tt * sv_ax[i] + (1 - tt) * mid[i];
        }
        closest_point(a, blend, -1, c1);
        fan_weight = 1 - tt;
      }
    }
  }
  (void)sv; /* kept for symmetry with OpenSim's result; the plane needs only c1 */
  /* a quadrant: c1 mirrored to the active side, pulled towards the dividing plane as much
   * as the fan technique weighed, and put back on the surface */
  if (ell->sign != 0 && dsign(c1[ell->axis]) != ell->sign) {
    int ax = ell->axis;
    c1[ax] = -c1[ax];
    if (fan_weight == -INFINITY) fan_weight = 1 - (mub - MU_BLEND_MIN) / (MU_BLEND_MAX - MU_BLEND_MIN);
    if (fan_weight > 1) fan_weight = 1;
    if (fan_weight > 0) {
      double tc[3];
      memcpy(tc, c1, sizeof tc);
      tc[ax] = c1[ax] * (1 - fan_weight);
      closest_point(a, tc, -1, c1);
    }
  }
  /* the wrapping plane through p1, p2 and c1, and its section of the ellipsoid */
  double p1c1[3], n[3];
  for (int i = 0; i < 3; i++) p1c1[i] = p1[i] - c1[i];
  cross3(p12, p1c1, n);
  unit3(n, n);
  if (dot3(n, n) == 0) return PATH_WRAP_NONE;
  Section s;
  if (section_make(a, n, dot3(n, c1), &s) != 0) return PATH_WRAP_NONE;
  double x1[2], x2[2], xc[2];
  to_circle(&s, p1, x1);
  to_circle(&s, p2, x2);
  to_circle(&s, c1, xc);
  double chord[2] = {x2[0] - x1[0], x2[1] - x1[1]}, cc[2] = {xc[0] - x1[0], xc[1] - x1[1]};
  double side = cross2(chord, cc); /* c1's side of the line p1 p2 */
  /* tangent points from each end on c1's side (an end on the surface is its own) */
  double ang[2];
  const double *xs[2] = {x1, x2};
  const double pe[2] = {p1e, p2e};
  for (int e = 0; e < 2; e++) {
    double d = hypot(xs[e][0], xs[e][1]), phi = atan2(xs[e][1], xs[e][0]);
    if (fabs(pe[e]) < 0.0001 || d <= 1) {
      ang[e] = phi;
      continue;
    }
    double w = acos(1 / d), best_ang = phi + w;
    double t[2] = {cos(phi - w) - x1[0], sin(phi - w) - x1[1]};
    if (cross2(chord, t) * side > 0) best_ang = phi - w;
    ang[e] = best_ang;
  }
  /* sweep: at the first tangent point, along the tangent away from p1 (the path turns the
   * same way all along); an end on the surface takes the arc through c1's side */
  double T1[2] = {cos(ang[0]), sin(ang[0])}, dir[2] = {-T1[1], T1[0]};
  double out[2] = {T1[0] - x1[0], T1[1] - x1[1]};
  int sense;
  if (hypot(out[0], out[1]) > 1e-9) sense = dir[0] * out[0] + dir[1] * out[1] > 0 ? 1 : -1;
  else {
    double dd = fmod(ang[1] - ang[0] + 4 * M_PI, 2 * M_PI), mida = ang[0] + 0.5 * dd;
    double mp[2] = {cos(mida) - x1[0], sin(mida) - x1[1]};
    sense = cross2(chord, mp) * side > 0 ? 1 : -1;
  }
  double sweep = fmod(sense * (ang[1] - ang[0]) + 4 * M_PI, 2 * M_PI);
  if (ell->sign == 0) {
    /* without a quadrant OpenSim takes the shorter turn as seen from the point where the
     * plane meets the coordinate axis most normal to it: keep that choice */
    int im = fabs(n[0]) >= fabs(n[1]) ? (fabs(n[0]) >= fabs(n[2]) ? 0 : 2) : (fabs(n[1]) >= fabs(n[2]) ? 1 : 2);
    double a0[3] = {0, 0, 0}, turn = 0, prev[3], cur[3];
    a0[im] = dot3(n, c1) / n[im];
    from_circle(&s, ang[0], prev);
    for (int k = 1; k <= 32; k++) {
      from_circle(&s, ang[0] + sense * sweep * k / 32.0, cur);
      double va[3], vb[3], cr[3];
      for (int i = 0; i < 3; i++) va[i] = prev[i] - a0[i], vb[i] = cur[i] - a0[i];
      cross3(va, vb, cr);
      turn += atan2(dot3(cr, n), dot3(va, vb));
      memcpy(prev, cur, sizeof prev);
    }
    if (fabs(turn) > M_PI + 1e-9) sense = -sense, sweep = 2 * M_PI - sweep;
  }
  double t1[3], t2[3];
  if (fabs(p1e) < 0.0001) memcpy(t1, p1, sizeof t1);
  else from_circle(&s, ang[0], t1);
  if (fabs(p2e) < 0.0001) memcpy(t2, p2, sizeof t2);
  else from_circle(&s, ang[1], t2);
  for (int i = 0; i < 3; i++) r1[i] = t1[i] / f, r2[i] = t2[i] / f;
  *wrap_length = arc_length(&s, ang[0], sense * sweep) / f;
  return PATH_WRAP_MANDATORY;
}
