/* Unit tests of the geom2 kernel core: metrics, exact SDF, normalisation, booleans,
 * offsets, morphology and CSG evaluation, against closed-form facts. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "migumi/geom2.h"

#define PI MG_PI

static mg_loop mk_loop(const mg_vertex *v, size_t n)
{
    mg_loop l;
    assert_int_equal(mg_loop_init(&l, n, NULL), MG_OK);
    memcpy(l.v, v, n * sizeof *v);
    return l;
}

static void add_rect(mg_shape *s, double x0, double y0, double x1, double y1, bool ccw)
{
    mg_vertex v[4] = {{x0, y0, 0}, {x1, y0, 0}, {x1, y1, 0}, {x0, y1, 0}};
    if (!ccw) {
        mg_vertex t = v[1];
        v[1] = v[3];
        v[3] = t;
    }
    mg_loop l = mk_loop(v, 4);
    assert_int_equal(mg_shape_add_loop(s, &l, NULL), MG_OK);
    mg_loop_free(&l);
}

static void add_circle(mg_shape *s, double cx, double cy, double r, bool ccw)
{
    double b = ccw ? 1.0 : -1.0;
    mg_vertex v[2] = {{cx - r, cy, b}, {cx + r, cy, b}};
    mg_loop l = mk_loop(v, 2);
    assert_int_equal(mg_shape_add_loop(s, &l, NULL), MG_OK);
    mg_loop_free(&l);
}

static void assert_valid(const mg_shape *s)
{
    char why[256];
    bool ok = mg_shape_is_valid(s, 0, why, sizeof why);
    if (!ok) {
        fprintf(stderr, "invalid shape: %s\n", why);
        for (size_t i = 0; i < s->n; i++) {
            fprintf(stderr, " loop %zu:", i);
            for (size_t k = 0; k < s->loops[i].n; k++)
                fprintf(stderr, " (%.6g,%.6g,%.4g)", s->loops[i].v[k].x, s->loops[i].v[k].y,
                        s->loops[i].v[k].bulge);
            fprintf(stderr, "\n");
        }
    }
    assert_true(ok);
}

static double rect_sdf(double w, double h, mg_vec2 p) /* centred */
{
    double dx = fabs(p.x) - w / 2, dy = fabs(p.y) - h / 2;
    double ox = fmax(dx, 0), oy = fmax(dy, 0);
    return hypot(ox, oy) + fmin(fmax(dx, dy), 0.0);
}

/* ---- metrics ---- */
static void test_area_basic(void **st)
{
    (void)st;
    mg_shape s = {0};
    add_rect(&s, 0, 0, 3, 2, true);
    assert_near(mg_shape_area(&s), 6.0, 1e-12);
    assert_near(mg_shape_perimeter(&s), 10.0, 1e-12);
    mg_shape_free(&s);
    add_circle(&s, 1, 2, 1.5, true);
    assert_near(mg_shape_area(&s), PI * 2.25, 1e-12);
    assert_near(mg_shape_perimeter(&s), 2 * PI * 1.5, 1e-12);
    mg_bbox2 bb = mg_shape_bbox(&s);
    assert_near(bb.minx, -0.5, 1e-12);
    assert_near(bb.maxx, 2.5, 1e-12);
    assert_near(bb.miny, 0.5, 1e-12);
    assert_near(bb.maxy, 3.5, 1e-12);
    mg_shape_free(&s);
    add_circle(&s, 0, 0, 2, false);
    assert_near(mg_shape_area(&s), -PI * 4, 1e-12);
    mg_shape_free(&s);
    /* rounded rectangle w x h with corner radius r: wh - (4 - pi) r^2 */
    double w = 10, h = 4, r = 1, b = tan(PI / 8);
    mg_vertex v[8] = {{r, 0, 0}, {w - r, 0, b}, {w, r, 0}, {w, h - r, b},
                      {w - r, h, 0}, {r, h, b}, {0, h - r, 0}, {0, r, b}};
    mg_loop l = mk_loop(v, 8);
    assert_near(mg_loop_signed_area(&l), w * h - (4 - PI) * r * r, 1e-12);
    assert_near(mg_loop_perimeter(&l), 2 * (w + h) - 8 * r + 2 * PI * r, 1e-12);
    /* a bulge > 1 (major arc): a 270 degree arc closed by a chord */
    mg_vertex v2[2] = {{1, 0, tan(3 * PI / 8)}, {0, 1, 0}};
    mg_loop l2 = mk_loop(v2, 2);
    double th = 1.5 * PI;
    assert_near(mg_loop_signed_area(&l2), 0.5 * (th - sin(th)), 1e-12);
    mg_loop_free(&l);
    mg_loop_free(&l2);
}

/* ---- SDF ---- */
static void test_sdf_rect_circle(void **st)
{
    (void)st;
    mg_rng rng = {42};
    mg_shape s = {0};
    add_rect(&s, -2, -1, 2, 1, true);
    for (int i = 0; i < 2000; i++) {
        mg_vec2 p = {mg_rng_uniform(&rng, -4, 4), mg_rng_uniform(&rng, -3, 3)};
        mg_vec2 g;
        double d = mg_shape_sdf(&s, p, &g);
        assert_near(d, rect_sdf(4, 2, p), 1e-12);
        assert_true(mg_shape_contains(&s, p) == (d < 0));
        /* gradient vs central differences (away from the medial axis) */
        double e = 1e-6;
        mg_vec2 px = {p.x + e, p.y}, mx = {p.x - e, p.y}, py = {p.x, p.y + e}, my = {p.x, p.y - e};
        double gx = (rect_sdf(4, 2, px) - rect_sdf(4, 2, mx)) / (2 * e);
        double gy = (rect_sdf(4, 2, py) - rect_sdf(4, 2, my)) / (2 * e);
        bool near_medial = fabs(fabs(p.x) - 2 - (fabs(p.y) - 1)) < 1e-3 ||
                           (fabs(p.x) < 2 && fabs(p.y) < 1 && fabs(fabs(p.x) - 1) < 1e-3 && fabs(p.y) < 1e-3);
        if (!near_medial && fabs(hypot(gx, gy) - 1) < 1e-4) {
            assert_near(g.x, gx, 1e-5);
            assert_near(g.y, gy, 1e-5);
        }
    }
    mg_shape_free(&s);
    /* a clockwise circle: the same solid */
    add_circle(&s, 1, -1, 2, false);
    for (int i = 0; i < 2000; i++) {
        mg_vec2 p = {mg_rng_uniform(&rng, -3, 5), mg_rng_uniform(&rng, -5, 3)};
        mg_vec2 g;
        double d = mg_shape_sdf(&s, p, &g);
        double ex = hypot(p.x - 1, p.y + 1) - 2;
        assert_near(d, ex, 1e-12);
        double L = hypot(p.x - 1, p.y + 1);
        if (L > 1e-6) {
            assert_near(g.x, (p.x - 1) / L, 1e-9);
            assert_near(g.y, (p.y + 1) / L, 1e-9);
        }
    }
    mg_shape_free(&s);
    /* annulus: outer circle + hole */
    add_circle(&s, 0, 0, 3, true);
    add_circle(&s, 0, 0, 1, false);
    for (int i = 0; i < 500; i++) {
        mg_vec2 p = {mg_rng_uniform(&rng, -4, 4), mg_rng_uniform(&rng, -4, 4)};
        double L = hypot(p.x, p.y);
        double ex = fmax(L - 3, 1 - L);
        assert_near(mg_shape_sdf(&s, p, NULL), ex, 1e-12);
    }
    assert_near(mg_shape_area(&s), 8 * PI, 1e-12);
    mg_shape_free(&s);
}

