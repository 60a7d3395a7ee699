/* migumi demo: the main job on the bundled joint, results written to a directory. */
#include "cli.h"

#include "migumi/analysis.h"
#include "migumi/cam.h"
#include "migumi/optimize.h"
#include "migumi/render.h"
#include "migumi/solid.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

const char *const help_demo =
    "usage: migumi demo [-o DIR] [--joint FILE] [--quick]\n"
    "\n"
    "Run the main job on the bundled joint (joints/koshikake-ari-tsugi.mxg; a small\n"
    "built-in peg-in-pocket joint if that file cannot be found) and write to DIR\n"
    "(default: out): meshes of the design (r = 0), of the naively milled joint at\n"
    "r = 3.175 mm and of the optimised joint (`migumi optimize`: millable and tightly\n"
    "coupled; an STL per part and one 3MF each), iso renders, exploded renders and SVG\n"
    "slices in the plane of every cut, the optimised program (.mxg), and the overlap and\n"
    "gap volumes of both, and the optimised joint's setups and G-code in DIR/cam\n"
    "(`migumi cam`). Prints the paths.\n"
    "--quick uses coarser meshes (tolerance 0.05 mm) and smaller pictures (for tests).\n";

static const char DEMO_JOINT[] =
    "# built-in demo joint: a square peg in a square pocket\n"
    "units mm\n"
    "tool radius 3.175\n"
    "joint \"Peg in pocket\" {\n"
    "  family other\n"
    "  description \"built-in fallback demo joint: a square peg in a square pocket\"\n"
    "}\n"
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
    "assembly {\n"
    "  state 1 { move peg by [0, 0, 30] }\n"
    "}\n";

static bool file_exists(const char *p) { return access(p, R_OK) == 0; }

static bool find_default_joint(char *buf, size_t cap)
{
    const char *rel = "joints/koshikake-ari-tsugi.mxg";
    if (file_exists(rel)) {
        snprintf(buf, cap, "%s", rel);
        return true;
    }
    char exe[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n <= 0)
        return false;
    exe[n] = '\0';
    for (int up = 0; up < 4; up++) {
        char *slash = strrchr(exe, '/');
        if (!slash)
            break;
        *slash = '\0';
        snprintf(buf, cap, "%s/%s", exe, rel);
        if (file_exists(buf))
            return true;
    }
    return false;
}

/* SVG slices of `solid` against `design` in the plane of every cut, half way down. */
static mg_status write_slices(const mg_joint *j, const mg_eval *solid, const mg_eval *design, const char *dir,
                              const char *prefix, const char *stem, double r, bool quick, mg_error *err)
{
    mg_status st = MG_OK;
    for (size_t p = 0; st == MG_OK && p < solid->nparts; p++) {
        const mg_eval_part *sp = &solid->parts[p];
        for (size_t c = 0; st == MG_OK && c < sp->ncuts; c++) {
            const mg_prism *sc = &sp->cuts[c];
            double z = 0.5 * sc->zlo;
            mg_slice_opts so = {.cut_part = (long)p, .cut = (long)c, .focus = true, .samples = quick ? 200 : 0};
            so.plane = sc->frame;
            so.plane.origin = (mg_vec3){sc->frame.origin.x + z * sc->frame.n.x,
                                        sc->frame.origin.y + z * sc->frame.n.y,
                                        sc->frame.origin.z + z * sc->frame.n.z};
            char title[512], path[PATH_MAX + 600];
            snprintf(title, sizeof title, "%s%s: plane of %s/%s at z = %g mm, r = %g mm",
                     j->meta.name ? j->meta.name : stem, prefix[0] ? " (optimised)" : "", sp->src->name,
                     sp->src->cuts[c].name, z, r);
            so.title = title;
            mg_buf svg = {0};
            mg_slice_stats ss;
            st = mg_slice_svg_stats(solid, design, &so, &svg, &ss, err);
            snprintf(path, sizeof path, "%s/slice-%s%s-%s.svg", dir, prefix, sp->src->name, sp->src->cuts[c].name);
            if (st == MG_OK)
                st = mg_write_file_atomic(path, svg.data, svg.len, err);
            if (st == MG_OK)
                printf("%s  overlap %.2f mm^2  gap %.2f mm^2\n", path, ss.overlap_area, ss.gap_area);
            mg_buf_free(&svg);
        }
    }
    return st;
}

