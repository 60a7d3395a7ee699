/* Layer 2 (whole joints): a square tenon in a mortise, both milled along Z, and the CLI.
 * The optimised joint's cuts hold dilate(polyarc(g), r) profiles, it saves and parses
 * back, and the summed slice violation drops well below the MO baseline's. A dataset
 * joint (kine-kata-tsugi) whose key outline is thinner than the bit, so that it is never
 * optimised, comes out millable as written (MG_AN_EXACT).
 *
 * The flip stage (the default method): the square peg of tests/examples and the dovetail
 * of joints/ari-tsugi come out millable with V <= 10% of MO's and <= ODF's, the peg's
 * deviation is the analytic 2 (4 - pi) r^2 L (both parts lose the corner slivers), no
 * gap opens, the output is deterministic, and on ken-tome-hozo-tsugi a new cut from the
 * far side is what resolves the mortise's corners. Random star-shaped pegs with arcs come
 * out millable, without gaps and never worse than MO. */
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

static const char *const tenon_mxg =
    "units mm\n"
    "tool radius 3.175\n"
    "joint \"Test tenon\" {\n"
    "  family other\n"
    "}\n"
    "part mortise {\n"
    "  stock box(min = [-15, -15, 0], max = [15, 15, 30])\n"
    "  cut hole {\n"
    "    plane origin [0, 0, 30] normal [0, 0, 1]\n"
    "    depth 12\n"
    "    profile rect(min = [-6, -6], max = [6, 6])\n"
    "  }\n"
    "}\n"
    "part tenon {\n"
    "  stock box(min = [-15, -15, 18], max = [15, 15, 50])\n"
    "  cut shoulder {\n"
    "    plane origin [0, 0, 30] normal [0, 0, -1]\n"
    "    depth 0\n"
    "    profile difference(rect(min = [-20, -20], max = [20, 20]), rect(min = [-6, -6], max = [6, 6]))\n"
    "  }\n"
    "}\n";

static void test_joint_tenon(void **state)
{
    (void)state;
    mg_joint *j = NULL;
    mg_error err;
    mg_status st = mg_mxg_parse(tenon_mxg, strlen(tenon_mxg), "tenon.mxg", NULL, 0, &j, &err);
    if (st != MG_OK) {
        char line[2048];
        mg_error_format(&err, line, sizeof line);
        printf("%s\n", line);
    }
    assert_int_equal(st, MG_OK);
    mg_opt_options o;
    mg_opt_options_default(&o);
    o.iterations = 250;
    mg_joint *out = NULL;
    mg_joint_opt_report rep;
    st = mg_joint_optimize(j, 3.175, MG_OPT_GRADIENT_MO, &o, &out, &rep, &err);
    if (st != MG_OK) {
        char line[2048];
        mg_error_format(&err, line, sizeof line);
        printf("%s\n", line);
    }
    assert_int_equal(st, MG_OK);
    printf("tenon joint: %zu slice(s), %zu cut(s); slice V (overlap + gap) %.3f -> %.3f mm^3; loss %.3f -> %.3f\n",
           rep.nslices, rep.ncuts_optimised, rep.overlap_before + rep.gap_before, rep.overlap_after + rep.gap_after,
           rep.loss_before, rep.loss_after);
    assert_true(rep.nslices >= 1);
    assert_int_equal(rep.ncuts_optimised, 2);
    assert_true(rep.overlap_before + rep.gap_before > 10.0);
    assert_true(rep.overlap_after + rep.gap_after <= 0.2 * (rep.overlap_before + rep.gap_before));
    /* every optimised cut is dilate(polyarc(g), r) */
    for (size_t k = 0; k < out->nparts; k++)
        for (size_t c = 0; c < out->parts[k].ncuts; c++) {
            const mg_csg *p = out->parts[k].cuts[c].profile;
            assert_int_equal(p->kind, MG_CSG_DILATE);
            assert_near(p->amount, 3.175, 1e-12);
        }
    /* writes and parses back */
    mg_buf b = {0};
    assert_int_equal(mg_mxg_write(out, &b, &err), MG_OK);
    mg_joint *back = NULL;
    assert_int_equal(mg_mxg_parse(b.data, b.len, "out.mxg", NULL, 0, &back, &err), MG_OK);
    assert_int_equal(back->nparts, 2);
    mg_joint_free(back);
    mg_buf_free(&b);
    /* bad arguments */
    mg_joint *none = NULL;
    assert_int_equal(mg_joint_optimize(j, -1.0, MG_OPT_GRADIENT_MO, &o, &none, NULL, &err), MG_ERR_INPUT);
    assert_int_equal(mg_joint_optimize(j, 3.175, (mg_opt_method)99, &o, &none, NULL, &err), MG_ERR_INPUT);
    assert_null(none);
    mg_joint_free(out);
    mg_joint_free(j);
}

