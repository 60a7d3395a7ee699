/* The joint-level guard of the gradient method (src/optimize/joint_guard.c): whatever the
 * slice stage gives, the joint's exact 3D V (as bench measures it) is at most MO's.
 *  - a joint where the gradient method beats MO (the square peg): the guard keeps the
 *    gradient result, V well below MO's;
 *  - a model worse than MO (MO with the pocket dilated by 1 mm: a gap all round): the
 *    guard gives MO's V back;
 *  - a mixed model (the peg's cut from the flip result, which matches MO's pocket, with
 *    the dilated pocket): the guard takes the good cut and MO's pocket, lower than both
 *    the model and MO.
 * MO's V is measured independently (mg_baseline + mg_evaluate_model).
 * And the slice guard (docs/optimize.md §2 step 6): with the ODF initialisation each
 * slice's baseline is the better of MO and ODF at the full radius, so its summed slice V
 * is at most the MO-initialised run's baseline, and no slice ends above its baseline
 * (a ramped descent that lost runs once more from the baseline at the target radius). */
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
#include "optimize/joint_guard.h"
#include "testutil.h"

#define R 3.175

/* V of a model against the design, as bench measures it */
static double violation(const mg_joint *model, const mg_joint *design_joint)
{
    mg_error err;
    mg_eval *design = NULL;
    assert_ok(mg_eval_new(design_joint, 0, MG_CUTS_DESIGN, 0, &design, &err), &err);
    mg_coupling_opts co = mg_coupling_opts_default();
    co.voxels = OPT_GUARD_VOXELS;
    mg_model_eval ev;
    assert_ok(mg_evaluate_model(model, design, R, &co, true, &ev, &err), &err);
    assert_true(ev.millable);
    mg_eval_free(design);
    return ev.violation;
}

static double mo_violation(const mg_joint *j)
{
    mg_error err;
    mg_joint *mo = NULL;
    assert_ok(mg_baseline(j, MG_METHOD_MO, R, &mo, &err), &err);
    double V = violation(mo, j);
    mg_joint_free(mo);
    return V;
}

/* cut c of part k in m, dilated by d (a gap of width d opens around it) */
static void dilate_cut(mg_joint *m, size_t k, size_t c, double d)
{
    mg_csg *n = mg_csg_new(MG_CSG_DILATE);
    assert_non_null(n);
    n->amount = d;
    mg_error err;
    assert_ok(mg_csg_add_kid(n, m->parts[k].cuts[c].profile, &err), &err);
    m->parts[k].cuts[c].profile = n;
}

static void test_guard_gradient_better(void **state)
{
    (void)state;
    mg_joint *j = mg_test_load_joint("tests/examples/square_peg.mxg");
    mg_opt_options o;
    mg_opt_options_default(&o);
    mg_joint *out = NULL;
    mg_joint_opt_report rep;
    mg_error err;
    assert_ok(mg_joint_optimize(j, R, MG_OPT_GRADIENT_ODF, &o, &out, &rep, &err), &err);
    double Vmo = mo_violation(j), V = violation(out, j);
    printf("square peg: V gradient %.2f, MO %.2f (independent %.2f), guarded %.2f (independent %.2f)\n",
           rep.guard_V_gradient, rep.guard_V_mo, Vmo, rep.guard_V, V);
    assert_true(rep.guard_checked);
    assert_near(rep.guard_V_mo, Vmo, 1e-6);
    assert_near(rep.guard_V, V, 1e-6);
    assert_true(rep.guard_V_gradient < 0.5 * Vmo); /* the case: the gradient method wins */
    assert_true(V <= rep.guard_V_gradient + 1e-6);
    assert_true(V <= Vmo);
    mg_joint_free(out);
    mg_joint_free(j);
}

/* With the ODF initialisation the ODF model, whole, is the guard's last candidate: taken
 * exactly when it is millable as written and below the per-cut choice (here MO's 129.80,
 * from a model worse than MO). ODF's V and millability measured independently. */
