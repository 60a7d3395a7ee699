/* Issue #6 acceptance on the whole dataset: the optimiser's result (default method) is
 * millable as written on every joint of joints/, opens no gap beyond the height
 * sampling's slivers, and is coupled (V < tau) on at least as many joints as ODF.
 * Issue #14: the assembly check runs on every optimised joint (independently of the
 * optimiser's own verdict, which must agree with it), the joints that fit (assemble and
 * V < tau) are counted, and no part gains a cut facing its end grain (the default
 * forbids it; the finger joint's file allows it, `allow end_grain`) or more than one
 * new setup per new cut kept; the joints that do not fit
 * run again with a second bit (1.5875) allowed, and the fits with two bits are counted.
 * Joints run in parallel (OpenMP); the checks run afterwards on the main thread. */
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

typedef struct result {
    int ok;              /* 1: evaluated; 0: error (msg) */
    char msg[512];
    bool millable, coupled, odf_coupled;
    double V, gap, odf_V;
    bool assembles, fits, rep_fits, relief;
    double asm_overlap;
    int end_grain_gained;   /* setups facing end grain in the output beyond the design's */
    double plane_offset;    /* new cuts: plane to stock face (mm) */
    size_t setups_before, setups_after;
    size_t bit_changes, on_small; /* the report's bit changes; cuts on a bit below r */
} result;

/* setups (distinct cut directions of a part) facing their stock's end grain, on the
 * parts whose file does not allow it (`allow end_grain`: the finger joint's) */
static int end_grain_setups(const mg_joint *j)
{
    int n = 0;
    for (size_t k = 0; k < j->nparts; k++) {
        const mg_part *p = &j->parts[k];
        if (p->allow_end_grain)
            continue;
        for (size_t c = 0; c < p->ncuts; c++) {
            bool seen = false;
            for (size_t q = 0; q < c && !seen; q++) {
                mg_vec3 a = p->cuts[q].frame.n, b = p->cuts[c].frame.n;
                seen = a.x * b.x + a.y * b.y + a.z * b.z > 1.0 - 1e-6;
            }
            n += !seen && mg_stock_end_grain(&p->stock, p->cuts[c].frame.n);
        }
    }
    return n;
}

/* largest |distance| between a new cut's plane and its stock's face along the normal
 * (the stock's top in the cut frame): new cuts sit on the face the bit enters from */
static double new_plane_offset(const mg_joint *j, const mg_joint *out)
{
    double worst = 0.0;
    for (size_t k = 0; k < out->nparts && k < j->nparts; k++)
        for (size_t c = j->parts[k].ncuts; c < out->parts[k].ncuts; c++) {
            double top, bot;
            mg_stock_extent(&out->parts[k].stock, &out->parts[k].cuts[c].frame, &top, &bot);
            if (fabs(top) > worst)
                worst = fabs(top);
        }
    return worst;
}

static size_t setups(const mg_joint *j)
{
    size_t n = 0;
    for (size_t k = 0; k < j->nparts; k++)
        n += mg_part_setups(&j->parts[k]);
    return n;
}

/* with_odf: also the ODF baseline's V (the one-bit sweep compares against it) */
static void run_joint(const char *path, double r, const mg_opt_options *o, bool with_odf, result *res)
{
    mg_error err;
    mg_error_clear(&err);
    mg_joint *j = NULL, *out = NULL, *odf = NULL;
    mg_eval *design = NULL;
    mg_coupling_opts co = mg_coupling_opts_default(); co.voxels = 16; /* the voxel figures are not used here */
    mg_model_eval us = {0}, them = {0};
    mg_joint_opt_report rep = {0};
    mg_assembly_report as = {0};
    res->ok = mg_mxg_load(path, NULL, 0, &j, &err) == MG_OK && mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &design, &err) == MG_OK &&
              mg_joint_optimize(j, r, MG_OPT_FLIP, o, &out, &rep, &err) == MG_OK &&
              mg_assembly_check(out, NULL, &as, &err) == MG_OK &&
              mg_evaluate_model(out, design, r, &co, true, &us, &err) == MG_OK &&
              (!with_odf || (mg_baseline(j, MG_METHOD_ODF, r, &odf, &err) == MG_OK &&
                             mg_evaluate_model(odf, design, r, &co, false, &them, &err) == MG_OK));
    res->millable = us.millable;
    res->coupled = us.coupled;
    res->V = us.violation;
    res->gap = us.gap;
    res->odf_coupled = them.coupled;
    res->odf_V = them.violation;
    res->assembles = as.ok;
    res->asm_overlap = as.collision ? as.overlap : as.max_overlap;
    res->fits = as.ok && us.coupled;
    res->rep_fits = rep.fits;
    res->relief = rep.relief;
    res->bit_changes = rep.bit_changes;
    res->on_small = 0;
    if (res->ok) {
        for (size_t k = 0; k < out->nparts; k++)
            for (size_t c = 0; c < out->parts[k].ncuts; c++)
                res->on_small += mg_cut_radius(out, &out->parts[k].cuts[c], r) < r;
        res->end_grain_gained = end_grain_setups(out) - end_grain_setups(j);
        res->plane_offset = new_plane_offset(j, out);
        res->setups_before = setups(j);
        res->setups_after = setups(out);
    }
    if (!res->ok)
        mg_error_format(&err, res->msg, sizeof res->msg);
    mg_joint_free(odf);
    mg_joint_free(out);
    mg_eval_free(design);
    mg_joint_free(j);
}

