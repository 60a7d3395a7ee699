/* The .mxg parser: statements, lowering of every shape (exact vertices), frames, units,
 * states, error positions, and a mutation fuzz over the example programs. */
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

static mg_joint *parse(const char *src, mg_error *err)
{
    mg_joint *j = NULL;
    mg_error_clear(err);
    mg_status s = mg_mxg_parse(src, strlen(src), "t.mxg", NULL, 0, &j, err);
    if (s != MG_OK)
        assert_null(j);
    return j;
}

static mg_joint *parse_ok(const char *src)
{
    mg_error err;
    mg_joint *j = parse(src, &err);
    if (!j)
        fail_msg("parse failed: %d:%d: %s", err.line, err.col, err.msg);
    return j;
}

static void parse_bad(const char *src, const char *msg, int line, int col)
{
    mg_error err;
    mg_joint *j = parse(src, &err);
    if (j) {
        mg_joint_free(j);
        fail_msg("no error (want '%s')", msg);
    }
    assert_int_equal(err.code, MG_ERR_INPUT);
    assert_string_equal(err.file, "t.mxg");
    if (!strstr(err.msg, msg))
        fail_msg("message '%s' lacks '%s'", err.msg, msg);
    if (err.line != line || err.col != col)
        fail_msg("'%s' at %d:%d, want %d:%d", err.msg, err.line, err.col, line, col);
}

/* A one-part joint whose single cut has `profile` (in mm, normal +Z). */
static mg_joint *with_profile(const char *profile, const char *head)
{
    char src[4096];
    snprintf(src, sizeof src,
             "%s\npart p {\n stock box(min = [-50, -50, -50], max = [50, 50, 50])\n"
             " cut c { plane origin [0, 0, 50] normal [0, 0, 1] depth 3 profile %s }\n}\n",
             head ? head : "", profile);
    return parse_ok(src);
}

static void expect_loop(const mg_csg *c, const double *xyb, size_t n)
{
    assert_non_null(c);
    assert_int_equal(c->kind, MG_CSG_LOOP);
    if (c->loop.n != n)
        fail_msg("loop has %zu vertices, want %zu", c->loop.n, n);
    for (size_t i = 0; i < n; i++) {
        if (c->loop.v[i].x != xyb[3 * i] || c->loop.v[i].y != xyb[3 * i + 1] ||
            c->loop.v[i].bulge != xyb[3 * i + 2])
            fail_msg("vertex %zu is (%.17g, %.17g, %.17g), want (%.17g, %.17g, %.17g)", i,
                     c->loop.v[i].x, c->loop.v[i].y, c->loop.v[i].bulge, xyb[3 * i],
                     xyb[3 * i + 1], xyb[3 * i + 2]);
    }
}

static void shape_is(const char *profile, const double *xyb, size_t n)
{
    mg_joint *j = with_profile(profile, NULL);
    expect_loop(j->parts[0].cuts[0].profile, xyb, n);
    mg_joint_free(j);
}

static void test_primitives(void **state)
{
    (void)state;
    /* rect: CCW from the min corner */
    shape_is("rect([4, 2])", (double[]){-2, -1, 0, 2, -1, 0, 2, 1, 0, -2, 1, 0}, 4);
    shape_is("rect([4, 2], center = [1, 1])", (double[]){-1, 0, 0, 3, 0, 0, 3, 2, 0, -1, 2, 0}, 4);
    shape_is("rect(min = [1, 2], max = [3, 5])", (double[]){1, 2, 0, 3, 2, 0, 3, 5, 0, 1, 5, 0}, 4);
    shape_is("rect(max = [3, 5], min = [1, 2])", (double[]){1, 2, 0, 3, 2, 0, 3, 5, 0, 1, 5, 0}, 4);
    /* circle: two half-circle arcs */
    shape_is("circle(2)", (double[]){-2, 0, 1, 2, 0, 1}, 2);
    shape_is("circle(radius = 2, center = [1, 3])", (double[]){-1, 3, 1, 3, 3, 1}, 2);
    /* trapezoid: CCW from bottom-left, bottom edge at cy - h/2 */
    shape_is("trapezoid(6, 2, 4)", (double[]){-3, -2, 0, 3, -2, 0, 1, 2, 0, -1, 2, 0}, 4);
    shape_is("trapezoid(bottom = 2, top = 6, height = 2, center = [0, 1])",
             (double[]){-1, 0, 0, 1, 0, 0, 3, 2, 0, -3, 2, 0}, 4);
    /* polygon: bulges 0, orientation kept */
    shape_is("polygon([[0, 0], [0, 1], [1, 0]])", (double[]){0, 0, 0, 0, 1, 0, 1, 0, 0}, 3);
    /* polyarc: as given; a 2-vector means bulge 0 */
    shape_is("polyarc([[0, 0, 0.5], [2, 0, 0], [2, 2]])",
             (double[]){0, 0, 0.5, 2, 0, 0, 2, 2, 0}, 3);
    shape_is("polyarc(points = [[0, 0, 1], [2, 0, 1]])", (double[]){0, 0, 1, 2, 0, 1}, 2);
    shape_is("polyarc([[0, 0, 1e6], [2, 0, 0]])", (double[]){0, 0, 1e6, 2, 0, 0}, 2);
}

