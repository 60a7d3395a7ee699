/* Prepared queries (mg_shape_index: contains, sdf, nearest, line) and the segment API
 * (mg_seg_*) against the unprepared kernel functions and against this file's own
 * brute-force oracle (ray crossings with its own circle and angle arithmetic) at random
 * points and lines on random shapes with arcs and holes, plus boundary cases with
 * closed-form answers: points on edges, lines along edges, through vertices, tangent
 * to arcs. Also the fast paths of mg_shape_boolean (empty operand, disjoint boxes). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "testutil.h"
#include "geomtest.h"

#include "migumi/geom2.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PI MG_PI

/* ---- the oracle: even-odd membership by crossings of the ray +x, computed here ---- */
static int seg_crossings(mg_vertex a, mg_vertex b, mg_vec2 p)
{
    mg_arc arc;
    if (!mg_seg_arc(a, b, &arc)) {
        if ((a.y > p.y) == (b.y > p.y))
            return 0;
        double x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
        return x > p.x;
    }
    double h = p.y - arc.c.y;
    if (fabs(h) >= arc.r)
        return 0;
    double w = sqrt(arc.r * arc.r - h * h);
    int n = 0;
    for (int k = -1; k <= 1; k += 2) {
        double x = arc.c.x + k * w;
        if (x > p.x && mg_test_on_sweep(atan2(h, k * w), arc.a0, arc.sweep))
            n++;
    }
    return n;
}

static bool oracle_inside(const mg_shape *s, mg_vec2 p)
{
    int n = 0;
    for (size_t li = 0; li < s->n; li++)
        for (size_t i = 0; i < s->loops[li].n; i++)
            n += seg_crossings(s->loops[li].v[i], s->loops[li].v[(i + 1) % s->loops[li].n], p);
    return n & 1;
}

/* ---- random shapes: a star with arcs, maybe a hole, normalised ---- */
static double U(mg_rng *g, double lo, double hi) { return mg_rng_uniform(g, lo, hi); }

static void star(mg_rng *g, mg_vertex *v, size_t n, double cx, double cy, double R, bool cw)
{
    double a0 = U(g, 0, 2 * PI);
    for (size_t i = 0; i < n; i++) {
        double ang = a0 + (cw ? -1.0 : 1.0) * 2 * PI * ((double)i + U(g, -0.3, 0.3)) / (double)n;
        double r = R * U(g, 0.5, 1.0);
        v[i].x = cx + r * cos(ang);
        v[i].y = cy + r * sin(ang);
        v[i].bulge = U(g, 0, 1) < 0.5 ? U(g, -0.3, 0.3) : 0.0;
    }
}

static void random_shape(mg_rng *g, mg_shape *out, double *scale)
{
    double k = exp(U(g, log(0.1), log(1000.0)));
    mg_vertex v[40];
    mg_loop loops[2];
    size_t n = 3 + (size_t)U(g, 0, 30);
    double cx = U(g, -2, 2) * k, cy = U(g, -2, 2) * k;
    star(g, v, n, cx, cy, 10 * k, false);
    loops[0].v = v;
    loops[0].n = n;
    size_t nl = 1;
    if (U(g, 0, 1) < 0.5) { /* a hole round the same centre (even-odd: either orientation) */
        star(g, v + n, 6, cx, cy, 3 * k, true);
        loops[1].v = v + n;
        loops[1].n = 6;
        nl = 2;
    }
    assert_int_equal(mg_shape_from_loops(loops, nl, out, NULL), MG_OK);
    *scale = 12 * k;
}

/* A random shape and its index. */
static mg_shape_index *prepared(mg_rng *g, mg_shape *S, double *sc)
{
    S->loops = NULL;
    S->n = 0;
    random_shape(g, S, sc);
    mg_shape_index *ix = NULL;
    assert_int_equal(mg_shape_index_new(S, &ix, NULL), MG_OK);
    return ix;
}

static size_t failures;
static void bad(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static void bad(const char *fmt, ...)
{
    if (++failures > 8)
        return;
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "FAILED: ");
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, "\n");
    va_end(ap);
}

