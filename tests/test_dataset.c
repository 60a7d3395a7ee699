/* The joint dataset (issue #7): the 30 joints exist, parse, validate at r = 0 and render;
 * the validator and the assemblability check catch broken joints. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "testutil.h"

#include "migumi/analysis.h"
#include "migumi/render.h"
#include "migumi/solid.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const joint_names[30] = {
    "ari-kata-tsugi", "ari-tsugi", "daimochi-tsugi", "isuka-tsugi", "koshikake-ari-tsugi",
    "kine-kata-tsugi", "koshikake-mechigai-ari-tsugi", "koshikake-mechigai-kama-tsugi",
    "kanawa-tsugi", "mechigai-tsugi", "noge-tsugi", "okkake-daisen-tsugi", "shiho-ari-tsugi",
    "shiho-ari-tsugi-type-2", "shiho-ari-tsugi-type-3", "sumi-niho-kama-tsugi", "sao-shachi-tsugi",
    "chiri-kogara-kumi-tsugi", "finger-joint", "kakushi-arigata-kumi-tsugi", "kiguchi-ari",
    "kama-hozo-kumi", "koshitsuki-jyuji-aikaki-tsugi", "koshi-kake-ari-otoshi-shugichi",
    "ken-tome-hozo-tsugi", "tasuki-gake-watari-ago", "uwaba-tome-toshi-hozo-tsugi",
    "sashi-awase-komisen-uchi", "shingiri-daimochi-tsugi", "suberi-hozo-sashi"};

/* coarse settings: the whole file must stay cheap under ASan */
static void coarse_opts(mg_validate_opts *o)
{
    mg_validate_opts_default(o);
    o->cell = 1.0;
    o->assembly.step = 1.0;
    o->assembly.cell = 1.5;
}

static mg_joint *parse(const char *text)
{
    mg_joint *j = NULL;
    mg_error err;
    mg_error_clear(&err);
    mg_status st = mg_mxg_parse(text, strlen(text), "test.mxg", NULL, 0, &j, &err);
    if (st)
        fprintf(stderr, "parse: %s\n", err.msg);
    assert_int_equal(st, MG_OK);
    return j;
}

static void validate(const mg_joint *j, mg_validation *v)
{
    mg_validate_opts o;
    coarse_opts(&o);
    o.cell = 0.5;
    mg_error err;
    mg_error_clear(&err);
    mg_status st = mg_validate_joint(j, &o, v, &err);
    if (st)
        fprintf(stderr, "validate: %s\n", err.msg);
    assert_int_equal(st, MG_OK);
}

/* ---- the dataset ---- */

static void test_dataset_names(void **state)
{
    (void)state;
    char dir[1024];
    snprintf(dir, sizeof dir, "%s/joints", MG_SOURCE_DIR);
    char **files = NULL;
    size_t n = 0;
    mg_error err;
    assert_int_equal(mg_list_joint_files(dir, &files, &n, &err), MG_OK);
    assert_int_equal(n, 30);
    for (size_t i = 0; i < 30; i++) {
        char want[1200];
        snprintf(want, sizeof want, "%s/%s.mxg", dir, joint_names[i]);
        bool found = false;
        for (size_t k = 0; k < n && !found; k++)
            found = strcmp(files[k], want) == 0;
        if (!found)
            fprintf(stderr, "missing joint file %s\n", want);
        assert_true(found);
    }
    mg_free_joint_files(files, n);
}

static void rgb_chroma(const double c[3], double out[2])
{
    double s = c[0] + c[1] + c[2];
    out[0] = s > 0 ? c[0] / s : 0;
    out[1] = s > 0 ? c[1] / s : 0;
}

