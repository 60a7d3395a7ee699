/* Segment geometry: lines and circular arcs in vertex-bulge form — construction,
 * distance, ray crossings, parameters and pairwise intersection. */
#include "geom2/kernel.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static inline mg_vec2 v2(double x, double y)
{
    mg_vec2 r = {x, y};
    return r;
}
static inline mg_vec2 vsub(mg_vec2 a, mg_vec2 b) { return v2(a.x - b.x, a.y - b.y); }
static inline mg_vec2 vadd(mg_vec2 a, mg_vec2 b) { return v2(a.x + b.x, a.y + b.y); }
static inline mg_vec2 vmul(mg_vec2 a, double k) { return v2(a.x * k, a.y * k); }
static inline double vdot(mg_vec2 a, mg_vec2 b) { return a.x * b.x + a.y * b.y; }
static inline double vcross(mg_vec2 a, mg_vec2 b) { return a.x * b.y - a.y * b.x; }
static inline double vlen(mg_vec2 a) { return sqrt(a.x * a.x + a.y * a.y); }

bool g2_angle_on_arc(double ang, double a0, double sweep)
{
    double d = ang - a0;
    if (sweep < 0)
        d = -d;
    if (d < -8.0 * MG_PI || d > 8.0 * MG_PI) {
        d = fmod(d, 2.0 * MG_PI);
    }
    while (d < 0)
        d += 2.0 * MG_PI;
    while (d >= 2.0 * MG_PI)
        d -= 2.0 * MG_PI;
    return d <= fabs(sweep);
}

static inline bool near_box(const mg_bbox2 *b, mg_vec2 p, double tol)
{
    return p.x >= b->minx - tol && p.x <= b->maxx + tol && p.y >= b->miny - tol && p.y <= b->maxy + tol;
}

static void bb_add(mg_bbox2 *bb, double x, double y)
{
    if (x < bb->minx) bb->minx = x;
    if (y < bb->miny) bb->miny = y;
    if (x > bb->maxx) bb->maxx = x;
    if (y > bb->maxy) bb->maxy = y;
}

/* Add the axis-extreme points that lie on the arc's sweep to its box. */
static void arc_bbox(gseg *s)
{
    static const double dirs[4][2] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
    static const double angs[4] = {0.0, 0.5 * MG_PI, MG_PI, -0.5 * MG_PI};
    if (fabs(s->sweep) <= MG_PI) {
        mg_vec2 u0 = vsub(s->a, s->c), u1 = vsub(s->b, s->c);
        for (int q = 0; q < 4; q++) {
            mg_vec2 d = v2(dirs[q][0], dirs[q][1]);
            bool on = s->sweep > 0 ? (vcross(u0, d) >= 0 && vcross(d, u1) >= 0)
                                : (vcross(u0, d) <= 0 && vcross(d, u1) <= 0);
            /* for a half circle both tests admit the opposite direction too */
            if (on && vdot(d, vadd(u0, u1)) < 0 && fabs(s->sweep) < 0.5 * MG_PI)
                on = false;
            if (on)
                bb_add(&s->bb, s->c.x + s->r * d.x, s->c.y + s->r * d.y);
        }
        return;
    }
    for (int q = 0; q < 4; q++)
        if (g2_angle_on_arc(angs[q], s->a0, s->sweep))
            bb_add(&s->bb, s->c.x + s->r * dirs[q][0], s->c.y + s->r * dirs[q][1]);
}

