/* The interlock check (issue #16): free directions of each part at an assembly state,
 * against analytic overlap volumes on a square peg, a dovetail and keyed blocks. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "testutil.h"

#include "migumi/analysis.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static mg_joint *parse(const char *text)
{
    mg_joint *j = NULL;
    mg_error err;
    mg_error_clear(&err);
    mg_status st = mg_mxg_parse(text, strlen(text), "test.mxg", NULL, 0, &j, &err);
    if (st)
        fprintf(stderr, "parse: %s\n", err.msg);
    assert_int_equal(st, MG_OK);
    return j;
}

static void check(const mg_joint *j, double key, const mg_interlock_opts *o, mg_interlock_report *r)
{
    mg_error err;
    mg_error_clear(&err);
    mg_status st = mg_interlock_check(j, key, o, r, &err);
    if (st)
        fprintf(stderr, "interlock: %s\n", err.msg);
    assert_int_equal(st, MG_OK);
}

/* the direction record of part p closest to d */
static const mg_interlock_dir *dir_of(const mg_interlock_report *r, size_t p, mg_vec3 d)
{
    double l = sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
    const mg_interlock_part *q = &r->parts[p];
    for (size_t k = 0; k < q->ndirs; k++) {
        mg_vec3 e = q->dirs[k].d;
        if ((e.x * d.x + e.y * d.y + e.z * d.z) / l > 0.99999)
            return &q->dirs[k];
    }
    fail_msg("direction (%g, %g, %g) not tested", d.x, d.y, d.z);
    return NULL;
}

/* the free directions of part p are exactly those listed */
static void assert_free_set(const mg_interlock_report *r, size_t p, const mg_vec3 *want, size_t n)
{
    for (size_t k = 0; k < n; k++)
        if (!dir_of(r, p, want[k])->free)
            fail_msg("part %zu: (%g, %g, %g) is not free", p, want[k].x, want[k].y, want[k].z);
    if (r->parts[p].nfree != n) {
        for (size_t k = 0; k < r->parts[p].ndirs; k++)
            if (r->parts[p].dirs[k].free)
                fprintf(stderr, "part %zu free along (%g, %g, %g)\n", p, r->parts[p].dirs[k].d.x,
                        r->parts[p].dirs[k].d.y, r->parts[p].dirs[k].d.z);
        fail_msg("part %zu: %zu free directions, want %zu", p, r->parts[p].nfree, n);
    }
}

/* a 10 x 10 peg 10 mm deep in a hole of a 40 x 40 x 20 block, blind or through */
static mg_joint *peg(bool through, const char *move)
{
    char text[2048];
    snprintf(text, sizeof text,
             "joint \"peg\" { }\n"
             "part block {\n"
             "  stock box(min = [-20, -20, -20], max = [20, 20, 0])\n"
             "  cut hole { plane origin [0, 0, 0] normal [0, 0, 1] depth %s profile rect([10, 10]) } }\n"
             "part peg { stock box(min = [-5, -5, %s], max = [5, 5, 10]) }\n"
             "assembly { state 1 { move peg by %s } }\n",
             through ? "20" : "10", through ? "-20" : "-10", move);
    return parse(text);
}

static void test_peg_blind(void **state)
{
    (void)state;
    mg_joint *j = peg(false, "[0, 0, 30]");
    mg_interlock_report r;
    check(j, 0, NULL, &r);
    assert_true(r.locks);
    assert_int_equal(r.nparts, 2);
    /* the peg is free only up its insertion axis, the block (relatively) only down */
    const mg_vec3 up = {0, 0, 1}, down = {0, 0, -1};
    assert_free_set(&r, 1, &up, 1);
    assert_free_set(&r, 0, &down, 1);
    assert_true(dir_of(&r, 1, up)->path);
    assert_true(r.parts[1].has_path && r.parts[0].has_path);
    /* analytic overlaps: into the floor 10 x 10 x s, into a wall 10 (y) x 10 (z) x s */
    const mg_interlock_dir *d = dir_of(&r, 1, down);
    assert_near(d->overlap[0], 50, 0.5);
    assert_near(d->overlap[1], 200, 2);
    assert_false(d->free);
    d = dir_of(&r, 1, (mg_vec3){1, 0, 0});
    assert_near(d->overlap[0], 50, 0.5);
    assert_near(d->overlap[1], 200, 2);
    /* diagonal up and out: (s / sqrt 2) x 10 x (10 - s / sqrt 2), a few % by rows */
    d = dir_of(&r, 1, (mg_vec3){1, 0, 1});
    double a = 0.5 / sqrt(2), b = 2 / sqrt(2);
    assert_near(d->overlap[0], a * 10 * (10 - a), 0.05 * a * 10 * (10 - a));
    assert_near(d->overlap[1], b * 10 * (10 - b), 0.05 * b * 10 * (10 - b));
    assert_false(d->free);
    mg_interlock_report_free(&r);
    mg_joint_free(j);
}