/* parts whose colour covers at least a few pixels of the picture */
static size_t visible_parts(const mg_image *im, size_t nparts)
{
    size_t counts[16] = {0};
    double pal[16][2];
    for (size_t p = 0; p < nparts && p < 16; p++) {
        double rgb[3];
        mg_part_color(p, rgb);
        rgb_chroma(rgb, pal[p]);
    }
    for (int i = 0; i < im->w * im->h; i++) {
        const unsigned char *px = im->rgb + 3 * i;
        int mx = px[0] > px[1] ? (px[0] > px[2] ? px[0] : px[2]) : (px[1] > px[2] ? px[1] : px[2]);
        int mn = px[0] < px[1] ? (px[0] < px[2] ? px[0] : px[2]) : (px[1] < px[2] ? px[1] : px[2]);
        if (mx - mn < 40)
            continue; /* grey: background, ground, outlines */
        double c[3] = {px[0], px[1], px[2]}, ch[2];
        rgb_chroma(c, ch);
        size_t best = 0;
        double bd = INFINITY;
        for (size_t p = 0; p < nparts && p < 16; p++) {
            double d = hypot(ch[0] - pal[p][0], ch[1] - pal[p][1]);
            if (d < bd) {
                bd = d;
                best = p;
            }
        }
        if (bd < 0.06)
            counts[best]++;
    }
    size_t vis = 0;
    for (size_t p = 0; p < nparts && p < 16; p++)
        vis += counts[p] >= 4;
    return vis;
}

static void test_dataset_joints(void **state)
{
    (void)state;
    size_t nfail = 0;
    for (size_t i = 0; i < 30; i++) {
        char path[1200];
        snprintf(path, sizeof path, "%s/joints/%s.mxg", MG_SOURCE_DIR, joint_names[i]);
        mg_joint *j = NULL;
        mg_error err;
        mg_error_clear(&err);
        mg_status st = mg_mxg_load(path, NULL, 0, &j, &err);
        if (st) {
            fprintf(stderr, "%s: does not parse: %s\n", joint_names[i], err.msg);
            nfail++;
            continue;
        }
        assert_true(j->nparts >= 2);
        assert_true(mg_joint_cut_count(j) >= 1);
        assert_true(mg_joint_directions(j) >= 1);

        mg_validate_opts o;
        coarse_opts(&o);
        mg_validation v;
        st = mg_validate_joint(j, &o, &v, &err);
        if (st) {
            fprintf(stderr, "%s: validation error: %s\n", joint_names[i], err.msg);
            nfail++;
        } else if (!v.ok) {
            fprintf(stderr, "%s: INVALID: %s\n", joint_names[i], v.reason);
            nfail++;
        }

        mg_eval *s = NULL;
        st = mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &s, &err);
        assert_int_equal(st, MG_OK);
        mg_render_opts ro = mg_render_opts_default();
        ro.width = 64;
        ro.height = 48;
        ro.supersample = 1;
        ro.exploded = true;
        ro.mesh.resolution = 24;
        mg_image im = {0};
        st = mg_render_eval(s, &ro, &im, &err);
        if (st)
            fprintf(stderr, "%s: render: %s\n", joint_names[i], err.msg);
        assert_int_equal(st, MG_OK);
        assert_int_equal(im.w, 64);
        assert_int_equal(im.h, 48);
        size_t vis = visible_parts(&im, j->nparts);
        if (vis < 2) {
            fprintf(stderr, "%s: only %zu part colour(s) visible in the exploded render\n", joint_names[i], vis);
            nfail++;
        }
        mg_image_free(&im);
        mg_eval_free(s);
        mg_joint_free(j);
    }
    if (nfail)
        fprintf(stderr, "%zu dataset check(s) failed\n", nfail);
    assert_int_equal(nfail, 0);
}

/* ---- interlock (issue #16): every joint locks at its assembled state ---- */

/* unit direction record of part p closest to (x, y, z), or NULL */
static const mg_interlock_dir *find_dir(const mg_interlock_part *q, double x, double y, double z)
{
    double l = sqrt(x * x + y * y + z * z);
    for (size_t k = 0; k < q->ndirs; k++) {
        mg_vec3 d = q->dirs[k].d;
        if ((d.x * x + d.y * y + d.z * z) / l > 0.99999)
            return &q->dirs[k];
    }
    return NULL;
}

