/* The viewer page (mg_view_html): a self-contained file whose embedded data decodes to
 * the right geometry (mesh volumes, overlap volume, section areas against analytic
 * values), deterministic bytes, errors for bad input, and the CLI's exit codes. The
 * page itself is tested in a browser by tests/test_view_browser.sh. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include "testutil.h"

#include "migumi/view.h"

#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* tests/examples/square_peg.mxg: a 30 mm cube block with a 12 x 12 x 15 pocket from the
 * top, and a peg (12 x 12 below z = 30, a 30 x 30 x 15 cap above) in it; state 1 lifts
 * the peg out. */
#define R 3.175
#define PEG_A 12.0
#define PEG_L 15.0

static const char *peg_path(void)
{
    static char path[1024];
    return mg_test_path(path, sizeof path, MG_SOURCE_DIR, "tests/examples/square_peg.mxg");
}

static mg_joint *peg_joint(void)
{
    mg_joint *j = NULL;
    mg_error err;
    mg_error_clear(&err);
    if (mg_mxg_load(peg_path(), NULL, 0, &j, &err))
        fail_msg("%s", err.msg);
    return j;
}

typedef struct page {
    mg_buf html;
    json_t *data;
    mg_joint *j, *mo;
} page;

/* The JSON data block of a page. */
static json_t *page_data(const mg_buf *html)
{
    const char *open = "<script type=\"application/json\" id=\"mg-data\">";
    const char *a = strstr(html->data, open);
    assert_non_null(a);
    a += strlen(open);
    const char *b = strstr(a, "</script>");
    assert_non_null(b);
    json_error_t je;
    json_t *d = json_loadb(a, (size_t)(b - a), 0, &je);
    if (!d)
        fail_msg("data block: %s (line %d)", je.text, je.line);
    return d;
}

static void make_page(page *p, const mg_view_opts *o)
{
    memset(p, 0, sizeof *p);
    p->j = peg_joint();
    mg_error err;
    mg_error_clear(&err);
    if (mg_view_method_model(p->j, "mo", R, &p->mo, &err))
        fail_msg("%s", err.msg);
    mg_view_method m[2] = {{"design", NULL}, {"mo", p->mo}};
    mg_status st = mg_view_html(p->j, m, 2, o, &p->html, &err);
    if (st)
        fail_msg("mg_view_html: %s", err.msg);
    mg_buf_append(&p->html, "", 1); /* NUL for strstr */
    p->data = page_data(&p->html);
}

static void page_free(page *p)
{
    json_decref(p->data);
    mg_buf_free(&p->html);
    mg_joint_free(p->mo);
    mg_joint_free(p->j);
}

/* ---- decoding, written independently of the page's JavaScript ---- */
static int b64v(char c)
{
    if (c >= 'A' && c <= 'Z')
        return c - 'A';
    if (c >= 'a' && c <= 'z')
        return c - 'a' + 26;
    if (c >= '0' && c <= '9')
        return c - '0' + 52;
    return c == '+' ? 62 : (c == '/' ? 63 : -1);
}

static unsigned char *unbase64(const char *s, size_t *n)
{
    size_t len = strlen(s);
    assert_int_equal(len % 4, 0);
    unsigned char *out = malloc(len / 4 * 3 + 1);
    assert_non_null(out);
    size_t k = 0;
    for (size_t i = 0; i < len; i += 4) {
        int v[4];
        for (int c = 0; c < 4; c++)
            v[c] = s[i + c] == '=' ? 0 : b64v(s[i + c]);
        for (int c = 0; c < 4; c++)
            assert_true(v[c] >= 0);
        unsigned w = (unsigned)(v[0] << 18 | v[1] << 12 | v[2] << 6 | v[3]);
        out[k++] = (unsigned char)(w >> 16);
        if (s[i + 2] != '=')
            out[k++] = (unsigned char)(w >> 8);
        if (s[i + 3] != '=')
            out[k++] = (unsigned char)w;
    }
    *n = k;
    return out;
}

static double box_c(const json_t *d, const char *which, int c)
{
    return json_number_value(json_array_get(json_object_get(json_object_get(d, "box"), which), (size_t)c));
}

