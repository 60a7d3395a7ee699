/* MiGumi editor JSON import: the four reference projects and the error paths. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "testutil.h"
#include "migumi/mxg.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define REF MG_SOURCE_DIR "/tests/data/reference-projects/"

/* ---- helpers: inside/outside by even-odd on arc-discretised loops ---- */

static bool in_loop(const mg_loop *l, double px, double py)
{
    bool in = false;
    for (size_t i = 0; i < l->n; i++) {
        mg_vertex a = l->v[i], b = l->v[(i + 1) % l->n];
        mg_arc arc;
        int steps = mg_seg_arc(a, b, &arc) ? 256 : 1;
        double x0 = a.x, y0 = a.y;
        for (int k = 1; k <= steps; k++) {
            double x1, y1;
            if (k == steps) {
                x1 = b.x;
                y1 = b.y;
            } else {
                double t = arc.a0 + arc.sweep * k / steps;
                x1 = arc.c.x + arc.r * cos(t);
                y1 = arc.c.y + arc.r * sin(t);
            }
            if ((y0 > py) != (y1 > py) && px < x0 + (py - y0) * (x1 - x0) / (y1 - y0))
                in = !in;
            x0 = x1;
            y0 = y1;
        }
    }
    return in;
}

static bool in_csg(const mg_csg *c, double x, double y)
{
    switch (c->kind) {
    case MG_CSG_LOOP:
        return in_loop(&c->loop, x, y);
    case MG_CSG_UNION:
        for (size_t k = 0; k < c->nkids; k++)
            if (in_csg(c->kids[k], x, y))
                return true;
        return false;
    case MG_CSG_INTERSECTION:
        for (size_t k = 0; k < c->nkids; k++)
            if (!in_csg(c->kids[k], x, y))
                return false;
        return true;
    case MG_CSG_DIFFERENCE:
        if (!in_csg(c->kids[0], x, y))
            return false;
        for (size_t k = 1; k < c->nkids; k++)
            if (in_csg(c->kids[k], x, y))
                return false;
        return true;
    case MG_CSG_COMPLEMENT:
        return !in_csg(c->kids[0], x, y);
    default:
        fail_msg("unexpected csg kind %d", (int)c->kind);
    }
    return false;
}

static bool in_extrude(const mg_stock *s, mg_vec3 p)
{
    mg_vec3 q = mg_frame_to_local(&s->frame, p);
    return q.z >= 0 && q.z <= s->height && in_csg(s->profile, q.x, q.y);
}

static size_t count_loops(const mg_csg *c)
{
    size_t n = c->kind == MG_CSG_LOOP;
    for (size_t k = 0; k < c->nkids; k++)
        n += count_loops(c->kids[k]);
    return n;
}

static void assert_vec(mg_vec3 a, double x, double y, double z)
{
    assert_near(a.x, x, 1e-9);
    assert_near(a.y, y, 1e-9);
    assert_near(a.z, z, 1e-9);
}

static bool has_warning(const mg_warnings *w, const char *needle)
{
    for (size_t i = 0; i < w->count; i++)
        if (strstr(w->items[i], needle))
            return true;
    return false;
}

/* JSON written with ' for " (readable in C). */
static mg_status import_q(const char *q, mg_joint **j, mg_warnings *w, mg_error *e)
{
    char *s = mg_strdup(q);
    for (char *p = s; *p; p++)
        if (*p == '\'')
            *p = '"';
    mg_status st = mg_json_import(s, strlen(s), "inline.json", NULL, j, w, e);
    free(s);
    return st;
}

/* ---- the reference projects ---- */

static void test_project1(void **state)
{
    (void)state;
    mg_joint *j = NULL;
    mg_warnings w = {0};
    mg_error e;
    mg_error_clear(&e);
    assert_int_equal(mg_json_import_file(REF "project-1.json", NULL, &j, &w, &e), MG_OK);
    assert_int_equal(j->nparts, 2);
    const mg_part *base = &j->parts[0], *sub = &j->parts[1];
    assert_string_equal(base->name, "base");
    assert_string_equal(sub->name, "subtr");
    /* base: Rectangle2D 1x1 on +Y, height 2 -> box X,Z in [-15, 15], Y in [0, 60]. */
    assert_int_equal(base->stock.kind, MG_STOCK_BOX);
    assert_vec(base->stock.min, -15, 0, -15);
    assert_vec(base->stock.max, 15, 60, 15);
    assert_int_equal(base->ncuts, 0);
    /* subtr: a bare LHF with a union sketch -> extrude stock on +Z from z = -0.55. */
    assert_int_equal(sub->stock.kind, MG_STOCK_EXTRUDE);
    assert_int_equal(sub->ncuts, 0);
    assert_vec(sub->stock.frame.origin, 0, 45, -16.5);
    assert_vec(sub->stock.frame.n, 0, 0, 1);
    assert_vec(sub->stock.frame.u, 0, -1, 0);
    assert_near(sub->stock.height, 33, 1e-9);
    assert_int_equal(sub->stock.profile->kind, MG_CSG_UNION);
    assert_int_equal(count_loops(sub->stock.profile), 2);
    /* The documented check points (units -> mm). */
    assert_true(in_extrude(&sub->stock, (mg_vec3){0, 1.25 * 30, 0}));
    assert_true(in_extrude(&sub->stock, (mg_vec3){0.2 * 30, 1.9 * 30, 0}));
    assert_false(in_extrude(&sub->stock, (mg_vec3){0.2 * 30, 1.2 * 30, 0}));
    assert_false(in_extrude(&sub->stock, (mg_vec3){0, 1.25 * 30, 0.6 * 30}));
    /* One state, 0, the assembled one: no displaced states. */
    assert_int_equal(j->nstates, 0);
    assert_near(j->tool_radius, MG_DEFAULT_TOOL_RADIUS, 0);
    mg_joint_free(j);
    mg_warnings_free(&w);
}

static void test_project1_units(void **state)
{
    (void)state;
    mg_joint *j = NULL;
    mg_error e;
    mg_json_options o = {25.4};
    assert_int_equal(mg_json_import_file(REF "project-1.json", &o, &j, NULL, &e), MG_OK);
    assert_vec(j->parts[0].stock.max, 12.7, 50.8, 12.7);
    mg_joint_free(j);
}