static void test_dataset_locks(void **state)
{
    (void)state;
    mg_interlock_opts o;
    mg_interlock_opts_default(&o);
    o.cell = 1.0; /* coarse rows: the whole dataset stays cheap under ASan */
    size_t nfail = 0, nlocks = 0;
    for (size_t i = 0; i < 30; i++) {
        char path[1200];
        snprintf(path, sizeof path, "%s/joints/%s.mxg", MG_SOURCE_DIR, joint_names[i]);
        mg_joint *j = NULL;
        mg_error err;
        mg_error_clear(&err);
        assert_int_equal(mg_mxg_load(path, NULL, 0, &j, &err), MG_OK);
        mg_interlock_report r;
        mg_status st = mg_interlock_check(j, 0, &o, &r, &err);
        if (st)
            fprintf(stderr, "%s: interlock: %s\n", joint_names[i], err.msg);
        assert_int_equal(st, MG_OK);
        nlocks += r.locks;
        if (!r.locks) {
            const mg_interlock_part *q = &r.parts[r.first_unlocked];
            fprintf(stderr, "%s: does not lock: %s has %zu free direction(s)\n", joint_names[i],
                    j->parts[r.first_unlocked].name, q->nfree);
            nfail++;
        }
        /* every key, pin and member that moves first leaves along a free path */
        for (size_t p = 0; p < r.nparts; p++) {
            const mg_interlock_part *q = &r.parts[p];
            if (!q->has_path)
                continue;
            const mg_interlock_dir *d = find_dir(q, q->path.x, q->path.y, q->path.z);
            if (!d || !d->free) {
                fprintf(stderr, "%s: %s cannot start along its path\n", joint_names[i], j->parts[p].name);
                nfail++;
            }
        }
        mg_interlock_report_free(&r);
        mg_joint_free(j);
    }
    assert_int_equal(nlocks, 30); /* the finger joint too, since it is pinned */
    assert_int_equal(nfail, 0);
}

/* ---- the validator on small synthetic joints ---- */

static const char *good_joint =
    "units mm\n"
    "joint \"t\" { }\n"
    "part a { stock box(min = [-10, -10, -10], max = [10, 10, 0]) }\n"
    "part b { stock box(min = [-10, -10, 0], max = [10, 10, 10]) }\n"
    "assembly { state 1 { move b by [0, 0, 20] } }\n";

static void test_validate_good(void **state)
{
    (void)state;
    mg_joint *j = parse(good_joint);
    mg_validation v;
    validate(j, &v);
    assert_true(v.ok);
    assert_true(v.connected && v.nonempty && v.overlap_ok && v.voids_ok);
    assert_near(v.overlap, 0, 1e-9);
    assert_near(v.void_volume, 0, 1e-9);
    assert_near(v.parts[0].volume, 4000, 4000 * 0.05);
    assert_int_equal(v.parts[0].components, 1);
    assert_true(v.assembly.ok && v.assembly.separated && !v.assembly.collision);
    assert_true(v.assembly.steps >= 20);
    mg_joint_free(j);
}

static void test_validate_disconnected(void **state)
{
    (void)state;
    mg_joint *j = parse("units mm\n"
                        "joint \"t\" { }\n"
                        "part a { stock box(min = [-10, -10, -10], max = [10, 10, 0])\n"
                        "  cut split { plane origin [0, 0, 0] normal [0, 0, 1] depth 12\n"
                        "    profile rect(min = [-100, -1], max = [100, 1]) } }\n"
                        "part b { stock box(min = [-10, -10, 0], max = [10, 10, 10]) }\n"
                        "assembly { state 1 { move b by [0, 0, 20] } }\n");
    mg_validation v;
    validate(j, &v);
    assert_false(v.ok);
    assert_false(v.connected);
    assert_int_equal(v.parts[0].components, 2);
    assert_near(v.parts[0].stray, 1800, 200);
    assert_non_null(strstr(v.reason, "separate pieces"));
    mg_joint_free(j);
}

static void test_validate_void(void **state)
{
    (void)state;
    /* a blind pocket in a covered by b: an enclosed 6 x 6 x 3 void */
    mg_joint *j = parse("units mm\n"
                        "joint \"t\" { }\n"
                        "part a { stock box(min = [-10, -10, -10], max = [10, 10, 0])\n"
                        "  cut pocket { plane origin [0, 0, 0] normal [0, 0, 1] depth 3\n"
                        "    profile rect(min = [-3, -3], max = [3, 3]) } }\n"
                        "part b { stock box(min = [-10, -10, 0], max = [10, 10, 10]) }\n"
                        "assembly { state 1 { move b by [0, 0, 20] } }\n");
    mg_validation v;
    validate(j, &v);
    assert_false(v.ok);
    assert_true(v.connected && v.overlap_ok);
    assert_false(v.voids_ok);
    assert_near(v.void_volume, 108, 20);
    assert_true(fabs(v.void_where.x) < 3 && fabs(v.void_where.y) < 3 && v.void_where.z < 0 && v.void_where.z > -3);
    assert_true(v.assembly.ok);
    mg_joint_free(j);
}

