/* Exact intervals of a line inside the volume a flat-end tool sweeps along one move.
 *
 * Frame: the machine's, tool axis +z; the tool at point c occupies the semi-infinite
 * cylinder { |p_xy - c_xy| <= r, p_z >= c_z }.
 *
 * Straight moves: the swept volume is the Minkowski sum of that (convex) cylinder with
 * the move's segment, so it is convex and meets a line in one interval. With the line
 * P + t D and the tool at A + s (B - A), the pairs (t, s) with P + t D inside the tool at
 * s form a convex region of the (t, s) plane bounded by lines (s in [0, 1], t in
 * [t0, t1], the flat end) and one quadratic (the cylinder wall); the interval's ends are
 * the extreme t over it, found among the region's corners and the quadratic's points of
 * vertical tangent (gc_sweep_segment_general, the tests' reference). Each kind of line
 * has a closed form: along or across the tool, and oblique over a level move or a plunge
 * (a prism) or a ramp (gc_sweep_ramp).
 *
 * Arcs in the plane across the tool (G17 in the setup frame): a line along the tool sees
 * the lowest tool point among the arc angles within r of it; a line across the tool, at
 * height z, meets the planar region within r of the part of the arc below z (an annular
 * sector and two end disks). Under an oblique line a level arc is a prism over that
 * region; a helix is that prism above its highest point and chords (MG_SIM_CHORD_SAG)
 * below. G18/G19 arcs are flattened into chords. */
#include "gc_internal.h"

#include <math.h>
#include <stdlib.h>

/* sqrt(x^2 + y^2): coordinates are bounded (|x| <= 1e5 mm), so hypot's care against
 * overflow is not needed here, and it is slow. */
static inline double gc_norm2(double x, double y) { return sqrt(x * x + y * y); }

typedef struct lin { double a, b, c; } lin; /* a t + b s + c >= 0, (a, b) unit */

typedef struct region {
    lin l[8];
    int nl;
    bool quad;           /* |U + t V - s W|^2 <= r^2 */
    double U[2], V[2], W[2], r2;
    double tol;
} region;

static bool add_lin(region *g, double a, double b, double c)
{
    double n = gc_norm2(a, b);
    if (n < 1e-300)
        return c >= -g->tol; /* constant constraint: keep going only if it holds */
    g->l[g->nl++] = (lin){a / n, b / n, c / n};
    return true;
}

static double quad_at(const region *g, double t, double s)
{
    double x = g->U[0] + t * g->V[0] - s * g->W[0], y = g->U[1] + t * g->V[1] - s * g->W[1];
    return x * x + y * y;
}

static bool feasible(const region *g, double t, double s)
{
    for (int i = 0; i < g->nl; i++)
        if (g->l[i].a * t + g->l[i].b * s + g->l[i].c < -g->tol)
            return false;
    return !g->quad || quad_at(g, t, s) <= g->r2 + g->tol * (1.0 + 2.0 * sqrt(g->r2));
}

/* Real roots of a x^2 + 2 b x + c = 0 (a > 0). */
static int roots(double a, double b, double c, double *x0, double *x1)
{
    double d = b * b - a * c;
    if (d < 0)
        return 0;
    double q = -(b + copysign(sqrt(d), b));
    if (q == 0) {
        *x0 = *x1 = -b / a;
        return 1;
    }
    *x0 = q / a;
    *x1 = c / q;
    return 2;
}

typedef struct ext { double lo, hi; bool any; } ext;

static void consider(const region *g, ext *e, double t, double s)
{
    if (!isfinite(t) || !isfinite(s) || !feasible(g, t, s))
        return;
    if (!e->any || t < e->lo)
        e->lo = t;
    if (!e->any || t > e->hi)
        e->hi = t;
    e->any = true;
}

