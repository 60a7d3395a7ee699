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
 * vertical tangent.
 *
 * Arcs in the plane across the tool (G17 in the setup frame): a line along the tool sees
 * the lowest tool point among the arc angles within r of it; a line across the tool, at
 * height z, meets the planar region within r of the part of the arc below z (an annular
 * sector and two end disks). Other arcs are flattened into chords (MG_SIM_CHORD_SAG). */
#include "gc_internal.h"

#include <math.h>
#include <stdlib.h>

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
    double n = hypot(a, b);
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
    double dl = hypot(D.x, D.y), dx = D.x / dl, dy = D.y / dl, lo = INFINITY, hi = -INFINITY, a, b;
    for (int e = 0; e < 2; e++) {
        double qx = P.x - (e ? bx : ax), qy = P.y - (e ? by : ay), x0, x1;
        if (roots(1.0, qx * dx + qy * dy, qx * qx + qy * qy - r * r, &x0, &x1) > 0) {
            lo = fmin(lo, fmin(x0, x1));
            hi = fmax(hi, fmax(x0, x1));
        }
    }
    double wx = bx - ax, wy = by - ay, L = hypot(wx, wy);
    if (L > 1e-12) {
        wx /= L, wy /= L;
        /* along: 0 <= (q - a).w <= L; across: |cross(w, q - a)| <= r */
        double f0 = (P.x - ax) * wx + (P.y - ay) * wy, f1 = dx * wx + dy * wy;
        double g0 = wx * (P.y - ay) - wy * (P.x - ax), g1 = wx * dy - wy * dx;
        a = -INFINITY, b = INFINITY;
        if (fabs(f1) > 1e-15) {
            double u = -f0 / f1, v = (L - f0) / f1;
            a = fmax(a, fmin(u, v)), b = fmin(b, fmax(u, v));
        } else if (f0 < 0 || f0 > L) {
            b = -INFINITY;
        }
        if (fabs(g1) > 1e-15) {
            double u = (-r - g0) / g1, v = (r - g0) / g1;
            a = fmax(a, fmin(u, v)), b = fmin(b, fmax(u, v));
        } else if (fabs(g0) > r) {
            b = -INFINITY;
        }
        if (a <= b) {
            lo = fmin(lo, a);
            hi = fmax(hi, b);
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
        s0 = fmax(0.0, fmin(x0, x1));
        s1 = fmin(1.0, fmax(x0, x1));
        if (s1 < s0)
            return false;
    }
    double zmin = fmin(A.z + s0 * (B.z - A.z), A.z + s1 * (B.z - A.z)), tz = (zmin - P.z) / D.z;
    *ta = D.z > 0 ? fmax(tz, t0) : t0;
    *tb = D.z > 0 ? t1 : fmin(tz, t1);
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
            s1 = fmin(1.0, f);
        else
            s0 = fmax(0.0, f);
        if (s1 < s0)
            return false;
    }
    double ax = A.x + s0 * (B.x - A.x), ay = A.y + s0 * (B.y - A.y);
    double bx = A.x + s1 * (B.x - A.x), by = A.y + s1 * (B.y - A.y), lo, hi;
    if (!capsule_line(ax, ay, bx, by, r, P, D, &lo, &hi))
        return false;
    *ta = fmax(lo, t0);
    *tb = fmin(hi, t1);
    return *tb > *ta;
}

bool gc_sweep_segment(mg_vec3 A, mg_vec3 B, double r, mg_vec3 P, mg_vec3 D, double t0, double t1,
                      double *ta, double *tb)
{
    if (fabs(D.x) < 1e-12 && fabs(D.y) < 1e-12)
        return segment_along(A, B, r, P, D, t0, t1, ta, tb);
    if (fabs(D.z) < 1e-12)
        return segment_across(A, B, r, P, D, t0, t1, ta, tb);
    return gc_sweep_segment_general(A, B, r, P, D, t0, t1, ta, tb);
}

