/* Tests of the cam module on 2D shapes: tools, the bit centre's region, pocket
 * toolpaths read back from the emitted G-code (step-down levels, the exact floor, every
 * bit position inside the region the bit may sweep, every reachable point swept, the
 * finish pass on the mill path, G2/G3 on arcs), posts and the DXF/SVG exports. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "migumi/cam.h"

#define R 3.175

static void add_poly(mg_shape *s, const double (*p)[2], size_t n)
{
    mg_vertex v[16];
    for (size_t i = 0; i < n; i++)
        v[i] = (mg_vertex){p[i][0], p[i][1], 0};
    mg_loop l = {v, n};
    mg_shape t = {0};
    assert_int_equal(mg_shape_from_loops(&l, 1, &t, NULL), MG_OK);
    for (size_t i = 0; i < t.n; i++)
        assert_int_equal(mg_shape_add_loop(s, &t.loops[i], NULL), MG_OK);
    mg_shape_free(&t);
}

static void add_rect(mg_shape *s, double x0, double y0, double x1, double y1)
{
    double p[4][2] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
    add_poly(s, p, 4);
}

static void add_circle(mg_shape *s, double cx, double cy, double rad)
{
    mg_vertex v[2] = {{cx + rad, cy, 1}, {cx - rad, cy, 1}};
    mg_loop l = {v, 2};
    assert_int_equal(mg_shape_add_loop(s, &l, NULL), MG_OK);
}

#include "test_cam_gcode.h"

typedef struct pocket_run {
    mg_shape K, F;
    mg_buf text;
    gprog g;
} pocket_run;

static void run_pocket_opts(const mg_shape *removed, const mg_shape *stock, double floor_z, const mg_cam_opts *opts,
                            pocket_run *out);
static void run_pocket(const mg_shape *removed, const mg_shape *stock, double floor_z, bool conventional,
                       pocket_run *out)
{
    mg_cam_opts o = mg_cam_opts_default();
    o.conventional = conventional;
    run_pocket_opts(removed, stock, floor_z, &o, out);
}

static void run_pocket_opts(const mg_shape *removed, const mg_shape *stock, double floor_z, const mg_cam_opts *opts,
                            pocket_run *out)
{
    *out = (pocket_run){0};
    mg_error err;
    assert_int_equal(mg_cam_centre_region(removed, stock, R, &out->K, &err), MG_OK);
    /* The independent oracle of where the bit may be: F = removed ∪ outside the stock. */
    mg_shape big = {0}, air = {0};
    mg_bbox2 b = mg_shape_bbox(stock);
    add_rect(&big, b.minx - 50, b.miny - 50, b.maxx + 50, b.maxy + 50);
    assert_int_equal(mg_shape_boolean(&big, stock, MG_BOOL_DIFFERENCE, &air, NULL), MG_OK);
    assert_int_equal(mg_shape_boolean(removed, &air, MG_BOOL_UNION, &out->F, NULL), MG_OK);
    mg_shape_free(&big);
    mg_shape_free(&air);
    mg_cam_opts o = *opts;
    mg_cam_path path = {0};
    mg_cam_stats st;
    assert_int_equal(mg_cam_pocket(&out->K, 0, floor_z, &o, &path, &st, &err), MG_OK);
    mg_cam_frame_info fi = {.part = "test", .setup = 1,
                            .frame = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, .radius = R};
    const char *cm[] = {"part test, setup 1"};
    assert_int_equal(mg_cam_post_write(MG_POST_GRBL, &fi, cm, 1, &o.tool, &path, o.safe_height, &out->text, &err),
                     MG_OK);
    mg_buf_append(&out->text, "", 1);
    read_gcode(out->text.data, &out->g);
    mg_cam_path_free(&path);
    assert_true(st.time_s > 0);
}

static void free_run(pocket_run *r)
{
    mg_shape_free(&r->K);
    mg_shape_free(&r->F);
    mg_buf_free(&r->text);
    free(r->g.m);
}

/* Every bit position below the top lies where the swept disk stays in F (distance
 * >= r inside F, up to the printed precision), and never below the floor; every
 * horizontal level is at most one step-down below the one above; the floor is hit. */
