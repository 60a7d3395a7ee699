/* Reliability guarantees of issue #18 at the library level (docs/reliability.md):
 * D1 every length the reader accepts is written back in a form it reads again, and larger
 * ones are refused by reader and writers alike; D2 xor chains are refused early; D4/D8
 * atomic writes (symlinks, failed writes, a full disk simulated by RLIMIT_FSIZE); D9 JSON
 * syntax errors carry a column; D10 3MF bytes do not depend on the time. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "testutil.h"
#include "migumi/geom2.h"
#include "migumi/mxg.h"
#include "migumi/solid.h"

#include <dirent.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>
#include <zip.h>

#define REL MG_SOURCE_DIR "/tests/data/reliability/"

static void assert_fails_with(mg_status st, mg_status want, const mg_error *e, const char *needle)
{
    if (st != want)
        fail_msg("status %d, expected %d: %s", (int)st, (int)want, e->msg);
    if (!strstr(e->msg, needle))
        fail_msg("message '%s' lacks '%s'", e->msg, needle);
}

/* A one-part joint whose coordinates reach magnitude m (mm), as .mxg text. */
static void big_text(char *buf, size_t cap, double m)
{
    snprintf(buf, cap,
             "part p {\n  stock box(min = [%.17g, 0, 0], max = [10, 10, %.17g])\n"
             "  cut c { plane origin [%.17g, 5, %.17g] normal [0, 0, 1] depth 5\n"
             "          profile rect(min = [%.17g, 2], max = [5, 8]) }\n}\n"
             "assembly { state 1 { move p by [%.17g, 0, 0] } }\n",
             -m, m, -m / 2, m, -m, m);
}

static mg_joint *parse_ok(const char *text)
{
    mg_joint *j = NULL;
    mg_error e;
    mg_error_clear(&e);
    assert_ok(mg_mxg_parse(text, strlen(text), "t.mxg", NULL, 0, &j, &e), &e);
    return j;
}

/* D1: parse -> write -> parse gives an equal model, and export-json -> import succeeds,
 * for magnitudes across the accepted range (random ones included). */
static void test_length_range_round_trip(void **state)
{
    (void)state;
    double ms[40] = {1e-300, 1e-9, 1, 30, 1e3, 1e5, 999999.99999999988, 1e6};
    mg_rng rng = {18};
    for (int i = 8; i < 40; i++)
        ms[i] = pow(10, mg_rng_uniform(&rng, -6, 6)) * (mg_rng_uniform(&rng, 0, 1) < 0.5 ? 1 : 0.999);
    for (int i = 0; i < 40; i++) {
        double m = fmax(ms[i], 11.0); /* the stock must enclose [0, 10] */
        char text[1024];
        big_text(text, sizeof text, m);
        mg_joint *j = parse_ok(text);
        mg_buf b = {0};
        mg_error e;
        mg_error_clear(&e);
        assert_ok(mg_mxg_write(j, &b, &e), &e);
        mg_joint *k = parse_ok(b.data);
        char why[256] = "";
        if (!mg_joint_equal(j, k, 0, why, sizeof why))
            fail_msg("m = %.17g: written model differs: %s", m, why);
        mg_buf jb = {0};
        assert_ok(mg_json_export(j, NULL, &jb, &e), &e);
        mg_joint *q = NULL;
        assert_ok(mg_json_import(jb.data, jb.len, "t.json", NULL, &q, NULL, &e), &e);
        mg_buf qb = {0};
        assert_ok(mg_mxg_write(q, &qb, &e), &e); /* what was imported writes and reads */
        mg_joint_free(parse_ok(qb.data));
        mg_buf_free(&qb);
        mg_joint_free(q);
        mg_buf_free(&jb);
        mg_joint_free(k);
        mg_buf_free(&b);
        mg_joint_free(j);
    }
}

/* D1: past the limit, the reader refuses with a located message, and so do the writers
 * for a model built in code. */
