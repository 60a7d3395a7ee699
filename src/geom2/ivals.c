/* 1D interval sets (sorted, disjoint, closed) and the exact intervals of a 2D line
 * inside a shape. */
#include "kernel.h"

#include <math.h>
#include <stdlib.h>

/* ---------------------------------------------------------------- intervals */

void mg_ivals_free(mg_ivals *s)
{
    if (!s)
        return;
    free(s->t);
    s->t = NULL;
    s->n = s->cap = 0;
}

mg_status mg_ivals_push(mg_ivals *s, double a, double b, mg_error *err)
{
    if (!(b >= a))
        return MG_OK;
    if (s->n > 0 && a <= s->t[2 * s->n - 1]) { /* touching or overlapping the last one */
        if (b > s->t[2 * s->n - 1])
            s->t[2 * s->n - 1] = b;
        return MG_OK;
    }
    if (s->n == s->cap) {
        size_t nc = s->cap ? 2 * s->cap : 8;
        double *nt = realloc(s->t, 2 * nc * sizeof *nt);
        if (!nt)
            return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (intervals)");
        s->t = nt;
        s->cap = nc;
    }
    s->t[2 * s->n] = a;
    s->t[2 * s->n + 1] = b;
    s->n++;
    return MG_OK;
}

mg_status mg_ivals_copy(const mg_ivals *a, mg_ivals *out, mg_error *err)
{
    mg_ivals_clear(out);
    for (size_t i = 0; i < a->n; i++) {
        mg_status st = mg_ivals_push(out, a->t[2 * i], a->t[2 * i + 1], err);
        if (st)
            return st;
    }
    return MG_OK;
}

/* Sweep over the end points of both sets; membership as a predicate of (in a, in b). */
mg_status mg_ivals_combine(const mg_ivals *a, const mg_ivals *b, mg_ivop op, mg_ivals *out, mg_error *err)
{
    mg_ivals_clear(out);
    size_t i = 0, k = 0; /* indices into the 2n end point arrays */
    size_t na = 2 * a->n, nb = 2 * b->n;
    bool ina = false, inb = false, inside = false;
    double start = 0;
    while (i < na || k < nb) {
        double ta = i < na ? a->t[i] : INFINITY;
        double tb = k < nb ? b->t[k] : INFINITY;
        double t = ta < tb ? ta : tb;
        /* process every event at t: starts before ends so that touching closed intervals
         * merge (points where both are on the boundary do not matter for measures) */
        while (i < na && a->t[i] == t) {
            ina = (i % 2) == 0;
            i++;
        }
        while (k < nb && b->t[k] == t) {
            inb = (k % 2) == 0;
            k++;
        }
        bool now;
        switch (op) {
        case MG_IV_UNION: now = ina || inb; break;
        case MG_IV_INTER: now = ina && inb; break;
        case MG_IV_DIFF: now = ina && !inb; break;
        default: now = ina != inb; break;
        }
        if (now && !inside) {
            start = t;
            inside = true;
        } else if (!now && inside) {
            mg_status st = mg_ivals_push(out, start, t, err);
            if (st)
                return st;
            inside = false;
        }
    }
    return MG_OK;
}

mg_status mg_ivals_atleast2(const mg_ivals *const *sets, size_t n, mg_ivals *out, mg_error *err)
{
    mg_ivals_clear(out);
    if (n < 2)
        return MG_OK;
    size_t *pos = calloc(n, sizeof *pos);
    if (!pos)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    int depth = 0;
    bool inside = false;
    double start = 0;
    mg_status st = MG_OK;
    for (;;) {
        double t = INFINITY;
        for (size_t s = 0; s < n; s++)
            if (pos[s] < 2 * sets[s]->n && sets[s]->t[pos[s]] < t)
                t = sets[s]->t[pos[s]];
        if (t == INFINITY)
            break;
        for (size_t s = 0; s < n; s++)
            while (pos[s] < 2 * sets[s]->n && sets[s]->t[pos[s]] == t) {
                depth += (pos[s] % 2) == 0 ? 1 : -1;
                pos[s]++;
            }
        bool now = depth >= 2;
        if (now && !inside) {
            start = t;
            inside = true;
        } else if (!now && inside) {
            st = mg_ivals_push(out, start, t, err);
            if (st)
                break;
            inside = false;
        }
    }
    free(pos);
    return st;
}

