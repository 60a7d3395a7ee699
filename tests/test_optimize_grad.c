/* Gradient tests of the slice losses: every term's analytic derivative (dual numbers
 * through the witness segments) against central finite differences, on random
 * configurations with lines and arcs. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "migumi/optimize.h"
#include "optimize/opt_internal.h"
#include "testutil.h"

static mg_loop make_loop(const double *xyb, size_t n)
{
    mg_loop l = {0};
    assert_int_equal(mg_loop_init(&l, n, NULL), MG_OK);
    for (size_t i = 0; i < n; i++) {
        l.v[i].x = xyb[3 * i];
        l.v[i].y = xyb[3 * i + 1];
        l.v[i].bulge = xyb[3 * i + 2];
    }
    return l;
}

static void add_loop(mg_shape *s, const double *xyb, size_t n)
{
    mg_loop l = make_loop(xyb, n);
    assert_int_equal(mg_shape_add_loop(s, &l, NULL), MG_OK);
    mg_loop_free(&l);
}

static void add_rect(mg_shape *s, double x0, double y0, double x1, double y1, bool ccw)
{
    double ccwv[] = {x0, y0, 0, x1, y0, 0, x1, y1, 0, x0, y1, 0};
    double cwv[] = {x0, y0, 0, x0, y1, 0, x1, y1, 0, x1, y0, 0};
    add_loop(s, ccw ? ccwv : cwv, 4);
}

/* Perturb every path vertex and give every segment a random bulge. */
static void jiggle(mg_shape *s, mg_rng *rng, double dxy, double db)
{
    for (size_t l = 0; l < s->n; l++)
        for (size_t i = 0; i < s->loops[l].n; i++) {
            s->loops[l].v[i].x += mg_rng_uniform(rng, -dxy, dxy);
            s->loops[l].v[i].y += mg_rng_uniform(rng, -dxy, dxy);
            s->loops[l].v[i].bulge += mg_rng_uniform(rng, -db, db);
        }
}

/* Two stacked parts touching along y = 12 (a frozen interface), a pocket in A below it
 * and a notch in B above it, and a third cut in A facing B's notch. */
static void build_problem(mg_slice_problem *p, mg_rng *rng, double r)
{
    memset(p, 0, sizeof *p);
    p->nparts = 2;
    p->parts = calloc(2, sizeof *p->parts);
    p->ncuts = 3;
    p->cuts = calloc(3, sizeof *p->cuts);
    p->weight = 1.0;
    add_rect(&p->parts[0].fixed, -20, -12, 20, 12, true);
    add_rect(&p->parts[1].fixed, -20, 12, 20, 30, true);
    /* A: pocket [-6, 6] x [2, 10.5] */
    p->cuts[0].part = 0;
    p->cuts[0].radius = r;
    add_rect(&p->cuts[0].design, -6, 2, 6, 10.5, true);
    add_rect(&p->cuts[0].path, -6 + r, 2 + r, 6 - r, 10.5 - r + 0.9, true);
    jiggle(&p->cuts[0].path, rng, 0.3, 0.25);
    /* B: notch [-4, 4] x [9, 16] reaching down into A's pocket */
    p->cuts[1].part = 1;
    p->cuts[1].radius = r;
    add_rect(&p->cuts[1].design, -4, 9, 4, 16, true);
    double oct[] = {-4 + r, 9 + r, 0, -1, 9 + 0.5 * r, 0.3, 4 - r, 9 + r, 0, 4 - r, 16 - r, 0, -4 + r, 16 - r, 0};
    add_loop(&p->cuts[1].path, oct, 5);
    jiggle(&p->cuts[1].path, rng, 0.3, 0.25);
    /* A: a second small pocket beside the first */
    p->cuts[2].part = 0;
    p->cuts[2].radius = 0.8 * r;
    add_rect(&p->cuts[2].design, 7, 4, 12, 11, true);
    add_rect(&p->cuts[2].path, 7 + 0.8 * r, 4 + 0.8 * r, 12 - 0.8 * r, 11 - 0.8 * r, true);
    jiggle(&p->cuts[2].path, rng, 0.2, 0.2);
}

