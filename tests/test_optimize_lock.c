/* The optimiser's lock test (docs/optimize.md, "Locks"; src/optimize/lock.c):
 *  - the interlock check's verdict-only mode, which the optimiser runs, gives the same
 *    verdict as the full check (`check --interlock`) part by part, and the same free
 *    set on every direction it tries, on designs and on milled results, locking or not;
 *  - tests/data/lock-hook.mxg, a foot under an overhang that only the small bit mills:
 *    with one bit the result fits but does not lock, and the report names the free part,
 *    a direction the full check finds free on the output and the cuts the bit cannot
 *    follow; with a second bit the optimiser keeps working until the result locks (the
 *    plain attempt already fits: without the lock requirement it would stop there);
 *  - the verdict in the report is the full check's on the written result;
 *  - joints/okkake-daisen-tsugi.mxg, whose hook is as large as the bit, fits and locks
 *    with one bit. */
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

#define R_BIT 3.175
#define R_SMALL 1.5875

static void interlock(const mg_joint *j, bool verdict_only, mg_interlock_report *r)
{
    mg_interlock_opts o;
    mg_interlock_opts_default(&o);
    o.verdict_only = verdict_only;
    mg_error err;
    mg_error_clear(&err);
    assert_ok(mg_interlock_check(j, 0.0, &o, r, &err), &err);
}

