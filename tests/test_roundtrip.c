/* Round trips: model -> MiGumi JSON -> model, and model -> .mxg text -> model, for joints
 * built in code, the reference projects and every .mxg file in tests/examples and joints. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "testutil.h"
#include "migumi/mxg.h"
#include "mxg/json_extras.h"

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define TOL 1e-9
#define REF MG_SOURCE_DIR "/tests/data/reference-projects/"

/* ---- building joints in code ---- */

static mg_csg *rect(double x0, double y0, double x1, double y1)
{
    mg_vertex v[4] = {{x0, y0, 0}, {x1, y0, 0}, {x1, y1, 0}, {x0, y1, 0}};
    return mg_csg_new_loop(v, 4);
}

static mg_csg *circle(double cx, double cy, double r)
{
    mg_vertex v[2] = {{cx - r, cy, 1}, {cx + r, cy, 1}};
    return mg_csg_new_loop(v, 2);
}

static mg_csg *op(mg_csg_kind k, int n, ...)
{
    mg_csg *c = mg_csg_new(k);
    va_list ap;
    va_start(ap, n);
    for (int i = 0; i < n; i++)
        assert_int_equal(mg_csg_add_kid(c, va_arg(ap, mg_csg *), NULL), MG_OK);
    va_end(ap);
    return c;
}

static size_t add_part(mg_joint *j, const char *name, mg_stock st)
{
    j->parts = realloc(j->parts, (j->nparts + 1) * sizeof *j->parts);
    mg_part *p = &j->parts[j->nparts];
    memset(p, 0, sizeof *p);
    p->name = mg_strdup(name);
    p->stock = st;
    return j->nparts++;
}

static void add_cut(mg_joint *j, size_t part, const char *name, mg_vec3 o, mg_vec3 n, double depth,
                    double radius, mg_csg *prof)
{
    mg_part *p = &j->parts[part];
    p->cuts = realloc(p->cuts, (p->ncuts + 1) * sizeof *p->cuts);
    mg_cut *c = &p->cuts[p->ncuts++];
    memset(c, 0, sizeof *c);
    c->name = mg_strdup(name);
    assert_int_equal(mg_frame_from_normal(o, n, &c->frame, NULL), MG_OK);
    c->depth = depth;
    c->radius = radius;
    c->profile = prof;
}

static mg_stock box(double x0, double y0, double z0, double x1, double y1, double z1)
{
    mg_stock s;
    memset(&s, 0, sizeof s);
    s.kind = MG_STOCK_BOX;
    s.min = (mg_vec3){x0, y0, z0};
    s.max = (mg_vec3){x1, y1, z1};
    return s;
}

static mg_xform axis_angle(mg_vec3 a, double deg, mg_vec3 t)
{
    double l = sqrt(a.x * a.x + a.y * a.y + a.z * a.z);
    a = (mg_vec3){a.x / l, a.y / l, a.z / l};
    double th = deg * MG_PI / 180, c = cos(th), s = sin(th), C = 1 - c;
    mg_xform x;
    x.rot[0][0] = c + a.x * a.x * C;
    x.rot[0][1] = a.x * a.y * C - a.z * s;
    x.rot[0][2] = a.x * a.z * C + a.y * s;
    x.rot[1][0] = a.y * a.x * C + a.z * s;
    x.rot[1][1] = c + a.y * a.y * C;
    x.rot[1][2] = a.y * a.z * C - a.x * s;
    x.rot[2][0] = a.z * a.x * C - a.y * s;
    x.rot[2][1] = a.z * a.y * C + a.x * s;
    x.rot[2][2] = c + a.z * a.z * C;
    x.t = t;
    return x;
}

static void add_move(mg_joint *j, double key, size_t part, mg_xform x)
{
    mg_state *s = NULL;
    for (size_t i = 0; i < j->nstates; i++)
        if (j->states[i].key == key)
            s = &j->states[i];
    if (!s) {
        j->states = realloc(j->states, (j->nstates + 1) * sizeof *j->states);
        s = &j->states[j->nstates++];
        memset(s, 0, sizeof *s);
        s->key = key;
    }
    s->moves = realloc(s->moves, (s->nmoves + 1) * sizeof *s->moves);
    s->moves[s->nmoves++] = (mg_placement){part, x};
}