static void test_transforms(void **state)
{
    (void)state;
    shape_is("translate(rect([2, 2]), [10, -1])",
             (double[]){9, -2, 0, 11, -2, 0, 11, 0, 0, 9, 0, 0}, 4);
    shape_is("translate(shape = rect([2, 2]), offset = [1, 1])",
             (double[]){0, 0, 0, 2, 0, 0, 2, 2, 0, 0, 2, 0}, 4);
    /* rotate is counter-clockwise, exact at multiples of 90 */
    shape_is("rotate(rect(min = [1, 0], max = [2, 1]), 90)",
             (double[]){0, 1, 0, 0, 2, 0, -1, 2, 0, -1, 1, 0}, 4);
    shape_is("rotate(rect(min = [1, 0], max = [2, 1]), 180, about = [1, 0])",
             (double[]){1, 0, 0, 0, 0, 0, 0, -1, 0, 1, -1, 0}, 4);
    shape_is("rotate(circle(1, center = [2, 0]), -90)", (double[]){0, -1, 1, 0, -3, 1}, 2);
    /* mirror(s, [0, 1]) maps x -> -x and flips bulges */
    shape_is("mirror(polyarc([[1, 0, 0.5], [2, 0, 0], [2, 1, 0]]), [0, 1])",
             (double[]){-1, 0, -0.5, -2, 0, 0, -2, 1, 0}, 3);
    shape_is("mirror(polygon([[1, 0], [2, 0], [2, 1]]), [1, 0], through = [0, 1])",
             (double[]){1, 2, 0, 2, 2, 0, 2, 1, 0}, 3);
    shape_is("scale(circle(1, center = [1, 0]), 2)", (double[]){0, 0, 1, 4, 0, 1}, 2);
    shape_is("scale(rect([2, 2]), [2, 3])", (double[]){-2, -3, 0, 2, -3, 0, 2, 3, 0, -2, 3, 0}, 4);
    shape_is("scale(polygon([[1, 0], [2, 0], [2, 1]]), [-1, 1])",
             (double[]){-1, 0, 0, -2, 0, 0, -2, 1, 0}, 3);
    /* Transforms compose; a let keeps its shape, uses clone it. */
    mg_joint *j = with_profile("union(translate(r, [1, 0]), r)", "let r = rect([2, 2])");
    const mg_csg *u = j->parts[0].cuts[0].profile;
    assert_int_equal(u->kind, MG_CSG_UNION);
    assert_int_equal(u->nkids, 2);
    expect_loop(u->kids[0], (double[]){0, -1, 0, 2, -1, 0, 2, 1, 0, 0, 1, 0}, 4);
    expect_loop(u->kids[1], (double[]){-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0}, 4);
    mg_joint_free(j);
}

static void test_operators(void **state)
{
    (void)state;
    /* Transforms over operators are pushed to the leaves. */
    mg_joint *j = with_profile(
        "translate(difference(rect([4, 4]), circle(1), rect([1, 1])), [10, 0])", NULL);
    const mg_csg *d = j->parts[0].cuts[0].profile;
    assert_int_equal(d->kind, MG_CSG_DIFFERENCE);
    assert_int_equal(d->nkids, 3);
    expect_loop(d->kids[0], (double[]){8, -2, 0, 12, -2, 0, 12, 2, 0, 8, 2, 0}, 4);
    expect_loop(d->kids[1], (double[]){9, 0, 1, 11, 0, 1}, 2);
    mg_joint_free(j);

    j = with_profile("scale(offset(erode(rect([4, 4]), 1), -0.5), 2)", NULL);
    const mg_csg *o = j->parts[0].cuts[0].profile;
    assert_int_equal(o->kind, MG_CSG_OFFSET);
    assert_near(o->amount, -1, 0);
    assert_int_equal(o->nkids, 1);
    assert_int_equal(o->kids[0]->kind, MG_CSG_ERODE);
    assert_near(o->kids[0]->amount, 2, 0);
    expect_loop(o->kids[0]->kids[0], (double[]){-4, -4, 0, 4, -4, 0, 4, 4, 0, -4, 4, 0}, 4);
    mg_joint_free(j);

    static const struct { const char *src; mg_csg_kind k; size_t nk; } ops[] = {
        {"union(rect([1, 1]), rect([2, 2]), rect([3, 3]))", MG_CSG_UNION, 3},
        {"intersection(rect([1, 1]), rect([2, 2]))", MG_CSG_INTERSECTION, 2},
        /* xor is stored in its canonical form union(a - b, b - a) (mg_csg_normalize) */
        {"xor(rect([1, 1]), rect([2, 2]))", MG_CSG_UNION, 2},
        {"difference(rect([3, 3]), union(rect([1, 1]), circle(0.2)), rect([2, 2]))", MG_CSG_DIFFERENCE, 4},
        {"complement(rect([1, 1]))", MG_CSG_COMPLEMENT, 1},
        {"dilate(rect([1, 1]), 2)", MG_CSG_DILATE, 1},
        {"open(rect([1, 1]), 0.25)", MG_CSG_OPEN, 1},
        {"close(shape = rect([1, 1]), radius = 0.25)", MG_CSG_CLOSE, 1},
        {"union(rect([1, 1]))", MG_CSG_LOOP, 0},
        {"intersection(circle(1))", MG_CSG_LOOP, 0},
    };
    for (size_t i = 0; i < sizeof ops / sizeof ops[0]; i++) {
        j = with_profile(ops[i].src, NULL);
        const mg_csg *c = j->parts[0].cuts[0].profile;
        if (c->kind != ops[i].k || c->nkids != ops[i].nk)
            fail_msg("%s: kind %d with %zu kids", ops[i].src, c->kind, c->nkids);
        assert_int_equal(c->line, 4);
        assert_true(c->col > 0);
        mg_joint_free(j);
    }
}