/* Exactly on the boundary the gradient is the outward normal at that point, also at an
 * arc's end (where the nearest point is the vertex itself), for both the plain and the
 * indexed SDF. Annulus: outer CCW circle of radius 3, hole of radius 1 (normal towards
 * the centre); circles are made of two half arcs with vertices at (c.x +- r, c.y). */
static void test_sdf_gradient_on_boundary(void **st)
{
    (void)st;
    mg_shape s = {0};
    add_circle(&s, 0, 0, 3, true);
    add_circle(&s, 0, 0, 1, false);
    mg_shape_index *ix = NULL;
    assert_int_equal(mg_shape_index_new(&s, &ix, NULL), MG_OK);
    const struct { mg_vec2 p, n; } cases[] = {
        {{3, 0}, {1, 0}},  {{-3, 0}, {-1, 0}}, {{0, 3}, {0, 1}},  {{0, -3}, {0, -1}},
        {{1, 0}, {-1, 0}}, {{-1, 0}, {1, 0}},  {{0, 1}, {0, -1}}, {{0, -1}, {0, 1}},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        mg_vec2 g1, g2;
        assert_near(mg_shape_sdf(&s, cases[k].p, &g1), 0.0, 1e-12);
        assert_near(mg_shape_index_sdf(ix, cases[k].p, &g2), 0.0, 1e-12);
        assert_near(g1.x, cases[k].n.x, 1e-9);
        assert_near(g1.y, cases[k].n.y, 1e-9);
        assert_near(g2.x, cases[k].n.x, 1e-9);
        assert_near(g2.y, cases[k].n.y, 1e-9);
    }
    mg_shape_index_free(ix);
    mg_shape_free(&s);
}

static void test_pseudo_sdf(void **st)
{
    (void)st;
    /* difference(rect, circle) */
    mg_csg *d = mg_csg_new(MG_CSG_DIFFERENCE);
    mg_vertex r[4] = {{-2, -2, 0}, {2, -2, 0}, {2, 2, 0}, {-2, 2, 0}};
    mg_vertex c[2] = {{-1, 0, 1}, {1, 0, 1}};
    assert_int_equal(mg_csg_add_kid(d, mg_csg_new_loop(r, 4), NULL), MG_OK);
    assert_int_equal(mg_csg_add_kid(d, mg_csg_new_loop(c, 2), NULL), MG_OK);
    mg_rng rng = {7};
    for (int i = 0; i < 500; i++) {
        mg_vec2 p = {mg_rng_uniform(&rng, -3, 3), mg_rng_uniform(&rng, -3, 3)};
        double ex = fmax(rect_sdf(4, 4, p), 1 - hypot(p.x, p.y));
        assert_near(mg_csg_pseudo_sdf(d, p), ex, 1e-12);
    }
    /* the same tree evaluated to a shape */
    mg_shape s = {0};
    assert_int_equal(mg_csg_eval(d, &s, NULL), MG_OK);
    assert_valid(&s);
    assert_near(mg_shape_area(&s), 16 - PI, 1e-9);
    mg_shape_free(&s);
    /* erode node inside: evaluated exactly */
    mg_csg *e = mg_csg_new(MG_CSG_ERODE);
    e->amount = 0.5;
    assert_int_equal(mg_csg_add_kid(e, mg_csg_new_loop(r, 4), NULL), MG_OK);
    mg_vec2 p = {0, 0};
    assert_near(mg_csg_pseudo_sdf(e, p), -1.5, 1e-9);
    mg_vec2 q = {3, 0};
    assert_near(mg_csg_pseudo_sdf(e, q), 1.5, 1e-9);
    mg_csg_free(e);
    mg_csg_free(d);
}