static void check_positions(const pocket_run *r, double floor_z, double stepdown)
{
    double zs[256];
    size_t nz = 0;
    double minz = INFINITY;
    for (size_t i = 0; i < r->g.n; i++) {
        const gmove *m = &r->g.m[i];
        double pts[16][3];
        size_t np = move_points(m, pts, 16);
        for (size_t k = 0; k < np; k++) {
            assert_true(pts[k][2] >= floor_z - 1e-9);
            minz = fmin(minz, pts[k][2]);
            if (pts[k][2] < 0) {
                double d = mg_shape_sdf(&r->F, (mg_vec2){pts[k][0], pts[k][1]}, NULL);
                if (d > -R + 2e-4)
                    fail_msg("bit at (%.4f, %.4f, %.4f) sweeps outside the region (sdf %.6f)", pts[k][0], pts[k][1],
                             pts[k][2], d);
            }
        }
        if (m->g == 0 && m->z < 0)
            fail_msg("rapid below the top at line %zu", i);
        if (m->g >= 1 && m->z == m->z0 && m->z < 0) {
            bool seen = false;
            for (size_t k = 0; k < nz; k++)
                seen |= zs[k] == m->z;
            if (!seen && nz < 256)
                zs[nz++] = m->z;
        }
    }
    assert_near(minz, floor_z, 0);
    /* Sorted levels, each at most stepdown below the previous (top = 0). */
    for (size_t a = 0; a < nz; a++)
        for (size_t b = a + 1; b < nz; b++)
            if (zs[b] > zs[a]) {
                double t = zs[a];
                zs[a] = zs[b];
                zs[b] = t;
            }
    double prev = 0;
    for (size_t k = 0; k < nz; k++) {
        assert_true(prev - zs[k] <= stepdown + 1e-9);
        prev = zs[k];
    }
    assert_near(prev, floor_z, 0);
}

/* Coverage: every point of the region the bit can reach (within r - 0.05 of K), at
 * every test depth above the floor, is swept by some bit position at or below it. */
static void check_coverage(const pocket_run *r, double floor_z)
{
    size_t cap = 1 << 16, n = 0;
    double (*s)[3] = malloc(cap * sizeof *s);
    for (size_t i = 0; i < r->g.n; i++) {
        const gmove *m = &r->g.m[i];
        if (m->g == 0)
            continue;
        double pts[16][3];
        /* subdivide: move_points gives 16 samples; split further by hand */
        size_t np = move_points(m, pts, 16);
        double prev[3] = {m->x0, m->y0, m->z0};
        for (size_t k = 0; k < np; k++) {
            double d = sqrt(pow(pts[k][0] - prev[0], 2) + pow(pts[k][1] - prev[1], 2));
            int sub = (int)ceil(d / 0.05) + 1;
            for (int q = 1; q <= sub; q++) {
                if (n == cap)
                    s = realloc(s, (cap *= 2) * sizeof *s);
                for (int c = 0; c < 3; c++)
                    s[n][c] = prev[c] + (pts[k][c] - prev[c]) * q / sub;
                n++;
            }
            memcpy(prev, pts[k], sizeof prev);
        }
    }
    mg_bbox2 b = mg_shape_bbox(&r->K);
    double zs[] = {-0.5, 0.4 * floor_z, 0.75 * floor_z, floor_z + 0.05};
    size_t tested = 0;
    for (double x = b.minx - R; x <= b.maxx + R; x += 0.5)
        for (double y = b.miny - R; y <= b.maxy + R; y += 0.5) {
            if (mg_shape_sdf(&r->K, (mg_vec2){x, y}, NULL) > R - 0.05)
                continue;
            for (size_t zi = 0; zi < 4; zi++) {
                bool hit = false;
                for (size_t k = 0; k < n && !hit; k++)
                    hit = s[k][2] <= zs[zi] && (s[k][0] - x) * (s[k][0] - x) + (s[k][1] - y) * (s[k][1] - y) <= R * R;
                if (!hit)
                    fail_msg("(%.3f, %.3f, %.3f) is never swept", x, y, zs[zi]);
                tested++;
            }
        }
    assert_true(tested > 100);
    free(s);
}