void mg_seg_make(gseg *s, mg_vec2 a, mg_vec2 b, double bulge)
{
    s->c.x = s->c.y = 0.0;
    s->r = s->a0 = s->sweep = 0.0;
    s->arc = 0;
    s->tag = 0;
    s->loop = 0;
    s->a = a;
    s->b = b;
    s->bulge = bulge;
    s->bb.minx = s->bb.maxx = a.x;
    s->bb.miny = s->bb.maxy = a.y;
    bb_add(&s->bb, b.x, b.y);
    mg_vertex va = {a.x, a.y, bulge}, vb = {b.x, b.y, 0};
    mg_arc arc;
    if (bulge != 0.0 && mg_seg_arc(va, vb, &arc) && isfinite(arc.r) && arc.r > 0) {
        s->arc = 1;
        s->c = arc.c;
        s->r = arc.r;
        s->a0 = arc.a0;
        s->sweep = arc.sweep;
        arc_bbox(s);
    } else {
        s->bulge = 0.0;
    }
}

void gseg_make_sub(gseg *s, const gseg *parent, mg_vec2 a, mg_vec2 b, double t0, double t1)
{
    if (!parent->arc) {
        mg_seg_make(s, a, b, 0.0);
        return;
    }
    double sw = (t1 - t0) * parent->sweep;
    s->a = a;
    s->b = b;
    s->bulge = tan(sw / 4.0);
    s->arc = 1;
    s->c = parent->c;
    s->r = parent->r;
    s->a0 = parent->a0 + t0 * parent->sweep;
    s->sweep = sw;
    s->tag = parent->tag;
    s->loop = parent->loop;
    s->bb.minx = s->bb.maxx = a.x;
    s->bb.miny = s->bb.maxy = a.y;
    bb_add(&s->bb, b.x, b.y);
    arc_bbox(s);
}

double mg_seg_length(const gseg *s)
{
    if (s->arc)
        return s->r * fabs(s->sweep);
    return vlen(vsub(s->b, s->a));
}

mg_vec2 mg_seg_point(const gseg *s, double t)
{
    if (t <= 0)
        return s->a;
    if (t >= 1)
        return s->b;
    if (s->arc) {
        if (t == 0.5 && fabs(s->sweep) < 0.9 * MG_PI) {
            /* the midpoint without trigonometry: along the bisector of the radii */
            mg_vec2 u = vadd(vsub(s->a, s->c), vsub(s->b, s->c));
            return vadd(s->c, vmul(u, s->r / vlen(u)));
        }
        double ang = s->a0 + t * s->sweep;
        return v2(s->c.x + s->r * cos(ang), s->c.y + s->r * sin(ang));
    }
    return v2(s->a.x + t * (s->b.x - s->a.x), s->a.y + t * (s->b.y - s->a.y));
}

mg_vec2 mg_seg_tangent(const gseg *s, double t)
{
    if (s->arc) {
        double k = s->sweep > 0 ? 1.0 : -1.0;
        if (t == 0.0 || t == 1.0) { /* at an end: the radius turned a quarter */
            mg_vec2 u = vsub(t == 0.0 ? s->a : s->b, s->c);
            double L = vlen(u);
            if (L > 0)
                return v2(-u.y * k / L, u.x * k / L);
        }
        double ang = s->a0 + t * s->sweep;
        return v2(-sin(ang) * k, cos(ang) * k);
    }
    mg_vec2 d = vsub(s->b, s->a);
    double L = vlen(d);
    return L > 0 ? vmul(d, 1.0 / L) : v2(1, 0);
}

double gseg_curvature(const gseg *s)
{
    if (!s->arc)
        return 0.0;
    return (s->sweep > 0 ? 1.0 : -1.0) / s->r;
}

