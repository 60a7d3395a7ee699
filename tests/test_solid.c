/* Solids and meshes: volumes, watertightness, orientation, flat faces, STL/3MF files. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include "testutil.h"

#include "migumi/solid.h"

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <zip.h>

static mg_csg *rect_csg(double x0, double y0, double x1, double y1)
{
    mg_vertex v[4] = {{x0, y0, 0}, {x1, y0, 0}, {x1, y1, 0}, {x0, y1, 0}};
    return mg_csg_new_loop(v, 4);
}

static mg_csg *circle_csg(double cx, double cy, double r)
{
    mg_vertex v[2] = {{cx - r, cy, 1}, {cx + r, cy, 1}};
    return mg_csg_new_loop(v, 2);
}

static mg_part *add_part(mg_joint *j, const char *name, mg_vec3 lo, mg_vec3 hi)
{
    j->parts = realloc(j->parts, (j->nparts + 1) * sizeof *j->parts);
    assert_non_null(j->parts);
    mg_part *p = &j->parts[j->nparts++];
    memset(p, 0, sizeof *p);
    p->name = mg_strdup(name);
    p->stock.kind = MG_STOCK_BOX;
    p->stock.min = lo;
    p->stock.max = hi;
    return p;
}

static void add_cut(mg_part *p, const char *name, mg_vec3 origin, mg_vec3 normal, double depth,
                    mg_csg *profile)
{
    p->cuts = realloc(p->cuts, (p->ncuts + 1) * sizeof *p->cuts);
    assert_non_null(p->cuts);
    mg_cut *c = &p->cuts[p->ncuts++];
    memset(c, 0, sizeof *c);
    c->name = mg_strdup(name);
    assert_int_equal(mg_frame_from_normal(origin, normal, &c->frame, NULL), MG_OK);
    c->depth = depth;
    c->radius = NAN;
    c->profile = profile;
}

/* 40 x 30 x 20 block with a 10 mm wide, 8 mm deep slot through along Y (from +Z). */
static mg_joint *slot_joint(void)
{
    mg_joint *j = mg_joint_new();
    mg_part *p = add_part(j, "block", (mg_vec3){0, 0, 0}, (mg_vec3){40, 30, 20});
    /* +Z normal: u = -Y, v = +X; slot X in [15, 25], through all of Y */
    add_cut(p, "slot", (mg_vec3){20, 15, 20}, (mg_vec3){0, 0, 1}, 8, rect_csg(-20, -5, 20, 5));
    return j;
}

/* peg in pocket: a block with a round-cornered pocket and a peg part that fills it. */
static mg_joint *peg_joint(void)
{
    mg_joint *j = mg_joint_new();
    mg_part *a = add_part(j, "base", (mg_vec3){0, 0, 0}, (mg_vec3){30, 30, 15});
    add_cut(a, "pocket", (mg_vec3){15, 15, 15}, (mg_vec3){0, 0, 1}, 8, rect_csg(-6, -6, 6, 6));
    mg_part *b = add_part(j, "peg", (mg_vec3){9, 9, 7}, (mg_vec3){21, 21, 25});
    add_cut(b, "hole", (mg_vec3){15, 15, 25}, (mg_vec3){0, 0, 1}, 5, circle_csg(0, 0, 3));
    return j;
}

static void check_mesh(const mg_mesh *m)
{
    mg_mesh_check ck;
    mg_mesh_validate(m, &ck);
    if (!ck.ok)
        print_message("mesh check: %zu tris, boundary %zu nonmanifold %zu misoriented %zu degenerate %zu vol %g\n",
                      m->nt, ck.boundary_edges, ck.nonmanifold_edges, ck.misoriented_edges,
                      ck.degenerate, ck.volume);
    assert_int_equal(ck.boundary_edges, 0);
    assert_int_equal(ck.nonmanifold_edges, 0);
    assert_int_equal(ck.misoriented_edges, 0);
    assert_int_equal(ck.degenerate, 0);
    assert_true(ck.volume > 0);
}