static void test_square_pocket(void **state)
{
    (void)state;
    mg_shape sq = {0}, stock = {0};
    add_rect(&sq, -6, -6, 6, 6);
    add_rect(&stock, -20, -20, 20, 20);
    pocket_run r;
    run_pocket(&sq, &stock, -15, false, &r);
    /* The centre region is the square of side 12 - 2r, sharp corners. */
    assert_int_equal(r.K.n, 1);
    assert_int_equal(r.K.loops[0].n, 4);
    double h = 6 - R;
    for (size_t k = 0; k < 4; k++) {
        assert_near(fabs(r.K.loops[0].v[k].x), h, 1e-12);
        assert_near(fabs(r.K.loops[0].v[k].y), h, 1e-12);
        assert_near(r.K.loops[0].v[k].bulge, 0, 0);
    }
    assert_near(mg_shape_area(&r.K), (12 - 2 * R) * (12 - 2 * R), 1e-9);
    check_positions(&r, -15, 3.0);
    check_coverage(&r, -15);
    /* The finish pass: the last moves at Z-15 run exactly around the square, through
     * its four corners, counter-clockwise (climb). */
    size_t last = r.g.n;
    while (last > 0 && !(r.g.m[last - 1].g == 1 && r.g.m[last - 1].z == -15))
        last--;
    assert_true(last >= 4);
    int corners = 0;
    for (size_t i = last - 4; i < last; i++) {
        const gmove *m = &r.g.m[i];
        assert_int_equal(m->g, 1);
        assert_near(m->z, -15, 0);
        assert_near(fmax(fabs(m->x), fabs(m->y)), 2.825, 1e-4 + 1e-12);
        corners += fabs(fabs(m->x) - 2.825) < 1e-9 && fabs(fabs(m->y) - 2.825) < 1e-9;
        double cross = m->x0 * m->y - m->y0 * m->x;
        assert_true(cross > 0);
    }
    assert_int_equal(corners, 4);
    assert_true(r.g.g21 && r.g.g90 && r.g.g91_1 && r.g.m3 && r.g.m5 && r.g.end);
    assert_non_null(strstr(r.text.data, "(migumi-setup part=test setup=1 origin=0.000000,0.000000,0.000000 "
                                        "u=1.000000,0.000000,0.000000 v=0.000000,1.000000,0.000000 "
                                        "n=0.000000,0.000000,1.000000 radius=3.175000)"));
    /* No arcs in a square's mill path. */
    for (size_t i = 0; i < r.g.n; i++)
        assert_true(r.g.m[i].g <= 1);
    free_run(&r);
    mg_shape_free(&sq);
    mg_shape_free(&stock);
}

/* Every arc segment of K's boundary appears as a G2/G3 with its centre. */
static void check_arcs_present(const pocket_run *r, int want_g)
{
    size_t arcs = 0;
    for (size_t l = 0; l < r->K.n; l++)
        for (size_t k = 0; k < r->K.loops[l].n; k++) {
            const mg_loop *lp = &r->K.loops[l];
            mg_arc a;
            if (!mg_seg_arc(lp->v[k], lp->v[(k + 1) % lp->n], &a))
                continue;
            arcs++;
            bool found = false;
            for (size_t i = 0; i < r->g.n && !found; i++) {
                const gmove *m = &r->g.m[i];
                int g = lp->v[k].bulge > 0 ? 3 : 2;
                if (want_g == 2)
                    g = 5 - g;
                found = m->g == g && hypot(m->x0 + m->i - a.c.x, m->y0 + m->j - a.c.y) < 2e-4;
            }
            if (!found)
                fail_msg("arc of K centred at (%.4f, %.4f) has no G%d", a.c.x, a.c.y, want_g);
        }
    assert_true(arcs > 0);
}

