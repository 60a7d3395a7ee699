/* The bench's speed-ups that go through the memo (issue #17, third session) change no
 * figure:
 *  - mg_eval_part_section_inputs: two planes that feed the same inputs give the same
 *    section bit for bit (the flip stage keys its layers by them), and an axis-parallel
 *    joint has such planes (the key is worth having); an oblique prism is refused;
 *  - the exact pass with the memo (its model-only and design-only slice booleans kept)
 *    equals the pass without, on a miss and on a hit, and with another Omega (the
 *    optimiser's attempts evaluate with 8 voxels, the bench with 32);
 *  - the optimiser with a memo lent by the caller (mg_opt_options.memo) writes the same
 *    joint as with its own. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "testutil.h"
#include "migumi/analysis.h"
#include "migumi/eval.h"
#include "migumi/mxg.h"
#include "migumi/optimize.h"
#include "migumi/vec.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static mg_joint *load_joint(const char *name)
{
    char rel[256];
    snprintf(rel, sizeof rel, "joints/%s", name);
    return mg_test_load_joint(rel);
}

#define NH 160

/* Planes along each axis through part p's box every 0.23 mm: wherever two feed the same
 * inputs, the sections are the same shape; *equal counts such pairs of neighbours,
 * *fixed the planes whose inputs are fixed. */
static void check_inputs(const mg_eval_part *p, size_t *equal, size_t *fixed, const char *what)
{
    mg_error err;
    for (int ax = 0; ax < 3; ax++) {
        mg_vec3 n = {ax == 0, ax == 1, ax == 2};
        double lo = mg_v3_get(p->lo, ax), hi = mg_v3_get(p->hi, ax);
        mg_shape prev = {0};
        mg_digest dprev = {0, 0};
        bool have = false;
        for (int s = 0; s < NH; s++) {
            double h = lo - 0.5 + 0.23 * s;
            if (h > hi + 0.5)
                break;
            mg_vec3 o = mg_v3_scale(mg_v3_add(p->lo, p->hi), 0.5); /* the box's middle, moved to h */
            o = mg_v3_add(o, mg_v3_scale(n, h - mg_v3_get(o, ax)));
            mg_frame f;
            assert_ok(mg_frame_from_normal(o, n, &f, &err), &err);
            mg_digest d = mg_digest_start(99);
            bool ok = mg_eval_part_section_inputs(p, &f, &d);
            mg_shape sec = {0};
            assert_ok(mg_eval_part_section_direct(p, &f, 0, &sec, &err), &err);
            if (ok && have && d.a == dprev.a && d.b == dprev.b) {
                mg_test_assert_same_shape(&sec, &prev, what);
                (*equal)++;
            }
            if (ok && have && !mg_shape_identical(&sec, &prev))
                assert_false(d.a == dprev.a && d.b == dprev.b);
            *fixed += ok;
            mg_shape_free(&prev);
            prev = sec;
            dprev = d;
            have = ok;
        }
        mg_shape_free(&prev);
    }
}

static void test_section_inputs(void **state)
{
    (void)state;
    const char *names[] = {"suberi-hozo-sashi.mxg", "finger-joint.mxg", "shingiri-daimochi-tsugi.mxg"};
    for (size_t q = 0; q < sizeof names / sizeof names[0]; q++) {
        mg_joint *j = load_joint(names[q]);
        mg_eval *e = NULL;
        mg_error err;
        assert_ok(mg_eval_new(j, 3.175, MG_CUTS_OPENED, 0.0, &e, &err), &err);
        size_t equal = 0, fixed = 0;
        for (size_t i = 0; i < e->nparts; i++)
            check_inputs(&e->parts[i], &equal, &fixed, names[q]);
        /* an axis-parallel joint: every axis plane is fixed, and neighbours share */
        assert_true(fixed > 0);
        assert_true(equal > 0);
        mg_eval_free(e);
        mg_joint_free(j);
    }
}