static void frame_is(const mg_cut *c, mg_vec3 n, mg_vec3 u, mg_vec3 v)
{
    const mg_frame *f = &c->frame;
    assert_near(f->n.x, n.x, 1e-15);
    assert_near(f->n.y, n.y, 1e-15);
    assert_near(f->n.z, n.z, 1e-15);
    assert_near(f->u.x, u.x, 1e-15);
    assert_near(f->u.y, u.y, 1e-15);
    assert_near(f->u.z, u.z, 1e-15);
    assert_near(f->v.x, v.x, 1e-15);
    assert_near(f->v.y, v.y, 1e-15);
    assert_near(f->v.z, v.z, 1e-15);
}

static char *read_example(const char *name, size_t *len)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/tests/examples/%s", MG_SOURCE_DIR, name);
    char *text = NULL;
    mg_error err;
    if (mg_read_file(path, &text, len, &err) != MG_OK)
        fail_msg("cannot read %s: %s", path, err.msg);
    return text;
}

static mg_joint *load_example(const char *name)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/tests/examples/%s", MG_SOURCE_DIR, name);
    mg_joint *j = NULL;
    mg_error err;
    if (mg_mxg_load(path, NULL, 0, &j, &err) != MG_OK)
        fail_msg("%s:%d:%d: %s", err.file, err.line, err.col, err.msg);
    return j;
}

static void test_frames(void **state)
{
    (void)state;
    mg_joint *j = load_example("frames.mxg");
    assert_int_equal(j->nparts, 1);
    const mg_part *p = &j->parts[0];
    assert_int_equal(p->ncuts, 7);
    double s = sqrt(0.5);
    frame_is(&p->cuts[0], (mg_vec3){1, 0, 0}, (mg_vec3){0, 1, 0}, (mg_vec3){0, 0, 1});
    frame_is(&p->cuts[1], (mg_vec3){-1, 0, 0}, (mg_vec3){0, -1, 0}, (mg_vec3){0, 0, 1});
    frame_is(&p->cuts[2], (mg_vec3){0, 1, 0}, (mg_vec3){-1, 0, 0}, (mg_vec3){0, 0, 1});
    frame_is(&p->cuts[3], (mg_vec3){0, -1, 0}, (mg_vec3){1, 0, 0}, (mg_vec3){0, 0, 1});
    frame_is(&p->cuts[4], (mg_vec3){0, 0, 1}, (mg_vec3){0, -1, 0}, (mg_vec3){1, 0, 0});
    frame_is(&p->cuts[5], (mg_vec3){0, 0, -1}, (mg_vec3){0, 1, 0}, (mg_vec3){1, 0, 0});
    frame_is(&p->cuts[6], (mg_vec3){0, s, s}, (mg_vec3){-1, 0, 0}, (mg_vec3){0, -s, s});
    assert_string_equal(p->cuts[6].name, "ob");
    assert_int_equal(p->cuts[6].line, 11);
    assert_int_equal(p->cuts[6].col, 7);
    assert_near(p->cuts[0].frame.origin.x, 10, 0);
    assert_true(isnan(p->cuts[0].radius));
    assert_near(p->cuts[0].depth, 1, 0);
    /* A profile point (1.5, 0.5) of the +Y cut lies at origin + 1.5 u + 0.5 v. */
    mg_vec3 w = mg_frame_to_world(&p->cuts[2].frame, 1.5, 0.5, 0);
    assert_near(w.x, -1.5, 1e-15);
    assert_near(w.y, 10, 1e-15);
    assert_near(w.z, 0.5, 1e-15);
    /* Normals need not be unit; huge and tiny ones normalise. */
    mg_joint_free(j);
    j = parse_ok("part p { stock box(min = [0, 0, 0], max = [1, 1, 1])\n"
                 "cut a { plane origin [0, 0, 0] normal [0, 0, 1e-300] depth 1 profile rect([1, 1]) }\n"
                 "cut b { plane origin [0, 0, 0] normal [1e300, 0, 0] depth 1 profile rect([1, 1]) }\n"
                 "cut c { plane origin [0, 0, 0] normal [0, 3, 3] depth 1 profile rect([1, 1]) }}");
    frame_is(&j->parts[0].cuts[0], (mg_vec3){0, 0, 1}, (mg_vec3){0, -1, 0}, (mg_vec3){1, 0, 0});
    frame_is(&j->parts[0].cuts[1], (mg_vec3){1, 0, 0}, (mg_vec3){0, 1, 0}, (mg_vec3){0, 0, 1});
    frame_is(&j->parts[0].cuts[2], (mg_vec3){0, s, s}, (mg_vec3){-1, 0, 0}, (mg_vec3){0, -s, s});
    mg_joint_free(j);
}

