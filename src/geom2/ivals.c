/* 1D interval sets (sorted, disjoint, closed) and the exact intervals of a 2D line
 * inside a shape. */
#include "geom2/kernel.h"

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

mg_status mg_shape_line(const mg_shape *s, mg_vec2 p, mg_vec2 d, mg_ivals *out, mg_error *err)
{
    /* the prepared query's code over a linear scan: one allocation, no tree */
    mg_ivals_clear(out);
    gseg *g = NULL;
    size_t n = 0, cap = 0;
    mg_status st = gsegs_from_loops(s->loops, s->n, 0, &g, &n, &cap, err);
    if (st == MG_OK) {
        line_src src = {g, n, NULL, 0.0, {INFINITY, INFINITY, -INFINITY, -INFINITY}};
        for (size_t i = 0; i < n; i++) {
            const mg_bbox2 *b = &g[i].bb;
            src.bb.minx = b->minx < src.bb.minx ? b->minx : src.bb.minx;
            src.bb.miny = b->miny < src.bb.miny ? b->miny : src.bb.miny;
            src.bb.maxx = b->maxx > src.bb.maxx ? b->maxx : src.bb.maxx;
            src.bb.maxy = b->maxy > src.bb.maxy ? b->maxy : src.bb.maxy;
        }
        double S = MG_TOL_MIN_SCALE;
        if (n)
            S = fmax(S, fmax(fmax(src.bb.maxx - src.bb.minx, src.bb.maxy - src.bb.miny),
                             fmax(fmax(fabs(src.bb.minx), fabs(src.bb.maxx)),
                                  fmax(fabs(src.bb.miny), fabs(src.bb.maxy)))));
        src.tol = MG_TOL_REL * S;
        st = line_query(&src, p, d, -INFINITY, INFINITY, out, err);
    }
    free(g);
    return st;
}
