/* path_wrap.c: a straight path segment wrapped over a cylinder, in the cylinder's frame, with
 * OpenSim's rules for when and on which side it wraps (WrapCylinder, quadrant and length). */
#include "hypoload/path.h"

#include <math.h>
#include <string.h>

static int dsign(double x) { return x >= 0.0 ? 1 : -1; }
static double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* Closest points of the lines p1 + t (p2 - p1) and a + s (b - a); returns t, writes both points.
 * Parallel lines give t = -1 (treated as "does not cross"). */
static double closest_lines(const double *p1, const double *p2, const double *a, const double *b,
                            double *near1, double *near2) {
  double u[3], v[3], w[3];
  for (int i = 0; i < 3; i++) u[i] = p2[i] - p1[i], v[i] = b[i] - a[i], w[i] = p1[i] - a[i];
  double uu = dot3(u, u), uv = dot3(u, v), vv = dot3(v, v), uw = dot3(u, w), vw = dot3(v, w);
  double den = uu * vv - uv * uv;
  if (!(den > 1e-300 * uu * vv) || uu == 0 || vv == 0) {
    memcpy(near1, p1, sizeof(double) * 3);
    memcpy(near2, a, sizeof(double) * 3);
    return -1.0;
  }
  double t = (uv * vw - vv * uw) / den, s = (uu * vw - uv * uw) / den;
  for (int i = 0; i < 3; i++) near1[i] = p1[i] + t * u[i], near2[i] = a[i] + s * v[i];
  return t;
}

/* The two points where lines from p touch the cylinder, in the plane z = p_z:
 * ra on the counter-clockwise side (seen from +z), rb on the clockwise side. */
static void tangent_candidates(const double *p, double r, double *ra, double *rb, double *dist) {
  double d = hypot(p[0], p[1]);
  double ux = p[0] / d, uy = p[1] / d;
  double along = r * r / d, across = sqrt(r * r - along * along);
  ra[0] = along * ux - across * uy, ra[1] = along * uy + across * ux, ra[2] = p[2];
  rb[0] = along * ux + across * uy, rb[1] = along * uy - across * ux, rb[2] = p[2];
  *dist = d;
}

static double radial_angle(const double *a, const double *b) {
  double c = (a[0] * b[0] + a[1] * b[1]) / (hypot(a[0], a[1]) * hypot(b[0], b[1]));
  return acos(c > 1 ? 1 : c < -1 ? -1 : c);
}

/* ---- OpenSim's approximate cylinder path (PATH_CYLINDER_OPENSIM) ------------------------
 * The tangent points found at the heights of the end points are slid along the cylinder to
 * the plane through both ends and an apex on the surface, then moved until each straight part
 * meets the spiral within 0.1 degree (at most 100 moves). Re-expressed from the description of
 * OpenSim's WrapCylinder; its lengths agree with OpenSim's to print precision, but the small
 * moves make the length only piecewise smooth in the pose (the geodesic is smooth). */
