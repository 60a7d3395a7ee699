/* The projection of a rejected step (mg_slice_rebuild_path, issue #15): a mill path with a
 * fold-prone sliver segment, a spike and extra collinear vertices is rebuilt from the region
 * it removes. The rebuilt path must be valid (the optimiser's safeguard), have no segment
 * shorter than 0.05 r, and remove exactly the same material inside the part (the XOR of
 * the two dilations, clipped to the part, has no area), while it may reach into the air
 * where the design does. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "migumi/optimize.h"

#define R_TOOL 3.175

static void add_poly(mg_shape *s, const double *xy, size_t n)
{
    mg_loop l = {0};
    assert_int_equal(mg_loop_init(&l, n, NULL), MG_OK);
    for (size_t i = 0; i < n; i++)
        l.v[i] = (mg_vertex){xy[2 * i], xy[2 * i + 1], 0.0};
    assert_int_equal(mg_shape_add_loop(s, &l, NULL), MG_OK);
    mg_loop_free(&l);
}

/* one part, a 30 x 30 block; its cut's design is a 12 wide slot open to the top face
 * (it runs 5 mm into the air above y = 15) */
static void slot_problem(mg_slice_problem *p, const double *path, size_t n)
{
    memset(p, 0, sizeof *p);
    p->nparts = 1;
    p->parts = calloc(1, sizeof *p->parts);
    p->ncuts = 1;
    p->cuts = calloc(1, sizeof *p->cuts);
    assert_non_null(p->parts);
    assert_non_null(p->cuts);
    p->weight = 1.0;
    const double block[] = {-15, -15, 15, -15, 15, 15, -15, 15};
    add_poly(&p->parts[0].fixed, block, 4);
    const double slot[] = {-6, 0, 6, 0, 6, 20, -6, 20};
    add_poly(&p->cuts[0].design, slot, 4);
    add_poly(&p->cuts[0].path, path, n);
    p->cuts[0].part = 0;
    p->cuts[0].radius = R_TOOL;
}

static double removed_xor_in_part(const mg_slice_problem *p, const mg_shape *g1)
{
    mg_shape d0 = {0}, d1 = {0}, x = {0}, in = {0};
    assert_int_equal(mg_shape_dilate(&p->cuts[0].path, R_TOOL, &d0, NULL), MG_OK);
    assert_int_equal(mg_shape_dilate(g1, R_TOOL, &d1, NULL), MG_OK);
    assert_int_equal(mg_shape_boolean(&d0, &d1, MG_BOOL_XOR, &x, NULL), MG_OK);
    assert_int_equal(mg_shape_boolean(&x, &p->parts[0].fixed, MG_BOOL_INTERSECTION, &in, NULL), MG_OK);
    double a = mg_shape_area(&in);
    mg_shape_free(&d0);
    mg_shape_free(&d1);
    mg_shape_free(&x);
    mg_shape_free(&in);
    return a;
}

static void test_rebuild_sliver(void **state)
{
    (void)state;
    /* the MO path of the slot's bottom (erode at r) with extra vertices on the bottom edge,
     * a 0.001 mm sliver and a 0.02 mm wide spike 0.5 mm tall on the top edge */
    const double r = R_TOOL;
    const double path[] = {-6 + r, r,       0, r,       0.001, r,          6 - r, r,
                           6 - r, 14,       0.01, 14,   0.0, 14.5,         -0.01, 14,
                           -6 + r, 14};
    mg_slice_problem p;
    slot_problem(&p, path, 9);
    mg_shape g = {0};
    assert_int_equal(mg_slice_rebuild_path(&p, 0, r, &g, NULL), MG_OK);
    assert_true(g.n >= 1);
    /* the same material inside the part */
    double xa = removed_xor_in_part(&p, &g);
    assert_true(xa < 1e-6);
    /* no short segment, and a valid path for the optimiser's safeguard */
    for (size_t l = 0; l < g.n; l++)
        for (size_t i = 0; i < g.loops[l].n; i++) {
            mg_vertex a = g.loops[l].v[i], b = g.loops[l].v[(i + 1) % g.loops[l].n];
            assert_true(hypot(b.x - a.x, b.y - a.y) >= 0.05 * r - 1e-9);
        }
    mg_slice_cut keep = p.cuts[0];
    p.cuts[0].path = g;
    assert_true(mg_slice_paths_valid(&p, 1e-4 * r));
    /* the path reaches into the air above the block, where the design does: its top is
     * at 15 + 5 - r or above (the slot's open end), not at 14 */
    mg_bbox2 bb = mg_shape_bbox(&g);
    assert_true(bb.maxy > 15.0);
    assert_true(bb.maxy <= 20.0 + 1e-9);
    p.cuts[0].path = keep.path;
    mg_shape_free(&g);
    mg_slice_problem_free(&p);
}

static void test_rebuild_bad_input(void **state)
{
    (void)state;
    const double path[] = {-2, 4, 2, 4, 2, 8, -2, 8};
    mg_slice_problem p;
    slot_problem(&p, path, 4);
    mg_shape g = {0};
    mg_error err;
    assert_int_equal(mg_slice_rebuild_path(&p, 3, R_TOOL, &g, &err), MG_ERR_INPUT);
    assert_int_equal(mg_slice_rebuild_path(&p, 0, -1.0, &g, &err), MG_ERR_INPUT);
    assert_int_equal(g.n, 0);
    mg_slice_problem_free(&p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_rebuild_sliver), cmocka_unit_test(test_rebuild_bad_input)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