/* Corners of pairs of lines; the quadratic's crossings with each line; its tangents. */
static void candidates(const region *g, ext *e)
{
    for (int i = 0; i < g->nl; i++)
        for (int j = i + 1; j < g->nl; j++) {
            const lin *p = &g->l[i], *q = &g->l[j];
            double det = p->a * q->b - q->a * p->b;
            if (fabs(det) < 1e-12)
                continue;
            consider(g, e, (-p->c * q->b + q->c * p->b) / det, (-p->a * q->c + q->a * p->c) / det);
        }
    if (!g->quad)
        return;
    for (int i = 0; i < g->nl; i++) {
        const lin *p = &g->l[i];
        double bt = -p->c * p->a, bs = -p->c * p->b, dt = -p->b, ds = p->a;
        double q0[2], q1[2];
        for (int k = 0; k < 2; k++) {
            q0[k] = g->U[k] + bt * g->V[k] - bs * g->W[k];
            q1[k] = dt * g->V[k] - ds * g->W[k];
        }
        double A = q1[0] * q1[0] + q1[1] * q1[1];
        if (A < 1e-24)
            continue;
        double x0, x1;
        int n = roots(A, q0[0] * q1[0] + q0[1] * q1[1], q0[0] * q0[0] + q0[1] * q0[1] - g->r2, &x0, &x1);
        if (n > 0)
            consider(g, e, bt + x0 * dt, bs + x0 * ds);
        if (n > 1)
            consider(g, e, bt + x1 * dt, bs + x1 * ds);
    }
    /* Vertical tangents: dQ/ds = 0, i.e. s = W.(U + t V) / |W|^2, where the component of
     * U + t V across W has length r. */
    double ww = g->W[0] * g->W[0] + g->W[1] * g->W[1], wl = sqrt(ww);
    double up = (g->W[0] * g->U[1] - g->W[1] * g->U[0]) / wl, vp = (g->W[0] * g->V[1] - g->W[1] * g->V[0]) / wl;
    if (fabs(vp) < 1e-12)
        return;
    double r = sqrt(g->r2);
    for (int sg = -1; sg <= 1; sg += 2) {
        double t = (sg * r - up) / vp;
        double s = (g->W[0] * (g->U[0] + t * g->V[0]) + g->W[1] * (g->U[1] + t * g->V[1])) / ww;
        consider(g, e, t, s);
    }
}

/* The t-interval of the line's xy projection P + t D inside the capsule of radius r
 * around (a, b): the hull of its two end disks and its band. */
static bool capsule_line(double ax, double ay, double bx, double by, double r, mg_vec3 P, mg_vec3 D, double *tlo,
                         double *thi)
{
    double dl = gc_norm2(D.x, D.y), dx = D.x / dl, dy = D.y / dl, lo = INFINITY, hi = -INFINITY, a, b;
    for (int e = 0; e < 2; e++) {
        double qx = P.x - (e ? bx : ax), qy = P.y - (e ? by : ay), x0, x1;
        if (roots(1.0, qx * dx + qy * dy, qx * qx + qy * qy - r * r, &x0, &x1) > 0) {
            lo = gc_min(lo, gc_min(x0, x1));
            hi = gc_max(hi, gc_max(x0, x1));
        }
    }
    double wx = bx - ax, wy = by - ay, L = gc_norm2(wx, wy);
    if (L > 1e-12) {
        wx /= L, wy /= L;
        /* along: 0 <= (q - a).w <= L; across: |cross(w, q - a)| <= r */
        double f0 = (P.x - ax) * wx + (P.y - ay) * wy, f1 = dx * wx + dy * wy;
        double g0 = wx * (P.y - ay) - wy * (P.x - ax), g1 = wx * dy - wy * dx;
        a = -INFINITY, b = INFINITY;
        if (fabs(f1) > 1e-15) {
            double u = -f0 / f1, v = (L - f0) / f1;
            a = gc_max(a, gc_min(u, v)), b = gc_min(b, gc_max(u, v));
        } else if (f0 < 0 || f0 > L) {
            b = -INFINITY;
        }
        if (fabs(g1) > 1e-15) {
            double u = (-r - g0) / g1, v = (r - g0) / g1;
            a = gc_max(a, gc_min(u, v)), b = gc_min(b, gc_max(u, v));
        } else if (fabs(g0) > r) {
            b = -INFINITY;
        }
        if (a <= b) {
            lo = gc_min(lo, a);
            hi = gc_max(hi, b);
        }
    }
    *tlo = lo / dl;
    *thi = hi / dl;
    return hi >= lo;
}

/* Fast path, a line along the tool (D = +-z): the tool positions within r of it in xy,
 * an s-interval, and the lowest of them. */
static bool segment_along(mg_vec3 A, mg_vec3 B, double r, mg_vec3 P, mg_vec3 D, double t0, double t1, double *ta,
                          double *tb)
{
    double ux = P.x - A.x, uy = P.y - A.y, wx = B.x - A.x, wy = B.y - A.y, ww = wx * wx + wy * wy;
    double s0 = 0, s1 = 1;
    if (ww < 1e-20) {
        if (ux * ux + uy * uy > r * r)
            return false;
    } else {
        double x0, x1;
        if (roots(ww, -(ux * wx + uy * wy), ux * ux + uy * uy - r * r, &x0, &x1) == 0)
            return false;
        s0 = gc_max(0.0, gc_min(x0, x1));
        s1 = gc_min(1.0, gc_max(x0, x1));
        if (s1 < s0)
            return false;
    }
    double zmin = gc_min(A.z + s0 * (B.z - A.z), A.z + s1 * (B.z - A.z)), tz = (zmin - P.z) / D.z;
    *ta = D.z > 0 ? gc_max(tz, t0) : t0;
    *tb = D.z > 0 ? t1 : gc_min(tz, t1);
    return *tb > *ta;
}

