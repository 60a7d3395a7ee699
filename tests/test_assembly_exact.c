/* The assembly check's exact state test (issue #14, Deliver 1: "no overlap beyond a
 * documented epsilon at any step of the states, including the assembled state";
 * docs/analysis.md, "Assembly"; src/analysis/assembly.c, state_overlap):
 *  - a square pin in a square hole whose corners are filleted with rho = 0.5 mm: the
 *    four slivers, 4 (1 - pi/4) rho^2 L in all, lie between the 1 mm rows the steps are
 *    integrated on, and the pin's path along itself never changes them; the check now
 *    fails in the assembled state with that analytic overlap; its twin, the pin with the
 *    same fillets on its edges, passes;
 *  - tests/data/suberi-hozo-sashi-optimised.mxg, main's optimised suberi-hozo-sashi,
 *    whose komisen is jammed by 4.65 mm^3 against the post: the check fails in the
 *    assembled state on that pair, with the pair overlap that mg_coupling_compute's voxel
 *    count measures independently; its twins pass: the design, and
 *    tests/data/sashi-awase-komisen-uchi-optimised.mxg (the other pinned joint of the
 *    dataset, optimised the same way, V 0). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "migumi/analysis.h"
#include "migumi/eval.h"
#include "testutil.h"

#define RHO 0.5
#define SIDE 8.0
#define LEN 30.0

static mg_joint *parse(const char *text)
{
    mg_joint *j = NULL;
    mg_error err;
    mg_error_clear(&err);
    assert_ok(mg_mxg_parse(text, strlen(text), "<pin>", NULL, 0, &j, &err), &err);
    return j;
}

static mg_assembly_report check(const mg_joint *j)
{
    mg_assembly_report r;
    mg_error err;
    mg_error_clear(&err);
    mg_assembly_opts o = mg_assembly_opts_default();
    assert_ok(mg_assembly_check(j, &o, &r, &err), &err);
    return r;
}

/* A 30 mm block with a through hole along X (a 7 x 7 square dilated by rho: side 8,
 * filleted corners) and an 8 mm pin along X, 30 mm long, pulled out along +X; with
 * `rounded` the pin's edges carry the same fillets (an outline cut from +X). */
static mg_joint *pin_joint(bool rounded)
{
    char text[2048];
    snprintf(text, sizeof text,
             "tool radius 0\n"
             "part block {\n"
             "  stock box(min = [-15, -15, -15], max = [15, 15, 15])\n"
             "  cut hole { plane origin [15, 0, 0] normal [1, 0, 0]; depth 32\n"
             "             profile dilate(rect([%g, %g]), %g) }\n"
             "}\n"
             "part pin {\n"
             "  stock box(min = [-15, %g, %g], max = [15, %g, %g])\n"
             "%s"
             "}\n"
             "assembly { state 1 { move pin by [45, 0, 0] } }\n",
             SIDE - 2 * RHO, SIDE - 2 * RHO, RHO, -SIDE / 2, -SIDE / 2, SIDE / 2, SIDE / 2,
             rounded ? "  cut outline { plane origin [16, 0, 0] normal [1, 0, 0]; depth 32\n"
                       "                profile difference(rect([20, 20]), dilate(rect([7, 7]), 0.5)) }\n"
                     : "");
    return parse(text);
}

static void test_pin_slivers(void **state)
{
    (void)state;
    mg_joint *j = pin_joint(false);
    mg_assembly_report r = check(j);
    double want = 4 * (1 - MG_PI / 4) * RHO * RHO * LEN; /* 6.44 mm^3 */
    assert_true(want > 10 * mg_assembly_opts_default().tol);
    assert_false(r.ok);
    assert_true(r.collision);
    assert_true(r.exact);
    assert_true(r.from_key == 0 && r.to_key == 1 && r.fraction == 0);
    /* the message names the state, not "0% of the way from state 0 to 1" */
    char where[96];
    mg_assembly_where(&r, where, sizeof where);
    assert_string_equal(where, "in the assembled state");
    mg_assembly_report mid = r;
    mid.fraction = 0.25;
    mg_assembly_where(&mid, where, sizeof where);
    assert_string_equal(where, "at 25% of the way from state 0 to 1");
    mid.from_key = 1;
    mid.to_key = 2;
    mid.fraction = 1;
    mg_assembly_where(&mid, where, sizeof where);
    assert_string_equal(where, "at state 2");
    assert_int_equal(r.a, 0);
    assert_int_equal(r.b, 1);
    assert_near(r.overlap, want, 0.01 * want);
    mg_joint_free(j);

    j = pin_joint(true);
    r = check(j);
    assert_true(r.ok);
    assert_false(r.collision);
    assert_true(r.max_overlap < 0.01);
    mg_joint_free(j);
}

/* the voxel pair overlap of parts (a, b) of j in its assembled state, cuts as written */
static double voxel_pair_overlap(const mg_joint *j, size_t a, size_t b)
{
    mg_eval *e = NULL;
    mg_error err;
    mg_error_clear(&err);
    assert_ok(mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &e, &err), &err);
    mg_coupling c;
    mg_coupling_opts o = mg_coupling_opts_default();
    assert_ok(mg_coupling_compute(e, e, &o, &c, &err), &err);
    double v = NAN;
    for (size_t k = 0; k < c.npairs; k++)
        if (c.pairs[k].a == a && c.pairs[k].b == b)
            v = c.pairs[k].voxel_overlap;
    mg_coupling_free(&c);
    mg_eval_free(e);
    return v;
}

static void test_suberi_optimised(void **state)
{
    (void)state;
    mg_joint *j = mg_test_load_joint("tests/data/suberi-hozo-sashi-optimised.mxg");
    mg_assembly_report r = check(j);
    assert_false(r.ok);
    assert_true(r.collision && r.exact);
    assert_true(r.from_key == 0 && r.fraction == 0);
    assert_string_equal(j->parts[r.a].name, "post");
    assert_string_equal(j->parts[r.b].name, "komisen");
    double vox = voxel_pair_overlap(j, r.a, r.b);
    assert_true(vox > 1);
    assert_near(r.overlap, vox, 0.1 * vox);
    mg_joint_free(j);
}

static void test_twins_pass(void **state)
{
    (void)state;
    const char *files[] = {"joints/suberi-hozo-sashi.mxg", "tests/data/sashi-awase-komisen-uchi-optimised.mxg"};
    for (size_t f = 0; f < 2; f++) {
        mg_joint *j = mg_test_load_joint(files[f]);
        mg_assembly_report r = check(j);
        if (!r.ok)
            fail_msg("%s: the assembly check fails (pair %zu-%zu, %.3f mm^3)", files[f], r.a, r.b, r.overlap);
        assert_true(r.max_overlap <= mg_assembly_opts_default().tol);
        mg_joint_free(j);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pin_slivers),
        cmocka_unit_test(test_suberi_optimised),
        cmocka_unit_test(test_twins_pass),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