/* ---- normalisation ---- */
static void test_from_loops(void **st)
{
    (void)st;
    /* a CW rectangle becomes CCW */
    mg_vertex v[4] = {{0, 0, 0}, {0, 1, 0}, {2, 1, 0}, {2, 0, 0}};
    mg_loop l = mk_loop(v, 4);
    mg_shape s;
    assert_int_equal(mg_shape_from_loops(&l, 1, &s, NULL), MG_OK);
    assert_int_equal(s.n, 1);
    assert_int_equal(s.loops[0].n, 4);
    assert_near(mg_shape_area(&s), 2.0, 1e-12);
    assert_valid(&s);
    mg_shape_free(&s);
    mg_loop_free(&l);
    /* a bow tie: two triangles of area 1/4 each */
    mg_vertex bt[4] = {{0, 0, 0}, {1, 1, 0}, {1, 0, 0}, {0, 1, 0}};
    l = mk_loop(bt, 4);
    assert_int_equal(mg_shape_from_loops(&l, 1, &s, NULL), MG_OK);
    assert_near(mg_shape_area(&s), 0.5, 1e-12);
    assert_int_equal(s.n, 2);
    assert_valid(&s);
    mg_shape_free(&s);
    mg_loop_free(&l);
    /* two nested squares (both CCW) under even-odd: a square ring */
    mg_loop ls[3];
    mg_vertex o[4] = {{0, 0, 0}, {4, 0, 0}, {4, 4, 0}, {0, 4, 0}};
    mg_vertex in[4] = {{1, 1, 0}, {3, 1, 0}, {3, 3, 0}, {1, 3, 0}};
    mg_vertex in2[2] = {{1.5, 2, 1}, {2.5, 2, 1}};
    ls[0] = mk_loop(o, 4);
    ls[1] = mk_loop(in, 4);
    ls[2] = mk_loop(in2, 2);
    assert_int_equal(mg_shape_from_loops(ls, 3, &s, NULL), MG_OK);
    assert_near(mg_shape_area(&s), 16 - 4 + PI * 0.25, 1e-12);
    assert_int_equal(s.n, 3);
    assert_valid(&s);
    mg_shape_free(&s);
    for (int i = 0; i < 3; i++)
        mg_loop_free(&ls[i]);
    /* a full circle drawn as one arc with bulge > 1 plus a chord-free closing: 3/4 disc */
    mg_vertex big[2] = {{1, 0, tan(3 * PI / 8)}, {0, -1, 0}};
    l = mk_loop(big, 2);
    assert_int_equal(mg_shape_from_loops(&l, 1, &s, NULL), MG_OK);
    double th = 1.5 * PI;
    assert_near(mg_shape_area(&s), 0.5 * (th - sin(th)), 1e-12);
    assert_valid(&s);
    for (size_t i = 0; i < s.n; i++)
        for (size_t k = 0; k < s.loops[i].n; k++)
            assert_true(fabs(s.loops[i].v[k].bulge) <= 1.0);
    mg_shape_free(&s);
    mg_loop_free(&l);
    /* non-finite input */
    mg_vertex bad[3] = {{0, 0, 0}, {NAN, 1, 0}, {1, 0, 0}};
    l = mk_loop(bad, 3);
    mg_error err;
    assert_int_equal(mg_shape_from_loops(&l, 1, &s, &err), MG_ERR_INPUT);
    mg_loop_free(&l);
}

/* ---- booleans ---- */
static void bool_check(const mg_shape *a, const mg_shape *b, mg_boolop op, double area)
{
    mg_shape r;
    assert_int_equal(mg_shape_boolean(a, b, op, &r, NULL), MG_OK);
    assert_near(mg_shape_area(&r), area, 1e-9 * fmax(1.0, fabs(area)));
    assert_valid(&r);
    mg_shape_free(&r);
}

static void test_boolean_squares(void **st)
{
    (void)st;
    mg_shape a = {0}, b = {0};
    add_rect(&a, 0, 0, 2, 2, true);
    add_rect(&b, 1, 1, 3, 3, true);
    bool_check(&a, &b, MG_BOOL_UNION, 7);
    bool_check(&a, &b, MG_BOOL_INTERSECTION, 1);
    bool_check(&a, &b, MG_BOOL_DIFFERENCE, 3);
    bool_check(&a, &b, MG_BOOL_XOR, 6);
    mg_shape_free(&b);
    /* shared edge: [2,4]x[0,2] */
    add_rect(&b, 2, 0, 4, 2, true);
    bool_check(&a, &b, MG_BOOL_UNION, 8);
    bool_check(&a, &b, MG_BOOL_INTERSECTION, 0);
    bool_check(&a, &b, MG_BOOL_DIFFERENCE, 4);
    bool_check(&a, &b, MG_BOOL_XOR, 8);
    mg_shape r;
    assert_int_equal(mg_shape_boolean(&a, &b, MG_BOOL_UNION, &r, NULL), MG_OK);
    assert_int_equal(r.n, 1);
    assert_int_equal(r.loops[0].n, 4); /* collinear vertices merged */
    mg_shape_free(&r);
    mg_shape_free(&b);
    /* partially shared edge */
    add_rect(&b, 2, 1, 3, 3, true);
    bool_check(&a, &b, MG_BOOL_UNION, 6);
    bool_check(&a, &b, MG_BOOL_INTERSECTION, 0);
    mg_shape_free(&b);
    /* shared vertex only */
    add_rect(&b, 2, 2, 3, 3, true);
    bool_check(&a, &b, MG_BOOL_UNION, 5);
    bool_check(&a, &b, MG_BOOL_INTERSECTION, 0);
    bool_check(&a, &b, MG_BOOL_XOR, 5);
    mg_shape_free(&b);
    /* identical */
    add_rect(&b, 0, 0, 2, 2, true);
    bool_check(&a, &b, MG_BOOL_UNION, 4);
    bool_check(&a, &b, MG_BOOL_INTERSECTION, 4);
    bool_check(&a, &b, MG_BOOL_DIFFERENCE, 0);
    bool_check(&a, &b, MG_BOOL_XOR, 0);
    mg_shape_free(&b);
    /* contained: a hole */
    add_rect(&b, 0.5, 0.5, 1.5, 1.5, true);
    bool_check(&a, &b, MG_BOOL_DIFFERENCE, 3);
    bool_check(&a, &b, MG_BOOL_UNION, 4);
    bool_check(&b, &a, MG_BOOL_DIFFERENCE, 0);
    /* inner square sharing the bottom edge partly */
    mg_shape_free(&b);
    add_rect(&b, 0.5, 0, 1.5, 1, true);
    bool_check(&a, &b, MG_BOOL_DIFFERENCE, 3);
    bool_check(&a, &b, MG_BOOL_INTERSECTION, 1);
    mg_shape_free(&a);
    mg_shape_free(&b);
}

static void test_boolean_circles(void **st)
{
    (void)st;
    mg_shape a = {0}, b = {0};
    add_circle(&a, 0, 0, 1, true);
    add_circle(&b, 1, 0, 1, true);
    /* lens area of two unit circles at distance 1 */
    double lens = 2 * acos(0.5) - 0.5 * sqrt(3.0);
    bool_check(&a, &b, MG_BOOL_INTERSECTION, lens);
    bool_check(&a, &b, MG_BOOL_UNION, 2 * PI - lens);
    bool_check(&a, &b, MG_BOOL_DIFFERENCE, PI - lens);
    bool_check(&a, &b, MG_BOOL_XOR, 2 * PI - 2 * lens);
    mg_shape_free(&b);
    /* externally tangent */
    add_circle(&b, 2, 0, 1, true);
    bool_check(&a, &b, MG_BOOL_UNION, 2 * PI);
    bool_check(&a, &b, MG_BOOL_INTERSECTION, 0);
    bool_check(&a, &b, MG_BOOL_DIFFERENCE, PI);
    mg_shape_free(&b);
    /* internally tangent */
    add_circle(&b, 0.5, 0, 0.5, true);
    bool_check(&a, &b, MG_BOOL_UNION, PI);
    bool_check(&a, &b, MG_BOOL_INTERSECTION, PI * 0.25);
    bool_check(&a, &b, MG_BOOL_DIFFERENCE, PI * 0.75);
    mg_shape_free(&b);
    /* circle and square: square [0,2]^2 vs unit circle at the origin: quarter disc */
    add_rect(&b, 0, 0, 2, 2, true);
    bool_check(&a, &b, MG_BOOL_INTERSECTION, PI / 4);
    bool_check(&a, &b, MG_BOOL_UNION, 4 + 0.75 * PI);
    mg_shape_free(&b);
    /* square tangent to the circle along x = 1 */
    add_rect(&b, 1, -1, 2, 1, true);
    bool_check(&a, &b, MG_BOOL_UNION, PI + 2);
    bool_check(&a, &b, MG_BOOL_INTERSECTION, 0);
    mg_shape_free(&a);
    mg_shape_free(&b);
}