static void unit3(double *v) {
  double n = sqrt(dot3(v, v));
  if (n > 0)
    for (int i = 0; i < 3; i++) v[i] /= n;
}
static void cross3(const double *a, const double *b, double *c) {
  double t[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  memcpy(c, t, sizeof t);
}
/* foot of the perpendicular from p on the line a + s dir */
static void foot(const double *p, const double *a, const double *dir, double *out) {
  double w[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
  double s = dot3(w, dir) / dot3(dir, dir);
  for (int i = 0; i < 3; i++) out[i] = a[i] + s * dir[i];
}
/* intersection of the segment a-b with the plane n.x + d = 0; 0 when none */
static int segment_plane(const double *a, const double *b, const double *n, double d, double *out) {
  double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, den = dot3(n, u);
  if (fabs(den) < 1e-300) return 0;
  double t = -(dot3(n, a) + d) / den;
  if (t < 0 || t > 1) return 0;
  for (int i = 0; i < 3; i++) out[i] = a[i] + t * u[i];
  return 1;
}
static void axis_rotation(const double *k, double ang, double R[9]) {
  double c = cos(ang), s = sin(ang), v = 1 - c, x = k[0], y = k[1], z = k[2];
  double M[9] = {c + x * x * v, x * y * v - z * s, x * z * v + y * s,
                 y * x * v + z * s, c + y * y * v, y * z * v - x * s,
                 z * x * v - y * s, z * y * v + x * s, c + z * z * v};
  memcpy(R, M, sizeof M);
}
/* point at fraction t of the spiral that starts at foot r1a (radial frame rows m: ax, u, v) */
static void spiral_point(double R, const double *r1a, const double *axial, const double m[9],
                         const double *ax, double sense, double t, double theta, double *wp) {
  double Q[9], radial[3];
  axis_rotation(ax, sense * t * theta, Q);
  for (int j = 0; j < 3; j++) radial[j] = m[3] * Q[3 * j] + m[4] * Q[3 * j + 1] + m[5] * Q[3 * j + 2];
  for (int i = 0; i < 3; i++) wp[i] = r1a[i] + R * radial[i] + t * axial[i];
}
/* move tangent point r (straight part from p) until the straight part and the first spiral
 * step w make the same angle with the axis, within 0.1 degree; 1 if it moved */
static int retangent(const double *p, double *r, const double *w) {
  static const double dn[3] = {0, 0, 1};
  double pr[3] = {r[0] - p[0], r[1] - p[1], r[2] - p[2]}, rw[3] = {w[0] - r[0], w[1] - r[1], w[2] - r[2]};
  unit3(pr);
  unit3(rw);
  if (fabs(acos(dot3(pr, dn)) - acos(dot3(rw, dn))) <= 0.1 * M_PI / 180.0) return 0;
  double pa[3], wa[3], n1[3], n2[3];
  foot(p, r, dn, pa);
  foot(w, r, dn, wa);
  closest_lines(p, w, pa, wa, n1, n2);
  for (int i = 0; i < 3; i++) r[i] += 1.5 * (n2[i] - r[i]);
  return 1;
}

static int wrap_spiral(const PathCylinder *cyl, const double *p1, const double *p2,
                       const double *c1, const double *c2, double d1, double d2, int long_wrap,
                       int far_side, int status, double *r1, double *r2, double *wrap_length) {
  static const double dn[3] = {0, 0, 1}, p0[3] = {0, 0, -1};
  const double R = cyl->radius;
  double t1[3], t2[3];
  memcpy(t1, c1, sizeof t1);
  memcpy(t2, c2, sizeof t2);
  double p11[3] = {0, 0, p1[2]}, p22[3] = {0, 0, p2[2]}, mpt[3], axispt[3];
  double f = d1 / (d1 + d2);
  for (int i = 0; i < 3; i++) mpt[i] = p1[i] + f * (p2[i] - p1[i]);
  foot(mpt, p0, dn, axispt);
  /* apex: on the surface, in the plane of both ends and the axis point, near or far side */
  double l1[3], l2[3], pn[3], v1[3], v2[3], ap1[3], ap2[3];
  for (int i = 0; i < 3; i++) l1[i] = p1[i] - axispt[i], l2[i] = p2[i] - axispt[i];
  unit3(l1);
  unit3(l2);
  cross3(l1, l2, pn);
  unit3(pn);
  cross3(dn, pn, v1);
  unit3(v1);
  cross3(pn, dn, v2);
  unit3(v2);
  double e1 = 0, e2 = 0;
  for (int i = 0; i < 3; i++) {
    ap1[i] = axispt[i] + R * v1[i], ap2[i] = axispt[i] + R * v2[i];
    e1 += (mpt[i] - ap1[i]) * (mpt[i] - ap1[i]), e2 += (mpt[i] - ap2[i]) * (mpt[i] - ap2[i]);
  }
  const double *apex = far_side ? (e1 < e2 ? ap2 : ap1) : (e1 < e2 ? ap1 : ap2);
  /* slide the tangent points along the cylinder to the plane of p1, p2 and the apex */
  double u[3], v[3], pl[3];
  for (int i = 0; i < 3; i++) u[i] = p1[i] - apex[i], v[i] = p2[i] - apex[i];
  unit3(u);
  unit3(v);
  cross3(u, v, pl);
  unit3(pl);
  double dpl = -dot3(p1, pl);
  double lo[3], hi[3], x[3], q[3], axis12[3], axis21[3];
  for (int i = 0; i < 3; i++) axis12[i] = p22[i] - p11[i], axis21[i] = -axis12[i];
  for (int i = 0; i < 3; i++) lo[i] = t1[i] - 10 * dn[i], hi[i] = t1[i] + 10 * dn[i];
  if (segment_plane(lo, hi, pl, dpl, x) && dot3(axis12, axis12) > 0) {
    foot(x, p11, axis12, q);
    double a = 0, b = 0;
    for (int i = 0; i < 3; i++) a += (q[i] - p22[i]) * (q[i] - p22[i]), b += axis12[i] * axis12[i];
    if (a < b) memcpy(t1, x, sizeof x);
  }
  for (int i = 0; i < 3; i++) lo[i] = t2[i] - 10 * dn[i], hi[i] = t2[i] + 10 * dn[i];
  if (segment_plane(lo, hi, pl, dpl, x) && dot3(axis21, axis21) > 0) {
    foot(x, p22, axis21, q);
    double a = 0, b = 0;
    for (int i = 0; i < 3; i++) a += (q[i] - p11[i]) * (q[i] - p11[i]), b += axis21[i] * axis21[i];
    if (a < b) memcpy(t2, x, sizeof x);
  }
  double half = 0.5 * cyl->length;
  if ((t1[2] < -half || t1[2] > half) && (t2[2] < -half || t2[2] > half)) return PATH_WRAP_NONE;
  /* spiral between them, re-tangenting both ends */
  double sense = long_wrap ? -1.0 : 1.0, wl = 0;
  for (int moves = 0;; moves++) {
    double r1a[3], r2a[3], axial[3], ua[3], va[3];
    foot(t1, p0, dn, r1a);
    foot(t2, p0, dn, r2a);
    for (int i = 0; i < 3; i++) {
      axial[i] = r2a[i] - r1a[i];
      ua[i] = (t1[i] - r1a[i]) / R, va[i] = (t2[i] - r2a[i]) / R;
    }
    double c = dot3(ua, va) / sqrt(dot3(ua, ua) * dot3(va, va));
    double theta = acos(c > 1 ? 1 : c < -1 ? -1 : c);
    if (long_wrap) theta = 2.0 * M_PI - theta;
    wl = sqrt(R * theta * R * theta + dot3(axial, axial));
    int nseg = (int)(wl / 0.002); /* OpenSim samples the spiral every 2 mm */
    if (nseg < 2 || moves >= 100) break;
    double ax[3], vv[3];
    cross3(ua, va, ax);
    unit3(ax);
    cross3(ax, ua, vv);
    double m[9] = {ax[0], ax[1], ax[2], ua[0], ua[1], ua[2], vv[0], vv[1], vv[2]};
    double w1[3], w2[3], tt = 1.0 / nseg;
    spiral_point(R, r1a, axial, m, ax, sense, tt, theta, w1);
    spiral_point(R, r1a, axial, m, ax, sense, 1 - tt, theta, w2);
    int moved = retangent(p1, t1, w1);
    moved |= retangent(p2, t2, w2);
    if (!moved) break;
  }
  memcpy(r1, t1, sizeof t1);
  memcpy(r2, t2, sizeof t2);
  *wrap_length = wl;
  return status;
}

int path_wrap_cylinder(const PathCylinder *cyl, const double p1[3], const double p2[3],
                       double r1[3], double r2[3], double *wrap_length) {
  const double R = cyl->radius, R2 = R * R;
  const int ax = cyl->axis, sg = cyl->sign;
  *wrap_length = 0;
  if (p1[0] * p1[0] + p1[1] * p1[1] < R2 || p2[0] * p2[0] + p2[1] * p2[1] < R2)
    return PATH_WRAP_INSIDE;
  /* Does the segment p1-p2 pass within R of the cylinder's axis segment? */
  double a[3] = {0, 0, -0.5 * cyl->length}, b[3] = {0, 0, 0.5 * cyl->length};
  double near12[3], near00[3];
  double t12 = closest_lines(p1, p2, a, b, near12, near00);
  double gap[3] = {near12[0] - near00[0], near12[1] - near00[1], near12[2] - near00[2]};
  int crosses = dot3(gap, gap) < R2 && t12 > 0.0 && t12 < 1.0;
  int status = PATH_WRAP_WRAPPED;
  if (sg == 0) {
    if (!crosses) return PATH_WRAP_NONE;
    status = PATH_WRAP_MANDATORY;
  } else if (dsign(p1[ax]) == sg || dsign(p2[ax]) == sg) {
    /* an end point on the active side: wrap if the line cuts the cylinder, or if it passes the
     * inactive side on its way from one side to the other */
    if (crosses) status = PATH_WRAP_MANDATORY;
    else if (!(dsign(p1[ax]) != dsign(p2[ax]) && dsign(near12[ax]) != sg)) return PATH_WRAP_NONE;
  }
  double r1a[3], r1b[3], r2a[3], r2b[3], d1, d2;
  tangent_candidates(p1, R, r1a, r1b, &d1);
  tangent_candidates(p2, R, r2a, r2b, &d2);
  const double *t1, *t2;
  int long_wrap = 0, far_side = 0;
  if (sg != 0) {
    /* pick the pair that goes round the active side: (ra, rb) is counter-clockwise, (rb, ra)
     * clockwise; when the first point does not decide, the second does */
    int a1 = dsign(r1a[ax]) == sg, b1 = dsign(r1b[ax]) == sg;
    int a2 = dsign(r2a[ax]) == sg, b2 = dsign(r2b[ax]) == sg;
    int ccw;
    double alpha = radial_angle(r1a, r2b), beta = radial_angle(r1b, r2a);
    if (a1 != b1) ccw = a1;
    else if (a2) ccw = 0;
    else if (a1 || b2) ccw = 1;
    else ccw = alpha > beta; /* no candidate on the active side: the larger radial angle */
    /* OpenSim's "far side" flag, which only steers its approximate spiral (path_wrap_spiral) */
    far_side = (!a1 && !b1 && !a2 && !b2) ? 1 : ccw ? alpha > beta : alpha <= beta;
    t1 = ccw ? r1a : r1b;
    t2 = ccw ? r2b : r2a;
    /* long way round when the radial directions point against the muscle line */
    double sum_m[3], sum_r[3];
    for (int i = 0; i < 3; i++) {
      sum_m[i] = (t1[i] - p1[i]) + (t2[i] - p2[i]);
      sum_r[i] = t1[i] + t2[i] - (i == 2 ? p1[2] + p2[2] : 0.0);
    }
    long_wrap = dot3(sum_r, sum_m) < 0.0;
  } else {
    /* unconstrained: the pair whose radial directions agree best (the short way) */
    const double *c1[4] = {r1a, r1a, r1b, r1b}, *c2[4] = {r2a, r2b, r2a, r2b};
    double d[4];
    for (int k = 0; k < 4; k++) d[k] = c1[k][0] * c2[k][0] + c1[k][1] * c2[k][1];
    int best = d[0] > d[1] && d[0] > d[2] && d[0] > d[3] ? 0
               : d[1] > d[2] && d[1] > d[3]              ? 1
               : d[2] > d[3]                             ? 2
                                                         : 3;
    t1 = c1[best];
    t2 = c2[best];
  }
  if (cyl->method == PATH_CYLINDER_OPENSIM)
    return wrap_spiral(cyl, p1, p2, t1, t2, d1, d2, long_wrap, far_side, status, r1, r2, wrap_length);
  /* The geodesic: unrolled onto a plane, the path p1 -> tangent -> helix -> tangent -> p2 is a
   * straight line, so the axial coordinate grows in proportion to the unrolled distance. */
  double theta = radial_angle(t1, t2);
  if (long_wrap) theta = 2.0 * M_PI - theta;
  double s1 = sqrt(d1 * d1 - R2), s2 = sqrt(d2 * d2 - R2), arc = R * theta;
  double run = s1 + arc + s2, dz = p2[2] - p1[2];
  memcpy(r1, t1, sizeof(double) * 3);
  memcpy(r2, t2, sizeof(double) * 3);
  r1[2] = p1[2] + dz * s1 / run;
  r2[2] = p1[2] + dz * (s1 + arc) / run;
  double half = 0.5 * cyl->length;
  if ((r1[2] < -half || r1[2] > half) && (r2[2] < -half || r2[2] > half)) return PATH_WRAP_NONE;
  *wrap_length = arc / run * sqrt(run * run + dz * dz);
  return status;
}

int path_quadrant_parse(const char *name, int *axis, int *sign) {
  if (!name || !*name || strcmp(name, "all") == 0 || strcmp(name, "ALL") == 0 ||
      strcmp(name, "All") == 0 || strcmp(name, "Unassigned") == 0) {
    *axis = 0;
    *sign = 0;
    return 0;
  }
  const char *p = name;
  int s = 1;
  if (*p == '-') s = -1, p++;
  else if (*p == '+') p++;
  if (p[0] == 0 || p[1] != 0) return -1;
  int a = p[0] == 'x' || p[0] == 'X' ? 0 : p[0] == 'y' || p[0] == 'Y' ? 1 : p[0] == 'z' || p[0] == 'Z' ? 2 : -1;
  if (a < 0) return -1;
  *axis = a;
  *sign = s;
  return 0;
}

/* Sphere wrapping: the geodesic lies in the plane through the centre and both end points, so
 * the problem is the 2-D one of tangents to a circle. As OpenSim's WrapSphere, a segment wraps
 * only when it cuts the sphere; a quadrant then picks the side. */
int path_wrap_sphere(const PathSphere *sph, const double p1[3], const double p2[3], double r1[3],
                     double r2[3], double *wrap_length) {
  const double R = sph->radius;
  const int ax = sph->axis, sg = sph->sign;
  *wrap_length = 0;
  double d1 = sqrt(dot3(p1, p1)), d2 = sqrt(dot3(p2, p2));
  if (d1 < R || d2 < R) return PATH_WRAP_INSIDE;
  /* does the segment cut the sphere between its ends? */
  double u[3] = {p2[0] - p1[0], p2[1] - p1[1], p2[2] - p1[2]};
  double uu = dot3(u, u);
  if (!(uu > 0)) return PATH_WRAP_NONE;
  double t = -dot3(p1, u) / uu, c[3];
  for (int i = 0; i < 3; i++) c[i] = p1[i] + t * u[i];
  if (!(dot3(c, c) < R * R && t > 0 && t < 1)) return PATH_WRAP_NONE;
  /* in-plane basis: e1 towards p1, e2 towards p2's component normal to e1 */
  double e1[3], e2[3];
  for (int i = 0; i < 3; i++) e1[i] = p1[i] / d1;
  double k = dot3(p2, e1);
  for (int i = 0; i < 3; i++) e2[i] = p2[i] - k * e1[i];
  double n2 = sqrt(dot3(e2, e2));
  if (n2 < 1e-12 * d2) { /* the line passes through the centre: any plane through it will do */
    double helper[3] = {0, 0, 0};
    helper[fabs(e1[0]) < 0.9 ? 0 : 1] = 1;
    double h = dot3(helper, e1);
    for (int i = 0; i < 3; i++) e2[i] = helper[i] - h * e1[i];
    n2 = sqrt(dot3(e2, e2));
  }
  for (int i = 0; i < 3; i++) e2[i] /= n2;
  double q1[3] = {d1, 0, 0}, q2[3] = {k, dot3(p2, e2), 0};
  double a1[3], b1[3], a2[3], b2[3], dd1, dd2;
  tangent_candidates(q1, R, a1, b1, &dd1);
  tangent_candidates(q2, R, a2, b2, &dd2);
  /* back to 3-D */
  double A1[3], B1[3], A2[3], B2[3];
  for (int i = 0; i < 3; i++) {
    A1[i] = a1[0] * e1[i] + a1[1] * e2[i];
    B1[i] = b1[0] * e1[i] + b1[1] * e2[i];
    A2[i] = a2[0] * e1[i] + a2[1] * e2[i];
    B2[i] = b2[0] * e1[i] + b2[1] * e2[i];
  }
  const double *c1[4] = {A1, A1, B1, B1}, *c2[4] = {A2, B2, A2, B2};
  double dots[4];
  for (int j = 0; j < 4; j++) dots[j] = dot3(c1[j], c2[j]);
  int best = dots[0] > dots[1] && dots[0] > dots[2] && dots[0] > dots[3] ? 0
             : dots[1] > dots[2] && dots[1] > dots[3]                   ? 1
             : dots[2] > dots[3]                                        ? 2
                                                                        : 3;
  const double *t1 = c1[best], *t2 = c2[best];
  int status = PATH_WRAP_MANDATORY, far_side = 0;
  if (sg != 0) {
    int on1 = dsign(p1[ax]) == sg, on2 = dsign(p2[ax]) == sg;
    if (!on1 && !on2) status = PATH_WRAP_WRAPPED;
    if (!on1 || !on2) {
      /* the tangent points facing the centre from both ends; flipped to the active side */
      double sm[3];
      for (int i = 0; i < 3; i++) sm[i] = -p1[i] - p2[i];
      t1 = dot3(A1, sm) > dot3(B1, sm) ? A1 : B1;
      t2 = dot3(A2, sm) > dot3(B2, sm) ? A2 : B2;
      double sm2 = (t1[ax] - p1[ax]) + (t2[ax] - p2[ax]);
      if (sm2 * sg < 0) {
        t1 = t1 == A1 ? B1 : A1;
        t2 = t2 == A2 ? B2 : A2;
      }
      double sr[3], sn[3];
      for (int i = 0; i < 3; i++) sr[i] = t1[i] + t2[i], sn[i] = (t1[i] - p1[i]) + (t2[i] - p2[i]);
      far_side = dot3(sr, sn) < 0;
    }
  }
  double cth = dot3(t1, t2) / (R * R);
  double theta = acos(cth > 1 ? 1 : cth < -1 ? -1 : cth);
  if (far_side) theta = 2.0 * M_PI - theta; /* (OpenSim reports this as a negative length) */
  memcpy(r1, t1, sizeof(double) * 3);
  memcpy(r2, t2, sizeof(double) * 3);
  *wrap_length = R * theta;
  return status;
}