static void test_all_features_example(void **state)
{
    (void)state;
    mg_joint *j = load_example("all_features.mxg");
    assert_string_equal(j->meta.name, "Tour joint");
    assert_string_equal(j->meta.japanese, "腰掛蟻継ぎ");
    assert_string_equal(j->meta.family, "splice");
    assert_string_equal(j->meta.source, "unit test");
    assert_string_equal(j->meta.description, "every feature once");
    assert_false(j->units_inch);
    assert_near(j->tool_radius, 3, 0);
    assert_int_equal(j->nparams, 3);
    assert_near(j->params[1].value, 20, 0);
    assert_int_equal(j->nparts, 3);
    const mg_part *male = &j->parts[0];
    assert_string_equal(male->name, "male");
    assert_int_equal(male->stock.kind, MG_STOCK_BOX);
    assert_near(male->stock.min.x, -15, 0);
    assert_near(male->stock.max.z, 100, 0);
    assert_int_equal(male->ncuts, 4);
    assert_near(male->cuts[0].radius, 2.5, 0);
    const mg_part *fem = &j->parts[1];
    assert_int_equal(fem->stock.kind, MG_STOCK_CYLINDER);
    assert_near(fem->stock.axis.z, 1, 0); /* normalised */
    assert_near(fem->stock.radius, 20, 0);
    assert_near(fem->stock.length, 50, 0);
    assert_near(fem->stock.base.z, 100, 0);
    assert_near(fem->stock.frame.origin.z, 100, 0);
    assert_near(fem->stock.frame.n.z, 1, 0);
    assert_near(fem->stock.frame.u.y, -1, 0);
    const mg_part *plate = &j->parts[2];
    assert_int_equal(plate->stock.kind, MG_STOCK_EXTRUDE);
    assert_near(plate->stock.height, 10, 0);
    assert_near(plate->stock.frame.origin.z, -10, 0);
    expect_loop(plate->stock.profile, (double[]){-40, -40, 0, 40, -40, 0, 0, 40, 0}, 3);
    /* states sorted by key */
    assert_int_equal(j->nstates, 2);
    assert_near(j->states[0].key, 1, 0);
    assert_near(j->states[1].key, 2, 0);
    assert_int_equal(j->states[0].nmoves, 2);
    /* state 1: male rotated 90 about +Z through (10, 0, 0), then moved up 5 */
    mg_xform m = mg_joint_placement(j, 0, 1);
    mg_vec3 q = mg_xform_apply(&m, (mg_vec3){10, 0, 0});
    assert_near(q.x, 10, 1e-12);
    assert_near(q.y, 0, 1e-12);
    assert_near(q.z, 5, 1e-12);
    q = mg_xform_apply(&m, (mg_vec3){11, 0, 0});
    assert_near(q.x, 10, 1e-12);
    assert_near(q.y, 1, 1e-12);
    assert_near(q.z, 5, 1e-12);
    /* female rotated -90 about +X: +Y goes to -Z */
    m = mg_joint_placement(j, 1, 1);
    q = mg_xform_apply(&m, (mg_vec3){0, 1, 0});
    assert_near(q.x, 0, 1e-15);
    assert_near(q.y, 0, 1e-15);
    assert_near(q.z, -1, 1e-15);
    m = mg_joint_placement(j, 0, 2);
    assert_near(m.t.z, 50, 0);
    m = mg_joint_placement(j, 2, 1);
    assert_true(mg_xform_is_identity(&m, 0));
    mg_joint_free(j);
}

