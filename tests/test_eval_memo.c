/* The memo of exact sections (include/migumi/eval.h, mg_memo): a section through the
 * memo is, bit for bit, the section computed directly, on a miss and on a hit, after a
 * part's cut changes (no stale entry), with a budget so small that it keeps starting
 * again, and from parallel threads; an empty prism added to a part keeps the key (it
 * cuts nothing); the caller's own entries round-trip their three shapes. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "testutil.h"
#include "migumi/eval.h"
#include "migumi/mxg.h"
#include "migumi/vec.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NPLANES 24

/* bit-for-bit equality of two shapes, with a message naming the first difference */
static mg_eval *load_eval(const char *name, double r, mg_cut_mode mode, mg_joint **j)
{
    char rel[256];
    snprintf(rel, sizeof rel, "joints/%s", name);
    *j = mg_test_load_joint(rel);
    mg_error err;
    mg_eval *e = NULL;
    assert_ok(mg_eval_new(*j, r, mode, 0.0, &e, &err), &err);
    return e;
}

/* NPLANES planes through the box of part p: axis-aligned and oblique */
static void planes_of(const mg_eval_part *p, mg_frame *f, uint64_t seed)
{
    mg_rng g = {seed};
    mg_error err;
    for (int k = 0; k < NPLANES; k++) {
        mg_vec3 o = {mg_rng_uniform(&g, p->lo.x, p->hi.x), mg_rng_uniform(&g, p->lo.y, p->hi.y),
                     mg_rng_uniform(&g, p->lo.z, p->hi.z)};
        mg_vec3 n = {k % 3 == 0, k % 3 == 1, k % 3 == 2};
        if (k >= NPLANES / 2)
            n = (mg_vec3){mg_rng_uniform(&g, -1, 1), mg_rng_uniform(&g, -1, 1), 0.5 + mg_rng_uniform(&g, 0, 1)};
        assert_ok(mg_frame_from_normal(o, n, &f[k], &err), &err);
    }
}

/* every plane of every part: memo (twice) == direct */
static void check_eval(const mg_eval *e, const mg_frame *planes, size_t np, const char *what)
{
    mg_error err;
    for (size_t i = 0; i < e->nparts; i++)
        for (size_t k = 0; k < np; k++)
            for (int rep = 0; rep < 2; rep++) {
                mg_shape a = {0}, b = {0};
                assert_ok(mg_eval_part_section_direct(&e->parts[i], &planes[k], 0, &a, &err), &err);
                assert_ok(mg_eval_part_section(&e->parts[i], &planes[k], 0, &b, &err), &err);
                mg_test_assert_same_shape(&a, &b, what);
                mg_shape_free(&a);
                mg_shape_free(&b);
            }
}

static void test_hit_equals_direct(void **state)
{
    (void)state;
    const char *names[] = {"shingiri-daimochi-tsugi.mxg", "kanawa-tsugi.mxg", "shiho-ari-tsugi-type-3.mxg"};
    for (size_t q = 0; q < sizeof names / sizeof names[0]; q++) {
        mg_joint *j = NULL;
        mg_eval *e = load_eval(names[q], 3.175, MG_CUTS_OPENED, &j);
        mg_memo *m = mg_memo_new((size_t)1 << 22);
        assert_non_null(m);
        mg_eval_set_memo(e, m);
        assert_ptr_equal(mg_eval_memo(e), m);
        mg_frame f[NPLANES];
        planes_of(&e->parts[0], f, 17 + q);
        check_eval(e, f, NPLANES, names[q]);
        size_t hits, misses;
        mg_memo_stats(m, &hits, &misses);
        /* each (part, plane) misses once, then hits */
        assert_int_equal(misses, e->nparts * NPLANES);
        assert_int_equal(hits, e->nparts * NPLANES);
        mg_eval_free(e);
        mg_memo_free(m);
        mg_joint_free(j);
    }
}

/* a changed cut changes the key; an empty prism does not */
static void test_changed_cut_not_stale(void **state)
{
    (void)state;
    mg_joint *j = NULL;
    mg_eval *e = load_eval("finger-joint.mxg", 3.175, MG_CUTS_OPENED, &j);
    mg_memo *m = mg_memo_new((size_t)1 << 22);
    assert_non_null(m);
    mg_eval_set_memo(e, m);
    mg_eval_part *p = &e->parts[0];
    assert_true(p->ncuts > 0);
    mg_frame f[NPLANES];
    planes_of(p, f, 5);
    check_eval(e, f, NPLANES, "before");
    /* drop cut 0's profile: the part changes, the memo must not answer for it */
    mg_shape keep = p->cuts[0].shape;
    p->cuts[0].shape = (mg_shape){0};
    size_t h0, m0, h1, m1;
    mg_memo_stats(m, &h0, &m0);
    check_eval(e, f, NPLANES, "cut 0 removed");
    mg_memo_stats(m, &h1, &m1);
    assert_true(m1 > m0); /* new keys */
    p->cuts[0].shape = keep;
    /* an empty prism more: every key as before, all hits */
    mg_prism *np = realloc(p->cuts, (p->ncuts + 1) * sizeof *np);
    assert_non_null(np);
    p->cuts = np;
    memset(&p->cuts[p->ncuts], 0, sizeof *np);
    p->cuts[p->ncuts].frame = p->cuts[0].frame;
    p->cuts[p->ncuts].zhi = 1.0;
    p->ncuts++;
    mg_memo_stats(m, &h0, &m0);
    for (size_t k = 0; k < NPLANES; k++) {
        mg_error err;
        mg_shape s = {0};
        assert_ok(mg_eval_part_section(p, &f[k], 0, &s, &err), &err);
        mg_shape_free(&s);
    }
    mg_memo_stats(m, &h1, &m1);
    assert_int_equal(m1, m0);
    assert_int_equal(h1 - h0, NPLANES);
    p->ncuts--;
    mg_eval_free(e);
    mg_memo_free(m);
    mg_joint_free(j);
}