/* ---- offsets ---- */
static void offset_check(const mg_shape *s, double d, double area, size_t nloops)
{
    mg_shape r;
    assert_int_equal(mg_shape_offset(s, d, &r, NULL), MG_OK);
    if (fabs(mg_shape_area(&r) - area) > 1e-9 * fmax(1, fabs(area)) || r.n != nloops)
        fprintf(stderr, "offset d=%g: area %.12g (want %.12g), %zu loops (want %zu)\n", d,
                mg_shape_area(&r), area, r.n, nloops);
    assert_near(mg_shape_area(&r), area, 1e-9 * fmax(1, fabs(area)));
    assert_int_equal(r.n, nloops);
    if (r.n)
        assert_valid(&r);
    mg_shape_free(&r);
}

static void test_offset_rect(void **st)
{
    (void)st;
    mg_shape s = {0};
    double w = 10, h = 4;
    add_rect(&s, 0, 0, w, h, true);
    for (double d = 0.25; d < 3; d += 0.5)
        offset_check(&s, d, w * h + 2 * d * (w + h) + PI * d * d, 1);
    for (double d = 0.25; d < 2; d += 0.5)
        offset_check(&s, -d, (w - 2 * d) * (h - 2 * d), 1);
    offset_check(&s, -2.5, 0, 0);  /* collapsed */
    offset_check(&s, -2.0, 0, 0);  /* exactly collapsed to a line */
    mg_shape_free(&s);
    /* circle: radius changes */
    add_circle(&s, 0, 0, 2, true);
    offset_check(&s, 1, 9 * PI, 1);
    offset_check(&s, -1, PI, 1);
    offset_check(&s, -2.5, 0, 0);
    mg_shape_free(&s);
    /* annulus r 1..3: erode 0.5 -> 1.5..2.5; erode 1.2 -> gone; dilate 0.5 -> 0.5..3.5 */
    add_circle(&s, 0, 0, 3, true);
    add_circle(&s, 0, 0, 1, false);
    offset_check(&s, -0.5, PI * (2.5 * 2.5 - 1.5 * 1.5), 2);
    offset_check(&s, -1.2, 0, 0);
    offset_check(&s, 0.5, PI * (3.5 * 3.5 - 0.25), 2);
    offset_check(&s, 1.5, PI * 4.5 * 4.5, 1); /* hole closes */
    mg_shape_free(&s);
}

static void test_offset_split(void **st)
{
    (void)st;
    /* dumbbell: two 4x4 squares joined by a 1-wide bar of length 2 */
    mg_vertex v[12] = {{0, 0, 0}, {4, 0, 0}, {4, 1.5, 0}, {6, 1.5, 0}, {6, 0, 0}, {10, 0, 0},
                       {10, 4, 0}, {6, 4, 0}, {6, 2.5, 0}, {4, 2.5, 0}, {4, 4, 0}, {0, 4, 0}};
    mg_loop l = mk_loop(v, 12);
    mg_shape s = {0};
    assert_int_equal(mg_shape_add_loop(&s, &l, NULL), MG_OK);
    mg_loop_free(&l);
    assert_near(mg_shape_area(&s), 34, 1e-12);
    /* erode by 1: the bar vanishes; two 2x2 squares, each with two small bulges
     * towards the bar (bounded by x = 3 and unit circles about the bar corners) */
    double bulge = 0.5 - (0.25 * sqrt(0.75) + asin(0.5) / 2);
    offset_check(&s, -1, 8 + 4 * bulge, 2);
    /* erode by 0.25: the bar survives as 0.5 wide */
    offset_check(&s, -0.25, 3.5 * 3.5 * 2 + 0.5 * 2.5 + (4 - PI) * 0.0625, 1); /* 4 round concave corners */
    /* opening by 1 splits the dumbbell; it is idempotent under erosion */
    mg_shape o, e1, e2;
    assert_int_equal(mg_shape_open(&s, 1, &o, NULL), MG_OK);
    assert_int_equal(o.n, 2);
    assert_valid(&o);
    assert_true(mg_shape_area(&o) < 34 && mg_shape_area(&o) > 2 * (16 - (4 - PI)));
    assert_int_equal(mg_shape_erode(&o, 1, &e1, NULL), MG_OK);
    assert_int_equal(mg_shape_erode(&s, 1, &e2, NULL), MG_OK);
    assert_near(mg_shape_area(&e1), mg_shape_area(&e2), 1e-9);
    mg_shape_free(&e1);
    mg_shape_free(&e2);
    mg_shape_free(&o);
    /* closing by 1: the notches are exactly 2 wide, so the dilated walls meet exactly
     * (coincident opposite pieces cancel) and the dilation's boundary touches itself at
     * the notch mouths (5, 0) and (5, 4); closed-set closing fills each notch except a
     * half disc of radius 1 about the mouth: 34 + 2 (3 - pi / 2) */
    assert_int_equal(mg_shape_close(&s, 1, &o, NULL), MG_OK);
    assert_int_equal(o.n, 1);
    assert_near(mg_shape_area(&o), 40 - PI, 1e-6); /* tangent cusps: sqrt(tol) accuracy */
    assert_valid(&o);
    mg_shape_free(&o);
    mg_shape_free(&s);
}

