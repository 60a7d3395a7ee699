/* Millability, coupling metrics and baselines (issue #5): the square peg in a square
 * pocket, sections, an ODF notch, and slice-wise vs voxel agreement on the joints/ files. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "testutil.h"
#include "migumi/analysis.h"
#include "migumi/mxg.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const double R = 3.175; /* the paper's bit radius */
static const double L = 20;    /* pocket depth */

/* Block S^3 with a 10 x 10 pocket of depth L from the top; a 10 x 10 x L peg in it.
 * S = 30: the paper's stock; S = 25.6: the same with every wall on a voxel boundary
 * (cell 0.05 mm), so that the voxel numbers are free of grid-phase bias. */
static char *peg_text(double S)
{
    char *t = malloc(2048);
    snprintf(t, 2048,
             "units mm\n"
             "tool radius 3.175\n"
             "part block {\n"
             "  stock box(min = [0, 0, 0], max = [%.17g, %.17g, %.17g])\n"
             "  cut pocket {\n"
             "    plane origin [%.17g, %.17g, %.17g] normal [0, 0, 1]\n"
             "    depth 20\n"
             "    profile rect([10, 10])\n"
             "  }\n"
             "}\n"
             "part peg {\n"
             "  stock box(min = [%.17g, %.17g, %.17g], max = [%.17g, %.17g, %.17g])\n"
             "}\n",
             S, S, S, S / 2, S / 2, S, S / 2 - 5, S / 2 - 5, S - 20, S / 2 + 5, S / 2 + 5, S);
    return t;
}

/* A lap: part a loses x < 15, y < 20, z > 15 (a convex corner of its cut at (15, 20));
 * part b fills it, its x = 15 face made by a cut from +x. ODF flips a's corner residual
 * into b as a +z cut whose tip, pinned between b's x > 15 material and the arc, is a
 * cusp the bit cannot reach. */
static const char *LAP =
    "units mm\n"
    "tool radius 3.175\n"
    "part a {\n"
    "  stock box(min = [0, 0, 0], max = [30, 30, 30])\n"
    "  cut lap {\n"
    "    plane origin [0, 0, 30] normal [0, 0, 1]\n"
    "    depth 15\n"
    "    profile rect(min = [-20, -5], max = [5, 15])\n"
    "  }\n"
    "}\n"
    "part b {\n"
    "  stock box(min = [0, 0, 15], max = [30, 20, 30])\n"
    "  cut side {\n"
    "    plane origin [15, 0, 0] normal [1, 0, 0]\n"
    "    depth 0\n"
    "    profile rect(min = [-10, -10], max = [40, 40])\n"
    "  }\n"
    "}\n";

static mg_joint *parse(const char *text);

static mg_joint *parse_peg(double S)
{
    char *t = peg_text(S);
    mg_joint *j = parse(t);
    free(t);
    return j;
}

static mg_joint *parse(const char *text)
{
    mg_joint *j = NULL;
    mg_error err;
    memset(&err, 0, sizeof err);
    mg_status st = mg_mxg_parse(text, strlen(text), "test.mxg", NULL, 0, &j, &err);
    if (st)
        fprintf(stderr, "parse: %s\n", err.msg);
    assert_int_equal(st, MG_OK);
    return j;
}

typedef struct result {
    mg_coupling c;
    mg_mill_report m;
} result;

/* Evaluate joint j (exact when `exact`) at radius r against its own design j0. */
static void analyse(const mg_joint *j, const mg_joint *j0, double r, bool exact, result *res)
{
    mg_error err;
    memset(&err, 0, sizeof err);
    mg_eval *a = NULL, *d = NULL;
    mg_status st = mg_eval_new(j, r, exact ? MG_CUTS_AS_WRITTEN : MG_CUTS_OPENED, 0, &a, &err);
    if (st)
        fprintf(stderr, "build: %s\n", err.msg);
    assert_int_equal(st, MG_OK);
    assert_int_equal(mg_eval_new(j0, 0, MG_CUTS_DESIGN, 0, &d, &err), MG_OK);
    mg_coupling_opts o = mg_coupling_opts_default();
    st = mg_coupling_compute(a, d, &o, &res->c, &err);
    if (st)
        fprintf(stderr, "coupling: %s\n", err.msg);
    assert_int_equal(st, MG_OK);
    st = mg_millability(a, r, 0, &res->m, &err);
    if (st)
        fprintf(stderr, "millability: %s\n", err.msg);
    assert_int_equal(st, MG_OK);
    mg_eval_free(a);
    mg_eval_free(d);
}

