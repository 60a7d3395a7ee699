/* Meshes of the bundled joints against oracles that do not share the mesher's code:
 *  - closed, manifold, outward (mg_mesh_validate);
 *  - volume within 0.05 % of the exact volume (mg_eval_part_volume: exact sections
 *    integrated along an axis), the same along every axis;
 *  - connected components: the mesh's (triangles sharing vertices) against the
 *    evaluator's (mg_eval_part_components: flood fill over exact sections along an axis,
 *    regions of consecutive sections that overlap joined; exact where every prism is
 *    parallel to the axis, else sections at the given pitch);
 *  - faces on the surface: |signed distance| <= the chord tolerance at 7 points of every
 *    triangle, for both exact meshers (layers, faces);
 *  - the overlap of two parts' meshes by ray parity (rays through the meshes alone)
 *    against the exact slice-wise overlap of `migumi check` (mg_coupling_compute).
 * Every joint at r = 0 and 3.175 mm, every part meshed exactly; the grid mesher forced on
 * one joint, optimised joints (as written) on two; bench/mesh_bench --all runs the full
 * 30 joints x 3 variants. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include "testutil.h"

#include "migumi/analysis.h"
#include "migumi/solid.h"

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---------------------------------------------------------------- ray parity */

typedef struct tri_grid {
    const mg_mesh *m;
    double x0, y0, cell;
    size_t nx, ny;
    size_t *start, *items; /* triangles per cell (CSR) */
} tri_grid;