/* uint16 xyz -> doubles in the data box. */
static double *decode_points(const json_t *d, const char *b64, size_t *np)
{
    size_t n;
    unsigned char *raw = unbase64(b64, &n);
    assert_int_equal(n % 6, 0);
    *np = n / 6;
    double *p = malloc((n / 2 + 1) * sizeof *p);
    assert_non_null(p);
    for (size_t i = 0; i < n / 2; i++) {
        int c = (int)(i % 3);
        double q = raw[2 * i] | raw[2 * i + 1] << 8;
        p[i] = box_c(d, "lo", c) + q / 65535.0 * (box_c(d, "hi", c) - box_c(d, "lo", c));
    }
    free(raw);
    return p;
}

static double mesh_volume(const json_t *d, const json_t *mesh)
{
    size_t nv, ni;
    double *v = decode_points(d, json_string_value(json_object_get(mesh, "v")), &nv);
    unsigned char *t = unbase64(json_string_value(json_object_get(mesh, "t")), &ni);
    size_t w = (size_t)json_integer_value(json_object_get(mesh, "iw"));
    assert_int_equal(nv, (size_t)json_integer_value(json_object_get(mesh, "nv")));
    assert_int_equal(ni, 3 * w * (size_t)json_integer_value(json_object_get(mesh, "nt")));
    double vol = 0;
    for (size_t i = 0; i + 3 * w <= ni; i += 3 * w) {
        const double *q[3];
        for (int k = 0; k < 3; k++) {
            size_t idx = 0;
            for (size_t b = 0; b < w; b++)
                idx |= (size_t)t[i + (size_t)k * w + b] << (8 * b);
            assert_true(idx < nv);
            q[k] = &v[3 * idx];
        }
        vol += (q[0][0] * (q[1][1] * q[2][2] - q[1][2] * q[2][1]) - q[0][1] * (q[1][0] * q[2][2] - q[1][2] * q[2][0]) +
                q[0][2] * (q[1][0] * q[2][1] - q[1][1] * q[2][0])) / 6.0;
    }
    free(v);
    free(t);
    return vol;
}

/* Even-odd area of a polyset's loops projected along axis. */
static double poly_area(const json_t *d, const json_t *poly, int axis)
{
    size_t np;
    double *p = decode_points(d, json_string_value(json_object_get(poly, "p")), &np);
    int u = (axis + 1) % 3, v = (axis + 2) % 3;
    double area = 0;
    size_t o = 0, idx;
    json_t *len;
    json_array_foreach(json_object_get(poly, "n"), idx, len) {
        size_t n = (size_t)json_integer_value(len);
        double a = 0;
        for (size_t k = 0; k < n; k++) {
            const double *p0 = &p[3 * (o + k)], *p1 = &p[3 * (o + (k + 1) % n)];
            a += p0[u] * p1[v] - p1[u] * p0[v];
        }
        area += a / 2;
        o += n;
    }
    assert_int_equal(o, np);
    free(p);
    return area;
}

static const json_t *method(const page *p, size_t k)
{
    return json_array_get(json_object_get(p->data, "methods"), k);
}

static double metric(const json_t *m, const char *name)
{
    return json_number_value(json_object_get(json_object_get(m, "metrics"), name));
}

/* ---- tests ---- */

static void test_page_is_self_contained(void **state)
{
    (void)state;
    page p;
    make_page(&p, NULL);
    const char *h = p.html.data;
    assert_non_null(strstr(h, "Content-Security-Policy"));
    assert_non_null(strstr(h, "default-src 'none'"));
    assert_null(strstr(h, "http://"));
    assert_null(strstr(h, "https://"));
    assert_null(strstr(h, "@MG_")); /* every template marker filled */
    /* exactly the two script blocks close: no data or code text ends one early */
    size_t n = 0;
    for (const char *q = strstr(h, "</script"); q; q = strstr(q + 1, "</script"))
        n++;
    assert_int_equal(n, 2);
    assert_string_equal(json_string_value(json_object_get(p.data, "format")), "migumi-view 1");
    assert_string_equal(json_string_value(json_object_get(p.data, "title")), "Square peg");
    assert_int_equal(json_array_size(json_object_get(p.data, "parts")), 2);
    assert_int_equal(json_array_size(json_object_get(p.data, "methods")), 2);
    assert_int_equal(json_array_size(json_object_get(p.data, "states")), 2);
    assert_true(p.html.len < 2u << 20);
    page_free(&p);
}

