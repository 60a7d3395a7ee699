/* mg_shape_sample and mg_sample_point_derivs: sample positions against an independent
 * arc evaluation (centre/radius/angles from mg_seg_arc), counts, weights, normals, error
 * handling, and a finite-difference check of every derivative, arcs included. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "testutil.h"

#include "migumi/geom2.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Reference point at sweep fraction t, computed from centre and angles (not the chord
 * frame sample.c uses). */
static mg_vec2 ref_point(mg_vertex a, mg_vertex b, double t)
{
    mg_arc arc;
    mg_vec2 p;
    if (!mg_seg_arc(a, b, &arc)) {
        p.x = a.x + t * (b.x - a.x);
        p.y = a.y + t * (b.y - a.y);
        return p;
    }
    double ang = arc.a0 + t * arc.sweep;
    p.x = arc.c.x + arc.r * cos(ang);
    p.y = arc.c.y + arc.r * sin(ang);
    return p;
}

static double ref_length(mg_vertex a, mg_vertex b)
{
    mg_arc arc;
    if (!mg_seg_arc(a, b, &arc))
        return hypot(b.x - a.x, b.y - a.y);
    return arc.r * fabs(arc.sweep);
}

static mg_vertex param_vertex(const double q[5], int which)
{
    mg_vertex v = which == 0 ? (mg_vertex){q[0], q[1], q[4]} : (mg_vertex){q[2], q[3], 0.0};
    return v;
}

/* Central finite difference of ref_point w.r.t. parameter k. */
static mg_vec2 fd_deriv(const double q0[5], double t, int k, double h)
{
    double qp[5], qm[5];
    memcpy(qp, q0, sizeof qp);
    memcpy(qm, q0, sizeof qm);
    qp[k] += h;
    qm[k] -= h;
    mg_vec2 pp = ref_point(param_vertex(qp, 0), param_vertex(qp, 1), t);
    mg_vec2 pm = ref_point(param_vertex(qm, 0), param_vertex(qm, 1), t);
    mg_vec2 d = {(pp.x - pm.x) / (2 * h), (pp.y - pm.y) / (2 * h)};
    return d;
}

static void test_derivs_fd(void **state)
{
    (void)state;
    mg_rng rng = {12345};
    static const double bulges[] = {0.25, -0.25, 1.0, -1.0, 0.01, -0.003, 2.5, -4.0, 0.7, -0.95};
    size_t checked = 0;
    for (int iter = 0; iter < 2000; iter++) {
        double scale = pow(10.0, mg_rng_uniform(&rng, -2.0, 4.0));
        double q[5];
        for (int k = 0; k < 4; k++)
            q[k] = mg_rng_uniform(&rng, -scale, scale);
        if (hypot(q[2] - q[0], q[3] - q[1]) < 1e-3 * scale)
            continue;
        q[4] = iter < 10 ? bulges[iter] : mg_rng_uniform(&rng, -3.0, 3.0);
        if (fabs(q[4]) < 1e-3) /* FD of the centre/angle form is ill-conditioned there */
            continue;
        double t = iter % 7 == 0 ? (iter % 14 == 0 ? 0.0 : 1.0) : mg_rng_uniform(&rng, 0.0, 1.0);
        mg_vec2 dp[5];
        mg_sample_point_derivs(param_vertex(q, 0), param_vertex(q, 1), t, dp);
        double chord = hypot(q[2] - q[0], q[3] - q[1]);
        for (int k = 0; k < 5; k++) {
            /* Step relative to the parameter's own scale: coordinates ~ chord, bulge ~ 1. */
            double h = k < 4 ? 1e-6 * chord : 1e-6 * fmax(fabs(q[4]), 1e-2);
            mg_vec2 fd = fd_deriv(q, t, k, h);
            /* Position derivatives are dimensionless (~1); bulge derivative ~ chord * (1+b^2). */
            double mag = k < 4 ? 1.0 : chord * (1.0 + q[4] * q[4]) / fmin(fabs(q[4]) + 0.1, 1.0);
            double tol = 1e-6 * fmax(mag, hypot(fd.x, fd.y));
            assert_near(dp[k].x, fd.x, tol);
            assert_near(dp[k].y, fd.y, tol);
            checked++;
        }
    }
    assert_true(checked > 5000);
}

/* At and near bulge 0 the parametrisation is smooth: derivatives are those of the line,
 * and d p / d bulge = -2 t (1 - t) R90 (b - a). */