static void test_validate_overlap(void **state)
{
    (void)state;
    mg_joint *j = parse("units mm\n"
                        "joint \"t\" { }\n"
                        "part a { stock box(min = [-10, -10, -10], max = [10, 10, 0.5]) }\n"
                        "part b { stock box(min = [-10, -10, -0.5], max = [10, 10, 10]) }\n"
                        "assembly { state 1 { move b by [0, 0, 20] } }\n");
    mg_validation v;
    validate(j, &v);
    assert_false(v.ok);
    assert_false(v.overlap_ok);
    assert_near(v.overlap, 400, 1e-6); /* rows crossing the slab integrate it exactly */
    assert_int_equal(v.overlap_a, 0);
    assert_int_equal(v.overlap_b, 1);
    mg_joint_free(j);
}

/* a dovetail: the male can be lifted out along +Z but not pulled along -Y */
static const char *dovetail =
    "units mm\n"
    "joint \"t\" { }\n"
    "let tenon = trapezoid(bottom = 9, top = 14, height = 15, center = [0, 7.5])\n"
    "let zone = rect(min = [-17, 0], max = [17, 17])\n"
    "part male {\n"
    "  stock box(min = [-15, -60, -15], max = [15, 15, 15])\n"
    "  cut cheeks { plane origin [0, 0, -15] normal [0, 0, -1] depth 32\n"
    "    profile mirror(difference(zone, tenon), [1, 1]) } }\n"
    "part female {\n"
    "  stock box(min = [-15, 0, -15], max = [15, 60, 15])\n"
    "  cut socket { plane origin [0, 0, 15] normal [0, 0, 1] depth 32\n"
    "    profile rotate(tenon, 90) } }\n";

static mg_joint *dovetail_with(const char *assembly)
{
    char text[4096];
    snprintf(text, sizeof text, "%s%s", dovetail, assembly);
    return parse(text);
}

static void test_assembly_dovetail(void **state)
{
    (void)state;
    mg_assembly_opts o = {0};
    mg_assembly_report r;
    mg_error err;
    mg_error_clear(&err);

    /* lifting out: fine */
    mg_joint *j = dovetail_with("assembly { state 1 { move male by [0, 0, 10] } state 2 { move male by [0, 0, 45] } }\n");
    mg_validation v;
    validate(j, &v);
    if (!v.ok)
        fprintf(stderr, "dovetail: %s\n", v.reason);
    assert_true(v.ok);
    assert_int_equal(mg_assembly_check(j, &o, &r, &err), MG_OK);
    assert_true(r.ok);
    assert_false(r.collision);
    assert_true(r.separated);
    assert_near(r.max_overlap, 0, 1e-6);
    assert_true(r.steps >= 90); /* 45 mm in 0.5 mm steps */
    mg_joint_free(j);

    /* pulling along -Y: the dovetail head hits the socket's narrow neck at once */
    j = dovetail_with("assembly { state 1 { move male by [0, -40, 0] } }\n");
    assert_int_equal(mg_assembly_check(j, &o, &r, &err), MG_OK);
    assert_false(r.ok);
    assert_true(r.collision);
    assert_near(r.from_key, 0, 0);
    assert_near(r.to_key, 1, 0);
    assert_true(r.fraction > 0 && r.fraction <= 0.05);
    assert_int_equal(r.a, 0);
    assert_int_equal(r.b, 1);
    assert_true(r.overlap > 0.5);
    mg_joint_free(j);

    /* first lifted half-way (fine), then pulled sideways: collides in the second segment */
    j = dovetail_with("assembly { state 1 { move male by [0, 0, 10] } state 2 { move male by [0, -40, 10] } }\n");
    assert_int_equal(mg_assembly_check(j, &o, &r, &err), MG_OK);
    assert_true(r.collision);
    assert_near(r.from_key, 1, 0);
    assert_near(r.to_key, 2, 0);
    mg_joint_free(j);

    /* lifted too little: no collision but not apart at the end */
    j = dovetail_with("assembly { state 1 { move male by [0, 0, 20] } }\n");
    assert_int_equal(mg_assembly_check(j, &o, &r, &err), MG_OK);
    assert_false(r.collision);
    assert_false(r.separated);
    assert_false(r.ok);
    mg_joint_free(j);

    /* stacked boxes, the upper one pushed down: caught at the first 0.5 mm step, with the
     * overlap measured along the motion (0.5 x 20 x 20 mm) */
    j = parse("units mm\n"
              "joint \"t\" { }\n"
              "part a { stock box(min = [-10, -10, -10], max = [10, 10, 0]) }\n"
              "part b { stock box(min = [-10, -10, 0], max = [10, 10, 10]) }\n"
              "assembly { state 1 { move b by [0, 0, -20] } }\n");
    assert_int_equal(mg_assembly_check(j, &o, &r, &err), MG_OK);
    assert_true(r.collision);
    assert_near(r.fraction, 1.0 / 40, 1e-12);
    assert_near(r.overlap, 200, 1e-6);
    mg_joint_free(j);

    /* no assembly states at all */
    j = dovetail_with("");
    assert_int_equal(mg_assembly_check(j, &o, &r, &err), MG_OK);
    assert_false(r.has_states);
    assert_false(r.ok);
    mg_joint_free(j);
}

