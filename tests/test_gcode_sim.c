/* Cutting simulation: removed volumes of hand-written G-code (tests/data/gcode/good)
 * against closed forms at 0.1 mm, a deliberate gouge found where it is, the checks on
 * rapids and plunges, thread-count independence. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include "testutil.h"

#include "migumi/eval.h"
#include "migumi/gcode.h"
#include "migumi/mxg.h"
#include "migumi/solid.h"
#include "migumi/vec.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define R 3.175
#define TOP 20.0

static const mg_vec3 LO = {0, 0, 0}, HI = {50, 50, TOP};

/* Box stock [LO, HI]. */
static mg_status box_fn(void *ctx, mg_vec3 p0, mg_vec3 d, double t0, double t1, mg_ivals *out, mg_error *err)
{
    (void)ctx;
    (void)p0;
    int k = d.x != 0 ? 0 : d.y != 0 ? 1 : 2;
    return mg_ivals_push(out, fmax(t0, mg_v3_get(LO, k)), fmin(t1, mg_v3_get(HI, k)), err);
}

static mg_gcode *load(const char *name)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/tests/data/gcode/good/%s", MG_SOURCE_DIR, name);
    mg_gcode *g = NULL;
    mg_error err;
    mg_error_clear(&err);
    mg_gcode_opts o = mg_gcode_opts_default();
    mg_status st = mg_gcode_load(path, &o, &g, NULL, &err);
    if (st != MG_OK)
        fail_msg("%s: %s", path, err.msg);
    assert_true(g->have_setup);
    return g;
}

static mg_sim *simulate(const char *name, int threads, mg_sim_report *rep)
{
    mg_gcode *g = load(name);
    mg_sim_opts o = mg_sim_opts_default();
    o.tool_radius = R;
    o.threads = threads;
    o.plunge_feed = isfinite(g->setup.plunge_feed) ? g->setup.plunge_feed : NAN;
    mg_sim *s = NULL;
    mg_error err;
    mg_error_clear(&err);
    if (mg_sim_new(LO, HI, &o, box_fn, NULL, &s, &err) != MG_OK)
        fail_msg("sim_new: %s", err.msg);
    memset(rep, 0, sizeof *rep);
    if (mg_sim_run(s, g, &g->setup, rep, &err) != MG_OK)
        fail_msg("sim_run: %s", err.msg);
    mg_gcode_free(g);
    return s;
}

static void check_removed(const char *name, double expect)
{
    mg_sim_report rep;
    mg_sim *s = simulate(name, 0, &rep);
    double removed = mg_sim_stock_volume(s) - mg_sim_volume(s);
    double rel = fabs(removed - expect) / expect;
    print_message("%s: removed %.3f mm^3, closed form %.3f, error %.4f%%, %zu dexel-moves\n", name, removed,
                  expect, 100 * rel, rep.dexel_moves);
    assert_near(mg_sim_stock_volume(s), 50.0 * 50.0 * TOP, 1e-6);
    if (rel > 0.002)
        fail_msg("%s: removed %.4f, expected %.4f (%.3f%% off, limit 0.2%%)", name, removed, expect, 100 * rel);
    assert_int_equal(rep.rapid_in_material.count, 0);
    mg_sim_free(s);
}

static void test_square_pocket(void **st)
{
    (void)st;
    double w = 30 + 2 * R;
    check_removed("square_pocket.nc", (w * w - (4 - MG_PI) * R * R) * 5.0);
}

static void test_circle_ij(void **st)
{
    (void)st;
    check_removed("circle_ij.nc", MG_PI * (15 + R) * (15 + R) * 4.0);
}

static void test_circle_r(void **st)
{
    (void)st;
    check_removed("circle_r.nc", MG_PI * (15 + R) * (15 + R) * 4.0);
}

static void test_g91_slot(void **st)
{
    (void)st;
    check_removed("g91_slot.nc", (2 * R * 50 + MG_PI * R * R - R * R * (1 - MG_PI / 4)) * 3.0);
}

static void test_g20_slot(void **st)
{
    (void)st;
    check_removed("g20_slot.nc", (2 * R * 25.4 + MG_PI * R * R) * 3.175);
}