/* Fast path, a line across the tool at height P.z: the part of the move below it, then
 * the 2D line through the capsule around that part (the hull of its end disks and band). */
static bool segment_across(mg_vec3 A, mg_vec3 B, double r, mg_vec3 P, mg_vec3 D, double t0, double t1,
                           double *ta, double *tb)
{
    double s0 = 0, s1 = 1, dz = B.z - A.z;
    if (fabs(dz) < 1e-12) {
        if (A.z > P.z)
            return false;
    } else {
        double f = (P.z - A.z) / dz;
        if (dz > 0)
            s1 = gc_min(1.0, f);
        else
            s0 = gc_max(0.0, f);
        if (s1 < s0)
            return false;
    }
    double ax = A.x + s0 * (B.x - A.x), ay = A.y + s0 * (B.y - A.y);
    double bx = A.x + s1 * (B.x - A.x), by = A.y + s1 * (B.y - A.y), lo, hi;
    if (!capsule_line(ax, ay, bx, by, r, P, D, &lo, &hi))
        return false;
    *ta = gc_max(lo, t0);
    *tb = gc_min(hi, t1);
    return *tb > *ta;
}

/* Fast path, a level move or a plunge under a line oblique to the tool: the swept volume
 * is then the prism of the move's capsule above its lowest point, and the line meets it
 * where its xy shadow crosses the capsule and it runs above that point. */
static bool segment_prism(mg_vec3 A, mg_vec3 B, double r, mg_vec3 P, mg_vec3 D, double t0, double t1, double *ta,
                          double *tb)
{
    double lo, hi;
    if (!capsule_line(A.x, A.y, B.x, B.y, r, P, D, &lo, &hi))
        return false;
    double a = gc_max(lo, t0), b = gc_min(hi, t1), tz = (gc_min(A.z, B.z) - P.z) / D.z;
    if (D.z > 0)
        a = gc_max(a, tz);
    else
        b = gc_min(b, tz);
    *ta = a;
    *tb = b;
    return b > a;
}

/* A ramp under a line oblique to the tool, in closed form. Tool position s in [0, 1];
 * along the line's xy shadow (unit e, normal n, speed v = |D_xy|) the tool's centre lies
 * at alpha(s) and beta(s) off it, both linear in s. For D.z > 0 the line is inside the
 * tool at s for t in [max(lo(s), tz(s)), hi(s)], lo, hi = (alpha -+ w) / v with
 * w = sqrt(r^2 - beta^2), and tz(s) (linear) where it rises past the flat end. The
 * positions that cut, F, are where hi >= tz: an interval (hi - tz is concave), whose ends
 * are among the ends of |beta| <= r and the crossings hi = tz (roots of one quadratic).
 * The interval's top is the concave hi's largest value over F, at its stationary point
 * clamped to F; its bottom the convex max(lo, tz)'s smallest, at F's ends, lo's clamped
 * stationary point or a crossing lo = tz (the same quadratic's other roots). */
typedef struct ramp {
    double a0, a1, b0, b1, z0, z1, v, r;
} ramp;

static double ramp_w(const ramp *q, double s)
{
    double b = q->b0 + q->b1 * s;
    return sqrt(gc_max(0.0, q->r * q->r - b * b));
}
static double ramp_hi(const ramp *q, double s) { return (q->a0 + q->a1 * s + ramp_w(q, s)) / q->v; }
static double ramp_low(const ramp *q, double s)
{
    return gc_max((q->a0 + q->a1 * s - ramp_w(q, s)) / q->v, q->z0 + q->z1 * s);
}

static double clamp(double x, double a, double b) { return x < a ? a : (x > b ? b : x); }