static void test_section_inputs_oblique(void **state)
{
    (void)state;
    mg_joint *j = load_joint("shiho-ari-tsugi-type-2.mxg"); /* its cuts are at 45 degrees */
    mg_eval *e = NULL;
    mg_error err;
    assert_ok(mg_eval_new(j, 0.0, MG_CUTS_DESIGN, 0.0, &e, &err), &err);
    const mg_eval_part *p = &e->parts[0];
    mg_frame f;
    assert_ok(mg_frame_from_normal(mg_v3_scale(mg_v3_add(p->lo, p->hi), 0.5), (mg_vec3){0, 0, 1}, &f, &err), &err);
    mg_digest d = mg_digest_start(99);
    assert_false(mg_eval_part_section_inputs(p, &f, &d));
    mg_eval_free(e);
    mg_joint_free(j);
}

static void assert_same_coupling(const mg_coupling *a, const mg_coupling *b, const char *what)
{
    const double x[5] = {a->overlap, a->gap, a->violation, a->deviation, a->violation_area};
    const double y[5] = {b->overlap, b->gap, b->violation, b->deviation, b->violation_area};
    for (int k = 0; k < 5; k++)
        if (memcmp(&x[k], &y[k], sizeof x[k]) != 0)
            fail_msg("%s: figure %d differs: %.17g vs %.17g", what, k, x[k], y[k]);
    assert_int_equal(a->npairs, b->npairs);
    for (size_t k = 0; k < a->npairs; k++)
        if (memcmp(&a->pairs[k].overlap, &b->pairs[k].overlap, sizeof(double)) != 0 ||
            memcmp(&a->pairs[k].gap, &b->pairs[k].gap, sizeof(double)) != 0)
            fail_msg("%s: pair %zu differs", what, k);
    assert_int_equal(a->slices, b->slices);
}

/* the exact pass without memo == with memo (miss, then hit), at two voxel counts */
static void test_exact_pass_memo(void **state)
{
    (void)state;
    const char *names[] = {"kanawa-tsugi.mxg", "sumi-niho-kama-tsugi.mxg", "suberi-hozo-sashi.mxg"};
    for (size_t q = 0; q < sizeof names / sizeof names[0]; q++) {
        mg_joint *j = load_joint(names[q]);
        mg_error err;
        mg_eval *d0 = NULL, *d1 = NULL, *a0 = NULL, *a1 = NULL;
        assert_ok(mg_eval_new(j, 0.0, MG_CUTS_DESIGN, 0.0, &d0, &err), &err);
        assert_ok(mg_eval_new(j, 0.0, MG_CUTS_DESIGN, 0.0, &d1, &err), &err);
        assert_ok(mg_eval_new(j, 3.175, MG_CUTS_OPENED, 0.0, &a0, &err), &err);
        assert_ok(mg_eval_new(j, 3.175, MG_CUTS_OPENED, 0.0, &a1, &err), &err);
        mg_memo *m = mg_memo_new((size_t)1 << 22);
        assert_non_null(m);
        mg_eval_set_memo(d1, m);
        mg_eval_set_memo(a1, m);
        const int voxels[3] = {8, 32, 8};
        size_t h1 = 0, m1 = 0;
        for (int v = 0; v < 3; v++) {
            if (v == 2)
                mg_memo_stats(m, &h1, &m1);
            mg_coupling_opts co = mg_coupling_opts_default();
            co.voxels = voxels[v];
            mg_coupling c0, c1;
            assert_ok(mg_coupling_compute(a0, d0, &co, &c0, &err), &err);
            assert_ok(mg_coupling_compute(a1, d1, &co, &c1, &err), &err);
            assert_same_coupling(&c0, &c1, names[q]);
            mg_coupling_free(&c0);
            mg_coupling_free(&c1);
        }
        size_t hits, misses;
        mg_memo_stats(m, &hits, &misses);
        /* the repeat of the first pass was answered by the memo alone */
        assert_int_equal(misses, m1);
        assert_true(hits > h1);
        mg_memo_free(m);
        mg_eval_free(a0);
        mg_eval_free(a1);
        mg_eval_free(d0);
        mg_eval_free(d1);
        mg_joint_free(j);
    }
}

/* the optimiser with a lent memo (already holding the design's sections) writes the
 * same joint as with its own */