static void test_guard_odf_model(void **state)
{
    (void)state;
    mg_joint *j = mg_test_load_joint("tests/examples/square_peg.mxg");
    mg_error err;
    mg_joint *odf = NULL, *bad = NULL;
    assert_ok(mg_baseline(j, MG_METHOD_ODF, R, &odf, &err), &err);
    mg_eval *design = NULL;
    assert_ok(mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &design, &err), &err);
    mg_coupling_opts co = mg_coupling_opts_default();
    co.voxels = OPT_GUARD_VOXELS;
    mg_model_eval ev;
    assert_ok(mg_evaluate_model(odf, design, R, &co, true, &ev, &err), &err);
    assert_ok(mg_baseline(j, MG_METHOD_MO, R, &bad, &err), &err);
    dilate_cut(bad, 0, 0, 1.0);
    mg_joint_opt_report rep;
    memset(&rep, 0, sizeof rep);
    assert_ok(opt_joint_guard(j, R, true, NULL, NULL, &bad, &rep, &err), &err);
    double Vmo = mo_violation(j);
    printf("square peg: ODF model V %.2f millable %d; guard V %.2f, ODF kept %d (MO %.2f)\n", ev.violation,
           ev.millable, rep.guard_V, rep.guard_odf, Vmo);
    bool take = ev.millable && ev.violation < Vmo - 1e-6;
    assert_int_equal(rep.guard_odf, take);
    if (take) {
        assert_near(rep.guard_V, ev.violation, 1e-6);
        assert_near(violation(bad, j), ev.violation, 1e-6);
    } else {
        assert_near(rep.guard_V, Vmo, 1e-6);
    }
    mg_eval_free(design);
    mg_joint_free(odf);
    mg_joint_free(bad);
    mg_joint_free(j);
}

static void slice_stage(const mg_joint *j, mg_opt_method m, mg_joint_opt_report *rep)
{
    mg_opt_options o;
    mg_opt_options_default(&o);
    o.iterations = 12;
    o.no_joint_guard = true; /* the slice stage's own numbers */
    mg_joint *out = NULL;
    mg_error err;
    assert_ok(mg_joint_optimize(j, R, m, &o, &out, rep, &err), &err);
    mg_joint_free(out);
}

static void test_slice_guard_baselines(void **state)
{
    (void)state;
    mg_joint *j = mg_test_load_joint("tests/examples/square_peg.mxg");
    mg_joint_opt_report ro, rm;
    slice_stage(j, MG_OPT_GRADIENT_ODF, &ro);
    slice_stage(j, MG_OPT_GRADIENT_MO, &rm);
    double bo = ro.overlap_before + ro.gap_before, ao = ro.overlap_after + ro.gap_after;
    double bm = rm.overlap_before + rm.gap_before, am = rm.overlap_after + rm.gap_after;
    printf("square peg slices: ODF init baseline %.3f -> %.3f (%zu of %zu baselines ODF, %zu restarted); "
           "MO init %.3f -> %.3f (%zu restarted)\n",
           bo, ao, ro.nslices_odf_baseline, ro.nslices, ro.nslices_restarted, bm, am, rm.nslices_restarted);
    assert_true(ro.nslices > 0 && ro.nslices == rm.nslices);
    assert_true(bo <= bm + 1e-9);
    assert_true(ao <= bo + 1e-9);
    assert_true(am <= bm + 1e-9);
    assert_true(ro.nslices_odf_baseline <= ro.nslices && ro.nslices_restarted <= ro.nslices);
    assert_int_equal(rm.nslices_odf_baseline, 0); /* MO initialisation: MO is the baseline */
    if (ro.nslices_odf_baseline > 0)
        assert_true(bo < bm);
    mg_joint_free(j);
}

static void test_guard_gradient_worse(void **state)
{
    (void)state;
    mg_joint *j = mg_test_load_joint("tests/examples/square_peg.mxg");
    mg_error err;
    mg_joint *bad = NULL;
    assert_ok(mg_baseline(j, MG_METHOD_MO, R, &bad, &err), &err);
    dilate_cut(bad, 0, 0, 1.0);
    double Vbad = violation(bad, j), Vmo = mo_violation(j);
    mg_joint_opt_report rep;
    memset(&rep, 0, sizeof rep);
    assert_ok(opt_joint_guard(j, R, false, NULL, NULL, &bad, &rep, &err), &err);
    double V = violation(bad, j);
    printf("dilated pocket: V model %.2f, MO %.2f, guarded %.2f (%zu cut(s) on MO)\n", Vbad, Vmo, V,
           rep.guard_mo_cuts);
    assert_true(Vbad > Vmo + 100.0); /* the case: the model is worse than MO */
    assert_near(rep.guard_V_gradient, Vbad, 1e-6);
    assert_true(V <= Vmo + 1e-6);
    assert_near(V, rep.guard_V, 1e-6);
    assert_true(rep.guard_mo_cuts >= 1);
    mg_joint_free(bad);
    mg_joint_free(j);
}