static bool in_ivals(const mg_ivals *iv, double t)
{
    for (size_t i = 0; i < iv->n; i++)
        if (t >= iv->t[2 * i] && t <= iv->t[2 * i + 1])
            return true;
    return false;
}

/* ---- random points ---- */
static void test_points(void **state)
{
    (void)state;
    failures = 0;
    mg_rng g = {4242};
    size_t checks = 0;
    for (int si = 0; si < 200; si++) {
        mg_shape S;
        double sc;
        mg_shape_index *ix = prepared(&g, &S, &sc);
        double tol = mg_shape_index_tol(ix);
        mg_bbox2 bb = mg_shape_index_bbox(ix), sb = mg_shape_bbox(&S);
        if (fabs(bb.minx - sb.minx) > tol || fabs(bb.maxy - sb.maxy) > tol)
            bad("shape %d: index bbox differs from mg_shape_bbox", si);
        if (mg_shape_index_shape(ix)->n != S.n)
            bad("shape %d: the indexed shape has %zu loops, not %zu", si, mg_shape_index_shape(ix)->n, S.n);
        for (int k = 0; k < 200; k++, checks++) {
            mg_vec2 p = {U(&g, sb.minx - 0.1 * sc, sb.maxx + 0.1 * sc), U(&g, sb.miny - 0.1 * sc, sb.maxy + 0.1 * sc)};
            mg_vec2 gr0, gr1, q, nrm;
            double d0 = mg_shape_sdf(&S, p, &gr0), d1 = mg_shape_index_sdf(ix, p, &gr1);
            double dn = mg_shape_index_nearest(ix, p, &q, &nrm);
            if (fabs(d0 - d1) > 1e-12 * sc || fabs(fabs(d0) - dn) > 1e-12 * sc)
                bad("shape %d: sdf %.17g (index %.17g, nearest %.17g)", si, d0, d1, dn);
            if (fabs(hypot(p.x - q.x, p.y - q.y) - dn) > 1e-12 * sc || fabs(mg_shape_sdf(&S, q, NULL)) > 1e-9 * sc)
                bad("shape %d: witness (%g, %g) is not the closest boundary point of (%g, %g)", si, q.x, q.y, p.x, p.y);
            if (dn > 1e-9 * sc && (fabs(nrm.x - gr0.x) > 1e-9 || fabs(nrm.y - gr0.y) > 1e-9))
                bad("shape %d: normal (%g, %g), sdf gradient (%g, %g)", si, nrm.x, nrm.y, gr0.x, gr0.y);
            if (fabs(d0) <= 1e-9 * sc)
                continue;
            bool want = oracle_inside(&S, p);
            if (mg_shape_index_contains(ix, p) != want || mg_shape_contains(&S, p) != want || (d1 < 0) != want)
                bad("shape %d: (%.17g, %.17g) inside %d (index %d, unprepared %d)", si, p.x, p.y, want,
                     mg_shape_index_contains(ix, p), mg_shape_contains(&S, p));
        }
        mg_shape_index_free(ix);
        mg_shape_free(&S);
    }
    fprintf(stderr, "%zu point checks, %zu failed\n", checks, failures);
    assert_int_equal(failures, 0);
}