static void test_units_in(void **state)
{
    (void)state;
    mg_joint *j = load_example("inches.mxg");
    assert_true(j->units_inch);
    assert_near(j->tool_radius, 3.175, 1e-12);
    const mg_part *a = &j->parts[0];
    assert_near(a->stock.max.x, 25.4, 1e-12);
    assert_near(a->stock.max.y, 50.8, 1e-12);
    assert_near(a->stock.max.z, 76.2, 1e-12);
    const mg_cut *c = &a->cuts[0];
    assert_near(c->depth, 12.7, 1e-12);
    assert_near(c->radius, 2.54, 1e-12);
    assert_near(c->frame.origin.x, 12.7, 1e-12);
    assert_near(c->frame.origin.z, 76.2, 1e-12);
    assert_int_equal(c->profile->kind, MG_CSG_OFFSET);
    assert_near(c->profile->amount, 2.54, 1e-12);
    expect_loop(c->profile->kids[0],
                (double[]){0, -12.7, 0, 12.7, -12.7, 0, 12.7, 12.7, 0, 0, 12.7, 0}, 4);
    const mg_part *b = &j->parts[1];
    assert_near(b->stock.radius, 12.7, 1e-12);
    assert_near(b->stock.length, 50.8, 1e-12);
    /* params keep file units */
    assert_near(j->params[0].value, 1, 0);
    /* state: move 1 in along x, then rotate 180 about z through (1, 0, 0) in */
    mg_xform m = mg_joint_placement(j, 1, 1);
    mg_vec3 q = mg_xform_apply(&m, (mg_vec3){0, 0, 0});
    assert_near(q.x, 25.4, 1e-12);
    assert_near(q.y, 0, 1e-12);
    q = mg_xform_apply(&m, (mg_vec3){0, 10, 0});
    assert_near(q.y, -10, 1e-12);
    mg_joint_free(j);

    /* Same geometry in mm and in: equal models. */
    mg_joint *mm = parse_ok("part p { stock box(min = [0, 0, 0], max = [25.4, 50.8, 12.7])\n"
                            " cut c { plane origin [0, 0, 12.7] normal [0, 0, 1] depth 6.35\n"
                            "  profile union(circle(2.54), rotate(rect([25.4, 5.08]), 30)) } }\n"
                            "assembly { state 1 { move p by [0, 0, 25.4] } }");
    mg_joint *in = parse_ok("units in\npart p { stock box(min = [0, 0, 0], max = [1, 2, 0.5])\n"
                            " cut c { plane origin [0, 0, 0.5] normal [0, 0, 1] depth 0.25\n"
                            "  profile union(circle(0.1), rotate(rect([1, 0.2]), 30)) } }\n"
                            "assembly { state 1 { move p by [0, 0, 1] } }");
    char why[256] = "";
    in->units_inch = false;
    if (!mg_joint_equal(mm, in, 1e-9, why, sizeof why))
        fail_msg("mm and inch models differ: %s", why);
    mg_joint_free(mm);
    mg_joint_free(in);
}

static void test_states(void **state)
{
    (void)state;
    mg_joint *j = parse_ok(
        "part a { stock box(min = [0, 0, 0], max = [1, 1, 1]) }\n"
        "part b { stock box(min = [0, 0, 0], max = [1, 1, 1]) }\n"
        "assembly {\n"
        "  state 3 { move b by [0, 0, 1] }\n"
        "  state 0.5 { rotate a about [0, 0, 1] by 90; move a by [1, 0, 0]; rotate a about [0, 0, 2] by -90 at [1, 0, 0] }\n"
        "  state 2 { }\n"
        "}\n");
    assert_int_equal(j->nstates, 3);
    assert_near(j->states[0].key, 0.5, 0);
    assert_near(j->states[1].key, 2, 0);
    assert_near(j->states[2].key, 3, 0);
    assert_int_equal(j->states[1].nmoves, 0);
    assert_int_equal(j->states[0].nmoves, 1); /* ops on one part compose into one placement */
    assert_int_equal(j->states[0].moves[0].part, 0);
    /* (1,0,0) -rot90-> (0,1,0) -move-> (1,1,0) -rot-90 about (1,0,0)-> (2,0,0) */
    mg_xform m = j->states[0].moves[0].x;
    mg_vec3 q = mg_xform_apply(&m, (mg_vec3){1, 0, 0});
    assert_near(q.x, 2, 1e-15);
    assert_near(q.y, 0, 1e-15);
    assert_near(q.z, 0, 1e-15);
    /* 90-degree rotations are exact */
    assert_true(m.rot[0][0] == 1 && m.rot[1][1] == 1 && m.rot[0][1] == 0);
    assert_near(j->states[2].moves[0].x.t.z, 1, 0);
    assert_int_equal(j->states[2].moves[0].part, 1);
    mg_joint_free(j);
}

static void test_statement_details(void **state)
{
    (void)state;
    /* ; separators, comments, any order of cut items, keywords usable as names */
    mg_joint *j = parse_ok("# header\n;;param depth = 2; let part = 3;\n"
                           "part cut { stock box(min = [0,0,0], max = [part, 1, 1]);\n"
                           "  cut stock { profile rect([1, 1]); depth depth; plane origin [0,0,1] normal [0,0,1]; };\n"
                           "};\n");
    assert_string_equal(j->parts[0].name, "cut");
    assert_string_equal(j->parts[0].cuts[0].name, "stock");
    assert_near(j->parts[0].cuts[0].depth, 2, 0);
    assert_near(j->parts[0].stock.max.x, 3, 0);
    assert_near(j->tool_radius, MG_DEFAULT_TOOL_RADIUS, 0);
    assert_null(j->meta.name);
    mg_joint_free(j);
    /* Positional stock args, default cylinder axis, radius 0 allowed. */
    j = parse_ok("tool radius 0\npart p { stock cylinder([1, 2, 3], [0, 0, 1], 4, 5) }\n"
                 "part q { stock box([0, 0, 0], [1, 1, 1])\n"
                 " cut c { plane origin [0, 0, 1] normal [0, 0, 1] depth 0 radius 0 profile circle(0.5) } }\n"
                 "part r { stock cylinder(base = [0, 0, 0], radius = 1, length = 2) }");
    assert_near(j->tool_radius, 0, 0);
    assert_near(j->parts[0].stock.base.y, 2, 0);
    assert_near(j->parts[1].cuts[0].radius, 0, 0);
    assert_near(j->parts[2].stock.axis.z, 1, 0);
    mg_joint_free(j);
    /* Escapes in metadata; a BOM and CRLF line ends are fine. */
    j = parse_ok("\xEF\xBB\xBFjoint \"a\\\"b\\u00e9\" {\r\n family other\r\n}\r\n"
                 "part p { stock box(min = [0, 0, 0], max = [1, 1, 1]) }\r\n");
    assert_string_equal(j->meta.name, "a\"b\xc3\xa9");
    assert_string_equal(j->meta.family, "other");
    mg_joint_free(j);
}