static void test_project(void **state)
{
    (void)state;
    mg_joint *j = NULL;
    mg_warnings w = {0};
    mg_error e;
    assert_int_equal(mg_json_import_file(REF "project.json", NULL, &j, &w, &e), MG_OK);
    assert_int_equal(j->nparts, 1);
    const mg_part *p = &j->parts[0];
    assert_string_equal(p->name, "base");
    assert_int_equal(p->stock.kind, MG_STOCK_EXTRUDE);
    assert_near(p->stock.height, 22.5, 1e-12);
    assert_vec(p->stock.frame.n, 0, 1, 0);
    assert_vec(p->stock.frame.u, -1, 0, 0);
    /* The root Complement is dropped: A - (B, C, D), 4 loops. */
    assert_true(has_warning(&w, "Complement"));
    assert_true(has_warning(&w, "defa0d7a-5ccd-45bb-adbd-80127f8d3a6b") ||
                has_warning(&w, "3cd2598f-4836-4492-81a1-a5bb2fadfb08"));
    const mg_csg *c = p->stock.profile;
    assert_int_equal(c->kind, MG_CSG_DIFFERENCE);
    assert_int_equal(c->nkids, 4);
    assert_int_equal(count_loops(c), 4);
    assert_int_equal(c->kids[0]->loop.n, 6);
    assert_near(c->kids[0]->loop.v[0].x, 0.75 * 30, 1e-12);
    assert_near(c->kids[0]->loop.v[1].bulge, 0.5, 0);
    /* Sketch bounding box x in [-0.25, 1.75], y in [-0.25, 1.25] (units). */
    mg_bbox2 bb = mg_csg_bbox(c);
    assert_near(bb.minx, -0.25 * 30, 1e-6);
    assert_near(bb.maxx, 1.75 * 30, 1e-6);
    assert_near(bb.miny, -0.25 * 30, 1e-6);
    assert_near(bb.maxy, 1.25 * 30, 1e-6);
    /* Ring material vs the holes, in world coordinates: X = -x, Z = y. */
    assert_true(in_extrude(&p->stock, (mg_vec3){0.1 * 30, 10, 0.5 * 30}));    /* left ring */
    assert_true(in_extrude(&p->stock, (mg_vec3){-0.3 * 30, 10, 0.5 * 30}));   /* ring 2 band */
    assert_false(in_extrude(&p->stock, (mg_vec3){-0.75 * 30, 10, 0.5 * 30})); /* hole B */
    assert_false(in_extrude(&p->stock, (mg_vec3){-1.35 * 30, 10, 0.5 * 30})); /* hole C */
    assert_false(in_extrude(&p->stock, (mg_vec3){-0.15 * 30, 10, 0.5 * 30})); /* hole D */
    assert_true(in_extrude(&p->stock, (mg_vec3){-1.6 * 30, 10, 0.5 * 30}));   /* right ring */
    assert_false(in_extrude(&p->stock, (mg_vec3){0.1 * 30, 23, 0.5 * 30}));   /* above */
    assert_false(in_extrude(&p->stock, (mg_vec3){0.3 * 30, 10, 0.5 * 30}));   /* outside */
    assert_int_equal(j->nstates, 0);
    mg_joint_free(j);
    mg_warnings_free(&w);
}

static void test_guide_2025(void **state)
{
    (void)state;
    mg_joint *j = NULL;
    mg_error e;
    assert_int_equal(mg_json_import_file(REF "guide-2025-02-16.json", NULL, &j, NULL, &e), MG_OK);
    assert_int_equal(j->nparts, 1);
    const mg_part *p = &j->parts[0];
    assert_int_equal(p->stock.kind, MG_STOCK_EXTRUDE);
    assert_near(p->stock.height, 15, 1e-12);
    const mg_csg *u = p->stock.profile;
    assert_int_equal(u->kind, MG_CSG_UNION);
    assert_int_equal(u->nkids, 3);
    /* Connection beats data: size = Vec2(0.5, 0.5) * 0.5 = 0.25 x 0.25, not [0.25, 1.5]. */
    const mg_loop *r = &u->kids[0]->loop;
    assert_int_equal(r->n, 4);
    assert_near(r->v[0].x, -3.75, 1e-12);
    assert_near(r->v[0].y, -3.75, 1e-12);
    assert_near(r->v[2].x, 3.75, 1e-12);
    assert_near(r->v[2].y, 3.75, 1e-12);
    /* Circle radius from the UniformFloat 0.91 (not the data 0.5), moved by (-1, 0). */
    const mg_loop *ci = &u->kids[1]->loop;
    assert_int_equal(ci->n, 2);
    assert_near(ci->v[0].x, -30 - 27.3, 1e-9);
    assert_near(ci->v[1].x, -30 + 27.3, 1e-9);
    assert_near(ci->v[0].bulge, 1, 0);
    /* The PolyLine2D triangle. */
    const mg_loop *t = &u->kids[2]->loop;
    assert_int_equal(t->n, 3);
    assert_near(t->v[0].y, -15, 1e-12);
    assert_near(t->v[0].bulge, 0.2, 0);
    /* World: circle centre at X = +1 unit. */
    assert_true(in_extrude(&p->stock, (mg_vec3){30, 7, 0}));
    assert_true(in_extrude(&p->stock, (mg_vec3){30 + 27, 7, 0}));
    assert_false(in_extrude(&p->stock, (mg_vec3){30 + 28, 7, 0}));
    mg_joint_free(j);
}

static void test_guide_rejected(void **state)
{
    (void)state;
    mg_joint *j = NULL;
    mg_error e;
    mg_error_clear(&e);
    assert_int_equal(mg_json_import_file(REF "guide.json", NULL, &j, NULL, &e), MG_ERR_INPUT);
    assert_null(j);
    /* The stock (Cuboid3D, a known 3D box) is fine; the cut's AARotate3D is not. */
    assert_string_equal(e.node, "c0890e875c0fa241");
    assert_non_null(strstr(e.msg, "unknown node type 'AARotate3D'"));
    char buf[2048];
    mg_error_format(&e, buf, sizeof buf);
    assert_non_null(strstr(buf, "guide.json: node c0890e875c0fa241: error: unknown node type"));
}

/* ---- error paths ---- */

static void test_malformed(void **state)
{
    (void)state;
    const char *bad = "{\n  \"moduleList\": {\n    \"m\": [1, 2,, 3]\n  }\n}\n";
    mg_joint *j = NULL;
    mg_error e;
    mg_error_clear(&e);
    assert_int_equal(mg_json_import(bad, strlen(bad), "bad.json", NULL, &j, NULL, &e), MG_ERR_INPUT);
    assert_null(j);
    assert_int_equal(e.line, 3);
    assert_true(e.col > 0);
    assert_string_equal(e.file, "bad.json");
    /* Not a project at all. */
    assert_int_equal(mg_json_import("[1]", 3, "x.json", NULL, &j, NULL, &e), MG_ERR_INPUT);
    assert_int_equal(mg_json_import("{}", 2, "x.json", NULL, &j, NULL, &e), MG_ERR_INPUT);
    assert_non_null(strstr(e.msg, "moduleList"));
}

