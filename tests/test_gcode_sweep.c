/* The swept-volume line solver against a brute-force oracle: the tool placed at 20001
 * points along random moves, each placement's interval found directly (a disk crossing
 * and a half-space), their hull compared with the solver's interval. Random lines along,
 * across and oblique to the tool; the fast paths also against the general solver. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include "testutil.h"

#include "gcode/gc_internal.h"

#include <math.h>
#include <stdio.h>

#define NS 20000

/* Interval of the line inside the tool at c (radius r, up from c.z), within [t0, t1]. */
static bool one_tool(mg_vec3 c, double r, mg_vec3 P, mg_vec3 D, double t0, double t1, double *a, double *b)
{
    double lo = t0, hi = t1;
    double qx = P.x - c.x, qy = P.y - c.y, A = D.x * D.x + D.y * D.y, B = qx * D.x + qy * D.y,
           C = qx * qx + qy * qy - r * r;
    if (A < 1e-20) {
        if (C > 0)
            return false;
    } else {
        double disc = B * B - A * C;
        if (disc < 0)
            return false;
        lo = fmax(lo, (-B - sqrt(disc)) / A);
        hi = fmin(hi, (-B + sqrt(disc)) / A);
    }
    if (fabs(D.z) < 1e-20) {
        if (P.z < c.z)
            return false;
    } else if (D.z > 0) {
        lo = fmax(lo, (c.z - P.z) / D.z);
    } else {
        hi = fmin(hi, (c.z - P.z) / D.z);
    }
    *a = lo;
    *b = hi;
    return hi > lo;
}

static bool oracle(mg_vec3 A, mg_vec3 B, double r, mg_vec3 P, mg_vec3 D, double t0, double t1, double *a, double *b)
{
    bool any = false;
    for (int i = 0; i <= NS; i++) {
        double s = (double)i / NS, x, y;
        mg_vec3 c = mg_v3_add(A, mg_v3_scale(mg_v3_sub(B, A), s));
        if (one_tool(c, r, P, D, t0, t1, &x, &y)) {
            *a = any ? fmin(*a, x) : x;
            *b = any ? fmax(*b, y) : y;
            any = true;
        }
    }
    return any;
}

static mg_vec3 rnd_vec(mg_rng *g, double s)
{
    return mg_v3(mg_rng_uniform(g, -s, s), mg_rng_uniform(g, -s, s), mg_rng_uniform(g, -s, s));
}

static void compare(int kind, int n)
{
    mg_rng g = {12345u + (uint64_t)kind};
    int hits = 0;
    for (int it = 0; it < n; it++) {
        mg_vec3 A = rnd_vec(&g, 5), B = mg_rng_uniform(&g, 0, 1) < 0.2 ? A : rnd_vec(&g, 5);
        if (mg_rng_uniform(&g, 0, 1) < 0.3)
            B.z = A.z; /* level moves */
        if (mg_rng_uniform(&g, 0, 1) < 0.1)
            B.x = A.x, B.y = A.y; /* plunges */
        double r = mg_rng_uniform(&g, 0.5, 4);
        mg_vec3 P = rnd_vec(&g, 8), D;
        if (kind == 0) {
            D = mg_v3(0, 0, mg_rng_uniform(&g, 0, 1) < 0.5 ? 1 : -1);
        } else {
            D = rnd_vec(&g, 1);
            if (kind == 1)
                D.z = 0;
            double l = mg_v3_len(D);
            if (l < 1e-3)
                continue;
            D = mg_v3_scale(D, 1 / l);
        }
        double t0 = -20, t1 = 20, a = 0, b = 0, oa = 0, ob = 0, ga = 0, gb = 0;
        bool got = gc_sweep_segment(A, B, r, P, D, t0, t1, &a, &b);
        bool want = oracle(A, B, r, P, D, t0, t1, &oa, &ob);
        bool gen = gc_sweep_segment_general(A, B, r, P, D, t0, t1, &ga, &gb);
        /* Placements are 1/NS of the move apart: allow what that misses at grazing angles. */
        double tol = 2e-2;
        if (want && ob - oa < tol)
            continue;
        if (got != want || (got && (fabs(a - oa) > tol || fabs(b - ob) > tol)))
            fail_msg("kind %d case %d: solver %d [%.6f, %.6f], oracle %d [%.6f, %.6f]; A %g %g %g B %g %g %g r %g "
                     "P %g %g %g D %g %g %g", kind, it, got, a, b, want, oa, ob, A.x, A.y, A.z, B.x, B.y, B.z, r,
                     P.x, P.y, P.z, D.x, D.y, D.z);
        if (got != gen || (got && (fabs(a - ga) > 1e-6 || fabs(b - gb) > 1e-6)))
            fail_msg("kind %d case %d: fast path [%.9f, %.9f] vs general %d [%.9f, %.9f]", kind, it, a, b, gen, ga, gb);
        hits += got;
    }
    print_message("kind %d: %d of %d lines hit\n", kind, hits, n);
    assert_true(hits > n / 10);
}