static void set_str(char **dst, const char *s)
{
    free(*dst);
    *dst = mg_strdup(s);
}

/* A joint that both formats hold exactly. */
static mg_joint *sample_joint(void)
{
    mg_joint *j = mg_joint_new();
    set_str(&j->meta.name, "Sample \"joint\"\twith\\escapes");
    set_str(&j->meta.japanese, "腰掛蟻継ぎ");
    set_str(&j->meta.family, "splice");
    set_str(&j->meta.source, "test_roundtrip.c");
    set_str(&j->meta.description, "line one\nline two\r\x01 end");
    j->tool_radius = 3.0;

    size_t a = add_part(j, "male", box(-15, -15, 0, 15, 15, 100.5));
    /* From the top face, down 20: a rectangle minus a hole, minus more (n-ary). */
    add_cut(j, a, "tenon", (mg_vec3){0, 0, 100.5}, (mg_vec3){0, 0, 1}, 20, NAN,
            op(MG_CSG_DIFFERENCE, 3, rect(-10, -5, 10, 5), circle(0, 1.25, 2),
               op(MG_CSG_UNION, 2, rect(-9, -4, -8, -3), circle(7, 0, 0.5))));
    /* From -X, outside the stock (plane beyond the face), with a radius override. */
    add_cut(j, a, "side", (mg_vec3){-17, 0, 50}, (mg_vec3){-1, 0, 0}, 9.25, 2.5,
            op(MG_CSG_INTERSECTION, 2, rect(-3, -3, 3, 3), circle(0, 0, 3.5)));
    /* A tilted cut with arcs and a complement inside a union. */
    mg_vertex arcs[4] = {{0, 0, 0.4142135623730951}, {10, 0, 0}, {10, 10, -0.25}, {0, 10, 0}};
    add_cut(j, a, "tilt", (mg_vec3){0, 15, 100.5}, (mg_vec3){0, 1, 1}, 12,
            NAN, op(MG_CSG_UNION, 2, mg_csg_new_loop(arcs, 4),
                    op(MG_CSG_COMPLEMENT, 1, rect(-100, -100, 100, 100))));

    mg_stock cyl;
    memset(&cyl, 0, sizeof cyl);
    cyl.kind = MG_STOCK_CYLINDER;
    cyl.base = (mg_vec3){1, 2, 100.5};
    cyl.axis = (mg_vec3){0, 0.6, 0.8};
    cyl.radius = 20;
    cyl.length = 50;
    assert_int_equal(mg_frame_from_normal(cyl.base, cyl.axis, &cyl.frame, NULL), MG_OK);
    size_t b = add_part(j, "female", cyl);
    mg_vec3 top = {1, 2 + 0.6 * 50, 100.5 + 0.8 * 50};
    add_cut(j, b, "socket", top, cyl.axis, 50, NAN, rect(-5, -5, 5, 5));

    mg_stock ex;
    memset(&ex, 0, sizeof ex);
    ex.kind = MG_STOCK_EXTRUDE;
    assert_int_equal(mg_frame_from_normal((mg_vec3){0, 0, -10}, (mg_vec3){0.3, -0.2, 1}, &ex.frame, NULL), MG_OK);
    ex.height = 10;
    mg_vertex tri[3] = {{-40, -40, 0}, {40, -40, 0.1}, {0, 40, -0.2}};
    ex.profile = op(MG_CSG_DIFFERENCE, 2, mg_csg_new_loop(tri, 3), circle(0, 0, 5));
    add_part(j, "plate", ex);

    /* States: moves, a 180-degree turn, a near-gimbal turn, a tiny turn. */
    add_move(j, 1, a, axis_angle((mg_vec3){0, 0, 1}, 0, (mg_vec3){0, 0, 50}));
    add_move(j, 1, b, axis_angle((mg_vec3){1, 2, 3}, 180, (mg_vec3){0, 0, 0}));
    add_move(j, 2.5, a, axis_angle((mg_vec3){0, 1, 0}, 90, (mg_vec3){10, -20, 30.125}));
    add_move(j, 2.5, 2, axis_angle((mg_vec3){1, 1, 0}, 1e-7, (mg_vec3){0, 0, -1}));
    add_move(j, 7, b, axis_angle((mg_vec3){-1, 0.5, 0.25}, -135, (mg_vec3){3, 2, 1}));
    /* A state that displaces nothing. */
    j->states = realloc(j->states, (j->nstates + 1) * sizeof *j->states);
    memset(&j->states[j->nstates], 0, sizeof j->states[j->nstates]);
    j->states[j->nstates++].key = 9;
    return j;
}

