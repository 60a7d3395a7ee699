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

/* Near-tangent rule (#20): a piece may run within 2 delta of a piece it does not
 * coincide with (an arc leaving a line tangentially, two arcs almost touching), and a
 * probe at delta would then land beyond that piece, on its other side: the piece was
 * classified from a region it does not bound and the result lost whole loops (a
 * kanawa-tsugi tab 3 mm from a face lost its section). Such a piece bounds a sliver
 * that widens toward one of its ends (it would have been split and grouped with the
 * other piece if the ends were within tol of it), so the probe goes where the
 * clearance c is largest among a few points of the piece and sits at c / 2, inside the
 * disc of radius c that no other piece enters (floored at tol / 100, 1e4 roundings
 * away from the curve). */
static double probe_place(const arr_ctx *A, const gseg *rep, const size_t *members, size_t nmem, double delta,
                          double *t)
{
    static const double ts[] = {0.5, 0.75, 0.25, 0.875, 0.125, 0.96875, 0.03125};
    double best = -1;
    for (size_t k = 0; k < sizeof ts / sizeof *ts; k++) {
        double c = pgrid_clearance(&A->parity, mg_seg_point(rep, ts[k]), 2 * delta, members, nmem);
        if (c > best) {
            best = c;
            *t = ts[k];
        }
        if (c >= 2 * delta)
            return delta;
    }
    return fmax(0.5 * best, 0.01 * A->tol);
}