static bool ramp_rising(mg_vec3 A, mg_vec3 B, double r, mg_vec3 P, mg_vec3 D, double t0, double t1, double *ta,
                        double *tb)
{
    double v = gc_norm2(D.x, D.y), ex = D.x / v, ey = D.y / v;
    double ux = A.x - P.x, uy = A.y - P.y, wx = B.x - A.x, wy = B.y - A.y;
    ramp q = {ex * ux + ey * uy, ex * wx + ey * wy, ex * uy - ey * ux, ex * wy - ey * wx,
              (A.z - P.z) / D.z, (B.z - A.z) / D.z, v, r};
    double tol = 1e-9 * (1.0 + fabs(t0) + fabs(t1) + fabs(P.x) + fabs(P.y) + fabs(P.z));
    /* |beta| <= r */
    double e0 = 0, e1 = 1;
    if (fabs(q.b1) < 1e-15) {
        if (fabs(q.b0) > r)
            return false;
    } else {
        double u = (-r - q.b0) / q.b1, w = (r - q.b0) / q.b1;
        e0 = gc_max(0.0, gc_min(u, w));
        e1 = gc_min(1.0, gc_max(u, w));
        if (e1 < e0)
            return false;
    }
    /* crossings w = +-gamma, gamma = v tz - alpha: beta^2 + gamma^2 = r^2 */
    double g0 = v * q.z0 - q.a0, g1 = v * q.z1 - q.a1, c[8];
    int nc = 0;
    c[nc++] = e0;
    c[nc++] = e1;
    double x0, x1, qa = q.b1 * q.b1 + g1 * g1;
    if (qa > 1e-24) {
        int nr = roots(qa, q.b0 * q.b1 + g0 * g1, q.b0 * q.b0 + g0 * g0 - r * r, &x0, &x1);
        if (nr > 0 && x0 > e0 && x0 < e1)
            c[nc++] = x0;
        if (nr > 1 && x1 > e0 && x1 < e1)
            c[nc++] = x1;
    }
    /* F: the hull of the candidates that cut; each of them is a point of F, so the
     * extremes over them bound the interval too */
    double fa = INFINITY, fb = -INFINITY, hi = -INFINITY, lo = INFINITY;
    for (int i = 0; i < nc; i++) {
        double w = ramp_w(&q, c[i]), al = q.a0 + q.a1 * c[i], h = (al + w) / v, tz = q.z0 + q.z1 * c[i];
        if (h < tz - tol)
            continue;
        fa = gc_min(fa, c[i]);
        fb = gc_max(fb, c[i]);
        hi = gc_max(hi, h);
        lo = gc_min(lo, gc_max((al - w) / v, tz));
    }
    if (fa > fb)
        return false;
    if (fabs(q.b1) >= 1e-15) {
        double L = gc_norm2(q.a1, q.b1), bs = r * q.a1 * (q.b1 > 0 ? 1.0 : -1.0) / L;
        hi = gc_max(hi, ramp_hi(&q, clamp((bs - q.b0) / q.b1, fa, fb)));
        lo = gc_min(lo, ramp_low(&q, clamp((-bs - q.b0) / q.b1, fa, fb)));
    }
    *ta = gc_max(lo, t0);
    *tb = gc_min(hi, t1);
    return *tb > *ta;
}

bool gc_sweep_ramp(mg_vec3 A, mg_vec3 B, double r, mg_vec3 P, mg_vec3 D, double t0, double t1, double *ta,
                   double *tb)
{
    if (D.z > 0)
        return ramp_rising(A, B, r, P, D, t0, t1, ta, tb);
    double a, b;
    if (!ramp_rising(A, B, r, P, mg_v3_scale(D, -1.0), -t1, -t0, &a, &b))
        return false;
    *ta = -b;
    *tb = -a;
    return true;
}

bool gc_sweep_segment(mg_vec3 A, mg_vec3 B, double r, mg_vec3 P, mg_vec3 D, double t0, double t1,
                      double *ta, double *tb)
{
    if (fabs(D.x) < 1e-12 && fabs(D.y) < 1e-12)
        return segment_along(A, B, r, P, D, t0, t1, ta, tb);
    if (fabs(D.z) < 1e-12)
        return segment_across(A, B, r, P, D, t0, t1, ta, tb);
    if (fabs(B.z - A.z) < 1e-12 || (fabs(B.x - A.x) < 1e-12 && fabs(B.y - A.y) < 1e-12))
        return segment_prism(A, B, r, P, D, t0, t1, ta, tb);
    return gc_sweep_ramp(A, B, r, P, D, t0, t1, ta, tb);
}