static void test_dataset_optimised(void **state)
{
    (void)state;
    char dir[1024];
    snprintf(dir, sizeof dir, "%s/joints", MG_SOURCE_DIR);
    char **files = NULL;
    size_t n = 0;
    mg_error err;
    assert_int_equal(mg_list_joint_files(dir, &files, &n, &err), MG_OK);
    assert_int_equal(n, 30);
    result *res = calloc(n, sizeof *res);
    assert_non_null(res);
    const double r = 3.175;
#pragma omp parallel for schedule(dynamic, 1)
    for (long i = 0; i < (long)n; i++)
        run_joint(files[i], r, NULL, true, &res[i]);
    int ours = 0, odf = 0, millable = 0, assembles = 0, fits = 0;
    for (size_t i = 0; i < n; i++) {
        const char *base = strrchr(files[i], '/');
        printf("%-40s %s V %10.3f gap %8.4f%s %s %s %s (assembly overlap %8.3f) setups %zu -> %zu | ODF V %10.3f %s\n",
               base ? base + 1 : files[i], res[i].ok ? (res[i].millable ? "M" : "-") : "error", res[i].V, res[i].gap,
               res[i].relief ? " (relief)" : "",
               res[i].coupled ? "C" : "-", res[i].assembles ? "A" : "-", res[i].fits ? "FITS" : "----",
               res[i].asm_overlap, res[i].setups_before, res[i].setups_after, res[i].odf_V,
               res[i].odf_coupled ? "C" : "-");
        if (!res[i].ok)
            printf("  %s\n", res[i].msg);
        assert_true(res[i].ok);
        millable += res[i].millable;
        ours += res[i].coupled;
        odf += res[i].odf_coupled;
        assert_true(res[i].millable);
        /* slivers of the 0.5 mm height sampling only; the relief pass trades a gap for the
         * overlap, within tau */
        if (res[i].relief)
            assert_true(res[i].V < MG_TAU_DEFAULT);
        else
            assert_true(res[i].gap < 1.0);
        assert_int_equal(res[i].fits, res[i].rep_fits); /* the optimiser's verdict is the check's */
        assert_int_equal(res[i].end_grain_gained, 0);
        assert_true(res[i].plane_offset < 1e-9);
        assembles += res[i].assembles;
        fits += res[i].fits;
    }
    printf("optimised: millable %d/%zu, coupled %d/%zu, assembles %d/%zu, fits %d/%zu; ODF coupled %d/%zu\n",
           millable, n, ours, n, assembles, n, fits, n, odf, n);
    /* a regression floor, not the goal: measured 25/30 on the dataset before its rework
     * (#16), 21/30 on the reworked one (more faithful, harder joints) and 23/30 with the
     * relief by disks (shingiri-daimochi-tsugi; sao-shachi-tsugi needed it until its
     * wedge keys, which fit without), 24/30 with tasuki-gake-watari-ago's X-in-plan
     * ago (#16), at r = 3.175 with one bit and no new end-grain setup; 23/30 since the
     * assembly check integrates every state exactly (suberi-hozo-sashi's "fit" had its
     * pin jammed by 4.65 mm^3, tests/test_assembly_exact.c); issue #14 asks 29 */
    assert_true(fits >= 23);
    assert_int_equal(millable, (int)n);
    assert_true(ours >= odf);
    /* with a second bit of r / 2 allowed: a joint that fits with one bit fits as it is
     * (the optimiser tries the smaller bit only when the plain result does not), so only
     * the others run again */
    const double small = 1.5875;
    mg_opt_options o;
    mg_opt_options_default(&o);
    o.bits = &small;
    o.nbits = 1;
    result *two = calloc(n, sizeof *two);
    assert_non_null(two);
#pragma omp parallel for schedule(dynamic, 1)
    for (long i = 0; i < (long)n; i++)
        if (!res[i].fits)
            run_joint(files[i], r, &o, false, &two[i]);
    int fits2 = fits;
    for (size_t i = 0; i < n; i++) {
        if (res[i].fits)
            continue;
        const char *base = strrchr(files[i], '/');
        printf("with 1.5875: %-40s %s V %10.3f gap %8.4f %s %s (assembly overlap %8.3f)\n", base ? base + 1 : files[i],
               two[i].ok ? (two[i].millable ? "M" : "-") : "error", two[i].V, two[i].gap, two[i].assembles ? "A" : "-",
               two[i].fits ? "FITS" : "----", two[i].asm_overlap);
        if (!two[i].ok)
            printf("  %s\n", two[i].msg);
        assert_true(two[i].ok);
        assert_true(two[i].millable);
        assert_int_equal(two[i].fits, two[i].rep_fits);
        assert_int_equal(two[i].end_grain_gained, 0);
        /* it did not fit with one bit, so a fit takes the small bit, on the fewest cuts
         * the report names */
        if (two[i].fits)
            assert_true(two[i].bit_changes >= 1 && two[i].on_small >= two[i].bit_changes);
        fits2 += two[i].fits;
    }
    /* named, each for its own reason (docs/optimize.md, "Fits"):
     * - uwaba-tome-toshi-hozo-tsugi: 6 mm slots against a 6.35 mm bit;
     * - ken-tome-hozo-tsugi: the mortise's four vertical fillets face the tenon, which only
     *   the post's end grain could round; four small-bit dogbones (131 mm^3 of gap) fit
     *   within tau, the 3.175 ones (483 mm^3) do not (the relief's gap budget of 0.99 tau);
     * - daimochi-tsugi: the fillets where the lower's lap floor meets the stub tenon's face
     *   (and the upper's, mirrored) sit in the other member's edge; the relief pass must
     *   spend its gap budget on the cheapest disks first, whichever cut they are on: in
     *   file order the lower's lap cut spent it on dear disks and 21 mm^3 of overlap stayed.
     * (These were test_optimize_fit's small-bit tests; they run here once, not twice.) */
    static const char *const need_small[] = {"uwaba-tome-toshi-hozo-tsugi.mxg", "ken-tome-hozo-tsugi.mxg",
                                             "daimochi-tsugi.mxg"};
    for (size_t q = 0; q < sizeof need_small / sizeof need_small[0]; q++) {
        bool seen = false;
        for (size_t i = 0; i < n; i++) {
            const char *base = strrchr(files[i], '/');
            if (strcmp(base ? base + 1 : files[i], need_small[q]) != 0)
                continue;
            seen = true;
            printf("%s: one bit %s, two bits %s\n", need_small[q], res[i].fits ? "fits" : "does not fit",
                   two[i].fits ? "fits" : "does not fit");
            assert_false(res[i].fits);
            assert_true(two[i].fits && two[i].millable && two[i].assembles && two[i].coupled && two[i].V < MG_TAU_DEFAULT);
        }
        assert_true(seen);
    }
    printf("fits with bits 3.175, 1.5875: %d/%zu\n", fits2, n);
    /* measured 28/30 before the relief spent its budget on the cheapest disks first, 29/30
     * after (daimochi-tsugi); 30/30 since the finger joint's file allows end grain
     * (`allow end_grain`: its boards and pin stand in a box-joint fixture) and
     * suberi-hozo-sashi, which no longer fits with one bit, fits with the small bit */
    assert_true(fits2 >= 30);
    free(two);
    free(res);
    mg_free_joint_files(files, n);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_dataset_optimised),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