static void test_guard_per_cut(void **state)
{
    (void)state;
    mg_joint *j = mg_test_load_joint("tests/examples/square_peg.mxg");
    mg_error err;
    mg_joint *mixed = NULL;
    assert_ok(mg_joint_optimize(j, R, MG_OPT_FLIP, NULL, &mixed, NULL, &err), &err);
    assert_int_equal(mixed->parts[0].ncuts, 1);
    /* the flip result's pocket, replaced by MO's pocket dilated by 1 mm */
    mg_joint *mo = NULL;
    assert_ok(mg_baseline(j, MG_METHOD_MO, R, &mo, &err), &err);
    mg_csg_free(mixed->parts[0].cuts[0].profile);
    mixed->parts[0].cuts[0].profile = mg_csg_clone(mo->parts[0].cuts[0].profile);
    dilate_cut(mixed, 0, 0, 1.0);
    double Vmixed = violation(mixed, j), Vmo = mo_violation(j);
    mg_joint_opt_report rep;
    memset(&rep, 0, sizeof rep);
    assert_ok(opt_joint_guard(j, R, false, NULL, NULL, &mixed, &rep, &err), &err);
    double V = violation(mixed, j);
    printf("good peg, dilated pocket: V model %.2f, MO %.2f, guarded %.2f (%zu cut(s) on MO)\n", Vmixed, Vmo, V,
           rep.guard_mo_cuts);
    assert_true(Vmixed > Vmo);
    /* the pocket from MO, the peg from the model: the peg's rounded edges match MO's
     * pocket, so V is far below MO's (the flip result's peg fits MO's pocket exactly) */
    assert_int_equal(rep.guard_mo_cuts, 1);
    assert_true(V < 0.1 * Vmo);
    mg_joint_free(mo);
    mg_joint_free(mixed);
    mg_joint_free(j);
}

/* The slice stage's other candidates (joint_guard.h), judged per cut by the exact 3D V:
 * the model's peg cut is the flip result's shoulder dilated by 1 mm (a gap all round),
 * MO's shoulder leaves the peg sharp (overlap at the pocket's milled corners), and the
 * one candidate that fits MO's pocket, the flip result's own shoulder, is given only as
 * a restart candidate; the pocket gets a bad candidate too. The guard must take the
 * shoulder's candidate: V equal to the flip result's, evaluated independently, and below
 * the model and MO. And no single switch of the result (each combination evaluated
 * independently) is lower: the search ends at a local minimum of the exact V. */