/* Regression: the key of kine-kata-tsugi (its form before issue #16, kept as
 * tests/data/kine-kata-thin-rim.mxg) is cut from a 2 mm rim (thinner than 2r), so its
 * cut is frozen and was written as its raw design profile, whose concave waist corners a
 * bit of radius r cannot mill. Every output cut must be millable as written. */
static void test_joint_millable(void **state)
{
    (void)state;
    mg_joint *j = mg_test_load_joint("tests/data/kine-kata-thin-rim.mxg");
    mg_error err;
    mg_opt_options o;
    mg_opt_options_default(&o);
    o.iterations = 4; /* the schedule still ends at the full radius */
    mg_joint *out = NULL;
    mg_joint_opt_report rep;
    assert_int_equal(mg_joint_optimize(j, 3.175, MG_OPT_GRADIENT_MO, &o, &out, &rep, &err), MG_OK);
    mg_eval *an = NULL;
    assert_int_equal(mg_eval_new(out, 3.175, MG_CUTS_AS_WRITTEN, 0, &an, &err), MG_OK);
    mg_mill_report mr = {0};
    assert_int_equal(mg_millability(an, 3.175, 0, &mr, &err), MG_OK);
    for (size_t i = 0; i < mr.ncuts; i++) {
        const mg_cut_mill *c = &mr.cuts[i];
        printf("kine-kata-tsugi: part %zu cut %zu millable %d, max deviation %.4f mm\n", c->part, c->cut,
               (int)c->millable, c->max_deviation);
    }
    assert_true(mr.millable);
    /* the key's rim is thinner than the bit: it is milled from the air around the key's
     * blank (its air path), not left uncut */
    assert_int_equal(out->nparts, 3);
    assert_int_equal(out->parts[2].ncuts, 1);
    assert_int_equal(out->parts[2].cuts[0].profile->kind, MG_CSG_DILATE);
    /* the design itself is not millable as written (the test would be moot otherwise) */
    mg_eval *ad = NULL;
    mg_mill_report md = {0};
    assert_int_equal(mg_eval_new(j, 3.175, MG_CUTS_AS_WRITTEN, 0, &ad, &err), MG_OK);
    assert_int_equal(mg_millability(ad, 3.175, 0, &md, &err), MG_OK);
    assert_false(md.millable);
    mg_mill_report_free(&md);
    mg_eval_free(ad);
    mg_mill_report_free(&mr);
    mg_eval_free(an);
    mg_joint_free(out);
    mg_joint_free(j);
}

typedef struct eval {
    bool millable;
    double overlap, gap, V, D;
} eval;

/* The model evaluated with its cuts milled as written, against the design j. */
static eval evaluate(const mg_joint *model, const mg_joint *j, double r)
{
    mg_error err;
    mg_eval *design = NULL;
    assert_int_equal(mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &design, &err), MG_OK);
    mg_coupling_opts co = mg_coupling_opts_default(); co.voxels = 24;
    mg_model_eval m;
    assert_int_equal(mg_evaluate_model(model, design, r, &co, true, &m, &err), MG_OK);
    mg_eval_free(design);
    return (eval){m.millable, m.overlap, m.gap, m.violation, m.deviation};
}

static eval baseline_eval(const mg_joint *j, mg_method m, double r)
{
    mg_joint *b = NULL;
    mg_error err;
    assert_int_equal(mg_baseline(j, m, r, &b, &err), MG_OK);
    eval e = evaluate(b, j, r);
    mg_joint_free(b);
    return e;
}