static void test_membership(void **state)
{
    (void)state;
    mg_joint *j = slot_joint();
    mg_eval *s = NULL;
    assert_int_equal(mg_eval_new(j, 0, MG_CUTS_OPENED, 0, &s, NULL), MG_OK);
    const mg_eval_part *p = &s->parts[0];
    assert_true(mg_eval_part_contains(p, (mg_vec3){5, 5, 5}));
    assert_false(mg_eval_part_contains(p, (mg_vec3){20, 5, 15}));  /* in the slot */
    assert_true(mg_eval_part_contains(p, (mg_vec3){20, 5, 11}));   /* below the slot */
    assert_false(mg_eval_part_contains(p, (mg_vec3){50, 5, 5}));
    mg_vec3 g;
    assert_near(mg_eval_part_sdf(p, (mg_vec3){20, 5, 10}, &g), -2, 1e-12);
    assert_near(g.z, 1, 1e-12); /* the slot floor: outward normal +z */
    mg_eval_free(s);
    mg_joint_free(j);
    /* the distance sign agrees with exact membership (peg joint, arcs included, r > 0) */
    j = peg_joint();
    assert_int_equal(mg_eval_new(j, 3.175, MG_CUTS_OPENED, 0, &s, NULL), MG_OK);
    mg_rng rng = {12345};
    for (int k = 0; k < 20000; k++) {
        mg_vec3 q = {mg_rng_uniform(&rng, -2, 32), mg_rng_uniform(&rng, -2, 32), mg_rng_uniform(&rng, -2, 27)};
        for (size_t i = 0; i < s->nparts; i++) {
            double d = mg_eval_part_sdf(&s->parts[i], q, NULL);
            if (fabs(d) < 1e-9)
                continue;
            assert_int_equal(d < 0, mg_eval_part_contains(&s->parts[i], q));
        }
    }
    mg_eval_free(s);
    mg_joint_free(j);
}

static void test_slot_volume(void **state)
{
    (void)state;
    mg_joint *j = slot_joint();
    mg_eval *s = NULL;
    assert_int_equal(mg_eval_new(j, 0, MG_CUTS_OPENED, 0, &s, NULL), MG_OK);
    mg_mesh m;
    mg_mesh_opts o = {.resolution = 40};
    mg_mesh_stats st;
    assert_int_equal(mg_eval_part_mesh(&s->parts[0], &o, &m, &st, NULL), MG_OK);
    check_mesh(&m);
    double vol = 40.0 * 30 * 20 - 10.0 * 30 * 8;
    assert_near(mg_mesh_volume(&m), vol, vol * 1e-3);
    /* planar faces: every vertex of a triangle whose normal is axis-aligned lies on a face plane */
    const double planes[3][4] = {{0, 40, 15, 25}, {0, 30, 0, 30}, {0, 20, 12, 20}};
    for (size_t t = 0; t < m.nt; t++) {
        const double *A = m.v + 3 * m.t[3 * t], *B = m.v + 3 * m.t[3 * t + 1], *C = m.v + 3 * m.t[3 * t + 2];
        double u[3] = {B[0] - A[0], B[1] - A[1], B[2] - A[2]}, w[3] = {C[0] - A[0], C[1] - A[1], C[2] - A[2]};
        double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
        double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (int ax = 0; ax < 3; ax++) {
            if (fabs(n[ax]) < l * (1 - 1e-9))
                continue;
            /* the three vertices share the coordinate, and it is one of the face planes */
            double x = A[ax];
            assert_near(B[ax], x, 1e-6);
            assert_near(C[ax], x, 1e-6);
            double best = INFINITY;
            for (int k = 0; k < 4; k++)
                best = fmin(best, fabs(x - planes[ax][k]));
            assert_true(best < 1e-6);
        }
    }
    mg_mesh_free(&m);
    mg_eval_free(s);
    mg_joint_free(j);
}

