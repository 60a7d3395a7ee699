/* The one evaluator (include/migumi/eval.h): its four queries — membership, signed
 * distance, line intervals and planar sections — agree with each other at random points,
 * lines and planes on every joint of joints/ at r = 0 (design) and r = 3.175 (opened), so
 * the evaluator cannot split again; the boundary convention (a closed part: a point on a
 * stock face, a cut wall or a cut floor is inside) and the radius validation. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "testutil.h"
#include "migumi/eval.h"
#include "migumi/mxg.h"
#include "migumi/vec.h"

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A point closer than this to the boundary may be decided either way by two queries. */
#define NEAR 1e-6

static int cmp_names(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

/* The sorted *.mxg names of joints/ (at most cap). */
static size_t list_joints(char **names, size_t cap)
{
    char dir[1024];
    snprintf(dir, sizeof dir, "%s/joints", MG_SOURCE_DIR);
    DIR *d = opendir(dir);
    assert_non_null(d);
    size_t n = 0;
    struct dirent *e;
    while ((e = readdir(d)) && n < cap) {
        size_t l = strlen(e->d_name);
        if (l > 4 && !strcmp(e->d_name + l - 4, ".mxg"))
            names[n++] = strdup(e->d_name);
    }
    closedir(d);
    qsort(names, n, sizeof *names, cmp_names);
    return n;
}

static mg_vec3 random_in(mg_rng *g, mg_vec3 lo, mg_vec3 hi)
{
    return (mg_vec3){mg_rng_uniform(g, lo.x, hi.x), mg_rng_uniform(g, lo.y, hi.y), mg_rng_uniform(g, lo.z, hi.z)};
}

static mg_vec3 random_dir(mg_rng *g, bool axis)
{
    if (axis) {
        int k = (int)(mg_rng_next(g) % 3);
        return (mg_vec3){k == 0, k == 1, k == 2};
    }
    mg_vec3 d;
    do
        d = (mg_vec3){mg_rng_uniform(g, -1, 1), mg_rng_uniform(g, -1, 1), mg_rng_uniform(g, -1, 1)};
    while (mg_v3_len(d) < 0.1);
    return mg_v3_scale(d, 1 / mg_v3_len(d));
}

typedef struct tally { long points, lines, planes; } tally;

/* contains == (sdf < 0) wherever the distance bound is clearly away from 0. */
static void check_points(const mg_eval_part *p, mg_rng *g, mg_vec3 lo, mg_vec3 hi, const char *what, tally *t)
{
    for (int k = 0; k < 300; k++) {
        mg_vec3 q = random_in(g, lo, hi);
        double d = mg_eval_part_sdf(p, q, NULL);
        if (fabs(d) <= NEAR)
            continue;
        bool in = mg_eval_part_contains(p, q);
        if (in != (d < 0))
            fail_msg("%s: point (%.9g, %.9g, %.9g): contains %d but sdf %.9g", what, q.x, q.y, q.z, in, d);
        t->points++;
    }
}

/* A point strictly inside a line interval is in the part; one strictly between them is not. */
static void check_lines(const mg_eval_part *p, mg_rng *g, mg_vec3 lo, mg_vec3 hi, const char *what, tally *t)
{
    mg_ivals iv = {0};
    mg_error err;
    double span = mg_v3_len(mg_v3_sub(hi, lo));
    for (int k = 0; k < 24; k++) {
        mg_vec3 o = random_in(g, lo, hi), d = random_dir(g, k % 2 == 0);
        assert_ok(mg_eval_part_line(p, o, d, -span, span, &iv, &err), &err);
        for (size_t i = 0; i + 1 < iv.n; i++)
            assert_true(iv.t[2 * i + 1] < iv.t[2 * i + 2]); /* sorted and disjoint */
        for (int s = 0; s < 40; s++) {
            double tt = mg_rng_uniform(g, -span, span);
            bool inside = false, near = false;
            for (size_t i = 0; i < iv.n; i++) {
                if (tt >= iv.t[2 * i] && tt <= iv.t[2 * i + 1])
                    inside = true;
                if (fabs(tt - iv.t[2 * i]) < NEAR || fabs(tt - iv.t[2 * i + 1]) < NEAR)
                    near = true;
            }
            mg_vec3 q = mg_v3_add(o, mg_v3_scale(d, tt));
            if (near || fabs(mg_eval_part_sdf(p, q, NULL)) <= NEAR)
                continue;
            if (mg_eval_part_contains(p, q) != inside)
                fail_msg("%s: line (%.9g, %.9g, %.9g) + t (%.6g, %.6g, %.6g) at t = %.9g: contains %d, "
                         "intervals say %d", what, o.x, o.y, o.z, d.x, d.y, d.z, tt, !inside, inside);
            t->lines++;
        }
    }
    mg_ivals_free(&iv);
}

/* A plane point is in the exact section exactly when it is in the part (away from both
 * boundaries; oblique planes flatten arcs to 1e-3 mm, so keep further from those). */
static void check_planes(const mg_eval_part *p, mg_rng *g, mg_vec3 lo, mg_vec3 hi, const char *what, tally *t)
{
    mg_error err;
    double span = mg_v3_len(mg_v3_sub(hi, lo));
    for (int k = 0; k < 6; k++) {
        bool axis = k < 4;
        mg_frame f;
        assert_ok(mg_frame_from_normal(random_in(g, lo, hi), random_dir(g, axis), &f, &err), &err);
        mg_shape s = {0};
        assert_ok(mg_eval_part_section(p, &f, 0, &s, &err), &err);
        double margin = axis ? NEAR : 5e-3;
        for (int m = 0; m < 120; m++) {
            mg_vec2 u = {mg_rng_uniform(g, -span, span), mg_rng_uniform(g, -span, span)};
            mg_vec3 q = mg_frame_to_world(&f, u.x, u.y, 0);
            double d3 = mg_eval_part_sdf(p, q, NULL);
            double d2 = s.n ? mg_shape_sdf(&s, u, NULL) : INFINITY;
            if (fabs(d3) <= margin || fabs(d2) <= margin)
                continue;
            bool in3 = mg_eval_part_contains(p, q), in2 = s.n && mg_shape_contains(&s, u);
            if (in3 != in2)
                fail_msg("%s: plane point (%.9g, %.9g, %.9g): contains %d, section %d (sdf %.3g / %.3g)", what,
                         q.x, q.y, q.z, in3, in2, d3, d2);
            t->planes++;
        }
        mg_shape_free(&s);
    }
}

static void test_queries_agree_on_dataset(void **state)
{
    (void)state;
    char *names[128];
    size_t n = list_joints(names, 128);
    assert_true(n >= 30);
    tally t = {0, 0, 0};
    mg_rng g = {12345};
    for (size_t i = 0; i < n; i++) {
        char path[2048];
        snprintf(path, sizeof path, "%s/joints/%s", MG_SOURCE_DIR, names[i]);
        mg_joint *j = NULL;
        mg_error err;
        assert_ok(mg_mxg_load(path, NULL, 0, &j, &err), &err);
        for (int pass = 0; pass < 2; pass++) {
            mg_eval *e = NULL;
            assert_ok(mg_eval_new(j, pass ? 3.175 : 0, pass ? MG_CUTS_OPENED : MG_CUTS_DESIGN, 0, &e, &err), &err);
            for (size_t k = 0; k < e->nparts; k++) {
                mg_vec3 lo, hi;
                mg_eval_part_bbox(&e->parts[k], &lo, &hi);
                lo = mg_v3_sub(lo, (mg_vec3){2, 2, 2});
                hi = mg_v3_add(hi, (mg_vec3){2, 2, 2});
                char what[512];
                snprintf(what, sizeof what, "%s r=%g part %s", names[i], pass ? 3.175 : 0.0, j->parts[k].name);
                check_points(&e->parts[k], &g, lo, hi, what, &t);
                check_lines(&e->parts[k], &g, lo, hi, what, &t);
                check_planes(&e->parts[k], &g, lo, hi, what, &t);
            }
            mg_eval_free(e);
        }
        mg_joint_free(j);
        free(names[i]);
    }
    fprintf(stderr, "agreement checked at %ld points, %ld line samples, %ld plane samples\n", t.points, t.lines,
            t.planes);
    assert_true(t.points > 10000 && t.lines > 10000 && t.planes > 10000);
}

static const char *BLOCK = "part block {\n"
                           "  stock box(min = [0, 0, 0], max = [30, 30, 30])\n"
                           "  cut pocket { plane origin [15, 15, 30] normal [0, 0, 1]; depth 10; profile rect(size = [10, 10]) }\n"
                           "}\n";

static void test_boundary_is_inside(void **state)
{
    (void)state;
    mg_joint *j = NULL;
    mg_error err;
    assert_ok(mg_mxg_parse(BLOCK, strlen(BLOCK), "block.mxg", NULL, 0, &j, &err), &err);
    mg_eval *e = NULL;
    assert_ok(mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &e, &err), &err);
    const mg_eval_part *p = &e->parts[0];
    const mg_vec3 in[] = {{0, 0, 0},    {30, 30, 30}, {5, 15, 30}, /* stock corners, top face */
                          {15, 15, 20}, {10, 15, 25}, {20, 12, 28}, /* pocket floor and walls */
                          {10, 10, 30}};                            /* pocket rim */
    for (size_t k = 0; k < sizeof in / sizeof *in; k++)
        if (!mg_eval_part_contains(p, in[k]))
            fail_msg("boundary point (%g, %g, %g) must be inside the closed part", in[k].x, in[k].y, in[k].z);
    const mg_vec3 out[] = {{15, 15, 25}, {15, 15, 30}, {-1e-9, 5, 5}, {5, 5, 30 + 1e-9}};
    for (size_t k = 0; k < sizeof out / sizeof *out; k++)
        if (mg_eval_part_contains(p, out[k]))
            fail_msg("point (%g, %g, %g) must be outside", out[k].x, out[k].y, out[k].z);
    /* the line through the pocket's centre: [0, 20] in the part, (20, 30] removed */
    mg_ivals iv = {0};
    assert_ok(mg_eval_part_line(p, (mg_vec3){15, 15, -5}, (mg_vec3){0, 0, 1}, -100, 100, &iv, &err), &err);
    assert_int_equal(iv.n, 1);
    assert_near(iv.t[0], 5, 1e-12);
    assert_near(iv.t[1], 25, 1e-12);
    mg_ivals_free(&iv);
    mg_eval_free(e);
    mg_joint_free(j);
}