/* ---- random lines ---- */
static void test_lines(void **state)
{
    (void)state;
    failures = 0;
    mg_rng g = {777};
    size_t checks = 0;
    mg_ivals iv = {0}, full = {0}, un = {0}, clip = {0}, win = {0};
    for (int si = 0; si < 200; si++) {
        mg_shape S;
        double sc;
        mg_shape_index *ix = prepared(&g, &S, &sc);
        mg_bbox2 sb = mg_shape_bbox(&S);
        for (int k = 0; k < 40; k++) {
            mg_vec2 p = {U(&g, sb.minx, sb.maxx), U(&g, sb.miny, sb.maxy)};
            double th = U(&g, 0, 2 * PI), len = exp(U(&g, log(0.01), log(10.0)));
            mg_vec2 d = {len * cos(th), len * sin(th)};
            if (k % 4 == 0) /* axis-parallel lines, as the voxel metrics use */
                d = (mg_vec2){k % 8 ? len : 0, k % 8 ? 0 : len};
            /* through a vertex of the shape, for a quarter of the lines */
            if (k % 4 == 1 && S.n) {
                const mg_vertex *v = &S.loops[0].v[(size_t)k % S.loops[0].n];
                p = (mg_vec2){v->x, v->y};
            }
            assert_int_equal(mg_shape_index_line(ix, p, d, -INFINITY, INFINITY, &full, NULL), MG_OK);
            assert_int_equal(mg_shape_line(&S, p, d, &un, NULL), MG_OK);
            bool same = un.n == full.n;
            for (size_t i = 0; same && i < 2 * un.n; i++)
                same = un.t[i] == full.t[i];
            if (!same)
                bad("shape %d: mg_shape_line and mg_shape_index_line differ", si);
            /* sample the line across the box: membership must match the intervals */
            double span = 2 * sc / len;
            for (int j = 0; j < 50; j++, checks++) {
                double t = U(&g, -span, span);
                mg_vec2 q = {p.x + t * d.x, p.y + t * d.y};
                if (fabs(mg_shape_sdf(&S, q, NULL)) <= 1e-8 * sc)
                    continue;
                if (in_ivals(&full, t) != oracle_inside(&S, q))
                    bad("shape %d: line (%.17g, %.17g) + t (%.17g, %.17g) at t = %.17g: intervals say %d", si, p.x,
                         p.y, d.x, d.y, t, in_ivals(&full, t));
            }
            /* clipping: the [t0, t1] query is the full one cut to the window */
            double t0 = U(&g, -span, span), t1 = t0 + U(&g, 0, span);
            assert_int_equal(mg_shape_index_line(ix, p, d, t0, t1, &clip, NULL), MG_OK);
            mg_ivals_clear(&win);
            assert_int_equal(mg_ivals_push(&win, t0, t1, NULL), MG_OK);
            assert_int_equal(mg_ivals_combine(&full, &win, MG_IV_INTER, &iv, NULL), MG_OK);
            double l0 = mg_ivals_length(&clip), l1 = mg_ivals_length(&iv);
            if (fabs(l0 - l1) > 1e-9 * span || (clip.n && (clip.t[0] < t0 || clip.t[2 * clip.n - 1] > t1)))
                bad("shape %d: clipped line length %.17g, expected %.17g", si, l0, l1);
        }
        mg_shape_index_free(ix);
        mg_shape_free(&S);
    }
    mg_ivals_free(&iv);
    mg_ivals_free(&full);
    mg_ivals_free(&un);
    mg_ivals_free(&clip);
    mg_ivals_free(&win);
    fprintf(stderr, "%zu line samples, %zu failed\n", checks, failures);
    assert_int_equal(failures, 0);
}

/* ---- boundary cases with closed-form answers ---- */
static void add(mg_shape *S, const mg_vertex *v, size_t n)
{
    mg_loop l = {(mg_vertex *)v, n};
    assert_int_equal(mg_shape_add_loop(S, &l, NULL), MG_OK);
}

static void expect_line(const mg_shape_index *ix, double px, double py, double dx, double dy, const double *want,
                        size_t nwant)
{
    mg_ivals iv = {0};
    assert_int_equal(mg_shape_index_line(ix, (mg_vec2){px, py}, (mg_vec2){dx, dy}, -INFINITY, INFINITY, &iv, NULL),
                     MG_OK);
    bool ok = iv.n == nwant;
    for (size_t i = 0; ok && i < 2 * nwant; i++)
        ok = fabs(iv.t[i] - want[i]) <= 1e-12 * (1 + fabs(want[i]));
    if (!ok) {
        fprintf(stderr, "line (%g, %g) + t (%g, %g): got", px, py, dx, dy);
        for (size_t i = 0; i < iv.n; i++)
            fprintf(stderr, " [%.17g, %.17g]", iv.t[2 * i], iv.t[2 * i + 1]);
        fprintf(stderr, ", expected %zu intervals\n", nwant);
    }
    mg_ivals_free(&iv);
    assert_true(ok);
}