double mg_seg_nearest(const gseg *s, mg_vec2 p, mg_vec2 *q)
{
    mg_vec2 best;
    double d;
    if (s->arc) {
        mg_vec2 pc = vsub(p, s->c);
        double L = vlen(pc);
        bool on;
        if (fabs(s->sweep) <= MG_PI) {
            /* within the sweep: between the start and end radii (no trigonometry) */
            mg_vec2 u0 = vsub(s->a, s->c), u1 = vsub(s->b, s->c);
            if (s->sweep > 0)
                on = vcross(u0, pc) >= 0 && vcross(pc, u1) >= 0;
            else
                on = vcross(u0, pc) <= 0 && vcross(pc, u1) <= 0;
        } else {
            on = g2_angle_on_arc(atan2(pc.y, pc.x), s->a0, s->sweep);
        }
        if (L > 0 && on) {
            best = vadd(s->c, vmul(pc, s->r / L));
            d = fabs(L - s->r);
        } else {
            double da = vlen(vsub(p, s->a)), db = vlen(vsub(p, s->b));
            if (da <= db) {
                d = da;
                best = s->a;
            } else {
                d = db;
                best = s->b;
            }
            if (L == 0 && s->r < d) {
                d = s->r;
                best = s->a;
            }
        }
    } else {
        mg_vec2 ab = vsub(s->b, s->a);
        double L2 = vdot(ab, ab);
        double t = L2 > 0 ? vdot(vsub(p, s->a), ab) / L2 : 0.0;
        if (t < 0) t = 0;
        if (t > 1) t = 1;
        best = t == 1.0 ? s->b : vadd(s->a, vmul(ab, t));
        d = vlen(vsub(p, best));
    }
    if (q)
        *q = best;
    return d;
}

static inline double comp(mg_vec2 p, int axis) { return axis ? p.y : p.x; }

/* Crossing of the ray from p (+u) with the monotone piece p0 -> p1; u from the circle,
 * on the side (sign of u - centre) given. */
static int arc_piece_cross(mg_vec2 p0, mg_vec2 p1, double side, const gseg *s, mg_vec2 p, int axis,
                           int neg)
{
    int w = !axis; /* perpendicular coordinate index */
    double w0 = comp(p0, w), w1 = comp(p1, w), pw = comp(p, w);
    if ((w0 <= pw) == (w1 <= pw))
        return 0;
    double cw = comp(s->c, w), cu = comp(s->c, axis);
    double h = fabs(pw - cw);
    double k = (s->r - h) * (s->r + h);
    double root = k > 0 ? sqrt(k) : 0.0;
    double u = side >= 0 ? cu + root : cu - root;
    return neg ? (u < comp(p, axis)) : (u > comp(p, axis));
}

/* Ray crossings of an arc of at most a half turn, without trigonometry: split at the
 * (at most one) extreme of the w coordinate strictly inside the sweep. */
static int arc_ray_cross_half(const gseg *s, mg_vec2 p, int axis, int neg)
{
    int w = !axis;
    double sg = s->sweep > 0 ? 1.0 : -1.0;
    mg_vec2 u0 = vsub(s->a, s->c), u1 = vsub(s->b, s->c);
    mg_vec2 pts[3] = {s->a, s->a, s->b};
    int np = 1;
    for (int q = -1; q <= 1; q += 2) {
        mg_vec2 de = w ? v2(0, q) : v2(q, 0);
        if (sg * vcross(u0, de) > 0 && sg * vcross(de, u1) > 0) {
            pts[np++] = vadd(s->c, vmul(de, s->r));
            break;
        }
    }
    pts[np++] = s->b;
    int cnt = 0;
    for (int i = 0; i + 1 < np; i++) {
        /* the piece keeps one side of the centre in the axis coordinate */
        double side = comp(pts[i], axis) + comp(pts[i + 1], axis) - 2.0 * comp(s->c, axis);
        if (fabs(side) <= 1e-9 * s->r) /* a half circle between the two extremes */
            side = comp(v2(-sg * u0.y, sg * u0.x), axis);
        cnt += arc_piece_cross(pts[i], pts[i + 1], side, s, p, axis, neg);
    }
    return cnt;
}