static void test_opening_rect(void **st)
{
    (void)st;
    mg_shape s = {0};
    add_rect(&s, 0, 0, 10, 4, true);
    for (double r = 0.25; r < 2; r += 0.5) {
        mg_shape o;
        assert_int_equal(mg_shape_open(&s, r, &o, NULL), MG_OK);
        assert_near(mg_shape_area(&o), 40 - (4 - PI) * r * r, 1e-9);
        assert_int_equal(o.n, 1);
        assert_int_equal(o.loops[0].n, 8);
        assert_valid(&o);
        mg_shape_free(&o);
    }
    mg_shape o;
    assert_int_equal(mg_shape_open(&s, 0, &o, NULL), MG_OK);
    assert_near(mg_shape_area(&o), 40, 1e-12);
    mg_shape_free(&o);
    /* out may alias the input (the old loops stay the caller's to free) */
    mg_shape keep = s, al = s;
    assert_int_equal(mg_shape_open(&al, 1, &al, NULL), MG_OK);
    assert_near(mg_shape_area(&al), 40 - (4 - PI), 1e-9);
    mg_shape_free(&al);
    assert_int_equal(mg_shape_copy(&al, &keep, NULL), MG_OK);
    mg_shape_free(&al);
    mg_error err;
    assert_int_equal(mg_shape_open(&s, -1, &o, &err), MG_ERR_INPUT);
    assert_int_equal(mg_shape_erode(&s, NAN, &o, &err), MG_ERR_INPUT);
    assert_int_equal(mg_shape_dilate(&s, INFINITY, &o, &err), MG_ERR_INPUT);
    mg_shape_free(&s);
}

static double shape_dist_to_shape(const mg_shape *a, const mg_shape *b)
{
    /* min over vertices and arc midpoints of a of |sdf_b| (exact for these
     * axis-aligned squares) */
    double best = INFINITY;
    for (size_t i = 0; i < a->n; i++)
        for (size_t k = 0; k < a->loops[i].n; k++) {
            mg_vec2 p = {a->loops[i].v[k].x, a->loops[i].v[k].y};
            best = fmin(best, fabs(mg_shape_sdf(b, p, NULL)));
        }
    return best;
}

static void test_mill_paths(void **st)
{
    (void)st;
    double a = 6, r = 1;
    mg_shape P = {0};
    add_rect(&P, 0, 0, a, a, true);
    /* the pocket's removed region is P: the bit centre path is a square of side a - 2r */
    mg_shape mp;
    assert_int_equal(mg_shape_mill_path(&P, r, &mp, NULL), MG_OK);
    assert_int_equal(mp.n, 1);
    assert_int_equal(mp.loops[0].n, 4);
    assert_near(mg_shape_area(&mp), (a - 2 * r) * (a - 2 * r), 1e-9);
    assert_near(mg_shape_perimeter(&mp), 4 * (a - 2 * r), 1e-9);
    /* the peg: removed region box - P */
    mg_shape box = {0}, ring;
    add_rect(&box, -5, -5, a + 5, a + 5, true);
    assert_int_equal(mg_shape_boolean(&box, &P, MG_BOOL_DIFFERENCE, &ring, NULL), MG_OK);
    assert_int_equal(ring.n, 2);
    mg_shape mq;
    assert_int_equal(mg_shape_mill_path(&ring, r, &mq, NULL), MG_OK);
    assert_int_equal(mq.n, 2);
    /* the peg-side path's inner loop is P dilated by r (rounded square) */
    double want = (a + 10 - 2 * r) * (a + 10 - 2 * r) - (a * a + 4 * a * r + PI * r * r);
    assert_near(mg_shape_area(&mq), want, 1e-9);
    /* distance between the two mill paths: 2r */
    assert_near(shape_dist_to_shape(&mp, &mq), 2 * r, 1e-9);
    mg_shape_free(&mp);
    mg_shape_free(&mq);
    mg_shape_free(&ring);
    mg_shape_free(&box);
    mg_shape_free(&P);
}

/* a comb: base [0, 2n] x [0, 1] with n teeth 1 wide, 3 tall, 1 apart */
static mg_loop comb_loop(int n)
{
    mg_loop l;
    assert_int_equal(mg_loop_init(&l, (size_t)(4 * n + 4), NULL), MG_OK);
    size_t k = 0;
    l.v[k++] = (mg_vertex){0, 0, 0};
    l.v[k++] = (mg_vertex){2.0 * n, 0, 0};
    l.v[k++] = (mg_vertex){2.0 * n, 1, 0};
    for (int i = n - 1; i >= 0; i--) {
        double x0 = 2.0 * i + 0.5, x1 = x0 + 1;
        l.v[k++] = (mg_vertex){x1, 1, 0};
        l.v[k++] = (mg_vertex){x1, 4, 0};
        l.v[k++] = (mg_vertex){x0, 4, 0};
        l.v[k++] = (mg_vertex){x0, 1, 0};
    }
    l.v[k++] = (mg_vertex){0, 1, 0};
    l.n = k;
    return l;
}

static void test_comb(void **st)
{
    (void)st;
    int n = 50;
    mg_loop l = comb_loop(n);
    mg_shape s = {0};
    assert_int_equal(mg_shape_from_loops(&l, 1, &s, NULL), MG_OK);
    mg_loop_free(&l);
    assert_valid(&s);
    double A0 = mg_shape_area(&s);
    /* erode by 0.6: teeth (1 wide) vanish */
    mg_shape e;
    assert_int_equal(mg_shape_erode(&s, 0.6, &e, NULL), MG_OK);
    assert_valid(&e);
    assert_true(mg_shape_area(&e) < A0);
    mg_bbox2 bb = mg_shape_bbox(&e);
    assert_true(bb.maxy < 1.0);
    mg_shape_free(&e);
    /* open by 0.4: teeth survive with rounded tips: each tooth loses (4 - pi) r^2 / 2 at
     * the tip... and gains nothing at the roots (concave) */
    mg_shape o;
    assert_int_equal(mg_shape_open(&s, 0.4, &o, NULL), MG_OK);
    assert_valid(&o);
    assert_true(mg_shape_area(&o) < A0);
    assert_true(mg_shape_area(&o) > A0 - n * 0.2);
    assert_near(mg_shape_bbox(&o).maxy, 4, 1e-9);
    mg_shape_free(&o);
    mg_shape_free(&s);
}


/* ---- randomised properties (deterministic RNG) ---- */
static void rand_star(mg_rng *rng, mg_shape *s, int n, double sc, double maxb)
{
    mg_loop l;
    assert_int_equal(mg_loop_init(&l, (size_t)n, NULL), MG_OK);
    double cx = mg_rng_uniform(rng, -1, 1) * sc, cy = mg_rng_uniform(rng, -1, 1) * sc;
    double r0 = mg_rng_uniform(rng, 0.4, 1) * sc, r1 = mg_rng_uniform(rng, 1, 2) * sc;
    for (int i = 0; i < n; i++) {
        double a = 2 * PI * i / n, r = (i % 2 ? r0 : r1) * mg_rng_uniform(rng, 0.8, 1.2);
        l.v[i].x = cx + r * cos(a);
        l.v[i].y = cy + r * sin(a);
        l.v[i].bulge = mg_rng_uniform(rng, -maxb, maxb);
    }
    assert_int_equal(mg_shape_from_loops(&l, 1, s, NULL), MG_OK);
    mg_loop_free(&l);
}