/* A one-part module around a sketch given as extra nodes; the sketch root is node 's'. */
#define PART_HEAD \
    "{'moduleList': {'m': {'nodes': [" \
    "{'id': 'g', 'name': 'RegisterGeometry', 'data': {'name': 'p', 'bbox': [1, 1, 1]}}," \
    "{'id': 'l', 'name': 'LinkedHeightField3D', 'data': {}}," \
    "{'id': 'pl', 'name': 'Plane3D', 'data': {'origin': [0, 0, 0], 'normal': [0, 0, 1]}}," \
    "{'id': 'ah', 'name': 'ApplyHeight', 'data': {'height': [1]}},"
#define PART_CONN \
    "], 'connections': [" \
    "{'source': 'l', 'sourceOutput': 'expr', 'target': 'g', 'targetInput': 'expr'}," \
    "{'source': 'pl', 'sourceOutput': 'expr', 'target': 'l', 'targetInput': 'plane'}," \
    "{'source': 'ah', 'sourceOutput': 'expr', 'target': 'l', 'targetInput': 'apply_height'}," \
    "{'source': 's', 'sourceOutput': 'expr', 'target': 'ah', 'targetInput': 'expr'}"
#define PART_TAIL "]}}}"

static void test_unknown_type(void **state)
{
    (void)state;
    mg_joint *j = NULL;
    mg_error e;
    mg_error_clear(&e);
    assert_int_equal(import_q(PART_HEAD "{'id': 's', 'name': 'SuperEllipse2D', 'data': {}}" PART_CONN PART_TAIL,
                              &j, NULL, &e),
                     MG_ERR_INPUT);
    assert_string_equal(e.node, "s");
    assert_non_null(strstr(e.msg, "unknown node type 'SuperEllipse2D'"));
    /* A dangling unknown node is ignored. */
    assert_int_equal(import_q(PART_HEAD "{'id': 's', 'name': 'Circle2D', 'data': {'radius': 0.5}},"
                                        "{'id': 'zz', 'name': 'Frobnicate', 'data': {}}" PART_CONN PART_TAIL,
                              &j, NULL, &e),
                     MG_OK);
    assert_int_equal(j->parts[0].stock.kind, MG_STOCK_CYLINDER);
    assert_near(j->parts[0].stock.radius, 15, 1e-12);
    assert_near(j->parts[0].stock.length, 30, 1e-12);
    assert_vec(j->parts[0].stock.axis, 0, 0, 1);
    mg_joint_free(j);
}

static void test_missing_param(void **state)
{
    (void)state;
    mg_joint *j = NULL;
    mg_error e;
    mg_error_clear(&e);
    assert_int_equal(import_q(PART_HEAD "{'id': 's', 'name': 'Rectangle2D', 'data': {}}" PART_CONN PART_TAIL,
                              &j, NULL, &e),
                     MG_ERR_INPUT);
    assert_string_equal(e.node, "s");
    assert_non_null(strstr(e.msg, "missing parameter 'size'"));
    /* A missing input socket. */
    assert_int_equal(import_q(PART_HEAD "{'id': 's', 'name': 'Translate2D', 'data': {'param': [0, 0]}}" PART_CONN
                                  PART_TAIL,
                              &j, NULL, &e),
                     MG_ERR_INPUT);
    assert_string_equal(e.node, "s");
    assert_non_null(strstr(e.msg, "missing input 'expr'"));
    /* Wrong shape of value. */
    assert_int_equal(import_q(PART_HEAD "{'id': 's', 'name': 'Rectangle2D', 'data': {'size': [1, 2, 3]}}" PART_CONN
                                  PART_TAIL,
                              &j, NULL, &e),
                     MG_ERR_INPUT);
    assert_non_null(strstr(e.msg, "2-vector"));
}

static void test_cycle(void **state)
{
    (void)state;
    mg_joint *j = NULL;
    mg_error e;
    mg_error_clear(&e);
    assert_int_equal(import_q(PART_HEAD "{'id': 's', 'name': 'Union', 'data': {}},"
                                        "{'id': 't', 'name': 'Translate2D', 'data': {'param': [0, 0]}}" PART_CONN
                                        ",{'source': 't', 'sourceOutput': 'expr', 'target': 's', 'targetInput': 'expr'}"
                                        ",{'source': 's', 'sourceOutput': 'expr', 'target': 't', 'targetInput': 'expr'}"
                                            PART_TAIL,
                              &j, NULL, &e),
                     MG_ERR_INPUT);
    assert_non_null(strstr(e.msg, "cycle"));
    /* A value cycle: Float fed by a BinaryOperator fed by the Float. */
    assert_int_equal(import_q(PART_HEAD "{'id': 's', 'name': 'Circle2D', 'data': {'radius': 1}},"
                                        "{'id': 'b', 'name': 'BinaryOperator', 'data': {'op': 'ADD', 'expr_1': 1}}" PART_CONN
                                        ",{'source': 'b', 'sourceOutput': 'expr', 'target': 's', 'targetInput': 'radius'}"
                                        ",{'source': 'b', 'sourceOutput': 'expr', 'target': 'b', 'targetInput': 'expr_0'}"
                                            PART_TAIL,
                              &j, NULL, &e),
                     MG_ERR_INPUT);
    assert_non_null(strstr(e.msg, "cycle"));
    assert_string_equal(e.node, "b");
}

static void test_nonfinite(void **state)
{
    (void)state;
    mg_joint *j = NULL;
    mg_error e;
    mg_error_clear(&e);
    /* jansson rejects NaN/Infinity literals and overflowing reals. */
    assert_int_equal(import_q(PART_HEAD "{'id': 's', 'name': 'Circle2D', 'data': {'radius': NaN}}" PART_CONN PART_TAIL,
                              &j, NULL, &e),
                     MG_ERR_INPUT);
    assert_int_equal(import_q(PART_HEAD "{'id': 's', 'name': 'Circle2D', 'data': {'radius': 1e999}}" PART_CONN
                                  PART_TAIL,
                              &j, NULL, &e),
                     MG_ERR_INPUT);
    /* Computed non-finite values. */
    assert_int_equal(import_q(PART_HEAD "{'id': 's', 'name': 'Circle2D', 'data': {}},"
                                        "{'id': 'b', 'name': 'BinaryOperator', 'data': {'operator': 'MUL', 'expr1': 1e300, 'expr2': 1e300}}" PART_CONN
                                        ",{'source': 'b', 'sourceOutput': 'expr', 'target': 's', 'targetInput': 'radius'}"
                                            PART_TAIL,
                              &j, NULL, &e),
                     MG_ERR_INPUT);
    assert_string_equal(e.node, "b");
    assert_non_null(strstr(e.msg, "not finite"));
    assert_int_equal(import_q(PART_HEAD "{'id': 's', 'name': 'Circle2D', 'data': {}},"
                                        "{'id': 'b', 'name': 'BinaryOperator', 'data': {'op': 'DIV', 'expr_0': 1, 'expr_1': [0]}}" PART_CONN
                                        ",{'source': 'b', 'sourceOutput': 'expr', 'target': 's', 'targetInput': 'radius'}"
                                            PART_TAIL,
                              &j, NULL, &e),
                     MG_ERR_INPUT);
    assert_non_null(strstr(e.msg, "division by zero"));
}