static void test_circle_pocket(void **state)
{
    (void)state;
    mg_shape c = {0}, stock = {0};
    add_circle(&c, 0, 0, 8);
    add_rect(&stock, -20, -20, 20, 20);
    for (int conv = 0; conv < 2; conv++) {
        pocket_run r;
        run_pocket(&c, &stock, -10, conv, &r);
        assert_near(mg_shape_area(&r.K), MG_PI * (8 - R) * (8 - R), 1e-9);
        check_positions(&r, -10, 3.0);
        check_coverage(&r, -10);
        check_arcs_present(&r, conv ? 2 : 3);
        /* GRBL's arc check: start and end radii agree within 0.005 mm. */
        for (size_t i = 0; i < r.g.n; i++) {
            const gmove *m = &r.g.m[i];
            if (m->g < 2)
                continue;
            double cx = m->x0 + m->i, cy = m->y0 + m->j;
            assert_true(fabs(hypot(m->x0 - cx, m->y0 - cy) - hypot(m->x - cx, m->y - cy)) < 0.005);
        }
        free_run(&r);
    }
    mg_shape_free(&c);
    mg_shape_free(&stock);
}

/* A dovetail socket open to the stock edge: the bit runs out into the air, around the
 * stock's corners at the mouth (arcs in the mill path), never into the material. */
static void test_dovetail(void **state)
{
    (void)state;
    mg_shape dt = {0}, stock = {0};
    double p[4][2] = {{15 - 7.5, 12}, {15 + 7.5, 12}, {15 + 4.5, 32}, {15 - 4.5, 32}};
    add_poly(&dt, p, 4);
    add_rect(&stock, 0, 0, 30, 30);
    pocket_run r;
    run_pocket(&dt, &stock, -30.5, false, &r);
    check_positions(&r, -30.5, 3.0);
    check_coverage(&r, -30.5);
    check_arcs_present(&r, 3);
    /* The mill path reaches past the stock edge (y > 30 + r - eps): the bit leaves no lip. */
    mg_bbox2 b = mg_shape_bbox(&r.K);
    assert_true(b.maxy > 30 + R - 1e-6);
    free_run(&r);
    mg_shape_free(&dt);
    mg_shape_free(&stock);
}

/* With a finish allowance the rings stand back and the finish passes ∂K come after all
 * the roughing, level by level: the first move at a finish corner follows a move at
 * the floor. */
static void test_finish_allowance(void **state)
{
    (void)state;
    mg_shape sq = {0}, stock = {0};
    add_rect(&sq, -10, -10, 10, 10);
    add_rect(&stock, -20, -20, 20, 20);
    mg_cam_opts o = mg_cam_opts_default();
    o.tool.finish_allowance = 0.2;
    pocket_run r;
    run_pocket_opts(&sq, &stock, -6, &o, &r);
    check_positions(&r, -6, 3.0);
    check_coverage(&r, -6);
    double h = 10 - R;
    size_t first_floor = r.g.n, first_corner = r.g.n;
    for (size_t i = 0; i < r.g.n; i++) {
        const gmove *m = &r.g.m[i];
        if (m->g == 0)
            continue;
        if (first_floor == r.g.n && m->z == -6)
            first_floor = i;
        if (first_corner == r.g.n && fabs(fabs(m->x) - h) < 1e-9 && fabs(fabs(m->y) - h) < 1e-9)
            first_corner = i;
    }
    assert_true(first_floor < first_corner && first_corner < r.g.n);
    free_run(&r);
    mg_shape_free(&sq);
    mg_shape_free(&stock);
}

/* An arc whose sagitta is below MG_CAM_FLAT_ARC_SAGITTA is a line; a real one an arc. */
static void test_flat_arcs(void **state)
{
    (void)state;
    for (int flat = 0; flat < 2; flat++) {
        double b = flat ? 1e-6 : 0.05; /* sagitta on a 20 mm chord: 1e-5 mm or 0.5 mm */
        mg_vertex v[4] = {{-10, -10, 0}, {10, -10, b}, {10, 10, 0}, {-10, 10, 0}};
        mg_loop l = {v, 4};
        mg_shape s = {0}, stock = {0};
        assert_int_equal(mg_shape_from_loops(&l, 1, &s, NULL), MG_OK);
        add_rect(&stock, -30, -30, 30, 30);
        pocket_run r;
        run_pocket(&s, &stock, -3, false, &r);
        size_t arcs = 0;
        for (size_t i = 0; i < r.g.n; i++)
            arcs += r.g.m[i].g >= 2;
        if (flat)
            assert_int_equal(arcs, 0);
        else
            assert_true(arcs > 0);
        free_run(&r);
        mg_shape_free(&s);
        mg_shape_free(&stock);
    }
}