bool gc_sweep_segment_general(mg_vec3 A, mg_vec3 B, double r, mg_vec3 P, mg_vec3 D, double t0, double t1,
                              double *ta, double *tb)
{
    /* Necessary: the line's xy shadow crosses the move's capsule, and reaches above the
     * move's lowest point there. Most misses end here. */
    double clo, chi;
    if (gc_norm2(D.x, D.y) > 1e-9) {
        if (!capsule_line(A.x, A.y, B.x, B.y, r, P, D, &clo, &chi))
            return false;
        clo = gc_max(clo, t0), chi = gc_min(chi, t1);
        if (clo > chi || gc_max(P.z + clo * D.z, P.z + chi * D.z) < gc_min(A.z, B.z) - 1e-9)
            return false;
    }
    region g = {.nl = 0, .quad = true, .r2 = r * r};
    g.tol = 1e-9 * (1.0 + fabs(t0) + fabs(t1) + fabs(P.x) + fabs(P.y) + fabs(P.z));
    g.U[0] = P.x - A.x, g.U[1] = P.y - A.y;
    g.V[0] = D.x, g.V[1] = D.y;
    g.W[0] = B.x - A.x, g.W[1] = B.y - A.y;
    bool ok = add_lin(&g, 0, 1, 0) && add_lin(&g, 0, -1, 1) && add_lin(&g, 1, 0, -t0) && add_lin(&g, -1, 0, t1) &&
              add_lin(&g, D.z, -(B.z - A.z), P.z - A.z);
    if (!ok)
        return false;
    double uu = g.U[0] * g.U[0] + g.U[1] * g.U[1], vv = g.V[0] * g.V[0] + g.V[1] * g.V[1];
    double ww = g.W[0] * g.W[0] + g.W[1] * g.W[1];
    double x0, x1;
    if (ww < 1e-20 && vv < 1e-20) {
        /* Along the tool over a plunge: inside the wall everywhere or nowhere. */
        if (uu > g.r2)
            return false;
        g.quad = false;
    } else if (ww < 1e-20) {
        /* A plunge: the wall bounds t alone. */
        if (roots(vv, g.U[0] * g.V[0] + g.U[1] * g.V[1], uu - g.r2, &x0, &x1) == 0)
            return false;
        add_lin(&g, 1, 0, -gc_min(x0, x1));
        add_lin(&g, -1, 0, gc_max(x0, x1));
        g.quad = false;
    } else if (vv < 1e-20) {
        /* A line along the tool: the wall bounds s alone. */
        if (roots(ww, -(g.U[0] * g.W[0] + g.U[1] * g.W[1]), uu - g.r2, &x0, &x1) == 0)
            return false;
        add_lin(&g, 0, 1, -gc_min(x0, x1));
        add_lin(&g, 0, -1, gc_max(x0, x1));
        g.quad = false;
    }
    ext e = {0, 0, false};
    candidates(&g, &e);
    if (!e.any)
        return false;
    *ta = gc_max(e.lo, t0);
    *tb = gc_min(e.hi, t1);
    return *tb > *ta;
}

/* ---- arcs across the tool ---- */

static double arc_z(const mg_gc_move *m, double th)
{
    return m->a.z + (m->b.z - m->a.z) * (th - m->a0) / m->sweep;
}

static void arc_range(const mg_gc_move *m, double *lo, double *hi)
{
    *lo = gc_min(m->a0, m->a0 + m->sweep);
    *hi = gc_max(m->a0, m->a0 + m->sweep);
}

/* A line along the tool (D = +-z) at (P.x, P.y). */
static int arc_vertical(const mg_gc_move *m, double r, mg_vec3 P, mg_vec3 D, double t0, double t1, gc_span *out)
{
    double dx = P.x - m->c.x, dy = P.y - m->c.y, rho = gc_norm2(dx, dy), R = m->radius;
    double lo, hi;
    arc_range(m, &lo, &hi);
    double zmin = INFINITY;
    if (rho + R <= r) {
        zmin = gc_min(arc_z(m, lo), arc_z(m, hi));
    } else {
        if (fabs(rho - R) > r)
            return 0;
        double k = (rho * rho + R * R - r * r) / (2 * rho * R);
        double al = acos(gc_max(-1.0, gc_min(1.0, k))), ph = atan2(dy, dx);
        for (int w = -2; w <= 2; w++) {
            double a = gc_max(ph - al + 2 * MG_PI * w, lo), b = gc_min(ph + al + 2 * MG_PI * w, hi);
            if (a <= b)
                zmin = gc_min(zmin, gc_min(arc_z(m, a), arc_z(m, b)));
        }
        if (!isfinite(zmin))
            return 0;
    }
    double tz = (zmin - P.z) / D.z;
    gc_span s = D.z > 0 ? (gc_span){gc_max(tz, t0), t1} : (gc_span){t0, gc_min(tz, t1)};
    if (s.b <= s.a)
        return 0;
    out[0] = s;
    return 1;
}

/* Interval of the 2D line p + t d (|d| = 1) inside the disk (c, R). */
static bool line_disk(double px, double py, double dx, double dy, double cx, double cy, double R, double *a,
                      double *b)
{
    double qx = px - cx, qy = py - cy, x0, x1;
    if (roots(1.0, qx * dx + qy * dy, qx * qx + qy * qy - R * R, &x0, &x1) == 0)
        return false;
    *a = gc_min(x0, x1);
    *b = gc_max(x0, x1);
    return true;
}

/* Interval of the line inside the half-plane cross(e, q - c) >= 0 (sign +1) or <= 0. */
static void line_half(double px, double py, double dx, double dy, double cx, double cy, double ex, double ey,
                      double sign, double *a, double *b)
{
    double f0 = sign * (ex * (py - cy) - ey * (px - cx)), f1 = sign * (ex * dy - ey * dx);
    if (fabs(f1) < 1e-15) {
        if (f0 < 0)
            *a = INFINITY, *b = -INFINITY;
        return;
    }
    double t = -f0 / f1;
    if (f1 > 0)
        *a = gc_max(*a, t);
    else
        *b = gc_min(*b, t);
}

static int push(gc_span *out, int n, int cap, double a, double b, double t0, double t1)
{
    a = gc_max(a, t0);
    b = gc_min(b, t1);
    if (b > a && n < cap)
        out[n++] = (gc_span){a, b};
    return n;
}

