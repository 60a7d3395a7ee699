/* Normalisation of arbitrary loops (even-odd rule), booleans of two shapes and the
 * validity checker. All three run the arrangement engine; the classification of a
 * piece probes both of its sides with the even-odd parity of each operand. */
#include "geom2/kernel.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct bool_user {
    int nops; /* 1: even-odd normalisation; 2: boolean */
    mg_boolop op;
    double delta;
} bool_user;

static int bool_eval(mg_boolop op, int a, int b)
{
    switch (op) {
    case MG_BOOL_UNION: return a || b;
    case MG_BOOL_INTERSECTION: return a && b;
    case MG_BOOL_DIFFERENCE: return a && !b;
    case MG_BOOL_XOR: return a != b;
    }
    return 0;
}

static int bool_classify(const arr_ctx *A, const gseg *rep, const size_t *members, const int *dir,
                         size_t nmem, void *user)
{
    (void)members;
    (void)dir;
    (void)nmem;
    const bool_user *u = user;
    mg_vec2 L, R;
    int axis;
    arr_probes(rep, u->delta, &L, &R, &axis);
    int inl, inr;
    if (u->nops == 1) {
        inl = arr_parity(A, L, axis, 0);
        inr = arr_parity(A, R, axis, 0);
    } else {
        int la = arr_parity(A, L, axis, 0), lb = arr_parity(A, L, axis, 1);
        int ra = arr_parity(A, R, axis, 0), rb = arr_parity(A, R, axis, 1);
        inl = bool_eval(u->op, la, lb);
        inr = bool_eval(u->op, ra, rb);
    }
    if (inl && !inr)
        return 1;
    if (inr && !inl)
        return -1;
    return 0;
}

static double scale_of_segs(const gseg *g, size_t n)
{
    double S = 0;
    for (size_t i = 0; i < n; i++) {
        const mg_bbox2 *b = &g[i].bb;
        S = fmax(S, fmax(fmax(fabs(b->minx), fabs(b->maxx)), fmax(fabs(b->miny), fabs(b->maxy))));
    }
    return fmax(S, MG_TOL_MIN_SCALE);
}

mg_status mg_shape_from_loops(const mg_loop *loops, size_t n, mg_shape *out, mg_error *err)
{
    mg_shape r = {0};
    gseg *g = NULL;
    size_t ng = 0, cap = 0;
    mg_status st = gsegs_from_loops(loops, n, 0, &g, &ng, &cap, err);
    if (st == MG_OK) {
        double tol = MG_TOL_REL * scale_of_segs(g, ng);
        bool_user u = {1, MG_BOOL_UNION, MG_PROBE_FACTOR * tol};
        st = arr_run(g, ng, tol, bool_classify, &u, true, &r, err);
    }
    free(g);
    if (st != MG_OK)
        mg_shape_free(&r);
    *out = r; /* written last: out may alias the input's storage */
    return st;
}

mg_status mg_shape_boolean(const mg_shape *a, const mg_shape *b, mg_boolop op, mg_shape *out,
                           mg_error *err)
{
    if ((unsigned)op > MG_BOOL_XOR) {
        out->loops = NULL;
        out->n = 0;
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "unknown boolean operation");
    }
    mg_shape r = {0};
    gseg *g = NULL;
    size_t ng = 0, cap = 0;
    mg_status st = gsegs_from_loops(a->loops, a->n, 0, &g, &ng, &cap, err);
    if (st == MG_OK)
        st = gsegs_from_loops(b->loops, b->n, 1, &g, &ng, &cap, err);
    if (st == MG_OK) {
        double tol = MG_TOL_REL * scale_of_segs(g, ng);
        bool_user u = {2, op, MG_PROBE_FACTOR * tol};
        st = arr_run(g, ng, tol, bool_classify, &u, true, &r, err);
    }
    free(g);
    if (st != MG_OK)
        mg_shape_free(&r);
    *out = r; /* written last: out may alias an operand (the caller then owns both) */
    return st;
}

/* Nesting depth of loop i: how many other loops contain it. The sample point is a
 * segment midpoint of loop i that keeps clear of the other loops (loops may touch). */
