/* The voxel pass's tabulated path (prism intervals per grid line value, counts shared by
 * lines with equal lists) gives exactly the counts of the reference path that queries
 * every prism on every line (mg_coupling_opts.voxel_per_line): on dataset joints (side
 * prisms, oblique cuts, keys, states) and on random pegs and pockets (walls on cell
 * boundaries, cuts along the lines, oblique cuts, moved parts). */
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

/* Voxel metrics of joint j at radius r in state key, by one path or the other. */
static void voxels(const mg_joint *j, double r, double key, int n, int k, bool per_line, mg_coupling *c)
{
    mg_error err;
    memset(&err, 0, sizeof err);
    mg_eval *a = NULL, *d = NULL;
    mg_status st = mg_eval_new(j, r, MG_CUTS_OPENED, key, &a, &err);
    if (!st)
        st = mg_eval_new(j, 0, MG_CUTS_DESIGN, key, &d, &err);
    mg_coupling_opts o = mg_coupling_opts_default();
    o.skip_exact = true;
    o.voxels = n;
    o.voxel_samples = k;
    o.voxel_per_line = per_line;
    if (!st)
        st = mg_coupling_compute(a, d, &o, c, &err);
    if (st)
        fprintf(stderr, "coupling: %s\n", err.msg);
    assert_int_equal(st, MG_OK);
    mg_eval_free(a);
    mg_eval_free(d);
}

/* Both paths on one case: every count equal (volumes are count times one sample's
 * volume, so equal doubles); returns the deviation, to show the case is not empty. */
static double same_counts(const char *what, const mg_joint *j, double r, double key, int n, int k)
{
    mg_coupling ref, tab;
    voxels(j, r, key, n, k, true, &ref);
    voxels(j, r, key, n, k, false, &tab);
    bool same = ref.voxel_overlap == tab.voxel_overlap && ref.voxel_gap == tab.voxel_gap &&
                ref.voxel_deviation == tab.voxel_deviation && ref.npairs == tab.npairs;
    /* the interface boxes too (Omega, from the design intervals row by row) */
    for (size_t p = 0; same && p < ref.npairs; p++)
        same = ref.pairs[p].voxel_overlap == tab.pairs[p].voxel_overlap &&
               ref.pairs[p].voxel_gap == tab.pairs[p].voxel_gap &&
               ref.pairs[p].mating == tab.pairs[p].mating &&
               (!ref.pairs[p].mating ||
                (memcmp(&ref.pairs[p].omega_lo, &tab.pairs[p].omega_lo, sizeof ref.pairs[p].omega_lo) == 0 &&
                 memcmp(&ref.pairs[p].omega_hi, &tab.pairs[p].omega_hi, sizeof ref.pairs[p].omega_hi) == 0));
    if (!same)
        fprintf(stderr, "%s (r %g, state %g, N %d, k %d): per line overlap %.9g gap %.9g deviation %.9g, "
                        "tabulated %.9g %.9g %.9g\n",
                what, r, key, n, k, ref.voxel_overlap, ref.voxel_gap, ref.voxel_deviation, tab.voxel_overlap,
                tab.voxel_gap, tab.voxel_deviation);
    assert_true(same);
    double dev = ref.voxel_deviation;
    mg_coupling_free(&ref);
    mg_coupling_free(&tab);
    return dev;
}

static mg_joint *load_joint(const char *name)
{
    char path[2048];
    snprintf(path, sizeof path, "%s/joints/%s.mxg", MG_SOURCE_DIR, name);
    mg_joint *j = NULL;
    mg_error err;
    memset(&err, 0, sizeof err);
    if (mg_mxg_load(path, NULL, 0, &j, &err) != MG_OK) {
        fprintf(stderr, "%s: does not load (%s): skipped\n", name, err.msg);
        return NULL;
    }
    return j;
}

static void test_dataset_joints(void **state)
{
    (void)state;
    /* side prisms only; oblique cuts; keys on extruded stock with states; dovetails;
     * a diagonal (rotated) profile frame */
    const char *names[] = {"okkake-daisen-tsugi", "ken-tome-hozo-tsugi", "sao-shachi-tsugi",
                           "koshikake-ari-tsugi", "kanawa-tsugi",       "shiho-ari-tsugi-type-3"};
    for (size_t i = 0; i < sizeof names / sizeof *names; i++) {
        mg_joint *j = load_joint(names[i]);
        if (!j)
            continue;
        double dev = same_counts(names[i], j, NAN, 0, 40, 2);
        assert_true(dev > 0);
        same_counts(names[i], j, NAN, 0, 24, 1);
        same_counts(names[i], j, 1.5, 0, 20, 3);
        if (j->nstates > 0)
            same_counts(names[i], j, NAN, j->states[0].key, 24, 2);
        mg_joint_free(j);
    }
}

static mg_joint *parse(const char *text)
{
    mg_joint *j = NULL;
    mg_error err;
    memset(&err, 0, sizeof err);
    mg_status st = mg_mxg_parse(text, strlen(text), "peg.mxg", NULL, 0, &j, &err);
    if (st)
        fprintf(stderr, "parse: %s\n%s\n", err.msg, text);
    assert_int_equal(st, MG_OK);
    return j;
}

