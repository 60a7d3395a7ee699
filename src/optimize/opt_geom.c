/* Segment geometry (plain and dual) and exact shape distances with witnesses.
 *
 * Segment a -> b, bulge beta, psi = 2 atan(beta) (half the signed sweep), u = 2t - 1:
 *     p(t) = M + X h + Y R h,  M = (a+b)/2, h = (b-a)/2, R = +90 degree rotation,
 *     X = u S(u psi) / S(psi),  Y = -2 psi t (1-t) S(t psi) S((1-t) psi) / S(psi),
 * S(x) = sin(x)/x; the tangent is h rotated by u psi. t is the fraction of the sweep.
 * This is the parametrisation the sampler uses, so the dual derivatives agree with
 * mg_sample_point_derivs. */
#include "optimize/opt_internal.h"

#include <math.h>

void dseg_point(const dseg *s, double t, dn *px, dn *py)
{
    dn mx = dn_scale(dn_add(s->ax, s->bx), 0.5), my = dn_scale(dn_add(s->ay, s->by), 0.5);
    dn hx = dn_scale(dn_sub(s->bx, s->ax), 0.5), hy = dn_scale(dn_sub(s->by, s->ay), 0.5);
    dn psi = dn_scale(dn_atan(s->bu), 2.0);
    double u = 2.0 * t - 1.0;
    dn sp = dn_sinc(psi);
    dn X = dn_div(dn_scale(dn_sinc(dn_scale(psi, u)), u), sp);
    dn Y = dn_div(dn_mul(dn_scale(psi, -2.0 * t * (1.0 - t)),
                         dn_mul(dn_sinc(dn_scale(psi, t)), dn_sinc(dn_scale(psi, 1.0 - t)))),
                  sp);
    *px = dn_sub(dn_add(mx, dn_mul(X, hx)), dn_mul(Y, hy));
    *py = dn_add(dn_add(my, dn_mul(X, hy)), dn_mul(Y, hx));
}

void dseg_normal(const dseg *s, double t, dn *nx, dn *ny)
{
    dn hx = dn_sub(s->bx, s->ax), hy = dn_sub(s->by, s->ay);
    dn hl = dn_hypot(hx, hy);
    dn ang = dn_scale(dn_atan(s->bu), 2.0 * (2.0 * t - 1.0));
    dn c = dn_cos(ang), sn = dn_sin(ang);
    dn tx = dn_div(dn_sub(dn_mul(c, hx), dn_mul(sn, hy)), hl);
    dn ty = dn_div(dn_add(dn_mul(sn, hx), dn_mul(c, hy)), hl);
    *nx = ty;
    *ny = dn_scale(tx, -1.0);
}

dn dseg_length(const dseg *s)
{
    dn hl = dn_hypot(dn_sub(s->bx, s->ax), dn_sub(s->by, s->ay));
    return dn_div(hl, dn_sinc(dn_scale(dn_atan(s->bu), 2.0)));
}

mg_vec2 pseg_point(mg_vertex a, mg_vertex b, double t)
{
    double mx = 0.5 * (a.x + b.x), my = 0.5 * (a.y + b.y);
    double hx = 0.5 * (b.x - a.x), hy = 0.5 * (b.y - a.y);
    double psi = 2.0 * atan(a.bulge), u = 2.0 * t - 1.0, sp = opt_sinc(psi);
    double X = u * opt_sinc(u * psi) / sp;
    double Y = -2.0 * psi * t * (1.0 - t) * opt_sinc(t * psi) * opt_sinc((1.0 - t) * psi) / sp;
    mg_vec2 p = {mx + X * hx - Y * hy, my + X * hy + Y * hx};
    return p;
}

mg_vec2 pseg_normal(mg_vertex a, mg_vertex b, double t)
{
    double hx = b.x - a.x, hy = b.y - a.y, hl = hypot(hx, hy);
    double ang = 2.0 * atan(a.bulge) * (2.0 * t - 1.0);
    double c = cos(ang), sn = sin(ang);
    double tx = (c * hx - sn * hy) / hl, ty = (sn * hx + c * hy) / hl;
    mg_vec2 n = {ty, -tx};
    return n;
}

double pseg_length(mg_vertex a, mg_vertex b)
{
    return hypot(b.x - a.x, b.y - a.y) / opt_sinc(2.0 * atan(a.bulge));
}