static int loop_depth(const mg_shape *s, size_t i, double tol)
{
    const mg_loop *l = &s->loops[i];
    mg_vec2 best_m = {0, 0};
    double best_clear = -1.0;
    size_t step = l->n > 16 ? l->n / 16 : 1;
    for (size_t k = 0; k < l->n; k += step) {
        mg_vertex va = l->v[k], vb = l->v[(k + 1) % l->n];
        gseg g0;
        mg_vec2 pa = {va.x, va.y}, pb = {vb.x, vb.y};
        gseg_make(&g0, pa, pb, va.bulge);
        mg_vec2 m = gseg_point(&g0, 0.5);
        double clear = INFINITY;
        for (size_t j = 0; j < s->n && clear > best_clear; j++) {
            if (j == i)
                continue;
            mg_shape one = {(mg_loop *)&s->loops[j], 1};
            clear = fmin(clear, fabs(mg_shape_sdf(&one, m, NULL)));
        }
        if (clear > best_clear) {
            best_clear = clear;
            best_m = m;
        }
        if (best_clear > 100.0 * tol)
            break;
    }
    int depth = 0;
    for (size_t j = 0; j < s->n; j++) {
        if (j == i)
            continue;
        mg_shape one = {(mg_loop *)&s->loops[j], 1};
        if (mg_shape_contains(&one, best_m))
            depth++;
    }
    return depth;
}

/* Segments of a shape with every loop oriented by its nesting depth (outer CCW, holes
 * CW), assuming the loops do not cross. */
mg_status shape_oriented_segs(const mg_shape *s, int tag, gseg **out, size_t *n, size_t *cap,
                              mg_error *err)
{
    for (size_t i = 0; i < s->n; i++) {
        const mg_loop *l = &s->loops[i];
        if (l->n == 0)
            continue;
        double area = mg_loop_signed_area(l);
        if (area == 0.0)
            continue;
        int depth = loop_depth(s, i, MG_TOL_REL * mg_scale_of_loops(s->loops, s->n));
        bool want_ccw = (depth % 2) == 0;
        size_t n0 = *n;
        mg_status st = gsegs_from_loops(l, 1, tag, out, n, cap, err);
        if (st != MG_OK)
            return st;
        for (size_t q = n0; q < *n; q++)
            (*out)[q].loop = (int)i;
        if ((area > 0) != want_ccw) {
            /* reverse the segments just added */
            gseg *g = *out;
            size_t k = *n - n0;
            for (size_t q = 0; q < k / 2; q++) {
                gseg t = g[n0 + q];
                g[n0 + q] = g[n0 + k - 1 - q];
                g[n0 + k - 1 - q] = t;
            }
            for (size_t q = n0; q < *n; q++) {
                mg_vec2 a = g[q].b, b = g[q].a;
                gseg_make(&g[q], a, b, -g[q].bulge);
                g[q].tag = tag;
                g[q].loop = (int)i;
            }
        }
    }
    return MG_OK;
}

static bool why_set(char *why, size_t cap, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static bool why_set(char *why, size_t cap, const char *fmt, ...)
{
    if (why && cap) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(why, cap, fmt, ap);
        va_end(ap);
    }
    return false;
}

typedef struct sweep_i {
    double minx;
    size_t i;
} sweep_i;

static int cmp_sweep_i(const void *a, const void *b)
{
    const sweep_i *x = a, *y = b;
    if (x->minx != y->minx)
        return x->minx < y->minx ? -1 : 1;
    return x->i < y->i ? -1 : (x->i > y->i);
}