bool gc_sweep_segment_general(mg_vec3 A, mg_vec3 B, double r, mg_vec3 P, mg_vec3 D, double t0, double t1,
                              double *ta, double *tb)
{
    /* Necessary: the line's xy shadow crosses the move's capsule, and reaches above the
     * move's lowest point there. Most misses end here. */
    double clo, chi;
    if (hypot(D.x, D.y) > 1e-9) {
        if (!capsule_line(A.x, A.y, B.x, B.y, r, P, D, &clo, &chi))
            return false;
        clo = fmax(clo, t0), chi = fmin(chi, t1);
        if (clo > chi || fmax(P.z + clo * D.z, P.z + chi * D.z) < fmin(A.z, B.z) - 1e-9)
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
        add_lin(&g, 1, 0, -fmin(x0, x1));
        add_lin(&g, -1, 0, fmax(x0, x1));
        g.quad = false;
    } else if (vv < 1e-20) {
        /* A line along the tool: the wall bounds s alone. */
        if (roots(ww, -(g.U[0] * g.W[0] + g.U[1] * g.W[1]), uu - g.r2, &x0, &x1) == 0)
            return false;
        add_lin(&g, 0, 1, -fmin(x0, x1));
        add_lin(&g, 0, -1, fmax(x0, x1));
        g.quad = false;
    }
    ext e = {0, 0, false};
    candidates(&g, &e);
    if (!e.any)
        return false;
    *ta = fmax(e.lo, t0);
    *tb = fmin(e.hi, t1);
    return *tb > *ta;
}

/* ---- arcs across the tool ---- */

static double arc_z(const mg_gc_move *m, double th)
{
    return m->a.z + (m->b.z - m->a.z) * (th - m->a0) / m->sweep;
}

static void arc_range(const mg_gc_move *m, double *lo, double *hi)
{
    *lo = fmin(m->a0, m->a0 + m->sweep);
    *hi = fmax(m->a0, m->a0 + m->sweep);
}

/* A line along the tool (D = +-z) at (P.x, P.y). */
static int arc_vertical(const mg_gc_move *m, double r, mg_vec3 P, mg_vec3 D, double t0, double t1, gc_span *out)
{
    double dx = P.x - m->c.x, dy = P.y - m->c.y, rho = hypot(dx, dy), R = m->radius;
    double lo, hi;
    arc_range(m, &lo, &hi);
    double zmin = INFINITY;
    if (rho + R <= r) {
        zmin = fmin(arc_z(m, lo), arc_z(m, hi));
    } else {
        if (fabs(rho - R) > r)
            return 0;
        double k = (rho * rho + R * R - r * r) / (2 * rho * R);
        double al = acos(fmax(-1.0, fmin(1.0, k))), ph = atan2(dy, dx);
        for (int w = -2; w <= 2; w++) {
            double a = fmax(ph - al + 2 * MG_PI * w, lo), b = fmin(ph + al + 2 * MG_PI * w, hi);
            if (a <= b)
                zmin = fmin(zmin, fmin(arc_z(m, a), arc_z(m, b)));
        }
        if (!isfinite(zmin))
            return 0;
    }
    double tz = (zmin - P.z) / D.z;
    gc_span s = D.z > 0 ? (gc_span){fmax(tz, t0), t1} : (gc_span){t0, fmin(tz, t1)};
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
    *a = fmin(x0, x1);
    *b = fmax(x0, x1);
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
        *a = fmax(*a, t);
    else
        *b = fmin(*b, t);
}

static int push(gc_span *out, int n, int cap, double a, double b, double t0, double t1)
{
    a = fmax(a, t0);
    b = fmin(b, t1);
    if (b > a && n < cap)
        out[n++] = (gc_span){a, b};
    return n;
}

/* A line across the tool, at height P.z. */
static int arc_horizontal(const mg_gc_move *m, double r, mg_vec3 P, mg_vec3 D, double t0, double t1, gc_span *out,
                          int cap)
{
    double z = P.z, za = m->a.z, zb = m->b.z, f0 = 0, f1 = 1;
    if (fabs(zb - za) < 1e-12) {
        if (za > z)
            return 0;
    } else {
        double f = (z - za) / (zb - za);
        if (zb > za)
            f1 = fmin(1.0, f);
        else
            f0 = fmax(0.0, f);
        if (f1 < f0)
            return 0;
    }
    double tha = m->a0 + f0 * m->sweep, thb = m->a0 + f1 * m->sweep;
    double lo = fmin(tha, thb), hi = fmax(tha, thb), R = m->radius, cx = m->c.x, cy = m->c.y;
    double dl = hypot(D.x, D.y), dx = D.x / dl, dy = D.y / dl;
    int n = 0;
    double a, b;
    for (int e = 0; e < 2; e++) {
        double th = e ? hi : lo;
        if (line_disk(P.x, P.y, dx, dy, cx + R * cos(th), cy + R * sin(th), r, &a, &b))
            n = push(out, n, cap, a / dl, b / dl, t0, t1);
    }
    double oa, ob;
    if (!line_disk(P.x, P.y, dx, dy, cx, cy, R + r, &oa, &ob))
        return n;
    double pa[2][2] = {{oa, ob}, {0, 0}};
    int np = 1;
    double ia, ib;
    if (R > r && line_disk(P.x, P.y, dx, dy, cx, cy, R - r, &ia, &ib)) {
        pa[0][1] = ia;
        pa[1][0] = ib;
        pa[1][1] = ob;
        np = 2;
    }
    double width = hi - lo;
    int nw = width >= 2 * MG_PI - 1e-12 ? 0 : (int)ceil(width / MG_PI - 1e-12);
    if (nw < 1 && width < 2 * MG_PI - 1e-12)
        nw = 1;
    for (int p = 0; p < np; p++) {
        if (nw == 0) {
            n = push(out, n, cap, pa[p][0] / dl, pa[p][1] / dl, t0, t1);
            continue;
        }
        for (int w = 0; w < nw; w++) {
            double al = lo + width * w / nw, be = lo + width * (w + 1) / nw;
            a = pa[p][0], b = pa[p][1];
            line_half(P.x, P.y, dx, dy, cx, cy, cos(al), sin(al), 1.0, &a, &b);
            line_half(P.x, P.y, dx, dy, cx, cy, cos(be), sin(be), -1.0, &a, &b);
            n = push(out, n, cap, a / dl, b / dl, t0, t1);
        }
    }
    return n;
}