static void test_derivs_straight_and_tiny(void **state)
{
    (void)state;
    mg_vertex a = {1.0, 2.0, 0.0}, b = {4.0, 6.0, 0.0};
    static const double ts[] = {0.0, 0.1, 0.5, 0.77, 1.0};
    for (size_t i = 0; i < sizeof ts / sizeof ts[0]; i++) {
        double t = ts[i];
        mg_vec2 dp[5];
        a.bulge = 0.0;
        mg_sample_point_derivs(a, b, t, dp);
        assert_near(dp[0].x, 1 - t, 1e-15);
        assert_near(dp[0].y, 0, 1e-15);
        assert_near(dp[1].x, 0, 1e-15);
        assert_near(dp[1].y, 1 - t, 1e-15);
        assert_near(dp[2].x, t, 1e-15);
        assert_near(dp[2].y, 0, 1e-15);
        assert_near(dp[3].x, 0, 1e-15);
        assert_near(dp[3].y, t, 1e-15);
        double ex = -2 * t * (1 - t) * -(b.y - a.y), ey = -2 * t * (1 - t) * (b.x - a.x);
        assert_near(dp[4].x, ex, 1e-14);
        assert_near(dp[4].y, ey, 1e-14);
        /* Two-sided FD across bulge 0. */
        double q[5] = {a.x, a.y, b.x, b.y, 0.0};
        mg_vec2 fd = fd_deriv(q, t, 4, 1e-3);
        assert_near(dp[4].x, fd.x, 1e-5);
        assert_near(dp[4].y, fd.y, 1e-5);
        /* Tiny bulges: continuous with bulge 0 (no cancellation blow-up). */
        static const double tiny[] = {1e-300, -1e-200, 1e-12, -1e-9, 1e-6, -1e-4, 3e-3};
        for (size_t j = 0; j < sizeof tiny / sizeof tiny[0]; j++) {
            mg_vec2 d2[5];
            a.bulge = tiny[j];
            mg_sample_point_derivs(a, b, t, d2);
            double tol = 20.0 * fabs(tiny[j]) + 1e-13;
            for (int k = 0; k < 5; k++) {
                assert_near(d2[k].x, dp[k].x, tol * 10.0);
                assert_near(d2[k].y, dp[k].y, tol * 10.0);
            }
        }
        a.bulge = 0.0;
    }
}

/* Derivatives must also be right for the points mg_shape_sample returns, i.e. the
 * sample points must be the same function of the parameters. */
static void test_sample_points_match_reference(void **state)
{
    (void)state;
    mg_rng rng = {777};
    for (int iter = 0; iter < 300; iter++) {
        double scale = pow(10.0, mg_rng_uniform(&rng, -2.0, 4.0));
        size_t n = 3 + (size_t)(mg_rng_next(&rng) % 8);
        mg_loop l;
        assert_int_equal(mg_loop_init(&l, n, NULL), MG_OK);
        /* A star-ish CCW polygon with random bulges (validity is not needed here). */
        for (size_t i = 0; i < n; i++) {
            double ang = 2 * MG_PI * (double)i / (double)n;
            double rad = scale * mg_rng_uniform(&rng, 0.5, 1.0);
            l.v[i].x = rad * cos(ang);
            l.v[i].y = rad * sin(ang);
            l.v[i].bulge = iter % 3 == 0 ? 0.0 : mg_rng_uniform(&rng, -1.5, 1.5);
        }
        mg_shape s = {&l, 1};
        double spacing = scale * mg_rng_uniform(&rng, 0.01, 0.5);
        mg_sample *smp = NULL;
        size_t ns = 0;
        assert_int_equal(mg_shape_sample(&s, spacing, &smp, &ns, NULL), MG_OK);
        size_t expect = 0;
        double perim = 0.0;
        for (size_t i = 0; i < n; i++) {
            double len = ref_length(l.v[i], l.v[(i + 1) % n]);
            perim += len;
            expect += (size_t)ceil(len / spacing);
        }
        assert_int_equal(ns, expect);
        double sumds = 0.0;
        size_t prev_seg = 0, k_in_seg = 0;
        for (size_t k = 0; k < ns; k++) {
            const mg_sample *q = &smp[k];
            assert_int_equal(q->loop, 0);
            assert_true(q->seg < n);
            assert_true(q->seg >= prev_seg);
            if (q->seg != prev_seg)
                k_in_seg = 0;
            prev_seg = q->seg;
            mg_vertex a = l.v[q->seg], b = l.v[(q->seg + 1) % n];
            double len = ref_length(a, b);
            size_t m = (size_t)ceil(len / spacing);
            assert_near(q->t, ((double)k_in_seg + 0.5) / (double)m, 1e-15);
            k_in_seg++;
            assert_true(q->ds <= spacing * (1 + 1e-12));
            sumds += q->ds;
            mg_vec2 r = ref_point(a, b, q->t);
            /* The reference goes through the centre: for small bulges it is only good to
             * ~eps * radius. */
            mg_arc arc;
            double ref_scale = mg_seg_arc(a, b, &arc) ? fmax(scale, arc.r) : scale;
            assert_near(q->p.x, r.x, 1e-13 * ref_scale);
            assert_near(q->p.y, r.y, 1e-13 * ref_scale);
            /* Unit normal, perpendicular to the tangent, pointing to the right of travel. */
            assert_near(hypot(q->normal.x, q->normal.y), 1.0, 1e-12);
            double dt = 1e-6;
            mg_vec2 r0 = ref_point(a, b, fmax(q->t - dt, 0)), r1 = ref_point(a, b, fmin(q->t + dt, 1));
            double tx = r1.x - r0.x, ty = r1.y - r0.y, tl = hypot(tx, ty);
            assert_near((tx * q->normal.x + ty * q->normal.y) / tl, 0.0, 1e-6);
            assert_true(tx * q->normal.y - ty * q->normal.x < 0); /* normal is right of tangent */
        }
        assert_near(sumds, perim, 1e-12 * perim);
        free(smp);
        mg_loop_free(&l);
    }
}