static double loss_at(const mg_slice_problem *p, const mg_opt_options *o, unsigned terms)
{
    mg_slice_terms t;
    assert_int_equal(mg_slice_loss(p, o, NULL, terms, &t, NULL, NULL), MG_OK);
    return t.total;
}

/* Returns the worst relative error and fails above tol. */
static double check_grad(mg_slice_problem *p, const mg_opt_options *o, unsigned terms, const char *name,
                         double tol)
{
    size_t n = mg_slice_nvars(p);
    double *x = calloc(n, sizeof *x), *g = calloc(n, sizeof *g), *fd = calloc(n, sizeof *fd);
    assert_non_null(x);
    mg_slice_get_vars(p, x);
    mg_slice_terms t;
    assert_int_equal(mg_slice_loss(p, o, NULL, terms, &t, g, NULL), MG_OK);
    double gmax = 0.0;
    for (size_t k = 0; k < n; k++) {
        double h = (k % 3 == 2) ? 1e-6 : 1e-5;
        double keep = x[k];
        x[k] = keep + h;
        mg_slice_set_vars(p, x);
        double lp = loss_at(p, o, terms);
        x[k] = keep - h;
        mg_slice_set_vars(p, x);
        double lm = loss_at(p, o, terms);
        x[k] = keep;
        mg_slice_set_vars(p, x);
        fd[k] = (lp - lm) / (2.0 * h);
        gmax = fmax(gmax, fabs(fd[k]));
    }
    double worst = 0.0;
    size_t wk = 0;
    for (size_t k = 0; k < n; k++) {
        double e = fabs(g[k] - fd[k]) / fmax(fabs(fd[k]), 1e-3 * gmax + 1e-12);
        if (e > worst) {
            worst = e;
            wk = k;
        }
    }
    printf("  %-9s value %.6e  samples S %zu P %zu occ %zu B %zu F %zu  |g|max %.3e  worst rel err %.2e (var %zu: %.9e vs fd %.9e)\n",
           name, t.total, t.n_surface, t.n_path, t.n_occ, t.n_boundary, t.n_free, gmax, worst, wk, g[wk], fd[wk]);
    assert_true(worst <= tol);
    free(x);
    free(g);
    free(fd);
    return worst;
}

static void test_dseg_matches_sampler(void **state)
{
    (void)state;
    mg_rng rng = {12345};
    for (int trial = 0; trial < 200; trial++) {
        mg_vertex a = {mg_rng_uniform(&rng, -5, 5), mg_rng_uniform(&rng, -5, 5), mg_rng_uniform(&rng, -1.5, 1.5)};
        mg_vertex b = {mg_rng_uniform(&rng, -5, 5), mg_rng_uniform(&rng, -5, 5), 0};
        if (trial % 7 == 0)
            a.bulge = 0.0;
        double t = mg_rng_uniform(&rng, 0, 1);
        mg_vec2 dp[5];
        mg_sample_point_derivs(a, b, t, dp);
        dseg S = {dn_var(a.x, 0), dn_var(a.y, 1), dn_var(b.x, 2), dn_var(b.y, 3), dn_var(a.bulge, 4)};
        dn px, py;
        dseg_point(&S, t, &px, &py);
        mg_vec2 q = pseg_point(a, b, t);
        assert_near(px.v, q.x, 1e-12 * (1 + fabs(q.x)));
        assert_near(py.v, q.y, 1e-12 * (1 + fabs(q.y)));
        for (int k = 0; k < 5; k++) {
            assert_near(px.d[k], dp[k].x, 1e-9);
            assert_near(py.d[k], dp[k].y, 1e-9);
        }
        /* nearest-point distance agrees with the kernel's exact SDF distance */
        mg_vec2 x = {mg_rng_uniform(&rng, -8, 8), mg_rng_uniform(&rng, -8, 8)};
        double tt;
        double d = pseg_nearest(a, b, x, &tt);
        mg_vec2 pn = pseg_point(a, b, tt);
        assert_near(d, hypot(x.x - pn.x, x.y - pn.y), 1e-9);
    }
}

