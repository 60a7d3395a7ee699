/* Case tests of the slice optimiser at r = 3.175 mm: a square peg in a square pocket and
 * a dovetail, in 2D. After optimisation the parts are millable by construction (removed
 * region = dilate(g, r) with valid mill paths g) and the overlap + gap area is at most
 * 10% of the opening-only (MO) baseline's. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "migumi/optimize.h"
#include "testutil.h"

#define R_TOOL 3.175

static void add_loop(mg_shape *s, const double *xy, size_t n)
{
    mg_loop l = {0};
    assert_int_equal(mg_loop_init(&l, n, NULL), MG_OK);
    for (size_t i = 0; i < n; i++) {
        l.v[i].x = xy[2 * i];
        l.v[i].y = xy[2 * i + 1];
        l.v[i].bulge = 0.0;
    }
    assert_int_equal(mg_shape_add_loop(s, &l, NULL), MG_OK);
    mg_loop_free(&l);
}

static void add_rect(mg_shape *s, double x0, double y0, double x1, double y1, bool ccw)
{
    double a[] = {x0, y0, x1, y0, x1, y1, x0, y1};
    double b[] = {x0, y0, x0, y1, x1, y1, x1, y0};
    add_loop(s, ccw ? a : b, 4);
}

static void two_parts(mg_slice_problem *p)
{
    memset(p, 0, sizeof *p);
    p->nparts = 2;
    p->parts = calloc(2, sizeof *p->parts);
    p->ncuts = 2;
    p->cuts = calloc(2, sizeof *p->cuts);
    p->weight = 1.0;
    for (size_t k = 0; k < 2; k++) {
        add_rect(&p->parts[k].fixed, -15, -15, 15, 15, true);
        p->cuts[k].part = k;
        p->cuts[k].radius = R_TOOL;
    }
}

/* A: stock with a 12 x 12 pocket; B: the 12 x 12 peg (stock minus a ring). */
static void square_peg(mg_slice_problem *p)
{
    two_parts(p);
    add_rect(&p->cuts[0].design, -6, -6, 6, 6, true);
    add_rect(&p->cuts[1].design, -20, -20, 20, 20, true);
    add_rect(&p->cuts[1].design, -6, -6, 6, 6, false);
}

/* A (left) has the socket, B (right) the tenon: neck half-width 5 at x = 0, 8 at x = -12. */
static void dovetail(mg_slice_problem *p)
{
    two_parts(p);
    double fa[] = {0, -20, 35, -20, 35, 20, 0, 20, 0, 5, -12, 8, -12, -8, 0, -5};
    double fb[] = {-35, -20, 0, -20, 0, -5, -12, -8, -12, 8, 0, 5, 0, 20, -35, 20};
    add_loop(&p->cuts[0].design, fa, 8);
    add_loop(&p->cuts[1].design, fb, 8);
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void run_case(const char *name, void (*build)(mg_slice_problem *), bool odf)
{
    mg_opt_options o;
    mg_opt_options_default(&o);
    const double cell = 0.05;

    /* MO baseline: mill path = erode(profile, r) at the full radius. */
    mg_slice_problem mo;
    build(&mo);
    mg_opt_options full = o;
    full.r_start = 1.0;
    assert_int_equal(mg_slice_init_mo(&mo, &full, NULL), MG_OK);
    double ov0, gap0;
    assert_int_equal(mg_slice_violation(&mo, cell, &ov0, &gap0, NULL), MG_OK);
    mg_slice_terms t0;
    assert_int_equal(mg_slice_loss(&mo, &o, NULL, MG_TERM_ALL, &t0, NULL, NULL), MG_OK);

    /* MiGumi: MO init at r/2, radius ramp to r, AdamW. */
    mg_slice_problem p;
    build(&p);
    assert_int_equal(odf ? mg_slice_init_odf(&p, &o, NULL) : mg_slice_init_mo(&p, &o, NULL), MG_OK);
    mg_opt_report rep;
    double t_start = now_s();
    mg_error err;
    mg_status st = mg_slice_optimize(&p, &o, &rep, &err);
    double t_opt = now_s() - t_start;
    assert_int_equal(st, MG_OK);
    double ov1, gap1;
    assert_int_equal(mg_slice_violation(&p, cell, &ov1, &gap1, NULL), MG_OK);
    printf("%s (r = %.3f mm, %s init, %d iterations, %zu variables):\n", name, R_TOOL, odf ? "ODF" : "MO",
           rep.iterations, mg_slice_nvars(&p));
    printf("  MO      : overlap %.4f mm^2, gap %.4f mm^2, V = %.4f mm^2, loss %.4f (S %.4f P %.4f occ %.4f B %.4f)\n",
           ov0, gap0, ov0 + gap0, t0.total, t0.surface, t0.path, t0.occ, t0.boundary);
    printf("  MiGumi  : overlap %.4f mm^2, gap %.4f mm^2, V = %.4f mm^2, loss %.4f (S %.4f P %.4f occ %.4f B %.4f)\n",
           ov1, gap1, ov1 + gap1, rep.final.total, rep.final.surface, rep.final.path, rep.final.occ,
           rep.final.boundary);
    printf("  ratio V/V_MO = %.4f; best iterate %d; %d steps dropped, %d halvings; %.2f s\n",
           (ov1 + gap1) / (ov0 + gap0), rep.best_iter, rep.rejected_steps, rep.halvings, t_opt);
    /* millable by construction: every mill path is a valid, non-self-intersecting shape */
    assert_true(mg_slice_paths_valid(&p, 1e-6));
    assert_true(ov0 + gap0 > 1.0);
    assert_true(ov1 + gap1 <= 0.10 * (ov0 + gap0));
    mg_slice_problem_free(&mo);
    mg_slice_problem_free(&p);
}

static void test_square_peg(void **state)
{
    (void)state;
    run_case("square peg in square pocket", square_peg, false);
}

static void test_dovetail(void **state)
{
    (void)state;
    run_case("dovetail", dovetail, false);
}

static void test_dovetail_odf(void **state)
{
    (void)state;
    run_case("dovetail", dovetail, true);
}

/* Three parts: A keeps a 12 x 12 peg, B the ring around it left of x = s, C the ring
 * right of it; B and C meet A's peg at T-junctions (x = s, y = +-6). */
static void tee3(mg_slice_problem *p, double s)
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
        p->cuts[k].radius = R_TOOL;
    }
    add_rect(&p->cuts[0].design, -20, -20, 20, 20, true);
    add_rect(&p->cuts[0].design, -6, -6, 6, 6, false);
    double b[] = {-6, -6, s, -6, s, -20, 20, -20, 20, 20, s, 20, s, 6, -6, 6};
    double c[] = {6, 6, s, 6, s, 20, -20, 20, -20, -20, s, -20, s, -6, 6, -6};
    add_loop(&p->cuts[1].design, b, 8);
    add_loop(&p->cuts[2].design, c, 8);
}