double mg_ivals_length(const mg_ivals *s)
{
    double L = 0;
    for (size_t i = 0; i < s->n; i++)
        L += s->t[2 * i + 1] - s->t[2 * i];
    return L;
}

/* ---------------------------------------------------------------- 2D line vs shape */

static bool angle_on_arc(double ang, double a0, double sweep, double eps)
{
    double rel = sweep >= 0 ? ang - a0 : a0 - ang;
    rel = fmod(rel, 2 * MG_PI);
    if (rel < 0)
        rel += 2 * MG_PI;
    double s = fabs(sweep);
    return rel <= s + eps || rel >= 2 * MG_PI - eps;
}


static int ivals_cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : (x > y ? 1 : 0);
}

mg_status mg_shape_line(const mg_shape *s, mg_vec2 p, mg_vec2 d, mg_ivals *out, mg_error *err)
{
    mg_ivals_clear(out);
    double dd = d.x * d.x + d.y * d.y;
    if (!(dd > 0))
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "zero line direction");
    size_t nseg = 0;
    for (size_t l = 0; l < s->n; l++)
        nseg += s->loops[l].n;
    if (nseg == 0)
        return MG_OK;
    size_t cap = 2 * nseg + 4, nt = 0;
    double stackbuf[64];
    double *ts = cap <= 64 ? stackbuf : malloc(cap * sizeof *ts);
    if (!ts)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    double dlen = sqrt(dd);
    for (size_t l = 0; l < s->n; l++) {
        const mg_loop *lp = &s->loops[l];
        for (size_t i = 0; i < lp->n; i++) {
            mg_vertex a = lp->v[i], b = lp->v[(i + 1) % lp->n];
            mg_arc arc;
            if (a.bulge != 0 && mg_seg_arc(a, b, &arc)) {
                double ox = p.x - arc.c.x, oy = p.y - arc.c.y;
                double B = 2 * (d.x * ox + d.y * oy), C = ox * ox + oy * oy - arc.r * arc.r;
                double disc = B * B - 4 * dd * C;
                if (disc < -1e-12 * (B * B + fabs(4 * dd * C)))
                    continue;
                if (disc < 0)
                    disc = 0;
                double sq = sqrt(disc);
                double roots[2] = {(-B - sq) / (2 * dd), (-B + sq) / (2 * dd)};
                const double eps = 1e-9;
                for (int k = 0; k < (sq > 0 ? 2 : 1); k++) {
                    double qx = p.x + roots[k] * d.x - arc.c.x, qy = p.y + roots[k] * d.y - arc.c.y;
                    if (angle_on_arc(atan2(qy, qx), arc.a0, arc.sweep, eps))
                        ts[nt++] = roots[k];
                }
            } else {
                double ex = b.x - a.x, ey = b.y - a.y;
                double den = d.x * ey - d.y * ex;
                double apx = a.x - p.x, apy = a.y - p.y;
                double elen = sqrt(ex * ex + ey * ey);
                if (fabs(den) <= 1e-14 * dlen * elen) {
                    /* parallel: if collinear, its end points are breakpoints */
                    double dist = fabs(apx * d.y - apy * d.x) / dlen;
                    if (dist <= 1e-12 * (1 + fabs(a.x) + fabs(a.y))) {
                        ts[nt++] = (apx * d.x + apy * d.y) / dd;
                        ts[nt++] = ((b.x - p.x) * d.x + (b.y - p.y) * d.y) / dd;
                    }
                    continue;
                }
                double t = (apx * ey - apy * ex) / den;
                double u = (apx * d.y - apy * d.x) / den;
                if (u >= -1e-12 && u <= 1 + 1e-12)
                    ts[nt++] = t;
            }
        }
    }
    mg_status st = MG_OK;
    if (nt >= 2) {
        qsort(ts, nt, sizeof *ts, ivals_cmp_double);
        for (size_t i = 0; i + 1 < nt; i++) {
            double a = ts[i], b = ts[i + 1];
            if (b - a <= 1e-13 * (1 + fabs(a)))
                continue;
            double m = 0.5 * (a + b);
            mg_vec2 q = {p.x + m * d.x, p.y + m * d.y};
            if (mg_shape_contains(s, q)) {
                st = mg_ivals_push(out, a, b, err);
                if (st)
                    break;
            }
        }
    }
    if (ts != stackbuf)
        free(ts);
    return st;
}