/* The angles an arc's swept region is bounded by over [lo, hi]: its ends, and the
 * boundaries of the wedges (each under a half turn) it is split into. */
static void arc_trig(double lo, double hi, gc_arc_trig *t)
{
    t->lo = lo;
    t->hi = hi;
    t->end[0][0] = cos(lo), t->end[0][1] = sin(lo);
    t->end[1][0] = cos(hi), t->end[1][1] = sin(hi);
    double width = hi - lo;
    int nw = width >= 2 * MG_PI - 1e-12 ? 0 : (int)ceil(width / MG_PI - 1e-12);
    if (nw < 1 && width < 2 * MG_PI - 1e-12)
        nw = 1;
    if (nw > GC_ARC_WEDGES)
        nw = GC_ARC_WEDGES; /* not reached: an arc turns at most once */
    t->nw = nw;
    for (int w = 0; w <= nw && nw > 0; w++) {
        double al = lo + width * w / nw;
        t->wedge[w][0] = cos(al), t->wedge[w][1] = sin(al);
    }
}

/* A line across the tool, at height P.z. With mat (the line's material) given, no spans
 * where the line has no material within R + r of the centre: they could cut nothing. */
static int arc_horizontal(const gc_sweep *sw, mg_vec3 P, mg_vec3 D, double t0, double t1, const gc_ray *mat,
                          gc_span *out, int cap)
{
    const mg_gc_move *m = sw->m;
    double r = sw->r, z = P.z, za = m->a.z, zb = m->b.z, f0 = 0, f1 = 1;
    if (fabs(zb - za) < 1e-12) {
        if (za > z)
            return 0;
    } else {
        double f = (z - za) / (zb - za);
        if (zb > za)
            f1 = gc_min(1.0, f);
        else
            f0 = gc_max(0.0, f);
        if (f1 < f0)
            return 0;
    }
    double R = m->radius, cx = m->c.x, cy = m->c.y, dl = gc_norm2(D.x, D.y), dx = D.x / dl, dy = D.y / dl;
    /* everything lies within R + r of the centre */
    double oa, ob;
    if (!line_disk(P.x, P.y, dx, dy, cx, cy, R + r, &oa, &ob))
        return 0;
    if (mat && !gc_ray_meets(mat, gc_max(oa / dl, t0), gc_min(ob / dl, t1)))
        return 0;
    double tha = m->a0 + f0 * m->sweep, thb = m->a0 + f1 * m->sweep;
    double lo = gc_min(tha, thb), hi = gc_max(tha, thb);
    /* Above the arc (the usual case) the whole arc counts: its angles' trig is the move's. */
    gc_arc_trig part;
    const gc_arc_trig *T = &sw->trig;
    if (lo != T->lo || hi != T->hi) {
        arc_trig(lo, hi, &part);
        T = &part;
    }
    int n = 0;
    double a, b;
    for (int e = 0; e < 2; e++)
        if (line_disk(P.x, P.y, dx, dy, cx + R * T->end[e][0], cy + R * T->end[e][1], r, &a, &b))
            n = push(out, n, cap, a / dl, b / dl, t0, t1);
    double pa[2][2] = {{oa, ob}, {0, 0}};
    int np = 1;
    double ia, ib;
    if (R > r && line_disk(P.x, P.y, dx, dy, cx, cy, R - r, &ia, &ib)) {
        pa[0][1] = ia;
        pa[1][0] = ib;
        pa[1][1] = ob;
        np = 2;
    }
    for (int p = 0; p < np; p++) {
        if (T->nw == 0) {
            n = push(out, n, cap, pa[p][0] / dl, pa[p][1] / dl, t0, t1);
            continue;
        }
        for (int w = 0; w < T->nw; w++) {
            a = pa[p][0], b = pa[p][1];
            line_half(P.x, P.y, dx, dy, cx, cy, T->wedge[w][0], T->wedge[w][1], 1.0, &a, &b);
            line_half(P.x, P.y, dx, dy, cx, cy, T->wedge[w + 1][0], T->wedge[w + 1][1], -1.0, &a, &b);
            n = push(out, n, cap, a / dl, b / dl, t0, t1);
        }
    }
    return n;
}

bool gc_sweep_has_shadow(const gc_sweep *sw)
{
    return !sw->m->arc || sw->m->plane == MG_GC_XY;
}

bool gc_sweep_is_prism(const gc_sweep *sw)
{
    const mg_gc_move *m = sw->m;
    mg_vec3 A = m->a, B = m->b;
    if (fabs(B.z - A.z) < 1e-12)
        return !m->arc || m->plane == MG_GC_XY;
    return !m->arc && fabs(B.x - A.x) < 1e-12 && fabs(B.y - A.y) < 1e-12;
}