bool gc_sweep_prepare(gc_sweep *sw, const mg_gc_move *m, double r)
{
    sw->m = m;
    sw->r = r;
    sw->chord = NULL;
    sw->nchord = 0;
    sw->box = NULL;
    if (!m->arc)
        return true;
    double R = m->radius, c = 1.0 - MG_SIM_CHORD_SAG / R;
    double step = c > -1.0 ? 2.0 * acos(c) : MG_PI;
    size_t n = (size_t)ceil(fabs(m->sweep) / fmax(step, 1e-6));
    if (n < 2)
        n = 2;
    if (n > 4096)
        n = 4096;
    sw->chord = malloc((n + 1) * sizeof *sw->chord);
    if (!sw->chord)
        return false;
    for (size_t i = 0; i <= n; i++)
        sw->chord[i] = mg_gc_move_point(m, (double)i / (double)n);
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
            x[0] = fmin(x[0], q.x - r), x[1] = fmax(x[1], q.x + r);
            x[2] = fmin(x[2], q.y - r), x[3] = fmax(x[3], q.y + r);
            x[4] = fmin(x[4], q.z);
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
        a = fmax(a, fmin(u, v));
        b = fmin(b, fmax(u, v));
    }
    return a <= b && fmax(P.z + a * D.z, P.z + b * D.z) >= x[4] - 1e-9;
}

void gc_sweep_release(gc_sweep *sw)
{
    free(sw->chord);
    free(sw->box);
    sw->chord = NULL;
    sw->box = NULL;
    sw->nchord = 0;
}

int gc_sweep_line(const gc_sweep *sw, mg_vec3 P, mg_vec3 D, double t0, double t1, gc_span *out, int cap)
{
    const mg_gc_move *m = sw->m;
    double a, b;
    if (!m->arc)
        return gc_sweep_segment(m->a, m->b, sw->r, P, D, t0, t1, &a, &b) ? (out[0] = (gc_span){a, b}, 1) : 0;
    if (m->plane == MG_GC_XY) {
        if (fabs(D.x) < 1e-12 && fabs(D.y) < 1e-12)
            return arc_vertical(m, sw->r, P, D, t0, t1, out);
        if (fabs(D.z) < 1e-12)
            return arc_horizontal(m, sw->r, P, D, t0, t1, out, cap);
    }
    /* Chords; consecutive intervals usually overlap and are merged. */
    int n = 0;
    for (size_t i = 0; i + 1 < sw->nchord; i++) {
        if (i % GC_CHORD_BLOCK == 0 && !line_meets_box(P, D, t0, t1, sw->box + 5 * (i / GC_CHORD_BLOCK))) {
            i += GC_CHORD_BLOCK - 1;
            continue;
        }
        if (!gc_sweep_segment(sw->chord[i], sw->chord[i + 1], sw->r, P, D, t0, t1, &a, &b))
            continue;
        if (n > 0 && a <= out[n - 1].b && b >= out[n - 1].a) {
            out[n - 1].a = fmin(out[n - 1].a, a);
            out[n - 1].b = fmax(out[n - 1].b, b);
        } else if (n < cap) {
            out[n++] = (gc_span){a, b};
        } else {
            return -1;
        }
    }
    return n;
}