static void test_boundary_cases(void **state)
{
    (void)state;
    /* square [0, 10]^2 */
    const mg_vertex sq[4] = {{0, 0, 0}, {10, 0, 0}, {10, 10, 0}, {0, 10, 0}};
    mg_shape S = {NULL, 0};
    add(&S, sq, 4);
    mg_shape_index *ix = NULL;
    assert_int_equal(mg_shape_index_new(&S, &ix, NULL), MG_OK);
    const double e0[2] = {0, 10}, e1[2] = {0, 1}, e2[2] = {-5, 5};
    expect_line(ix, 0, 0, 1, 0, e0, 1);    /* along the bottom edge (closed shape) */
    expect_line(ix, 5, 10, 1, 0, e2, 1);   /* along the top edge */
    expect_line(ix, 0, 0, 10, 10, e1, 1);  /* the diagonal, through two vertices */
    expect_line(ix, 10, 0, 1, 1, NULL, 0); /* touching the corner (10, 0) only */
    expect_line(ix, 0, 5, 0, 1, e2, 1);    /* along the left edge */
    expect_line(ix, -1, 11, 1, 0, NULL, 0);
    mg_vec2 q, n;
    double dist = mg_shape_index_nearest(ix, (mg_vec2){5, 0}, &q, &n);
    assert_near(dist, 0, 1e-15);
    assert_near(n.y, -1, 1e-12); /* on the bottom edge: outward is -y */
    dist = mg_shape_index_nearest(ix, (mg_vec2){13, 14}, &q, &n);
    assert_near(dist, 5, 1e-12); /* corner witness: the direction from the corner */
    assert_near(q.x, 10, 1e-15);
    assert_near(n.x, 0.6, 1e-12);
    assert_near(n.y, 0.8, 1e-12);
    dist = mg_shape_index_nearest(ix, (mg_vec2){3, 4}, &q, &n);
    assert_near(dist, 3, 1e-12);
    assert_near(n.x, -1, 1e-12); /* inside: the normal still points out */
    mg_shape_index_free(ix);
    mg_shape_free(&S);

    /* annulus: circles of radius 2 and 1 (two half-circle arcs each) */
    const mg_vertex outer[2] = {{-2, 0, 1}, {2, 0, 1}}, inner[2] = {{-1, 0, -1}, {1, 0, -1}};
    add(&S, outer, 2);
    add(&S, inner, 2);
    assert_int_equal(mg_shape_index_new(&S, &ix, NULL), MG_OK);
    const double a0[4] = {-2, -1, 1, 2}, a1[2] = {-sqrt(3.0), sqrt(3.0)};
    const double a2[4] = {-sqrt(3.75), -sqrt(0.75), sqrt(0.75), sqrt(3.75)};
    expect_line(ix, 0, 0, 1, 0, a0, 2);  /* through both circles' vertices */
    expect_line(ix, 0, 0, 0, 1, a0, 2);  /* through the arcs' extremes */
    expect_line(ix, 0, 1, 1, 0, a1, 1);  /* tangent to the inner circle */
    expect_line(ix, 0, 0.5, 1, 0, a2, 2);
    expect_line(ix, 0, 2, 1, 0, NULL, 0); /* tangent to the outer circle */
    expect_line(ix, 3, -1, 0, 2, NULL, 0);
    assert_true(mg_shape_index_contains(ix, (mg_vec2){1.5, 0.1}));
    assert_false(mg_shape_index_contains(ix, (mg_vec2){0.5, -0.1}));
    assert_false(mg_shape_index_contains(ix, (mg_vec2){0, 2.000001}));
    dist = mg_shape_index_nearest(ix, (mg_vec2){0, 0}, &q, &n);
    assert_near(dist, 1, 1e-12); /* the hole's centre: every inner point is closest */
    mg_shape_index_free(ix);
    mg_shape_free(&S);
}