static void test_error_positions(void **state)
{
    (void)state;
    const char *P = "part p {\n  stock box(min = [0, 0, 0], max = [1, 1, 1])\n";
    char src[2048];
#define CUT(body) (snprintf(src, sizeof src, "%s  cut c {\n%s\n  }\n}\n", P, body), src)
    parse_bad(CUT("    plane origin [0, 0, 1] normal [0, 0, 0]\n    depth 1 profile rect([1, 1])"),
              "normal is zero", 4, 35);
    parse_bad(CUT("    plane origin [0, 0, 1] normal [0, 0, 1]\n    depth -1 profile rect([1, 1])"),
              "depth is negative (-1)", 5, 11);
    parse_bad(CUT("    plane origin [0, 0, 1] normal [0, 0, 1]\n    depth 1 radius -2 profile rect([1, 1])"),
              "radius is negative (-2)", 5, 20);
    parse_bad(CUT("    plane origin [0, 0, 1] normal [0, 0, 1]\n    depth 1 profile rect(5)"),
              "rect() expects 'size' as a 2-vector, got a number", 5, 26);
    parse_bad(CUT("    plane origin [0, 0, 1] normal [0, 0, 1]\n    depth 1\n"
                  "    profile polyarc([[0, 0, 0], [1, 0, 0], [1, 1, 0], [1, 1, 0.5]])"),
              "zero-length segment between vertices 3 and 4 of polyarc", 6, 55);
    parse_bad(CUT("    plane origin [0, 0, 1] normal [0, 0, 1]\n    depth 1\n"
                  "    profile polyarc([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 0, 0]])"),
              "zero-length segment between vertices 4 and 1 of polyarc", 6, 55);
    parse_bad(CUT("    plane origin [0, 0, 1] normal [0, 0, 1]\n    depth 1\n"
                  "    profile polyarc([[0, 0, 0], [1, 0, 2e7], [1, 1, 0]])"),
              "|bulge| 2e+07 exceeds 1e6", 6, 33);
    parse_bad(CUT("    plane origin [0, 0, 1] normal [0, 0, 1]\n    depth 1\n"
                  "    profile polygon([[0, 0], [1, 0]])"),
              "polygon() needs at least 3 points, got 2", 6, 21);
    parse_bad(CUT("    plane origin [0, 0, 1] normal [0, 0, 1]\n    profile rect([1, 1])"),
              "cut 'c' has no depth", 3, 7);
    parse_bad(CUT("    plane origin [0, 0, 1] normal [0, 0, 1]\n    depth 1 profile sine(3)"),
              "unknown function 'sine' (did you mean 'sin'?)", 5, 21);
    parse_bad("part male {\n  cut c { plane origin [0,0,0] normal [0,0,1] depth 1 profile rect([1,1]) }\n}",
              "part 'male' has no stock", 1, 6);
    parse_bad("part p {\n  stock box(min = [0, 0, 0], max = [1, 1, 1])\n"
              "  cut tenon { plane origin [0,0,0] normal [0,0,1] depth 1 profile rect([1,1]) }\n"
              "  cut tenon { plane origin [0,0,0] normal [0,0,1] depth 1 profile rect([1,1]) }\n}",
              "duplicate cut name 'tenon' (first declared at 3:7)", 4, 7);
    parse_bad("part a { stock box(min = [0, 0, 0], max = [1, 1, 1]) }\nassembly {\n"
              "  state 1 { }\n  state 1 { }\n}",
              "duplicate state 1 (first declared at 3:9)", 4, 9);
    parse_bad("part a { stock box(min = [0, 0, 0], max = [1, 1, 1]) }\nassembly {\n"
              "  state 1 { move b by [1, 0, 0] }\n}",
              "unknown part 'b'", 3, 18);
    parse_bad("part a { stock box(min = [0, 0, 0], max = [1, 1, 1]) }\nassembly {\n"
              "  state 1 { move a by [1, 0] }\n}",
              "move ... by expects a 3-vector [x, y, z], got a 2-vector", 3, 23);
    parse_bad("part p {\n  stock box(min = [0, 0, 0], max = [1, 1, 1])", "is not closed", 2, 46);
    parse_bad("", "the file declares no part", 1, 1);
    parse_bad("# only a comment\n", "the file declares no part", 2, 1);
    parse_bad("units mm\nunits in\n", "duplicate 'units' (first at 1:1)", 2, 1);
    parse_bad("joint \"a\" { }\njoint \"b\" { }", "duplicate 'joint' block (first at 1:1)", 2, 1);
    parse_bad("assembly { }\nassembly { }", "duplicate 'assembly' block", 2, 1);
    parse_bad("tool radius 1\ntool radius 2", "duplicate 'tool radius'", 2, 1);
    parse_bad("tool diameter 1", "expected 'radius', found 'diameter'", 1, 6);
    parse_bad("joint x { }", "expected a string, found 'x'", 1, 7);
    parse_bad("part 3 { }", "expected a part name after 'part', found number 3", 1, 6);
    parse_bad("let = 3", "expected a name after 'let', found '='", 1, 5);
    parse_bad("state 1 { }", "'state' is only valid inside assembly", 1, 1);
    parse_bad("units in\npart p { stock box(min = [0, 0, 0], max = [1e307, 1, 1]) }",
              "a length overflows on conversion to mm", 2, 16);
    parse_bad("units in\ntool radius 1e307", "a length overflows on conversion to mm", 2, 13);
    parse_bad("units in\npart p { stock box(min = [0, 0, 0], max = [1, 1, 1]) }\n"
              "assembly { state 1 { move p by [1e307, 0, 0] } }",
              "a length overflows on conversion to mm", 3, 22);
    /* Errors come out in text order even with a bad token right after. */
    parse_bad("let x = foo $", "unknown name 'foo'", 1, 9);
    parse_bad("let x = 1 $", "unexpected character '$'", 1, 11);
    parse_bad("tool radius -1 \xff", "tool radius is negative", 1, 13);
    parse_bad("let x = rect(sise \x01= 1)", "unknown name 'sise'", 1, 14);
    parse_bad("let x = rect(\x01)", "control character 0x01", 1, 14);
    parse_bad("let x = [1, 2] * [1, 2]\x01", "operator '*' cannot combine", 1, 16);
    parse_bad("param w = 1\nlet w = 2 $", "duplicate name 'w'", 2, 5);
#undef CUT
}