static void test_length_limit_refused(void **state)
{
    (void)state;
    const double over[] = {1000000.0000001, 1e12, 1e15, 2.5e53, 1e308};
    for (size_t i = 0; i < sizeof over / sizeof over[0]; i++) {
        char text[1024];
        big_text(text, sizeof text, over[i]);
        mg_joint *j = NULL;
        mg_error e;
        mg_error_clear(&e);
        mg_status st = mg_mxg_parse(text, strlen(text), "t.mxg", NULL, 0, &j, &e);
        assert_fails_with(st, MG_ERR_INPUT, &e, "exceed");
        assert_true(e.line > 0 && e.col > 0);
    }
    const char *files[] = {"roundtrip-big-rect.mxg", "fuzz_mxg-crash-roundtrip.mxg"};
    for (size_t i = 0; i < 2; i++) {
        char path[1024];
        snprintf(path, sizeof path, "%s%s", REL, files[i]);
        mg_joint *j = NULL;
        mg_error e;
        mg_error_clear(&e);
        assert_fails_with(mg_mxg_load(path, NULL, 0, &j, &e), MG_ERR_INPUT, &e, "exceed the limit");
        assert_true(e.line > 0);
    }
    char text[1024];
    big_text(text, sizeof text, 1e6);
    mg_joint *j = parse_ok(text);
    j->parts[0].cuts[0].profile->loop.v[0].x = -2e6; /* what a command could grow */
    mg_buf b = {0};
    mg_error e;
    mg_error_clear(&e);
    assert_fails_with(mg_mxg_write(j, &b, &e), MG_ERR_INPUT, &e, "exceeds the limit");
    mg_buf_free(&b);
    mg_error_clear(&e);
    assert_fails_with(mg_json_export(j, NULL, &b, &e), MG_ERR_INPUT, &e, "exceeds the limit");
    mg_buf_free(&b);
    mg_joint_free(j);
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static mg_csg *square(double deg)
{
    double c = cos(deg * MG_PI / 180), s = sin(deg * MG_PI / 180);
    mg_vertex v[4];
    const double p[4][2] = {{-5, -5}, {5, -5}, {5, 5}, {-5, 5}};
    for (int i = 0; i < 4; i++)
        v[i] = (mg_vertex){c * p[i][0] - s * p[i][1], s * p[i][0] + c * p[i][1], 0};
    return mg_csg_new_loop(v, 4);
}

/* D2: the repro files are refused by the reader at once; a xor chain built in code (not
 * normalised) is refused by the evaluator's budget within a bounded time. */
static void test_xor_chain_refused(void **state)
{
    (void)state;
    const char *files[] = {"xor-chain.mxg", "xor-chain-16.mxg"};
    for (size_t i = 0; i < 2; i++) {
        char path[1024];
        snprintf(path, sizeof path, "%s%s", REL, files[i]);
        mg_joint *j = NULL;
        mg_error e;
        mg_error_clear(&e);
        double t0 = now_s();
        assert_fails_with(mg_mxg_load(path, NULL, 0, &j, &e), MG_ERR_INPUT, &e, "profile too complex");
        assert_true(now_s() - t0 < 2.0);
    }
    mg_csg *c = square(0);
    for (int k = 1; k <= 30; k++) {
        mg_csg *x = mg_csg_new(MG_CSG_XOR);
        assert_int_equal(mg_csg_add_kid(x, c, NULL), MG_OK);
        assert_int_equal(mg_csg_add_kid(x, square(7.0 * k - 6), NULL), MG_OK);
        c = x;
    }
    mg_shape s = {0};
    mg_error e;
    mg_error_clear(&e);
    double t0 = now_s();
    mg_status st = mg_csg_eval(c, &s, &e);
    double dt = now_s() - t0;
    if (st == MG_OK) /* the exact result is small: then it must be right */
        assert_true(mg_shape_area(&s) > 0 && mg_shape_area(&s) <= 30 * 100.0);
    else
        assert_fails_with(st, MG_ERR_INPUT, &e, "profile too complex");
    /* about 1 s in a plain build; loose for sanitizer builds on a loaded machine */
    if (dt > 120.0)
        fail_msg("xor chain took %.1f s to refuse", dt);
    mg_shape_free(&s);
    mg_csg_free(c);
}

/* Names in dir other than keep (NULL-terminated list), or NULL. */
static char *stray_file(const char *dir, const char *const *keep)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    struct dirent *de;
    char *found = NULL;
    while (!found && (de = readdir(d))) {
        if (!strcmp(de->d_name, ".") || !strcmp(de->d_name, ".."))
            continue;
        bool kept = false;
        for (size_t i = 0; keep[i]; i++)
            kept |= !strcmp(de->d_name, keep[i]);
        if (!kept)
            found = mg_strdup(de->d_name);
    }
    closedir(d);
    return found;
}

static void make_tmpdir(char *dir, size_t cap)
{
    snprintf(dir, cap, "%s/reliability.XXXXXX", MG_BINARY_DIR);
    assert_non_null(mkdtemp(dir));
}