static void grid_build(tri_grid *g, const mg_mesh *m, double cell)
{
    memset(g, 0, sizeof *g);
    g->m = m;
    g->cell = cell;
    double x1 = -INFINITY, y1 = -INFINITY;
    g->x0 = g->y0 = INFINITY;
    for (size_t i = 0; i < m->nv; i++) {
        g->x0 = fmin(g->x0, m->v[3 * i]);
        g->y0 = fmin(g->y0, m->v[3 * i + 1]);
        x1 = fmax(x1, m->v[3 * i]);
        y1 = fmax(y1, m->v[3 * i + 1]);
    }
    g->nx = (size_t)((x1 - g->x0) / cell) + 1;
    g->ny = (size_t)((y1 - g->y0) / cell) + 1;
    g->start = calloc(g->nx * g->ny + 1, sizeof *g->start);
    assert_non_null(g->start);
    for (int pass = 0; pass < 2; pass++) {
        for (size_t t = 0; t < m->nt; t++) {
            double bx0 = INFINITY, by0 = INFINITY, bx1 = -INFINITY, by1 = -INFINITY;
            for (int k = 0; k < 3; k++) {
                const double *v = m->v + 3 * m->t[3 * t + k];
                bx0 = fmin(bx0, v[0]), by0 = fmin(by0, v[1]), bx1 = fmax(bx1, v[0]), by1 = fmax(by1, v[1]);
            }
            for (size_t j = (size_t)((by0 - g->y0) / cell); j <= (size_t)((by1 - g->y0) / cell) && j < g->ny; j++)
                for (size_t i = (size_t)((bx0 - g->x0) / cell); i <= (size_t)((bx1 - g->x0) / cell) && i < g->nx; i++) {
                    if (pass == 0)
                        g->start[j * g->nx + i + 1]++;
                    else
                        g->items[g->start[j * g->nx + i]++] = t;
                }
        }
        if (pass == 0) {
            for (size_t k = 0; k < g->nx * g->ny; k++)
                g->start[k + 1] += g->start[k];
            g->items = malloc((g->start[g->nx * g->ny] + 1) * sizeof *g->items);
            assert_non_null(g->items);
        } else {
            for (size_t k = g->nx * g->ny; k > 0; k--)
                g->start[k] = g->start[k - 1];
            g->start[0] = 0;
        }
    }
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* z of the crossings of the vertical line at (x, y) with the mesh, sorted */
static size_t ray_hits(const tri_grid *g, double x, double y, double *z, size_t cap)
{
    if (x < g->x0 || y < g->y0)
        return 0;
    size_t i = (size_t)((x - g->x0) / g->cell), j = (size_t)((y - g->y0) / g->cell), n = 0;
    if (i >= g->nx || j >= g->ny)
        return 0;
    size_t c = j * g->nx + i;
    for (size_t k = g->start[c]; k < g->start[c + 1]; k++) {
        const uint32_t *t = g->m->t + 3 * g->items[k];
        const double *a = g->m->v + 3 * t[0], *b = g->m->v + 3 * t[1], *d = g->m->v + 3 * t[2];
        double w0 = (b[0] - x) * (d[1] - y) - (b[1] - y) * (d[0] - x);
        double w1 = (d[0] - x) * (a[1] - y) - (d[1] - y) * (a[0] - x);
        double w2 = (a[0] - x) * (b[1] - y) - (a[1] - y) * (b[0] - x);
        double s = w0 + w1 + w2;
        if (s == 0 || !((w0 >= 0 && w1 >= 0 && w2 >= 0) || (w0 <= 0 && w1 <= 0 && w2 <= 0)))
            continue;
        if (n < cap)
            z[n++] = (w0 * a[2] + w1 * b[2] + w2 * d[2]) / s;
    }
    qsort(z, n, sizeof *z, cmp_d);
    return n;
}

/* a copy of m with coordinate `axis` moved to z (cyclic permutation) */
static void permuted(const mg_mesh *m, int axis, mg_mesh *out)
{
    *out = *m;
    out->v = malloc((3 * m->nv + 1) * sizeof *out->v);
    assert_non_null(out->v);
    for (size_t i = 0; i < m->nv; i++)
        for (int k = 0; k < 3; k++)
            out->v[3 * i + k] = m->v[3 * i + (axis + 1 + k) % 3];
}

/* Volume inside both meshes: rays along `axis` on a grid of pitch h over the common
 * box, inside intervals by parity. Rays across the cut walls (axis perpendicular to the
 * cut normals) measure the thin overlap regions by their exact widths. */
static double mesh_overlap(const mg_mesh *A0, const mg_mesh *B0, int axis, double h)
{
    mg_mesh A, B;
    permuted(A0, axis, &A);
    permuted(B0, axis, &B);
    tri_grid ga, gb;
    grid_build(&ga, &A, 1.0);
    grid_build(&gb, &B, 1.0);
    double x0 = fmax(ga.x0, gb.x0), y0 = fmax(ga.y0, gb.y0);
    double x1 = fmin(ga.x0 + ga.cell * (double)ga.nx, gb.x0 + gb.cell * (double)gb.nx);
    double y1 = fmin(ga.y0 + ga.cell * (double)ga.ny, gb.y0 + gb.cell * (double)gb.ny);
    double vol = 0;
    enum { CAP = 512 };
    double za[CAP], zb[CAP];
    for (double y = y0 + 0.2360679775 * h; y < y1; y += h)
        for (double x = x0 + 0.3819660113 * h; x < x1; x += h) {
            size_t na = ray_hits(&ga, x, y, za, CAP), nb = ray_hits(&gb, x, y, zb, CAP);
            assert_true(na % 2 == 0 && nb % 2 == 0);
            for (size_t i = 0; i + 1 < na; i += 2)
                for (size_t j = 0; j + 1 < nb; j += 2)
                    vol += fmax(0, fmin(za[i + 1], zb[j + 1]) - fmax(za[i], zb[j]));
        }
    free(ga.start), free(ga.items), free(gb.start), free(gb.items);
    free(A.v), free(B.v);
    return vol * h * h;
}

/* ---------------------------------------------------------------- checks */

/* Mesh part p and check it; returns the mesh volume. want_exact: fail unless an exact
 * mesher (layers or faces) made it; faces: check the faces' distance to the surface. */
static double check_part(const char *what, const mg_eval_part *p, const mg_mesh_opts *o, bool want_exact,
                         bool faces, double comp_pitch, mg_mesh *keep)
{
    mg_mesh m;
    mg_mesh_init(&m);
    mg_mesh_stats st;
    mg_error err;
    if (mg_eval_part_mesh(p, o, &m, &st, &err) != MG_OK)
        fail_msg("%s %s: %s", what, p->src->name, err.msg);
    if (want_exact && st.method == MG_MESH_GRID)
        fail_msg("%s %s: meshed on the grid, not exactly", what, p->src->name);
    mg_mesh_check ck;
    mg_mesh_validate(&m, &ck);
    if (!ck.ok)
        fail_msg("%s %s: not closed/manifold (boundary %zu nonmanifold %zu misoriented %zu degenerate %zu)", what,
                 p->src->name, ck.boundary_edges, ck.nonmanifold_edges, ck.misoriented_edges, ck.degenerate);
    double exact;
    mg_volume_info vi;
    assert_int_equal(mg_eval_part_volume(p, -1, &exact, &vi, &err), MG_OK);
    double rel = fabs(ck.volume - exact) / exact;
    if (!(rel <= 5e-4))
        fail_msg("%s %s: mesh volume %.4f vs exact %.4f (%.4f %%)", what, p->src->name, ck.volume, exact, 100 * rel);
    if (comp_pitch > 0) {
        size_t mc = mg_mesh_components(&m), pc = 0;
        assert_int_equal(mg_eval_part_components(p, -1, comp_pitch, &pc, &err), MG_OK);
        if (mc != pc)
            fail_msg("%s %s: %zu mesh components, %zu in the model", what, p->src->name, mc, pc);
    }
    if (faces) {
        double tol = o->tolerance > 0 ? o->tolerance : 0.01, worst = 0;
        for (size_t t = 0; t < m.nt; t++) {
            const double *A = m.v + 3 * m.t[3 * t], *B = m.v + 3 * m.t[3 * t + 1], *C = m.v + 3 * m.t[3 * t + 2];
            static const double w[7][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0.5, 0.5, 0}, {0, 0.5, 0.5}, {0.5, 0, 0.5},
                                           {1.0 / 3, 1.0 / 3, 1.0 / 3}};
            for (int k = 0; k < 7; k++) {
                mg_vec3 q = {w[k][0] * A[0] + w[k][1] * B[0] + w[k][2] * C[0], w[k][0] * A[1] + w[k][1] * B[1] + w[k][2] * C[1],
                             w[k][0] * A[2] + w[k][1] * B[2] + w[k][2] * C[2]};
                worst = fmax(worst, fabs(mg_eval_part_sdf(p, q, NULL)));
            }
        }
        if (!(worst <= tol))
            fail_msg("%s %s: a face is %.3g mm off the surface (tolerance %g)", what, p->src->name, worst, tol);
    }
    if (keep)
        *keep = m;
    else
        mg_mesh_free(&m);
    return ck.volume;
}