static void result_free(result *r)
{
    mg_coupling_free(&r->c);
    mg_mill_report_free(&r->m);
}

static void print_result(const char *what, const result *r)
{
    fprintf(stderr, "%-10s overlap %.6f gap %.6f V %.6f D %.6f | voxel ov %.4f gap %.4f D %.4f | slices %zu millable %d",
            what, r->c.overlap, r->c.gap, r->c.violation, r->c.deviation, r->c.voxel_overlap,
            r->c.voxel_gap, r->c.voxel_deviation, r->c.slices, r->m.millable);
    for (size_t k = 0; k < r->m.ncuts; k++)
        fprintf(stderr, " [%zu.%zu dev %.4f]", r->m.cuts[k].part, r->m.cuts[k].cut, r->m.cuts[k].max_deviation);
    fprintf(stderr, "\n");
}

static void test_peg_design_r0(void **state)
{
    (void)state;
    mg_joint *j = parse_peg(30);
    result r;
    analyse(j, j, 0, false, &r);
    print_result("design r0", &r);
    assert_near(r.c.violation, 0, 1e-9);
    assert_near(r.c.deviation, 0, 1e-9);
    assert_near(r.c.voxel_violation, 0, 1e-9);
    assert_near(r.c.voxel_deviation, 0, 1e-9);
    assert_true(r.c.coupled);
    assert_true(r.m.millable);
    assert_int_equal(r.c.npairs, 1);
    assert_true(r.c.pairs[0].mating);
    result_free(&r);
    mg_joint_free(j);
}

static void test_peg_mo(void **state)
{
    (void)state;
    mg_joint *j = parse_peg(30), *mo = NULL;
    mg_error err;
    assert_int_equal(mg_baseline(j, MG_METHOD_MO, R, &mo, &err), MG_OK);
    assert_int_equal(mo->parts[0].cuts[0].profile->kind, MG_CSG_OPEN);
    double expect = (4 - MG_PI) * R * R * L;
    result r;
    analyse(mo, j, R, true, &r);
    print_result("mo", &r);
    assert_near(r.c.overlap, expect, 1e-6 * expect);
    assert_near(r.c.pairs[0].overlap, expect, 1e-6 * expect);
    assert_near(r.c.gap, 0, 1e-6 * expect);
    /* off-grid walls (10 and 20 on a 30/256 grid): with the default 2^3 stratified
     * samples per voxel the count is within 2 % (measured -0.38 %) */
    assert_int_equal(r.c.voxel_samples, MG_VOXEL_SAMPLES_DEFAULT);
    assert_near(r.c.voxel_overlap, expect, 0.02 * expect);
    /* D: the block gains the four corner fillets */
    assert_near(r.c.deviation, expect, 1e-6 * expect);
    assert_true(r.m.millable);
    assert_false(r.c.coupled); /* 173 mm^3 > 135 */
    result_free(&r);
    /* the design evaluated at r (MXG_r semantics) is the same thing */
    analyse(j, j, R, false, &r);
    print_result("design r", &r);
    assert_near(r.c.overlap, expect, 1e-6 * expect);
    assert_true(r.m.millable);
    result_free(&r);
    mg_joint_free(mo);
    mg_joint_free(j);
}

static void test_peg_odf(void **state)
{
    (void)state;
    mg_joint *j = parse_peg(30), *odf = NULL;
    mg_error err;
    assert_int_equal(mg_baseline(j, MG_METHOD_ODF, R, &odf, &err), MG_OK);
    assert_int_equal(odf->parts[1].ncuts, 1); /* the peg received the flipped residual */
    double ref = (4 - MG_PI) * R * R * L;
    result r;
    analyse(odf, j, R, true, &r);
    print_result("odf", &r);
    assert_near(r.c.overlap, 0, 1e-6 * ref);
    assert_near(r.c.gap, 0, 1e-6 * ref);
    assert_near(r.c.deviation, 2 * ref, 1e-6 * ref);
    assert_true(r.m.millable);
    assert_true(r.c.coupled);
    result_free(&r);
    mg_joint_free(odf);
    mg_joint_free(j);
}