int gseg_ray_cross(const gseg *s, mg_vec2 p, int axis)
{
    int neg = axis >= 2;
    axis &= 1;
    int w = !axis;
    double pw = comp(p, w);
    if (pw < (w ? s->bb.miny : s->bb.minx) || pw > (w ? s->bb.maxy : s->bb.maxx))
        return 0;
    if (!neg && (axis ? s->bb.maxy : s->bb.maxx) <= comp(p, axis))
        return 0;
    if (neg && (axis ? s->bb.miny : s->bb.minx) >= comp(p, axis))
        return 0;
    if (!s->arc) {
        double w0 = comp(s->a, w), w1 = comp(s->b, w);
        if ((w0 <= pw) == (w1 <= pw))
            return 0;
        double t = (pw - w0) / (w1 - w0);
        double u = comp(s->a, axis) + t * (comp(s->b, axis) - comp(s->a, axis));
        return neg ? (u < comp(p, axis)) : (u > comp(p, axis));
    }
    if (fabs(s->sweep) <= MG_PI)
        return arc_ray_cross_half(s, p, axis, neg);
    /* split the arc at the extremes of the w coordinate: for w = y at pi/2 + k pi,
     * for w = x at k pi */
    double base = w ? 0.5 * MG_PI : 0.0;
    double dir = s->sweep > 0 ? 1.0 : -1.0;
    double end = s->a0 + s->sweep;
    double cuts[6];
    int nc = 0;
    if (dir > 0) {
        double k = floor((s->a0 - base) / MG_PI) + 1.0;
        for (double e = base + k * MG_PI; e < end && nc < 5; e += MG_PI)
            if (e > s->a0)
                cuts[nc++] = e;
    } else {
        double k = ceil((s->a0 - base) / MG_PI) - 1.0;
        for (double e = base + k * MG_PI; e > end && nc < 5; e -= MG_PI)
            if (e < s->a0)
                cuts[nc++] = e;
    }
    int cnt = 0;
    mg_vec2 prev = s->a;
    double prev_ang = s->a0;
    for (int i = 0; i <= nc; i++) {
        mg_vec2 nxt;
        double nang;
        if (i < nc) {
            nang = cuts[i];
            /* extreme points exactly */
            double ca = cos(nang), sa = sin(nang);
            if (w) { /* w = y: top/bottom */
                nxt = v2(s->c.x, s->c.y + (sa > 0 ? s->r : -s->r));
            } else {
                nxt = v2(s->c.x + (ca > 0 ? s->r : -s->r), s->c.y);
            }
        } else {
            nang = end;
            nxt = s->b;
        }
        double mid = 0.5 * (prev_ang + nang);
        cnt += arc_piece_cross(prev, nxt, axis ? sin(mid) : cos(mid), s, p, axis, neg);
        prev = nxt;
        prev_ang = nang;
    }
    return cnt;
}

int mg_seg_line_hits(const mg_seg *s, mg_vec2 p, mg_vec2 dir, double t[2])
{
    const double slack = 1e-9; /* relative: end points on the line are not missed */
    double dd = vdot(dir, dir);
    if (!(dd > 0))
        return 0;
    if (!s->arc) {
        mg_vec2 e = vsub(s->b, s->a), ap = vsub(s->a, p);
        double den = vcross(dir, e);
        double el2 = vdot(e, e);
        if (fabs(den) <= 1e-14 * sqrt(dd * el2)) {
            /* parallel: a collinear segment gives its two end points */
            if (fabs(vcross(ap, dir)) > 1e-12 * sqrt(dd) * (sqrt(el2) + fabs(ap.x) + fabs(ap.y)))
                return 0;
            t[0] = vdot(ap, dir) / dd;
            t[1] = vdot(vsub(s->b, p), dir) / dd;
            return 2;
        }
        double u = vcross(ap, dir) / den;
        if (u < -slack || u > 1 + slack)
            return 0;
        t[0] = vcross(ap, e) / den;
        return 1;
    }
    /* |p + t dir - c| = r, relative to the foot of the perpendicular from c */
    mg_vec2 pc = vsub(p, s->c);
    double tm = -vdot(pc, dir) / dd;
    mg_vec2 foot = vadd(pc, vmul(dir, tm));
    double h = sqrt(vdot(foot, foot));
    double r = s->r;
    if (h > r * (1 + slack))
        return 0;
    double half = h < r ? sqrt((r - h) * (r + h) / dd) : 0.0;
    double sg = s->sweep > 0 ? 1.0 : -1.0;
    mg_vec2 u0 = vsub(s->a, s->c), u1 = vsub(s->b, s->c);
    bool big = fabs(s->sweep) > MG_PI;
    int n = 0;
    for (int k = 0; k < (half > 0 ? 2 : 1); k++) {
        double tk = tm + (k ? half : -half);
        mg_vec2 q = vadd(pc, vmul(dir, tk)); /* relative to the centre */
        double e = slack * r * r;
        bool on = big ? g2_angle_on_arc(atan2(q.y, q.x), s->a0, s->sweep)
                      : sg * vcross(u0, q) >= -e && sg * vcross(q, u1) >= -e;
        if (on && vdot(q, vadd(u0, u1)) < 0 && fabs(s->sweep) < 0.5 * MG_PI)
            on = false; /* the opposite cone */
        if (on)
            t[n++] = tk;
    }
    return n;
}