/* Every joint, r = 0 and 3.175 (opened cuts): every part meshed exactly. */
static void test_exact_joints(void **state)
{
    (void)state;
    char dir[1024];
    snprintf(dir, sizeof dir, "%s/joints", MG_SOURCE_DIR);
    DIR *d = opendir(dir);
    assert_non_null(d);
    struct dirent *de;
    size_t nparts = 0;
    while ((de = readdir(d))) {
        size_t len = strlen(de->d_name);
        if (len < 5 || strcmp(de->d_name + len - 4, ".mxg"))
            continue;
        char rel[600];
        snprintf(rel, sizeof rel, "joints/%s", de->d_name);
        mg_joint *j = mg_test_load_joint(rel);
        const double radii[2] = {0, 3.175};
        for (int k = 0; k < 2; k++) {
            mg_eval *e = NULL;
            mg_error err;
            assert_int_equal(mg_eval_new(j, radii[k], MG_CUTS_OPENED, 0, &e, &err), MG_OK);
            char what[700];
            snprintf(what, sizeof what, "%s r=%g", de->d_name, radii[k]);
            mg_mesh_opts o = {0};
            for (size_t i = 0; i < e->nparts; i++, nparts++)
                check_part(what, &e->parts[i], &o, true, false, 0.5, NULL);
            mg_eval_free(e);
        }
        mg_joint_free(j);
    }
    closedir(d);
    print_message("%zu parts meshed exactly and checked\n", nparts);
    assert_true(nparts >= 120); /* 30 joints, 2 to 4 parts each, 2 radii */
}

