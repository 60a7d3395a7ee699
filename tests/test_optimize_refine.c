/* --refine (o->refine, docs/optimize.md §2.2): from the flip result that fits, candidates
 * that may fit with less D (the flip method in the other sweep orders, with and without
 * new cuts; the gradient losses), kept only when the joint still fits.
 *
 * On the dovetail of joints/ari-tsugi the refined joint has a lower D than the flip
 * result, and every figure is checked independently of the optimiser's report: D and V
 * by mg_evaluate_model on the output (millable as written), the assembly by
 * mg_assembly_check, both against the refined joint as returned. On the square peg the
 * flip result is already the least D a fit can have (the pocket cannot lose its corner
 * slivers, so the peg must: D = 2 (4 - pi) r^2 L), so nothing lowers it: refine keeps the
 * flip result byte for byte. Both are deterministic (the same program text twice). */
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
#include "migumi/optimize.h"
#include "testutil.h"

typedef struct fit_eval {
    mg_model_eval ev;
    bool assembles;
} fit_eval;

/* The model as written against the design j: exact V, D, millability, the assembly check. */
static fit_eval evaluate(const mg_joint *model, const mg_joint *j, double r)
{
    mg_error err;
    mg_eval *design = NULL;
    assert_ok(mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &design, &err), &err);
    mg_coupling_opts co = mg_coupling_opts_default();
    co.voxels = 8;
    fit_eval f;
    assert_ok(mg_evaluate_model(model, design, r, &co, true, &f.ev, &err), &err);
    mg_eval_free(design);
    mg_assembly_report as;
    assert_ok(mg_assembly_check(model, NULL, &as, &err), &err);
    f.assembles = as.ok;
    return f;
}

static mg_joint *optimize(const mg_joint *j, double r, bool refine, mg_joint_opt_report *rep)
{
    mg_opt_options o;
    mg_opt_options_default(&o);
    o.refine = refine;
    mg_joint *out = NULL;
    mg_error err;
    assert_ok(mg_joint_optimize(j, r, MG_OPT_FLIP, &o, &out, rep, &err), &err);
    return out;
}

static void test_refine_lowers_D(void **state)
{
    (void)state;
    const double r = 3.175;
    mg_joint *j = mg_test_load_joint("joints/ari-tsugi.mxg");
    mg_joint_opt_report rf, rr;
    mg_joint *flip = optimize(j, r, false, &rf), *ref = optimize(j, r, true, &rr);
    fit_eval ef = evaluate(flip, j, r), er = evaluate(ref, j, r);
    printf("ari-tsugi: flip V %.2f D %.2f; refined V %.2f D %.2f (%s, %zu candidates)\n", ef.ev.violation,
           ef.ev.deviation, er.ev.violation, er.ev.deviation, rr.refine_from, rr.refine_candidates);
    assert_true(ef.assembles && ef.ev.coupled && ef.ev.millable); /* the flip result fits */
    assert_true(rr.refine_tried && rr.refined);
    assert_true(er.ev.deviation < ef.ev.deviation - 1.0);
    assert_true(er.ev.violation < MG_TAU_DEFAULT);
    assert_true(er.ev.coupled && er.ev.millable && er.assembles);
    assert_true(rr.fits);
    /* deterministic: the same input gives the same program text */
    mg_joint_opt_report r2;
    mg_joint *again = optimize(j, r, true, &r2);
    mg_test_assert_same_program(ref, again, "refined ari-tsugi, run twice");
    mg_joint_free(again);
    /* written in the design's order: the same parts, the design's cuts first, in order */
    assert_int_equal(ref->nparts, j->nparts);
    for (size_t k = 0; k < j->nparts; k++) {
        assert_string_equal(ref->parts[k].name, j->parts[k].name);
        assert_true(ref->parts[k].ncuts >= j->parts[k].ncuts);
        for (size_t c = 0; c < j->parts[k].ncuts; c++)
            assert_string_equal(ref->parts[k].cuts[c].name, j->parts[k].cuts[c].name);
    }
    /* the report's figures are the output's */
    assert_near(rr.refine_D0, ef.ev.deviation, 1e-6 * ef.ev.deviation);
    assert_near(rr.refine_D1, er.ev.deviation, 1e-6 * er.ev.deviation);
    assert_near(rr.refine_V1, er.ev.violation, 1e-6 + 1e-6 * er.ev.violation);
    mg_joint_free(flip);
    mg_joint_free(ref);
    mg_joint_free(j);
}

static void test_refine_peg_at_bound(void **state)
{
    (void)state;
    const double r = 3.175, L = 15.0;
    mg_joint *j = mg_test_load_joint("tests/examples/square_peg.mxg");
    mg_joint_opt_report rf, rr;
    mg_joint *flip = optimize(j, r, false, &rf), *ref = optimize(j, r, true, &rr);
    fit_eval er = evaluate(ref, j, r);
    double bound = 2.0 * (4.0 - M_PI) * r * r * L;
    printf("square peg: refined D %.4f (bound %.4f), %zu candidates\n", er.ev.deviation, bound, rr.refine_candidates);
    assert_true(rr.refine_tried && !rr.refined);
    assert_true(rr.refine_candidates >= 3);
    assert_near(er.ev.deviation, bound, 1e-6 * bound);
    assert_true(er.assembles && er.ev.coupled && er.ev.millable);
    mg_test_assert_same_program(flip, ref, "the peg, flip and refined");
    mg_joint_free(flip);
    mg_joint_free(ref);
    mg_joint_free(j);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_refine_lowers_D),
        cmocka_unit_test(test_refine_peg_at_bound),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
