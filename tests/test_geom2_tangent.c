/* Regression tests of issue #20 (near-tangent arcs lost a boolean's result): the stock
 * section of a kanawa-tsugi part minus its tab, whose opened arcs leave a shared face
 * tangentially 4.8e-3 mm apart (tests/data/geom/C1_*.json, dumped at full precision from
 * tests/data/geom/kanawa-near-tangent.mxg), returned an empty shape; and a family of such
 * pairs built here (rotations, scales 0.01 to 1e4, translations, bit radii, tangency
 * offsets e of either sign from 1e-4 to 0.2 mm). Expected values:
 *  - the files: a scanline integration of the set operation written here (its own
 *    line/arc crossings, even-odd per operand), 20 000 lines;
 *  - the family: closed form. A = [0, 12] x [-8, 10] u [12, 20] x [e, 10] plus the
 *    concave fillet of radius r tangent to x = 12 at y = e - r (area r^2 (1 - pi / 4));
 *    B = [5, 12] x [-9, 0] with its corner (12, 0) rounded by r, tangent to x = 12 at
 *    y = -r. B n A is B above y = -8, so every operation's area follows from
 *    |A|, |B| and |A n B|;
 *  - the joint itself: exact slice-wise and voxel violation agree. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "testutil.h"
#include "geomtest.h"

#include "migumi/analysis.h"
#include "migumi/geom2.h"
#include "migumi/mxg.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PI MG_PI

static size_t failures;

static void report(bool ok, const mg_shape *a, const mg_shape *b, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static void report(bool ok, const mg_shape *a, const mg_shape *b, const char *fmt, ...)
{
    if (ok)
        return;
    va_list ap;
    va_start(ap, fmt);
    if (++failures > 5) {
        vfprintf(stderr, fmt, ap);
        fprintf(stderr, "\n");
        va_end(ap);
        return;
    }
    fprintf(stderr, "FAILED: ");
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fprintf(stderr, "\n  A: ");
    mg_test_print_shape(stderr, a);
    fprintf(stderr, "  B: ");
    mg_test_print_shape(stderr, b);
}


/* ---- the scanline oracle ---- */