/* Decoded meshes enclose the analytic part volumes. */
static void test_meshes_decode_to_the_parts(void **state)
{
    (void)state;
    page p;
    make_page(&p, NULL);
    const json_t *meshes = json_object_get(method(&p, 0), "meshes");
    double block = 30.0 * 30 * 30 - PEG_A * PEG_A * PEG_L, peg = 30.0 * 30 * 15 + PEG_A * PEG_A * PEG_L;
    assert_near(mesh_volume(p.data, json_array_get(meshes, 0)), block, 20.0);
    assert_near(mesh_volume(p.data, json_array_get(meshes, 1)), peg, 20.0);
    /* MO keeps (4 - pi) r^2 per unit depth in the pocket's corners; the peg's shoulder
     * cut only has reflex corners in the stock, so the peg stays */
    double corner = (4.0 - MG_PI) * R * R * PEG_L;
    const json_t *mo = json_object_get(method(&p, 1), "meshes");
    assert_near(mesh_volume(p.data, json_array_get(mo, 0)), block + corner, 20.0);
    assert_near(mesh_volume(p.data, json_array_get(mo, 1)), peg, 20.0);
    page_free(&p);
}

/* Overlap slabs: the corners MO leaves, against the analytic volume and the analysis
 * module's exact metric; no gap; nothing for the design. */
static void test_regions_match_metrics(void **state)
{
    (void)state;
    page p;
    make_page(&p, NULL);
    double want = (4.0 - MG_PI) * R * R * PEG_L;
    for (size_t k = 0; k < 2; k++) {
        const json_t *reg = json_object_get(method(&p, k), "regions");
        int axis = (int)json_integer_value(json_object_get(reg, "axis"));
        assert_int_equal(axis, 2);
        const json_t *z = json_object_get(reg, "z");
        double ov = 0, gap = 0;
        for (size_t s = 0; s + 1 < json_array_size(z); s++) {
            double h = json_number_value(json_array_get(z, s + 1)) - json_number_value(json_array_get(z, s));
            ov += h * poly_area(p.data, json_array_get(json_object_get(json_object_get(reg, "overlap"), "walls"), s), axis);
            gap += h * poly_area(p.data, json_array_get(json_object_get(json_object_get(reg, "gap"), "walls"), s), axis);
        }
        assert_near(gap, 0, 1e-9);
        assert_near(ov, k ? want : 0.0, k ? 0.02 * want : 1e-9);
        assert_near(metric(method(&p, k), "overlap"), k ? want : 0.0, k ? 0.01 * want : 1e-6);
    }
    assert_true(json_is_true(json_object_get(json_object_get(method(&p, 1), "metrics"), "millable")));
    assert_true(json_is_false(json_object_get(json_object_get(method(&p, 0), "metrics"), "millable")));
    page_free(&p);
}

/* A section through the pocket: the base's ring and the peg's square. */
static void test_sections_are_exact(void **state)
{
    (void)state;
    mg_view_opts o = mg_view_opts_default();
    o.sections = 8; /* along z at (k + 0.5) / 8 of the stocks' [0, 45]: none on a face */
    page p;
    make_page(&p, &o);
    const json_t *sec = json_array_get(json_object_get(method(&p, 0), "sections"), 2);
    const json_t *zs = json_object_get(sec, "z");
    assert_int_equal(json_array_size(zs), 8);
    size_t hits = 0;
    for (size_t k = 0; k < 8; k++) {
        double z = json_number_value(json_array_get(zs, k));
        const json_t *parts = json_array_get(json_object_get(sec, "parts"), k);
        double block = poly_area(p.data, json_array_get(parts, 0), 2), peg = poly_area(p.data, json_array_get(parts, 1), 2);
        double want_block = z < 0 || z > 30 ? 0 : (z > 15 ? 900 - PEG_A * PEG_A : 900);
        double want_peg = z < 15 || z > 45 ? 0 : (z < 30 ? PEG_A * PEG_A : 900);
        assert_near(block, want_block, 0.5);
        assert_near(peg, want_peg, 0.5);
        hits += want_block > 0 && want_peg > 0;
    }
    assert_true(hits > 0);
    page_free(&p);
}

