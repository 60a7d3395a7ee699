/* Issue #14: fits as the optimiser's target, setups, several bits.
 *  - the bits list of the language (`tool radius R, R2`) round-trips through .mxg and
 *    the JSON interop's x-migumi block, and bad bits fail with a position;
 *  - --clearance 0.1 on the square peg: no overlap, assembles, and the gap is the
 *    clearance times the interface the cuts reach (the peg's walls: (P C + pi C^2) L,
 *    within 5 %); on ari-tsugi: no overlap beyond the assembly check's tolerance and the
 *    joint assembles; the finger joint (its file allows end grain) fits, its gap within
 *    5 % of C x the range its interface can have;
 *  - new cuts sit on the stock face the bit enters from (plane at the stock's top along
 *    its normal) and no part gains a setup facing its end grain;
 *  - a smaller bit: the optimiser gives it to cuts only when the joint does not fit
 *    without, and the output names it per cut; the relief pass spends its gap budget
 *    on the cheapest disks first (daimochi-tsugi fits with the small bit). */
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

static mg_joint *parse(const char *src, mg_status want, const char *msg_part)
{
    mg_joint *j = NULL;
    mg_error err;
    mg_error_clear(&err);
    mg_status st = mg_mxg_parse(src, strlen(src), "bits.mxg", NULL, 0, &j, &err);
    if (st != want)
        fprintf(stderr, "parse: %s\n", err.msg);
    assert_int_equal(st, want);
    if (msg_part) {
        printf("error: %s (line %d col %d)\n", err.msg, err.line, err.col);
        assert_non_null(strstr(err.msg, msg_part));
        assert_true(err.line > 0);
    }
    return j;
}

static const char *const bits_src = "units mm\ntool radius 3.175, 1.5875\n"
                                    "part a { stock box(min = [0, 0, 0], max = [10, 10, 10]) }\n";

static void test_bits_syntax(void **state)
{
    (void)state;
    mg_joint *j = parse(bits_src, MG_OK, NULL);
    assert_int_equal(j->nbits, 2);
    assert_true(j->bits[0] == 3.175 && j->bits[1] == 1.5875 && j->tool_radius == 3.175);
    /* .mxg round trip */
    mg_buf b = {0};
    mg_error err;
    assert_int_equal(mg_mxg_write(j, &b, &err), MG_OK);
    mg_joint *k = parse(b.data, MG_OK, NULL);
    char why[256] = "";
    if (!mg_joint_equal(j, k, 1e-12, why, sizeof why))
        fprintf(stderr, "mxg round trip: %s\n", why);
    assert_true(mg_joint_equal(j, k, 1e-12, why, sizeof why));
    assert_int_equal(k->nbits, 2);
    mg_buf_free(&b);
    /* JSON: the bits live in the x-migumi block */
    mg_buf jb = {0};
    assert_int_equal(mg_json_export(j, NULL, &jb, &err), MG_OK);
    assert_non_null(strstr(jb.data, "\"bits_mm\""));
    mg_joint *m = NULL;
    mg_status st = mg_json_import(jb.data, jb.len, "bits.json", NULL, &m, NULL, &err);
    if (st != MG_OK)
        fprintf(stderr, "json import: %s\n", err.msg);
    assert_int_equal(st, MG_OK);
    assert_int_equal(m->nbits, 2);
    assert_true(fabs(m->bits[1] - 1.5875) < 1e-12);
    mg_buf_free(&jb);
    mg_joint_free(m);
    mg_joint_free(k);
    mg_joint_free(j);
    /* a bad bit is one precise error */
    parse("units mm\ntool radius 3.175, -1\n", MG_ERR_INPUT, "bit radius must be positive");
    parse("units mm\ntool radius 3.175, 2, 1, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4\n", MG_ERR_INPUT, "at most");
}

typedef struct fitres {
    mg_model_eval ev;
    mg_assembly_report as;
    mg_joint_opt_report rep;
} fitres;