static void remove_tree(const char *dir)
{
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    assert_int_equal(system(cmd), 0);
}

static void slurp(const char *path, char **data, size_t *len)
{
    mg_error e;
    mg_error_clear(&e);
    assert_ok(mg_read_file(path, data, len, &e), &e);
}

/* D4: a symlink at the target is replaced, never written through; a directory at the target
 * fails cleanly; nothing is left beside the target. */
static void test_atomic_write_symlink(void **state)
{
    (void)state;
    char dir[1024], victim[1100], target[1100];
    make_tmpdir(dir, sizeof dir);
    snprintf(victim, sizeof victim, "%s/victim", dir);
    snprintf(target, sizeof target, "%s/out.json", dir);
    mg_error e;
    mg_error_clear(&e);
    assert_ok(mg_write_file_atomic(victim, "precious", 8, &e), &e);
    assert_int_equal(symlink("victim", target), 0);
    assert_ok(mg_write_file_atomic(target, "new", 3, &e), &e);
    char *d;
    size_t n;
    slurp(victim, &d, &n);
    assert_true(n == 8 && !memcmp(d, "precious", 8));
    free(d);
    struct stat sb;
    assert_int_equal(lstat(target, &sb), 0);
    assert_true(S_ISREG(sb.st_mode));
    slurp(target, &d, &n);
    assert_true(n == 3 && !memcmp(d, "new", 3));
    free(d);
    char sub[1100];
    snprintf(sub, sizeof sub, "%s/adir", dir);
    assert_int_equal(mkdir(sub, 0777), 0);
    assert_int_equal(mg_write_file_atomic(sub, "x", 1, &e), MG_ERR_IO);
    assert_true(strstr(e.file, "adir") != NULL && e.msg[0]);
    const char *keep[] = {"victim", "out.json", "adir", NULL};
    char *stray = stray_file(dir, keep);
    if (stray)
        fail_msg("left behind: %s", stray);
    snprintf(sub, sizeof sub, "%s/missing/out.json", dir);
    assert_int_equal(mg_write_file_atomic(sub, "x", 1, &e), MG_ERR_IO);
    remove_tree(dir);
}

/* D8: a write that fails part way (a full disk, simulated by RLIMIT_FSIZE) leaves the old
 * target intact and no temporary; a mesh set that fails half way says what it wrote. */
static void test_atomic_write_full_disk(void **state)
{
    (void)state;
    char dir[1024], target[1100];
    make_tmpdir(dir, sizeof dir);
    snprintf(target, sizeof target, "%s/out.bin", dir);
    mg_error e;
    mg_error_clear(&e);
    assert_ok(mg_write_file_atomic(target, "old", 3, &e), &e);
    struct rlimit old, small = {.rlim_cur = 4096, .rlim_max = RLIM_INFINITY};
    assert_int_equal(getrlimit(RLIMIT_FSIZE, &old), 0);
    small.rlim_max = old.rlim_max;
    void (*prev)(int) = signal(SIGXFSZ, SIG_IGN);
    assert_int_equal(setrlimit(RLIMIT_FSIZE, &small), 0);
    static char big[100000];
    memset(big, 'x', sizeof big);
    mg_status st = mg_write_file_atomic(target, big, sizeof big, &e);
    /* a joint whose second part's STL does not fit */
    const char *text = "part a { stock box(min = [0, 0, 0], max = [10, 10, 10]) }\n"
                       "part b { stock box(min = [20, 0, 0], max = [30, 10, 10])\n"
                       "  cut c { plane origin [25, 5, 10] normal [0, 0, 1] depth 5 profile circle(3) } }\n";
    mg_joint *j = parse_ok(text);
    mg_eval *s = NULL;
    mg_error me;
    mg_error_clear(&me);
    mg_status sst = mg_eval_new(j, 1, MG_CUTS_OPENED, 0, &s, &me);
    mg_mesh_file *files = NULL;
    size_t nf = 0;
    mg_mesh_opts o = {.resolution = 24};
    mg_status mst = sst == MG_OK ? mg_mesh_write_parts(s, &o, "stl", dir, "j", &files, &nf, &me) : sst;
    assert_int_equal(setrlimit(RLIMIT_FSIZE, &old), 0);
    signal(SIGXFSZ, prev);
    assert_int_equal(st, MG_ERR_IO);
    char *d;
    size_t n;
    slurp(target, &d, &n);
    assert_true(n == 3 && !memcmp(d, "old", 3));
    free(d);
    assert_int_equal(mst, MG_ERR_IO);
    assert_non_null(strstr(me.msg, "already written:"));
    assert_non_null(strstr(me.msg, "a.stl"));
    const char *keep[] = {"out.bin", "a.stl", NULL};
    char *stray = stray_file(dir, keep);
    if (stray)
        fail_msg("left behind: %s", stray);
    mg_mesh_files_free(files, nf);
    mg_eval_free(s);
    mg_joint_free(j);
    remove_tree(dir);
}