/* The G18 half circle: depth under (x, y) is that of the deepest tool point within r,
 * 15 sin(theta) at the arc point nearest X25 among those within the tool's reach. */
static double g18_depth(double x, double y)
{
    double dy = y - 25;
    if (fabs(dy) > R)
        return 0;
    double w = sqrt(R * R - dy * dy), u = fmax(0.0, fabs(x - 25) - w);
    return u >= 15 ? 0 : 15 * sqrt(1 - (u / 15) * (u / 15));
}

static void test_g18_arc(void **st)
{
    (void)st;
    /* Midpoint quadrature, 4 um cells: an oracle independent of the dexels. */
    double h = 0.004, v = 0;
    for (double x = 5 + h / 2; x < 45; x += h)
        for (double y = 25 - R + h / 2; y < 25 + R; y += h)
            v += g18_depth(x, y);
    check_removed("g18_arc.nc", v * h * h);
}

/* The circle pocket on a face tilted 10 degrees about X (rays along Y and Z oblique to
 * the bit, in vertical planes that share their shadows: prisms, ramps, helices) and
 * turned 30 degrees about the bit (rays across it at an angle; with both, oblique rays
 * solved one by one): a cylinder of radius 15 + r with its axis 4 mm deep under the top
 * plane, cut off by it: pi (15 + r)^2 4 either way. */
static double tilted_removed(const char *name, double tilt, double turn)
{
    mg_gcode *g = load(name);
    mg_gc_setup su = g->setup;
    double ct = cos(tilt), st = sin(tilt), cz = cos(turn), sz = sin(turn);
    mg_vec3 u0 = mg_v3(1, 0, 0), v0 = mg_v3(0, ct, st);
    su.u = mg_v3_add(mg_v3_scale(u0, cz), mg_v3_scale(v0, sz));
    su.v = mg_v3_sub(mg_v3_scale(v0, cz), mg_v3_scale(u0, sz));
    su.n = mg_v3_cross(su.u, su.v);
    /* machine (25, 25, 0), the pocket's axis on the top face, goes to (25, 25, 20) */
    su.origin = mg_v3_sub(mg_v3(25, 25, TOP), mg_v3_add(mg_v3_scale(su.u, 25), mg_v3_scale(su.v, 25)));
    mg_sim_opts o = mg_sim_opts_default();
    o.tool_radius = R;
    mg_sim *s = NULL;
    mg_error err;
    mg_error_clear(&err);
    assert_int_equal(mg_sim_new(LO, HI, &o, box_fn, NULL, &s, &err), MG_OK);
    mg_sim_report rep;
    memset(&rep, 0, sizeof rep);
    if (mg_sim_run(s, g, &su, &rep, &err) != MG_OK)
        fail_msg("%s", err.msg);
    double removed = mg_sim_stock_volume(s) - mg_sim_volume(s);
    mg_sim_free(s);
    mg_gcode_free(g);
    return removed;
}

static void test_tilted_setups(void **st)
{
    (void)st;
    double expect = MG_PI * (15 + R) * (15 + R) * 4.0;
    double a = tilted_removed("circle_ij.nc", 10 * MG_PI / 180, 0),
           b = tilted_removed("circle_ij.nc", 0, 30 * MG_PI / 180),
           c = tilted_removed("circle_ij.nc", 10 * MG_PI / 180, 30 * MG_PI / 180);
    print_message("tilted: %.3f, turned: %.3f, both: %.3f, closed form %.3f\n", a, b, c, expect);
    assert_near(a, expect, 0.002 * expect);
    assert_near(b, expect, 0.002 * expect);
    assert_near(c, expect, 0.002 * expect);
}

/* The same pocket entered by a ramp and a helix (circle_helix.nc), which stay inside it:
 * the same volume, flat and on the tilted faces. */
static void test_tilted_ramp_helix(void **st)
{
    (void)st;
    double expect = MG_PI * (15 + R) * (15 + R) * 4.0;
    check_removed("circle_helix.nc", expect);
    double a = tilted_removed("circle_helix.nc", 10 * MG_PI / 180, 0),
           c = tilted_removed("circle_helix.nc", 10 * MG_PI / 180, 30 * MG_PI / 180);
    print_message("ramp and helix: tilted %.3f, tilted and turned %.3f, closed form %.3f\n", a, c, expect);
    assert_near(a, expect, 0.002 * expect);
    assert_near(c, expect, 0.002 * expect);
}