/* A disc of radius 2 (two CCW half-circle arcs) with a CW square hole: outward normals
 * point away from the centre on the rim and toward the centre on the hole. */
static void test_normals_outward(void **state)
{
    (void)state;
    mg_vertex outer[2] = {{2, 0, 1.0}, {-2, 0, 1.0}};
    mg_vertex hole[4] = {{-0.5, -0.5, 0}, {-0.5, 0.5, 0}, {0.5, 0.5, 0}, {0.5, -0.5, 0}};
    mg_loop loops[2] = {{outer, 2}, {hole, 4}};
    mg_shape s = {loops, 2};
    mg_sample *smp = NULL;
    size_t n = 0;
    assert_int_equal(mg_shape_sample(&s, 0.1, &smp, &n, NULL), MG_OK);
    size_t rim = (size_t)ceil(2 * MG_PI / 0.1) * 2, sq = 4 * 10;
    assert_int_equal(n, rim + sq);
    double sum_rim = 0, sum_hole = 0;
    for (size_t k = 0; k < n; k++) {
        const mg_sample *q = &smp[k];
        double radial = q->p.x * q->normal.x + q->p.y * q->normal.y;
        if (q->loop == 0) {
            assert_near(hypot(q->p.x, q->p.y), 2.0, 1e-14);
            assert_near(radial, 2.0, 1e-13);
            sum_rim += q->ds;
        } else {
            assert_true(radial < 0);
            assert_near(fmax(fabs(q->p.x), fabs(q->p.y)), 0.5, 1e-15);
            sum_hole += q->ds;
        }
    }
    assert_near(sum_rim, 4 * MG_PI, 1e-13);
    assert_near(sum_hole, 4.0, 1e-14);
    free(smp);
}

static void test_errors(void **state)
{
    (void)state;
    mg_vertex sq[4] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    mg_loop l = {sq, 4};
    mg_shape s = {&l, 1};
    mg_sample *smp = (mg_sample *)&l;
    size_t n = 99;
    mg_error err;
    static const double bad[] = {0.0, -1.0, NAN, INFINITY, 1e-300};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        mg_error_clear(&err);
        assert_int_equal(mg_shape_sample(&s, bad[i], &smp, &n, &err), MG_ERR_INPUT);
        assert_int_equal(err.code, MG_ERR_INPUT);
        assert_null(smp);
        assert_int_equal(n, 0);
    }
    sq[2].x = NAN;
    assert_int_equal(mg_shape_sample(&s, 0.1, &smp, &n, &err), MG_ERR_INPUT);
    sq[2].x = 1;
    sq[1].bulge = INFINITY;
    assert_int_equal(mg_shape_sample(&s, 0.1, &smp, &n, &err), MG_ERR_INPUT);
    sq[1].bulge = 0;
    /* Empty shape and a zero-length segment (duplicate vertex) give no samples there. */
    mg_shape empty = {NULL, 0};
    assert_int_equal(mg_shape_sample(&empty, 0.1, &smp, &n, NULL), MG_OK);
    assert_int_equal(n, 0);
    assert_null(smp);
    mg_vertex dup[5] = {{0, 0, 0}, {1, 0, 0.5}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    mg_loop ld = {dup, 5};
    mg_shape sd = {&ld, 1};
    assert_int_equal(mg_shape_sample(&sd, 0.25, &smp, &n, NULL), MG_OK);
    assert_int_equal(n, 16);
    for (size_t k = 0; k < n; k++)
        assert_true(smp[k].seg != 1);
    free(smp);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_derivs_fd),
        cmocka_unit_test(test_derivs_straight_and_tiny),
        cmocka_unit_test(test_sample_points_match_reference),
        cmocka_unit_test(test_normals_outward),
        cmocka_unit_test(test_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