static void test_assembly_rotation(void **state)
{
    (void)state;
    /* a pin in a round hole may turn about its axis and then come out along it */
    mg_joint *j = parse("units mm\n"
                        "joint \"t\" { }\n"
                        "part block { stock box(min = [-10, -10, -10], max = [10, 10, 10])\n"
                        "  cut hole { plane origin [0, 0, 10] normal [0, 0, 1] depth 20\n"
                        "    profile circle(center = [0, 0], radius = 4) } }\n"
                        "part pin { stock cylinder(base = [0, 0, -10], axis = [0, 0, 1], radius = 4, length = 20) }\n"
                        "assembly { state 1 { rotate pin about [0, 0, 1] by 90 }\n"
                        "           state 2 { rotate pin about [0, 0, 1] by 90; move pin by [0, 0, 30] } }\n");
    mg_assembly_opts o = {0};
    mg_assembly_report r;
    mg_error err;
    mg_error_clear(&err);
    assert_int_equal(mg_assembly_check(j, &o, &r, &err), MG_OK);
    if (r.collision)
        fprintf(stderr, "rotation: overlap %g at %g of %g -> %g\n", r.overlap, r.fraction, r.from_key, r.to_key);
    assert_false(r.collision);
    assert_true(r.ok);
    mg_joint_free(j);
}

static void test_dataset_helpers(void **state)
{
    (void)state;
    mg_joint *j = dovetail_with("");
    assert_int_equal(mg_joint_cut_count(j), 2);
    assert_int_equal(mg_joint_directions(j), 2);
    mg_joint_free(j);
    char **files = NULL;
    size_t n = 0;
    mg_error err;
    assert_int_equal(mg_list_joint_files("/nonexistent-dir-migumi", &files, &n, &err), MG_ERR_IO);
}

/* ---- the CLI commands on a tiny joint (validate, gallery, bench) ---- */

static void write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