/* ---- mg_seg ---- */
static void test_seg(void **state)
{
    (void)state;
    mg_seg s;
    /* quarter circle of radius 2 round the origin, counter-clockwise */
    mg_seg_make(&s, (mg_vec2){2, 0}, (mg_vec2){0, 2}, tan(PI / 8));
    assert_true(s.arc);
    assert_near(s.r, 2, 1e-14);
    assert_near(s.c.x, 0, 1e-14);
    assert_near(s.sweep, PI / 2, 1e-14);
    assert_near(mg_seg_length(&s), PI, 1e-14);
    mg_vec2 m = mg_seg_point(&s, 0.5), t = mg_seg_tangent(&s, 0.5), q;
    assert_near(m.x, sqrt(2.0), 1e-14);
    assert_near(t.x, -sqrt(0.5), 1e-14);
    assert_near(mg_seg_nearest(&s, (mg_vec2){3, 3}, &q), 3 * sqrt(2.0) - 2, 1e-14);
    assert_near(q.y, sqrt(2.0), 1e-14);
    assert_near(mg_seg_nearest(&s, (mg_vec2){-1, -1}, &q), sqrt(10.0), 1e-14); /* off the sweep: an end */
    assert_near(s.bb.maxx, 2, 1e-14);
    assert_near(s.bb.miny, 0, 1e-14);
    double th[2];
    assert_int_equal(mg_seg_line_hits(&s, (mg_vec2){0, 1}, (mg_vec2){1, 0}, th), 1);
    assert_near(th[0], sqrt(3.0), 1e-14);
    assert_int_equal(mg_seg_line_hits(&s, (mg_vec2){0, -1}, (mg_vec2){1, 0}, th), 0);
    /* a flat arc is a line; a line's hits */
    mg_seg_make(&s, (mg_vec2){0, 0}, (mg_vec2){4, 0}, 0.0);
    assert_false(s.arc);
    assert_int_equal(mg_seg_line_hits(&s, (mg_vec2){1, -1}, (mg_vec2){0, 2}, th), 1);
    assert_near(th[0], 0.5, 1e-15);
    assert_int_equal(mg_seg_line_hits(&s, (mg_vec2){-1, 0}, (mg_vec2){2, 0}, th), 2); /* collinear */
    assert_near(th[0], 0.5, 1e-15);
    assert_near(th[1], 2.5, 1e-15);
}

/* ---- boolean fast paths ---- */
static void test_boolean_fast_paths(void **state)
{
    (void)state;
    const mg_vertex a[4] = {{0, 0, 0}, {4, 0, 0}, {4, 3, 0}, {0, 3, 0}};
    const mg_vertex b[2] = {{10, 0, 1}, {12, 0, 1}}; /* circle of radius 1 at (11, 0) */
    const mg_vertex acw[4] = {{0, 0, 0}, {0, 3, 0}, {4, 3, 0}, {4, 0, 0}};
    mg_shape A = {NULL, 0}, B = {NULL, 0}, E = {NULL, 0}, R = {NULL, 0}, Acw = {NULL, 0};
    add(&A, a, 4);
    add(&B, b, 2);
    add(&Acw, acw, 4);
    struct {
        const mg_shape *x, *y;
        mg_boolop op;
        double area;
        size_t loops;
    } cases[] = {
        {&A, &E, MG_BOOL_UNION, 12, 1},         {&E, &A, MG_BOOL_UNION, 12, 1},
        {&A, &E, MG_BOOL_INTERSECTION, 0, 0},   {&E, &A, MG_BOOL_DIFFERENCE, 0, 0},
        {&A, &E, MG_BOOL_DIFFERENCE, 12, 1},    {&E, &A, MG_BOOL_XOR, 12, 1},
        {&A, &B, MG_BOOL_UNION, 12 + PI, 2},    {&A, &B, MG_BOOL_INTERSECTION, 0, 0},
        {&A, &B, MG_BOOL_DIFFERENCE, 12, 1},    {&B, &A, MG_BOOL_DIFFERENCE, PI, 1},
        {&A, &B, MG_BOOL_XOR, 12 + PI, 2},      {&Acw, &E, MG_BOOL_UNION, 12, 1}, /* normalised */
        {&Acw, &B, MG_BOOL_UNION, 12 + PI, 2},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        mg_error err;
        mg_error_clear(&err);
        mg_status st = mg_shape_boolean(cases[i].x, cases[i].y, cases[i].op, &R, &err);
        if (st != MG_OK)
            fprintf(stderr, "case %zu: %s\n", i, err.msg);
        assert_int_equal(st, MG_OK);
        char why[128];
        if (!mg_shape_is_valid(&R, 0, why, sizeof why))
            fprintf(stderr, "case %zu: %s\n", i, why);
        assert_true(R.n == 0 || mg_shape_is_valid(&R, 0, why, sizeof why));
        assert_near(mg_shape_area(&R), cases[i].area, 1e-12);
        assert_int_equal(R.n, cases[i].loops);
        mg_shape_free(&R);
    }
    mg_shape_free(&A);
    mg_shape_free(&B);
    mg_shape_free(&Acw);
}