static void test_bad_height(void **state)
{
    (void)state;
    const char *q = "{'moduleList': {'m': {'nodes': ["
                    "{'id': 'g', 'name': 'RegisterGeometry', 'data': {'name': 'p'}},"
                    "{'id': 'l', 'name': 'LinkedHeightField3D', 'data': {}},"
                    "{'id': 'pl', 'name': 'PlaneV23D', 'data': {'origin': [0, 0, 0], 'normal': [0, 0, 1]}},"
                    "{'id': 'ah', 'name': 'ApplyHeight', 'data': {'height': -0.5}},"
                    "{'id': 's', 'name': 'Circle2D', 'data': {'radius': 1}}" PART_CONN PART_TAIL;
    mg_joint *j = NULL;
    mg_error e;
    mg_error_clear(&e);
    assert_int_equal(import_q(q, &j, NULL, &e), MG_ERR_INPUT);
    assert_string_equal(e.node, "ah");
    assert_non_null(strstr(e.msg, "height"));
}

/* Variable nodes, value encodings, zero-length segments, 2D transforms. */
static void test_values_and_sketch_ops(void **state)
{
    (void)state;
    const char *q =
        "{'graph': {'moduleList': [{'name': 'other', 'nodes': [], 'connections': []}, {'name': 'migumi', 'nodes': ["
        "{'id': 'g', 'name': 'RegisterGeometry', 'data': {'name': 'my part!', 'bbox': [1, 1, 1]}},"
        "{'id': 'l', 'name': 'LinkedHeightField3D', 'data': {}},"
        "{'id': 'pl', 'name': 'PlaneV23D', 'data': {'origin': {'type': 'tuple', 'data': [0, 0, 0]}, 'normal': [0, 0, 2]}},"
        "{'id': 'ah', 'name': 'ApplyHeight', 'data': {'height': 1}},"
        "{'id': 's', 'name': 'EulerRotate2D', 'data': {'angle': 1.5707963267948966}},"
        "{'id': 't', 'name': 'Translate2D', 'data': {'offset': [1, 0]}},"
        "{'id': 'poly', 'name': 'PolyArc2D', 'data': {'points': [[0, 0, 0], [1, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 0]]}},"
        "{'id': 'v', 'name': 'Vec3', 'data': {'x': 0, 'y': 0, 'z': 0}},"
        "{'id': 'f', 'name': 'Float', 'data': {'value': [0.5]}}"
        "], 'connections': ["
        "{'source': 'l', 'sourceOutput': 'expr', 'target': 'g', 'targetInput': 'expr'},"
        "{'source': 'pl', 'sourceOutput': 'expr', 'target': 'l', 'targetInput': 'plane'},"
        "{'source': 'ah', 'sourceOutput': 'expr', 'target': 'l', 'targetInput': 'apply_height'},"
        "{'source': 's', 'sourceOutput': 'expr', 'target': 'ah', 'targetInput': 'expr'},"
        "{'source': 't', 'sourceOutput': 'expr', 'target': 's', 'targetInput': 'expr'},"
        "{'source': 'poly', 'sourceOutput': 'expr', 'target': 't', 'targetInput': 'expr'},"
        "{'source': 'v', 'sourceOutput': 'expr', 'target': 'pl', 'targetInput': 'origin'},"
        "{'source': 'f', 'sourceOutput': 'expr', 'target': 'ah', 'targetInput': 'height'}"
        "]}]}}";
    mg_joint *j = NULL;
    mg_warnings w = {0};
    mg_error e;
    mg_error_clear(&e);
    assert_int_equal(import_q(q, &j, &w, &e), MG_OK);
    assert_string_equal(j->parts[0].name, "my_part_");
    assert_true(has_warning(&w, "renamed"));
    assert_true(has_warning(&w, "zero-length"));
    const mg_stock *s = &j->parts[0].stock;
    /* Unit square [0,1]^2 moved by (1, 0), then turned by -90 degrees (GLSL): [0,1]x[-2,-1]. */
    assert_int_equal(s->kind, MG_STOCK_BOX);
    assert_near(s->max.z - s->min.z, 15, 1e-12);
    /* Frame +Z: world X = y, world Y = -x. Sketch x in [0,30], y in [-60,-30]. */
    assert_near(s->min.x, -60, 1e-9);
    assert_near(s->max.x, -30, 1e-9);
    assert_near(s->min.y, -30, 1e-9);
    assert_near(s->max.y, 0, 1e-9);
    mg_joint_free(j);
    mg_warnings_free(&w);
}

/* A box stock with cuts: cases A (far end outside), B (origin end outside), C (neither). */
#define CUT_JSON(oz, h)                                                                                  \
    "{'moduleList': {'m': {'nodes': ["                                                                   \
    "{'id': 'g', 'name': 'RegisterGeometry', 'data': {'name': 'p'}},"                                    \
    "{'id': 'd', 'name': 'Difference', 'data': {}},"                                                     \
    "{'id': 'l', 'name': 'LinkedHeightField3D', 'data': {}},"                                            \
    "{'id': 'pl', 'name': 'Plane3D', 'data': {'origin': [0, 0, 0], 'normal': [0, 0, 1]}},"               \
    "{'id': 'ah', 'name': 'ApplyHeight', 'data': {'height': [1]}},"                                      \
    "{'id': 'r', 'name': 'Rectangle2D', 'data': {'size': [1, 1]}},"                                      \
    "{'id': 'cl', 'name': 'LinkedHeightField3D', 'data': {}},"                                           \
    "{'id': 'cp', 'name': 'Plane3D', 'data': {'origin': [0, 0, " #oz "], 'normal': [0, 0, 1]}},"         \
    "{'id': 'ca', 'name': 'ApplyHeight', 'data': {'height': [" #h "]}},"                                 \
    "{'id': 'ct', 'name': 'Translate2D', 'data': {'param': [0.25, 0]}},"                                 \
    "{'id': 'cs', 'name': 'PolyLine2D', 'data': {'points': [[0, 0, 0.5], [0.2, 0, 0], [0, 0.1, 0]]}},"   \
    "{'id': 'st', 'name': 'RegisterState', 'data': {'state': [0]}},"                                     \
    "{'id': 'ng', 'name': 'NamedGeometry', 'data': {'name': 'p'}}"                                       \
    "], 'connections': ["                                                                                \
    "{'source': 'd', 'sourceOutput': 'expr', 'target': 'g', 'targetInput': 'expr'},"                     \
    "{'source': 'l', 'sourceOutput': 'expr', 'target': 'd', 'targetInput': 'expr1'},"                    \
    "{'source': 'cl', 'sourceOutput': 'expr', 'target': 'd', 'targetInput': 'expr2'},"                   \
    "{'source': 'pl', 'sourceOutput': 'expr', 'target': 'l', 'targetInput': 'plane'},"                   \
    "{'source': 'ah', 'sourceOutput': 'expr', 'target': 'l', 'targetInput': 'apply_height'},"            \
    "{'source': 'r', 'sourceOutput': 'expr', 'target': 'ah', 'targetInput': 'expr'},"                    \
    "{'source': 'cp', 'sourceOutput': 'expr', 'target': 'cl', 'targetInput': 'plane'},"                  \
    "{'source': 'ca', 'sourceOutput': 'expr', 'target': 'cl', 'targetInput': 'apply_height'},"           \
    "{'source': 'ct', 'sourceOutput': 'expr', 'target': 'ca', 'targetInput': 'expr'},"                   \
    "{'source': 'cs', 'sourceOutput': 'expr', 'target': 'ct', 'targetInput': 'expr'},"                   \
    "{'source': 'ng', 'sourceOutput': 'expr', 'target': 'st', 'targetInput': 'expr'}"                    \
    "]}}}"