/* a budget of a few sections: it keeps starting again and stays exact */
static void test_small_budget(void **state)
{
    (void)state;
    mg_joint *j = NULL;
    mg_eval *e = load_eval("sao-shachi-tsugi.mxg", 0.0, MG_CUTS_DESIGN, &j);
    mg_memo *m = mg_memo_new(64);
    assert_non_null(m);
    mg_eval_set_memo(e, m);
    mg_frame f[NPLANES];
    planes_of(&e->parts[0], f, 99);
    check_eval(e, f, NPLANES, "budget 64");
    mg_eval_free(e);
    mg_memo_free(m);
    mg_joint_free(j);
}

/* parallel threads share one memo */
static void test_threads(void **state)
{
    (void)state;
    mg_joint *j = NULL;
    mg_eval *e = load_eval("shingiri-daimochi-tsugi.mxg", 3.175, MG_CUTS_OPENED, &j);
    mg_memo *m = mg_memo_new((size_t)1 << 22);
    assert_non_null(m);
    mg_eval_set_memo(e, m);
    mg_frame f[NPLANES];
    planes_of(&e->parts[0], f, 3);
    long n = (long)(e->nparts * NPLANES * 4);
    int bad = 0;
#pragma omp parallel for schedule(dynamic, 1) reduction(+ : bad)
    for (long s = 0; s < n; s++) {
        size_t i = (size_t)(s / 4) % e->nparts, k = (size_t)(s / 4) / e->nparts;
        mg_error err;
        mg_shape a = {0}, b = {0};
        bad += mg_eval_part_section_direct(&e->parts[i], &f[k], 0, &a, &err) != MG_OK;
        bad += mg_eval_part_section(&e->parts[i], &f[k], 0, &b, &err) != MG_OK;
        bool same = a.n == b.n;
        for (size_t l = 0; same && l < a.n; l++)
            same = a.loops[l].n == b.loops[l].n &&
                   memcmp(a.loops[l].v, b.loops[l].v, a.loops[l].n * sizeof *a.loops[l].v) == 0;
        bad += !same;
        mg_shape_free(&a);
        mg_shape_free(&b);
    }
    if (bad)
        fail_msg("%d of %ld parallel sections differ from the direct ones or failed", bad, n);
    mg_eval_free(e);
    mg_memo_free(m);
    mg_joint_free(j);
}

/* the caller's entries: three shapes per key, copies; distinct tags, distinct keys */
static void test_own_entries(void **state)
{
    (void)state;
    mg_error err;
    mg_memo *m = mg_memo_new(1000);
    assert_non_null(m);
    mg_shape v[MG_MEMO_SHAPES] = {{0}};
    assert_ok(mg_shape_rect(0, 0, 2, 1, &v[0], &err), &err);
    assert_ok(mg_shape_circle(1.5, &v[2], &err), &err);
    mg_digest k1 = mg_digest_start(7), k2 = mg_digest_start(8);
    mg_digest_double(&k1, 1.0);
    mg_digest_double(&k2, 1.0);
    mg_shape out[MG_MEMO_SHAPES];
    mg_status st;
    assert_false(mg_memo_get(m, k1, out, &st, &err));
    mg_memo_put(m, k1, v);
    assert_true(mg_memo_get(m, k1, out, &st, &err));
    assert_ok(st, &err);
    mg_test_assert_same_shape(&out[0], &v[0], "slot 0");
    assert_int_equal(out[1].n, 0);
    mg_test_assert_same_shape(&out[2], &v[2], "slot 2");
    assert_near(mg_shape_area(&out[0]), 2.0, 1e-12);
    for (int k = 0; k < MG_MEMO_SHAPES; k++)
        mg_shape_free(&out[k]);
    assert_false(mg_memo_get(m, k2, out, &st, &err));
    for (int k = 0; k < MG_MEMO_SHAPES; k++)
        mg_shape_free(&v[k]);
    mg_memo_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hit_equals_direct),
        cmocka_unit_test(test_changed_cut_not_stale),
        cmocka_unit_test(test_small_budget),
        cmocka_unit_test(test_threads),
        cmocka_unit_test(test_own_entries),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