static void test_radius_validated(void **state)
{
    (void)state;
    mg_joint *j = NULL;
    mg_error err;
    assert_ok(mg_mxg_parse(BLOCK, strlen(BLOCK), "block.mxg", NULL, 0, &j, &err), &err);
    const double bad[] = {-1, -1e-12, INFINITY, -INFINITY, 1e308, 1e4};
    for (size_t k = 0; k < sizeof bad / sizeof *bad; k++) {
        mg_eval *e = (mg_eval *)1;
        memset(&err, 0, sizeof err);
        mg_status st = mg_eval_new(j, bad[k], MG_CUTS_OPENED, 0, &e, &err);
        if (st != MG_ERR_INPUT || e != NULL || !strstr(err.msg, "radius"))
            fail_msg("radius %g: status %d, message '%s'", bad[k], st, err.msg);
    }
    /* NAN means the joint's own radius */
    mg_eval *e = NULL;
    assert_ok(mg_eval_new(j, NAN, MG_CUTS_OPENED, 0, &e, &err), &err);
    assert_near(e->radius, MG_DEFAULT_TOOL_RADIUS, 0);
    mg_eval_free(e);
    /* a radius that closes the pocket entirely still evaluates (the bit cannot enter) */
    assert_ok(mg_eval_new(j, 6, MG_CUTS_OPENED, 0, &e, &err), &err);
    assert_int_equal(e->parts[0].cuts[0].shape.n, 0);
    assert_true(mg_eval_part_contains(&e->parts[0], (mg_vec3){15, 15, 25}));
    mg_eval_free(e);
    mg_joint_free(j);
}

