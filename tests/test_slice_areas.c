/* The slice's violation areas (mg_slice_violation: overlap = area held by two or more
 * parts, gap = area of the design union held by none, on a grid of cell centres) against
 * an independent evaluation with the kernel's point queries: a part holds x when x is in
 * its fixed region (mg_shape_contains) and outside every one of its cuts' dilated paths
 * (mg_shape_sdf(path, x) > r); its design holds x when x is in its fixed region and in
 * none of its design cuts. Random three-part slices with arcs (paths are kernel erosions
 * of random designs, at radii other than the cut's, so the dilations are not the
 * designs) and cuts that stick out of the parts. The optimiser's fast sign tests (safe
 * boxes, early exits) must give the same areas cell for cell. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "migumi/optimize.h"
#include "testutil.h"

#define R_TOOL 3.175
#define CELL 0.25

static void add_rect(mg_shape *s, double x0, double y0, double x1, double y1)
{
    mg_loop l = {0};
    assert_int_equal(mg_loop_init(&l, 4, NULL), MG_OK);
    l.v[0] = (mg_vertex){x0, y0, 0.0};
    l.v[1] = (mg_vertex){x1, y0, 0.0};
    l.v[2] = (mg_vertex){x1, y1, 0.0};
    l.v[3] = (mg_vertex){x0, y1, 0.0};
    mg_shape r = {0};
    assert_int_equal(mg_shape_from_loops(&l, 1, &r, NULL), MG_OK);
    mg_loop_free(&l);
    if (s->n == 0) {
        *s = r;
        return;
    }
    assert_int_equal(mg_shape_boolean_into(s, &r, MG_BOOL_UNION, NULL), MG_OK);
    mg_shape_free(&r);
}

/* a random design: two or three overlapping rectangles around (cx, cy) */
static void random_design(mg_rng *g, double cx, double cy, mg_shape *s)
{
    int n = 2 + (int)(mg_rng_next(g) % 2);
    for (int k = 0; k < n; k++) {
        double x = cx + mg_rng_uniform(g, -6, 6), y = cy + mg_rng_uniform(g, -6, 6);
        add_rect(s, x - mg_rng_uniform(g, 4, 9), y - mg_rng_uniform(g, 4, 9), x + mg_rng_uniform(g, 4, 9),
                 y + mg_rng_uniform(g, 4, 9));
    }
}

static void random_problem(mg_rng *g, mg_slice_problem *p)
{
    memset(p, 0, sizeof *p);
    p->nparts = 3;
    p->ncuts = 4;
    p->weight = 1.0;
    p->parts = calloc(p->nparts, sizeof *p->parts);
    p->cuts = calloc(p->ncuts, sizeof *p->cuts);
    assert_non_null(p->parts);
    assert_non_null(p->cuts);
    add_rect(&p->parts[0].fixed, -20, -20, 5, 20);
    add_rect(&p->parts[1].fixed, -5, -20, 20, 20);
    add_rect(&p->parts[2].fixed, -20, 8, 20, 25);
    for (size_t i = 0; i < p->ncuts; i++) {
        mg_slice_cut *c = &p->cuts[i];
        c->part = i % p->nparts;
        c->radius = R_TOOL * mg_rng_uniform(g, 0.6, 1.2);
        random_design(g, mg_rng_uniform(g, -10, 10), mg_rng_uniform(g, -10, 15), &c->design);
        assert_int_equal(mg_shape_erode(&c->design, R_TOOL * mg_rng_uniform(g, 0.4, 1.1), &c->path, NULL), MG_OK);
    }
}

static void reference(const mg_slice_problem *p, double *ov, double *gp)
{
    mg_bbox2 bb = {HUGE_VAL, HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    for (size_t a = 0; a < p->nparts; a++) {
        mg_bbox2 b = mg_shape_bbox(&p->parts[a].fixed);
        bb.minx = fmin(bb.minx, b.minx);
        bb.miny = fmin(bb.miny, b.miny);
        bb.maxx = fmax(bb.maxx, b.maxx);
        bb.maxy = fmax(bb.maxy, b.maxy);
    }
    long nx = (long)ceil((bb.maxx - bb.minx) / CELL), ny = (long)ceil((bb.maxy - bb.miny) / CELL);
    long nov = 0, ngp = 0;
    for (long iy = 0; iy < ny; iy++)
        for (long ix = 0; ix < nx; ix++) {
            mg_vec2 x = {bb.minx + ((double)ix + 0.5) * CELL, bb.miny + ((double)iy + 0.5) * CELL};
            int held = 0;
            bool design = false;
            for (size_t a = 0; a < p->nparts; a++) {
                bool in = mg_shape_contains(&p->parts[a].fixed, x), h = in, d = in;
                for (size_t j = 0; j < p->ncuts; j++) {
                    if (p->cuts[j].part != a)
                        continue;
                    if (p->cuts[j].path.n && mg_shape_sdf(&p->cuts[j].path, x, NULL) <= p->cuts[j].radius)
                        h = false;
                    if (mg_shape_contains(&p->cuts[j].design, x))
                        d = false;
                }
                held += h;
                design = design || d;
            }
            nov += held >= 2;
            ngp += held == 0 && design;
        }
    *ov = (double)nov * CELL * CELL;
    *gp = (double)ngp * CELL * CELL;
}

static void test_areas_match_kernel(void **state)
{
    (void)state;
    mg_rng g = {0x5eed1234u};
    double tot_ov = 0.0, tot_gp = 0.0;
    for (int trial = 0; trial < 12; trial++) {
        mg_slice_problem p;
        random_problem(&g, &p);
        double ov = 0, gp = 0, rov = 0, rgp = 0;
        mg_error err;
        assert_ok(mg_slice_violation(&p, CELL, &ov, &gp, &err), &err);
        reference(&p, &rov, &rgp);
        assert_near(ov, rov, 1e-9 * (1.0 + rov));
        assert_near(gp, rgp, 1e-9 * (1.0 + rgp));
        tot_ov += ov;
        tot_gp += gp;
        mg_slice_problem_free(&p);
    }
    print_message("12 random slices: overlap %.2f mm^2, gap %.2f mm^2 in all, equal to the kernel's\n", tot_ov,
                  tot_gp);
    assert_true(tot_ov > 10.0 && tot_gp > 10.0); /* the cases exercise both */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_areas_match_kernel),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