/* At r = 0 (planar faces only) an exactly meshed part has no vertex that the outline
 * does not need: around every vertex the triangles span at least 3 distinct planes (a
 * corner of the model, or a point of an edge where a third face meets it). */
static size_t needless_vertices(const mg_mesh *m)
{
    size_t n = 0;
    double *pl = malloc((4 * m->nt + 1) * sizeof *pl);
    assert_non_null(pl);
    for (size_t t = 0; t < m->nt; t++) {
        const double *A = m->v + 3 * m->t[3 * t], *B = m->v + 3 * m->t[3 * t + 1], *C = m->v + 3 * m->t[3 * t + 2];
        double u[3] = {B[0] - A[0], B[1] - A[1], B[2] - A[2]}, w[3] = {C[0] - A[0], C[1] - A[1], C[2] - A[2]};
        double nx = u[1] * w[2] - u[2] * w[1], ny = u[2] * w[0] - u[0] * w[2], nz = u[0] * w[1] - u[1] * w[0];
        double l = sqrt(nx * nx + ny * ny + nz * nz);
        pl[4 * t] = nx / l, pl[4 * t + 1] = ny / l, pl[4 * t + 2] = nz / l;
        pl[4 * t + 3] = (nx * A[0] + ny * A[1] + nz * A[2]) / l;
    }
    for (size_t v = 0; v < m->nv; v++) {
        double seen[3][4];
        size_t ns = 0;
        for (size_t t = 0; t < m->nt && ns < 3; t++) {
            if (m->t[3 * t] != v && m->t[3 * t + 1] != v && m->t[3 * t + 2] != v)
                continue;
            bool old = false;
            for (size_t k = 0; k < ns && !old; k++)
                old = fabs(seen[k][0] - pl[4 * t]) + fabs(seen[k][1] - pl[4 * t + 1]) + fabs(seen[k][2] - pl[4 * t + 2]) < 1e-9 &&
                      fabs(seen[k][3] - pl[4 * t + 3]) < 1e-7;
            if (!old)
                memcpy(seen[ns++], pl + 4 * t, sizeof seen[0]);
        }
        n += ns < 3;
    }
    free(pl);
    return n;
}

static void test_minimal_planar(void **state)
{
    (void)state;
    const char *files[4] = {"joints/koshikake-ari-tsugi.mxg", "tests/data/mesh/kanawa-tsugi-v1.mxg", "joints/ari-kata-tsugi.mxg",
                            "tests/examples/square_peg.mxg"};
    for (int f = 0; f < 4; f++) {
        mg_joint *j = mg_test_load_joint(files[f]);
        mg_eval *e = NULL;
        assert_int_equal(mg_eval_new(j, 0, MG_CUTS_OPENED, 0, &e, NULL), MG_OK);
        for (size_t i = 0; i < e->nparts; i++) {
            mg_mesh m;
            mg_mesh_stats st;
            mg_mesh_opts o = {0};
            assert_int_equal(mg_eval_part_mesh(&e->parts[i], &o, &m, &st, NULL), MG_OK);
            assert_int_equal(st.method, MG_MESH_LAYERS);
            size_t bad = needless_vertices(&m);
            if (bad)
                fail_msg("%s %s: %zu of %zu vertices on a flat or straight stretch", files[f], e->parts[i].src->name, bad, m.nv);
            mg_mesh_free(&m);
        }
        mg_eval_free(e);
        mg_joint_free(j);
    }
}

/* Faces within the chord tolerance of the surface, at three tolerances: a layered joint
 * and two joints with cuts from several directions (one of them oblique). */