static void test_peg_states(void **state)
{
    (void)state;
    mg_joint *j = peg_joint();
    j->states = calloc(1, sizeof *j->states);
    j->nstates = 1;
    j->states[0].key = 1;
    j->states[0].moves = calloc(1, sizeof *j->states[0].moves);
    j->states[0].nmoves = 1;
    j->states[0].moves[0].part = 1;
    j->states[0].moves[0].x = mg_xform_identity();
    j->states[0].moves[0].x.t = (mg_vec3){0, 0, 30};
    for (int pass = 0; pass < 2; pass++) {
        mg_eval *s = NULL;
        assert_int_equal(mg_eval_new(j, pass ? 3.175 : 0, MG_CUTS_OPENED, pass ? 1 : 0, &s, NULL), MG_OK);
        for (size_t i = 0; i < s->nparts; i++) {
            mg_mesh m;
            mg_mesh_opts o = {.resolution = 48};
            assert_int_equal(mg_eval_part_mesh(&s->parts[i], &o, &m, NULL, NULL), MG_OK);
            check_mesh(&m);
            if (i == 1) {
                double lo = INFINITY;
                for (size_t v = 0; v < m.nv; v++)
                    lo = fmin(lo, m.v[3 * v + 2]);
                assert_near(lo, pass ? 37 : 7, 1e-6);
            }
            mg_mesh_free(&m);
        }
        mg_vec3 off[2];
        mg_eval_explode_offsets(s, 1, off);
        assert_near(off[1].z, 30, 1e-12);
        mg_eval_free(s);
    }
    mg_joint_free(j);
}

static void test_writers(void **state)
{
    (void)state;
    mg_joint *j = peg_joint();
    mg_eval *s = NULL;
    assert_int_equal(mg_eval_new(j, 0, MG_CUTS_OPENED, 0, &s, NULL), MG_OK);
    mg_mesh m[2];
    const mg_mesh *mp[2] = {&m[0], &m[1]};
    const char *names[2] = {"base", "peg & co"};
    char dir[1024], path[1200], cmd[2600];
    snprintf(dir, sizeof dir, "%s/test_solid_out", MG_BINARY_DIR);
    mkdir(dir, 0777);
    bool have_admesh = system("command -v admesh > /dev/null 2>&1") == 0;
    for (int i = 0; i < 2; i++) {
        mg_mesh_opts o = {.resolution = 40};
        assert_int_equal(mg_eval_part_mesh(&s->parts[i], &o, &m[i], NULL, NULL), MG_OK);
        snprintf(path, sizeof path, "%s/%s.stl", dir, s->parts[i].src->name);
        assert_int_equal(mg_mesh_write_stl(&m[i], names[i], path, NULL), MG_OK);
        struct stat sb;
        assert_int_equal(stat(path, &sb), 0);
        assert_int_equal((size_t)sb.st_size, 84 + 50 * m[i].nt);
        if (have_admesh) {
            snprintf(cmd, sizeof cmd, "timeout 60 admesh --exact '%s'", path);
            char *out = NULL;
            int rc = mg_test_run(cmd, &out);
            assert_int_equal(rc, 0);
            /* admesh prints "Number of parts : 1", "Degenerate facets : 0", "Edges fixed : 0",
             * "Facets removed : 0", "Facets added : 0", "Backwards edges : 0" ... */
            const char *keys[] = {"Degenerate facets", "Edges fixed", "Facets removed", "Facets added",
                                  "Facets reversed", "Backwards edges"};
            for (size_t k = 0; k < sizeof keys / sizeof keys[0]; k++) {
                const char *q = strstr(out, keys[k]);
                assert_non_null(q);
                q = strchr(q, ':');
                assert_non_null(q);
                assert_int_equal(atoi(q + 1), 0);
            }
            const char *q = strstr(out, "Total disconnected facets");
            assert_non_null(q);
            assert_int_equal(atoi(strchr(q, ':') + 1), 0);
            free(out);
        }
        snprintf(path, sizeof path, "%s/%s.obj", dir, s->parts[i].src->name);
        assert_int_equal(mg_mesh_write_obj(&m[i], names[i], path, NULL), MG_OK);
    }
    snprintf(path, sizeof path, "%s/joint.3mf", dir);
    assert_int_equal(mg_mesh_write_3mf(mp, names, 2, path, NULL), MG_OK);
    int zerr = 0;
    zip_t *za = zip_open(path, ZIP_RDONLY, &zerr);
    assert_non_null(za);
    zip_stat_t zs;
    assert_int_equal(zip_stat(za, "3D/3dmodel.model", 0, &zs), 0);
    zip_file_t *ct = zip_fopen(za, "[Content_Types].xml", 0);
    assert_non_null(ct);
    zip_fclose(ct);
    char *xml = malloc(zs.size + 1);
    zip_file_t *zf = zip_fopen(za, "3D/3dmodel.model", 0);
    assert_non_null(zf);
    assert_int_equal(zip_fread(zf, xml, zs.size), (zip_int64_t)zs.size);
    xml[zs.size] = 0;
    zip_fclose(zf);
    assert_non_null(strstr(xml, "unit=\"millimeter\""));
    assert_non_null(strstr(xml, "name=\"base\""));
    assert_non_null(strstr(xml, "name=\"peg &amp; co\""));
    assert_non_null(strstr(xml, "<item objectid=\"2\"/>"));
    free(xml);
    zip_discard(za);
    for (int i = 0; i < 2; i++)
        mg_mesh_free(&m[i]);
    mg_eval_free(s);
    mg_joint_free(j);
}