static void test_peg_bones(void **state)
{
    (void)state;
    mg_joint *j = parse_peg(30), *db = NULL, *tb = NULL;
    mg_error err;
    assert_int_equal(mg_baseline(j, MG_METHOD_DOGBONE, R, &db, &err), MG_OK);
    assert_int_equal(mg_baseline(j, MG_METHOD_TBONE, R, &tb, &err), MG_OK);
    /* dogbone: centre r from the corner on the bisector; the disk leaves the pocket
     * through two circular segments at distance r / sqrt 2 from its centre */
    double seg = R * R * (MG_PI / 4 - 0.5);
    double expect = 4 * 2 * seg * L;
    result r;
    analyse(db, j, R, true, &r);
    print_result("dogbone", &r);
    assert_near(r.c.overlap, 0, 1e-9);
    assert_near(r.c.gap, expect, 1e-6 * expect);
    assert_near(r.c.voxel_gap, expect, 0.02 * expect);
    assert_true(r.m.millable);
    result_free(&r);
    /* T-bone: the disk centred on an edge, half of it outside the pocket */
    double texpect = 4 * (MG_PI * R * R / 2) * L;
    analyse(tb, j, R, true, &r);
    print_result("tbone", &r);
    assert_near(r.c.overlap, 0, 1e-9);
    assert_near(r.c.gap, texpect, 1e-6 * texpect);
    assert_true(r.m.millable);
    result_free(&r);
    mg_joint_free(db);
    mg_joint_free(tb);
    mg_joint_free(j);
}

/* Peg of side a in a pocket centred at (cx, cy) of a 30 mm block, depth L. */
static mg_joint *parse_peg_at(double a, double cx, double cy)
{
    char t[2048];
    snprintf(t, sizeof t,
             "units mm\n"
             "tool radius 3.175\n"
             "part block {\n"
             "  stock box(min = [0, 0, 0], max = [30, 30, 30])\n"
             "  cut pocket {\n"
             "    plane origin [%.17g, %.17g, 30] normal [0, 0, 1]\n"
             "    depth 20\n"
             "    profile rect([%.17g, %.17g])\n"
             "  }\n"
             "}\n"
             "part peg {\n"
             "  stock box(min = [%.17g, %.17g, 10], max = [%.17g, %.17g, 30])\n"
             "}\n",
             cx, cy, a, a, cx - a / 2, cy - a / 2, cx + a / 2, cy + a / 2);
    return parse(t);
}

/* Voxel MO overlap of a peg, k^3 samples per voxel (voxel metrics only). */
static double peg_voxel_overlap(double a, double cx, double cy, int k, double *cell)
{
    mg_joint *j = parse_peg_at(a, cx, cy), *mo = NULL;
    mg_error err;
    memset(&err, 0, sizeof err);
    assert_int_equal(mg_baseline(j, MG_METHOD_MO, R, &mo, &err), MG_OK);
    mg_eval *m = NULL, *d = NULL;
    assert_int_equal(mg_eval_new(mo, R, MG_CUTS_AS_WRITTEN, 0, &m, &err), MG_OK);
    assert_int_equal(mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &d, &err), MG_OK);
    mg_coupling_opts o = mg_coupling_opts_default();
    o.skip_exact = true;
    o.voxel_samples = k;
    mg_coupling c;
    assert_int_equal(mg_coupling_compute(m, d, &o, &c, &err), MG_OK);
    assert_int_equal(c.voxel_samples, k > 0 ? k : MG_VOXEL_SAMPLES_DEFAULT);
    assert_int_equal(c.npairs, 1);
    assert_true(c.pairs[0].mating);
    double v = c.voxel_overlap;
    if (cell)
        *cell = c.voxel_cell;
    mg_coupling_free(&c);
    mg_eval_free(m);
    mg_eval_free(d);
    mg_joint_free(mo);
    mg_joint_free(j);
    return v;
}

/* Issue #5: the voxel MO overlap of natural (off-grid) pegs, side 10..20 mm, centred and
 * off-centre, is within 2 % of (4 - pi) r^2 L with the default sampling; the strict
 * cell-centre protocol (voxel_samples = 1) stays reachable and keeps its grid-phase bias
 * (-5.19 % on the centred 10 mm peg). */