static void test_faces_on_surface(void **state)
{
    (void)state;
    /* (today's kanawa-tsugi is cut from the faces only, so the optimised kanawa of the
     * three-direction rework stands for the joints cut from several directions) */
    const char *files[3] = {"joints/koshikake-ari-tsugi.mxg", "tests/data/mesh/kanawa-tsugi-opt-3dir.mxg",
                            "joints/shiho-ari-tsugi.mxg"};
    const mg_mesh_method want[3] = {MG_MESH_LAYERS, MG_MESH_FACES, MG_MESH_FACES};
    for (int f = 0; f < 3; f++) {
        mg_joint *j = mg_test_load_joint(files[f]);
        mg_eval *e = NULL;
        assert_int_equal(mg_eval_new(j, 3.175, MG_CUTS_OPENED, 0, &e, NULL), MG_OK);
        const double tols[3] = {0.05, 0.01, 0.002};
        for (int k = 0; k < 3; k++) {
            mg_mesh_opts o = {.tolerance = tols[k]};
            for (size_t i = 0; i < e->nparts; i++) {
                check_part(files[f], &e->parts[i], &o, true, true, 0, NULL);
                mg_mesh m;
                mg_mesh_stats st;
                if (k > 0 || e->parts[i].src->ncuts == 0)
                    continue;
                assert_int_equal(mg_eval_part_mesh(&e->parts[i], &o, &m, &st, NULL), MG_OK);
                mg_mesh_free(&m);
                if (st.method != want[f])
                    fail_msg("%s %s: meshed by %s", files[f], e->parts[i].src->name, mg_mesh_method_name(st.method));
            }
        }
        mg_eval_free(e);
        mg_joint_free(j);
    }
}

/* kanawa-tsugi's members are one part turned 180 degrees: in the layered version of
 * tests/data/mesh and in the current one (cuts from three directions); so are
 * shingiri-daimochi-tsugi's and daimochi-tsugi's. */
static void test_mirror_parts(void **state)
{
    (void)state;
    const char *files[4] = {"tests/data/mesh/kanawa-tsugi-v1.mxg", "joints/kanawa-tsugi.mxg",
                            "joints/shingiri-daimochi-tsugi.mxg", "joints/daimochi-tsugi.mxg"};
    const char *pair[4][2] = {{"left", "right"}, {"left", "right"}, {"left", "right"}, {"lower", "upper"}};
    for (int f = 0; f < 4; f++) {
        mg_joint *j = mg_test_load_joint(files[f]);
        mg_eval *e = NULL;
        /* the v1 file's 2.7 mm^3 tip sliver is material the bit cannot reach from inside
         * the cut as drawn; from the air (the default) it can, so it is read without air */
        mg_eval_opts eo = mg_eval_opts_default();
        eo.radius = 3.175;
        eo.air_free = f != 0;
        assert_int_equal(mg_eval_build(j, &eo, &e, NULL), MG_OK);
        mg_mesh_opts o = {0};
        double v[2] = {NAN, NAN};
        for (size_t i = 0; i < e->nparts; i++)
            for (int k = 0; k < 2; k++)
                if (!strcmp(e->parts[i].src->name, pair[f][k]))
                    v[k] = check_part(files[f], &e->parts[i], &o, true, false, f == 0 ? 0.25 : 0.5, NULL);
        if (!(fabs(v[0] - v[1]) <= 1e-4 * v[0]))
            fail_msg("%s: %s %.4f, %s %.4f mm^3", files[f], pair[f][0], v[0], pair[f][1], v[1]);
        if (f == 0) {
            /* each member keeps the 2.7 mm^3 sliver at its tip (x > 13.8, y > 95.7 for left) */
            for (size_t i = 0; i < 2; i++) {
                size_t n = 0;
                assert_int_equal(mg_eval_part_components(&e->parts[i], -1, 0, &n, NULL), MG_OK);
                assert_int_equal(n, 2);
            }
        }
        mg_eval_free(e);
        mg_joint_free(j);
    }
}

/* The meshers on isuka-tsugi (upper part: cuts from several directions): the exact face
 * mesher by default, the grid mesher when asked for, and the same volume. */
