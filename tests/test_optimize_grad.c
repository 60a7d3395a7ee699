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
#include "optimize/slice_ctx.h"
#include "optimize/slice_entropy.h"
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

/* The 2D square peg (12 mm) in a pocket of a 30 mm block, both at r = 3.175, at its
 * MO initialisation. */
static void square_peg(mg_slice_problem *p, const mg_opt_options *o)
{
    memset(p, 0, sizeof *p);
    p->nparts = 2;
    p->parts = calloc(2, sizeof *p->parts);
    p->ncuts = 2;
    p->cuts = calloc(2, sizeof *p->cuts);
    p->weight = 1.0;
    add_rect(&p->parts[0].fixed, -15, -15, 15, 15, true);
    add_rect(&p->parts[1].fixed, -15, -15, 15, 15, true);
    p->cuts[0].part = 0;
    p->cuts[0].radius = 3.175;
    add_rect(&p->cuts[0].design, -6, -6, 6, 6, true);
    p->cuts[1].part = 1;
    p->cuts[1].radius = 3.175;
    add_rect(&p->cuts[1].design, -20, -20, 20, 20, true);
    add_rect(&p->cuts[1].design, -6, -6, 6, 6, false);
    assert_int_equal(mg_slice_init_mo(p, o, NULL), MG_OK);
}