/* ---- round-trip drivers ---- */

static mg_joint *via_json(const mg_joint *j, const mg_json_options *o)
{
    mg_buf b = {0};
    mg_error e;
    mg_error_clear(&e);
    mg_status s = mg_json_export(j, o, &b, &e);
    if (s != MG_OK)
        fail_msg("export failed: %s", e.msg);
    mg_joint *back = NULL;
    mg_warnings w = {0};
    s = mg_json_import(b.data, b.len, "roundtrip.json", o, &back, &w, &e);
    if (s != MG_OK)
        fail_msg("re-import failed: %s (node %s)\n%s", e.msg, e.node, b.data);
    for (size_t i = 0; i < w.count; i++)
        print_message("warning on re-import: %s\n", w.items[i]);
    mg_warnings_free(&w);
    mg_buf_free(&b);
    return back;
}

static mg_joint *via_mxg(const mg_joint *j)
{
    mg_buf b = {0};
    mg_error e;
    mg_error_clear(&e);
    if (mg_mxg_write(j, &b, &e) != MG_OK)
        fail_msg("mxg write failed: %s", e.msg);
    mg_joint *back = NULL;
    if (mg_mxg_parse(b.data, b.len, "written.mxg", NULL, 0, &back, &e) != MG_OK)
        fail_msg("written .mxg does not parse: %d:%d: %s\n%s", e.line, e.col, e.msg, b.data);
    mg_buf_free(&b);
    return back;
}

static void assert_equal_joints(const mg_joint *a, const mg_joint *b, const char *what)
{
    char why[512] = "";
    if (!mg_joint_equal(a, b, TOL, why, sizeof why))
        fail_msg("%s: models differ: %s", what, why);
}

static void test_code_json(void **state)
{
    (void)state;
    mg_joint *j = sample_joint();
    mg_joint *back = via_json(j, NULL);
    assert_equal_joints(j, back, "code joint via JSON");
    mg_joint_free(back);
    mg_json_options inch = {25.4};
    back = via_json(j, &inch);
    assert_equal_joints(j, back, "code joint via JSON (1 unit = 25.4 mm)");
    mg_joint_free(back);
    mg_joint_free(j);
}

static void test_code_mxg(void **state)
{
    (void)state;
    mg_joint *j = sample_joint();
    /* Readers store profiles in canonical form; compare against that. */
    for (size_t i = 0; i < j->nparts; i++)
        for (size_t k = 0; k < j->parts[i].ncuts; k++)
            j->parts[i].cuts[k].profile = mg_csg_normalize(j->parts[i].cuts[k].profile);
    mg_joint *back = via_mxg(j);
    assert_equal_joints(j, back, "code joint via .mxg");
    /* Twice through both. */
    mg_joint *b2 = via_json(back, NULL), *b3 = via_mxg(b2);
    assert_equal_joints(j, b3, "code joint via .mxg, JSON, .mxg");
    mg_joint_free(b3);
    mg_joint_free(b2);
    mg_joint_free(back);
    mg_joint_free(j);
}