static void flip_case(const char *rel, double *D_out)
{
    const double r = 3.175;
    mg_joint *j = mg_test_load_joint(rel);
    mg_joint *out = NULL;
    mg_joint_opt_report rep;
    mg_error err;
    assert_int_equal(mg_joint_optimize(j, r, MG_OPT_FLIP, NULL, &out, &rep, &err), MG_OK);
    eval mo = baseline_eval(j, MG_METHOD_MO, r), odf = baseline_eval(j, MG_METHOD_ODF, r);
    eval us = evaluate(out, j, r);
    printf("%s: MO V %.6f, ODF V %.6f, flip V %.6f (overlap %.6f gap %.6f) D %.4f, %d passes, %zu new cuts\n", rel,
           mo.V, odf.V, us.V, us.overlap, us.gap, us.D, rep.flip_passes, rep.flip_new_cuts);
    assert_true(us.millable);
    assert_true(mo.V > 100.0); /* the case is not moot */
    assert_true(us.V <= 0.1 * mo.V);
    assert_true(us.V <= odf.V + 1e-6);
    assert_true(us.gap <= 1e-6); /* the stage never opens a gap */
    /* deterministic: the same input gives the same program text */
    mg_joint *again = NULL;
    assert_int_equal(mg_joint_optimize(j, r, MG_OPT_FLIP, NULL, &again, NULL, &err), MG_OK);
    mg_test_assert_same_program(out, again, "the flip result, run twice");
    *D_out = us.D;
    mg_joint_free(again);
    mg_joint_free(out);
    mg_joint_free(j);
}

static void test_flip_peg(void **state)
{
    (void)state;
    double D = 0.0;
    flip_case("tests/examples/square_peg.mxg", &D);
    const double r = 3.175, L = 15.0;
    assert_near(D, 2.0 * (4.0 - M_PI) * r * r * L, 1e-6 * D);
}

static void test_flip_dovetail(void **state)
{
    (void)state;
    double D = 0.0;
    flip_case("joints/ari-tsugi.mxg", &D);
    assert_true(D > 0.0);
}

/* The beam's mortise corners sit against the post's tenon edges, which no cut of the
 * post can round from its own directions: the stage adds a cut from below (the far side of
 * the mortise) to the post; without new cuts the overlap stays. */
static void test_flip_new_cut(void **state)
{
    (void)state;
    const double r = 3.175;
    mg_joint *j = mg_test_load_joint("joints/ken-tome-hozo-tsugi.mxg");
    mg_opt_options o;
    mg_opt_options_default(&o);
    o.allow_end_grain = true; /* the cut that takes the mortise corners faces the post's end (issue #14) */
    mg_error err;
    mg_joint *with = NULL, *without = NULL;
    mg_joint_opt_report rw, ro;
    assert_int_equal(mg_joint_optimize(j, r, MG_OPT_FLIP, &o, &with, &rw, &err), MG_OK);
    o.no_new_cuts = true;
    assert_int_equal(mg_joint_optimize(j, r, MG_OPT_FLIP, &o, &without, &ro, &err), MG_OK);
    eval ew = evaluate(with, j, r), eo = evaluate(without, j, r);
    printf("ken-tome: with new cuts V %.3f (%zu new), without V %.3f\n", ew.V, rw.flip_new_cuts, eo.V);
    assert_true(ew.millable);
    assert_true(eo.millable);
    assert_int_equal(ro.flip_new_cuts, 0);
    assert_true(rw.flip_new_cuts >= 1);
    size_t nw = 0, n0 = 0;
    for (size_t k = 0; k < j->nparts; k++) {
        nw += with->parts[k].ncuts;
        n0 += without->parts[k].ncuts;
    }
    assert_int_equal(nw, n0 + rw.flip_new_cuts);
    assert_true(eo.V > MG_TAU_DEFAULT);
    assert_true(ew.V < MG_TAU_DEFAULT);
    /* the new cut saves and parses back like any other */
    mg_buf b = {0};
    assert_int_equal(mg_mxg_write(with, &b, &err), MG_OK);
    mg_joint *back = NULL;
    assert_int_equal(mg_mxg_parse(b.data, b.len, "out.mxg", NULL, 0, &back, &err), MG_OK);
    eval eb = evaluate(back, j, r);
    assert_near(eb.V, ew.V, 1e-6 * (1.0 + ew.V));
    mg_joint_free(back);
    mg_buf_free(&b);
    mg_joint_free(with);
    mg_joint_free(without);
    mg_joint_free(j);
}