static double dot(mg_vec3 a, mg_vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

/* the verdict-only report q agrees with the full report f */
static void assert_same_verdict(const mg_joint *j, const mg_interlock_report *f, const mg_interlock_report *q)
{
    assert_int_equal(f->locks, q->locks);
    assert_int_equal(f->nparts, q->nparts);
    for (size_t i = 0; i < f->nparts; i++) {
        const mg_interlock_part *a = &f->parts[i], *b = &q->parts[i];
        if (a->locked != b->locked)
            fprintf(stderr, "%s: locked %d (full) vs %d (verdict only)\n", j->parts[i].name, a->locked, b->locked);
        assert_int_equal(a->locked, b->locked);
        assert_int_equal(a->ndirs, b->ndirs);
        for (size_t k = 0; k < a->ndirs; k++) {
            assert_true(dot(a->dirs[k].d, b->dirs[k].d) > 0.9999);
            if (b->dirs[k].skipped) { /* only a direction its path allows */
                assert_true(b->dirs[k].path || b->dirs[k].reverse);
                continue;
            }
            if (a->dirs[k].free != b->dirs[k].free)
                fprintf(stderr, "%s (%g, %g, %g): free %d (full) vs %d\n", j->parts[i].name, a->dirs[k].d.x,
                        a->dirs[k].d.y, a->dirs[k].d.z, a->dirs[k].free, b->dirs[k].free);
            assert_int_equal(a->dirs[k].free, b->dirs[k].free);
        }
    }
}

static void check_agreement(const mg_joint *j, bool want_locks)
{
    mg_interlock_report f, q;
    interlock(j, false, &f);
    interlock(j, true, &q);
    assert_int_equal(f.locks, want_locks);
    assert_same_verdict(j, &f, &q);
    mg_interlock_report_free(&f);
    mg_interlock_report_free(&q);
}

static mg_joint *optimise(const mg_joint *j, const double *bits, size_t nbits, mg_joint_opt_report *rep)
{
    mg_opt_options o;
    mg_opt_options_default(&o);
    o.bits = bits;
    o.nbits = nbits;
    mg_joint *out = NULL;
    mg_error err;
    mg_error_clear(&err);
    assert_ok(mg_joint_optimize(j, R_BIT, MG_OPT_FLIP, &o, &out, rep, &err), &err);
    assert_non_null(out);
    return out;
}

static void test_verdict_only_agrees(void **state)
{
    (void)state;
    mg_joint *hook = mg_test_load_joint("tests/data/lock-hook.mxg");
    check_agreement(hook, true);
    mg_joint_opt_report rep;
    mg_joint *out = optimise(hook, NULL, 0, &rep);
    check_agreement(out, false); /* the milled hook: lost, free parts */
    mg_joint_free(out);
    mg_joint_free(hook);
    mg_joint *ari = mg_test_load_joint("joints/ari-tsugi.mxg");
    check_agreement(ari, true);
    mg_joint_free(ari);
}

/* One bit: the result fits, the design locks, the result does not; the report says who
 * is free along what, and the full check on the output agrees. */
static void test_hook_lost_with_one_bit(void **state)
{
    (void)state;
    mg_joint *hook = mg_test_load_joint("tests/data/lock-hook.mxg");
    mg_joint_opt_report rep;
    mg_joint *out = optimise(hook, NULL, 0, &rep);
    assert_true(rep.fits);
    assert_true(rep.lock_checked && rep.design_locks);
    assert_false(rep.locks);
    printf("reason: %s\n", rep.lock_reason);
    assert_string_equal(out->parts[rep.lock_part].name, "slider");
    assert_non_null(strstr(rep.lock_reason, "slider is free along"));
    assert_non_null(strstr(rep.lock_reason, "base.slot"));
    assert_non_null(strstr(rep.lock_reason, "--bits"));
    mg_interlock_report f;
    interlock(out, false, &f);
    assert_false(f.locks);
    assert_false(f.parts[rep.lock_part].locked);
    bool named_free = false;
    const mg_interlock_part *p = &f.parts[rep.lock_part];
    for (size_t k = 0; k < p->ndirs; k++)
        if (p->dirs[k].free && !p->dirs[k].path && !p->dirs[k].reverse && dot(p->dirs[k].d, rep.lock_dir) > 0.9999)
            named_free = true;
    assert_true(named_free); /* the direction the report names is one the full check finds free */
    /* the foot is what held it: in the design, +Z is blocked for the slider */
    assert_true(rep.lock_dir.z > 0.5);
    mg_interlock_report_free(&f);
    mg_joint_free(out);
    mg_joint_free(hook);
}

/* With a second bit the optimiser does not stop at the first attempt that fits: it gives
 * the small bit to the slot whose rounding freed the slider, and the result locks. */
static void test_hook_kept_with_small_bit(void **state)
{
    (void)state;
    mg_joint *hook = mg_test_load_joint("tests/data/lock-hook.mxg");
    const double bits[1] = {R_SMALL};
    mg_joint_opt_report rep;
    mg_joint *out = optimise(hook, bits, 1, &rep);
    assert_true(rep.fits);
    assert_true(rep.lock_checked && rep.design_locks && rep.locks);
    assert_string_equal(rep.lock_reason, "");
    assert_true(rep.bit_changes >= 1);
    const mg_part *base = &out->parts[1];
    assert_string_equal(base->name, "base");
    assert_near(mg_cut_radius(out, &base->cuts[0], R_BIT), R_SMALL, 1e-12);
    mg_interlock_report f;
    interlock(out, false, &f);
    assert_true(f.locks);
    mg_interlock_report_free(&f);
    mg_error err;
    mg_error_clear(&err);
    mg_assembly_report as;
    assert_ok(mg_assembly_check(out, NULL, &as, &err), &err);
    assert_true(as.ok);
    mg_joint_free(out);
    mg_joint_free(hook);
}

/* The remodelled okkake-daisen-tsugi (joints-notes.md, #12): its hook survives the one
 * bit, so the optimised joint fits and locks, as the full check on it says. */
static void test_okkake_locks_with_one_bit(void **state)
{
    (void)state;
    mg_joint *ok = mg_test_load_joint("joints/okkake-daisen-tsugi.mxg");
    mg_joint_opt_report rep;
    mg_joint *out = optimise(ok, NULL, 0, &rep);
    if (!rep.locks)
        fprintf(stderr, "okkake: %s\n", rep.lock_reason);
    assert_true(rep.fits && rep.lock_checked && rep.design_locks && rep.locks);
    assert_int_equal(rep.bit_changes, 0);
    mg_interlock_report f;
    interlock(out, false, &f);
    assert_true(f.locks);
    mg_interlock_report_free(&f);
    mg_joint_free(out);
    mg_joint_free(ok);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_verdict_only_agrees),
        cmocka_unit_test(test_hook_lost_with_one_bit),
        cmocka_unit_test(test_hook_kept_with_small_bit),
        cmocka_unit_test(test_okkake_locks_with_one_bit),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