static void test_along(void **st)
{
    (void)st;
    compare(0, 1500);
}

static void test_across(void **st)
{
    (void)st;
    compare(1, 1500);
}

static void test_oblique(void **st)
{
    (void)st;
    compare(2, 1500);
}

/* Ramps under oblique lines, the closed form (gc_sweep_ramp) against the general (t, s)
 * region solver, on random ramps and lines, half of them aimed at the swept volume's
 * boundary (a point on the tool's wall or flat end at a random position, jittered). */
static void test_ramp_oblique(void **st)
{
    (void)st;
    mg_rng g = {4242u};
    int hits = 0, n = 200000;
    double worst = 0;
    for (int it = 0; it < n; it++) {
        mg_vec3 A = rnd_vec(&g, 5), B = rnd_vec(&g, 5);
        if (mg_rng_uniform(&g, 0, 1) < 0.3)
            B.z = A.z + mg_rng_uniform(&g, -0.5, 0.5); /* shallow ramps, as CAM writes them */
        double r = mg_rng_uniform(&g, 0.5, 4);
        mg_vec3 D = rnd_vec(&g, 1);
        double l = mg_v3_len(D);
        if (l < 1e-3 || fabs(D.z) < 1e-3 * l || hypot(D.x, D.y) < 1e-3 * l)
            continue;
        D = mg_v3_scale(D, 1 / l);
        mg_vec3 P = rnd_vec(&g, 8);
        if (it % 2) {
            double s = mg_rng_uniform(&g, 0, 1), th = mg_rng_uniform(&g, 0, 2 * MG_PI);
            mg_vec3 c = mg_v3_add(A, mg_v3_scale(mg_v3_sub(B, A), s));
            double up = mg_rng_uniform(&g, 0, 1) < 0.5 ? 0 : mg_rng_uniform(&g, 0, 3);
            double rr = up > 0 ? r : r * sqrt(mg_rng_uniform(&g, 0, 1));
            P = mg_v3_add(c, mg_v3(rr * cos(th), rr * sin(th), up));
            P = mg_v3_add(P, mg_v3_scale(rnd_vec(&g, 1), pow(10, mg_rng_uniform(&g, -9, -1))));
            P = mg_v3_sub(P, mg_v3_scale(D, mg_rng_uniform(&g, -5, 5)));
        }
        double t0 = -20, t1 = 20, a = 0, b = 0, ga = 0, gb = 0;
        bool got = gc_sweep_ramp(A, B, r, P, D, t0, t1, &a, &b);
        bool gen = gc_sweep_segment_general(A, B, r, P, D, t0, t1, &ga, &gb);
        if (got != gen) {
            /* only where the interval is a sliver at the tolerance of either solver */
            double len = got ? b - a : gb - ga;
            if (len > 1e-6)
                fail_msg("case %d: ramp %d [%.12f, %.12f], general %d [%.12f, %.12f]; A %.17g %.17g %.17g "
                         "B %.17g %.17g %.17g r %.17g P %.17g %.17g %.17g D %.17g %.17g %.17g",
                         it, got, a, b, gen, ga, gb, A.x, A.y, A.z, B.x, B.y, B.z, r, P.x, P.y, P.z, D.x, D.y, D.z);
            continue;
        }
        if (!got)
            continue;
        double e = fmax(fabs(a - ga), fabs(b - gb));
        worst = fmax(worst, e);
        if (e > 1e-7)
            fail_msg("case %d: ramp [%.12f, %.12f], general [%.12f, %.12f]; A %.17g %.17g %.17g B %.17g %.17g %.17g "
                     "r %.17g P %.17g %.17g %.17g D %.17g %.17g %.17g",
                     it, a, b, ga, gb, A.x, A.y, A.z, B.x, B.y, B.z, r, P.x, P.y, P.z, D.x, D.y, D.z);
        hits++;
    }
    print_message("ramps: %d of %d oblique lines hit, largest difference %.3g mm\n", hits, n, worst);
    assert_true(hits > n / 4);
}