/* A removed region narrower than the bit: nothing to mill, no moves. */
static void test_too_narrow(void **state)
{
    (void)state;
    mg_shape s = {0}, stock = {0}, K = {0};
    add_rect(&s, 0, 0, 5, 20);
    add_rect(&stock, -10, -10, 30, 30);
    assert_int_equal(mg_cam_centre_region(&s, &stock, R, &K, NULL), MG_OK);
    assert_int_equal(K.n, 0);
    mg_cam_opts o = mg_cam_opts_default();
    mg_cam_path path = {0};
    assert_int_equal(mg_cam_pocket(&K, 0, -5, &o, &path, NULL, NULL), MG_OK);
    assert_int_equal(path.n, 0);
    mg_shape_free(&s);
    mg_shape_free(&stock);
}

static void test_tool(void **state)
{
    (void)state;
    mg_cam_tool t = mg_cam_tool_default();
    mg_error err;
    assert_int_equal(mg_cam_tool_check(&t, &err), MG_OK);
    assert_near(t.diameter, 6.35, 0);
    assert_int_equal(mg_cam_tool_set(&t, "preset=1/8,feed=900,stepdown=1", &err), MG_OK);
    assert_near(t.diameter, 3.175, 0);
    assert_near(t.feed, 900, 0);
    assert_near(t.stepdown, 1, 0);
    assert_int_equal(mg_cam_tool_set(&t, "radius=2", &err), MG_OK);
    assert_near(t.diameter, 4, 0);
    assert_int_equal(mg_cam_tool_set(&t, "bogus=1", &err), MG_ERR_INPUT);
    assert_non_null(strstr(err.msg, "bogus"));
    assert_int_equal(mg_cam_tool_set(&t, "feed=fast", &err), MG_ERR_INPUT);
    assert_non_null(strstr(err.msg, "feed"));
    const char *js = "{\"stepover\": 0.3, \"preset\": \"upcut-1/8\", \"name\": \"my bit\", \"flutes\": 3}";
    assert_int_equal(mg_cam_tool_parse_json(&t, js, strlen(js), "t.json", &err), MG_OK);
    assert_near(t.stepover, 0.3, 0);
    assert_near(t.diameter, 3.175, 0);
    assert_int_equal(t.flutes, 3);
    assert_string_equal(t.name, "my bit");
    const char *bad = "{\"diameter\": -1}";
    assert_int_equal(mg_cam_tool_parse_json(&t, bad, strlen(bad), "t.json", &err), MG_ERR_INPUT);
    assert_non_null(strstr(err.msg, "diameter"));
    const char *broken = "{\"diameter\": ";
    assert_int_equal(mg_cam_tool_parse_json(&t, broken, strlen(broken), "t.json", &err), MG_ERR_INPUT);
    assert_string_equal(err.file, "t.json");
    assert_int_equal(mg_cam_tool_preset("1/2", &t, &err), MG_ERR_INPUT);
    mg_cam_post p;
    assert_true(mg_cam_post_parse("linuxcnc", &p) && p == MG_POST_LINUXCNC);
    assert_false(mg_cam_post_parse("fanuc", &p));
}