static void test_deterministic(void **state)
{
    (void)state;
    mg_joint *j = sample_joint();
    mg_buf a = {0}, b = {0};
    assert_int_equal(mg_json_export(j, NULL, &a, NULL), MG_OK);
    assert_int_equal(mg_json_export(j, NULL, &b, NULL), MG_OK);
    assert_int_equal(a.len, b.len);
    assert_memory_equal(a.data, b.data, a.len);
    /* Node ids, legacy names, the extras block. */
    assert_non_null(strstr(a.data, "\"id\": \"n0001\""));
    assert_non_null(strstr(a.data, "\"name\": \"Plane3D\""));
    assert_non_null(strstr(a.data, "\"targetInput\": \"expr1\""));
    assert_non_null(strstr(a.data, "\"x-migumi\""));
    assert_null(strstr(a.data, "PolyArc2D"));
    mg_buf_free(&a);
    mg_buf_free(&b);
    assert_int_equal(mg_mxg_write(j, &a, NULL), MG_OK);
    assert_int_equal(mg_mxg_write(j, &b, NULL), MG_OK);
    assert_int_equal(a.len, b.len);
    assert_memory_equal(a.data, b.data, a.len);
    assert_non_null(strstr(a.data, "units mm\n"));
    assert_non_null(strstr(a.data, "tool radius 3\n"));
    assert_non_null(strstr(a.data, "stock box(min = [-15, -15, 0], max = [15, 15, 100.5])"));
    assert_non_null(strstr(a.data, "    radius 2.5\n"));
    mg_buf_free(&a);
    mg_buf_free(&b);
    mg_joint_free(j);
}

/* A cut whose plane lies inside the stock: exported with its height extended to the
 * stock's extent (the MiGumi solid is the same inside the stock) and the plane restored
 * exactly on import from the x-migumi block. */
static void test_cut_inside_stock(void **state)
{
    (void)state;
    mg_joint *j = mg_joint_new();
    size_t a = add_part(j, "p", box(0, 0, 0, 10, 10, 100));
    add_cut(j, a, "c", (mg_vec3){5, 5, 80}, (mg_vec3){0, 0, 1}, 20, NAN, rect(-1, -1, 1, 1));
    add_cut(j, a, "d", (mg_vec3){5, 5, 50}, (mg_vec3){0, -1, 0}, 3, NAN, rect(-1, -1, 1, 1));
    mg_buf b0 = {0};
    assert_int_equal(mg_json_export(j, NULL, &b0, NULL), MG_OK);
    assert_non_null(strstr(b0.data, "\"depth_mm\": 20"));
    mg_buf_free(&b0);
    mg_joint *back = via_json(j, NULL);
    const mg_cut *c = &back->parts[0].cuts[0];
    assert_near(c->frame.origin.z, 80, TOL);
    assert_near(c->depth, 20, TOL);
    assert_true(mg_csg_equal(c->profile, j->parts[0].cuts[0].profile, TOL));
    c = &back->parts[0].cuts[1];
    assert_near(c->frame.n.y, -1, TOL);
    assert_near(c->frame.origin.y, 5, TOL);
    assert_near(c->depth, 3, TOL);
    char why[256];
    assert_true(mg_joint_equal(j, back, 1e-9, why, sizeof why));
    mg_joint_free(back);
    /* A zero-depth cut above the stock (it removes nothing) still round-trips. */
    j->parts[0].cuts[0].frame.origin.z = 120;
    j->parts[0].cuts[0].depth = 0;
    back = via_json(j, NULL);
    assert_true(mg_joint_equal(j, back, 1e-9, why, sizeof why));
    mg_joint_free(back);
    mg_joint_free(j);
}