/* Whether t lies in one of n spans. */
static bool in_spans(const gc_span *sp, int n, double t)
{
    for (int i = 0; i < n; i++)
        if (t >= sp[i].a && t <= sp[i].b)
            return true;
    return false;
}

/* Level arcs under oblique lines (solved in closed form as a prism over the arc's planar
 * region) against the union of 4000 chords of the arc, each solved as a segment: sampled
 * along the line, the two may differ only within the chords' sagitta of a span's end. */
static void arc_oblique(bool helix)
{
    mg_rng g = {helix ? 778u : 777u};
    int hits = 0, n = 600;
    for (int it = 0; it < n; it++) {
        mg_gc_move m = {.arc = true, .plane = MG_GC_XY};
        m.radius = mg_rng_uniform(&g, 0.5, 6);
        m.c = mg_v3(mg_rng_uniform(&g, -2, 2), mg_rng_uniform(&g, -2, 2), mg_rng_uniform(&g, -3, 3));
        m.a0 = mg_rng_uniform(&g, -MG_PI, MG_PI);
        m.sweep = mg_rng_uniform(&g, 0, 1) < 0.15 ? 2 * MG_PI : mg_rng_uniform(&g, -6, 6);
        m.a = mg_gc_move_point(&m, 0);
        m.b = mg_gc_move_point(&m, 1);
        if (helix) /* CAM's ramps descend a little per arc; some more */
            m.b.z = m.a.z - (mg_rng_uniform(&g, 0, 1) < 0.5 ? mg_rng_uniform(&g, 0.01, 0.2) : mg_rng_uniform(&g, 0.2, 3));
        double r = mg_rng_uniform(&g, 0.5, 4);
        mg_vec3 P = rnd_vec(&g, 8), D = rnd_vec(&g, 1);
        if (fabs(D.z) < 1e-2 || hypot(D.x, D.y) < 1e-2)
            continue;
        D = mg_v3_scale(D, 1 / mg_v3_len(D));
        gc_sweep sw;
        gc_sweep_init(&sw, &m, r);
        assert_true(gc_sweep_prepare(&sw));
        gc_span sp[64];
        int ns = gc_sweep_line(&sw, P, D, -20, 20, NULL, sp, 64);
        gc_sweep_release(&sw);
        assert_true(ns >= 0);
        enum { NC = 4000, NT = 2001 };
        static gc_span ch[NC];
        int nc = 0;
        mg_vec3 q0 = m.a;
        for (int i = 1; i <= NC; i++) {
            mg_vec3 q1 = mg_gc_move_point(&m, (double)i / NC);
            double a, b;
            if (gc_sweep_segment(q0, q1, r, P, D, -20, 20, &a, &b))
                ch[nc++] = (gc_span){a, b};
            q0 = q1;
        }
        /* sagitta of 4000 chords, seen along a line at any angle to the walls */
        double tol = 2e-3 / fmin(fabs(D.z), hypot(D.x, D.y));
        for (int i = 0; i < NT; i++) {
            double t = -20 + 40.0 * i / (NT - 1);
            bool got = in_spans(sp, ns, t), want = in_spans(ch, nc, t);
            if (got == want)
                continue;
            bool near = in_spans(sp, ns, t - tol) != got || in_spans(sp, ns, t + tol) != got;
            if (!near)
                fail_msg("case %d at t = %.6f: closed form %d, chords %d (R %g sweep %g r %g)", it, t, got, want,
                         m.radius, m.sweep, r);
        }
        hits += ns > 0;
    }
    print_message("%s: %d of %d oblique lines hit\n", helix ? "helices" : "level arcs", hits, n);
    assert_true(hits > n / 10);
}

static void test_level_arc_oblique(void **st)
{
    (void)st;
    arc_oblique(false);
}

/* Helices under oblique lines: the exact prism above the helix's highest point and its
 * 1 um chords below, against the union of 4000 chords. */
static void test_helix_oblique(void **st)
{
    (void)st;
    arc_oblique(true);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_along),
        cmocka_unit_test(test_across),
        cmocka_unit_test(test_oblique),
        cmocka_unit_test(test_level_arc_oblique),
        cmocka_unit_test(test_helix_oblique),
        cmocka_unit_test(test_ramp_oblique),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