static void test_guard_candidates(void **state)
{
    (void)state;
    mg_joint *j = mg_test_load_joint("tests/examples/square_peg.mxg");
    mg_error err;
    mg_joint *flip = NULL, *mo = NULL;
    assert_ok(mg_joint_optimize(j, R, MG_OPT_FLIP, NULL, &flip, NULL, &err), &err);
    assert_ok(mg_baseline(j, MG_METHOD_MO, R, &mo, &err), &err);
    assert_int_equal(flip->parts[0].ncuts, 1);
    assert_int_equal(flip->parts[1].ncuts, 1);
    mg_joint *model = mg_joint_clone(flip);
    assert_non_null(model);
    dilate_cut(model, 1, 0, 1.0);
    mg_joint *badpocket = mg_joint_clone(mo);
    assert_non_null(badpocket);
    dilate_cut(badpocket, 0, 0, 1.0);
    double Vflip = violation(flip, j), Vmodel = violation(model, j), Vmo = mo_violation(j);
    opt_guard_alts alts = {.n = 2};
    alts.alt = calloc(2 * OPT_ALT_N, sizeof *alts.alt);
    alts.slice = calloc(2, sizeof *alts.slice);
    assert_non_null(alts.alt);
    assert_non_null(alts.slice);
    alts.slice[0] = 0;
    alts.slice[1] = 1;
    alts.alt[0 * OPT_ALT_N + OPT_ALT_DESCENT] = mg_csg_clone(badpocket->parts[0].cuts[0].profile);
    alts.alt[1 * OPT_ALT_N + OPT_ALT_RESTART] = mg_csg_clone(flip->parts[1].cuts[0].profile);
    mg_joint_opt_report rep;
    memset(&rep, 0, sizeof rep);
    mg_joint *out = mg_joint_clone(model);
    assert_non_null(out);
    assert_ok(opt_joint_guard(j, R, false, &alts, NULL, &out, &rep, &err), &err);
    double V = violation(out, j);
    printf("candidates: V model %.2f, MO %.2f, flip %.2f; guarded %.2f (independent %.2f), %zu cut(s) on a "
           "candidate, %zu on MO, %zu evaluations\n",
           Vmodel, Vmo, Vflip, rep.guard_V, V, rep.guard_alt_cuts, rep.guard_mo_cuts, rep.guard_evals);
    assert_true(Vflip < 0.1 * Vmo && Vmodel > Vmo); /* the case */
    assert_near(rep.guard_V, V, 1e-6);
    assert_near(V, Vflip, 1e-6);
    assert_true(rep.guard_alt_cuts >= 1);
    /* local minimum: every single switch of the result, built and evaluated here */
    const mg_csg *opts[2][2 + OPT_ALT_N] = {
        {model->parts[0].cuts[0].profile, mo->parts[0].cuts[0].profile, badpocket->parts[0].cuts[0].profile},
        {model->parts[1].cuts[0].profile, mo->parts[1].cuts[0].profile, NULL, flip->parts[1].cuts[0].profile}};
    for (size_t u = 0; u < 2; u++)
        for (size_t c = 0; c < 2 + OPT_ALT_N; c++) {
            if (!opts[u][c])
                continue;
            mg_joint *t = mg_joint_clone(out);
            assert_non_null(t);
            mg_csg_free(t->parts[u].cuts[0].profile);
            t->parts[u].cuts[0].profile = mg_csg_clone(opts[u][c]);
            assert_true(violation(t, j) >= V - 1e-6);
            mg_joint_free(t);
        }
    opt_guard_alts_free(&alts);
    mg_joint_free(out);
    mg_joint_free(badpocket);
    mg_joint_free(model);
    mg_joint_free(mo);
    mg_joint_free(flip);
    mg_joint_free(j);
}

/* An air opening that is not millable as written is left out, however low its V: on the
 * square peg with MO's cuts, the pocket's "air opening" is given as its raw design
 * profile (sharp corners: V 0 against the sharp peg, but not millable). The guard keeps
 * MO's V and a millable result (both evaluated independently) and counts the one left
 * out; taking it would have given V 0. */
static void test_guard_air_unmillable(void **state)
{
    (void)state;
    mg_joint *j = mg_test_load_joint("tests/examples/square_peg.mxg");
    mg_error err;
    mg_joint *mo = NULL;
    assert_ok(mg_baseline(j, MG_METHOD_MO, R, &mo, &err), &err);
    opt_guard_alts alts = {.n = 2};
    alts.alt = calloc(2 * OPT_ALT_N, sizeof *alts.alt);
    alts.slice = calloc(2, sizeof *alts.slice);
    assert_non_null(alts.alt);
    assert_non_null(alts.slice);
    alts.slice[0] = alts.slice[1] = -1;
    alts.alt[0 * OPT_ALT_N + OPT_ALT_AIR] = mg_csg_clone(j->parts[0].cuts[0].profile);
    mg_joint_opt_report rep;
    memset(&rep, 0, sizeof rep);
    mg_joint *out = mg_joint_clone(mo);
    assert_non_null(out);
    assert_ok(opt_joint_guard(j, R, false, &alts, NULL, &out, &rep, &err), &err);
    double Vmo = mo_violation(j), V = violation(out, j); /* violation() asserts millable */
    printf("unmillable air opening: guarded V %.2f (MO %.2f), %zu left out, %zu taken\n", V, Vmo,
           rep.guard_air_unmillable, rep.guard_air_cuts);
    assert_int_equal(rep.guard_air_unmillable, 1);
    assert_int_equal(rep.guard_air_cuts, 0);
    assert_near(V, Vmo, 1e-6);
    opt_guard_alts_free(&alts);
    mg_joint_free(out);
    mg_joint_free(mo);
    mg_joint_free(j);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_guard_gradient_better),
        cmocka_unit_test(test_guard_gradient_worse),
        cmocka_unit_test(test_guard_per_cut),
        cmocka_unit_test(test_slice_guard_baselines),
        cmocka_unit_test(test_guard_odf_model),
        cmocka_unit_test(test_guard_candidates),
        cmocka_unit_test(test_guard_air_unmillable),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
