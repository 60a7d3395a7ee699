/* The benchmark runner of the library (mg_bench_*, `migumi bench`): on the square peg
 * in its pocket, MO overlaps by the four rounded corner slivers along the 15 mm of
 * engagement, (4 - pi) r^2 L, and ours fits with V = 0 at D = 2 (4 - pi) r^2 L (both parts
 * give up the slivers); the summary counts and medians follow the cells. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "testutil.h"
#include "migumi/optimize.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static void test_peg(void **state)
{
    (void)state;
    const double r = 3.175, L = 15, sliver = (4 - MG_PI) * r * r * L;
    mg_bench_opts o = mg_bench_opts_default();
    o.radius = r;
    for (int m = 0; m < MG_BENCH_COUNT; m++)
        o.want[m] = m == MG_BENCH_MO || m == MG_BENCH_OURS || m == MG_BENCH_DOGBONE;
    mg_bench_row row[2];
    memset(row, 0, sizeof row);
    mg_bench_joint_file(MG_SOURCE_DIR "/tests/examples/square_peg.mxg", &o, &row[0]);
    mg_bench_joint_file(MG_SOURCE_DIR "/tests/examples/no-such-joint.mxg", &o, &row[1]);
    assert_string_equal(row[0].name, "square_peg");
    const mg_bench_cell *mo = &row[0].m[MG_BENCH_MO], *ours = &row[0].m[MG_BENCH_OURS];
    if (!mo->ok || !ours->ok)
        fail_msg("mo: %s / ours: %s", mo->error, ours->error);
    assert_false(row[0].m[MG_BENCH_ODF].run);
    assert_near(mo->V, sliver, 0.01 * sliver);
    assert_true(mo->millable && mo->coupled && !mo->assembles);
    assert_true(ours->V < 1.0);
    assert_near(ours->D, 2 * sliver, 0.01 * sliver);
    assert_true(ours->millable && ours->assembles && ours->fits);
    assert_int_equal(ours->setups, 2); /* one direction per part: the pocket, the peg's rounded edges */
    /* the missing file: an error in every cell asked for, naming the file */
    assert_false(row[1].m[MG_BENCH_MO].ok);
    assert_non_null(strstr(row[1].m[MG_BENCH_MO].error, "no-such-joint"));
    mg_bench_summary s;
    mg_bench_summarise(row, 2, MG_BENCH_OURS, &s);
    assert_int_equal(s.n, 2);
    assert_int_equal(s.failed, 1);
    assert_int_equal(s.evaluated, 1);
    assert_int_equal(s.fits, 1);
    assert_near(s.medD, ours->D, 0);
    double pm, pc, pv, pd;
    mg_bench_paper_values(MG_BENCH_OURS, &pm, &pc, &pv, &pd);
    assert_near(pc, 90.62, 0);
    mg_bench_paper_values(MG_BENCH_DOGBONE, &pm, &pc, &pv, &pd);
    assert_true(isnan(pm) && isnan(pv));
    assert_string_equal(mg_bench_method_name(MG_BENCH_GRADIENT), "gradient");
    /* the ablations: named, not run by default, beside the paper's Table 2 rows */
    assert_string_equal(mg_bench_method_name(MG_BENCH_GRAD_NO_S), "gradient-no-ls");
    assert_string_equal(mg_bench_method_name(MG_BENCH_GRAD_NO_ODF), "gradient-no-odf");
    mg_bench_opts d = mg_bench_opts_default();
    for (int m = MG_BENCH_GRADIENT; m <= MG_BENCH_GRAD_NO_ODF; m++)
        assert_false(d.want[m]);
    mg_bench_paper_values(MG_BENCH_GRAD_NO_ODF, &pm, &pc, &pv, &pd);
    assert_near(pv, 238.64, 0);
    assert_near(pd, 569.59, 0);
    mg_bench_paper_values(MG_BENCH_GRAD_NO_OCC, &pm, &pc, &pv, &pd);
    assert_near(pv, 83.16, 0);
    assert_near(pd, 543.27, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_peg)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