static void test_deterministic(void **state)
{
    (void)state;
    page a, b;
    make_page(&a, NULL);
    make_page(&b, NULL);
    assert_int_equal(a.html.len, b.html.len);
    assert_memory_equal(a.html.data, b.html.data, a.html.len);
    page_free(&a);
    page_free(&b);
}

static void test_bad_input(void **state)
{
    (void)state;
    mg_joint *j = peg_joint();
    mg_error err;
    mg_buf b = {0};
    mg_view_method m = {"design", NULL};
    mg_error_clear(&err);
    assert_int_equal(mg_view_html(j, &m, 0, NULL, &b, &err), MG_ERR_INPUT);
    assert_non_null(strstr(err.msg, "methods"));
    mg_view_opts o = mg_view_opts_default();
    o.radius = -1;
    mg_error_clear(&err);
    assert_int_equal(mg_view_html(j, &m, 1, &o, &b, &err), MG_ERR_INPUT);
    mg_joint *model = NULL;
    mg_error_clear(&err);
    assert_int_equal(mg_view_method_model(j, "nonsense", R, &model, &err), MG_ERR_INPUT);
    assert_null(model);
    assert_non_null(strstr(err.msg, "nonsense"));
    mg_buf_free(&b);
    mg_joint_free(j);
}

static void test_assets_compiled_in(void **state)
{
    (void)state;
    const char *js = mg_view_asset("viewer.js"), *html = mg_view_asset("viewer.html");
    assert_non_null(js);
    assert_non_null(html);
    assert_non_null(mg_view_asset("viewer.css"));
    assert_null(mg_view_asset("other.js"));
    assert_null(strstr(js, "</script"));
    assert_non_null(strstr(html, "@MG_DATA@"));
    assert_non_null(strstr(js, "webgl2"));
}

static void test_cli(void **state)
{
    (void)state;
    char html[512], cmd[2048];
    const char *mxg = peg_path();
    mg_test_path(html, sizeof html, MG_BINARY_DIR, "test_view_peg.html");
    remove(html);
    char *out = NULL;
    snprintf(cmd, sizeof cmd, "%s view %s -r 3.175 --methods design,mo --state 1 -o %s", MG_CLI_PATH, mxg, html);
    assert_int_equal(mg_test_run(cmd, &out), 0);
    free(out);
    char *text = NULL;
    size_t len = 0;
    assert_int_equal(mg_read_file(html, &text, &len, NULL), MG_OK);
    assert_non_null(strstr(text, "\"state\":1,"));
    free(text);
    static const struct {
        const char *args;
        int rc;
        const char *says;
    } bad[] = {
        {"--methods design,frobnicate", 2, "unknown method"},
        {"--state 7", 3, "no assembly state"},
        {"-r -1", 2, "radius"},
        {"--resolution 2", 2, "--resolution"},
        {"--methods ''", 2, "--methods"},
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        snprintf(cmd, sizeof cmd, "%s view %s %s -o %s.bad", MG_CLI_PATH, mxg, bad[k].args, html);
        out = NULL;
        int rc = mg_test_run(cmd, &out);
        if (rc != bad[k].rc || !strstr(out, bad[k].says))
            fail_msg("'%s': exit %d (want %d), output: %s", bad[k].args, rc, bad[k].rc, out);
        free(out);
    }
    snprintf(cmd, sizeof cmd, "%s view %s", MG_CLI_PATH, mxg);
    out = NULL;
    assert_int_equal(mg_test_run(cmd, &out), 2); /* no -o */
    assert_non_null(strstr(out, "OUT.html"));
    free(out);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_page_is_self_contained), cmocka_unit_test(test_meshes_decode_to_the_parts),
        cmocka_unit_test(test_regions_match_metrics),  cmocka_unit_test(test_sections_are_exact),
        cmocka_unit_test(test_deterministic),          cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_assets_compiled_in),     cmocka_unit_test(test_cli),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