/* ---- gouge ---- */

/* The intended pocket of square_pocket.nc: within r of the square [10, 40]^2, 5 deep. */
static double pocket_dist2(double x, double y)
{
    double dx = fmax(0.0, fmax(10 - x, x - 40)), dy = fmax(0.0, fmax(10 - y, y - 40));
    return hypot(dx, dy) - R;
}

static mg_status pocket_fn(void *ctx, mg_vec3 p, mg_vec3 d, double t0, double t1, mg_ivals *out, mg_error *err)
{
    (void)ctx;
    int k = d.x != 0 ? 0 : d.y != 0 ? 1 : 2;
    double zf = TOP - 5;
    if (k == 2) {
        bool in = pocket_dist2(p.x, p.y) < 0;
        return mg_ivals_push(out, t0, in ? zf : t1, err);
    }
    double across = k == 0 ? p.y : p.x, off = fmax(0.0, fmax(10 - across, across - 40));
    if (p.z < zf || off >= R)
        return mg_ivals_push(out, t0, t1, err);
    double hw = sqrt(R * R - off * off);
    mg_status s = mg_ivals_push(out, t0, 10 - hw, err);
    return s == MG_OK ? mg_ivals_push(out, 40 + hw, t1, err) : s;
}

static double pocket_dist(void *ctx, mg_vec3 p)
{
    (void)ctx;
    double d2 = fmax(0.0, pocket_dist2(p.x, p.y)), dz = fmax(0.0, (TOP - 5) - p.z);
    return hypot(d2, dz);
}

static void test_gouge_located(void **st)
{
    (void)st;
    mg_gcode *g = load("square_pocket.nc");
    /* Add a stray move from the pocket's middle to X45 on the floor: a 5 mm deep gouge
     * into the wall at X43.175, deepest at X48.175 Y25. */
    mg_gc_move m = g->moves[g->nmoves - 1];
    m.rapid = false;
    m.feed = 1000;
    m.a = mg_v3(25, 25, -5);
    m.b = mg_v3(45, 25, -5);
    g->moves[g->nmoves - 1] = m;
    mg_sim_opts o = mg_sim_opts_default();
    o.tool_radius = R;
    mg_sim *s = NULL, *model = NULL;
    mg_error err;
    mg_error_clear(&err);
    assert_int_equal(mg_sim_new(LO, HI, &o, box_fn, NULL, &s, &err), MG_OK);
    assert_int_equal(mg_sim_new(LO, HI, &o, pocket_fn, NULL, &model, &err), MG_OK);
    mg_sim_report rep;
    memset(&rep, 0, sizeof rep);
    assert_int_equal(mg_sim_run(s, g, &g->setup, &rep, &err), MG_OK);
    mg_sim_compare c;
    assert_int_equal(mg_sim_compare_model(s, model, pocket_dist, NULL, &c, &err), MG_OK);
    print_message("gouge %.4f mm at %.3f %.3f %.3f, leftover %.4f mm, gouge volume %.3f\n", c.max_gouge,
                  c.gouge_at.x, c.gouge_at.y, c.gouge_at.z, c.max_leftover, c.gouge_volume);
    assert_near(c.max_gouge, 5.0, 0.1);
    assert_near(c.gouge_at.x, 45 + R, 0.15);
    assert_near(c.gouge_at.y, 25, 0.5);
    assert_true(c.gouge_at.z > TOP - 5 - 0.1 && c.gouge_at.z < TOP + 0.1);
    assert_true(c.max_leftover < 0.01);
    mg_sim_free(s);
    mg_sim_free(model);
    mg_gcode_free(g);
}

/* The unmodified pocket matches the model: nothing beyond sampling noise. */
static void test_pocket_matches_model(void **st)
{
    (void)st;
    mg_sim_report rep;
    mg_sim *s = simulate("square_pocket.nc", 0, &rep);
    mg_sim_opts o = mg_sim_opts_default();
    o.tool_radius = R;
    mg_sim *model = NULL;
    mg_error err;
    assert_int_equal(mg_sim_new(LO, HI, &o, pocket_fn, NULL, &model, &err), MG_OK);
    mg_sim_compare c;
    assert_int_equal(mg_sim_compare_model(s, model, pocket_dist, NULL, &c, &err), MG_OK);
    assert_true(c.max_gouge < 1e-3);
    assert_true(c.max_leftover < 1e-3);
    assert_near(c.sim_volume, c.model_volume, 1e-6 * c.model_volume);
    mg_sim_free(s);
    mg_sim_free(model);
}