double gseg_param(const gseg *s, mg_vec2 p, double tol)
{
    if (!s->arc) {
        mg_vec2 ab = vsub(s->b, s->a);
        double L2 = vdot(ab, ab);
        if (L2 <= 0)
            return 0.0;
        double t = vdot(vsub(p, s->a), ab) / L2;
        double L = sqrt(L2);
        if (t < -tol / L || t > 1 + tol / L)
            return -1.0;
        return t < 0 ? 0 : (t > 1 ? 1 : t);
    }
    double ang = atan2(p.y - s->c.y, p.x - s->c.x);
    double d = ang - s->a0;
    if (s->sweep < 0)
        d = -d;
    d = fmod(d, 2.0 * MG_PI);
    if (d < 0)
        d += 2.0 * MG_PI;
    double asw = fabs(s->sweep);
    if (d <= asw)
        return d / asw;
    if ((d - asw) * s->r <= tol)
        return 1.0;
    if ((2.0 * MG_PI - d) * s->r <= tol)
        return 0.0;
    return -1.0;
}

static int add_pt(mg_vec2 *out, int n, mg_vec2 p, double tol)
{
    if (n >= 8)
        return n;
    for (int i = 0; i < n; i++)
        if (fabs(out[i].x - p.x) <= tol && fabs(out[i].y - p.y) <= tol)
            return n;
    out[n] = p;
    return n + 1;
}

static bool on_arc_tol(const gseg *s, mg_vec2 p, double tol)
{
    return gseg_param(s, p, tol) >= 0.0;
}