/* D9: JSON syntax errors name line and column (1-based), also where jansson gives none. */
static void test_json_error_columns(void **state)
{
    (void)state;
    const struct { const char *text; size_t len; int line, col; } cases[] = {
        {"", 0, 1, 1}, {"\xff\xfe{}", 4, 1, 1}, {"{\n  \"a\": 1,\n  x\n}", 16, 3, 3}, {"[1, 2", 5, 1, 5}};
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        mg_joint *j = NULL;
        mg_error e;
        mg_error_clear(&e);
        assert_int_equal(mg_json_import(cases[i].text, cases[i].len, "t.json", NULL, &j, NULL, &e), MG_ERR_INPUT);
        if (e.line != cases[i].line || e.col < 1 || (cases[i].col && e.col != cases[i].col))
            fail_msg("case %zu: %d:%d, expected %d:%d (%s)", i, e.line, e.col, cases[i].line, cases[i].col, e.msg);
    }
}

/* D10: the 3MF package is the same bytes whenever and wherever it is written, and reads back. */
static void test_3mf_deterministic(void **state)
{
    (void)state;
    char dir[1024], p1[1100], p2[1100];
    make_tmpdir(dir, sizeof dir);
    snprintf(p1, sizeof p1, "%s/a.3mf", dir);
    snprintf(p2, sizeof p2, "%s/b.3mf", dir);
    mg_joint *j = parse_ok("part a { stock box(min = [0, 0, 0], max = [10, 10, 10]) }\n");
    mg_eval *s = NULL;
    mg_error e;
    mg_error_clear(&e);
    assert_ok(mg_eval_new(j, 0, MG_CUTS_OPENED, 0, &s, &e), &e);
    mg_mesh m;
    mg_mesh_init(&m);
    mg_mesh_opts o = {.resolution = 8};
    assert_ok(mg_eval_part_mesh(&s->parts[0], &o, &m, NULL, &e), &e);
    const mg_mesh *mp[1] = {&m};
    const char *names[1] = {"a & <b>"};
    assert_ok(mg_mesh_write_3mf(mp, names, 1, p1, &e), &e);
    setenv("TZ", "Asia/Tokyo", 1);
    tzset();
    sleep(2); /* zip times have a 2 s resolution */
    assert_ok(mg_mesh_write_3mf(mp, names, 1, p2, &e), &e);
    unsetenv("TZ");
    tzset();
    char *a, *b;
    size_t na, nb;
    slurp(p1, &a, &na);
    slurp(p2, &b, &nb);
    assert_true(na == nb && !memcmp(a, b, na));
    free(a);
    free(b);
    int ze = 0;
    zip_t *z = zip_open(p1, ZIP_RDONLY, &ze);
    assert_non_null(z);
    zip_stat_t zs;
    assert_int_equal(zip_stat(z, "3D/3dmodel.model", 0, &zs), 0);
    char *model = calloc(zs.size + 1, 1);
    zip_file_t *zf = zip_fopen(z, "3D/3dmodel.model", 0);
    assert_non_null(zf);
    assert_int_equal(zip_fread(zf, model, zs.size), (zip_int64_t)zs.size);
    zip_fclose(zf);
    assert_non_null(strstr(model, "name=\"a &amp; &lt;b&gt;\""));
    assert_non_null(strstr(model, "<triangle "));
    free(model);
    zip_close(z);
    mg_mesh_free(&m);
    mg_eval_free(s);
    mg_joint_free(j);
    remove_tree(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_length_range_round_trip),
        cmocka_unit_test(test_length_limit_refused),
        cmocka_unit_test(test_xor_chain_refused),
        cmocka_unit_test(test_atomic_write_symlink),
        cmocka_unit_test(test_atomic_write_full_disk),
        cmocka_unit_test(test_json_error_columns),
        cmocka_unit_test(test_3mf_deterministic),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