/* Rapids through material and plunges above the plunge feed are reported with their line. */
static void test_rapid_and_plunge(void **st)
{
    (void)st;
    const char *text = "(migumi-setup part=block origin=0,0,20 u=1,0,0 v=0,1,0 n=0,0,1 plunge=300)\n"
                       "G21 G90 M3 S10000\nG0 X5 Y5 Z5\nG1 Z-2 F1000\nG0 X20\nG0 Z5\n";
    mg_gcode *g = NULL;
    mg_error err;
    mg_error_clear(&err);
    assert_int_equal(mg_gcode_parse(text, strlen(text), "t.nc", NULL, &g, NULL, &err), MG_OK);
    mg_sim_opts o = mg_sim_opts_default();
    o.tool_radius = R;
    o.plunge_feed = g->setup.plunge_feed;
    mg_sim *s = NULL;
    assert_int_equal(mg_sim_new(LO, HI, &o, box_fn, NULL, &s, &err), MG_OK);
    mg_sim_report rep;
    memset(&rep, 0, sizeof rep);
    assert_int_equal(mg_sim_run(s, g, &g->setup, &rep, &err), MG_OK);
    assert_int_equal(rep.fast_plunge.count, 1);
    assert_int_equal(rep.fast_plunge.line, 4);
    assert_near(rep.fast_plunge.amount, 1000, 1e-9);
    assert_int_equal(rep.rapid_in_material.count, 1);
    assert_int_equal(rep.rapid_in_material.line, 5);
    assert_true(rep.rapid_in_material.at.x > 5 && rep.rapid_in_material.at.x < 24);
    /* time: 7 mm of feed at 1000 mm/min plus rapids at 5000 mm/min */
    double rapid = mg_v3_len(mg_v3(5, 5, 5)) + 15 + 7;
    (void)rapid;
    assert_near(rep.feed_length, 7, 1e-9);
    mg_sim_free(s);
    mg_gcode_free(g);
}

/* One thread or two: the same dexels, bit for bit. */
static void test_threads_deterministic(void **st)
{
    (void)st;
    mg_sim_report r1, r2;
    mg_sim *a = simulate("circle_ij.nc", 1, &r1), *b = simulate("circle_ij.nc", 2, &r2);
    int n[3];
    double h[3];
    mg_vec3 lo;
    mg_sim_grid(a, n, h, &lo);
    for (int k = 0; k < 3; k++) {
        int na = n[(k + 1) % 3], nb = n[(k + 2) % 3];
        for (int j = 0; j < nb; j++)
            for (int i = 0; i < na; i++) {
                const double *x, *y;
                size_t nx = mg_sim_ray(a, k, i, j, &x), ny = mg_sim_ray(b, k, i, j, &y);
                assert_int_equal(nx, ny);
                if (nx)
                    assert_memory_equal(x, y, 2 * nx * sizeof *x);
            }
    }
    assert_int_equal(r1.dexel_moves, r2.dexel_moves);
    mg_sim_free(a);
    mg_sim_free(b);
}