/* A fit allowance c: the first part in file order whose cut reaches an interface moves
 * its wall back by c. The pocket grows from the rounded 12 mm square by c: gap =
 * (P c + pi c^2) L with P the rounded square's perimeter; no overlap; still millable. */
static void test_flip_clearance(void **state)
{
    (void)state;
    const double r = 3.175, c = 0.2, a = 12.0, L = 15.0;
    mg_joint *j = mg_test_load_joint("tests/examples/square_peg.mxg");
    mg_opt_options o;
    mg_opt_options_default(&o);
    o.clearance = c;
    mg_joint *out = NULL;
    mg_error err;
    assert_int_equal(mg_joint_optimize(j, r, MG_OPT_FLIP, &o, &out, NULL, &err), MG_OK);
    eval e = evaluate(out, j, r);
    double P = 4.0 * (a - 2.0 * r) + 2.0 * M_PI * r, expect = (P * c + M_PI * c * c) * L;
    printf("clearance %.2f: gap %.4f (expected %.4f), overlap %.6f\n", c, e.gap, expect, e.overlap);
    assert_true(e.millable);
    assert_true(e.overlap <= 1e-6);
    assert_near(e.gap, expect, 0.02 * expect);
    mg_joint_free(out);
    mg_joint_free(j);
}

/* Property test: random pegs (star polygons with arcs, 5-9 vertices) in matching
 * pockets. The flip method's result is millable as written, opens no gap beyond the
 * height sampling's slivers, and never has more violation than MO. */
static void test_flip_random_pegs(void **state)
{
    (void)state;
    const double r = 3.175;
    mg_rng rng = {20261214};
    int ncase = 0, better = 0;
    for (int trial = 0; trial < 8; trial++) {
        int n = 5 + (int)(mg_rng_next(&rng) % 5);
        char pts[2048] = "";
        size_t used = 0;
        for (int i = 0; i < n; i++) {
            double a = 2.0 * M_PI * (i + mg_rng_uniform(&rng, 0.1, 0.9)) / n;
            double rad = mg_rng_uniform(&rng, 5.0, 10.0), bu = mg_rng_uniform(&rng, -0.25, 0.25);
            int k = snprintf(pts + used, sizeof pts - used, "%s[%.4f, %.4f, %.4f]", i ? ", " : "", rad * cos(a),
                             rad * sin(a), bu);
            assert_true(k > 0 && (size_t)k < sizeof pts - used);
            used += (size_t)k;
        }
        char src[4096];
        snprintf(src, sizeof src,
                 "units mm\ntool radius 3.175\njoint \"random peg\" { family other }\n"
                 "let f = polyarc([%s])\n"
                 "part block {\n  stock box(min = [-15, -15, 0], max = [15, 15, 30])\n"
                 "  cut pocket { plane origin [0, 0, 30] normal [0, 0, 1]; depth 12; profile f }\n}\n"
                 "part peg {\n  stock box(min = [-15, -15, 18], max = [15, 15, 45])\n"
                 "  cut shoulder { plane origin [0, 0, 18] normal [0, 0, -1]; depth 12; "
                 "profile difference(rect([40, 40]), mirror(f, [1, 0])) }\n}\n",
                 pts);
        mg_joint *j = NULL;
        mg_error err;
        if (mg_mxg_parse(src, strlen(src), "random.mxg", NULL, 0, &j, &err) != MG_OK) {
            char line[2048];
            mg_error_format(&err, line, sizeof line);
            printf("trial %d skipped (invalid random profile): %s\n", trial, line);
            continue;
        }
        mg_joint *out = NULL;
        assert_int_equal(mg_joint_optimize(j, r, MG_OPT_FLIP, NULL, &out, NULL, &err), MG_OK);
        eval mo = baseline_eval(j, MG_METHOD_MO, r), us = evaluate(out, j, r);
        printf("trial %d (%d vertices): MO V %.3f, flip V %.3f (overlap %.3f gap %.3f), millable %d\n", trial, n,
               mo.V, us.V, us.overlap, us.gap, (int)us.millable);
        assert_true(us.millable);
        assert_true(us.gap < 0.5);
        assert_true(us.V <= mo.V + 1e-6);
        better += us.V < 0.1 * mo.V;
        ncase++;
        mg_joint_free(out);
        mg_joint_free(j);
    }
    assert_true(ncase >= 6);
    assert_true(better >= ncase / 2); /* most of them fit: the peg can follow the pocket */
}