static int report_fail(mg_error *err)
{
    return cli_report(err);
}

/* The optimised joint's setups, toolpaths and G-code in DIR/cam (`migumi cam`). */
static mg_status demo_cam(const mg_joint *opt, const char *dir, mg_error *err)
{
    char sub[PATH_MAX + 8];
    snprintf(sub, sizeof sub, "%s/cam", dir);
    mg_eval *e = NULL;
    mg_cam_job job = {0};
    mg_cam_opts o = mg_cam_opts_default();
    mg_status st = mg_eval_new(opt, NAN, MG_CUTS_AS_WRITTEN, 0, &e, err);
    if (st == MG_OK)
        st = mg_cam_build(e, &o, NULL, NULL, &job, err);
    if (st == MG_OK)
        st = mg_make_dirs(sub, err);
    if (st == MG_OK)
        st = mg_cam_write_dir(&job, sub, err);
    if (st == MG_OK)
        printf("%s/setups.md  %zu setups: G-code, setup sheet, DXF/SVG (migumi cam)\n", sub, job.nsetups);
    mg_cam_job_free(&job);
    mg_eval_free(e);
    return st;
}

int cmd_demo(int argc, char **argv)
{
    const char *dir = "out", *jfile = NULL;
    bool quick = false;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--quick")) {
            quick = true;
        } else if (!strcmp(argv[i], "-o") || !strcmp(argv[i], "--output")) {
            if (i + 1 >= argc)
                return cli_usage_error("demo", "-o needs a directory");
            dir = argv[++i];
        } else if (!strcmp(argv[i], "--joint")) {
            if (i + 1 >= argc)
                return cli_usage_error("demo", "--joint needs a file");
            jfile = argv[++i];
        } else {
            return cli_usage_error("demo", "unknown argument '%s'", argv[i]);
        }
    }
    char path[PATH_MAX + 64];
    mg_joint *j = NULL;
    mg_error err;
    mg_error_clear(&err);
    const char *stem = "koshikake-ari-tsugi";
    char jsrc[PATH_MAX + 64] = "";
    if (jfile || find_default_joint(path, sizeof path)) {
        const char *src = jfile ? jfile : path;
        snprintf(jsrc, sizeof jsrc, "%s", src);
        int rc = cli_load_joint(src, NULL, &j);
        if (rc != EXIT_OK_)
            return rc;
        printf("joint: %s\n", src);
        if (jfile) {
            const char *b = strrchr(jfile, '/');
            stem = b ? b + 1 : jfile;
        }
    } else {
        if (mg_mxg_parse(DEMO_JOINT, sizeof DEMO_JOINT - 1, "<built-in demo joint>", NULL, 0, &j, &err) != MG_OK)
            return report_fail(&err);
        printf("joint: built-in peg-in-pocket (joints/koshikake-ari-tsugi.mxg not found)\n");
        stem = "peg-in-pocket";
    }
    char stembuf[256];
    snprintf(stembuf, sizeof stembuf, "%s", stem);
    char *dot = strrchr(stembuf, '.');
    if (dot && dot != stembuf)
        *dot = '\0';
    int rc = EXIT_OK_;
    mg_status st = mg_make_dirs(dir, &err);
    const double r = MG_DEFAULT_TOOL_RADIUS;
    mg_eval *design = NULL, *milled = NULL, *optimised = NULL;
    mg_joint *opt = NULL, *mo_joint = NULL;
    if (st == MG_OK)
        st = mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &design, &err);
    if (st == MG_OK)
        st = mg_eval_new(j, r, MG_CUTS_OPENED, 0, &milled, &err);
    /* the main job: make it millable and tightly coupled */
    if (st == MG_OK)
        st = mg_joint_optimize(j, r, NULL, NULL, &opt, NULL, &err);
    if (st == MG_OK) {
        snprintf(path, sizeof path, "%s/%s-optimised.mxg", dir, stembuf);
        st = mg_mxg_save(opt, path, &err);
        if (st == MG_OK)
            printf("%s  (the optimised program)\n", path);
    }
    if (st == MG_OK)
        st = mg_eval_new(opt, r, MG_CUTS_OPENED, 0, &optimised, &err);
    mg_model_eval e_mo = {0}, e_opt = {0};
    mg_coupling_opts co = mg_coupling_opts_default(); co.voxels = 32; /* the voxel figures are not printed */
    mg_eval *an_design = NULL;
    if (st == MG_OK)
        st = mg_baseline(j, MG_METHOD_MO, r, &mo_joint, &err);
    if (st == MG_OK)
        st = mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &an_design, &err);
    if (st == MG_OK)
        st = mg_evaluate_model(mo_joint, an_design, r, &co, false, &e_mo, &err);
    if (st == MG_OK)
        st = mg_evaluate_model(opt, an_design, r, &co, false, &e_opt, &err);
    mg_eval_free(an_design);
    /* meshes */
    const struct { const char *sub; mg_eval *s; } sets[3] = {
        {"design", design}, {"r3.175", milled}, {"optimised", optimised}};
    for (int k = 0; k < 3 && st == MG_OK; k++) {
        char sub[PATH_MAX + 64];
        snprintf(sub, sizeof sub, "%s/%s", dir, sets[k].sub);
        const char *fmts[2] = {"stl", "3mf"};
        for (int f = 0; f < 2 && st == MG_OK; f++) {
            mg_mesh_file *files = NULL;
            size_t nf = 0;
            mg_mesh_opts mo = {.tolerance = quick ? 0.05 : 0};
            st = mg_mesh_write_parts(sets[k].s, &mo, fmts[f], sub, stembuf, &files, &nf, &err);
            for (size_t i = 0; st == MG_OK && i < nf; i++) {
                printf("%s  %zu triangles  %.1f mm^3%s\n", files[i].path, files[i].triangles, files[i].volume,
                       files[i].closed ? "" : "  NOT CLOSED");
                if (!files[i].closed)
                    rc = EXIT_FAIL;
            }
            mg_mesh_files_free(files, nf);
        }
    }
    /* renders */
    struct { const char *name; mg_eval *s; bool exploded; } renders[4] = {
        {"render-design.png", design, false},
        {"render-r3.175.png", milled, false},
        {"render-exploded.png", milled, true},
        {"render-optimised-exploded.png", optimised, true}};
    for (int k = 0; k < 4 && st == MG_OK; k++) {
        mg_render_opts ro = mg_render_opts_default();
        ro.exploded = renders[k].exploded;
        if (quick) {
            ro.width = 480;
            ro.height = 360;
            ro.mesh.tolerance = 0.05;
        }
        mg_image im = {0};
        st = mg_render_eval(renders[k].s, &ro, &im, &err);
        snprintf(path, sizeof path, "%s/%s", dir, renders[k].name);
        if (st == MG_OK)
            st = mg_image_write_png(&im, path, &err);
        if (st == MG_OK)
            printf("%s  %dx%d\n", path, im.w, im.h);
        mg_image_free(&im);
    }
    /* slices in the plane of every cut, half way down the cut */
    if (st == MG_OK)
        st = write_slices(j, milled, design, dir, "", stembuf, r, quick, &err);
    if (st == MG_OK)
        st = write_slices(j, optimised, design, dir, "optimised-", stembuf, r, quick, &err);
    if (st == MG_OK)
        st = demo_cam(opt, dir, &err);
    if (st != MG_OK)
        rc = report_fail(&err);
    else {
        printf("\nat r = %g mm: naive milling (MO) overlap %.2f mm^3, gap %.2f mm^3; optimised overlap %.2f mm^3, "
               "gap %.2f mm^3 (every cut millable as written)\n",
               r, e_mo.overlap, e_mo.gap, e_opt.overlap, e_opt.gap);
        printf("done: the design, r = %g mm and optimised meshes, renders and slices are in %s/\n", r, dir);
        if (jsrc[0])
            printf("next: migumi check %s -r %g   (millability, gap and overlap volumes)\n", jsrc, r);
    }
    mg_eval_free(design);
    mg_eval_free(milled);
    mg_eval_free(optimised);
    mg_joint_free(opt);
    mg_joint_free(mo_joint);
    mg_joint_free(j);
    return rc;
}