static int cmp_dbl(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* x of every crossing of the line Y = y with the shape's boundary (appended to xs). */
static size_t crossings(const mg_shape *S, double y, double *xs, size_t n, size_t cap)
{
    for (size_t l = 0; l < S->n; l++) {
        const mg_loop *L = &S->loops[l];
        for (size_t i = 0; i < L->n; i++) {
            mg_vertex a = L->v[i], b = L->v[(i + 1) % L->n];
            if (a.bulge == 0) {
                if ((a.y <= y) != (b.y <= y) && n < cap)
                    xs[n++] = a.x + (y - a.y) / (b.y - a.y) * (b.x - a.x);
                continue;
            }
            double dx = b.x - a.x, dy = b.y - a.y, L2 = sqrt(dx * dx + dy * dy), k = a.bulge;
            double f = (1 - k * k) / (4 * k);
            double cx = 0.5 * (a.x + b.x) - dy * f, cy = 0.5 * (a.y + b.y) + dx * f;
            double R = L2 * (1 + k * k) / (4 * fabs(k)), h = R * R - (y - cy) * (y - cy);
            if (h <= 0)
                continue;
            double a0 = atan2(a.y - cy, a.x - cx), sw = 4 * atan(k);
            for (int s = -1; s <= 1; s += 2) {
                double x = cx + s * sqrt(h);
                if (mg_test_on_sweep(atan2(y - cy, x - cx), a0, sw) && n < cap)
                    xs[n++] = x;
            }
        }
    }
    return n;
}

static bool op_in(mg_boolop op, bool a, bool b)
{
    switch (op) {
    case MG_BOOL_UNION: return a || b;
    case MG_BOOL_INTERSECTION: return a && b;
    case MG_BOOL_DIFFERENCE: return a && !b;
    case MG_BOOL_XOR: return a != b;
    }
    return false;
}

static double scan_area(const mg_shape *A, const mg_shape *B, mg_boolop op, int lines)
{
    mg_bbox2 ba = mg_shape_bbox(A), bb = mg_shape_bbox(B);
    double y0 = fmin(ba.miny, bb.miny), y1 = fmax(ba.maxy, bb.maxy), h = (y1 - y0) / lines, sum = 0;
    enum { CAP = 512 };
    double xa[CAP], xb[CAP], all[2 * CAP];
    for (int k = 0; k < lines; k++) {
        double y = y0 + (k + 0.5) * h;
        size_t na = crossings(A, y, xa, 0, CAP), nb = crossings(B, y, xb, 0, CAP);
        qsort(xa, na, sizeof *xa, cmp_dbl);
        qsort(xb, nb, sizeof *xb, cmp_dbl);
        memcpy(all, xa, na * sizeof *xa);
        memcpy(all + na, xb, nb * sizeof *xb);
        qsort(all, na + nb, sizeof *all, cmp_dbl);
        size_t ia = 0, ib = 0;
        for (size_t i = 0; i + 1 < na + nb; i++) {
            double xm = 0.5 * (all[i] + all[i + 1]);
            while (ia < na && xa[ia] < xm)
                ia++;
            while (ib < nb && xb[ib] < xm)
                ib++;
            if (op_in(op, ia & 1, ib & 1))
                sum += (all[i + 1] - all[i]) * h;
        }
    }
    return sum;
}

static double op_area(const mg_shape *A, const mg_shape *B, mg_boolop op, bool *valid)
{
    mg_shape R = {NULL, 0};
    mg_error err;
    memset(&err, 0, sizeof err);
    mg_status st = mg_shape_boolean(A, B, op, &R, &err);
    char why[256] = "";
    *valid = st == MG_OK && mg_shape_is_valid(&R, 0, why, sizeof why);
    if (!*valid)
        fprintf(stderr, "op %d: %s%s\n", (int)op, st ? err.msg : "invalid: ", why);
    double a = mg_shape_area(&R);
    mg_shape_free(&R);
    return a;
}

static const mg_boolop OPS[4] = {MG_BOOL_UNION, MG_BOOL_INTERSECTION, MG_BOOL_DIFFERENCE, MG_BOOL_XOR};

/* The dumped operands: every operation against the scanline oracle. */
static void test_repro_files(void **state)
{
    (void)state;
    failures = 0;
    mg_shape A = {NULL, 0}, B = {NULL, 0};
    mg_test_load_geom_json("C1_kanawa_section_stock_minus_lap.json", &A);
    mg_test_load_geom_json("C1_kanawa_section_tab.json", &B);
    for (int o = 0; o < 4; o++) {
        bool valid;
        double got = op_area(&A, &B, OPS[o], &valid), want = scan_area(&A, &B, OPS[o], 20000);
        fprintf(stderr, "C1 op %d: area %.9f, scanline %.9f\n", (int)OPS[o], got, want);
        report(valid && fabs(got - want) <= 1e-4 * fmax(want, 1), &A, &B, "C1 op %d: area %.17g, scanline %.17g",
               (int)OPS[o], got, want);
    }
    mg_shape_free(&A);
    mg_shape_free(&B);
    assert_int_equal(failures, 0);
}

/* ---- the family ---- */
static void build_pair(double r, double e, const mg_test_xform *X, mg_shape *A, mg_shape *B)
{
    const double q = tan(PI / 8); /* a quarter turn */
    const mg_vertex va[] = {{0, -8, 0}, {12, -8, 0}, {12, e - r, -q}, {12 + r, e, 0}, {20, e, 0}, {20, 10, 0}, {0, 10, 0}};
    const mg_vertex vb[] = {{5, -9, 0}, {12, -9, 0}, {12, -r, q}, {12 - r, 0, 0}, {5, 0, 0}};
    mg_test_add_loop_x(A, va, sizeof va / sizeof *va, X);
    mg_test_add_loop_x(B, vb, sizeof vb / sizeof *vb, X);
}

static void test_family(void **state)
{
    (void)state;
    failures = 0;
    const double es[] = {1e-4, 3e-4, 1e-3, 3e-3, 4.8265031705285e-3, 1e-2, 3e-2, 0.1, 0.2};
    const double rs[] = {3.175, 1.0, 6.0}, ks[] = {0.01, 1.0, 100.0, 1e4};
    uint64_t seed = 20;
    size_t cases = 0;
    for (size_t ir = 0; ir < 3; ir++)
        for (size_t ie = 0; ie < sizeof es / sizeof *es; ie++)
            for (int sg = -1; sg <= 1; sg += 2)
                for (size_t ik = 0; ik < 4; ik++)
                    for (int rot = 0; rot < 8; rot++) {
                        double r = rs[ir], e = sg * es[ie], k = ks[ik];
                        seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
                        double ang = rot == 0 ? 0 : 2 * PI * (double)(seed >> 11) / 9007199254740992.0;
                        double t = k * (double)((seed >> 20) % 1000) / 10.0;
                        mg_test_xform X = {cos(ang), sin(ang), k, t, -0.5 * t};
                        mg_shape A = {NULL, 0}, B = {NULL, 0};
                        build_pair(r, e, &X, &A, &B);
                        double fil = r * r * (1 - PI / 4);
                        double aA = 12 * 18 + 8 * (10 - e) + fil, aB = 7 * 9 - fil, aI = 7 * 8 - fil;
                        const double want[4] = {aA + aB - aI, aI, aA - aI, aA + aB - 2 * aI};
                        for (int o = 0; o < 4; o++) {
                            bool valid;
                            double got = op_area(&A, &B, OPS[o], &valid) / (k * k);
                            report(valid && fabs(got - want[o]) <= 1e-6 * want[o], &A, &B,
                                   "r %g e %g k %g angle %.17g op %d: area %.17g, expected %.17g", r, e, k, ang,
                                   (int)OPS[o], got, want[o]);
                        }
                        mg_shape_free(&A);
                        mg_shape_free(&B);
                        cases++;
                    }
    fprintf(stderr, "%zu cases x 4 operations, %zu failures\n", cases, failures);
    assert_int_equal(failures, 0);
}

/* The joint the bug was found on: its exact slice-wise violation V lost whole regions
 * of both members' sections (V 31549 mm^3, voxel 799). Exact and voxel V agree as in
 * test_analysis_joints.c: within 4 % or one voxel volume per mm of violation boundary. */
static void test_kanawa_exact_matches_voxel(void **state)
{
    (void)state;
    char buf[1024];
    const char *path = mg_test_path(buf, sizeof buf, MG_SOURCE_DIR "/tests/data/geom", "kanawa-near-tangent.mxg");
    mg_joint *j = NULL;
    mg_error err;
    memset(&err, 0, sizeof err);
    mg_eval *a = NULL, *dz = NULL;
    mg_coupling c;
    mg_status st = mg_mxg_load(path, NULL, 0, &j, &err);
    if (!st)
        st = mg_eval_new(j, 3.175, MG_CUTS_OPENED, 0, &a, &err);
    if (!st)
        st = mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &dz, &err);
    mg_coupling_opts o = mg_coupling_opts_default();
    if (!st)
        st = mg_coupling_compute(a, dz, &o, &c, &err);
    if (st)
        fprintf(stderr, "%s: %s\n", path, err.msg);
    assert_int_equal(st, MG_OK);
    double h = c.voxel_cell, allow = fmax(0.04 * fmax(c.violation, c.voxel_violation), h * h * c.violation_area);
    fprintf(stderr, "kanawa-near-tangent: V %.3f (gap %.3f), voxel %.3f (gap %.3f), allow %.3f\n", c.violation,
            c.gap, c.voxel_violation, c.voxel_gap, allow);
    bool ok = fabs(c.violation - c.voxel_violation) <= allow;
    mg_coupling_free(&c);
    mg_eval_free(a);
    mg_eval_free(dz);
    mg_joint_free(j);
    assert_true(ok);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_repro_files),
        cmocka_unit_test(test_family),
        cmocka_unit_test(test_kanawa_exact_matches_voxel),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
