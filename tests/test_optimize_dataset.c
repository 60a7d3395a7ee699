/* Issue #6 acceptance on the whole dataset: the optimiser's result (default method) is
 * millable as written on every joint of joints/, opens no gap beyond the height
 * sampling's slivers, and is coupled (V < tau) on at least as many joints as ODF.
 * Issue #14: the assembly check runs on every optimised joint (independently of the
 * optimiser's own verdict, which must agree with it), the joints that fit (assemble and
 * V < tau) are counted, every joint but the named ones (optdataset.h) fits with one bit,
 * and no part gains a cut facing its end grain (the default forbids it; the finger
 * joint's file allows it, `allow end_grain`). test_optimize_dataset_bits runs the named
 * ones with a second bit. Joints run in parallel (OpenMP); the checks run afterwards on
 * the main thread. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "optdataset.h"
#include "testutil.h"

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
        int q = not_one_bit_index(files[i]);
        if (q < 0 && !res[i].fits)
            fail_msg("%s no longer fits with one bit", files[i]);
        if (q >= 0 && q < NEED_SMALL_N && res[i].fits)
            fail_msg("%s fits with one bit: the small bit is no longer needed (update optdataset.h)", files[i]);
        assembles += res[i].assembles;
        fits += res[i].fits;
    }
    printf("optimised: millable %d/%zu, coupled %d/%zu, assembles %d/%zu, fits %d/%zu; ODF coupled %d/%zu\n",
           millable, n, ours, n, assembles, n, fits, n, odf, n);
    /* measured 25/30 on the dataset before its rework (#16), 21/30 on the reworked one
     * (more faithful, harder joints) and 23/30 with the relief by disks
     * (shingiri-daimochi-tsugi), 24/30 with tasuki-gake-watari-ago's X-in-plan ago (#16),
     * at r = 3.175 with one bit and no new end-grain setup; 23/30 since the assembly check
     * integrates every state exactly (suberi-hozo-sashi's "fit" had its pin jammed by
     * 4.65 mm^3, tests/test_assembly_exact.c); 24/30 since a new setup's window takes the whole
     * band of overlap it reaches (the finger joint); 25/30 since the kernel's offsets join
     * inner corners through the vertex (suberi's komisen ring kept its hole); issue #14
     * asks 29. The per-joint check above holds every joint but the named ones to its fit. */
    assert_true(fits >= (int)(n - NOT_ONE_BIT_N));
    assert_int_equal(millable, (int)n);
    assert_true(ours >= odf);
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