static void test_sdf_polyarc_gradient_index(void **st)
{
    (void)st;
    mg_rng rng = {99};
    mg_shape s;
    rand_star(&rng, &s, 12, 1.0, 0.6);
    assert_valid(&s);
    mg_shape_index *ix;
    assert_int_equal(mg_shape_index_new(&s, &ix, NULL), MG_OK);
    int checked = 0;
    for (int i = 0; i < 3000; i++) {
        mg_vec2 p = {mg_rng_uniform(&rng, -3.5, 3.5), mg_rng_uniform(&rng, -3.5, 3.5)}, g, g2;
        double d = mg_shape_sdf(&s, p, &g);
        assert_near(mg_shape_index_sdf(ix, p, &g2), d, 1e-12);
        assert_true(mg_shape_index_contains(ix, p) == (d < 0));
        assert_true(mg_shape_contains(&s, p) == (d < 0));
        double e = 1e-6;
        mg_vec2 px = {p.x + e, p.y}, mx = {p.x - e, p.y}, py = {p.x, p.y + e}, my = {p.x, p.y - e};
        double gx = (mg_shape_sdf(&s, px, NULL) - mg_shape_sdf(&s, mx, NULL)) / (2 * e);
        double gy = (mg_shape_sdf(&s, py, NULL) - mg_shape_sdf(&s, my, NULL)) / (2 * e);
        if (fabs(hypot(gx, gy) - 1) < 1e-6 && fabs(d) > 1e-3) { /* not on the medial axis */
            assert_near(g.x, gx, 1e-5);
            assert_near(g.y, gy, 1e-5);
            checked++;
        }
    }
    assert_true(checked > 2000);
    mg_shape_index_free(ix);
    mg_shape_free(&s);
}

static void test_random_booleans(void **st)
{
    (void)st;
    mg_rng rng = {2024};
    const double scales[3] = {1.0, 0.01, 10000.0};
    for (int it = 0; it < 60; it++) {
        double sc = scales[it % 3];
        mg_shape a, b, r[5];
        rand_star(&rng, &a, 5 + it % 7, sc, it % 2 ? 1.5 : 0.5);
        rand_star(&rng, &b, 4 + it % 5, sc, it % 2 ? 0.5 : 1.5);
        assert_valid(&a);
        assert_valid(&b);
        const mg_boolop ops[4] = {MG_BOOL_UNION, MG_BOOL_INTERSECTION, MG_BOOL_DIFFERENCE, MG_BOOL_XOR};
        for (int k = 0; k < 4; k++) {
            assert_int_equal(mg_shape_boolean(&a, &b, ops[k], &r[k], NULL), MG_OK);
            assert_valid(&r[k]);
        }
        assert_int_equal(mg_shape_boolean(&b, &a, MG_BOOL_DIFFERENCE, &r[4], NULL), MG_OK);
        double A = mg_shape_area(&a), B = mg_shape_area(&b), U = mg_shape_area(&r[0]);
        double X = mg_shape_area(&r[1]), D = mg_shape_area(&r[2]), XO = mg_shape_area(&r[3]);
        double D2 = mg_shape_area(&r[4]), T = 1e-9 * sc * sc;
        assert_near(U + X, A + B, T);
        assert_near(D + X, A, T);
        assert_near(D2 + X, B, T);
        assert_near(XO, U - X, T);
        /* morphology ordering and idempotence */
        double rr = mg_rng_uniform(&rng, 0.05, 0.4) * sc;
        mg_shape e, o, c, eo;
        assert_int_equal(mg_shape_erode(&r[0], rr, &e, NULL), MG_OK);
        assert_int_equal(mg_shape_open(&r[0], rr, &o, NULL), MG_OK);
        assert_int_equal(mg_shape_close(&r[0], rr, &c, NULL), MG_OK);
        assert_int_equal(mg_shape_erode(&o, rr, &eo, NULL), MG_OK);
        if (e.n)
            assert_valid(&e);
        if (o.n)
            assert_valid(&o);
        assert_valid(&c);
        double E = mg_shape_area(&e), O = mg_shape_area(&o), C = mg_shape_area(&c);
        assert_true(E <= O + T && O <= U + T && U <= C + T);
        assert_near(mg_shape_area(&eo), E, 1e-6 * sc * sc);
        mg_shape_free(&e);
        mg_shape_free(&o);
        mg_shape_free(&c);
        mg_shape_free(&eo);
        for (int k = 0; k < 5; k++)
            mg_shape_free(&r[k]);
        mg_shape_free(&a);
        mg_shape_free(&b);
    }
}

/* shared edges and vertices on a grid, with arcs on some edges */
static void test_grid_booleans(void **st)
{
    (void)st;
    mg_rng rng = {5};
    for (int it = 0; it < 80; it++) {
        mg_loop ls[3];
        mg_shape a, b, r[4];
        for (int side = 0; side < 2; side++) {
            for (int q = 0; q < 3; q++) {
                int x0 = (int)mg_rng_uniform(&rng, 0, 4), y0 = (int)mg_rng_uniform(&rng, 0, 4);
                int x1 = x0 + 1 + (int)mg_rng_uniform(&rng, 0, 3), y1 = y0 + 1 + (int)mg_rng_uniform(&rng, 0, 3);
                double b1 = mg_rng_uniform(&rng, 0, 1) < 0.3 ? tan(PI / 8) : 0.0;
                mg_vertex v[4] = {{x0, y0, 0}, {x1, y0, b1}, {x1, y1, 0}, {x0, y1, -b1}};
                ls[q] = mk_loop(v, 4);
            }
            assert_int_equal(mg_shape_from_loops(ls, 3, side ? &b : &a, NULL), MG_OK);
            for (int q = 0; q < 3; q++)
                mg_loop_free(&ls[q]);
        }
        assert_valid(&a);
        assert_valid(&b);
        const mg_boolop ops[4] = {MG_BOOL_UNION, MG_BOOL_INTERSECTION, MG_BOOL_DIFFERENCE, MG_BOOL_XOR};
        for (int k = 0; k < 4; k++) {
            assert_int_equal(mg_shape_boolean(&a, &b, ops[k], &r[k], NULL), MG_OK);
            if (r[k].n)
                assert_valid(&r[k]);
        }
        double A = mg_shape_area(&a), B = mg_shape_area(&b), U = mg_shape_area(&r[0]);
        double X = mg_shape_area(&r[1]), D = mg_shape_area(&r[2]), XO = mg_shape_area(&r[3]);
        assert_near(U + X, A + B, 1e-9);
        assert_near(D + X, A, 1e-9);
        assert_near(XO, U - X, 1e-9);
        for (int k = 0; k < 4; k++)
            mg_shape_free(&r[k]);
        mg_shape_free(&a);
        mg_shape_free(&b);
    }
}