static void test_morphology(void **state)
{
    (void)state;
    mg_joint *j = mg_joint_new();
    size_t a = add_part(j, "p", box(0, 0, 0, 10, 10, 10));
    mg_csg *off = op(MG_CSG_OFFSET, 1, rect(-1, -1, 1, 1));
    off->amount = -0.25;
    mg_csg *ero = op(MG_CSG_ERODE, 1, rect(-2, -2, 2, 2));
    ero->amount = 0.5;
    add_cut(j, a, "m", (mg_vec3){5, 5, 10}, (mg_vec3){0, 0, 1}, 2, NAN, op(MG_CSG_UNION, 2, off, ero));
    /* MiGumi has no morphology node: the editor gets the evaluated loops (area of the
     * union: offset square 1.5^2 = 2.25 inside the eroded 3x3 square = 9), and the
     * expression travels in x-migumi.morph, so our importer gives back the same tree. */
    mg_buf b = {0};
    mg_error e;
    mg_error_clear(&e);
    assert_int_equal(mg_json_export(j, NULL, &b, &e), MG_OK);
    assert_non_null(strstr(b.data, "\"morph\""));
    assert_non_null(strstr(b.data, "erode("));
    mg_buf_free(&b);
    mg_joint *viajson = via_json(j, NULL);
    assert_equal_joints(j, viajson, "morphology via JSON");
    mg_joint_free(viajson);
    /* Without the x-migumi block (what the editor would save) the loops come back. */
    assert_int_equal(mg_json_export(j, NULL, &b, &e), MG_OK);
    char *x = strstr(b.data, ",\n  \"x-migumi\"");
    assert_non_null(x);
    strcpy(x, "\n}\n");
    mg_joint *plain = NULL;
    assert_int_equal(mg_json_import(b.data, strlen(b.data), "plain.json", NULL, &plain, NULL, &e), MG_OK);
    mg_shape sh = {0};
    assert_int_equal(mg_csg_eval(plain->parts[0].cuts[0].profile, &sh, &e), MG_OK);
    assert_near(mg_shape_area(&sh), 9.0, 1e-9);
    mg_shape_free(&sh);
    mg_joint_free(plain);
    mg_buf_free(&b);
    /* .mxg keeps morphology in the tree. */
    mg_joint *back = via_mxg(j);
    assert_equal_joints(j, back, "morphology via .mxg");
    mg_joint_free(back);
    mg_joint_free(j);
}

/* Random rotations (including ones near gimbal lock and near 180 degrees) survive both
 * the Euler decomposition of the JSON export and the axis-angle of the .mxg writer. */
static void test_random_rotations(void **state)
{
    (void)state;
    mg_rng r = {12345};
    mg_joint *j = mg_joint_new();
    size_t a = add_part(j, "p", box(0, 0, 0, 10, 10, 10));
    for (int k = 0; k < 60; k++) {
        mg_vec3 ax = {mg_rng_uniform(&r, -1, 1), mg_rng_uniform(&r, -1, 1), mg_rng_uniform(&r, -1, 1)};
        double deg = mg_rng_uniform(&r, -180, 180);
        if (k % 6 == 1)
            ax = (mg_vec3){0, 1, 0}, deg = k % 12 == 1 ? 90 : -90 + 1e-9; /* gimbal */
        if (k % 6 == 2)
            deg = 180 - 1e-10 * k;
        if (k % 6 == 3)
            deg = 1e-9 * k;
        mg_vec3 t = {mg_rng_uniform(&r, -100, 100), mg_rng_uniform(&r, -100, 100), 0};
        mg_xform x = axis_angle(ax, deg, t);
        if (k % 6 == 4) { /* gimbal, composed with another turn */
            mg_xform y = axis_angle((mg_vec3){1, 0, 0}, 33, (mg_vec3){0, 0, 0});
            mg_xform g = axis_angle((mg_vec3){0, 1, 0}, 90, (mg_vec3){0, 0, 0});
            x = mg_xform_compose(&y, &g);
        }
        add_move(j, k + 1, a, x);
    }
    mg_joint *b1 = via_json(j, NULL);
    assert_equal_joints(j, b1, "rotations via JSON");
    mg_joint *b2 = via_mxg(j);
    assert_equal_joints(j, b2, "rotations via .mxg");
    mg_joint_free(b1);
    mg_joint_free(b2);
    mg_joint_free(j);
}

/* ---- reference projects: import, then both round trips of the imported model ---- */

