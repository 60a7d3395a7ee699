/* The kernel's interchangeable spatial queries give the same answers, bit for bit, on
 * random shapes (polyarcs, combs, several loops) and random points (far, near the
 * boundary, at distance ~r, on vertices): what lets the offset filter and the
 * arrangement pick an index by speed alone (docs/geometry.md §3.2, §3.3).
 *
 * - "any segment closer than r": the BVH walk, the bands (at 4 and 12 entries per
 *   segment) and this file's linear scan of every segment; a band witness is itself
 *   closer than r;
 * - ray parity: the BVH walk, the bands and the linear scan along the ray direction
 *   the tree picks (at every point, on the boundary too);
 * - candidate pairs: the sorted tree, the tree in chain order and every pair of boxes
 *   (as sets of pairs, each found once). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "testutil.h"

#include "geom2/kernel.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A random shape as kernel segments: one to three star-shaped polyarc loops (some
 * nested, some side by side), or a comb with thin and wide teeth. */
static size_t make_segs(mg_rng *rng, int kind, gseg **g)
{
    mg_shape s = {0};
    mg_vertex v[400];
    if (kind == 0) {
        int nl = 1 + (int)(mg_rng_next(rng) % 3);
        for (int l = 0; l < nl; l++) {
            size_t n = 3 + (size_t)(mg_rng_next(rng) % 120);
            double cx = l == 2 ? 80.0 : 0.0, R = l == 1 ? 12.0 : 30.0;
            for (size_t i = 0; i < n; i++) {
                double a = 2.0 * MG_PI * (double)i / (double)n, r = R * mg_rng_uniform(rng, 0.5, 1.0);
                double b = mg_rng_uniform(rng, 0.0, 1.0) < 0.5 ? mg_rng_uniform(rng, -0.6, 0.6) : 0.0;
                v[i] = (mg_vertex){cx + r * cos(a), r * sin(a), b};
            }
            mg_loop L = {v, n};
            assert_ok(mg_shape_add_loop(&s, &L, NULL), NULL);
        }
    } else {
        size_t teeth = 5 + (size_t)(mg_rng_next(rng) % 90), k = 0;
        double x = 0.0;
        v[k++] = (mg_vertex){0, 0, 0};
        double xs[100];
        for (size_t t = 0; t < teeth; t++)
            x = xs[t] = x + mg_rng_uniform(rng, 0.5, 8.0);
        v[k++] = (mg_vertex){x, 0, 0};
        for (size_t t = teeth; t-- > 0;) {
            double xr = xs[t], w = mg_rng_uniform(rng, 0.2, 0.9) * (xr - (t ? xs[t - 1] : 0.0));
            double h = 10.0 + mg_rng_uniform(rng, 1.0, 30.0);
            v[k++] = (mg_vertex){xr, h, 0};
            v[k++] = (mg_vertex){xr - w, h, 0};
            v[k++] = (mg_vertex){xr - w, 10.0, 0};
        }
        mg_loop L = {v, k};
        assert_ok(mg_shape_add_loop(&s, &L, NULL), NULL);
    }
    size_t n = 0, cap = 0;
    *g = NULL;
    assert_ok(gsegs_from_loops(s.loops, s.n, 0, g, &n, &cap, NULL), NULL);
    mg_shape_free(&s);
    return n;
}

/* A point near segment i (on it, at about r from it, or at a vertex) or anywhere. */
static mg_vec2 pick_point(mg_rng *rng, const gseg *g, size_t n, double r, const mg_bbox2 *bb)
{
    unsigned what = (unsigned)(mg_rng_next(rng) % 4);
    const gseg *s = &g[mg_rng_next(rng) % n];
    if (what == 0)
        return s->a;
    if (what == 3) {
        mg_vec2 p = {mg_rng_uniform(rng, bb->minx - r, bb->maxx + r), mg_rng_uniform(rng, bb->miny - r, bb->maxy + r)};
        return p;
    }
    mg_vec2 m = mg_seg_point(s, mg_rng_uniform(rng, 0.0, 1.0)), t = mg_seg_tangent(s, 0.5);
    double off = what == 1 ? r * mg_rng_uniform(rng, 0.99, 1.01) : mg_rng_uniform(rng, -2.0 * r, 2.0 * r);
    mg_vec2 p = {m.x - off * t.y, m.y + off * t.x};
    return p;
}

static mg_bbox2 box_of(const gseg *g, size_t n)
{
    mg_bbox2 bb = {INFINITY, INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < n; i++) {
        bb.minx = fmin(bb.minx, g[i].bb.minx);
        bb.miny = fmin(bb.miny, g[i].bb.miny);
        bb.maxx = fmax(bb.maxx, g[i].bb.maxx);
        bb.maxy = fmax(bb.maxy, g[i].bb.maxy);
    }
    return bb;
}