int gc_sweep_shadow(const gc_sweep *sw, mg_vec3 P, mg_vec3 D, gc_span *out, int cap)
{
    const mg_gc_move *m = sw->m;
    if (!m->arc) {
        double lo, hi;
        if (!capsule_line(m->a.x, m->a.y, m->b.x, m->b.y, sw->r, P, D, &lo, &hi))
            return 0;
        out[0] = (gc_span){lo, hi};
        return 1;
    }
    if (m->plane != MG_GC_XY)
        return -1;
    mg_vec3 Q = {P.x, P.y, gc_max(m->a.z, m->b.z)}; /* above the arc: all of it */
    return arc_horizontal(sw, Q, D, -INFINITY, INFINITY, NULL, out, cap);
}

void gc_sweep_init(gc_sweep *sw, const mg_gc_move *m, double r)
{
    sw->m = m;
    sw->r = r;
    sw->chord = NULL;
    sw->nchord = 0;
    sw->box = NULL;
    sw->top = gc_max(m->a.z, m->b.z);
    if (m->arc) {
        double lo, hi;
        arc_range(m, &lo, &hi);
        arc_trig(lo, hi, &sw->trig);
    }
}

bool gc_sweep_prepare(gc_sweep *sw)
{
    const mg_gc_move *m = sw->m;
    double r = sw->r;
    if (!m->arc)
        return true;
    double R = m->radius, c = 1.0 - MG_SIM_CHORD_SAG / R;
    double step = c > -1.0 ? 2.0 * acos(c) : MG_PI;
    size_t n = (size_t)ceil(fabs(m->sweep) / gc_max(step, 1e-6));
    if (n < 2)
        n = 2;
    if (n > 4096)
        n = 4096;
    sw->chord = malloc((n + 1) * sizeof *sw->chord);
    if (!sw->chord)
        return false;
    for (size_t i = 0; i <= n; i++) {
        sw->chord[i] = mg_gc_move_point(m, (double)i / (double)n);
        sw->top = gc_max(sw->top, sw->chord[i].z);
    }
    sw->nchord = n + 1;
    size_t nb = (n + GC_CHORD_BLOCK - 1) / GC_CHORD_BLOCK;
    sw->box = malloc(nb * 5 * sizeof *sw->box);
    if (!sw->box)
        return false;
    for (size_t b = 0; b < nb; b++) {
        double *x = sw->box + 5 * b;
        x[0] = x[2] = x[4] = INFINITY;
        x[1] = x[3] = -INFINITY;
        for (size_t i = b * GC_CHORD_BLOCK; i <= (b + 1) * GC_CHORD_BLOCK && i <= n; i++) {
            mg_vec3 q = sw->chord[i];
            x[0] = gc_min(x[0], q.x - r), x[1] = gc_max(x[1], q.x + r);
            x[2] = gc_min(x[2], q.y - r), x[3] = gc_max(x[3], q.y + r);
            x[4] = gc_min(x[4], q.z);
        }
    }
    return true;
}

/* Whether the line can meet a tool whose points lie in box (x0 x1 y0 y1 grown by r, and
 * above z0): its part across [x0, x1] x [y0, y1] must reach z0. */
static bool line_meets_box(mg_vec3 P, mg_vec3 D, double t0, double t1, const double *x)
{
    double a = t0, b = t1, p[2] = {P.x, P.y}, d[2] = {D.x, D.y};
    for (int k = 0; k < 2; k++) {
        double lo = x[2 * k], hi = x[2 * k + 1];
        if (fabs(d[k]) < 1e-15) {
            if (p[k] < lo || p[k] > hi)
                return false;
            continue;
        }
        double u = (lo - p[k]) / d[k], v = (hi - p[k]) / d[k];
        a = gc_max(a, gc_min(u, v));
        b = gc_min(b, gc_max(u, v));
    }
    return a <= b && gc_max(P.z + a * D.z, P.z + b * D.z) >= x[4] - 1e-9;
}

void gc_sweep_release(gc_sweep *sw)
{
    free(sw->chord);
    free(sw->box);
    sw->chord = NULL;
    sw->box = NULL;
    sw->nchord = 0;
}

/* A segment on a ray with material mat (NULL: any). Under an oblique line a ramp needs
 * the general solver; first the prism of its capsule above its lowest point, which holds
 * its swept volume, is met in closed form, and where the ray has no material there the
 * move cannot cut it. Most rays above a ramp's depth were cleared by earlier levels. */