/* The same on an MO initialisation (kernel erosion: arcs around reflex corners). */
static void test_grad_mo_init(void **state)
{
    (void)state;
    mg_opt_options o;
    mg_opt_options_default(&o);
    o.grid = 1.0;
    mg_slice_problem p;
    square_peg(&p, &o);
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

/* ---- entropy down-weighting of ambiguous L_P samples (3+ parts) ---- */

/* Three parts in one stock square: A keeps a 12 x 12 peg, B the left half of the ring
 * around it, C the right half (mirror images). B and C meet A's peg at the T-junctions
 * x = 0, y = +-6, so A's mill-path points there lie near two opposing mill paths.
 * Mill paths: MO, erode(design, r_start * r). */
static void tee_problem(mg_slice_problem *p, double r, double r_start)
{
    memset(p, 0, sizeof *p);
    p->nparts = 3;
    p->parts = calloc(3, sizeof *p->parts);
    p->ncuts = 3;
    p->cuts = calloc(3, sizeof *p->cuts);
    p->weight = 1.0;
    for (size_t k = 0; k < 3; k++) {
        add_rect(&p->parts[k].fixed, -15, -15, 15, 15, true);
        p->cuts[k].part = k;
        p->cuts[k].radius = r;
    }
    add_rect(&p->cuts[0].design, -20, -20, 20, 20, true);
    add_rect(&p->cuts[0].design, -6, -6, 6, 6, false);
    double b[] = {-6, -6, 0, 0, -6, 0, 0, -20, 0, 20, -20, 0, 20, 20, 0, 0, 20, 0, 0, 6, 0, -6, 6, 0};
    double c[] = {6, 6, 0, 0, 6, 0, 0, 20, 0, -20, 20, 0, -20, -20, 0, 0, -20, 0, 0, -6, 0, 6, -6, 0};
    add_loop(&p->cuts[1].design, b, 8);
    add_loop(&p->cuts[2].design, c, 8);
    mg_opt_options o;
    mg_opt_options_default(&o);
    o.r_start = r_start;
    assert_int_equal(mg_slice_init_mo(p, &o, NULL), MG_OK);
    for (size_t k = 0; k < 3; k++)
        assert_true(p->cuts[k].path.n > 0);
}

/* Counts the L_P sample points (segment samples of every mill path, the layout of
 * slice_loss.c) whose weight is strictly between 0 and 1, and those with weight 0. */
static void count_weights(const mg_slice_problem *p, const mg_opt_options *o, size_t *nramp, size_t *nzero)
{
    sctx c;
    assert_int_equal(sctx_init(&c, p, o, NULL), MG_OK);
    opt_entropy e;
    sctx_entropy_params(&c, &e);
    *nramp = *nzero = 0;
    for (size_t i = 0; i < p->ncuts; i++) {
        const mg_shape *g = &p->cuts[i].path;
        for (size_t l = 0; l < g->n; l++)
            for (size_t s = 0; s < g->loops[l].n; s++) {
                mg_vertex va = g->loops[l].v[s], vb = g->loops[l].v[(s + 1) % g->loops[l].n];
                double len = pseg_length(va, vb);
                size_t m = (size_t)fmax(1.0, ceil(len / c.spacing));
                for (size_t k = 0; k < m; k++) {
                    mg_vec2 x = pseg_point(va, vb, ((double)k + 0.5) / (double)m);
                    double w = sctx_path_weight(&c, &e, i, x, NULL, NULL);
                    assert_true(w >= 0.0 && w <= 1.0);
                    if (w > 0.0 && w < 1.0)
                        (*nramp)++;
                    else if (w == 0.0)
                        (*nzero)++;
                }
            }
    }
    sctx_free(&c);
}

/* (a) The weighted L_P (and the total) against central finite differences on jiggled
 * 3-part T-junctions with arcs, where samples near both B's and C's paths are in the
 * smooth part of the weight's ramp. */
static void test_grad_entropy_3parts(void **state)
{
    (void)state;
    mg_opt_options o;
    mg_opt_options_default(&o);
    o.grid = 0.8;
    for (uint64_t seed = 1; seed <= 2; seed++) {
        mg_slice_problem p;
        tee_problem(&p, 1.5, 0.5);
        mg_rng rng = {seed * 104729};
        for (size_t k = 0; k < 3; k++)
            jiggle(&p.cuts[k].path, &rng, 0.15, 0.1);
        size_t nramp, nzero;
        count_weights(&p, &o, &nramp, &nzero);
        /* the weighting is active: L_P differs from the unweighted sum */
        sctx c;
        assert_int_equal(sctx_init(&c, &p, &o, NULL), MG_OK);
        sctx_eval_entropy(&c, MG_TERM_P, NULL, NULL);
        double off = c.t.path;
        sctx_eval(&c, MG_TERM_P, NULL);
        double on = c.t.path;
        sctx_free(&c);
        printf("entropy seed %llu: %zu variables, %zu path points in the ramp, %zu at weight 0; L_P %.6e (unweighted %.6e)\n",
               (unsigned long long)seed, mg_slice_nvars(&p), nramp, nzero, on, off);
        assert_true(nramp >= 4);
        assert_true(on < off);
        check_grad(&p, &o, MG_TERM_P, "path", 1e-5);
        check_grad(&p, &o, MG_TERM_ALL, "total", 1e-5);
        mg_slice_problem_free(&p);
    }
}

static void assert_same_eval(sctx *c, unsigned terms, const opt_entropy *e, const mg_slice_terms *t0,
                             const double *g0, double *g)
{
    sctx_eval_entropy(c, terms, g, e);
    assert_memory_equal(&c->t.path, &t0->path, sizeof(double));
    assert_memory_equal(&c->t.total, &t0->total, sizeof(double));
    assert_int_equal(c->t.n_path, t0->n_path);
    assert_memory_equal(g, g0, c->nvars * sizeof *g);
}

/* (b) With one opposing part there is nothing to weigh: on 2-part problems the loss and
 * its gradient are bit-identical with and without the weighting, also with extreme
 * parameters (threshold 0, a huge temperature). */
static void test_entropy_two_parts_identical(void **state)
{
    (void)state;
    mg_opt_options o;
    mg_opt_options_default(&o);
    o.grid = 0.8;
    for (int which = 0; which < 2; which++) {
        mg_slice_problem p;
        if (which == 0) {
            mg_rng rng = {2 * 7919};
            build_problem(&p, &rng, 1.5);
        } else {
            square_peg(&p, &o); /* the MO square peg of test_grad_mo_init */
        }
        sctx c;
        assert_int_equal(sctx_init(&c, &p, &o, NULL), MG_OK);
        double *g0 = calloc(c.nvars, sizeof *g0), *g = calloc(c.nvars, sizeof *g);
        assert_non_null(g0);
        assert_non_null(g);
        opt_entropy def, extreme = {OPT_ENTROPY_KMAX, 100.0, 0.0, 1e-3};
        sctx_entropy_params(&c, &def);
        assert_true(def.k >= 2 && def.temp > 0.0 && def.threshold < 1.0); /* the default is on */
        unsigned masks[2] = {MG_TERM_P, MG_TERM_ALL};
        for (int mi = 0; mi < 2; mi++) {
            sctx_eval_entropy(&c, masks[mi], g0, NULL);
            mg_slice_terms t0 = c.t;
            assert_true(t0.n_path > 0 && t0.path > 0.0);
            assert_same_eval(&c, masks[mi], &def, &t0, g0, g);
            assert_same_eval(&c, masks[mi], &extreme, &t0, g0, g);
            /* sctx_eval (used by the optimiser) and the public entry point */
            sctx_eval(&c, masks[mi], g);
            assert_memory_equal(&c.t.total, &t0.total, sizeof(double));
            assert_memory_equal(g, g0, c.nvars * sizeof *g);
            mg_slice_terms tp;
            assert_int_equal(mg_slice_loss(&p, &o, NULL, masks[mi], &tp, g, NULL), MG_OK);
            assert_memory_equal(&tp.path, &t0.path, sizeof(double));
            assert_memory_equal(&tp.total, &t0.total, sizeof(double));
            assert_memory_equal(g, g0, c.nvars * sizeof *g);
        }
        /* the weight itself is exactly 1 at any point, with a single candidate */
        mg_rng rng = {77};
        for (int k = 0; k < 50; k++) {
            mg_vec2 x = {mg_rng_uniform(&rng, -15, 15), mg_rng_uniform(&rng, -15, 15)};
            size_t nk = 9;
            double h = -1.0;
            assert_true(sctx_path_weight(&c, &extreme, 0, x, &h, &nk) == 1.0);
            assert_int_equal(nk, 1);
            assert_true(h == 0.0);
        }
        free(g0);
        free(g);
        sctx_free(&c);
        mg_slice_problem_free(&p);
    }
}

/* Three parts without ambiguity: A has two pockets 60 mm apart, B's peg sits in the left
 * one and C's in the right one. Every mill-path point has one clearly nearest opposing
 * path (the runner-up is more than 8 r further), so every weight is exactly 1 and the loss and
 * gradient are bit-identical to the unweighted ones although k_eff = 2. */
static void test_entropy_separate_pairs_identical(void **state)
{
    (void)state;
    const double r = 3.175;
    mg_opt_options o;
    mg_opt_options_default(&o);
    o.grid = 1.0;
    mg_slice_problem p;
    memset(&p, 0, sizeof p);
    p.nparts = 3;
    p.parts = calloc(3, sizeof *p.parts);
    p.ncuts = 4;
    p.cuts = calloc(4, sizeof *p.cuts);
    p.weight = 1.0;
    for (size_t k = 0; k < 3; k++)
        add_rect(&p.parts[k].fixed, -50, -15, 50, 15, true);
    for (size_t j = 0; j < 4; j++)
        p.cuts[j].radius = r;
    p.cuts[0].part = 0;
    add_rect(&p.cuts[0].design, -36, -6, -24, 6, true);
    p.cuts[1].part = 0;
    add_rect(&p.cuts[1].design, 24, -6, 36, 6, true);
    p.cuts[2].part = 1;
    add_rect(&p.cuts[2].design, -80, -40, 80, 40, true);
    add_rect(&p.cuts[2].design, -36, -6, -24, 6, false);
    p.cuts[3].part = 2;
    add_rect(&p.cuts[3].design, -80, -40, 80, 40, true);
    add_rect(&p.cuts[3].design, 24, -6, 36, 6, false);
    assert_int_equal(mg_slice_init_mo(&p, &o, NULL), MG_OK);
    mg_rng rng = {31337};
    for (size_t j = 0; j < 4; j++)
        jiggle(&p.cuts[j].path, &rng, 0.2, 0.1);
    sctx c;
    assert_int_equal(sctx_init(&c, &p, &o, NULL), MG_OK);
    opt_entropy def;
    sctx_entropy_params(&c, &def);
    /* a point on A's left pocket path: two candidates, low entropy, weight 1 */
    mg_vec2 x = pseg_point(p.cuts[0].path.loops[0].v[0], p.cuts[0].path.loops[0].v[1], 0.5);
    size_t nk = 0;
    double h = -1.0;
    assert_true(sctx_path_weight(&c, &def, 0, x, &h, &nk) == 1.0);
    assert_int_equal(nk, 2);
    assert_true(h > 0.0 && h < def.threshold);
    double *g0 = calloc(c.nvars, sizeof *g0), *g = calloc(c.nvars, sizeof *g);
    assert_non_null(g0);
    assert_non_null(g);
    sctx_eval_entropy(&c, MG_TERM_ALL, g0, NULL);
    mg_slice_terms t0 = c.t;
    printf("separate pairs: L_P %.6e over %zu samples\n", t0.path, t0.n_path);
    assert_true(t0.n_path > 0 && t0.path > 0.0);
    assert_same_eval(&c, MG_TERM_ALL, &def, &t0, g0, g);
    free(g0);
    free(g);
    sctx_free(&c);
    mg_slice_problem_free(&p);
}

/* (c) On the symmetric T-junction (MO paths at r), A's mill-path point on the symmetry
 * axis is equidistant (distance r) to B's and C's paths: entropy 1, weight 0. A point on
 * the peg's side, far from the junctions, keeps weight 1; the junction samples lower L_P. */
static void test_entropy_equidistant_weight_zero(void **state)
{
    (void)state;
    const double r = 1.5;
    mg_opt_options o;
    mg_opt_options_default(&o);
    mg_slice_problem p;
    tee_problem(&p, r, 1.0);
    sctx c;
    assert_int_equal(sctx_init(&c, &p, &o, NULL), MG_OK);
    opt_entropy e;
    sctx_entropy_params(&c, &e);
    mg_vec2 pts[2] = {{0.0, 6.0 + r}, {0.0, -6.0 - r}};
    for (int k = 0; k < 2; k++) {
        mg_vec2 x = pts[k];
        assert_true(oshape_dist(&p.cuts[0].path, x) < 1e-9); /* on A's mill path */
        assert_near(oshape_dist(&p.cuts[1].path, x), r, 1e-9);
        assert_near(oshape_dist(&p.cuts[2].path, x), r, 1e-9);
        double h;
        size_t nk;
        double w = sctx_path_weight(&c, &e, 0, x, &h, &nk);
        printf("equidistant point (%g, %g): k %zu, H %.12f, w %g\n", x.x, x.y, nk, h, w);
        assert_int_equal(nk, 2);
        assert_true(h > 1.0 - 1e-9);
        assert_true(w <= 1e-12);
    }
    /* the middle of the peg's left side: B's path at 2r, C's far */
    mg_vec2 xs = {-6.0 - r, 0.0};
    assert_true(oshape_dist(&p.cuts[0].path, xs) < 1e-9);
    double hs;
    double ws = sctx_path_weight(&c, &e, 0, xs, &hs, NULL);
    printf("side point: H %.6f, w %g\n", hs, ws);
    assert_true(ws == 1.0);
    /* without the weighting the junction samples weigh fully */
    sctx_eval_entropy(&c, MG_TERM_P, NULL, NULL);
    mg_slice_terms off = c.t;
    sctx_eval(&c, MG_TERM_P, NULL);
    mg_slice_terms on = c.t;
    printf("L_P weighted %.6e, unweighted %.6e (%zu samples)\n", on.path, off.path, on.n_path);
    assert_int_equal(on.n_path, off.n_path);
    assert_true(on.path < off.path);
    sctx_free(&c);
    mg_slice_problem_free(&p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_dseg_matches_sampler),
        cmocka_unit_test(test_sdf_matches_kernel),
        cmocka_unit_test(test_grad_random),
        cmocka_unit_test(test_grad_mo_init),
        cmocka_unit_test(test_grad_entropy_3parts),
        cmocka_unit_test(test_entropy_two_parts_identical),
        cmocka_unit_test(test_entropy_separate_pairs_identical),
        cmocka_unit_test(test_entropy_equidistant_weight_zero),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