static void test_within_and_parity(void **state)
{
    (void)state;
    mg_rng rng = {0x717565726965ULL};
    size_t checks = 0, parity_checks = 0;
    for (int shape = 0; shape < 120; shape++) {
        gseg *g = NULL;
        size_t n = make_segs(&rng, shape % 2, &g);
        assert_true(n > 0);
        bvh t;
        pgrid p4, p12;
        assert_ok(bvh_build(&t, g, n, NULL), NULL);
        assert_ok(pgrid_build_sized(&p4, g, n, 4, NULL), NULL);
        assert_ok(pgrid_build(&p12, g, n, NULL), NULL);
        mg_bbox2 bb = box_of(g, n);
        for (int q = 0; q < 400; q++) {
            double r = mg_rng_uniform(&rng, 0.05, 6.0);
            mg_vec2 p = pick_point(&rng, g, n, r, &bb);
            bool scan = false;
            for (size_t i = 0; i < n && !scan; i++)
                scan = gseg_within(&g[i], p, r);
            size_t w4 = SIZE_MAX, w12 = SIZE_MAX, wt = SIZE_MAX;
            bool a4 = pgrid_any_within(&p4, p, r, &w4), a12 = pgrid_any_within(&p12, p, r, &w12);
            bool at = bvh_within_witness(&t, p, r, -1, &wt);
            if (a4 != scan || a12 != scan || at != scan || bvh_any_within(&t, p, r) != scan)
                fail_msg("shape %d query %d: within %.17g of (%.17g, %.17g): scan %d, tree %d, bands(4) %d, "
                         "bands(12) %d",
                         shape, q, r, p.x, p.y, scan, at, a4, a12);
            if (scan && (!gseg_within(&g[w4], p, r) || !gseg_within(&g[w12], p, r) || !gseg_within(&g[wt], p, r)))
                fail_msg("shape %d query %d: a witness is not within %.17g", shape, q, r);
            checks++;
            /* parity (on the boundary too: the indexes only skip segments whose box
             * the ray misses, which gseg_ray_cross counts as 0) */
            int dir = parity_ray_dir(&t.nodes[0].bb, p, -1), cnt = 0;
            for (size_t i = 0; i < n; i++)
                cnt += gseg_ray_cross(&g[i], p, dir);
            int pt = bvh_parity(&t, p, -1, -1), b4 = pgrid_parity(&p4, p, -1), b12 = pgrid_parity(&p12, p, -1);
            if (pt != (cnt & 1) || b4 != (cnt & 1) || b12 != (cnt & 1))
                fail_msg("shape %d query %d: parity at (%.17g, %.17g): scan %d, tree %d, bands(4) %d, bands(12) %d",
                         shape, q, p.x, p.y, cnt & 1, pt, b4, b12);
            parity_checks++;
        }
        bvh_free(&t);
        pgrid_free(&p4);
        pgrid_free(&p12);
        free(g);
    }
    printf("  %zu distance and %zu parity queries agree\n", checks, parity_checks);
}

typedef struct pair_set {
    unsigned char *seen; /* n x n */
    size_t n, count;
    int dup;
} pair_set;

static int add_pair(size_t i, size_t j, void *user)
{
    pair_set *ps = user;
    if (i >= j || j >= ps->n)
        return 1;
    unsigned char *c = &ps->seen[i * ps->n + j];
    if (*c)
        ps->dup = 1;
    *c = 1;
    ps->count++;
    return 0;
}

static void test_pairs(void **state)
{
    (void)state;
    mg_rng rng = {0x7061697273ULL};
    for (int shape = 0; shape < 60; shape++) {
        gseg *g = NULL;
        size_t n = make_segs(&rng, shape % 2, &g);
        double pad = mg_rng_uniform(&rng, 0.0, 0.5);
        pair_set all = {calloc(n * n, 1), n, 0, 0}, sorted = {calloc(n * n, 1), n, 0, 0},
                 chain = {calloc(n * n, 1), n, 0, 0};
        assert_non_null(all.seen);
        assert_non_null(sorted.seen);
        assert_non_null(chain.seen);
        assert_int_equal(seg_pairs_all(g, n, pad, add_pair, &all), 0);
        bvh t1, t2;
        assert_ok(bvh_build(&t1, g, n, NULL), NULL);
        assert_ok(bvh_build_seq(&t2, g, n, NULL), NULL);
        assert_int_equal(bvh_pairs(&t1, pad, add_pair, &sorted), 0);
        assert_int_equal(bvh_pairs(&t2, pad, add_pair, &chain), 0);
        assert_false(all.dup || sorted.dup || chain.dup);
        assert_true(all.count > 0);
        assert_int_equal(sorted.count, all.count);
        assert_int_equal(chain.count, all.count);
        assert_memory_equal(sorted.seen, all.seen, n * n);
        assert_memory_equal(chain.seen, all.seen, n * n);
        bvh_free(&t1);
        bvh_free(&t2);
        free(all.seen);
        free(sorted.seen);
        free(chain.seen);
        free(g);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_within_and_parity),
        cmocka_unit_test(test_pairs),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