static void test_reference_projects(void **state)
{
    (void)state;
    const char *files[] = {"project.json", "project-1.json", "guide-2025-02-16.json"};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        char path[1024];
        snprintf(path, sizeof path, "%s%s", REF, files[i]);
        mg_joint *j = NULL;
        mg_error e;
        assert_int_equal(mg_json_import_file(path, NULL, &j, NULL, &e), MG_OK);
        mg_joint *b1 = via_json(j, NULL);
        assert_equal_joints(j, b1, files[i]);
        mg_joint *b2 = via_mxg(j);
        assert_equal_joints(j, b2, files[i]);
        mg_joint_free(b1);
        mg_joint_free(b2);
        mg_joint_free(j);
    }
}

/* ---- every .mxg example ---- */

static bool has_morph(const mg_csg *c)
{
    if (c->kind >= MG_CSG_OFFSET)
        return true;
    for (size_t k = 0; k < c->nkids; k++)
        if (has_morph(c->kids[k]))
            return true;
    return false;
}

/* Difference(a, Union(b, c)) reads back as difference(a, b, c). */
/* The importer's stock recognition: a root complement is dropped; an axis-aligned
 * rectangle on an axis-aligned normal is a box, a two-arc circle a cylinder. */
static void canon_stock(mg_stock *s)
{
    mg_csg *c = s->profile;
    if (c->kind == MG_CSG_COMPLEMENT) {
        s->profile = c->kids[0];
        c->nkids = 0;
        mg_csg_free(c);
        c = s->profile;
    }
    mg_vec3 n = s->frame.n;
    int zeros = (fabs(n.x) <= 1e-12) + (fabs(n.y) <= 1e-12) + (fabs(n.z) <= 1e-12);
    if (c->kind == MG_CSG_LOOP && c->loop.n == 2 && fabs(c->loop.v[0].bulge) == 1 &&
        c->loop.v[1].bulge == c->loop.v[0].bulge) {
        const mg_vertex *v = c->loop.v;
        s->kind = MG_STOCK_CYLINDER;
        s->base = mg_frame_to_world(&s->frame, 0.5 * (v[0].x + v[1].x), 0.5 * (v[0].y + v[1].y), 0);
        s->axis = n;
        s->radius = 0.5 * hypot(v[1].x - v[0].x, v[1].y - v[0].y);
        s->length = s->height;
    } else if (c->kind == MG_CSG_LOOP && c->loop.n == 4 && zeros == 2) {
        const mg_vertex *v = c->loop.v;
        bool rectish = true;
        for (int k = 0; k < 4; k++) {
            const mg_vertex *a = &v[k], *b = &v[(k + 1) % 4];
            rectish &= a->bulge == 0 && ((a->x == b->x) != (a->y == b->y));
        }
        if (!rectish)
            return;
        s->kind = MG_STOCK_BOX;
        s->min = (mg_vec3){INFINITY, INFINITY, INFINITY};
        s->max = (mg_vec3){-INFINITY, -INFINITY, -INFINITY};
        for (int k = 0; k < 8; k++) {
            mg_vec3 q = mg_frame_to_world(&s->frame, v[k & 3].x, v[k & 3].y, (k & 4) ? s->height : 0);
            s->min = (mg_vec3){fmin(s->min.x, q.x), fmin(s->min.y, q.y), fmin(s->min.z, q.z)};
            s->max = (mg_vec3){fmax(s->max.x, q.x), fmax(s->max.y, q.y), fmax(s->max.z, q.z)};
        }
    } else {
        return;
    }
    mg_csg_free(s->profile);
    s->profile = NULL;
}

/* Make j what a JSON round trip should give back exactly: parsed models are already in
 * canonical form (mg_csg_normalize), morphology and planes inside the stock travel in the
 * x-migumi block; only an extrusion stock that is really a box or a cylinder reads back
 * as that (the same solid). Returns false when nothing was left to compare. */
static bool canon_for_json(mg_joint *j)
{
    for (size_t i = 0; i < j->nparts; i++)
        if (j->parts[i].stock.kind == MG_STOCK_EXTRUDE && !has_morph(j->parts[i].stock.profile))
            canon_stock(&j->parts[i].stock);
    return j->nparts > 0;
}