/* ---- normalisation of input that is already normal: the same loops, oriented ---- */
static bool same_loop_set(const mg_loop *a, const mg_loop *b, bool any_start)
{
    /* b is a (as a set of directed segments), up to the starting vertex if any_start */
    if (a->n != b->n)
        return false;
    for (size_t s = 0; s < (any_start ? b->n : 1); s++) {
        bool ok = true;
        for (size_t i = 0; ok && i < a->n; i++) {
            const mg_vertex *x = &a->v[i], *y = &b->v[(i + s) % b->n];
            ok = x->x == y->x && x->y == y->y && x->bulge == y->bulge;
        }
        if (ok)
            return true;
    }
    return false;
}

static void test_normal_input(void **state)
{
    (void)state;
    mg_rng g = {99};
    for (int k = 0; k < 200; k++) {
        mg_shape S = {NULL, 0}, R = {NULL, 0}, R2 = {NULL, 0};
        double sc;
        random_shape(&g, &S, &sc); /* normalised by the arrangement */
        /* again: certified normal, the loops come back unchanged (same first vertex:
         * no arrangement ran) */
        assert_int_equal(mg_shape_from_loops(S.loops, S.n, &R, NULL), MG_OK);
        assert_int_equal(R.n, S.n);
        for (size_t i = 0; i < S.n; i++)
            assert_true(same_loop_set(&S.loops[i], &R.loops[i], false));
        /* every loop reversed: oriented back */
        for (size_t i = 0; i < R.n; i++) {
            mg_loop *l = &R.loops[i];
            for (size_t a = 0, b = l->n - 1; a < b; a++, b--) {
                mg_vertex t = l->v[a];
                l->v[a] = l->v[b];
                l->v[b] = t;
            }
            double b0 = l->v[0].bulge;
            for (size_t q = 0; q + 1 < l->n; q++)
                l->v[q].bulge = -l->v[q + 1].bulge;
            l->v[l->n - 1].bulge = -b0;
        }
        assert_int_equal(mg_shape_from_loops(R.loops, R.n, &R2, NULL), MG_OK);
        assert_int_equal(R2.n, S.n);
        for (size_t i = 0; i < S.n; i++)
            assert_true(same_loop_set(&S.loops[i], &R2.loops[i], true));
        mg_shape_free(&S);
        mg_shape_free(&R);
        mg_shape_free(&R2);
    }
    /* not normal: a bow tie (crossing) and a square with collinear overlapping loops */
    const mg_vertex bow[4] = {{0, 0, 0}, {2, 2, 0}, {2, 0, 0}, {0, 2, 0}};
    const mg_vertex sq[4] = {{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0}};
    mg_shape B = {NULL, 0}, R = {NULL, 0};
    add(&B, bow, 4);
    assert_int_equal(mg_shape_from_loops(B.loops, B.n, &R, NULL), MG_OK);
    assert_int_equal(R.n, 2);
    assert_near(mg_shape_area(&R), 2, 1e-12);
    mg_shape_free(&R);
    mg_shape_free(&B);
    add(&B, sq, 4);
    add(&B, sq, 4); /* even-odd: the two copies cancel */
    assert_int_equal(mg_shape_from_loops(B.loops, B.n, &R, NULL), MG_OK);
    assert_int_equal(R.n, 0);
    mg_shape_free(&R);
    mg_shape_free(&B);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_seg),           cmocka_unit_test(test_boundary_cases),
        cmocka_unit_test(test_points),        cmocka_unit_test(test_lines),
        cmocka_unit_test(test_boolean_fast_paths), cmocka_unit_test(test_normal_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