static void test_cut_cases(void **state)
{
    (void)state;
    mg_joint *j = NULL;
    mg_warnings w = {0};
    mg_error e;
    mg_error_clear(&e);
    /* A: plane at z = 0.6 with height 0.5 reaches past the top face z = 1: open upward. */
    assert_int_equal(import_q(CUT_JSON(0.6, 0.5), &j, &w, &e), MG_OK);
    assert_int_equal(j->parts[0].ncuts, 1);
    const mg_cut *c = &j->parts[0].cuts[0];
    assert_string_equal(c->name, "cut1");
    assert_true(isnan(c->radius));
    assert_vec(c->frame.origin, 0, 0, 33);
    assert_vec(c->frame.n, 0, 0, 1);
    assert_near(c->depth, 15, 1e-12);
    assert_near(c->profile->loop.v[0].x, 7.5, 1e-12);
    assert_near(c->profile->loop.v[0].bulge, 0.5, 0);
    assert_int_equal(w.count, 0);
    mg_joint_free(j);
    /* B: from below, plane at -0.1 with height 0.5: open toward -Z, sketch mirrored. */
    assert_int_equal(import_q(CUT_JSON(-0.1, 0.5), &j, &w, &e), MG_OK);
    c = &j->parts[0].cuts[0];
    assert_vec(c->frame.origin, 0, 0, -3);
    assert_vec(c->frame.n, 0, 0, -1);
    assert_vec(c->frame.u, 0, 1, 0);
    assert_vec(c->frame.v, 1, 0, 0);
    assert_near(c->depth, 15, 1e-12);
    assert_near(c->profile->loop.v[0].x, -7.5, 1e-12);
    assert_near(c->profile->loop.v[0].bulge, -0.5, 0);
    /* The same world point either way: sketch (x, y) -> world. */
    mg_vec3 p = mg_frame_to_world(&c->frame, c->profile->loop.v[1].x, c->profile->loop.v[1].y, 0);
    assert_vec(p, 0, -13.5, -3);
    assert_int_equal(w.count, 0);
    mg_joint_free(j);
    /* C: entirely inside the stock: warning naming the node. */
    assert_int_equal(import_q(CUT_JSON(0.2, 0.5), &j, &w, &e), MG_OK);
    assert_true(has_warning(&w, "node cl"));
    assert_true(has_warning(&w, "blind internal pocket"));
    c = &j->parts[0].cuts[0];
    assert_vec(c->frame.n, 0, 0, 1);
    assert_vec(c->frame.origin, 0, 0, 21);
    mg_joint_free(j);
    mg_warnings_free(&w);
}

/* States: placement trees, signs, rotations. */
static void test_states(void **state)
{
    (void)state;
    const char *q =
        "{'moduleList': {'m': {'nodes': ["
        "{'id': 'g', 'name': 'RegisterGeometry', 'data': {'name': 'a'}},"
        "{'id': 'g2', 'name': 'RegisterGeometry', 'data': {'name': 'b'}},"
        "{'id': 'b3', 'name': 'Box3D', 'data': {'size': [0.5, 0.5, 1]}},"
        "{'id': 'st0', 'name': 'RegisterState', 'data': {'state': [0]}},"
        "{'id': 'u0', 'name': 'Union', 'data': {}},"
        "{'id': 'na0', 'name': 'NamedGeometry', 'data': {'name': 'a'}},"
        "{'id': 'nb0', 'name': 'NamedGeometry', 'data': {'name': 'b'}},"
        "{'id': 'st2', 'name': 'RegisterState', 'data': {'state': [2]}},"
        "{'id': 'r2', 'name': 'EulerRotate3D', 'data': {'param': [0, 0, 1.5707963267948966]}},"
        "{'id': 't2', 'name': 'Translate3D', 'data': {'param': [0, 0, 1]}},"
        "{'id': 'na2', 'name': 'NamedGeometry', 'data': {'name': 'a'}},"
        "{'id': 'st1', 'name': 'RegisterState', 'data': {'state': 1}},"
        "{'id': 't1', 'name': 'Translate3D', 'data': {'offset': [1, 0, 0]}},"
        "{'id': 'nb1', 'name': 'NamedGeometry', 'data': {'name': 'b'}}"
        "], 'connections': ["
        "{'source': 'b3', 'sourceOutput': 'expr', 'target': 'g', 'targetInput': 'expr'},"
        "{'source': 'b3', 'sourceOutput': 'expr', 'target': 'g2', 'targetInput': 'expr'},"
        "{'source': 'u0', 'sourceOutput': 'expr', 'target': 'st0', 'targetInput': 'expr'},"
        "{'source': 'na0', 'sourceOutput': 'expr', 'target': 'u0', 'targetInput': 'expr'},"
        "{'source': 'nb0', 'sourceOutput': 'expr', 'target': 'u0', 'targetInput': 'expr'},"
        "{'source': 'r2', 'sourceOutput': 'expr', 'target': 'st2', 'targetInput': 'expr'},"
        "{'source': 't2', 'sourceOutput': 'expr', 'target': 'r2', 'targetInput': 'expr'},"
        "{'source': 'na2', 'sourceOutput': 'expr', 'target': 't2', 'targetInput': 'expr'},"
        "{'source': 't1', 'sourceOutput': 'expr', 'target': 'st1', 'targetInput': 'expr'},"
        "{'source': 'nb1', 'sourceOutput': 'expr', 'target': 't1', 'targetInput': 'expr'}"
        "]}}}";
    mg_joint *j = NULL;
    mg_warnings w = {0};
    mg_error e;
    mg_error_clear(&e);
    assert_int_equal(import_q(q, &j, &w, &e), MG_OK);
    assert_int_equal(j->nparts, 2);
    /* Box3D: half extents. */
    assert_int_equal(j->parts[0].stock.kind, MG_STOCK_BOX);
    assert_vec(j->parts[0].stock.min, -15, -15, -30);
    assert_vec(j->parts[0].stock.max, 15, 15, 30);
    assert_int_equal(j->nstates, 2);
    assert_near(j->states[0].key, 1, 0);
    assert_near(j->states[1].key, 2, 0);
    /* State 1: Translate3D(+1 x) shows b moved by -1 unit. */
    mg_xform x = mg_joint_placement(j, 1, 1);
    assert_vec(x.t, -30, 0, 0);
    mg_xform id = mg_joint_placement(j, 0, 1);
    assert_true(mg_xform_is_identity(&id, 0));
    /* State 2: W = A(rot) A(trans) = [M | M t]; world = W^-1 = [M^T | -t]: the part is
     * turned by Rz(+90 deg) (the shape rotation Rx Ry Rz) and moved by -t. */
    x = mg_joint_placement(j, 0, 2);
    mg_vec3 p = mg_xform_apply(&x, (mg_vec3){1, 0, 0});
    assert_vec(p, 0, 1, -30);
    mg_joint_free(j);
    mg_warnings_free(&w);
}

