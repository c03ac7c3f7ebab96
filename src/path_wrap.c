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
  int long_wrap = 0;
  if (sg != 0) {
    /* pick the pair that goes round the active side: (ra, rb) is counter-clockwise, (rb, ra)
     * clockwise; when the first point does not decide, the second does */
    int a1 = dsign(r1a[ax]) == sg, b1 = dsign(r1b[ax]) == sg;
    int a2 = dsign(r2a[ax]) == sg, b2 = dsign(r2b[ax]) == sg;
    int ccw;
    if (a1 != b1) ccw = a1;
    else if (a2) ccw = 0;
    else if (a1 || b2) ccw = 1;
    else { /* no candidate on the active side: the pair with the larger radial angle */
      double alpha = radial_angle(r1a, r2b), beta = radial_angle(r1b, r2a);
      ccw = alpha > beta;
    }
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