static void test_lent_memo_same_result(void **state)
{
    (void)state;
    mg_joint *j = load_joint("kanawa-tsugi.mxg");
    mg_error err;
    mg_opt_options o;
    mg_opt_options_default(&o);
    mg_joint *r0 = NULL, *r1 = NULL;
    mg_joint_opt_report rep0, rep1;
    assert_ok(mg_joint_optimize(j, 3.175, MG_OPT_FLIP, &o, &r0, &rep0, &err), &err);
    o.memo = mg_memo_new((size_t)1 << 22);
    assert_non_null(o.memo);
    for (int rep = 0; rep < 2; rep++) { /* a fresh memo, then a full one */
        assert_ok(mg_joint_optimize(j, 3.175, MG_OPT_FLIP, &o, &r1, &rep1, &err), &err);
        mg_test_assert_same_program(r0, r1, "optimised with and without a memo");
        assert_true(memcmp(&rep0.fit_violation, &rep1.fit_violation, sizeof(double)) == 0);
        mg_joint_free(r1);
        r1 = NULL;
    }
    mg_memo_free(o.memo);
    mg_joint_free(r0);
    mg_joint_free(j);
}

static void assert_same_assembly(const mg_assembly_report *a, const mg_assembly_report *b, const char *what)
{
    if (a->ok != b->ok || a->collision != b->collision || a->exact != b->exact || a->steps != b->steps ||
        a->a != b->a || a->b != b->b || a->separated != b->separated ||
        memcmp(&a->overlap, &b->overlap, sizeof a->overlap) != 0 ||
        memcmp(&a->max_overlap, &b->max_overlap, sizeof a->max_overlap) != 0 ||
        memcmp(&a->fraction, &b->fraction, sizeof a->fraction) != 0)
        fail_msg("%s: the assembly check with a memo differs (ok %d/%d, steps %zu/%zu, overlap %.17g/%.17g, max "
                 "%.17g/%.17g)",
                 what, a->ok, b->ok, a->steps, b->steps, a->overlap, b->overlap, a->max_overlap, b->max_overlap);
}

/* The assembly check through a memo (mg_assembly_opts.memo: its exact state tests'
 * sections and pair intersections) reports what it reports without, on a cold memo, on
 * a warm one (then answered by the memo alone) and on a memo another joint filled: the
 * jammed optimised suberi-hozo-sashi (a collision found exactly at the assembled state)
 * and joints that pass. */
static void test_assembly_memo(void **state)
{
    (void)state;
    const char *files[] = {"tests/data/suberi-hozo-sashi-optimised.mxg", "joints/kanawa-tsugi.mxg",
                           "joints/shingiri-daimochi-tsugi.mxg", "joints/finger-joint.mxg"};
    mg_memo *shared = mg_memo_new((size_t)1 << 22);
    assert_non_null(shared);
    for (size_t q = 0; q < sizeof files / sizeof files[0]; q++) {
        mg_joint *j = mg_test_load_joint(files[q]);
        mg_error err;
        mg_assembly_report r0, r1;
        assert_ok(mg_assembly_check(j, NULL, &r0, &err), &err);
        mg_assembly_opts o = mg_assembly_opts_default();
        o.memo = mg_memo_new((size_t)1 << 22);
        assert_non_null(o.memo);
        size_t h1 = 0, m1 = 0, h2 = 0, m2 = 0;
        for (int rep = 0; rep < 2; rep++) { /* cold, then warm */
            assert_ok(mg_assembly_check(j, &o, &r1, &err), &err);
            assert_same_assembly(&r0, &r1, files[q]);
            if (rep == 0)
                mg_memo_stats(o.memo, &h1, &m1);
        }
        mg_memo_stats(o.memo, &h2, &m2);
        assert_true(m1 > 0);       /* the check went through the memo */
        assert_int_equal(m2, m1);  /* the repeat missed nothing */
        assert_true(h2 > h1);
        mg_memo_free(o.memo);
        o.memo = shared; /* holding the joints before */
        assert_ok(mg_assembly_check(j, &o, &r1, &err), &err);
        assert_same_assembly(&r0, &r1, files[q]);
        mg_joint_free(j);
    }
    mg_memo_free(shared);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_section_inputs),
        cmocka_unit_test(test_section_inputs_oblique),
        cmocka_unit_test(test_exact_pass_memo),
        cmocka_unit_test(test_lent_memo_same_result),
        cmocka_unit_test(test_assembly_memo),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