static void test_sdf_matches_kernel(void **state)
{
    (void)state;
    mg_shape s = {0};
    double pts[] = {0, 0, 0.3, 10, 0, 0, 10, 8, -0.4, 4, 6, 0.2, 0, 8, 0};
    add_loop(&s, pts, 5);
    double hole[] = {3, 2, 0, 3, 4, 0.5, 6, 4, 0, 6, 2, 0};
    add_loop(&s, hole, 4);
    mg_rng rng = {99};
    for (int k = 0; k < 500; k++) {
        mg_vec2 x = {mg_rng_uniform(&rng, -3, 13), mg_rng_uniform(&rng, -3, 11)};
        double a = oshape_sdf(&s, x, NULL);
        double b = mg_shape_sdf(&s, x, NULL);
        assert_near(a, b, 1e-9);
    }
    mg_shape_free(&s);
}

static void test_grad_random(void **state)
{
    (void)state;
    mg_opt_options o;
    mg_opt_options_default(&o);
    const double tol = 1e-5;
    o.grid = 0.8;
    for (uint64_t seed = 2; seed <= 3; seed++) {
        mg_rng rng = {seed * 7919};
        mg_slice_problem p;
        build_problem(&p, &rng, 1.5);
        printf("seed %llu: %zu variables\n", (unsigned long long)seed, mg_slice_nvars(&p));
        check_grad(&p, &o, MG_TERM_S, "surface", tol);
        check_grad(&p, &o, MG_TERM_P, "path", tol);
        check_grad(&p, &o, MG_TERM_OCC, "occupancy", tol);
        check_grad(&p, &o, MG_TERM_B, "boundary", tol);
        check_grad(&p, &o, MG_TERM_FREE, "free wall", tol);
        if (seed == 2)
            check_grad(&p, &o, MG_TERM_ALL, "total", tol);
        mg_slice_problem_free(&p);
    }
}

/* The same on an MO initialisation (kernel erosion: arcs around reflex corners). */
static void test_grad_mo_init(void **state)
{
    (void)state;
    mg_opt_options o;
    mg_opt_options_default(&o);
    o.grid = 1.0;
    mg_slice_problem p;
    memset(&p, 0, sizeof p);
    p.nparts = 2;
    p.parts = calloc(2, sizeof *p.parts);
    p.ncuts = 2;
    p.cuts = calloc(2, sizeof *p.cuts);
    p.weight = 1.0;
    add_rect(&p.parts[0].fixed, -15, -15, 15, 15, true);
    add_rect(&p.parts[1].fixed, -15, -15, 15, 15, true);
    p.cuts[0].part = 0;
    p.cuts[0].radius = 3.175;
    add_rect(&p.cuts[0].design, -6, -6, 6, 6, true);
    p.cuts[1].part = 1;
    p.cuts[1].radius = 3.175;
    add_rect(&p.cuts[1].design, -20, -20, 20, 20, true);
    add_rect(&p.cuts[1].design, -6, -6, 6, 6, false);
    assert_int_equal(mg_slice_init_mo(&p, &o, NULL), MG_OK);
    mg_rng rng = {4242};
    jiggle(&p.cuts[0].path, &rng, 0.2, 0.1);
    jiggle(&p.cuts[1].path, &rng, 0.2, 0.1);
    printf("MO init: %zu variables\n", mg_slice_nvars(&p));
    check_grad(&p, &o, MG_TERM_S, "surface", 1e-5);
    check_grad(&p, &o, MG_TERM_P, "path", 1e-5);
    check_grad(&p, &o, MG_TERM_OCC, "occupancy", 1e-5);
    check_grad(&p, &o, MG_TERM_FREE, "free wall", 1e-5);
    mg_slice_problem_free(&p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_dseg_matches_sampler),
        cmocka_unit_test(test_sdf_matches_kernel),
        cmocka_unit_test(test_grad_random),
        cmocka_unit_test(test_grad_mo_init),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
