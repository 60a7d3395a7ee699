/* Renders and slice drawings of the bundled joint: files produced, sizes, content. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include "testutil.h"

#include "migumi/render.h"

#include <math.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char PEG[] =
    "part base {\n"
    "  stock box(min = [0, 0, 0], max = [40, 40, 20])\n"
    "  cut pocket {\n"
    "    plane origin [20, 20, 20] normal [0, 0, 1]\n"
    "    depth 10\n"
    "    profile rect([16, 16])\n"
    "  }\n"
    "}\n"
    "part peg {\n"
    "  stock box(min = [12, 12, 10], max = [28, 28, 40])\n"
    "}\n"
    "assembly { state 1 { move peg by [0, 0, 30] } }\n";

static mg_joint *load_bundled(void)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/joints/koshikake-ari-tsugi.mxg", MG_SOURCE_DIR);
    mg_joint *j = NULL;
    mg_error err;
    if (mg_mxg_load(path, NULL, 0, &j, &err) == MG_OK)
        return j;
    print_message("bundled joint unavailable (%s); using the peg joint\n", err.msg);
    assert_int_equal(mg_mxg_parse(PEG, sizeof PEG - 1, "peg", NULL, 0, &j, &err), MG_OK);
    return j;
}

static void outdir(char *buf, size_t cap)
{
    snprintf(buf, cap, "%s/test_render_out", MG_BINARY_DIR);
    mkdir(buf, 0777);
}

/* pixels clearly of palette colour 0 (blue) and 1 (orange) */
static void count_colours(const mg_image *im, size_t *blue, size_t *orange, size_t *dark)
{
    *blue = *orange = *dark = 0;
    for (size_t i = 0; i < (size_t)im->w * (size_t)im->h; i++) {
        int r = im->rgb[3 * i], g = im->rgb[3 * i + 1], b = im->rgb[3 * i + 2];
        if (b > r + 40 && b > g + 10)
            (*blue)++;
        else if (r > b + 50 && r > g + 15)
            (*orange)++;
        else if (r < 60 && g < 60 && b < 60)
            (*dark)++;
    }
}

static void read_png_size(const char *path, int *w, int *h)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png_create_info_struct(png);
    if (setjmp(png_jmpbuf(png))) {
        fclose(f);
        fail_msg("libpng could not read %s", path);
    }
    png_init_io(png, f);
    png_read_info(png, info);
    *w = (int)png_get_image_width(png, info);
    *h = (int)png_get_image_height(png, info);
    png_destroy_read_struct(&png, &info, NULL);
    fclose(f);
}

static void test_renders(void **state)
{
    (void)state;
    mg_joint *j = load_bundled();
    char dir[1024], path[1200];
    outdir(dir, sizeof dir);
    const struct { const char *name; double r; bool exploded; mg_view view; } cases[] = {
        {"iso-design.png", 0, false, MG_VIEW_ISO},
        {"iso-r3.175.png", 3.175, false, MG_VIEW_ISO},
        {"exploded.png", 3.175, true, MG_VIEW_ISO},
        {"top.png", 3.175, false, MG_VIEW_TOP},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        mg_eval *s = NULL;
        assert_int_equal(mg_eval_new(j, cases[k].r, cases[k].r == 0 ? MG_CUTS_DESIGN : MG_CUTS_OPENED, 0, &s, NULL), MG_OK);
        mg_render_opts ro = {.view = cases[k].view, .width = 400, .height = 300, .exploded = cases[k].exploded};
        ro.mesh.resolution = 64;
        mg_image im;
        assert_int_equal(mg_render_eval(s, &ro, &im, NULL), MG_OK);
        assert_int_equal(im.w, 400);
        assert_int_equal(im.h, 300);
        size_t blue, orange, dark;
        count_colours(&im, &blue, &orange, &dark);
        /* both parts visible, outlines drawn */
        assert_true(blue > 2000);
        assert_true(orange > 2000);
        assert_true(dark > 100);
        snprintf(path, sizeof path, "%s/%s", dir, cases[k].name);
        assert_int_equal(mg_image_write_png(&im, path, NULL), MG_OK);
        struct stat sb;
        assert_int_equal(stat(path, &sb), 0);
        assert_true(sb.st_size > 1500);
        int w, h;
        read_png_size(path, &w, &h);
        assert_int_equal(w, 400);
        assert_int_equal(h, 300);
        mg_image_free(&im);
        mg_eval_free(s);
    }
    /* deterministic: the same picture twice */
    mg_eval *s = NULL;
    assert_int_equal(mg_eval_new(j, 3.175, MG_CUTS_OPENED, 0, &s, NULL), MG_OK);
    mg_render_opts ro = {.width = 200, .height = 150};
    ro.mesh.resolution = 40;
    mg_image a, b;
    assert_int_equal(mg_render_eval(s, &ro, &a, NULL), MG_OK);
    assert_int_equal(mg_render_eval(s, &ro, &b, NULL), MG_OK);
    assert_memory_equal(a.rgb, b.rgb, 200 * 150 * 3);
    mg_image_free(&a);
    mg_image_free(&b);
    mg_eval_free(s);
    mg_joint_free(j);
}