static void test_state_errors(void **state)
{
    (void)state;
    const char *q = "{'moduleList': {'m': {'nodes': ["
                    "{'id': 'g', 'name': 'RegisterGeometry', 'data': {'name': 'a'}},"
                    "{'id': 'b3', 'name': 'Cuboid3D', 'data': {'size': [1, 1, 1]}},"
                    "{'id': 'st', 'name': 'RegisterState', 'data': {'state': [3]}},"
                    "{'id': 'n', 'name': 'NamedGeometry', 'data': {'name': 'zzz'}}"
                    "], 'connections': ["
                    "{'source': 'b3', 'sourceOutput': 'expr', 'target': 'g', 'targetInput': 'expr'},"
                    "{'source': 'n', 'sourceOutput': 'expr', 'target': 'st', 'targetInput': 'expr'}"
                    "]}}}";
    mg_joint *j = NULL;
    mg_error e;
    mg_error_clear(&e);
    assert_int_equal(import_q(q, &j, NULL, &e), MG_ERR_INPUT);
    assert_string_equal(e.node, "n");
    assert_non_null(strstr(e.msg, "zzz"));
}


/* Geometry transforms above an LHF are baked into its plane and sketch: every sketch
 * vertex lands where the transformed original would. */
static void test_geometry_transforms(void **state)
{
    (void)state;
    const char *q =
        "{'moduleList': {'m': {'nodes': ["
        "{'id': 'g', 'name': 'RegisterGeometry', 'data': {'name': 'p'}},"
        "{'id': 'tr', 'name': 'Translate3D', 'data': {'param': [1, 2, 3]}},"
        "{'id': 'rot', 'name': 'EulerRotate3D', 'data': {'param': [0.3, -0.7, 1.1]}},"
        "{'id': 'l', 'name': 'LinkedHeightField3D', 'data': {}},"
        "{'id': 'pl', 'name': 'Plane3D', 'data': {'origin': [0.1, 0.2, 0.3], 'normal': [0, 0.6, 0.8]}},"
        "{'id': 'ah', 'name': 'ApplyHeight', 'data': {'height': [0.5]}},"
        "{'id': 's', 'name': 'PolyLine2D', 'data': {'points': [[0, 0, 0.3], [1, 0, 0], [0.2, 0.7, -0.1]]}}"
        "], 'connections': ["
        "{'source': 'tr', 'sourceOutput': 'expr', 'target': 'g', 'targetInput': 'expr'},"
        "{'source': 'rot', 'sourceOutput': 'expr', 'target': 'tr', 'targetInput': 'expr'},"
        "{'source': 'l', 'sourceOutput': 'expr', 'target': 'rot', 'targetInput': 'expr'},"
        "{'source': 'pl', 'sourceOutput': 'expr', 'target': 'l', 'targetInput': 'plane'},"
        "{'source': 'ah', 'sourceOutput': 'expr', 'target': 'l', 'targetInput': 'apply_height'},"
        "{'source': 's', 'sourceOutput': 'expr', 'target': 'ah', 'targetInput': 'expr'}"
        "]}}}";
    mg_joint *j = NULL;
    mg_error e;
    mg_error_clear(&e);
    assert_int_equal(import_q(q, &j, NULL, &e), MG_OK);
    const mg_stock *st = &j->parts[0].stock;
    assert_int_equal(st->kind, MG_STOCK_EXTRUDE);
    /* Expected: world = t + Rx(ax) Ry(ay) Rz(az) (o + x u + y v + z n), in mm. */
    double ax = 0.3, ay = -0.7, az = 1.1;
    double Rx[3][3] = {{1, 0, 0}, {0, cos(ax), -sin(ax)}, {0, sin(ax), cos(ax)}};
    double Ry[3][3] = {{cos(ay), 0, sin(ay)}, {0, 1, 0}, {-sin(ay), 0, cos(ay)}};
    double Rz[3][3] = {{cos(az), -sin(az), 0}, {sin(az), cos(az), 0}, {0, 0, 1}};
    double T[3][3], R[3][3];
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
            T[a][b] = 0;
            for (int k = 0; k < 3; k++)
                T[a][b] += Ry[a][k] * Rz[k][b];
        }
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
            R[a][b] = 0;
            for (int k = 0; k < 3; k++)
                R[a][b] += Rx[a][k] * T[k][b];
        }
    mg_frame f0;
    assert_int_equal(mg_frame_from_normal((mg_vec3){3, 6, 9}, (mg_vec3){0, 0.6, 0.8}, &f0, NULL), MG_OK);
    const double pts[3][2] = {{0, 0}, {1, 0}, {0.2, 0.7}};
    for (int k = 0; k < 3; k++) {
        for (int z = 0; z <= 1; z++) {
            mg_vec3 p0 = mg_frame_to_world(&f0, pts[k][0] * 30, pts[k][1] * 30, z * 15.0);
            mg_vec3 w = {30 + R[0][0] * p0.x + R[0][1] * p0.y + R[0][2] * p0.z,
                         60 + R[1][0] * p0.x + R[1][1] * p0.y + R[1][2] * p0.z,
                         90 + R[2][0] * p0.x + R[2][1] * p0.y + R[2][2] * p0.z};
            const mg_vertex *v = &st->profile->loop.v[k];
            mg_vec3 got = mg_frame_to_world(&st->frame, v->x, v->y, z * st->height);
            assert_vec(got, w.x, w.y, w.z);
        }
    }
    assert_near(st->profile->loop.v[0].bulge, 0.3, 0); /* a rotation keeps bulges */
    mg_joint_free(j);
}