static void test_peg_through(void **state)
{
    (void)state;
    mg_joint *j = peg(true, "[0, 0, 40]");
    mg_interlock_report r;
    check(j, 0, NULL, &r);
    /* free both ways along the axis: a straight pull-out, tolerated unless strict */
    const mg_vec3 axis[2] = {{0, 0, 1}, {0, 0, -1}};
    assert_free_set(&r, 1, axis, 2);
    assert_true(r.parts[1].straight);
    assert_true(r.locks);
    mg_interlock_report_free(&r);
    mg_interlock_opts o;
    mg_interlock_opts_default(&o);
    o.strict = true;
    check(j, 0, &o, &r);
    assert_false(r.locks);
    mg_interlock_report_free(&r);
    mg_joint_free(j);
}

static void test_peg_wrong_path(void **state)
{
    (void)state;
    /* a path the peg cannot take (sideways): its real free direction is not allowed */
    mg_joint *j = peg(false, "[30, 0, 0]");
    mg_interlock_report r;
    check(j, 0, NULL, &r);
    assert_false(r.locks);
    assert_false(r.parts[1].locked);
    assert_false(dir_of(&r, 1, (mg_vec3){1, 0, 0})->free);
    assert_true(dir_of(&r, 1, (mg_vec3){0, 0, 1})->free);
    mg_interlock_report_free(&r);
    mg_joint_free(j);
}

/* play: a peg 1 mm short of the floor may drop 0.5 mm but not 2 */
static void test_peg_play(void **state)
{
    (void)state;
    mg_joint *j = parse("joint \"peg\" { }\n"
                        "part block { stock box(min = [-20, -20, -20], max = [20, 20, 0])\n"
                        "  cut hole { plane origin [0, 0, 0] normal [0, 0, 1] depth 10 profile rect([10, 10]) } }\n"
                        "part peg { stock box(min = [-5, -5, -9], max = [5, 5, 10]) }\n"
                        "assembly { state 1 { move peg by [0, 0, 30] } }\n");
    mg_interlock_report r;
    check(j, 0, NULL, &r);
    const mg_interlock_dir *d = dir_of(&r, 1, (mg_vec3){0, 0, -1});
    assert_true(d->play);
    assert_false(d->free);
    assert_near(d->overlap[1], 100, 1); /* 10 x 10 x (2 - 1) */
    assert_true(r.locks);
    mg_interlock_report_free(&r);
    mg_joint_free(j);
}

static const char *dovetail =
    "units mm\n"
    "joint \"t\" { }\n"
    "let tenon = trapezoid(bottom = 9, top = 14, height = 15, center = [0, 7.5])\n"
    "let zone = rect(min = [-17, 0], max = [17, 17])\n"
    "part male {\n"
    "  stock box(min = [-15, -60, -15], max = [15, 15, 15])\n"
    "  cut cheeks { plane origin [0, 0, -15] normal [0, 0, -1] depth 32\n"
    "    profile mirror(difference(zone, tenon), [1, 1]) } }\n"
    "part female {\n"
    "  stock box(min = [-15, 0, -15], max = [15, 60, 15])\n"
    "  cut socket { plane origin [0, 0, 15] normal [0, 0, 1] depth 32\n"
    "    profile rotate(tenon, 90) } }\n";

static void test_dovetail(void **state)
{
    (void)state;
    char text[4096];
    snprintf(text, sizeof text, "%sassembly { state 1 { move female by [0, 0, 40] } }\n", dovetail);
    mg_joint *j = parse(text);
    mg_interlock_report r;
    check(j, 0, NULL, &r);
    /* a through dovetail: free up and down, never along the member (pull) axis */
    const mg_vec3 axis[2] = {{0, 0, 1}, {0, 0, -1}};
    assert_free_set(&r, 0, axis, 2);
    assert_free_set(&r, 1, axis, 2);
    assert_true(r.locks);
    /* pulling the female off along +Y: the tail's flanks, 30 mm high, bear on it */
    const mg_interlock_dir *d = dir_of(&r, 1, (mg_vec3){0, 1, 0});
    assert_false(d->free);
    assert_int_equal(d->blocker, 0);
    mg_interlock_report_free(&r);
    mg_joint_free(j);

    /* the same joint claimed to come apart along the member: does not lock */
    snprintf(text, sizeof text, "%sassembly { state 1 { move female by [0, 40, 0] } }\n", dovetail);
    j = parse(text);
    check(j, 0, NULL, &r);
    assert_false(r.locks);
    mg_interlock_report_free(&r);
    mg_joint_free(j);
}

