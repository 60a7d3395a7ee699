#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "testutil.h"
#include "migumi/common.h"
#include "migumi/geom2.h"
#include "migumi/mxg.h"

#include <jansson.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

void mg_assert_near_impl(double a, double b, double tol, const char *as, const char *bs,
                         const char *file, int line)
{
    if (!(fabs(a - b) <= tol)) {
        print_error("%s = %.17g is not within %.3g of %s = %.17g (diff %.3g)\n", as, a, tol, bs, b,
                    fabs(a - b));
        _fail(file, line);
    }
}

void mg_assert_ok_impl(int status, const struct mg_error *err, const char *call, const char *file, int line)
{
    if (status == MG_OK)
        return;
    static const char *names[] = {"ok", "input error", "I/O error", "out of memory", "unsupported", "internal error"};
    char msg[2048] = "(no message)";
    if (err && err->msg[0])
        mg_error_format(err, msg, sizeof msg);
    print_error("%s failed: %s: %s\n", call, status >= 0 && status <= 5 ? names[status] : "unknown status", msg);
    _fail(file, line);
}

uint64_t mg_rng_next(mg_rng *r)
{
    uint64_t z = (r->s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

double mg_rng_uniform(mg_rng *r, double lo, double hi)
{
    double u = (double)(mg_rng_next(r) >> 11) * (1.0 / 9007199254740992.0);
    return lo + (hi - lo) * u;
}

const char *mg_test_path(char *buf, size_t cap, const char *dir, const char *name)
{
    snprintf(buf, cap, "%s/%s", dir, name);
    return buf;
}

int mg_test_run(const char *cmd, char **out)
{
    char full[8192];
    snprintf(full, sizeof full, "%s 2>&1", cmd);
    FILE *p = popen(full, "r");
    if (!p)
        return -1;
    size_t cap = 4096, n = 0;
    char *buf = malloc(cap);
    if (!buf) {
        pclose(p);
        return -1;
    }
    size_t r;
    while ((r = fread(buf + n, 1, cap - n - 1, p)) > 0) {
        n += r;
        if (n + 1 >= cap) {
            char *nb = realloc(buf, cap * 2);
            if (!nb)
                break;
            buf = nb;
            cap *= 2;
        }
    }
    buf[n] = '\0';
    int st = pclose(p);
    if (out)
        *out = buf;
    else
        free(buf);
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128;
}

mg_joint *mg_test_load_joint(const char *rel)
{
    char buf[1024];
    mg_joint *j = NULL;
    mg_error err;
    mg_error_clear(&err);
    assert_ok(mg_mxg_load(mg_test_path(buf, sizeof buf, MG_SOURCE_DIR, rel), NULL, 0, &j, &err), &err);
    return j;
}

void mg_test_load_geom_json(const char *name, mg_shape *S)
{
    char buf[1024];
    const char *path = mg_test_path(buf, sizeof buf, MG_SOURCE_DIR "/tests/data/geom", name);
    json_error_t je;
    json_t *root = json_load_file(path, 0, &je);
    if (!root)
        fprintf(stderr, "%s:%d:%d: %s\n", path, je.line, je.column, je.text);
    assert_non_null(root);
    json_t *loops = json_object_get(root, "loops"), *lj, *vj;
    size_t li, vi;
    json_array_foreach(loops, li, lj)
    {
        mg_loop l;
        assert_int_equal(mg_loop_init(&l, json_array_size(lj), NULL), MG_OK);
        json_array_foreach(lj, vi, vj)
        {
            l.v[vi].x = json_number_value(json_array_get(vj, 0));
            l.v[vi].y = json_number_value(json_array_get(vj, 1));
            l.v[vi].bulge = json_number_value(json_array_get(vj, 2));
        }
        assert_int_equal(mg_shape_add_loop(S, &l, NULL), MG_OK);
        mg_loop_free(&l);
    }
    json_decref(root);
}

void mg_test_add_loop_x(mg_shape *S, const mg_vertex *v, size_t n, const mg_test_xform *X)
{
    mg_loop l;
    assert_int_equal(mg_loop_init(&l, n, NULL), MG_OK);
    for (size_t i = 0; i < n; i++) {
        l.v[i].x = X->k * (X->c * v[i].x - X->s * v[i].y) + X->tx;
        l.v[i].y = X->k * (X->s * v[i].x + X->c * v[i].y) + X->ty;
        l.v[i].bulge = v[i].bulge;
    }
    assert_int_equal(mg_shape_add_loop(S, &l, NULL), MG_OK);
    mg_loop_free(&l);
}

void mg_test_assert_same_shape(const mg_shape *a, const mg_shape *b, const char *what)
{
    if (a->n != b->n)
        fail_msg("%s: %zu loops vs %zu", what, a->n, b->n);
    for (size_t l = 0; l < a->n; l++) {
        if (a->loops[l].n != b->loops[l].n)
            fail_msg("%s: loop %zu has %zu vertices vs %zu", what, l, a->loops[l].n, b->loops[l].n);
        if (memcmp(a->loops[l].v, b->loops[l].v, a->loops[l].n * sizeof *a->loops[l].v) != 0)
            fail_msg("%s: loop %zu differs in its vertices", what, l);
    }
}

void mg_test_assert_same_program(const mg_joint *a, const mg_joint *b, const char *what)
{
    mg_buf ba = {0}, bb = {0};
    mg_error err;
    mg_error_clear(&err);
    if (mg_mxg_write(a, &ba, &err) != MG_OK || mg_mxg_write(b, &bb, &err) != MG_OK)
        fail_msg("%s: writing the program failed: %s", what, err.msg);
    size_t n = ba.len < bb.len ? ba.len : bb.len, i = 0;
    while (i < n && ba.data[i] == bb.data[i])
        i++;
    bool same = ba.len == bb.len && i == n;
    mg_buf_free(&ba);
    mg_buf_free(&bb);
    if (!same)
        fail_msg("%s: the programs differ from byte %zu", what, i);
}