/* The mesh of the dexels is closed and oriented, and encloses the Z dexels' volume. */
static void test_mesh_closed(void **st)
{
    (void)st;
    mg_gcode *g = load("circle_ij.nc");
    mg_sim_opts o = mg_sim_opts_default();
    o.tool_radius = R;
    o.resolution = 0.4;
    mg_sim *s = NULL;
    mg_error err;
    assert_int_equal(mg_sim_new(LO, HI, &o, box_fn, NULL, &s, &err), MG_OK);
    mg_sim_report rep;
    memset(&rep, 0, sizeof rep);
    assert_int_equal(mg_sim_run(s, g, &g->setup, &rep, &err), MG_OK);
    mg_mesh m;
    mg_mesh_init(&m);
    assert_int_equal(mg_sim_mesh(s, &m, &err), MG_OK);
    mg_mesh_check c;
    mg_mesh_validate(&m, &c);
    int n[3];
    double h[3], vz = 0;
    mg_vec3 lo;
    mg_sim_grid(s, n, h, &lo);
    for (int j = 0; j < n[1]; j++)
        for (int i = 0; i < n[0]; i++) {
            const double *iv;
            size_t k = mg_sim_ray(s, 2, i, j, &iv);
            for (size_t e = 0; e < k; e++)
                vz += (iv[2 * e + 1] - iv[2 * e]) * h[0] * h[1];
        }
    print_message("mesh: %zu triangles, %zu boundary, %zu non-manifold, %zu misoriented, volume %.4f (dexels %.4f)\n",
                  m.nt, c.boundary_edges, c.nonmanifold_edges, c.misoriented_edges, mg_mesh_volume(&m), vz);
    assert_int_equal(c.boundary_edges, 0);
    assert_int_equal(c.misoriented_edges, 0);
    assert_near(mg_mesh_volume(&m), vz, 1e-6 * vz);
    mg_mesh_free(&m);
    mg_sim_free(s);
    mg_gcode_free(g);
}

/* mg_simulate_part on tests/data/gcode/block.mxg: the pocket program matches the model
 * part (opened at r); a cylinder blank (--stock) has the closed-form volume. */
static void test_simulate_part(void **st)
{
    (void)st;
    char path[1024];
    snprintf(path, sizeof path, "%s/tests/data/gcode/block.mxg", MG_SOURCE_DIR);
    mg_joint *j = NULL;
    mg_eval *ev = NULL;
    mg_error err;
    mg_error_clear(&err);
    if (mg_mxg_load(path, NULL, 0, &j, &err) != MG_OK || mg_eval_new(j, NAN, MG_CUTS_OPENED, 0, &ev, &err) != MG_OK)
        fail_msg("%s", err.msg);
    mg_gcode *g = load("square_pocket.nc");
    mg_sim_opts o = mg_sim_opts_default();
    o.tool_radius = R;
    mg_sim_verdict v;
    assert_int_equal(mg_simulate_part(&ev->parts[0], NULL, &g, &g->setup, 1, &o, &v, NULL, NULL, &err), MG_OK);
    assert_true(mg_sim_verdict_ok(&v, 0.05));
    assert_near(v.stock_volume, 50 * 50 * TOP, 1e-6);
    assert_near(v.cmp.model_volume, 50 * 50 * TOP - ((30 + 2 * R) * (30 + 2 * R) - (4 - MG_PI) * R * R) * 5, 1.0);
    mg_stock cyl;
    assert_int_equal(mg_sim_stock_parse("cylinder=25,25,0,0,0,1,20,20", &cyl, &err), MG_OK);
    assert_int_equal(mg_simulate_part(&ev->parts[0], &cyl, &g, &g->setup, 1, &o, &v, NULL, NULL, &err), MG_OK);
    print_message("cylinder blank: %.3f mm^3 (closed form %.3f)\n", v.stock_volume, MG_PI * 400 * 20);
    assert_near(v.stock_volume, MG_PI * 400 * 20, 1e-4 * MG_PI * 400 * 20);
    assert_int_equal(mg_sim_stock_parse("cylinder=0,0,0,0,0,0,1,1", &cyl, &err), MG_ERR_INPUT);
    assert_int_equal(mg_sim_stock_parse("box=0,0,0,1,1", &cyl, &err), MG_ERR_INPUT);
    mg_gcode_free(g);
    mg_eval_free(ev);
    mg_joint_free(j);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_square_pocket),  cmocka_unit_test(test_circle_ij),
        cmocka_unit_test(test_circle_r),       cmocka_unit_test(test_g91_slot),
        cmocka_unit_test(test_g20_slot),       cmocka_unit_test(test_g18_arc),
        cmocka_unit_test(test_gouge_located),  cmocka_unit_test(test_pocket_matches_model),
        cmocka_unit_test(test_rapid_and_plunge), cmocka_unit_test(test_threads_deterministic),
        cmocka_unit_test(test_tilted_ramp_helix), cmocka_unit_test(test_mesh_closed),
        cmocka_unit_test(test_tilted_setups),
        cmocka_unit_test(test_simulate_part),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