bool mg_shape_is_valid(const mg_shape *s, double tol, char *why, size_t whycap)
{
    if (why && whycap)
        why[0] = '\0';
    if (!s)
        return why_set(why, whycap, "null shape");
    double S = mg_scale_of_loops(s->loops, s->n);
    if (!(tol > 0))
        tol = MG_TOL_REL * S;
    size_t total = 0;
    for (size_t i = 0; i < s->n; i++) {
        const mg_loop *l = &s->loops[i];
        if (l->n < 2)
            return why_set(why, whycap, "loop %zu has %zu vertices", i, l->n);
        for (size_t k = 0; k < l->n; k++) {
            mg_vertex a = l->v[k], b = l->v[(k + 1) % l->n];
            if (!isfinite(a.x) || !isfinite(a.y) || !isfinite(a.bulge))
                return why_set(why, whycap, "loop %zu vertex %zu is not finite", i, k);
            if (fabs(a.bulge) > 1.0 + 1e-12)
                return why_set(why, whycap, "loop %zu vertex %zu has |bulge| > 1", i, k);
            if (hypot(b.x - a.x, b.y - a.y) <= tol)
                return why_set(why, whycap, "loop %zu segment %zu has zero length", i, k);
        }
        total += l->n;
    }
    /* crossings: any intersection point interior to both segments that is not a
     * tangency, and overlapping spans */
    gseg *g = NULL;
    size_t ng = 0, cap = 0;
    if (gsegs_from_loops(s->loops, s->n, 0, &g, &ng, &cap, NULL) != MG_OK) {
        free(g);
        return why_set(why, whycap, "out of memory");
    }
    (void)total;
    sweep_i *sw = malloc((ng + 1) * sizeof *sw);
    if (!sw) {
        free(g);
        return why_set(why, whycap, "out of memory");
    }
    for (size_t i = 0; i < ng; i++) {
        sw[i].minx = g[i].bb.minx;
        sw[i].i = i;
    }
    qsort(sw, ng, sizeof *sw, cmp_sweep_i);
    bool ok = true;
    for (size_t ii = 0; ii < ng && ok; ii++) {
        const gseg *a = &g[sw[ii].i];
        for (size_t jj = ii + 1; jj < ng && sw[jj].minx <= a->bb.maxx + tol && ok; jj++) {
            const gseg *b = &g[sw[jj].i];
            if (b->bb.miny > a->bb.maxy + tol || b->bb.maxy < a->bb.miny - tol)
                continue;
            mg_vec2 pt[8];
            int np = gseg_intersect(a, b, tol, pt);
            for (int k = 0; k < np; k++) {
                double ta = gseg_param(a, pt[k], 2 * tol), tb = gseg_param(b, pt[k], 2 * tol);
                double la = gseg_length(a), lb = gseg_length(b);
                bool ia = ta * la > tol && (1 - ta) * la > tol;
                bool ib = tb * lb > tol && (1 - tb) * lb > tol;
                if (!(ia && ib))
                    continue;
                /* transversal? compare tangents */
                mg_vec2 t1 = gseg_tangent(a, ta), t2 = gseg_tangent(b, tb);
                double cr = fabs(t1.x * t2.y - t1.y * t2.x);
                if (cr > 1e-6) {
                    ok = why_set(why, whycap, "segments cross at (%.9g, %.9g)", pt[k].x, pt[k].y);
                    break;
                }
                /* tangent contact of two arcs/lines: check they do not overlap */
                mg_vec2 qa = gseg_point(a, fmin(1.0, ta + 1e-3)), qb;
                (void)qb;
                if (gseg_dist(b, qa, NULL) <= tol && gseg_dist(b, gseg_point(a, fmax(0.0, ta - 1e-3)), NULL) <= tol) {
                    ok = why_set(why, whycap, "overlapping segments near (%.9g, %.9g)", pt[k].x, pt[k].y);
                    break;
                }
            }
            /* overlapping spans: between two contact points, a runs along b */
            for (int i1 = 0; ok && i1 < np; i1++)
                for (int i2 = i1 + 1; ok && i2 < np; i2++) {
                    double t1 = gseg_param(a, pt[i1], 2 * tol), t2 = gseg_param(a, pt[i2], 2 * tol);
                    if (t1 < 0 || t2 < 0 || fabs(t1 - t2) * gseg_length(a) <= 4 * tol)
                        continue;
                    mg_vec2 mid = gseg_point(a, 0.5 * (t1 + t2));
                    if (gseg_dist(b, mid, NULL) <= 2 * tol)
                        ok = why_set(why, whycap, "overlapping segments near (%.9g, %.9g)", mid.x, mid.y);
                }
        }
    }
    free(sw);
    free(g);
    if (!ok)
        return false;
    /* orientation against nesting depth */
    for (size_t i = 0; i < s->n; i++) {
        const mg_loop *l = &s->loops[i];
        double area = mg_loop_signed_area(l);
        if (fabs(area) <= tol * mg_loop_perimeter(l) * 0.5)
            return why_set(why, whycap, "loop %zu has no area", i);
        int depth = loop_depth(s, i, tol);
        if ((depth % 2 == 0) != (area > 0))
            return why_set(why, whycap, "loop %zu (nesting depth %d) is %s", i, depth,
                           area > 0 ? "counter-clockwise, should be clockwise"
                                    : "clockwise, should be counter-clockwise");
    }
    return true;
}