static void test_xor_export(void **state)
{
    (void)state;
    mg_joint *j = mg_joint_new();
    j->parts = calloc(1, sizeof *j->parts);
    j->nparts = 1;
    mg_part *p = &j->parts[0];
    p->name = mg_strdup("p");
    p->stock.kind = MG_STOCK_BOX;
    p->stock.min = (mg_vec3){-30, -30, 0};
    p->stock.max = (mg_vec3){30, 30, 30};
    p->cuts = calloc(1, sizeof *p->cuts);
    p->ncuts = 1;
    mg_cut *c = &p->cuts[0];
    c->name = mg_strdup("x");
    c->radius = NAN;
    c->depth = 10;
    assert_int_equal(mg_frame_from_normal((mg_vec3){0, 0, 30}, (mg_vec3){0, 0, 1}, &c->frame, NULL), MG_OK);
    mg_vertex a[4] = {{-10, -10, 0}, {10, -10, 0}, {10, 10, 0}, {-10, 10, 0}};
    mg_vertex b[4] = {{0, 0, 0}, {20, 0, 0}, {20, 20, 0}, {0, 20, 0}};
    c->profile = mg_csg_new(MG_CSG_XOR);
    mg_csg_add_kid(c->profile, mg_csg_new_loop(a, 4), NULL);
    mg_csg_add_kid(c->profile, mg_csg_new_loop(b, 4), NULL);
    mg_buf out = {0};
    mg_error e;
    assert_int_equal(mg_json_export(j, NULL, &out, &e), MG_OK);
    mg_joint *back = NULL;
    assert_int_equal(mg_json_import(out.data, out.len, "x.json", NULL, &back, NULL, &e), MG_OK);
    const mg_csg *u = back->parts[0].cuts[0].profile;
    assert_int_equal(u->kind, MG_CSG_UNION);
    assert_int_equal(u->nkids, 2);
    assert_int_equal(u->kids[0]->kind, MG_CSG_DIFFERENCE);
    /* Same set as the xor. */
    const double probe[][2] = {{-5, -5}, {5, 5}, {15, 15}, {-15, 0}, {5, -5}, {15, -5}};
    for (size_t k = 0; k < sizeof probe / sizeof probe[0]; k++) {
        bool ina = in_loop(&c->profile->kids[0]->loop, probe[k][0], probe[k][1]);
        bool inb = in_loop(&c->profile->kids[1]->loop, probe[k][0], probe[k][1]);
        assert_int_equal(in_csg(u, probe[k][0], probe[k][1]), ina != inb);
    }
    mg_buf_free(&out);
    mg_joint_free(back);
    mg_joint_free(j);
}

static void test_degenerate_shapes(void **state)
{
    (void)state;
    mg_joint *j = NULL;
    mg_error e;
    mg_error_clear(&e);
    assert_int_equal(import_q(PART_HEAD "{'id': 's', 'name': 'Circle2D', 'data': {'radius': 1e-320}}" PART_CONN
                                  PART_TAIL,
                              &j, NULL, &e),
                     MG_ERR_INPUT);
    assert_non_null(strstr(e.msg, "no area"));
    assert_int_equal(import_q(PART_HEAD "{'id': 's', 'name': 'PolyLine2D', 'data': {'points': [[0, 0], [1, 1], [2, 2]]}}"
                                  PART_CONN PART_TAIL,
                              &j, NULL, &e),
                     MG_ERR_INPUT);
    assert_non_null(strstr(e.msg, "no area"));
    assert_int_equal(import_q(PART_HEAD "{'id': 's', 'name': 'PolyLine2D', 'data': {'points': [[0, 0, 0], [0, 0, 0]]}}"
                                  PART_CONN PART_TAIL,
                              &j, NULL, &e),
                     MG_ERR_INPUT);
    assert_int_equal(import_q(PART_HEAD "{'id': 's', 'name': 'PolyLine2D', 'data': {'points': [[0, 0, 1e7], [1, 0, 0]]}}"
                                  PART_CONN PART_TAIL,
                              &j, NULL, &e),
                     MG_ERR_INPUT);
    assert_non_null(strstr(e.msg, "bulge"));
    /* A two-vertex loop of half circles is fine (a circle). */
    assert_int_equal(import_q(PART_HEAD "{'id': 's', 'name': 'PolyArc2D', 'data': {'points': [[0, 0, 1], [1, 0, 1]]}}"
                                  PART_CONN PART_TAIL,
                              &j, NULL, &e),
                     MG_OK);
    assert_int_equal(j->parts[0].stock.kind, MG_STOCK_CYLINDER);
    mg_joint_free(j);
}

/* A long chain is refused cleanly, not by overflowing the stack. */
static void test_deep_chain(void **state)
{
    (void)state;
    mg_buf b = {0};
    mg_buf_printf(&b, "{\"moduleList\": {\"m\": {\"nodes\": ["
                      "{\"id\": \"g\", \"name\": \"RegisterGeometry\", \"data\": {\"name\": \"p\"}},"
                      "{\"id\": \"l\", \"name\": \"LinkedHeightField3D\", \"data\": {}},"
                      "{\"id\": \"pl\", \"name\": \"Plane3D\", \"data\": {\"origin\": [0, 0, 0], \"normal\": [0, 0, 1]}},"
                      "{\"id\": \"ah\", \"name\": \"ApplyHeight\", \"data\": {\"height\": [1]}},"
                      "{\"id\": \"c\", \"name\": \"Circle2D\", \"data\": {\"radius\": [1]}}");
    const int n = 5000;
    for (int k = 0; k < n; k++)
        mg_buf_printf(&b, ",{\"id\": \"t%d\", \"name\": \"Translate2D\", \"data\": {\"param\": [0, 0]}}", k);
    mg_buf_printf(&b, "], \"connections\": ["
                      "{\"source\": \"l\", \"sourceOutput\": \"expr\", \"target\": \"g\", \"targetInput\": \"expr\"},"
                      "{\"source\": \"pl\", \"sourceOutput\": \"expr\", \"target\": \"l\", \"targetInput\": \"plane\"},"
                      "{\"source\": \"ah\", \"sourceOutput\": \"expr\", \"target\": \"l\", \"targetInput\": \"apply_height\"},"
                      "{\"source\": \"t0\", \"sourceOutput\": \"expr\", \"target\": \"ah\", \"targetInput\": \"expr\"},"
                      "{\"source\": \"c\", \"sourceOutput\": \"expr\", \"target\": \"t%d\", \"targetInput\": \"expr\"}",
                  n - 1);
    for (int k = 0; k + 1 < n; k++)
        mg_buf_printf(&b, ",{\"source\": \"t%d\", \"sourceOutput\": \"expr\", \"target\": \"t%d\", \"targetInput\": \"expr\"}",
                      k + 1, k);
    mg_buf_printf(&b, "]}}}");
    mg_joint *j = NULL;
    mg_error e;
    mg_error_clear(&e);
    assert_int_equal(mg_json_import(b.data, b.len, "deep.json", NULL, &j, NULL, &e), MG_ERR_INPUT);
    assert_non_null(strstr(e.msg, "nested more than"));
    mg_buf_free(&b);
}