static void test_slices(void **state)
{
    (void)state;
    mg_joint *j = load_bundled();
    char dir[1024], path[1200];
    outdir(dir, sizeof dir);
    mg_eval *now = NULL, *design = NULL;
    assert_int_equal(mg_eval_new(j, 3.175, MG_CUTS_OPENED, 0, &now, NULL), MG_OK);
    assert_int_equal(mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &design, NULL), MG_OK);
    size_t nsvg = 0;
    for (size_t p = 0; p < now->nparts; p++)
        for (size_t c = 0; c < now->parts[p].ncuts; c++) {
            const mg_prism *sc = &now->parts[p].cuts[c];
            mg_slice_opts so = {.cut_part = (long)p, .cut = (long)c, .samples = 160, .title = "test", .focus = c % 2 == 0};
            so.plane = sc->frame;
            double z = 0.5 * sc->zlo;
            so.plane.origin = (mg_vec3){sc->frame.origin.x + z * sc->frame.n.x, sc->frame.origin.y + z * sc->frame.n.y,
                                        sc->frame.origin.z + z * sc->frame.n.z};
            mg_buf b = {0};
            mg_slice_stats st;
            assert_int_equal(mg_slice_svg_stats(now, design, &so, &b, &st, NULL), MG_OK);
            assert_true(b.len > 2000);
            assert_non_null(strstr(b.data, "<svg"));
            assert_non_null(strstr(b.data, "</svg>"));
            assert_non_null(strstr(b.data, "class=\"part\""));
            assert_non_null(strstr(b.data, "class=\"design\""));
            assert_non_null(strstr(b.data, "class=\"opened\""));
            assert_non_null(strstr(b.data, "class=\"millpath\""));
            assert_non_null(strstr(b.data, "hatch-overlap"));
            assert_non_null(strstr(b.data, "hatch-gap"));
            assert_non_null(strstr(b.data, "class=\"scalebar\""));
            assert_non_null(strstr(b.data, " mm</text>"));
            /* at r > 0 naive milling leaves material in rounded pocket corners: overlap, no gap */
            assert_true(st.gap_area < 1e-6);
            snprintf(path, sizeof path, "%s/slice-%zu-%zu.svg", dir, p, c);
            assert_int_equal(mg_write_file_atomic(path, b.data, b.len, NULL), MG_OK);
            nsvg++;
            mg_buf_free(&b);
        }
    assert_true(nsvg >= 1);
    /* an oblique plane through the joint centre: sampled sections of both parts */
    mg_slice_opts so = {.cut_part = -1, .cut = -1, .samples = 160};
    mg_vec3 lo, hi;
    mg_eval_part_bbox(&now->parts[0], &lo, &hi);
    mg_vec3 c0 = mg_eval_part_center(&now->parts[0]);
    mg_vec3 c1 = mg_eval_part_center(&now->parts[now->nparts - 1]);
    mg_vec3 mid = {(c0.x + c1.x) / 2, (c0.y + c1.y) / 2, (c0.z + c1.z) / 2};
    assert_int_equal(mg_frame_from_normal(mid, (mg_vec3){1, 0, 0.2}, &so.plane, NULL), MG_OK);
    mg_buf b = {0};
    mg_slice_stats st;
    assert_int_equal(mg_slice_svg_stats(now, design, &so, &b, &st, NULL), MG_OK);
    size_t nparts_drawn = 0;
    for (const char *q = b.data; (q = strstr(q, "class=\"part\"")); q++)
        nparts_drawn++;
    assert_int_equal(nparts_drawn, now->nparts);
    double total = 0;
    for (size_t p = 0; p < now->nparts && p < 16; p++)
        total += st.part_area[p];
    assert_true(total > 100);
    snprintf(path, sizeof path, "%s/slice-oblique.svg", dir);
    assert_int_equal(mg_write_file_atomic(path, b.data, b.len, NULL), MG_OK);
    mg_buf_free(&b);
    /* design against itself: no overlap, no gap */
    mg_eval_free(now);
    now = NULL;
    assert_int_equal(mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &now, NULL), MG_OK);
    so.plane.origin = mid;
    assert_int_equal(mg_slice_svg_stats(now, design, &so, &b, &st, NULL), MG_OK);
    assert_true(st.overlap_area < 1e-6);
    assert_true(st.gap_area < 1e-6);
    mg_buf_free(&b);
    mg_eval_free(now);
    mg_eval_free(design);
    mg_joint_free(j);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_renders),
        cmocka_unit_test(test_slices),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