static void test_misc_api(void **state)
{
    (void)state;
    mg_joint *j = (mg_joint *)1;
    mg_error err;
    assert_int_equal(mg_mxg_load("/nonexistent/x.mxg", NULL, 0, &j, &err), MG_ERR_IO);
    assert_null(j);
    /* err may be NULL */
    assert_int_equal(mg_mxg_parse("let", 3, "t", NULL, 0, &j, NULL), MG_ERR_INPUT);
    assert_null(j);
    /* Text need not be NUL-terminated: only len bytes are read. */
    const char *src = "part p { stock box(min = [0, 0, 0], max = [1, 1, 1]) }GARBAGE";
    assert_int_equal(mg_mxg_parse(src, strlen(src) - 7, "t", NULL, 0, &j, &err), MG_OK);
    mg_joint_free(j);
    /* A NULL file name is reported as <input>. */
    assert_int_equal(mg_mxg_parse("x", 1, NULL, NULL, 0, &j, &err), MG_ERR_INPUT);
    assert_string_equal(err.file, "<input>");
}

static void test_limits(void **state)
{
    (void)state;
    /* A CSG tree deeper than MX_MAX_SHAPE_DEPTH built one let at a time. */
    mg_buf b = {0};
    mg_buf_printf(&b, "let a0 = rect([1, 1])\n");
    for (int i = 1; i <= 1001; i++)
        mg_buf_printf(&b, "let a%d = complement(a%d)\n", i, i - 1);
    mg_buf_append(&b, "", 1);
    mg_error err;
    assert_null(parse(b.data, &err));
    assert_non_null(strstr(err.msg, "nested too deeply"));
    assert_int_equal(err.line, 1001);
    assert_int_equal(err.col, 13);
    mg_buf_free(&b);
    /* Lets doubling a shape stop at the work limit. */
    mg_buf c = {0};
    mg_buf_printf(&c, "let a0 = rect([1, 1])\n");
    for (int i = 1; i <= 40; i++)
        mg_buf_printf(&c, "let a%d = union(a%d, a%d)\n", i, i - 1, i - 1);
    mg_buf_append(&c, "", 1);
    assert_null(parse(c.data, &err));
    assert_non_null(strstr(err.msg, "too large"));
    mg_buf_free(&c);
    /* Many parts, cuts and states are fine. */
    mg_buf d = {0};
    mg_buf_printf(&d, "part p { stock box(min = [0, 0, 0], max = [1, 1, 1])\n");
    for (int i = 0; i < 2000; i++)
        mg_buf_printf(&d, "cut c%d { plane origin [0, 0, 1] normal [0, 0, 1] depth 1 profile rect([1, 1]) }\n", i);
    mg_buf_printf(&d, "}\nassembly {\n");
    for (int i = 2000; i >= 1; i--)
        mg_buf_printf(&d, "state %d { move p by [0, 0, %d] }\n", i, i);
    mg_buf_printf(&d, "}\n");
    mg_buf_append(&d, "", 1);
    mg_joint *j = parse_ok(d.data);
    assert_int_equal(j->parts[0].ncuts, 2000);
    assert_string_equal(j->parts[0].cuts[1999].name, "c1999");
    assert_int_equal(j->nstates, 2000);
    for (size_t i = 0; i < 2000; i++)
        assert_near(j->states[i].key, (double)(i + 1), 0);
    assert_near(j->states[1999].moves[0].x.t.z, 2000, 0);
    mg_joint_free(j);
    mg_buf_free(&d);
}