static bool segment_on(mg_vec3 A, mg_vec3 B, double r, mg_vec3 P, mg_vec3 D, double t0, double t1,
                       const gc_ray *mat, double *ta, double *tb)
{
    bool oblique = (fabs(D.x) >= 1e-12 || fabs(D.y) >= 1e-12) && fabs(D.z) >= 1e-12;
    if (mat && oblique) {
        double lo, hi;
        if (!segment_prism(A, B, r, P, D, t0, t1, &lo, &hi) || !gc_ray_meets(mat, lo, hi))
            return false;
        if (fabs(B.z - A.z) < 1e-12 || (fabs(B.x - A.x) < 1e-12 && fabs(B.y - A.y) < 1e-12)) {
            *ta = lo; /* the prism is the swept volume (gc_sweep_segment's own answer) */
            *tb = hi;
            return true;
        }
        /* A ramp sweeps all of the prism above its highest point: where the ray has no
         * material below that (and above the lowest point), that part alone cuts alike. */
        double tu = (gc_max(A.z, B.z) - P.z) / D.z;
        if (!gc_ray_meets(mat, D.z > 0 ? lo : gc_max(lo, tu), D.z > 0 ? gc_min(hi, tu) : hi)) {
            *ta = D.z > 0 ? gc_max(lo, tu) : lo;
            *tb = D.z > 0 ? hi : gc_min(hi, tu);
            return *tb > *ta;
        }
    }
    return gc_sweep_segment(A, B, r, P, D, t0, t1, ta, tb);
}

int gc_sweep_line(const gc_sweep *sw, mg_vec3 P, mg_vec3 D, double t0, double t1, const gc_ray *mat, gc_span *out,
                  int cap)
{
    const mg_gc_move *m = sw->m;
    double a, b;
    if (!m->arc)
        return segment_on(m->a, m->b, sw->r, P, D, t0, t1, mat, &a, &b) ? (out[0] = (gc_span){a, b}, 1) : 0;
    if (m->plane == MG_GC_XY) {
        if (fabs(D.x) < 1e-12 && fabs(D.y) < 1e-12)
            return arc_vertical(m, sw->r, P, D, t0, t1, out);
        if (fabs(D.z) < 1e-12)
            return arc_horizontal(sw, P, D, t0, t1, mat, out, cap);
        /* Under an oblique line: the prism of the arc's planar region above its lowest
         * point, met where the line's shadow crosses that region above that point. It is
         * a level arc's swept volume, and holds a helix's. */
        double tz = (gc_min(m->a.z, m->b.z) - P.z) / D.z;
        double a0 = D.z > 0 ? gc_max(t0, tz) : t0, a1 = D.z > 0 ? t1 : gc_min(t1, tz);
        if (a1 <= a0)
            return 0;
        mg_vec3 Q = {P.x, P.y, gc_max(m->a.z, m->b.z)};
        if (fabs(m->b.z - m->a.z) < 1e-12)
            return arc_horizontal(sw, Q, D, a0, a1, mat, out, cap);
        if (mat) {
            gc_span pr[8];
            int np = arc_horizontal(sw, Q, D, a0, a1, mat, pr, 8);
            bool any = false;
            for (int i = 0; i < np && !any; i++)
                any = gc_ray_meets(mat, pr[i].a, pr[i].b);
            if (!any)
                return 0;
        }
        /* A helix: above its highest point the line meets the prism over its region, all
         * of which the helix sweeps; between its lowest and highest points, its chords. */
        double th = (gc_max(m->a.z, m->b.z) - P.z) / D.z;
        double u0 = D.z > 0 ? gc_max(t0, th) : t0, u1 = D.z > 0 ? t1 : gc_min(t1, th);
        int n = u1 > u0 ? arc_horizontal(sw, Q, D, u0, u1, mat, out, cap) : 0;
        double b0 = gc_max(t0, gc_min(tz, th)), b1 = gc_min(t1, gc_max(tz, th));
        if (b1 <= b0)
            return n;
        int nc = gc_sweep_chords(sw, P, D, b0, b1, mat, out + n, cap - n);
        return nc < 0 ? -1 : n + nc;
    }
    return gc_sweep_chords(sw, P, D, t0, t1, mat, out, cap);
}

int gc_sweep_chords(const gc_sweep *sw, mg_vec3 P, mg_vec3 D, double t0, double t1, const gc_ray *mat, gc_span *out,
                    int cap)
{
    /* Consecutive intervals usually overlap and are merged. */
    double a, b;
    int n = 0;
    for (size_t i = 0; i + 1 < sw->nchord; i++) {
        if (i % GC_CHORD_BLOCK == 0 && !line_meets_box(P, D, t0, t1, sw->box + 5 * (i / GC_CHORD_BLOCK))) {
            i += GC_CHORD_BLOCK - 1;
            continue;
        }
        if (!segment_on(sw->chord[i], sw->chord[i + 1], sw->r, P, D, t0, t1, mat, &a, &b))
            continue;
        if (n > 0 && a <= out[n - 1].b && b >= out[n - 1].a) {
            out[n - 1].a = gc_min(out[n - 1].a, a);
            out[n - 1].b = gc_max(out[n - 1].b, b);
        } else if (n < cap) {
            out[n++] = (gc_span){a, b};
        } else {
            return -1;
        }
    }
    return n;
}