static double urand(unsigned *s, double lo, double hi)
{
    *s = *s * 1103515245u + 12345u;
    return lo + (hi - lo) * (double)((*s >> 8) & 0xffffff) / (double)0x1000000;
}

/* A block with a pocket, a peg in it, and by turns a cut along the long axis, an oblique
 * chamfer and a side slot; the block is B x B x H, H the longest extent half the time.
 * Variants 12 on: H short (lines along x) and by turns a chamfer whose plane holds x (the
 * planar memo) and a pocket from the x face (an axial cut that some rows miss). */
static char *peg_text(unsigned *s, int variant)
{
    double B = variant % 3 == 0 ? 25.6 : urand(s, 20, 34);  /* 25.6: walls on cell boundaries */
    double H = variant % 2 && variant < 12 ? urand(s, 40, 70) : urand(s, 14, 22);
    double a = variant % 3 == 0 ? 10.4 : urand(s, 6, 14), b = urand(s, 6, 14);
    double cx = urand(s, -3, 3), cy = urand(s, -3, 3), dp = urand(s, 5, H - 4);
    char extra[512] = "";
    if (variant >= 12 && variant % 2 == 0) /* lines along x in the chamfer's plane: planar */
        snprintf(extra, sizeof extra,
                 "  cut chamfer { plane origin [0, %.6f, %.6f] normal [0, 1, 1]; depth %.6f; "
                 "profile rect(size = [60, %.6f]) }\n",
                 B / 2, H, urand(s, 1, 4), 2 * B);
    else if (variant >= 12) /* a pocket along the lines (x): axial, in some rows only */
        snprintf(extra, sizeof extra,
                 "  cut xslot { plane origin [%.6f, 0, %.6f] normal [1, 0, 0]; depth %.6f; "
                 "profile rect(min = [%.6f, -2], max = [%.6f, 2]) }\n",
                 B / 2, H / 2, urand(s, 3, 9), urand(s, -6, -2), urand(s, 2, 6));
    else if (variant % 4 == 1)
        snprintf(extra, sizeof extra,
                 "  cut endslot { plane origin [0, %.6f, %.6f] normal [0, 1, 0]; depth %.6f; "
                 "profile rect(min = [-4, %.6f], max = [4, %.6f]) }\n",
                 B / 2, H / 2, urand(s, 2, 8), -H / 4, H / 4);
    else if (variant % 4 == 2)
        snprintf(extra, sizeof extra,
                 "  cut chamfer { plane origin [%.6f, 0, %.6f] normal [1, 0, 1]; depth %.6f; "
                 "profile rect(size = [60, %.6f]) }\n",
                 B / 2, H, urand(s, 1, 4), 2 * B);
    else if (variant % 4 == 3)
        snprintf(extra, sizeof extra,
                 "  cut slot { plane origin [%.6f, 0, 0] normal [1, 0, 0]; depth %.6f; "
                 "profile circle(%.6f, [%.6f, %.6f]) }\n",
                 B / 2, urand(s, 3, 9), urand(s, 2, 4), urand(s, -4, 4), H / 2);
    char *t = malloc(4096);
    snprintf(t, 4096,
             "joint \"peg\" { family other }\n"
             "tool radius 3.175\n"
             "part block {\n"
             "  stock box(min = [%.6f, %.6f, 0], max = [%.6f, %.6f, %.6f])\n"
             "  cut pocket { plane origin [0, 0, %.6f] normal [0, 0, 1]; depth %.6f; "
             "profile rect(min = [%.6f, %.6f], max = [%.6f, %.6f]) }\n"
             "%s"
             "}\n"
             "part peg { stock box(min = [%.6f, %.6f, %.6f], max = [%.6f, %.6f, %.6f]) }\n"
             "assembly { state 1 { move peg by [0, 0, %.6f] } }\n",
             -B / 2, -B / 2, B / 2, B / 2, H, H, dp, cx - a / 2, cy - b / 2, cx + a / 2, cy + b / 2, extra,
             cx - a / 2, cy - b / 2, H - dp, cx + a / 2, cy + b / 2, H + 10, urand(s, 1, 8));
    return t;
}

static void test_random_pegs(void **state)
{
    (void)state;
    unsigned s = 20261217u;
    for (int v = 0; v < 18; v++) {
        char *t = peg_text(&s, v);
        mg_joint *j = parse(t);
        free(t);
        double r = v % 5 == 4 ? 0.0 : urand(&s, 0.5, 4);
        char what[64];
        snprintf(what, sizeof what, "peg %d", v);
        double dev = same_counts(what, j, r, 0, 32 + 8 * (v % 3), 1 + v % 3);
        if (r > 0)
            assert_true(dev > 0);
        same_counts(what, j, r, j->states[0].key, 32, 2);
        mg_joint_free(j);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_dataset_joints),
        cmocka_unit_test(test_random_pegs),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