double pseg_nearest(mg_vertex a, mg_vertex b, mg_vec2 x, double *t)
{
    double hx = b.x - a.x, hy = b.y - a.y, l2 = hx * hx + hy * hy;
    if (!(l2 > 0.0)) {
        *t = 0.0;
        return hypot(x.x - a.x, x.y - a.y);
    }
    if (fabs(a.bulge) < 1e-9) {
        double s = ((x.x - a.x) * hx + (x.y - a.y) * hy) / l2;
        s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
        *t = s;
        return hypot(x.x - (a.x + s * hx), x.y - (a.y + s * hy));
    }
    double psi = 2.0 * atan(a.bulge), sweep = 2.0 * psi;
    double mx = 0.5 * (a.x + b.x), my = 0.5 * (a.y + b.y);
    double k = cos(psi) / sin(psi); /* centre = M + cot(psi) * R (h/2) */
    double cx = mx - 0.5 * k * hy, cy = my + 0.5 * k * hx;
    double R = 0.5 * sqrt(l2) / fabs(sin(psi));
    double a0 = atan2(a.y - cy, a.x - cx), ph = atan2(x.y - cy, x.x - cx);
    double d = sweep > 0.0 ? ph - a0 : a0 - ph;
    d = fmod(d, 2.0 * MG_PI);
    if (d < 0.0)
        d += 2.0 * MG_PI;
    if (d <= fabs(sweep)) {
        *t = d / fabs(sweep);
        return fabs(hypot(x.x - cx, x.y - cy) - R);
    }
    double da = hypot(x.x - a.x, x.y - a.y), db = hypot(x.x - b.x, x.y - b.y);
    if (da <= db) {
        *t = 0.0;
        return da;
    }
    *t = 1.0;
    return db;
}

double oloop_area(const mg_loop *l)
{
    double A = 0.0;
    for (size_t i = 0; i < l->n; i++) {
        mg_vertex a = l->v[i], b = l->v[(i + 1) % l->n];
        A += 0.5 * (a.x * b.y - b.x * a.y);
        if (a.bulge != 0.0) {
            double th = 4.0 * atan(a.bulge);
            double c = hypot(b.x - a.x, b.y - a.y);
            double s = sin(0.5 * fabs(th));
            if (s > 0.0) {
                double R = 0.5 * c / s;
                A += 0.5 * R * R * (th - sin(th));
            }
        }
    }
    return A;
}

/* Winding number of the boundary around x (sum of subtended angles). */
bool oshape_inside(const mg_shape *s, mg_vec2 x)
{
    double w = 0.0;
    for (size_t li = 0; li < s->n; li++) {
        const mg_loop *l = &s->loops[li];
        for (size_t i = 0; i < l->n; i++) {
            mg_vertex a = l->v[i], b = l->v[(i + 1) % l->n];
            double ax = a.x - x.x, ay = a.y - x.y, bx = b.x - x.x, by = b.y - x.y;
            w += atan2(ax * by - ay * bx, ax * bx + ay * by);
            if (a.bulge != 0.0) {
                double hx = b.x - a.x, hy = b.y - a.y, l2 = hx * hx + hy * hy;
                if (!(l2 > 0.0))
                    continue;
                double psi = 2.0 * atan(a.bulge);
                double k = cos(psi) / sin(psi);
                double cx = 0.5 * (a.x + b.x) - 0.5 * k * hy, cy = 0.5 * (a.y + b.y) + 0.5 * k * hx;
                double R = 0.5 * sqrt(l2) / fabs(sin(psi));
                double cr = hx * (x.y - a.y) - hy * (x.x - a.x);
                bool arcside = a.bulge > 0.0 ? cr < 0.0 : cr > 0.0;
                if (arcside && hypot(x.x - cx, x.y - cy) < R)
                    w += a.bulge > 0.0 ? 2.0 * MG_PI : -2.0 * MG_PI;
            }
        }
    }
    return lround(w / (2.0 * MG_PI)) != 0;
}

/* Distance from x to a segment without trigonometry, or HUGE_VAL when a bounding disc
 * proves it is not below `bound`. */
