/* Issue #6 acceptance on the whole dataset: the optimiser's result (default method) is
 * millable as written on every joint of joints/, opens no gap beyond the height
 * sampling's slivers, and is coupled (V < tau) on at least as many joints as ODF.
 * Joints run in parallel (OpenMP); the checks run afterwards on the main thread. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "migumi/analysis.h"
#include "migumi/dataset.h"
#include "migumi/optimize.h"
#include "testutil.h"

typedef struct result {
    int ok;              /* 1: evaluated; 0: error (msg) */
    char msg[512];
    bool millable, coupled, odf_coupled;
    double V, gap, odf_V;
} result;

static void run_joint(const char *path, double r, result *res)
{
    mg_error err;
    mg_error_clear(&err);
    mg_joint *j = NULL, *out = NULL, *odf = NULL;
    mg_eval *design = NULL;
    mg_coupling_opts co = mg_coupling_opts_default(); co.voxels = 16; /* the voxel figures are not used here */
    mg_model_eval us = {0}, them = {0};
    res->ok = mg_mxg_load(path, NULL, 0, &j, &err) == MG_OK && mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &design, &err) == MG_OK &&
              mg_joint_optimize(j, r, NULL, NULL, &out, NULL, &err) == MG_OK &&
              mg_evaluate_model(out, design, r, &co, true, &us, &err) == MG_OK &&
              mg_baseline(j, MG_METHOD_ODF, r, &odf, &err) == MG_OK &&
              mg_evaluate_model(odf, design, r, &co, false, &them, &err) == MG_OK;
    res->millable = us.millable;
    res->coupled = us.coupled;
    res->V = us.violation;
    res->gap = us.gap;
    res->odf_coupled = them.coupled;
    res->odf_V = them.violation;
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
        run_joint(files[i], r, &res[i]);
    int ours = 0, odf = 0, millable = 0;
    for (size_t i = 0; i < n; i++) {
        const char *base = strrchr(files[i], '/');
        printf("%-40s %s V %10.3f gap %8.4f %s | ODF V %10.3f %s\n", base ? base + 1 : files[i],
               res[i].ok ? (res[i].millable ? "M" : "-") : "error", res[i].V, res[i].gap, res[i].coupled ? "C" : "-",
               res[i].odf_V, res[i].odf_coupled ? "C" : "-");
        if (!res[i].ok)
            printf("  %s\n", res[i].msg);
        assert_true(res[i].ok);
        millable += res[i].millable;
        ours += res[i].coupled;
        odf += res[i].odf_coupled;
        assert_true(res[i].millable);
        assert_true(res[i].gap < 1.0); /* slivers of the 0.5 mm height sampling only */
    }
    printf("optimised: millable %d/%zu, coupled %d/%zu; ODF coupled %d/%zu\n", millable, n, ours, n, odf, n);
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