/* The output is made for the bit it was optimised for: its tool radius is r, whatever
 * the input said, so check/mesh/render of the output default to the right bit. */
static void test_output_radius(void **state)
{
    (void)state;
    mg_joint *j = mg_test_load_joint("tests/examples/square_peg.mxg");
    j->tool_radius = 6.0;
    mg_error err;
    const mg_opt_method inits[] = {MG_OPT_FLIP, MG_OPT_GRADIENT_MO};
    for (int k = 0; k < 2; k++) {
        mg_opt_options o;
        mg_opt_options_default(&o);
        o.iterations = 2;
        mg_joint *out = NULL;
        assert_int_equal(mg_joint_optimize(j, 3.175, inits[k], &o, &out, NULL, &err), MG_OK);
        assert_near(out->tool_radius, 3.175, 0.0);
        mg_joint_free(out);
    }
    mg_joint_free(j);
}

static void test_cli(void **state)
{
    (void)state;
    char in[1024], outp[1024], rp[1024], cmd[4096];
    mg_test_path(in, sizeof in, MG_BINARY_DIR, "opt_tenon.mxg");
    mg_test_path(outp, sizeof outp, MG_BINARY_DIR, "opt_tenon_out.mxg");
    mg_test_path(rp, sizeof rp, MG_BINARY_DIR, "opt_tenon_report.json");
    assert_int_equal(mg_write_file_atomic(in, tenon_mxg, strlen(tenon_mxg), NULL), MG_OK);
    char *log = NULL;
    snprintf(cmd, sizeof cmd, "'%s' optimize '%s' -r 3.175 -o '%s' --iterations 10 --report '%s' 2>&1", MG_CLI_PATH,
             in, outp, rp);
    int rc = mg_test_run(cmd, &log);
    printf("%s", log ? log : "");
    free(log);
    if (rc == 1 || rc == 127) {
        /* the lead registers the command in cli/main.c; before that it is unknown */
        snprintf(cmd, sizeof cmd, "'%s' help optimize 2>&1", MG_CLI_PATH);
        log = NULL;
        int rh = mg_test_run(cmd, &log);
        bool registered = log && strstr(log, "co-optimise the mill paths of every cut");
        free(log);
        if (!registered || rh != 0) {
            printf("optimize not registered in this CLI build; skipping\n");
            skip();
        }
    }
    assert_int_equal(rc, 0);
    char *text = NULL;
    size_t len = 0;
    assert_int_equal(mg_read_file(rp, &text, &len, NULL), MG_OK);
    assert_non_null(strstr(text, "\"slice_overlap_after_mm3\""));
    free(text);
    assert_int_equal(mg_read_file(outp, &text, &len, NULL), MG_OK);
    assert_non_null(strstr(text, "dilate"));
    free(text);
    /* usage errors */
    snprintf(cmd, sizeof cmd, "'%s' optimize '%s' -o '%s' --iterations -3 2>&1", MG_CLI_PATH, in, outp);
    log = NULL;
    rc = mg_test_run(cmd, &log);
    free(log);
    assert_int_equal(rc, 2);
    snprintf(cmd, sizeof cmd, "'%s' optimize '%s' -o '%s' --init xyz 2>&1", MG_CLI_PATH, in, outp);
    log = NULL;
    rc = mg_test_run(cmd, &log);
    free(log);
    assert_int_equal(rc, 2);
    snprintf(cmd, sizeof cmd, "'%s' optimize '%s' -o '%s' --init odf --iterations 2 --quiet 2>&1", MG_CLI_PATH, in,
             outp);
    log = NULL;
    rc = mg_test_run(cmd, &log);
    free(log);
    assert_int_equal(rc, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_joint_tenon),
        cmocka_unit_test(test_joint_millable),
        cmocka_unit_test(test_flip_peg),
        cmocka_unit_test(test_flip_dovetail),
        cmocka_unit_test(test_flip_new_cut),
        cmocka_unit_test(test_flip_clearance),
        cmocka_unit_test(test_flip_random_pegs),
        cmocka_unit_test(test_output_radius),
        cmocka_unit_test(test_cli),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
