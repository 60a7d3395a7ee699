/* cam on the bundled joints: every joint plans without error with the default 1/4" bit
 * or is refused naming a cut deeper than its flute length (and then plans with the
 * long-reach preset); the programs read back (header frame, moves) keep every bit
 * position out of the part as the evaluator computes it; identical bytes twice. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "testutil.h"

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "migumi/cam.h"
#include "migumi/optimize.h"
#include "migumi/vec.h"

#include "test_cam_gcode.h"

typedef struct loaded {
    mg_joint *j;
    mg_eval *e;
    mg_cam_job job;
    mg_status st;
    mg_error err;
} loaded;

static void plan(const char *name, const char *preset, loaded *l)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/joints/%s", MG_SOURCE_DIR, name);
    memset(l, 0, sizeof *l);
    assert_int_equal(mg_mxg_load(path, NULL, 0, &l->j, &l->err), MG_OK);
    assert_int_equal(mg_eval_new(l->j, NAN, MG_CUTS_AS_WRITTEN, 0, &l->e, &l->err), MG_OK);
    mg_cam_opts o = mg_cam_opts_default();
    if (preset)
        assert_int_equal(mg_cam_tool_preset(preset, &o.tool, NULL), MG_OK);
    l->st = mg_cam_build(l->e, &o, NULL, NULL, &l->job, &l->err);
}

static void unload(loaded *l)
{
    mg_cam_job_free(&l->job);
    mg_eval_free(l->e);
    mg_joint_free(l->j);
}

/* Read each program back: the bit (its bottom disk at 0.97 r, just above the tip) never
 * reaches more than 1e-4 mm into the part (touching a face is not cutting it); the header's frame is right-handed with n the setup's direction. */
static void check_programs(const loaded *l, size_t *moves_checked)
{
    for (size_t i = 0; i < l->job.nsetups; i++) {
        const mg_cam_setup *s = &l->job.setups[i];
        const mg_eval_part *p = &l->e->parts[s->part];
        mg_buf b = {0};
        assert_int_equal(mg_cam_setup_program(&l->job, s, &b, NULL), MG_OK);
        mg_buf_append(&b, "", 1);
        gsetup g;
        assert_true(read_setup_line(b.data, &g));
        assert_int_equal(g.setup, s->number);
        mg_vec3 O = {g.o[0], g.o[1], g.o[2]}, U = {g.u[0], g.u[1], g.u[2]}, V = {g.v[0], g.v[1], g.v[2]},
                N = {g.n[0], g.n[1], g.n[2]};
        assert_near(mg_v3_dot(mg_v3_cross(U, V), N), 1, 1e-5);
        assert_near(mg_v3_dot(N, s->frame.n), 1, 1e-5);
        gprog gp;
        read_gcode(b.data, &gp);
        assert_true(gp.g21 && gp.g90 && gp.g91_1 && gp.m3 && gp.m5 && gp.end);
        for (size_t k = 0; k < gp.n; k++) {
            double pts[16][3];
            size_t np = move_points(&gp.m[k], pts, 16);
            for (size_t q = 0; q < np; q += 4) {
                for (int a = 0; a < 8; a++) {
                    double th = a * MG_PI / 4, rr = 0.97 * g.radius;
                    double x = pts[q][0] + rr * cos(th), y = pts[q][1] + rr * sin(th), z = pts[q][2] + 1e-3;
                    mg_vec3 P = mg_v3_add(O, mg_v3_add(mg_v3_scale(U, x), mg_v3_add(mg_v3_scale(V, y), mg_v3_scale(N, z))));
                    if (mg_eval_part_contains_local(p, P) && mg_eval_part_sdf_local(p, P, NULL) < -1e-4)
                        fail_msg("part %s setup %d move %zu (G%d from %.4f,%.4f,%.4f): the bit at (%.4f, %.4f, %.4f) cuts into the part", g.part,
                                 g.setup, k, gp.m[k].g, gp.m[k].x0, gp.m[k].y0, gp.m[k].z0, pts[q][0], pts[q][1], pts[q][2]);
                }
                (*moves_checked)++;
            }
        }
        free(gp.m);
        mg_buf_free(&b);
    }
}

static void test_bit_stays_out_of_parts(void **state)
{
    (void)state;
    const char *names[] = {"ari-tsugi.mxg", "koshikake-ari-tsugi.mxg", "kama-hozo-kumi.mxg",
                           "uwaba-tome-toshi-hozo-tsugi.mxg", "ken-tome-hozo-tsugi.mxg"};
    for (size_t i = 0; i < sizeof names / sizeof *names; i++) {
        loaded l;
        plan(names[i], NULL, &l);
        assert_int_equal(l.st, MG_OK);
        size_t checked = 0;
        check_programs(&l, &checked);
        assert_true(checked > 100);
        unload(&l);
    }
}

/* Optimised joints (as `migumi optimize -r 3.175` writes them): planned, and the bit
 * read back from the programs stays out of the optimised parts. */
static void test_optimised_joints(void **state)
{
    (void)state;
    const char *names[] = {"koshikake-ari-tsugi.mxg", "uwaba-tome-toshi-hozo-tsugi.mxg"};
    for (size_t i = 0; i < 2; i++) {
        char path[1024];
        snprintf(path, sizeof path, "%s/joints/%s", MG_SOURCE_DIR, names[i]);
        loaded l;
        memset(&l, 0, sizeof l);
        mg_joint *src = NULL;
        assert_int_equal(mg_mxg_load(path, NULL, 0, &src, &l.err), MG_OK);
        assert_int_equal(mg_joint_optimize(src, 3.175, MG_OPT_FLIP, NULL, &l.j, NULL, &l.err), MG_OK);
        mg_joint_free(src);
        assert_int_equal(mg_eval_new(l.j, NAN, MG_CUTS_AS_WRITTEN, 0, &l.e, &l.err), MG_OK);
        mg_cam_opts o = mg_cam_opts_default();
        l.st = mg_cam_build(l.e, &o, NULL, NULL, &l.job, &l.err);
        if (l.st != MG_OK)
            fail_msg("%s: %s", names[i], l.err.msg);
        size_t checked = 0;
        check_programs(&l, &checked);
        assert_true(checked > 100);
        unload(&l);
    }
}