int gseg_intersect(const gseg *s, const gseg *t, double tol, mg_vec2 out[8])
{
    int n = 0;
    /* end points of one lying on the other: touching, T-junctions, overlaps */
    mg_vec2 ends[4] = {s->a, s->b, t->a, t->b};
    for (int k = 0; k < 4; k++) {
        const gseg *o = k < 2 ? t : s;
        mg_vec2 e = ends[k];
        /* an end point shared exactly with a line (adjacent segments) is at distance 0
         * from it: mg_seg_nearest would say so */
        bool shared = !o->arc && ((e.x == o->a.x && e.y == o->a.y) || (e.x == o->b.x && e.y == o->b.y));
        if (shared || (near_box(&o->bb, e, tol) && mg_seg_nearest(o, e, NULL) <= tol))
            n = add_pt(out, n, e, tol);
    }
    if (!s->arc && !t->arc) {
        mg_vec2 r = vsub(s->b, s->a), q = vsub(t->b, t->a);
        double den = vcross(r, q);
        double lr = vlen(r), lq = vlen(q);
        if (fabs(den) > 1e-14 * lr * lq) {
            mg_vec2 ca = vsub(t->a, s->a);
            double u = vcross(ca, q) / den, v = vcross(ca, r) / den;
            if (u >= -tol / lr && u <= 1 + tol / lr && v >= -tol / lq && v <= 1 + tol / lq) {
                u = u < 0 ? 0 : (u > 1 ? 1 : u);
                n = add_pt(out, n, vadd(s->a, vmul(r, u)), tol);
            }
        }
        return n;
    }
    if (s->arc != t->arc) {
        const gseg *ln = s->arc ? t : s, *ac = s->arc ? s : t;
        mg_vec2 d = vsub(ln->b, ln->a);
        double L = vlen(d);
        if (L <= 0)
            return n;
        mg_vec2 e = vmul(d, 1.0 / L);
        mg_vec2 ca = vsub(ac->c, ln->a);
        double t0 = vdot(ca, e);
        double h = vcross(e, ca);
        double ah = fabs(h), R = ac->r;
        if (ah > R + tol)
            return n;
        mg_vec2 pts[2];
        int np = 0;
        if (ah >= R - tol) {
            pts[np++] = vadd(ln->a, vmul(e, t0));
        } else {
            double k = sqrt((R - ah) * (R + ah));
            pts[np++] = vadd(ln->a, vmul(e, t0 - k));
            pts[np++] = vadd(ln->a, vmul(e, t0 + k));
        }
        for (int i = 0; i < np; i++) {
            double tl = vdot(vsub(pts[i], ln->a), e);
            if (tl < -tol || tl > L + tol)
                continue;
            if (!on_arc_tol(ac, pts[i], tol))
                continue;
            n = add_pt(out, n, pts[i], tol);
        }
        return n;
    }
    /* arc / arc, computed from the smaller circle's centre with factored differences
     * (a nearly flat arc has a huge radius: R^2 - a^2 would cancel catastrophically) */
    const gseg *sm = s->r <= t->r ? s : t, *lg = s->r <= t->r ? t : s;
    mg_vec2 dv = vsub(lg->c, sm->c);
    double D = vlen(dv);
    double R1 = sm->r, R2 = lg->r;
    if (D <= tol && fabs(R1 - R2) <= tol)
        return n; /* co-circular: the end point checks did the work */
    if (D > R1 + R2 + tol || D < (R2 - R1) - tol || D <= 0)
        return n;
    double a = ((D - R2) * (D + R2) + R1 * R1) / (2.0 * D);
    double h2 = (R1 - a) * (R1 + a);
    double h = h2 > 0 ? sqrt(h2) : 0.0;
    mg_vec2 e = vmul(dv, 1.0 / D);
    mg_vec2 perp = v2(-e.y, e.x);
    mg_vec2 base = vadd(sm->c, vmul(e, a));
    mg_vec2 pts[2];
    int np = 0;
    if (fabs(D - (R2 - R1)) <= tol) {
        pts[np++] = vsub(sm->c, vmul(e, R1)); /* internal tangency */
    } else if (fabs(D - (R1 + R2)) <= tol) {
        pts[np++] = vadd(sm->c, vmul(e, R1)); /* external tangency */
    } else if (h <= tol) {
        pts[np++] = base;
    } else {
        pts[np++] = vadd(base, vmul(perp, h));
        pts[np++] = vsub(base, vmul(perp, h));
    }
    for (int i = 0; i < np; i++)
        if (on_arc_tol(s, pts[i], tol) && on_arc_tol(t, pts[i], tol))
            n = add_pt(out, n, pts[i], tol);
    return n;
}

double g2_scale_of_loops(const mg_loop *loops, size_t n)
{
    double S = 0;
    for (size_t i = 0; i < n; i++) {
        mg_bbox2 bb = mg_loop_bbox(&loops[i]);
        if (bb.minx > bb.maxx)
            continue;
        S = fmax(S, fmax(fmax(fabs(bb.minx), fabs(bb.maxx)), fmax(fabs(bb.miny), fabs(bb.maxy))));
        S = fmax(S, fmax(bb.maxx - bb.minx, bb.maxy - bb.miny));
    }
    return fmax(S, MG_TOL_MIN_SCALE);
}