/* A slot whose outline runs only 2 mm past the stock (less than r): opened as drawn, the
 * bit's rounded corners leave lips at the stock face; air-free, the bit runs out into the
 * air and only the two inner corners stay rounded: the removed area is exactly
 * (the cut frame of normal +Z has u = -Y, v = +X: the slot is X in [10, 32], Y in [10, 20])
 * 20 x 10 - 2 (1 - pi / 4) r^2. */
static void test_air_free(void **state)
{
    (void)state;
    const char *src = "part block {\n"
                      "  stock box(min = [0, 0, 0], max = [30, 30, 30])\n"
                      "  cut slot { plane origin [0, 0, 30] normal [0, 0, 1]; depth 10; profile rect(min = [-20, 10], max = [-10, 32]) }\n"
                      "}\n";
    mg_joint *j = NULL;
    mg_error err;
    assert_ok(mg_mxg_parse(src, strlen(src), "slot.mxg", NULL, 0, &j, &err), &err);
    const double r = 3.175;
    double area[2];
    for (int af = 0; af < 2; af++) {
        mg_eval_opts o = mg_eval_opts_default();
        o.radius = r;
        o.air_free = af;
        mg_eval *e = NULL;
        assert_ok(mg_eval_build(j, &o, &e, &err), &err);
        mg_frame f;
        assert_ok(mg_frame_from_normal((mg_vec3){0, 0, 25}, (mg_vec3){0, 0, 1}, &f, &err), &err);
        mg_shape s = {0};
        assert_ok(mg_eval_part_section(&e->parts[0], &f, 0, &s, &err), &err);
        area[af] = mg_shape_area(&s);
        mg_shape_free(&s);
        /* a point just inside the stock face at the slot's far corner: a lip unless air-free */
        assert_int_equal(mg_eval_part_contains(&e->parts[0], (mg_vec3){29.9, 10.05, 25}), !af);
        mg_eval_free(e);
    }
    assert_near(area[1], 900 - (200 - 2 * (1 - MG_PI / 4) * r * r), 1e-9);
    assert_true(area[0] > area[1] + 0.1);
    mg_joint_free(j);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_boundary_is_inside),
        cmocka_unit_test(test_radius_validated),
        cmocka_unit_test(test_air_free),
        cmocka_unit_test(test_queries_agree_on_dataset),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