static int check_mxg_dir(const char *dir, int *json_done)
{
    DIR *d = opendir(dir);
    if (!d)
        return 0;
    char *names[256];
    int n = 0;
    struct dirent *de;
    while ((de = readdir(d)) && n < 256) {
        size_t l = strlen(de->d_name);
        if (l > 4 && strcmp(de->d_name + l - 4, ".mxg") == 0)
            names[n++] = mg_strdup(de->d_name);
    }
    closedir(d);
    for (int i = 0; i < n; i++) {
        char path[2048];
        snprintf(path, sizeof path, "%s/%s", dir, names[i]);
        mg_joint *j = NULL;
        mg_error e;
        mg_error_clear(&e);
        if (mg_mxg_load(path, NULL, 0, &j, &e) != MG_OK)
            fail_msg("%s does not load: %d:%d: %s", path, e.line, e.col, e.msg);
        mg_joint *b = via_mxg(j);
        assert_equal_joints(j, b, path);
        mg_joint_free(b);
        if (canon_for_json(j)) {
            b = via_json(j, NULL);
            assert_equal_joints(j, b, path);
            mg_joint_free(b);
            (*json_done)++;
        } else {
            print_message("%s: not exportable to MiGumi JSON (morphology in a stock)\n", path);
        }
        mg_joint_free(j);
        free(names[i]);
    }
    return n;
}

/* Extrusions that are boxes or cylinders read back as such (same solid). */
static void test_stock_recognition(void **state)
{
    (void)state;
    mg_joint *j = mg_joint_new();
    mg_stock ex;
    memset(&ex, 0, sizeof ex);
    ex.kind = MG_STOCK_EXTRUDE;
    assert_int_equal(mg_frame_from_normal((mg_vec3){5, 0, 0}, (mg_vec3){-1, 0, 0}, &ex.frame, NULL), MG_OK);
    ex.height = 40;
    ex.profile = op(MG_CSG_COMPLEMENT, 1, rect(-3, 1, 7, 2.5));
    add_part(j, "a", ex);
    memset(&ex, 0, sizeof ex);
    ex.kind = MG_STOCK_EXTRUDE;
    assert_int_equal(mg_frame_from_normal((mg_vec3){1, 2, 3}, (mg_vec3){1, 1, 1}, &ex.frame, NULL), MG_OK);
    ex.height = 4;
    ex.profile = circle(0.5, -0.25, 9);
    add_part(j, "b", ex);
    mg_joint *back = via_json(j, NULL);
    assert_int_equal(back->parts[0].stock.kind, MG_STOCK_BOX);
    assert_int_equal(back->parts[1].stock.kind, MG_STOCK_CYLINDER);
    /* -X: u = -Y, v = +Z; x in [-3, 7] -> Y in [-7, 3]; z in [0, 40] -> X in [-35, 5]. */
    assert_near(back->parts[0].stock.min.x, -35, TOL);
    assert_near(back->parts[0].stock.min.y, -7, TOL);
    assert_near(back->parts[0].stock.max.z, 2.5, TOL);
    canon_stock(&j->parts[0].stock);
    canon_stock(&j->parts[1].stock);
    assert_equal_joints(j, back, "recognised stocks");
    mg_joint_free(back);
    mg_joint_free(j);
}

static void test_example_files(void **state)
{
    (void)state;
    int json_done = 0;
    /* Every valid .mxg of the project (tests/bad holds the malformed corpus). */
    int n = check_mxg_dir(MG_SOURCE_DIR "/tests/examples", &json_done);
    n += check_mxg_dir(MG_SOURCE_DIR "/tests/assembly", &json_done);
    n += check_mxg_dir(MG_SOURCE_DIR "/joints", &json_done);
    print_message("round-tripped %d .mxg files (%d through JSON)\n", n, json_done);
    assert_true(n >= 36);
    assert_int_equal(json_done, n);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_code_json),
        cmocka_unit_test(test_code_mxg),
        cmocka_unit_test(test_deterministic),
        cmocka_unit_test(test_cut_inside_stock),
        cmocka_unit_test(test_morphology),
        cmocka_unit_test(test_random_rotations),
        cmocka_unit_test(test_reference_projects),
        cmocka_unit_test(test_stock_recognition),
        cmocka_unit_test(test_example_files),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