static void test_peg_voxels_natural(void **state)
{
    (void)state;
    const double expect = (4 - MG_PI) * R * R * L;
    static const double sides[] = {10, 12.3, 15.7, 20};
    static const double centres[][2] = {{15, 15}, {13.37, 16.11}, {11.9, 12.45}};
    double worst = 0;
    for (size_t i = 0; i < sizeof sides / sizeof *sides; i++)
        for (size_t c = 0; c < sizeof centres / sizeof *centres; c++) {
            if ((i + c) % 2) /* half of the combinations keeps the sanitizer run short */
                continue;
            double cell = 0;
            double v = peg_voxel_overlap(sides[i], centres[c][0], centres[c][1], 0, &cell);
            double rel = v / expect - 1;
            fprintf(stderr, "peg a %-5g at (%g, %g): voxel overlap %.4f (%+.3f %%), cell %.6f\n", sides[i],
                    centres[c][0], centres[c][1], v, 100 * rel, cell);
            assert_true(fabs(rel) <= 0.02);
            worst = fmax(worst, fabs(rel));
        }
    fprintf(stderr, "worst %.3f %%\n", 100 * worst);
    /* the cell-centre protocol: 30 / 512 mm cells (10 mm / 256, coarsened), integer count */
    double cell = 0;
    double v1 = peg_voxel_overlap(10, 15, 15, 1, &cell);
    assert_near(cell, 30.0 / 512, 1e-12);
    fprintf(stderr, "cell-centre protocol: %.4f (%+.3f %%)\n", v1, 100 * (v1 / expect - 1));
    assert_near(v1 / (cell * cell * cell), round(v1 / (cell * cell * cell)), 1e-6);
    assert_true(v1 < 0.96 * expect && v1 > 0.93 * expect); /* -5.19 %: the phase bias */
}

/* The same on a grid-aligned stock: voxels within 2 % of the analytic values. */
static void test_peg_voxels_aligned(void **state)
{
    (void)state;
    mg_joint *j = parse_peg(25.6), *mo = NULL, *db = NULL;
    mg_error err;
    assert_int_equal(mg_baseline(j, MG_METHOD_MO, R, &mo, &err), MG_OK);
    assert_int_equal(mg_baseline(j, MG_METHOD_DOGBONE, R, &db, &err), MG_OK);
    result r;
    analyse(mo, j, R, true, &r);
    print_result("mo 25.6", &r);
    double expect = (4 - MG_PI) * R * R * L;
    assert_near(r.c.voxel_cell, 0.05, 1e-12); /* 10 mm peg / 256, coarsened to 512 lines across */
    assert_near(r.c.overlap, expect, 1e-6 * expect);
    assert_near(r.c.voxel_overlap, expect, 0.02 * expect);
    result_free(&r);
    analyse(db, j, R, true, &r);
    print_result("dogbone 25.6", &r);
    double gexp = 8 * R * R * (MG_PI / 4 - 0.5) * L;
    assert_near(r.c.gap, gexp, 1e-6 * gexp);
    assert_near(r.c.voxel_gap, gexp, 0.02 * gexp);
    result_free(&r);
    mg_joint_free(mo);
    mg_joint_free(db);
    mg_joint_free(j);
}

/* ODF's extra cut covers the original cut's range only: a 12 mm peg in a 15 mm deep pocket
 * of a 30 mm block, standing 20 mm out of the block. The block's corner residuals are
 * material of the block for 15 <= z <= 30; a cut from +z (the pocket's side, unbounded
 * above) would also take the peg's corners for 30 < z <= 50 (counted up to the top of
 * Omega, 2 r + one cell above the block: a gap of 55.46 mm^3 before this was fixed), so
 * the peg's extra cut is milled from below: frame at the block top
 * with normal -z and depth 0, removing z <= 30, where the peg ends at z = 15. */
static const char *PEG_OUT =
    "units mm\n"
    "tool radius 3.175\n"
    "part block {\n"
    "  stock box(min = [-15, -15, 0], max = [15, 15, 30])\n"
    "  cut pocket { plane origin [0, 0, 30] normal [0, 0, 1]; depth 15; profile rect(size = [12, 12]) }\n"
    "}\n"
    "part peg {\n"
    "  stock box(min = [-6, -6, 15], max = [6, 6, 50])\n"
    "}\n";