static void test_cli(void **state)
{
    (void)state;
    char dir[1024], good[1200], bad[1200], cmd[4096], png[1200], md[1200];
    snprintf(dir, sizeof dir, "%s/test_dataset_cli", MG_BINARY_DIR);
    snprintf(cmd, sizeof cmd, "rm -rf '%s' && mkdir -p '%s/in'", dir, dir);
    assert_int_equal(mg_test_run(cmd, NULL), 0);
    snprintf(good, sizeof good, "%s/in/good.mxg", dir);
    snprintf(bad, sizeof bad, "%s/bad.mxg", dir);
    write_text(good, good_joint);
    write_text(bad, "units mm\n"
                    "joint \"t\" { }\n"
                    "part a { stock box(min = [-10, -10, -10], max = [10, 10, 0.5]) }\n"
                    "part b { stock box(min = [-10, -10, -0.5], max = [10, 10, 10]) }\n"
                    "assembly { state 1 { move b by [0, 0, 20] } }\n");
    char *out = NULL;
    snprintf(cmd, sizeof cmd, "'%s' validate '%s' --cell 1", MG_CLI_PATH, good);
    assert_int_equal(mg_test_run(cmd, &out), 0);
    assert_non_null(strstr(out, "good"));
    assert_non_null(strstr(out, "0 failing"));
    free(out);
    snprintf(cmd, sizeof cmd, "'%s' validate '%s/in' '%s' --cell 1", MG_CLI_PATH, dir, bad);
    assert_int_equal(mg_test_run(cmd, &out), 3);
    assert_non_null(strstr(out, "FAIL: parts a and b overlap"));
    assert_non_null(strstr(out, "1 failing"));
    free(out);
    snprintf(cmd, sizeof cmd, "'%s' validate --json '%s' --cell 1", MG_CLI_PATH, good);
    assert_int_equal(mg_test_run(cmd, &out), 0);
    assert_non_null(strstr(out, "\"connected\": true"));
    free(out);
    snprintf(cmd, sizeof cmd, "'%s' validate", MG_CLI_PATH);
    assert_int_equal(mg_test_run(cmd, NULL), 2);

    /* check --interlock: two stacked blocks slide apart sideways (exit 1, and validate
     * still passes them: the lock is reported, not failed); a dataset joint locks */
    snprintf(cmd, sizeof cmd, "'%s' check --interlock '%s'", MG_CLI_PATH, good);
    assert_int_equal(mg_test_run(cmd, &out), 1);
    assert_non_null(strstr(out, "DOES NOT LOCK"));
    assert_non_null(strstr(out, "b: NOT LOCKED"));
    free(out);
    snprintf(cmd, sizeof cmd, "'%s' validate '%s' --cell 1", MG_CLI_PATH, good);
    assert_int_equal(mg_test_run(cmd, &out), 0);
    assert_non_null(strstr(out, "locks"));
    assert_non_null(strstr(out, " NO "));
    free(out);
    snprintf(cmd, sizeof cmd, "'%s' check --interlock '%s/joints/kanawa-tsugi.mxg' --state 1", MG_CLI_PATH, MG_SOURCE_DIR);
    assert_int_equal(mg_test_run(cmd, &out), 0);
    assert_non_null(strstr(out, "state 1 (design, r = 0): locks"));
    assert_non_null(strstr(out, "sen: loose"));
    free(out);
    snprintf(cmd, sizeof cmd, "'%s' check --interlock '%s' --json", MG_CLI_PATH, good);
    assert_int_equal(mg_test_run(cmd, NULL), 2);

    snprintf(cmd, sizeof cmd, "'%s' gallery '%s/in' -o '%s/pics' --size 64x32", MG_CLI_PATH, dir, dir);
    assert_int_equal(mg_test_run(cmd, &out), 0);
    free(out);
    snprintf(png, sizeof png, "%s/pics/good.png", dir);
    snprintf(md, sizeof md, "%s/pics.md", dir);
    FILE *f = fopen(png, "rb");
    assert_non_null(f);
    fclose(f);
    char *text = NULL;
    size_t len = 0;
    mg_error err;
    assert_int_equal(mg_read_file(md, &text, &len, &err), MG_OK);
    assert_non_null(strstr(text, "| t |  |  | 2 | 0 | 0 | yes | ![good](pics/good.png) |"));
    free(text);

    snprintf(cmd, sizeof cmd, "'%s' bench '%s/in' --methods design,mo --quiet", MG_CLI_PATH, dir);
    assert_int_equal(mg_test_run(cmd, &out), 0);
    assert_non_null(strstr(out, "good"));
    assert_non_null(strstr(out, "summary"));
    assert_non_null(strstr(out, "100.00"));
    free(out);
    snprintf(cmd, sizeof cmd, "'%s' bench '%s/in' --methods nope", MG_CLI_PATH, dir);
    assert_int_equal(mg_test_run(cmd, NULL), 2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_dataset_names),
        cmocka_unit_test(test_validate_good),
        cmocka_unit_test(test_validate_disconnected),
        cmocka_unit_test(test_validate_void),
        cmocka_unit_test(test_validate_overlap),
        cmocka_unit_test(test_assembly_dovetail),
        cmocka_unit_test(test_assembly_rotation),
        cmocka_unit_test(test_dataset_helpers),
        cmocka_unit_test(test_cli),
        cmocka_unit_test(test_dataset_joints),
        cmocka_unit_test(test_dataset_locks),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