/* the offset of a shape with arcs: a rounded square offset stays exact */
static void test_offset_arcs_scale(void **st)
{
    (void)st;
    const double scales[3] = {0.01, 1, 10000};
    for (int k = 0; k < 3; k++) {
        double sc = scales[k], w = 10 * sc, h = 4 * sc, r = 1 * sc, bb = tan(PI / 8);
        mg_vertex v[8] = {{r, 0, 0}, {w - r, 0, bb}, {w, r, 0}, {w, h - r, bb},
                          {w - r, h, 0}, {r, h, bb}, {0, h - r, 0}, {0, r, bb}};
        mg_loop l = mk_loop(v, 8);
        mg_shape s = {0};
        assert_int_equal(mg_shape_add_loop(&s, &l, NULL), MG_OK);
        mg_loop_free(&l);
        double A0 = w * h - (4 - PI) * r * r;
        double P0 = 2 * (w + h) - 8 * r + 2 * PI * r;
        for (double d = -1.5; d <= 2.0; d += 0.5) {
            if (d == 0)
                continue;
            double dd = d * sc;
            /* offsets of a convex shape: A + P d + pi d^2 while corners remain (d > -r);
             * below that the corners are sharp rectangles */
            double want = d > -1.0 ? A0 + P0 * dd + PI * dd * dd : (w + 2 * dd) * (h + 2 * dd);
            offset_check(&s, dd, want, 1);
        }
        mg_shape_free(&s);
    }
}


/* holes with islands: a 1-wide ring [0,10]^2 - [1,9]^2 around a 4x4 island */
static void test_offset_nested(void **st)
{
    (void)st;
    for (int orient = 0; orient < 2; orient++) {
        mg_shape s = {0};
        /* orient 1: every loop counter-clockwise (hand-built): re-oriented by depth */
        add_rect(&s, 0, 0, 10, 10, true);
        add_rect(&s, 1, 1, 9, 9, orient == 1);
        add_rect(&s, 3, 3, 7, 7, true);
        /* erode 0.5: the ring is exactly 2r wide, it vanishes but for 4 corner slivers
         * (0.5^2 - pi 0.5^2 / 4 each); the island shrinks to 3x3 */
        offset_check(&s, -0.5, 9 + 4 * (0.25 - PI / 16), 5);
        /* dilate 0.5: outer grows, hole shrinks, island grows */
        offset_check(&s, 0.5, (100 + 20 + PI * 0.25) - 49 + (16 + 8 + PI * 0.25), 3);
        /* dilate 1.2: the island and the outer ring fill the hole */
        offset_check(&s, 1.2, 100 + 1.2 * 40 + PI * 1.44, 1);
        mg_shape_free(&s);
    }
    /* dilation merges two close squares: same as the union of their dilations */
    mg_shape a = {0}, b = {0}, ab, da, db, dab, d2;
    add_rect(&a, 0, 0, 2, 2, true);
    add_rect(&b, 3, 0.5, 5, 2.5, true);
    assert_int_equal(mg_shape_boolean(&a, &b, MG_BOOL_UNION, &ab, NULL), MG_OK);
    assert_int_equal(ab.n, 2);
    assert_int_equal(mg_shape_dilate(&ab, 0.7, &d2, NULL), MG_OK);
    assert_int_equal(d2.n, 1);
    assert_valid(&d2);
    assert_int_equal(mg_shape_dilate(&a, 0.7, &da, NULL), MG_OK);
    assert_int_equal(mg_shape_dilate(&b, 0.7, &db, NULL), MG_OK);
    assert_int_equal(mg_shape_boolean(&da, &db, MG_BOOL_UNION, &dab, NULL), MG_OK);
    assert_near(mg_shape_area(&d2), mg_shape_area(&dab), 1e-9);
    mg_shape_free(&a);
    mg_shape_free(&b);
    mg_shape_free(&ab);
    mg_shape_free(&da);
    mg_shape_free(&db);
    mg_shape_free(&dab);
    mg_shape_free(&d2);
}

/* mg_shape_is_valid rejects what it should */
static void test_validity_checker(void **st)
{
    (void)st;
    char why[128];
    mg_shape s = {0};
    add_rect(&s, 0, 0, 2, 2, false); /* a lone CW loop */
    assert_false(mg_shape_is_valid(&s, 0, why, sizeof why));
    mg_shape_free(&s);
    mg_vertex bt[4] = {{0, 0, 0}, {1, 1, 0}, {1, 0, 0}, {0, 1, 0}}; /* bow tie */
    mg_loop l = mk_loop(bt, 4);
    assert_int_equal(mg_shape_add_loop(&s, &l, NULL), MG_OK);
    mg_loop_free(&l);
    assert_false(mg_shape_is_valid(&s, 0, why, sizeof why));
    mg_shape_free(&s);
    add_rect(&s, 0, 0, 2, 2, true);
    add_rect(&s, 1, 1, 3, 3, true); /* overlapping outers */
    assert_false(mg_shape_is_valid(&s, 0, why, sizeof why));
    assert_non_null(strstr(why, "cross"));
    mg_shape_free(&s);
    add_rect(&s, 0, 0, 2, 2, true);
    add_rect(&s, 0, 0, 2, 2, true); /* duplicated loop: overlapping spans */
    assert_false(mg_shape_is_valid(&s, 0, why, sizeof why));
    mg_shape_free(&s);
    add_circle(&s, 0, 0, 1, true);
    assert_true(mg_shape_is_valid(&s, 0, why, sizeof why));
    mg_shape_free(&s);
}


/* regression: a concave corner with a tiny turn (micro-loop at the join) used to
 * unbalance the stitch and lose a hole (found by test_geom2_props) */