/* Two blocks butt-jointed at x = 0 under bow-tie keys in pockets on the top and bottom
 * faces (or the top only): the members must not move while the keys are in. */
static mg_joint *keyed(bool both)
{
    char text[4096];
    const char *bow = "let bow = polygon([[-12, -6], [0, -3], [12, -6], [12, 6], [0, 3], [-12, 6]])\n";
    snprintf(text, sizeof text,
             "%s"
             "part left { stock box(min = [-40, -15, -15], max = [0, 15, 15])\n"
             "  cut top { plane origin [0, 0, 15] normal [0, 0, 1] depth 6 profile rotate(bow, 90) }\n"
             "%s }\n"
             "part right { stock box(min = [0, -15, -15], max = [40, 15, 15])\n"
             "  cut top { plane origin [0, 0, 15] normal [0, 0, 1] depth 6 profile rotate(bow, 90) }\n"
             "%s }\n"
             "part ktop { stock extrude(origin = [0, 0, 9], normal = [0, 0, 1], height = 6, profile = rotate(bow, 90)) }\n"
             "%s"
             "assembly { state 1 { move ktop by [0, 0, 20] %s } state 2 { move right by [60, 0, 0] } }\n",
             bow,
             both ? "  cut bot { plane origin [0, 0, -15] normal [0, 0, -1] depth 6 profile mirror(bow, [1, 1]) }" : "",
             both ? "  cut bot { plane origin [0, 0, -15] normal [0, 0, -1] depth 6 profile mirror(bow, [1, 1]) }" : "",
             both ? "part kbot { stock extrude(origin = [0, 0, -9], normal = [0, 0, -1], height = 6, profile = mirror(bow, [1, 1])) }\n" : "",
             both ? "move kbot by [0, 0, -20]" : "");
    return parse(text);
}

static void test_keyed(void **state)
{
    (void)state;
    mg_joint *j = keyed(true);
    mg_interlock_report r;
    check(j, 0, NULL, &r);
    assert_int_equal(r.nparts, 4);
    assert_int_equal(r.parts[0].nfree, 0);
    assert_int_equal(r.parts[1].nfree, 0);
    assert_false(r.parts[0].has_path);
    const mg_vec3 up = {0, 0, 1}, down = {0, 0, -1};
    assert_free_set(&r, 2, &up, 1);
    assert_free_set(&r, 3, &down, 1);
    assert_true(r.locks);
    mg_interlock_report_free(&r);
    /* keys out (state 1): the right member slides off +X only, relatively the left -X;
     * the keys are loose */
    check(j, 1, NULL, &r);
    assert_true(r.parts[2].loose && r.parts[3].loose);
    const mg_vec3 px = {1, 0, 0}, mx = {-1, 0, 0};
    assert_true(dir_of(&r, 1, px)->free && dir_of(&r, 1, px)->path);
    assert_true(dir_of(&r, 0, mx)->free);
    assert_false(r.locks); /* butt-jointed: with the keys out they also slide in y and z */
    mg_interlock_report_free(&r);
    mg_joint_free(j);

    /* one face key only: the members drop away from it */
    j = keyed(false);
    check(j, 0, NULL, &r);
    assert_false(r.locks);
    assert_true(dir_of(&r, 0, down)->free);
    assert_false(dir_of(&r, 0, up)->free);
    mg_interlock_report_free(&r);
    mg_joint_free(j);
}

static void test_bad_input(void **state)
{
    (void)state;
    mg_joint *j = peg(false, "[0, 0, 30]");
    mg_interlock_report r;
    mg_error err;
    mg_error_clear(&err);
    assert_int_equal(mg_interlock_check(j, 3, NULL, &r, &err), MG_ERR_INPUT);
    assert_non_null(strstr(err.msg, "no state 3"));
    mg_interlock_opts o;
    mg_interlock_opts_default(&o);
    o.steps[1] = 0.25;
    assert_int_equal(mg_interlock_check(j, 0, &o, &r, &err), MG_ERR_INPUT);
    assert_non_null(strstr(err.msg, "increasing"));
    mg_joint_free(j);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_peg_blind),  cmocka_unit_test(test_peg_through), cmocka_unit_test(test_peg_wrong_path),
        cmocka_unit_test(test_peg_play),   cmocka_unit_test(test_dovetail),    cmocka_unit_test(test_keyed),
        cmocka_unit_test(test_bad_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