static bool ends_with(const char *s, const char *t)
{
    size_t a = strlen(s), b = strlen(t);
    return a >= b && !strcmp(s + a - b, t);
}

static void test_every_joint(void **state)
{
    (void)state;
    char dir[1024];
    snprintf(dir, sizeof dir, "%s/joints", MG_SOURCE_DIR);
    DIR *d = opendir(dir);
    assert_non_null(d);
    int ok = 0, refused = 0, unreachable = 0;
    struct dirent *de;
    while ((de = readdir(d))) {
        if (!ends_with(de->d_name, ".mxg"))
            continue;
        loaded l;
        plan(de->d_name, NULL, &l);
        if (l.st != MG_OK) {
            /* The only refusal: a cut deeper than the flute, named. */
            assert_int_equal(l.st, MG_ERR_INPUT);
            assert_non_null(strstr(l.err.msg, "flute length"));
            assert_non_null(strstr(l.err.msg, " cut "));
            assert_true(l.err.line > 0);
            refused++;
            unload(&l);
            plan(de->d_name, "upcut-1/4-long", &l);
            if (l.st != MG_OK) {
                /* deeper than any stock router bit reaches: still a refusal naming the cut
                 * (no joint of the dataset since kanawa-tsugi's blind slots are cut from the
                 * bottom face, issue #16; the old ones were 106 mm down the member) */
                if (l.st != MG_ERR_INPUT || !strstr(l.err.msg, "flute length") || !strstr(l.err.msg, " cut "))
                    fail_msg("%s: %s", de->d_name, l.err.msg);
                unreachable++;
                unload(&l);
                continue;
            }
        } else {
            ok++;
        }
        assert_true(l.job.nsetups >= 1);
        for (size_t i = 0; i < l.job.nsetups; i++) {
            const mg_cam_setup *s = &l.job.setups[i];
            for (size_t c = 0; c < s->ncuts; c++) {
                assert_true(s->cuts[c].zfloor < s->cuts[c].ztop);
                assert_true(s->cuts[c].ztop <= 0);
                assert_true(s->cuts[c].ztop - s->cuts[c].zfloor <= l.job.opts.tool.flute_length + 1e-9);
            }
        }
        unload(&l);
    }
    closedir(d);
    assert_true(ok >= 20);
    assert_int_equal(unreachable, 0);
    fprintf(stderr, "%d joints planned, %d refused with the 1/4\" bit (%d of them planned with the long one)\n", ok,
            refused, refused - unreachable);
}

static void test_deterministic_and_refusal(void **state)
{
    (void)state;
    loaded a, b;
    plan("koshikake-ari-tsugi.mxg", NULL, &a);
    plan("koshikake-ari-tsugi.mxg", NULL, &b);
    assert_int_equal(a.st, MG_OK);
    assert_int_equal(a.job.nsetups, b.job.nsetups);
    for (size_t i = 0; i < a.job.nsetups; i++) {
        mg_buf x = {0}, y = {0};
        assert_int_equal(mg_cam_setup_program(&a.job, &a.job.setups[i], &x, NULL), MG_OK);
        assert_int_equal(mg_cam_setup_program(&b.job, &b.job.setups[i], &y, NULL), MG_OK);
        assert_int_equal(x.len, y.len);
        assert_memory_equal(x.data, y.data, x.len);
        mg_buf_free(&x);
        mg_buf_free(&y);
    }
    unload(&a);
    unload(&b);
    loaded r;
    /* Through-cuts stop the allowance past the far face: ari-tsugi's socket at -30.5. */
    plan("ari-tsugi.mxg", NULL, &r);
    assert_int_equal(r.st, MG_OK);
    bool socket = false;
    for (size_t i = 0; i < r.job.nsetups; i++)
        for (size_t c = 0; c < r.job.setups[i].ncuts; c++)
            if (!strcmp(r.job.setups[i].cuts[c].name, "socket")) {
                socket = true;
                assert_true(r.job.setups[i].cuts[c].through);
                assert_near(r.job.setups[i].cuts[c].zfloor, -30.5, 1e-9);
            }
    assert_true(socket);
    unload(&r);
    plan("shingiri-daimochi-tsugi.mxg", NULL, &r);
    assert_int_equal(r.st, MG_ERR_INPUT);
    assert_non_null(strstr(r.err.msg, "part post cut pin_hole: 40.500 mm deep"));
    unload(&r);
    /* An oblique setup says so: the jig's tilt. */
    plan("uwaba-tome-toshi-hozo-tsugi.mxg", NULL, &r);
    assert_int_equal(r.st, MG_OK);
    bool oblique = false;
    for (size_t i = 0; i < r.job.nsetups; i++)
        oblique |= r.job.setups[i].oblique && strstr(r.job.setups[i].orientation, "tilted 45.00 deg") != NULL;
    assert_true(oblique);
    unload(&r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bit_stays_out_of_parts),
        cmocka_unit_test(test_every_joint),
        cmocka_unit_test(test_optimised_joints),
        cmocka_unit_test(test_deterministic_and_refusal),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
