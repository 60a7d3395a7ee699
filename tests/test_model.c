/* The joint model: frames (the MiGumi convention), rigid placements, equality. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "testutil.h"
#include "migumi/mxg.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static void check_frame(mg_vec3 n, mg_vec3 u, mg_vec3 v)
{
    mg_frame f;
    mg_error err;
    assert_int_equal(mg_frame_from_normal((mg_vec3){1, 2, 3}, n, &f, &err), MG_OK);
    assert_near(f.u.x, u.x, 1e-15);
    assert_near(f.u.y, u.y, 1e-15);
    assert_near(f.u.z, u.z, 1e-15);
    assert_near(f.v.x, v.x, 1e-15);
    assert_near(f.v.y, v.y, 1e-15);
    assert_near(f.v.z, v.z, 1e-15);
    /* right-handed: u x v = n */
    mg_vec3 c = {f.u.y * f.v.z - f.u.z * f.v.y, f.u.z * f.v.x - f.u.x * f.v.z, f.u.x * f.v.y - f.u.y * f.v.x};
    assert_near(c.x, f.n.x, 1e-15);
    assert_near(c.y, f.n.y, 1e-15);
    assert_near(c.z, f.n.z, 1e-15);
}

/* The table of docs/mxg-language.md (from migumi-json.md §2.5). */
static void test_frame_table(void **state)
{
    (void)state;
    check_frame((mg_vec3){1, 0, 0}, (mg_vec3){0, 1, 0}, (mg_vec3){0, 0, 1});
    check_frame((mg_vec3){-1, 0, 0}, (mg_vec3){0, -1, 0}, (mg_vec3){0, 0, 1});
    check_frame((mg_vec3){0, 1, 0}, (mg_vec3){-1, 0, 0}, (mg_vec3){0, 0, 1});
    check_frame((mg_vec3){0, -1, 0}, (mg_vec3){1, 0, 0}, (mg_vec3){0, 0, 1});
    check_frame((mg_vec3){0, 0, 1}, (mg_vec3){0, -1, 0}, (mg_vec3){1, 0, 0});
    check_frame((mg_vec3){0, 0, -1}, (mg_vec3){0, 1, 0}, (mg_vec3){1, 0, 0});
    double s = sqrt(0.5);
    check_frame((mg_vec3){0, 3, 3}, (mg_vec3){-1, 0, 0}, (mg_vec3){0, -s, s});
}

static void test_frame_errors(void **state)
{
    (void)state;
    mg_frame f;
    mg_error err;
    assert_int_equal(mg_frame_from_normal((mg_vec3){0, 0, 0}, (mg_vec3){0, 0, 0}, &f, &err), MG_ERR_INPUT);
    assert_non_null(strstr(err.msg, "zero"));
    assert_int_equal(mg_frame_from_normal((mg_vec3){0, 0, 0}, (mg_vec3){NAN, 0, 1}, &f, &err), MG_ERR_INPUT);
    assert_non_null(strstr(err.msg, "NaN"));
    assert_int_equal(mg_frame_from_normal((mg_vec3){0, 0, 0}, (mg_vec3){0, INFINITY, 1}, &f, &err), MG_ERR_INPUT);
}

static void test_frame_roundtrip(void **state)
{
    (void)state;
    mg_rng rng = {42};
    for (int i = 0; i < 1000; i++) {
        mg_vec3 n = {mg_rng_uniform(&rng, -1, 1), mg_rng_uniform(&rng, -1, 1), mg_rng_uniform(&rng, -1, 1)};
        mg_frame f;
        if (mg_frame_from_normal((mg_vec3){mg_rng_uniform(&rng, -50, 50), 0, 3}, n, &f, NULL) != MG_OK)
            continue;
        double x = mg_rng_uniform(&rng, -30, 30), y = mg_rng_uniform(&rng, -30, 30), z = mg_rng_uniform(&rng, -30, 30);
        mg_vec3 l = mg_frame_to_local(&f, mg_frame_to_world(&f, x, y, z));
        assert_near(l.x, x, 1e-12);
        assert_near(l.y, y, 1e-12);
        assert_near(l.z, z, 1e-12);
    }
}