static int bool_classify(const arr_ctx *A, const gseg *rep, const size_t *members, const int *dir,
                         size_t nmem, void *user)
{
    (void)dir;
    const bool_user *u = user;
    mg_vec2 L, R;
    int axis;
    double t = 0.5, delta = probe_place(A, rep, members, nmem, u->delta, &t);
    arr_probes(rep, t, delta, &L, &R, &axis);
    const mg_vec2 pt[2] = {L, R};
    int in[2][2]; /* [side][operand] */
    arr_parity2(A, pt, axis, in);
    int inl = in[0][0], inr = in[1][0];
    if (u->nops != 1) {
        inl = bool_eval(u->op, in[0][0], in[0][1]);
        inr = bool_eval(u->op, in[1][0], in[1][1]);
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

/* ---- the normality certificate: input that is already a normal shape skips the
 * arrangement (it would return the same loops) ---- */

bool loops_depth_parity(const gseg *g, size_t ng, const bvh *t, double tol, size_t nloops,
                        unsigned char *odd)
{
    bool all = true;
    for (size_t k = 0; k < ng;) {
        size_t e = k;
        while (e < ng && g[e].loop == g[k].loop)
            e++;
        /* a segment midpoint clear of the other loops (loops may touch) */
        size_t step = (e - k) > 8 ? (e - k) / 8 : 1, pick = k;
        bool clear = false;
        for (size_t q = k; q < e && !clear; q += step) {
            pick = q;
            clear = !bvh_any_within_skip(t, mg_seg_point(&g[q], 0.5), MG_PROBE_FACTOR * tol, g[q].loop);
        }
        all = all && clear;
        if ((size_t)g[k].loop < nloops)
            odd[g[k].loop] = (unsigned char)bvh_parity_skip(t, mg_seg_point(&g[pick], 0.5), -1, -1, g[k].loop);
        k = e;
    }
    return all;
}

typedef struct cert_ctx {
    const gseg *g;
    const size_t *first, *last; /* per loop: index range of its segments in g */
    double tol;
} cert_ctx;

/* Non-zero if segments i < j meet anywhere but at the vertices they share. */
static int cert_pair(size_t i, size_t j, void *user)
{
    const cert_ctx *c = user;
    const gseg *a = &c->g[i], *b = &c->g[j];
    mg_vec2 pt[8];
    int np = gseg_intersect(a, b, c->tol, pt);
    if (np == 0)
        return 0;
    bool same = a->loop == b->loop;
    size_t f = same ? c->first[a->loop] : 0, l = same ? c->last[a->loop] : 0;
    bool next = same && j == i + 1, wrap = same && i == f && j == l;
    double t2 = 4.0 * c->tol * c->tol;
    for (int k = 0; k < np; k++) {
        double d1 = next ? hypot(pt[k].x - a->b.x, pt[k].y - a->b.y) : INFINITY;
        double d2 = wrap ? hypot(pt[k].x - a->a.x, pt[k].y - a->a.y) : INFINITY;
        if (!(d1 * d1 <= t2 || d2 * d2 <= t2))
            return 1;
    }
    return 0;
}

/* The loops' segments g (from gsegs_from_loops) are a normal shape up to orientation:
 * every vertex kept as a segment (no zero-length or flat-arc or split segment), no
 * sliver loop, no two segments meeting but at their shared vertex, every loop with a
 * point clear of the others. *rev[i] = 1 where loop i must be reversed. */
static bool normal_certificate(const mg_loop *loops, size_t n, const gseg *g, size_t ng, double tol,
                               unsigned char *rev, mg_error *err, mg_status *st)
{
    *st = MG_OK;
    size_t *first = malloc((n + 1) * sizeof *first), *last = malloc((n + 1) * sizeof *last);
    unsigned char *odd = calloc(n + 1, 1);
    bvh t = {0};
    bool ok = first && last && odd;
    if (!ok)
        *st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    size_t k = 0;
    for (size_t li = 0; ok && li < n; li++) {
        const mg_loop *L = &loops[li];
        first[li] = k;
        ok = L->n >= 2 && k + L->n <= ng;
        for (size_t i = 0; ok && i < L->n; i++, k++) {
            const mg_vertex *v = &L->v[i], *w = &L->v[(i + 1) % L->n];
            ok = g[k].loop == (int)li && g[k].bulge == v->bulge && hypot(w->x - v->x, w->y - v->y) > tol;
        }
        last[li] = k - 1;
        double area = mg_loop_signed_area(L);
        ok = ok && fabs(area) > 0.5 * MG_PROBE_FACTOR * tol * mg_loop_perimeter(L);
        if (ok)
            rev[li] = area < 0; /* for now: counter-clockwise; depth below */
    }
    ok = ok && k == ng;
    if (ok && (*st = bvh_build(&t, g, ng, err)) != MG_OK)
        ok = false;
    if (ok) {
        cert_ctx c = {g, first, last, tol};
        ok = bvh_pairs(&t, tol, cert_pair, &c) == 0;
    }
    ok = ok && loops_depth_parity(g, ng, &t, tol, n, odd);
    for (size_t li = 0; ok && li < n; li++)
        rev[li] = (unsigned char)(rev[li] != odd[li]);
    bvh_free(&t);
    free(first);
    free(last);
    free(odd);
    return ok && *st == MG_OK;
}

/* Reverse a loop in place: the bulge of each segment moves with it and changes sign. */
static void reverse_loop(mg_loop *l)
{
    size_t n = l->n;
    if (n < 2)
        return;
    double b0 = l->v[n - 1].bulge;
    for (size_t i = n - 1; i > 0; i--)
        l->v[i].bulge = -l->v[i - 1].bulge;
    l->v[0].bulge = -b0;
    /* segment i (v[i] -> v[i+1]) now carries -bulge of old segment i-1: reversing the
     * order of v[1..n-1] makes it the reversed old segment */
    for (size_t i = 1, j = n - 1; i < j; i++, j--) {
        mg_vertex t = l->v[i];
        l->v[i] = l->v[j];
        l->v[j] = t;
    }
}

/* Copy the certified loops into out, oriented and simplified like arrangement output. */
static mg_status copy_normal(const mg_loop *loops, size_t n, const unsigned char *rev, double tol,
                             mg_shape *out, mg_error *err)
{
    for (size_t li = 0; li < n; li++) {
        mg_loop l;
        mg_status st = mg_loop_copy(&l, &loops[li], err);
        if (st != MG_OK)
            return st;
        if (rev[li])
            reverse_loop(&l);
        l.n = arr_simplify_loop(l.v, l.n, tol);
        st = mg_shape_add_loop(out, &l, err);
        mg_loop_free(&l);
        if (st != MG_OK)
            return st;
    }
    return MG_OK;
}

mg_status mg_shape_from_loops(const mg_loop *loops, size_t n, mg_shape *out, mg_error *err)
{
    mg_shape r = {0};
    gseg *g = NULL;
    size_t ng = 0, cap = 0;
    unsigned char *rev = NULL;
    mg_status st = gsegs_from_loops(loops, n, 0, &g, &ng, &cap, err);
    if (st == MG_OK) {
        double tol = MG_TOL_REL * scale_of_segs(g, ng);
        rev = malloc(n + 1);
        if (!rev)
            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        if (st == MG_OK && normal_certificate(loops, n, g, ng, tol, rev, err, &st)) {
            st = copy_normal(loops, n, rev, tol, &r, err);
        } else if (st == MG_OK) {
            bool_user u = {1, MG_BOOL_UNION, MG_PROBE_FACTOR * tol};
            st = arr_run(g, ng, tol, bool_classify, &u, true, &r, err);
        }
    }
    free(rev);
    free(g);
    if (st != MG_OK)
        mg_shape_free(&r);
    *out = r; /* written last: out may alias the input's storage */
    return st;
}

/* The result of a boolean with an empty operand, or of operands whose boxes are apart
 * by more than the tolerance, without an arrangement: 0 if not such a case. */
static int bool_fast(const mg_shape *a, const mg_shape *b, mg_boolop op, mg_shape *r, mg_error *err,
                     mg_status *st)
{
    bool ea = a->n == 0, eb = b->n == 0;
    if (!ea && !eb) {
        mg_bbox2 ba = mg_shape_bbox(a), bb = mg_shape_bbox(b);
        double S = fmax(g2_scale_of_loops(a->loops, a->n), g2_scale_of_loops(b->loops, b->n));
        double gap = 4.0 * MG_TOL_REL * S;
        if (ba.maxx + gap >= bb.minx && bb.maxx + gap >= ba.minx && ba.maxy + gap >= bb.miny &&
            bb.maxy + gap >= ba.miny)
            return 0;
    }
    bool keep_a = op != MG_BOOL_INTERSECTION && !ea;
    bool keep_b = (op == MG_BOOL_UNION || op == MG_BOOL_XOR) && !eb;
    *st = MG_OK;
    if (keep_a)
        *st = mg_shape_from_loops(a->loops, a->n, r, err);
    if (*st == MG_OK && keep_b) {
        mg_shape nb = {0};
        *st = mg_shape_from_loops(b->loops, b->n, &nb, err);
        for (size_t i = 0; *st == MG_OK && i < nb.n; i++)
            *st = mg_shape_add_loop(r, &nb.loops[i], err);
        mg_shape_free(&nb);
    }
    return 1;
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
    mg_status st = MG_OK;
    if (!bool_fast(a, b, op, &r, err, &st)) {
        st = gsegs_from_loops(a->loops, a->n, 0, &g, &ng, &cap, err);
        if (st == MG_OK)
            st = gsegs_from_loops(b->loops, b->n, 1, &g, &ng, &cap, err);
        if (st == MG_OK) {
            double tol = MG_TOL_REL * scale_of_segs(g, ng);
            bool_user u = {2, op, MG_PROBE_FACTOR * tol};
            st = arr_run(g, ng, tol, bool_classify, &u, true, &r, err);
        }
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
        mg_seg_make(&g0, pa, pb, va.bulge);
        mg_vec2 m = mg_seg_point(&g0, 0.5);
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
 * CW), assuming the loops do not cross. The depth parities come from ray crossings in a
 * tree over all segments (O(n log n) in all). */
mg_status shape_oriented_segs(const mg_shape *s, int tag, double S, gseg **out, size_t *n, size_t *cap,
                              bvh *tree, mg_error *err)
{
    if (tree)
        *tree = (bvh){0};
    size_t n0 = *n;
    mg_status st = gsegs_from_loops(s->loops, s->n, tag, out, n, cap, err);
    if (st != MG_OK || *n == n0)
        return st;
    unsigned char *odd = calloc(s->n + 1, 1);
    double *area = malloc((s->n + 1) * sizeof *area);
    bvh t = {0};
    if (!odd || !area) {
        free(odd);
        free(area);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    for (size_t i = 0; i < s->n; i++)
        area[i] = mg_loop_signed_area(&s->loops[i]);
    /* loops without area take no part */
    size_t m = n0;
    for (size_t k = n0; k < *n; k++)
        if (area[(*out)[k].loop] != 0.0)
            (*out)[m++] = (*out)[k];
    *n = m;
    gseg *g = *out + n0;
    size_t ng = *n - n0;
    /* one loop is at depth 0: no tree needed unless the caller wants it */
    bool one_loop = ng == 0 || g[0].loop == g[ng - 1].loop;
    if (tree || !one_loop) {
        st = bvh_build(&t, g, ng, err);
        if (st == MG_OK)
            (void)loops_depth_parity(g, ng, &t, MG_TOL_REL * S, s->n, odd);
    }
    /* per segment: its index after the reversals below (the tree is kept for the
     * caller: reversing a loop permutes its segments but keeps every node's set) */
    size_t *map = tree && st == MG_OK ? malloc((ng + 1) * sizeof *map) : NULL;
    if (tree && st == MG_OK && !map)
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    for (size_t k = 0; map && k < ng; k++)
        map[k] = k;
    for (size_t k = 0; st == MG_OK && k < ng;) {
        size_t e = k;
        int li = g[k].loop;
        while (e < ng && g[e].loop == li)
            e++;
        bool want_ccw = !odd[li];
        if ((area[li] > 0) != want_ccw) {
            /* reverse the loop's segments */
            for (size_t q = k; map && q < e; q++)
                map[q] = k + e - 1 - q;
            for (size_t q = 0; q < (e - k) / 2; q++) {
                gseg x = g[k + q];
                g[k + q] = g[e - 1 - q];
                g[e - 1 - q] = x;
            }
            for (size_t q = k; q < e; q++) {
                mg_vec2 a = g[q].b, b = g[q].a;
                mg_seg_make(&g[q], a, b, -g[q].bulge);
                g[q].tag = tag;
                g[q].loop = li;
            }
        }
        k = e;
    }
    if (map) {
        for (size_t i = 0; i < t.nsegs; i++)
            t.idx[i] = (int32_t)map[t.idx[i]];
        *tree = t;
        t = (bvh){0};
    }
    bvh_free(&t);
    free(map);
    free(odd);
    free(area);
    return st;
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
    double S = g2_scale_of_loops(s->loops, s->n);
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
                double la = mg_seg_length(a), lb = mg_seg_length(b);
                bool ia = ta * la > tol && (1 - ta) * la > tol;
                bool ib = tb * lb > tol && (1 - tb) * lb > tol;
                if (!(ia && ib))
                    continue;
                /* transversal? compare tangents */
                mg_vec2 t1 = mg_seg_tangent(a, ta), t2 = mg_seg_tangent(b, tb);
                double cr = fabs(t1.x * t2.y - t1.y * t2.x);
                if (cr > 1e-6) {
                    ok = why_set(why, whycap, "segments cross at (%.9g, %.9g)", pt[k].x, pt[k].y);
                    break;
                }
                /* tangent contact of two arcs/lines: check they do not overlap */
                mg_vec2 qa = mg_seg_point(a, fmin(1.0, ta + 1e-3)), qb;
                (void)qb;
                if (mg_seg_nearest(b, qa, NULL) <= tol && mg_seg_nearest(b, mg_seg_point(a, fmax(0.0, ta - 1e-3)), NULL) <= tol) {
                    ok = why_set(why, whycap, "overlapping segments near (%.9g, %.9g)", pt[k].x, pt[k].y);
                    break;
                }
            }
            /* overlapping spans: between two contact points, a runs along b */
            for (int i1 = 0; ok && i1 < np; i1++)
                for (int i2 = i1 + 1; ok && i2 < np; i2++) {
                    double t1 = gseg_param(a, pt[i1], 2 * tol), t2 = gseg_param(a, pt[i2], 2 * tol);
                    if (t1 < 0 || t2 < 0 || fabs(t1 - t2) * mg_seg_length(a) <= 4 * tol)
                        continue;
                    mg_vec2 mid = mg_seg_point(a, 0.5 * (t1 + t2));
                    if (mg_seg_nearest(b, mid, NULL) <= 2 * tol)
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