/* every bundled joint at r = 0 and r = 3.175: closed, oriented, positive volume */
static void test_bundled_joints(void **state)
{
    (void)state;
    char dir[1024];
    snprintf(dir, sizeof dir, "%s/joints", MG_SOURCE_DIR);
    DIR *d = opendir(dir);
    if (!d)
        skip();
    struct dirent *e;
    char **names = NULL;
    size_t n = 0;
    while ((e = readdir(d))) {
        size_t l = strlen(e->d_name);
        if (l > 4 && strcmp(e->d_name + l - 4, ".mxg") == 0) {
            names = realloc(names, (n + 1) * sizeof *names);
            names[n++] = mg_strdup(e->d_name);
        }
    }
    closedir(d);
    for (size_t i = 0; i < n; i++) {
        char path[1400];
        snprintf(path, sizeof path, "%s/%s", dir, names[i]);
        mg_joint *j = NULL;
        mg_error err;
        if (mg_mxg_load(path, NULL, 0, &j, &err) != MG_OK) {
            print_message("skip %s: %s\n", names[i], err.msg);
            free(names[i]);
            continue;
        }
        for (int pass = 0; pass < 2; pass++) {
            mg_eval *s = NULL;
            mg_status st = mg_eval_new(j, pass ? 3.175 : 0, MG_CUTS_OPENED, 0, &s, &err);
            if (st != MG_OK) {
                print_message("%s r=%s: %s\n", names[i], pass ? "3.175" : "0", err.msg);
                fail();
            }
            for (size_t p = 0; p < s->nparts; p++) {
                mg_mesh m;
                mg_mesh_opts o = {.resolution = 36};
                assert_int_equal(mg_eval_part_mesh(&s->parts[p], &o, &m, NULL, &err), MG_OK);
                mg_mesh_check ck;
                mg_mesh_validate(&m, &ck);
                if (!ck.ok)
                    print_message("%s r=%d part %s: %zu tris boundary %zu nonmanifold %zu misoriented %zu degenerate %zu vol %g\n",
                                  names[i], pass, s->parts[p].src->name, m.nt, ck.boundary_edges,
                                  ck.nonmanifold_edges, ck.misoriented_edges, ck.degenerate, ck.volume);
                assert_true(ck.ok);
                mg_mesh_free(&m);
            }
            mg_eval_free(s);
        }
        mg_joint_free(j);
        free(names[i]);
    }
    free(names);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_membership),
        cmocka_unit_test(test_slot_volume),
        cmocka_unit_test(test_peg_states),
        cmocka_unit_test(test_writers),
        cmocka_unit_test(test_bundled_joints),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