static void test_doc_example(void **state)
{
    (void)state;
    mg_joint *j = load_example("half_lap.mxg");
    assert_int_equal(j->nparts, 2);
    /* left's lap removes its top half over x in [-60, 0]: the profile's y runs along +X */
    const mg_cut *c = &j->parts[0].cuts[0];
    mg_vec3 w = mg_frame_to_world(&c->frame, 0, 30, 0);
    assert_near(w.x, -30, 1e-12);
    assert_near(w.z, 15, 1e-12);
    mg_joint_free(j);
    const mg_override ov[] = {{"w", "45"}};
    char path[1024];
    snprintf(path, sizeof path, "%s/tests/examples/half_lap.mxg", MG_SOURCE_DIR);
    mg_error err;
    assert_int_equal(mg_mxg_load(path, ov, 1, &j, &err), MG_OK);
    assert_near(j->parts[0].stock.max.y, 22.5, 0);
    assert_true(j->params[0].overridden);
    mg_joint_free(j);
}

/* ---- mutation fuzz over the examples ---- */

static void fuzz_one(const char *text, size_t len, mg_rng *rng, char *buf, size_t cap)
{
    size_t n = len < cap ? len : cap;
    memcpy(buf, text, n);
    int nmut = 1 + (int)(mg_rng_next(rng) % 4);
    static const char pool[] = "{}()[],;=+-*/^#\"\\ \n\t0123456789.eE_abcxyz\x00\x01\x7f\xc3\xa9\xff\xe6";
    for (int m = 0; m < nmut; m++) {
        uint64_t r = mg_rng_next(rng);
        size_t pos = n ? (size_t)(r >> 8) % n : 0;
        switch (r % 6) {
        case 0: /* byte flip */
            if (n)
                buf[pos] = (char)(buf[pos] ^ (1 << ((r >> 4) % 8)));
            break;
        case 1: /* truncate */
            n = pos;
            break;
        case 2: /* insert a byte from the pool */
            if (n + 1 < cap) {
                memmove(buf + pos + 1, buf + pos, n - pos);
                buf[pos] = pool[(r >> 40) % (sizeof pool - 1)];
                n++;
            }
            break;
        case 3: /* delete a run */
            if (n) {
                size_t k = 1 + (r >> 40) % 8;
                if (pos + k > n)
                    k = n - pos;
                memmove(buf + pos, buf + pos + k, n - pos - k);
                n -= k;
            }
            break;
        case 4: /* replace with a random byte */
            if (n)
                buf[pos] = (char)(r >> 48);
            break;
        default: /* duplicate a run */
            if (n) {
                size_t k = 1 + (r >> 40) % 16;
                if (pos + k > n)
                    k = n - pos;
                if (n + k < cap) {
                    memmove(buf + pos + k, buf + pos, n - pos);
                    n += k;
                }
            }
            break;
        }
    }
    mg_joint *j = NULL;
    mg_error err;
    mg_error_clear(&err);
    mg_status s = mg_mxg_parse(buf, n, "fuzz.mxg", NULL, 0, &j, &err);
    if (s == MG_OK) {
        assert_non_null(j);
        mg_joint_free(j);
        return;
    }
    assert_null(j);
    if (s != MG_ERR_INPUT || err.code != MG_ERR_INPUT)
        fail_msg("status %d (code %d): %s", s, err.code, err.msg);
    if (err.msg[0] == '\0' || err.line <= 0 || err.col <= 0)
        fail_msg("bad error record: %d:%d '%s'", err.line, err.col, err.msg);
    assert_string_equal(err.file, "fuzz.mxg");
    char line[2048];
    mg_error_format(&err, line, sizeof line);
    assert_null(strchr(line, '\n'));
}

static void test_fuzz(void **state)
{
    (void)state;
    static const char *const names[] = {"all_features.mxg", "inches.mxg", "frames.mxg",
                                        "half_lap.mxg"};
    mg_rng rng = {0x6d677a66ULL};
    for (size_t e = 0; e < 4; e++) {
        size_t len = 0;
        char *text = read_example(names[e], &len);
        size_t cap = len + 256;
        char *buf = malloc(cap);
        assert_non_null(buf);
        for (int i = 0; i < 1500; i++)
            fuzz_one(text, len, &rng, buf, cap);
        free(buf);
        free(text);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_primitives),        cmocka_unit_test(test_transforms),
        cmocka_unit_test(test_operators),         cmocka_unit_test(test_frames),
        cmocka_unit_test(test_all_features_example), cmocka_unit_test(test_units_in),
        cmocka_unit_test(test_states),            cmocka_unit_test(test_statement_details),
        cmocka_unit_test(test_error_positions),   cmocka_unit_test(test_misc_api),
        cmocka_unit_test(test_limits),            cmocka_unit_test(test_doc_example),
        cmocka_unit_test(test_fuzz),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