/* Posts: LinuxCNC ends with M2, OpenSBP speeds in mm/s; same input, same bytes. */
static void test_posts(void **state)
{
    (void)state;
    mg_shape c = {0}, stock = {0}, K = {0};
    add_circle(&c, 10, 10, 6);
    add_rect(&stock, 0, 0, 20, 20);
    assert_int_equal(mg_cam_centre_region(&c, &stock, R, &K, NULL), MG_OK);
    mg_cam_opts o = mg_cam_opts_default();
    mg_cam_path path = {0};
    assert_int_equal(mg_cam_pocket(&K, 0, -4, &o, &path, NULL, NULL), MG_OK);
    mg_cam_frame_info fi = {.part = "a b", .setup = 2, .frame = {{1, 2, 3}, {0, 1, 0}, {-1, 0, 0}, {0, 0, 1}},
                            .radius = R};
    mg_buf g1 = {0}, g2 = {0}, l = {0}, s = {0};
    assert_int_equal(mg_cam_post_write(MG_POST_GRBL, &fi, NULL, 0, &o.tool, &path, 5, &g1, NULL), MG_OK);
    assert_int_equal(mg_cam_post_write(MG_POST_GRBL, &fi, NULL, 0, &o.tool, &path, 5, &g2, NULL), MG_OK);
    assert_int_equal(g1.len, g2.len);
    assert_memory_equal(g1.data, g2.data, g1.len);
    assert_int_equal(mg_cam_post_write(MG_POST_LINUXCNC, &fi, NULL, 0, &o.tool, &path, 5, &l, NULL), MG_OK);
    assert_int_equal(mg_cam_post_write(MG_POST_OPENSBP, &fi, NULL, 0, &o.tool, &path, 5, &s, NULL), MG_OK);
    mg_buf_append(&g1, "", 1);
    mg_buf_append(&l, "", 1);
    mg_buf_append(&s, "", 1);
    assert_non_null(strstr(g1.data, "part=a_b setup=2 origin=1.000000,2.000000,3.000000"));
    assert_non_null(strstr(g1.data, "\nM30\n"));
    assert_non_null(strstr(l.data, "\nM2\n"));
    assert_non_null(strstr(g1.data, "\nG3 "));
    char ms[64];
    snprintf(ms, sizeof ms, "MS,%.3f,%.3f", o.tool.feed / 60, o.tool.feed / 60);
    assert_non_null(strstr(s.data, ms));
    assert_non_null(strstr(s.data, "\nCG,,"));
    assert_null(strstr(g1.data, "-0.0000"));
    mg_buf_free(&g1);
    mg_buf_free(&g2);
    mg_buf_free(&l);
    mg_buf_free(&s);
    mg_cam_path_free(&path);
    mg_shape_free(&c);
    mg_shape_free(&stock);
    mg_shape_free(&K);
}

static void test_exports(void **state)
{
    (void)state;
    mg_shape c = {0};
    add_circle(&c, 10, 5, 4);
    add_rect(&c, 20, 0, 30, 10);
    mg_cam_layer ly[] = {{"PROFILE", &c, "#000", 7}};
    mg_buf d = {0}, s = {0};
    mg_cam_dxf(ly, 1, &d);
    mg_cam_svg(ly, 1, "t <1>", &s);
    mg_buf_append(&d, "", 1);
    mg_buf_append(&s, "", 1);
    /* Two half-circle arcs (one ARC each) and four LINEs. */
    int arcs = 0, lines = 0;
    for (const char *p = d.data; (p = strstr(p, "\nARC\n")); p++)
        arcs++;
    for (const char *p = d.data; (p = strstr(p, "\nLINE\n")); p++)
        lines++;
    assert_int_equal(arcs, 2);
    assert_int_equal(lines, 4);
    assert_non_null(strstr(d.data, "AC1009"));
    assert_non_null(strstr(d.data, "\n40\n4.000000\n"));
    assert_non_null(strstr(s.data, "width=\"34.000mm\" height=\"14.000mm\""));
    assert_non_null(strstr(s.data, "viewBox=\"-2.000000 -12.000000 34.000000 14.000000\""));
    assert_non_null(strstr(s.data, "t &lt;1&gt;"));
    assert_non_null(strstr(s.data, " A4.000000 4.000000 0 0 0 "));
    mg_buf_free(&d);
    mg_buf_free(&s);
    mg_shape_free(&c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_square_pocket), cmocka_unit_test(test_circle_pocket),
        cmocka_unit_test(test_dovetail),      cmocka_unit_test(test_too_narrow),
        cmocka_unit_test(test_finish_allowance), cmocka_unit_test(test_flat_arcs),
        cmocka_unit_test(test_tool),          cmocka_unit_test(test_posts),
        cmocka_unit_test(test_exports),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