static double seg_dist_fast(mg_vertex a, mg_vertex b, mg_vec2 x, double bound)
{
    double hx = 0.5 * (b.x - a.x), hy = 0.5 * (b.y - a.y), h2 = hx * hx + hy * hy;
    double mx = a.x + hx, my = a.y + hy;
    double ex = x.x - mx, ey = x.y - my, e2 = ex * ex + ey * ey;
    double bu = a.bulge, b2 = bu * bu;
    double hl = sqrt(h2);
    double rho = fabs(bu) <= 1.0 ? hl : hl * ((b2 - 1.0) + (1.0 + b2)) / (2.0 * fabs(bu));
    if (bound < HUGE_VAL) {
        double lim = bound + rho;
        if (e2 > lim * lim)
            return HUGE_VAL;
    }
    if (!(h2 > 0.0))
        return sqrt((x.x - a.x) * (x.x - a.x) + (x.y - a.y) * (x.y - a.y));
    if (fabs(bu) < 1e-9) {
        double s = ((x.x - a.x) * hx + (x.y - a.y) * hy) / (2.0 * h2);
        s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
        double px = x.x - (a.x + 2.0 * s * hx), py = x.y - (a.y + 2.0 * s * hy);
        return sqrt(px * px + py * py);
    }
    double cot = (1.0 - b2) / (2.0 * bu);
    double cx = mx - cot * hy, cy = my + cot * hx;
    double R = hl * (1.0 + b2) / (2.0 * fabs(bu));
    double dx = x.x - cx, dy = x.y - cy, dl = sqrt(dx * dx + dy * dy);
    bool in_arc;
    if (dl > 0.0) {
        double qx = cx + R * dx / dl, qy = cy + R * dy / dl;
        double side = hx * (qy - a.y) - hy * (qx - a.x);
        in_arc = bu > 0.0 ? side <= 0.0 : side >= 0.0;
    } else {
        in_arc = true;
    }
    if (in_arc)
        return fabs(dl - R);
    double da = (x.x - a.x) * (x.x - a.x) + (x.y - a.y) * (x.y - a.y);
    double db = (x.x - b.x) * (x.x - b.x) + (x.y - b.y) * (x.y - b.y);
    return sqrt(fmin(da, db));
}

double oshape_sdf(const mg_shape *s, mg_vec2 x, owit *w)
{
    double best = HUGE_VAL;
    owit bw = {0, 0, 0.0, 1, 1.0};
    for (size_t li = 0; li < s->n; li++) {
        const mg_loop *l = &s->loops[li];
        for (size_t i = 0; i < l->n; i++) {
            double d = seg_dist_fast(l->v[i], l->v[(i + 1) % l->n], x, best);
            if (d < best) {
                best = d;
                bw.loop = li;
                bw.seg = i;
            }
        }
    }
    if (best == HUGE_VAL) {
        if (w)
            *w = bw;
        return HUGE_VAL;
    }
    const mg_loop *l = &s->loops[bw.loop];
    mg_vertex a = l->v[bw.seg], b = l->v[(bw.seg + 1) % l->n];
    double t;
    best = pseg_nearest(a, b, x, &t);
    bw.t = t;
    bw.vertex = (t <= 0.0 || t >= 1.0);
    if (!bw.vertex) {
        mg_vec2 p = pseg_point(a, b, t), n = pseg_normal(a, b, t);
        bw.sign = (x.x - p.x) * n.x + (x.y - p.y) * n.y >= 0.0 ? 1.0 : -1.0;
    } else {
        bw.sign = oshape_inside(s, x) ? -1.0 : 1.0;
    }
    if (w)
        *w = bw;
    return bw.sign * best;
}

double oshape_dist(const mg_shape *s, mg_vec2 x)
{
    double best = HUGE_VAL;
    for (size_t li = 0; li < s->n; li++) {
        const mg_loop *l = &s->loops[li];
        for (size_t i = 0; i < l->n; i++) {
            double d = seg_dist_fast(l->v[i], l->v[(i + 1) % l->n], x, best);
            if (d < best)
                best = d;
        }
    }
    return best;
}

dn owit_sdf_dual(const owit *w, const dseg *seg, dn x, dn y)
{
    dn px, py;
    dseg_point(seg, w->t, &px, &py);
    dn ex = dn_sub(x, px), ey = dn_sub(y, py);
    if (!w->vertex) {
        dn nx, ny;
        dseg_normal(seg, w->t, &nx, &ny);
        return dn_add(dn_mul(ex, nx), dn_mul(ey, ny));
    }
    return dn_scale(dn_hypot(ex, ey), w->sign);
}