static void test_odf_range(void **state)
{
    (void)state;
    mg_joint *j = parse(PEG_OUT), *odf = NULL;
    mg_error err;
    memset(&err, 0, sizeof err);
    assert_int_equal(mg_baseline(j, MG_METHOD_ODF, R, &odf, &err), MG_OK);
    assert_int_equal(odf->parts[1].ncuts, 1);
    const mg_cut *x = &odf->parts[1].cuts[0];
    assert_near(x->frame.n.z, -1, 1e-12);
    assert_near(x->frame.origin.z, 30, 1e-12);
    assert_near(x->depth, 0, 1e-12);
    result r;
    analyse(odf, j, R, true, &r);
    print_result("odf range", &r);
    double ref = (4 - MG_PI) * R * R * 15; /* the block's residual corners */
    assert_near(r.c.overlap, 0, 1e-6 * ref);
    assert_near(r.c.gap, 0, 1e-6 * ref);
    assert_near(r.c.deviation, 2 * ref, 1e-6 * ref); /* block gains, peg loses the corners */
    assert_true(r.m.millable);
    assert_true(r.c.coupled);
    result_free(&r);
    /* the peg's flipped profile lies on the block's corners (the frame's mirror undone) */
    mg_eval *a = NULL;
    assert_int_equal(mg_eval_new(odf, R, MG_CUTS_AS_WRITTEN, 0, &a, &err), MG_OK);
    assert_false(mg_eval_part_contains(&a->parts[1], (mg_vec3){5.9, 5.9, 20}));
    assert_false(mg_eval_part_contains(&a->parts[1], (mg_vec3){-5.9, 5.9, 20}));
    assert_true(mg_eval_part_contains(&a->parts[1], (mg_vec3){5.9, 5.9, 40}));
    assert_true(mg_eval_part_contains(&a->parts[1], (mg_vec3){0, 5.9, 20}));
    mg_eval_free(a);
    mg_joint_free(odf);
    mg_joint_free(j);
}

/* ODF's extra cut starts where a's residual material starts: a through hole in block a
 * whose lower half (z < 15) is emptied around it by a cut from below; the hole's corner
 * residuals are material of a for 15 <= z <= 30 only, so the peg b loses its corners
 * there (floor raised to the other cut's floor: frame at z = 15, depth 0) and keeps them
 * below, where no part has them otherwise (before: a gap of 55.46 mm^3 inside Omega). */
static const char *THRU_UNDER =
    "units mm\n"
    "tool radius 3.175\n"
    "part a {\n"
    "  stock box(min = [-15, -15, 0], max = [15, 15, 30])\n"
    "  cut hole { plane origin [0, 0, 30] normal [0, 0, 1]; depth 31; profile rect(size = [10, 10]) }\n"
    "  cut under { plane origin [0, 0, 0] normal [0, 0, -1]; depth 15; profile rect(size = [20, 20]) }\n"
    "}\n"
    "part b {\n"
    "  stock box(min = [-5, -5, 0], max = [5, 5, 30])\n"
    "}\n";

static void test_odf_floor(void **state)
{
    (void)state;
    mg_joint *j = parse(THRU_UNDER), *odf = NULL;
    mg_error err;
    memset(&err, 0, sizeof err);
    assert_int_equal(mg_baseline(j, MG_METHOD_ODF, R, &odf, &err), MG_OK);
    assert_int_equal(odf->parts[1].ncuts, 1);
    const mg_cut *x = &odf->parts[1].cuts[0];
    assert_near(x->frame.n.z, 1, 1e-12);
    assert_near(x->frame.origin.z, 15, 1e-9);
    assert_near(x->depth, 0, 1e-12);
    result r;
    analyse(odf, j, R, true, &r);
    print_result("odf floor", &r);
    double ref = (4 - MG_PI) * R * R * 15;
    assert_near(r.c.overlap, 0, 1e-6 * ref);
    assert_near(r.c.gap, 0, 1e-6 * ref);
    /* a gains the hole's corners (15 <= z <= 30) and the under cut's corners (z <= 15),
     * b loses its corners for 15 <= z <= 30 */
    assert_near(r.c.deviation, 3 * ref, 1e-6 * ref);
    assert_true(r.m.millable);
    result_free(&r);
    mg_joint_free(odf);
    mg_joint_free(j);
}