static void test_offset_tiny_turn_regression(void **st)
{
    (void)st;
    mg_vertex l0[3] = {{826.88597917541347, 586.72223591510999, 0},
                       {-3243.5964043289214, 1704.9924467758738, 0},
                       {-4035.0159681548785, 106.72336787830079, 0.13991895895845938}};
    mg_vertex l1[5] = {{-1124.5679856613467, 971.44937568495175, 0},
                       {-836.80197752291406, 918.78852487204404, 0.14420781265005084},
                       {-824.04960048150895, 652.71582426248881, 0},
                       {-728.53646889186211, 376.91837133531953, 0},
                       {-1309.1272505125969, 325.24552998444437, -0.14835805878119987}};
    mg_vertex l2[2] = {{-1016.6558512194462, 626.23977195876716, 0},
                       {-1236.1798867392895, 626.23977195876716, 1}};
    mg_loop L[3] = {{l0, 3}, {l1, 5}, {l2, 2}};
    mg_shape s = {L, 3};
    assert_valid(&s);
    const double ds[3] = {0.033142413660841738, 0.1, -0.1};
    for (int k = 0; k < 3; k++) {
        mg_shape o;
        assert_int_equal(mg_shape_offset(&s, ds[k], &o, NULL), MG_OK);
        assert_int_equal(o.n, 3);
        assert_valid(&o);
        /* area change ~ perimeter x d (corners add O(d^2)) */
        double want = mg_shape_area(&s) + mg_shape_perimeter(&s) * ds[k];
        assert_near(mg_shape_area(&o), want, 1e-3 * fabs(mg_shape_perimeter(&s) * ds[k]) + 1.0);
        mg_shape_free(&o);
    }
}

/* ---- CSG ---- */
static void test_csg_eval(void **st)
{
    (void)st;
    mg_vertex r[4] = {{0, 0, 0}, {4, 0, 0}, {4, 4, 0}, {0, 4, 0}};
    mg_vertex c[2] = {{1, 2, 1}, {3, 2, 1}};
    /* intersection(A, complement(B)) = A - B */
    mg_csg *in = mg_csg_new(MG_CSG_INTERSECTION);
    mg_csg *cp = mg_csg_new(MG_CSG_COMPLEMENT);
    assert_int_equal(mg_csg_add_kid(cp, mg_csg_new_loop(c, 2), NULL), MG_OK);
    assert_int_equal(mg_csg_add_kid(in, mg_csg_new_loop(r, 4), NULL), MG_OK);
    assert_int_equal(mg_csg_add_kid(in, cp, NULL), MG_OK);
    mg_shape s;
    assert_int_equal(mg_csg_eval(in, &s, NULL), MG_OK);
    assert_near(mg_shape_area(&s), 16 - PI, 1e-9);
    assert_int_equal(s.n, 2);
    mg_shape_free(&s);
    mg_csg_free(in);
    /* bare complement: unbounded */
    mg_csg *bare = mg_csg_new(MG_CSG_COMPLEMENT);
    assert_int_equal(mg_csg_add_kid(bare, mg_csg_new_loop(c, 2), NULL), MG_OK);
    mg_error err;
    assert_int_equal(mg_csg_eval(bare, &s, &err), MG_ERR_INPUT);
    assert_non_null(strstr(err.msg, "unbounded"));
    mg_csg_free(bare);
    /* union of two overlapping rects then open */
    mg_csg *op = mg_csg_new(MG_CSG_OPEN);
    op->amount = 0.5;
    mg_csg *u = mg_csg_new(MG_CSG_UNION);
    mg_vertex r2[4] = {{4, 0, 0}, {8, 0, 0}, {8, 4, 0}, {4, 4, 0}};
    assert_int_equal(mg_csg_add_kid(u, mg_csg_new_loop(r, 4), NULL), MG_OK);
    assert_int_equal(mg_csg_add_kid(u, mg_csg_new_loop(r2, 4), NULL), MG_OK);
    assert_int_equal(mg_csg_add_kid(op, u, NULL), MG_OK);
    assert_int_equal(mg_csg_eval(op, &s, NULL), MG_OK);
    assert_near(mg_shape_area(&s), 32 - (4 - PI) * 0.25, 1e-9);
    assert_valid(&s);
    mg_shape_free(&s);
    /* negative radius */
    op->amount = -1;
    assert_int_equal(mg_csg_eval(op, &s, &err), MG_ERR_INPUT);
    mg_csg_free(op);
    /* xor of two overlapping squares, difference with several subtrahends */
    mg_csg *x = mg_csg_new(MG_CSG_DIFFERENCE);
    mg_vertex h1[4] = {{0.5, 0.5, 0}, {1.5, 0.5, 0}, {1.5, 1.5, 0}, {0.5, 1.5, 0}};
    mg_vertex h2[4] = {{2.5, 2.5, 0}, {3.5, 2.5, 0}, {3.5, 3.5, 0}, {2.5, 3.5, 0}};
    assert_int_equal(mg_csg_add_kid(x, mg_csg_new_loop(r, 4), NULL), MG_OK);
    assert_int_equal(mg_csg_add_kid(x, mg_csg_new_loop(h1, 4), NULL), MG_OK);
    assert_int_equal(mg_csg_add_kid(x, mg_csg_new_loop(h2, 4), NULL), MG_OK);
    assert_int_equal(mg_csg_eval(x, &s, NULL), MG_OK);
    assert_near(mg_shape_area(&s), 14, 1e-9);
    assert_int_equal(s.n, 3);
    assert_valid(&s);
    mg_shape_free(&s);
    mg_csg_free(x);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_area_basic),
        cmocka_unit_test(test_sdf_rect_circle),
        cmocka_unit_test(test_sdf_gradient_on_boundary),
        cmocka_unit_test(test_pseudo_sdf),
        cmocka_unit_test(test_from_loops),
        cmocka_unit_test(test_boolean_squares),
        cmocka_unit_test(test_boolean_circles),
        cmocka_unit_test(test_offset_rect),
        cmocka_unit_test(test_offset_split),
        cmocka_unit_test(test_opening_rect),
        cmocka_unit_test(test_mill_paths),
        cmocka_unit_test(test_comb),
        cmocka_unit_test(test_csg_eval),
        cmocka_unit_test(test_sdf_polyarc_gradient_index),
        cmocka_unit_test(test_random_booleans),
        cmocka_unit_test(test_grid_booleans),
        cmocka_unit_test(test_offset_arcs_scale),
        cmocka_unit_test(test_offset_nested),
        cmocka_unit_test(test_validity_checker),
        cmocka_unit_test(test_offset_tiny_turn_regression),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