static mg_joint *optimise(const mg_joint *j, double r, const mg_opt_options *o, fitres *fr)
{
    mg_error err;
    mg_error_clear(&err);
    mg_joint *out = NULL;
    mg_eval *design = NULL;
    mg_coupling_opts co = mg_coupling_opts_default();
    co.voxels = 8;
    mg_status st = mg_joint_optimize(j, r, MG_OPT_FLIP, o, &out, &fr->rep, &err);
    if (!st)
        st = mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &design, &err);
    if (!st)
        st = mg_evaluate_model(out, design, r, &co, true, &fr->ev, &err);
    if (!st)
        st = mg_assembly_check(out, NULL, &fr->as, &err);
    if (st)
        fprintf(stderr, "optimise: %s\n", err.msg);
    assert_int_equal(st, MG_OK);
    mg_eval_free(design);
    return out;
}

static void test_clearance_peg(void **state)
{
    (void)state;
    const double r = 3.175, c = 0.1, a = 12.0, L = 15.0;
    mg_joint *j = mg_test_load_joint("tests/examples/square_peg.mxg");
    mg_opt_options o;
    mg_opt_options_default(&o);
    o.clearance = c;
    fitres fr;
    mg_joint *out = optimise(j, r, &o, &fr);
    /* the interface the cuts reach: the peg's lateral walls (the pocket floor and the
     * peg's end are cut floors and stock faces, which the stage does not move) */
    double P = 4.0 * (a - 2.0 * r) + 2.0 * M_PI * r, expect = (P * c + M_PI * c * c) * L;
    printf("clearance %.2f: gap %.4f (expected %.4f), overlap %.6f, assembles %d, fits %d\n", c, fr.ev.gap, expect,
           fr.ev.overlap, fr.as.ok, fr.rep.fits);
    assert_true(fr.ev.millable);
    assert_true(fr.ev.overlap <= 1e-6);
    assert_true(fr.as.ok);
    assert_true(fr.rep.fits);
    assert_true(fabs(fr.ev.gap - expect) <= 0.05 * expect);
    mg_joint_free(out);
    mg_joint_free(j);
}

static double clearance_joint(const char *rel, bool must_fit)
{
    mg_joint *j = mg_test_load_joint(rel);
    mg_opt_options o;
    mg_opt_options_default(&o);
    o.clearance = 0.1;
    fitres fr;
    mg_joint *out = optimise(j, 3.175, &o, &fr);
    printf("%s clearance 0.1: overlap %.4f gap %.4f, assembles %d, fits %d (%s)\n", rel, fr.ev.overlap, fr.ev.gap,
           fr.as.ok, fr.rep.fits, fr.rep.fit_reason);
    assert_true(fr.ev.millable);
    if (fr.rep.fits)
        assert_true(fr.as.ok && fr.ev.overlap < 0.5);
    else
        assert_true(fr.rep.fit_reason[0] != '\0');
    if (must_fit)
        assert_true(fr.rep.fits);
    assert_true(fr.ev.gap > 0.0); /* the clearance opened somewhere */
    mg_joint_free(out);
    mg_joint_free(j);
    return fr.ev.gap;
}

/* ari-tsugi (joints/ari-tsugi.mxg: a 30 mm section, a dovetail of neck 9, head 15 and
 * length 15 through the depth): the cuts reach every wall of the interface, the two
 * flanks, the head and the two shoulders (the male's cheek walls at y = 0; the female's
 * end face there is a stock face, the male's shoulder moves). Milled, the interface
 * turns through theta = pi/2 + atan(3/15) at each of its four corners on arcs of radius r,
 * which shortens it by r (2 tan(theta/2) - theta) per corner: the gap is C x that
 * perimeter x 30 mm, within 5 %. */
static void test_clearance_ari(void **state)
{
    (void)state;
    const double r = 3.175, c = 0.1, w = 30.0, dl = 15.0, nw = 9.0, hw = 15.0;
    double flank = hypot(dl, 0.5 * (hw - nw)), theta = 0.5 * M_PI + atan(0.5 * (hw - nw) / dl);
    double P = 2.0 * flank + hw + (w - nw) - 4.0 * r * (2.0 * tan(0.5 * theta) - theta);
    double expect = P * c * w, gap = clearance_joint("joints/ari-tsugi.mxg", true);
    printf("ari-tsugi clearance %.2f: gap %.4f, expected %.4f (interface perimeter %.4f mm)\n", c, gap, expect, P);
    assert_true(fabs(gap - expect) <= 0.05 * expect);
}