static void test_odf_notch(void **state)
{
    (void)state;
    mg_joint *j = parse(LAP), *odf = NULL;
    mg_error err;
    assert_int_equal(mg_baseline(j, MG_METHOD_ODF, R, &odf, &err), MG_OK);
    assert_int_equal(odf->parts[1].ncuts, 2);
    result r;
    analyse(odf, j, R, true, &r);
    print_result("odf notch", &r);
    assert_false(r.m.millable);
    bool found = false;
    for (size_t k = 0; k < r.m.ncuts; k++) {
        const mg_cut_mill *c = &r.m.cuts[k];
        if (c->part == 1 && c->cut == 1) {
            found = true;
            assert_false(c->millable);
            assert_true(c->max_deviation > 0.1);
            fprintf(stderr, "notch at (%.3f, %.3f, %.3f), deviation %.4f\n", c->where.x, c->where.y,
                    c->where.z, c->max_deviation);
            assert_true(fabs(c->where.x - 15) < R);
            assert_true(c->where.y > 20 - R - 0.01 && c->where.y < 20 + 0.01);
            assert_true(c->where.z >= 15 && c->where.z <= 30);
        } else {
            assert_true(c->millable);
        }
    }
    assert_true(found);
    assert_near(r.c.overlap, 0, 1e-6);
    result_free(&r);
    /* MO of the same joint is millable and overlaps by (1 - pi/4) r^2 per unit depth */
    mg_joint *mo = NULL;
    assert_int_equal(mg_baseline(j, MG_METHOD_MO, R, &mo, &err), MG_OK);
    analyse(mo, j, R, true, &r);
    print_result("lap mo", &r);
    double ex = (1 - MG_PI / 4) * R * R * 15;
    assert_near(r.c.overlap, ex, 1e-6 * ex);
    assert_true(r.m.millable);
    result_free(&r);
    mg_joint_free(mo);
    mg_joint_free(odf);
    mg_joint_free(j);
}

/* The exact section of part `part` of j at radius r in the given mode (assembled state). */
static mg_status part_section(const mg_joint *j, size_t part, double r, mg_cut_mode mode, const mg_frame *f,
                              mg_shape *s)
{
    mg_eval *e = NULL;
    mg_error err;
    mg_status st = mg_eval_new(j, r, mode, 0, &e, &err);
    if (st == MG_OK)
        st = mg_eval_part_section(&e->parts[part], f, 0, s, &err);
    if (st)
        fprintf(stderr, "section: %s\n", err.msg);
    mg_eval_free(e);
    return st;
}