static void test_xform_compose(void **state)
{
    (void)state;
    /* rotate 90 degrees about z, then translate by (1, 2, 3) */
    mg_xform r = mg_xform_identity();
    r.rot[0][0] = 0, r.rot[0][1] = -1, r.rot[1][0] = 1, r.rot[1][1] = 0;
    mg_xform t = mg_xform_identity();
    t.t = (mg_vec3){1, 2, 3};
    mg_xform c = mg_xform_compose(&t, &r);
    mg_vec3 p = mg_xform_apply(&c, (mg_vec3){1, 0, 0});
    assert_near(p.x, 1, 1e-15);
    assert_near(p.y, 3, 1e-15);
    assert_near(p.z, 3, 1e-15);
    assert_true(mg_xform_is_identity(&(mg_xform){.rot = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}}, 0));
    assert_false(mg_xform_is_identity(&c, 1e-9));
}

static mg_joint *small_joint(void)
{
    mg_joint *j = mg_joint_new();
    j->meta.name = mg_strdup("peg");
    j->parts = calloc(1, sizeof *j->parts);
    j->nparts = 1;
    mg_part *p = &j->parts[0];
    p->name = mg_strdup("a");
    p->stock.kind = MG_STOCK_BOX;
    p->stock.max = (mg_vec3){30, 30, 30};
    p->cuts = calloc(1, sizeof *p->cuts);
    p->ncuts = 1;
    mg_cut *c = &p->cuts[0];
    c->name = mg_strdup("slot");
    mg_frame_from_normal((mg_vec3){15, 15, 30}, (mg_vec3){0, 0, 1}, &c->frame, NULL);
    c->depth = 10;
    c->radius = NAN;
    mg_vertex sq[4] = {{-5, -5, 0}, {5, -5, 0}, {5, 5, 0}, {-5, 5, 0}};
    c->profile = mg_csg_new_loop(sq, 4);
    return j;
}

static void test_joint_equal(void **state)
{
    (void)state;
    mg_joint *a = small_joint(), *b = small_joint();
    char why[256];
    assert_true(mg_joint_equal(a, b, 1e-9, why, sizeof why));
    b->parts[0].cuts[0].profile->loop.v[2].x += 1e-6;
    assert_false(mg_joint_equal(a, b, 1e-9, why, sizeof why));
    assert_non_null(strstr(why, "profile"));
    b->parts[0].cuts[0].profile->loop.v[2].x -= 1e-6;
    b->parts[0].cuts[0].depth = 11;
    assert_false(mg_joint_equal(a, b, 1e-9, why, sizeof why));
    assert_non_null(strstr(why, "depth"));
    assert_near(mg_cut_radius(a, &a->parts[0].cuts[0], NAN), MG_DEFAULT_TOOL_RADIUS, 0);
    assert_near(mg_cut_radius(a, &a->parts[0].cuts[0], 1.5), 1.5, 0);
    assert_int_equal(mg_joint_find_part(a, "a"), 0);
    assert_int_equal(mg_joint_find_part(a, "b"), -1);
    mg_joint_free(a);
    mg_joint_free(b);
}

static void test_loop_bbox_arcs(void **state)
{
    (void)state;
    /* a circle of radius 2 at (1, 1) as two half-circle arcs */
    mg_vertex c[2] = {{-1, 1, 1}, {3, 1, 1}};
    mg_loop l = {c, 2};
    mg_bbox2 b = mg_loop_bbox(&l);
    assert_near(b.minx, -1, 1e-12);
    assert_near(b.maxx, 3, 1e-12);
    assert_near(b.miny, -1, 1e-12);
    assert_near(b.maxy, 3, 1e-12);
    /* a CCW quarter-ish arc bulging outward on the right edge of a square */
    mg_vertex s[4] = {{0, 0, 0}, {2, 0, tan(MG_PI / 8)}, {2, 2, 0}, {0, 2, 0}};
    mg_loop l2 = {s, 4};
    b = mg_loop_bbox(&l2);
    mg_arc arc;
    assert_true(mg_seg_arc(s[1], s[2], &arc));
    assert_near(b.maxx, arc.c.x + arc.r, 1e-12);
    assert_near(arc.sweep, MG_PI / 2, 1e-12);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_frame_table),    cmocka_unit_test(test_frame_errors),
        cmocka_unit_test(test_frame_roundtrip), cmocka_unit_test(test_xform_compose),
        cmocka_unit_test(test_joint_equal),    cmocka_unit_test(test_loop_bbox_arcs),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