/* The finger joint (joints/finger-joint.mxg: boards 15 mm thick, fingers 15 wide, a pin
 * 7 x 7 x 70) with --clearance 0.1 fits (no overlap, assembles). Its interface is the
 * design's contact faces: 6 band faces of 15 x 15 less the pin's 7 x 7, the slot ends
 * (450 + 600 mm^2) and the pin's four walls (4 x 7 x 70): 4 066 mm^2. Each of its 12
 * slot-end fillet lines (15 mm) and 4 pin edges (70 mm) that stays round shortens it by
 * (2 - pi/2) r; which of them the end-grain cuts square off is the optimiser's choice,
 * so the gap must lie within 5 % of C x [the interface with all of them round, with
 * none]: [3 439, 4 066] mm^2. */
static void test_clearance_finger(void **state)
{
    (void)state;
    const double r = 3.175, c = 0.1, faces = 6 * (15.0 * 15.0 - 49.0) + 450.0 + 600.0 + 4 * 7.0 * 70.0;
    const double lo = faces - (2.0 - M_PI / 2.0) * r * (12 * 15.0 + 4 * 70.0);
    double gap = clearance_joint("joints/finger-joint.mxg", true);
    printf("finger-joint clearance %.2f: gap %.4f, expected %.4f .. %.4f\n", c, gap, c * lo, c * faces);
    assert_true(gap >= 0.95 * c * lo && gap <= 1.05 * c * faces);
}

/* every cut the optimiser added sits on its stock's face along its normal, no part gains
 * a setup that faces its end grain, and ari-tsugi keeps one setup per part */
static void test_setups_ari(void **state)
{
    (void)state;
    mg_joint *j = mg_test_load_joint("joints/ari-tsugi.mxg");
    fitres fr;
    mg_joint *out = optimise(j, 3.175, NULL, &fr);
    for (size_t k = 0; k < out->nparts; k++) {
        const mg_part *p = &out->parts[k];
        printf("%s: setups %zu -> %zu, cuts %zu -> %zu\n", p->name, mg_part_setups(&j->parts[k]), mg_part_setups(p),
               j->parts[k].ncuts, p->ncuts);
        assert_int_equal(mg_part_setups(p), mg_part_setups(&j->parts[k]));
        for (size_t c = j->parts[k].ncuts; c < p->ncuts; c++) {
            double top, bot;
            mg_stock_extent(&p->stock, &p->cuts[c].frame, &top, &bot);
            printf("  new cut %s: stock top %.3g above its plane\n", p->cuts[c].name, top);
            assert_true(fabs(top) < 1e-9);
            assert_false(mg_stock_end_grain(&p->stock, p->cuts[c].frame.n));
        }
    }
    assert_true(fr.rep.fits);
    mg_joint_free(out);
    mg_joint_free(j);
}

/* end grain: a 90 x 15 x 70 board has its grain along x */
static void test_end_grain(void **state)
{
    (void)state;
    mg_stock s = {.kind = MG_STOCK_BOX, .min = {0, 0, 0}, .max = {90, 15, 70}};
    assert_true(mg_stock_end_grain(&s, (mg_vec3){-1, 0, 0}));
    assert_true(mg_stock_end_grain(&s, (mg_vec3){2, 0, 0.5}));
    assert_false(mg_stock_end_grain(&s, (mg_vec3){0, -1, 0}));
    assert_false(mg_stock_end_grain(&s, (mg_vec3){0, 0, 1}));
    assert_false(mg_stock_end_grain(&s, (mg_vec3){1, 0, 1})); /* 45 degrees */
    mg_stock cube = {.kind = MG_STOCK_BOX, .min = {0, 0, 0}, .max = {30, 30, 30}};
    assert_false(mg_stock_end_grain(&cube, (mg_vec3){1, 0, 0}));
}

/* The small-bit fits (uwaba-tome-toshi-hozo-tsugi, ken-tome-hozo-tsugi, daimochi-tsugi)
 * are asserted in test_optimize_dataset, which runs those joints with 1.5875 anyway. */

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bits_syntax),   cmocka_unit_test(test_end_grain),
        cmocka_unit_test(test_clearance_peg), cmocka_unit_test(test_clearance_ari),
        cmocka_unit_test(test_clearance_finger), cmocka_unit_test(test_setups_ari),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