static void test_sections(void **state)
{
    (void)state;
    mg_joint *j = parse_peg(30);
    mg_error err;
    mg_shape s;
    mg_frame f;
    /* horizontal: through the pocket and below it */
    assert_int_equal(mg_frame_from_normal((mg_vec3){0, 0, 20}, (mg_vec3){0, 0, 1}, &f, &err), MG_OK);
    assert_int_equal(part_section(j, 0, 0, MG_CUTS_DESIGN, &f, &s), MG_OK);
    assert_near(mg_shape_area(&s), 800, 1e-9);
    mg_shape_free(&s);
    assert_int_equal(part_section(j, 0, R, MG_CUTS_OPENED, &f, &s), MG_OK);
    assert_near(mg_shape_area(&s), 800 + (4 - MG_PI) * R * R, 1e-9);
    mg_shape_free(&s);
    f.origin.z = 5;
    assert_int_equal(part_section(j, 0, 0, MG_CUTS_DESIGN, &f, &s), MG_OK);
    assert_near(mg_shape_area(&s), 900, 1e-9);
    mg_shape_free(&s);
    /* vertical through the pocket centre: the pocket's normal lies in the plane */
    assert_int_equal(mg_frame_from_normal((mg_vec3){15, 0, 0}, (mg_vec3){1, 0, 0}, &f, &err), MG_OK);
    assert_int_equal(part_section(j, 0, 0, MG_CUTS_DESIGN, &f, &s), MG_OK);
    assert_near(mg_shape_area(&s), 900 - 200, 1e-9);
    mg_shape_free(&s);
    /* at r the pocket is still 10 wide at x = 15 */
    assert_int_equal(part_section(j, 0, R, MG_CUTS_OPENED, &f, &s), MG_OK);
    assert_near(mg_shape_area(&s), 700, 1e-9);
    mg_shape_free(&s);
    /* oblique plane through the block's centre, normal (1, 0, 1): a 30 x 30 sqrt 2
     * rectangle minus the pocket's section (a 10 x (10 sqrt 2) strip, cut at the floor) */
    assert_int_equal(mg_frame_from_normal((mg_vec3){15, 15, 15}, (mg_vec3){1, 0, 1}, &f, &err), MG_OK);
    assert_int_equal(part_section(j, 0, 0, MG_CUTS_DESIGN, &f, &s), MG_OK);
    /* the plane x + z = 30 meets the pocket (10 <= x <= 20, z >= 10) over x in [10, 20]
     * (z = 30 - x in [10, 20]): a 10 (y) by 10 sqrt 2 parallelogram */
    assert_near(mg_shape_area(&s), 900 * sqrt(2) - 100 * sqrt(2), 1e-6);
    mg_shape_free(&s);
    /* the peg in the second state-less placement */
    assert_int_equal(mg_frame_from_normal((mg_vec3){0, 0, 25}, (mg_vec3){0, 0, 1}, &f, &err), MG_OK);
    assert_int_equal(part_section(j, 1, R, MG_CUTS_OPENED, &f, &s), MG_OK);
    assert_near(mg_shape_area(&s), 100, 1e-9);
    mg_shape_free(&s);
    mg_joint_free(j);
}

static void test_line_intervals(void **state)
{
    (void)state;
    mg_joint *j = parse_peg(30);
    mg_eval *a;
    mg_error err;
    assert_int_equal(mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &a, &err), MG_OK);
    mg_ivals iv = {0};
    /* vertical line through the pocket: block from 0 to 10 only */
    assert_int_equal(mg_eval_part_line(&a->parts[0], (mg_vec3){15, 15, 0}, (mg_vec3){0, 0, 1}, -100, 100, &iv, &err), MG_OK);
    assert_int_equal(iv.n, 1);
    assert_near(iv.t[0], 0, 1e-12);
    assert_near(iv.t[1], 10, 1e-12);
    /* horizontal line at z = 20: block [0, 10] and [20, 30] */
    assert_int_equal(mg_eval_part_line(&a->parts[0], (mg_vec3){0, 15, 20}, (mg_vec3){1, 0, 0}, -100, 100, &iv, &err), MG_OK);
    assert_int_equal(iv.n, 2);
    assert_near(iv.t[1], 10, 1e-12);
    assert_near(iv.t[2], 20, 1e-12);
    assert_true(mg_eval_part_contains(&a->parts[1], (mg_vec3){15, 15, 20}));
    assert_false(mg_eval_part_contains(&a->parts[0], (mg_vec3){15, 15, 20}));
    mg_ivals_free(&iv);
    mg_eval_free(a);
    mg_joint_free(j);
}

static void test_clone_and_methods(void **state)
{
    (void)state;
    mg_joint *j = parse(LAP);
    mg_joint *c = mg_joint_clone(j);
    assert_non_null(c);
    char why[256];
    assert_true(mg_joint_equal(j, c, 0, why, sizeof why));
    mg_joint_free(c);
    mg_method m;
    assert_true(mg_method_parse("odf", &m));
    assert_int_equal(m, MG_METHOD_ODF);
    assert_string_equal(mg_method_name(MG_METHOD_TBONE), "tbone");
    assert_false(mg_method_parse("bogus", &m));
    mg_joint_free(j);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_clone_and_methods),
        cmocka_unit_test(test_line_intervals),
        cmocka_unit_test(test_sections),
        cmocka_unit_test(test_peg_design_r0),
        cmocka_unit_test(test_peg_mo),
        cmocka_unit_test(test_peg_odf),
        cmocka_unit_test(test_peg_bones),
        cmocka_unit_test(test_peg_voxels_aligned),
        cmocka_unit_test(test_peg_voxels_natural),
        cmocka_unit_test(test_odf_notch),
        cmocka_unit_test(test_odf_range),
        cmocka_unit_test(test_odf_floor),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