static void test_duplicates_and_state_keys(void **state)
{
    (void)state;
    const char *q = "{'moduleList': {'m': {'nodes': ["
                    "{'id': 'g1', 'name': 'RegisterGeometry', 'data': {'name': 'a'}},"
                    "{'id': 'b1', 'name': 'Box3D', 'data': {'size': [1, 1, 1]}},"
                    "{'id': 'g2', 'name': 'RegisterGeometry', 'data': {'name': 'a'}},"
                    "{'id': 'b2', 'name': 'Box3D', 'data': {'size': [2, 2, 2]}},"
                    "{'id': 's5', 'name': 'RegisterState', 'data': {'state': [5]}},"
                    "{'id': 'n5', 'name': 'NamedGeometry', 'data': {'name': 'a'}},"
                    "{'id': 's7', 'name': 'RegisterState', 'data': {'state': [7]}},"
                    "{'id': 't7', 'name': 'Translate3D', 'data': {'param': [0, 1, 0]}},"
                    "{'id': 'n7', 'name': 'NamedGeometry', 'data': {'name': 'a'}},"
                    "{'id': 's7b', 'name': 'RegisterState', 'data': {'state': [7]}},"
                    "{'id': 't7b', 'name': 'Translate3D', 'data': {'param': [0, 0, 2]}},"
                    "{'id': 'n7b', 'name': 'NamedGeometry', 'data': {'name': 'a'}}"
                    "], 'connections': ["
                    "{'source': 'b1', 'sourceOutput': 'expr', 'target': 'g1', 'targetInput': 'expr'},"
                    "{'source': 'b2', 'sourceOutput': 'expr', 'target': 'g2', 'targetInput': 'expr'},"
                    "{'source': 'n5', 'sourceOutput': 'expr', 'target': 's5', 'targetInput': 'expr'},"
                    "{'source': 't7', 'sourceOutput': 'expr', 'target': 's7', 'targetInput': 'expr'},"
                    "{'source': 'n7', 'sourceOutput': 'expr', 'target': 't7', 'targetInput': 'expr'},"
                    "{'source': 't7b', 'sourceOutput': 'expr', 'target': 's7b', 'targetInput': 'expr'},"
                    "{'source': 'n7b', 'sourceOutput': 'expr', 'target': 't7b', 'targetInput': 'expr'}"
                    "]}}}";
    mg_joint *j = NULL;
    mg_warnings w = {0};
    mg_error e;
    mg_error_clear(&e);
    assert_int_equal(import_q(q, &j, &w, &e), MG_OK);
    assert_int_equal(j->nparts, 1);
    assert_vec(j->parts[0].stock.max, 60, 60, 60); /* the later RegisterGeometry */
    assert_true(has_warning(&w, "registered twice"));
    assert_true(has_warning(&w, "no state 0"));
    assert_true(has_warning(&w, "state 7 registered twice"));
    assert_int_equal(j->nstates, 1); /* 5 is the assembled state */
    assert_near(j->states[0].key, 7, 0);
    mg_xform x = mg_joint_placement(j, 0, 7);
    assert_vec(x.t, 0, 0, -60); /* the later state 7 wins */
    mg_joint_free(j);
    mg_warnings_free(&w);
}

static void test_extras(void **state)
{
    (void)state;
    const char *q = "{'x-migumi': {'version': 1, 'unit_mm': 25.4, 'joint': {'name': 'J', 'family': 'bogus'},"
                    " 'tool_radius_mm': 2, 'cuts': {'l': {'name': 'ignored-not-a-cut'}}},"
                    " 'moduleList': {'m': {'nodes': ["
                    "{'id': 'g', 'name': 'RegisterGeometry', 'data': {'name': 'p'}},"
                    "{'id': 'l', 'name': 'LinkedHeightField3D', 'data': {}},"
                    "{'id': 'pl', 'name': 'Plane3D', 'data': {'origin': [0, 0, 0], 'normal': [0, 0, 1]}},"
                    "{'id': 'ah', 'name': 'ApplyHeight', 'data': {'height': [1]}},"
                    "{'id': 's', 'name': 'Rectangle2D', 'data': {'size': [1, 2]}}" PART_CONN PART_TAIL;
    mg_joint *j = NULL;
    mg_warnings w = {0};
    mg_error e;
    mg_error_clear(&e);
    assert_int_equal(import_q(q, &j, &w, &e), MG_OK);
    assert_string_equal(j->meta.name, "J");
    assert_null(j->meta.family);
    assert_near(j->tool_radius, 2, 0);
    assert_true(has_warning(&w, "family"));
    assert_true(has_warning(&w, "25.4"));
    /* Rectangle [1, 2] on +Z (u = -Y, v = +X): X in [-30, 30], Y in [-15, 15]. */
    assert_vec(j->parts[0].stock.min, -30, -15, 0);
    assert_vec(j->parts[0].stock.max, 30, 15, 30);
    mg_joint_free(j);
    mg_warnings_free(&w);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_project1),
        cmocka_unit_test(test_project1_units),
        cmocka_unit_test(test_project),
        cmocka_unit_test(test_guide_2025),
        cmocka_unit_test(test_guide_rejected),
        cmocka_unit_test(test_malformed),
        cmocka_unit_test(test_unknown_type),
        cmocka_unit_test(test_missing_param),
        cmocka_unit_test(test_cycle),
        cmocka_unit_test(test_nonfinite),
        cmocka_unit_test(test_bad_height),
        cmocka_unit_test(test_values_and_sketch_ops),
        cmocka_unit_test(test_cut_cases),
        cmocka_unit_test(test_states),
        cmocka_unit_test(test_state_errors),
        cmocka_unit_test(test_geometry_transforms),
        cmocka_unit_test(test_xor_export),
        cmocka_unit_test(test_degenerate_shapes),
        cmocka_unit_test(test_deep_chain),
        cmocka_unit_test(test_duplicates_and_state_keys),
        cmocka_unit_test(test_extras),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