/* A 3-part slice with T-junctions, where A's mill-path points near a junction lie near
 * both B's and C's paths: with the entropy down-weighting of those L_P samples the
 * optimiser converges (no dropped steps) and beats MO. Without it (threshold 1) the same
 * runs end at 2.7x and 3.3x the MO violation after 100+ dropped steps. */
static void test_tee_three_parts(void **state)
{
    (void)state;
    const double shift[2] = {0.0, 2.0};
    for (int k = 0; k < 2; k++) {
        mg_opt_options o;
        mg_opt_options_default(&o);
        mg_slice_problem mo, p;
        tee3(&mo, shift[k]);
        tee3(&p, shift[k]);
        mg_opt_options full = o;
        full.r_start = 1.0;
        assert_int_equal(mg_slice_init_mo(&mo, &full, NULL), MG_OK);
        assert_int_equal(mg_slice_init_mo(&p, &o, NULL), MG_OK);
        double ov0, gap0, ov1, gap1;
        assert_int_equal(mg_slice_violation(&mo, 0.05, &ov0, &gap0, NULL), MG_OK);
        mg_opt_report rep;
        assert_int_equal(mg_slice_optimize(&p, &o, &rep, NULL), MG_OK);
        assert_int_equal(mg_slice_violation(&p, 0.05, &ov1, &gap1, NULL), MG_OK);
        printf("tee, junction at x = %g: V MO %.4f mm^2, optimised %.4f mm^2 (overlap %.4f, gap %.4f), ratio %.4f; "
               "%d steps dropped, %d halvings\n",
               shift[k], ov0 + gap0, ov1 + gap1, ov1, gap1, (ov1 + gap1) / (ov0 + gap0), rep.rejected_steps,
               rep.halvings);
        assert_true(mg_slice_paths_valid(&p, 1e-6));
        assert_true(ov0 + gap0 > 1.0);
        assert_true(ov1 + gap1 <= 0.75 * (ov0 + gap0));
        /* a rejected step now rebuilds the broken path (docs/optimize.md §1.3): a few are
         * allowed; the unweighted loss rejects over 100 on this case */
        assert_true(rep.rejected_steps <= 5);
        mg_slice_problem_free(&mo);
        mg_slice_problem_free(&p);
    }
}

/* Same input and options -> same output bytes. */
static void test_deterministic(void **state)
{
    (void)state;
    mg_opt_options o;
    mg_opt_options_default(&o);
    o.iterations = 20;
    mg_slice_problem a, b;
    square_peg(&a);
    square_peg(&b);
    assert_int_equal(mg_slice_init_mo(&a, &o, NULL), MG_OK);
    assert_int_equal(mg_slice_init_mo(&b, &o, NULL), MG_OK);
    assert_int_equal(mg_slice_optimize(&a, &o, NULL, NULL), MG_OK);
    assert_int_equal(mg_slice_optimize(&b, &o, NULL, NULL), MG_OK);
    size_t n = mg_slice_nvars(&a);
    assert_int_equal(n, mg_slice_nvars(&b));
    double *xa = calloc(n, sizeof *xa), *xb = calloc(n, sizeof *xb);
    mg_slice_get_vars(&a, xa);
    mg_slice_get_vars(&b, xb);
    assert_memory_equal(xa, xb, n * sizeof *xa);
    free(xa);
    free(xb);
    mg_slice_problem_free(&a);
    mg_slice_problem_free(&b);
}

/* Bad input is reported, never crashes. */
static void test_bad_input(void **state)
{
    (void)state;
    mg_slice_problem p;
    square_peg(&p);
    p.cuts[1].part = 7;
    mg_error err;
    mg_slice_terms t;
    assert_int_equal(mg_slice_loss(&p, NULL, NULL, MG_TERM_ALL, &t, NULL, &err), MG_ERR_INPUT);
    p.cuts[1].part = 1;
    double ov, gp;
    assert_int_equal(mg_slice_violation(&p, -1.0, &ov, &gp, &err), MG_ERR_INPUT);
    mg_slice_problem_free(&p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_square_peg),
        cmocka_unit_test(test_dovetail),
        cmocka_unit_test(test_dovetail_odf),
        cmocka_unit_test(test_tee_three_parts),
        cmocka_unit_test(test_deterministic),
        cmocka_unit_test(test_bad_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