static mg_status push_seg(gseg **out, size_t *n, size_t *cap, const gseg *g, mg_error *err)
{
    if (*n == *cap) {
        size_t nc = *cap ? 2 * *cap : 64;
        gseg *p = realloc(*out, nc * sizeof *p);
        if (!p)
            return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        *out = p;
        *cap = nc;
    }
    (*out)[(*n)++] = *g;
    return MG_OK;
}

bool g2_bulge_is_flat(mg_vertex a, mg_vertex b, double tol)
{
    /* the sagitta of an arc is |bulge| * chord / 2: the chord is within it of the arc */
    return a.bulge != 0.0 && fabs(a.bulge) <= 1.0 &&
           0.5 * fabs(a.bulge) * hypot(b.x - a.x, b.y - a.y) <= MG_FLAT_FACTOR * tol;
}

mg_status gsegs_from_loops(const mg_loop *loops, size_t nloops, int tag, gseg **out, size_t *n,
                           size_t *cap, mg_error *err)
{
    /* the flat-arc test takes the scale of the vertices (arcs of at most a half turn
     * reach at most half their chord beyond them: within a factor 2, and no trig) */
    double S = MG_TOL_MIN_SCALE, lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (size_t li = 0; li < nloops; li++)
        for (size_t i = 0; i < loops[li].n; i++) {
            const mg_vertex *v = &loops[li].v[i];
            lo[0] = v->x < lo[0] ? v->x : lo[0];
            hi[0] = v->x > hi[0] ? v->x : hi[0];
            lo[1] = v->y < lo[1] ? v->y : lo[1];
            hi[1] = v->y > hi[1] ? v->y : hi[1];
        }
    for (int k = 0; k < 2 && lo[k] <= hi[k]; k++)
        S = fmax(S, fmax(hi[k] - lo[k], fmax(fabs(lo[k]), fabs(hi[k]))));
    double ftol = MG_TOL_REL * S;
    for (size_t li = 0; li < nloops; li++) {
        const mg_loop *l = &loops[li];
        for (size_t i = 0; i < l->n; i++) {
            mg_vertex va = l->v[i], vb = l->v[(i + 1) % l->n];
            if (!isfinite(va.x) || !isfinite(va.y) || !isfinite(va.bulge))
                return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "non-finite vertex in a loop");
            mg_vec2 a = v2(va.x, va.y), b = v2(vb.x, vb.y);
            if (a.x == b.x && a.y == b.y)
                continue;
            gseg g;
            if (fabs(va.bulge) <= 1.0) {
                mg_seg_make(&g, a, b, g2_bulge_is_flat(va, vb, ftol) ? 0.0 : va.bulge);
                g.tag = tag;
                g.loop = (int)li;
                mg_status st = push_seg(out, n, cap, &g, err);
                if (st != MG_OK)
                    return st;
                continue;
            }
            mg_arc arc;
            if (!mg_seg_arc(va, vb, &arc))
                continue;
            int k = (int)ceil(fabs(arc.sweep) / MG_PI - 1e-12);
            if (k < 2)
                k = 2;
            double step = arc.sweep / k;
            double pb = tan(step / 4.0);
            mg_vec2 prev = a;
            for (int j = 1; j <= k; j++) {
                mg_vec2 nx = j == k ? b
                                    : v2(arc.c.x + arc.r * cos(arc.a0 + step * j),
                                         arc.c.y + arc.r * sin(arc.a0 + step * j));
                mg_seg_make(&g, prev, nx, pb);
                g.tag = tag;
                g.loop = (int)li;
                mg_status st = push_seg(out, n, cap, &g, err);
                if (st != MG_OK)
                    return st;
                prev = nx;
            }
        }
    }
    return MG_OK;
}