static void test_grid_fallback(void **state)
{
    (void)state;
    mg_joint *j = mg_test_load_joint("tests/data/mesh/isuka-tsugi-v1.mxg");
    mg_eval *e = NULL;
    assert_int_equal(mg_eval_new(j, 3.175, MG_CUTS_OPENED, 0, &e, NULL), MG_OK);
    mg_mesh_opts o = {0};
    size_t faces = 0;
    for (size_t i = 0; i < e->nparts; i++) {
        mg_mesh_stats st;
        mg_mesh m;
        mg_mesh_init(&m);
        assert_int_equal(mg_eval_part_mesh(&e->parts[i], &o, &m, &st, NULL), MG_OK);
        mg_mesh_free(&m);
        faces += st.method == MG_MESH_FACES;
        double a = check_part("isuka-tsugi", &e->parts[i], &o, true, false, 0.25, NULL);
        mg_mesh_opts g = {.method = MG_MESH_GRID};
        assert_int_equal(mg_eval_part_mesh(&e->parts[i], &g, &m, &st, NULL), MG_OK);
        mg_mesh_free(&m);
        assert_int_equal(st.method, MG_MESH_GRID);
        double b = check_part("isuka-tsugi (grid)", &e->parts[i], &g, false, false, 0.25, NULL);
        if (!(fabs(a - b) <= 5e-4 * a))
            fail_msg("isuka-tsugi %s: exact mesh %.4f, grid %.4f mm^3", e->parts[i].src->name, a, b);
    }
    assert_int_equal(faces, 1);
    /* forcing the layered mesher on that part is an error, not a wrong mesh */
    o.method = MG_MESH_LAYERS;
    mg_mesh m;
    mg_mesh_init(&m);
    mg_error err;
    mg_status s0 = mg_eval_part_mesh(&e->parts[0], &o, &m, NULL, &err);
    mg_mesh_free(&m);
    mg_status s1 = mg_eval_part_mesh(&e->parts[1], &o, &m, NULL, &err);
    mg_mesh_free(&m);
    assert_true((s0 == MG_OK) != (s1 == MG_OK));
    mg_eval_free(e);
    mg_joint_free(j);
}

/* The face mesher on a cylinder and boxes cut from several directions (one oblique), at
 * two radii: exact, closed, on the surface, the model's components (4, 1 for
 * 'split': the slot and the ring cut close up at r = 3.175). */
static void test_several_directions(void **state)
{
    (void)state;
    mg_joint *j = mg_test_load_joint("tests/data/mesh/several-directions.mxg");
    const double radii[2] = {0.5, 3.175};
    for (int k = 0; k < 2; k++) {
        mg_eval *e = NULL;
        assert_int_equal(mg_eval_new(j, radii[k], MG_CUTS_OPENED, 0, &e, NULL), MG_OK);
        mg_mesh_opts o = {0};
        for (size_t i = 0; i < e->nparts; i++) {
            mg_mesh m;
            mg_mesh_stats st;
            check_part("several-directions", &e->parts[i], &o, true, true, 0, &m);
            if (!strcmp(e->parts[i].src->name, "split"))
                assert_int_equal(mg_mesh_components(&m), k == 0 ? 4 : 1);
            mg_mesh_free(&m);
            assert_int_equal(mg_eval_part_mesh(&e->parts[i], &o, &m, &st, NULL), MG_OK);
            assert_int_equal(st.method, MG_MESH_FACES);
            mg_mesh_free(&m);
        }
        mg_eval_free(e);
    }
    mg_joint_free(j);
}

/* Optimised joints (migumi optimize -r 3.175), cuts milled as written, meshed exactly (the
 * last two have cuts from several directions). */
static void test_optimised(void **state)
{
    (void)state;
    const char *files[4] = {"tests/data/mesh/koshikake-ari-tsugi-opt.mxg", "tests/data/mesh/kanawa-tsugi-opt.mxg",
                            "tests/data/mesh/shingiri-daimochi-tsugi-opt.mxg", "tests/data/mesh/kanawa-tsugi-opt-3dir.mxg"};
    for (int f = 0; f < 4; f++) {
        mg_joint *j = mg_test_load_joint(files[f]);
        mg_eval *e = NULL;
        assert_int_equal(mg_eval_new(j, 3.175, MG_CUTS_AS_WRITTEN, 0, &e, NULL), MG_OK);
        mg_mesh_opts o = {0};
        for (size_t i = 0; i < e->nparts; i++)
            check_part(files[f], &e->parts[i], &o, true, false, 0.5, NULL);
        mg_eval_free(e);
        mg_joint_free(j);
    }
}

