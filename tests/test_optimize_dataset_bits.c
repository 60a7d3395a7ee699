/* Issue #14 acceptance with a second bit: the joints of joints/ that do not fit with one
 * bit (optdataset.h; test_optimize_dataset holds every other joint to its one-bit fit)
 * fit when a bit of r / 2 = 1.5875 is allowed, so 30/30 fit with two bits. The optimiser
 * tries the smaller bit only when the one-bit result does not fit, on the fewest cuts the
 * report names; the joints the small bit is known to be needed for must use it. Each
 * result is assembly-checked independently of the optimiser's verdict. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "optdataset.h"
#include "testutil.h"

static void test_dataset_two_bits(void **state)
{
    (void)state;
    const double r = 3.175, small = 1.5875;
    mg_opt_options o;
    mg_opt_options_default(&o);
    o.bits = &small;
    o.nbits = 1;
    result two[NOT_ONE_BIT_N];
    memset(two, 0, sizeof two);
    char path[NOT_ONE_BIT_N][1024];
    for (size_t q = 0; q < NOT_ONE_BIT_N; q++)
        snprintf(path[q], sizeof path[q], "%s/joints/%s", MG_SOURCE_DIR, not_one_bit[q]);
#pragma omp parallel for schedule(dynamic, 1)
    for (long q = 0; q < (long)NOT_ONE_BIT_N; q++)
        run_joint(path[q], r, &o, false, &two[q]);
    int fits2 = 0;
    for (size_t q = 0; q < NOT_ONE_BIT_N; q++) {
        printf("with 1.5875: %-40s %s V %10.3f gap %8.4f %s %s (assembly overlap %8.3f) %zu cut(s) on the small bit\n",
               not_one_bit[q], two[q].ok ? (two[q].millable ? "M" : "-") : "error", two[q].V, two[q].gap,
               two[q].assembles ? "A" : "-", two[q].fits ? "FITS" : "----", two[q].asm_overlap, two[q].on_small);
        if (!two[q].ok)
            printf("  %s\n", two[q].msg);
        assert_true(two[q].ok);
        assert_true(two[q].millable);
        assert_int_equal(two[q].fits, two[q].rep_fits);
        assert_int_equal(two[q].end_grain_gained, 0);
        assert_true(two[q].plane_offset < 1e-9);
        /* a fit on the small bit names its bit changes, on the fewest cuts */
        if (two[q].fits && two[q].on_small)
            assert_true(two[q].bit_changes >= 1 && two[q].on_small >= two[q].bit_changes);
        if (q < NEED_SMALL_N)
            assert_true(two[q].on_small >= 1 && two[q].coupled && two[q].assembles && two[q].V < MG_TAU_DEFAULT);
        if (!two[q].fits)
            fail_msg("%s does not fit with bits 3.175, 1.5875", not_one_bit[q]);
        fits2 += two[q].fits;
    }
    /* measured 28/30 before the relief spent its budget on the cheapest disks first, 29/30
     * after (daimochi-tsugi); 30/30 since the finger joint's file allows end grain
     * (`allow end_grain`: its boards and pin stand in a box-joint fixture) and
     * suberi-hozo-sashi, which then did not fit with one bit, fits with the small bit; the
     * finger joint and suberi fit with one bit since the fifth session
     * (test_optimize_dataset), and the five left here fit with the small bit */
    printf("fit with bits 3.175, 1.5875: %d/%zu of the joints that need more than one bit\n", fits2, NOT_ONE_BIT_N);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_dataset_two_bits),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