/* Overlap of the meshes by ray parity against the exact slice-wise overlap. */
static void test_overlap_vs_check(void **state)
{
    (void)state;
    const char *files[4] = {"tests/examples/square_peg.mxg", "joints/koshikake-ari-tsugi.mxg",
                             "tests/data/mesh/kanawa-tsugi-v1.mxg", "joints/kanawa-tsugi.mxg"};
    for (int f = 0; f < 4; f++) {
        mg_joint *j = mg_test_load_joint(files[f]);
        mg_eval *e = NULL, *d = NULL;
        mg_error err;
        assert_int_equal(mg_eval_new(j, 3.175, MG_CUTS_OPENED, 0, &e, &err), MG_OK);
        assert_int_equal(mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &d, &err), MG_OK);
        mg_coupling_opts co = {.voxels = 16, .voxel_samples = 1};
        mg_coupling cp;
        assert_int_equal(mg_coupling_compute(e, d, &co, &cp, &err), MG_OK);
        mg_mesh *m = calloc(e->nparts, sizeof *m);
        assert_non_null(m);
        mg_mesh_opts o = {0};
        for (size_t i = 0; i < e->nparts; i++)
            check_part(files[f], &e->parts[i], &o, true, false, 0, &m[i]);
        double exact = 0, rays = 0;
        for (size_t k = 0; k < cp.npairs; k++) {
            exact += cp.pairs[k].overlap;
            if (cp.pairs[k].overlap > 0)
                rays += mesh_overlap(&m[cp.pairs[k].a], &m[cp.pairs[k].b], 0, 0.05);
        }
        print_message("%s: overlap %.3f mm^3 (check), %.3f (ray parity on the meshes)\n", files[f], exact, rays);
        assert_true(exact > 1);
        if (!(fabs(rays - exact) <= 5e-3 * exact))
            fail_msg("%s: mesh overlap %.3f vs %.3f", files[f], rays, exact);
        for (size_t i = 0; i < e->nparts; i++)
            mg_mesh_free(&m[i]);
        free(m);
        mg_coupling_free(&cp);
        mg_eval_free(e);
        mg_eval_free(d);
        mg_joint_free(j);
    }
}

/* The exact volume: analytic on a pocketed block with a round hole, and the same along
 * every axis on the bundled joints. */
static void test_exact_volume(void **state)
{
    (void)state;
    const char *files[3] = {"tests/examples/square_peg.mxg", "joints/koshikake-ari-tsugi.mxg", "joints/noge-tsugi.mxg"};
    for (int f = 0; f < 3; f++) {
        mg_joint *j = mg_test_load_joint(files[f]);
        mg_eval *e = NULL;
        assert_int_equal(mg_eval_new(j, 3.175, MG_CUTS_OPENED, 0, &e, NULL), MG_OK);
        for (size_t i = 0; i < e->nparts; i++) {
            double v[4];
            for (int a = -1; a < 3; a++)
                assert_int_equal(mg_eval_part_volume(&e->parts[i], a, &v[a + 1], NULL, NULL), MG_OK);
            for (int a = 1; a < 4; a++)
                if (!(fabs(v[a] - v[0]) <= 1e-4 * v[0]))
                    fail_msg("%s %s: volume %.4f along axis %d, %.4f along the best", files[f],
                             e->parts[i].src->name, v[a], a - 1, v[0]);
        }
        if (f == 0) {
            /* block 30^3 minus a 12 x 12 x 15 pocket with corners of radius 3.175:
             * opening leaves (4 - pi) r^2 of each corner square */
            double r = 3.175, want = 27000 - (144 - (4 - MG_PI) * r * r) * 15, got;
            assert_int_equal(mg_eval_part_volume(&e->parts[0], -1, &got, NULL, NULL), MG_OK);
            assert_near(got, want, 1e-6);
        }
        mg_eval_free(e);
        mg_joint_free(j);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_exact_volume),
        cmocka_unit_test(test_exact_joints),
        cmocka_unit_test(test_faces_on_surface),
        cmocka_unit_test(test_minimal_planar),
        cmocka_unit_test(test_mirror_parts),
        cmocka_unit_test(test_grid_fallback),
        cmocka_unit_test(test_several_directions),
        cmocka_unit_test(test_optimised),
        cmocka_unit_test(test_overlap_vs_check),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
