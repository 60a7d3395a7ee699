/* migumi render: a shaded PNG of the joint. */
#include "cli.h"

#include "migumi/render.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *const help_render =
    "usage: migumi render FILE [-r R] [--state K | --exploded] [--view iso|front|top|side]\n"
    "                     [--size WxH] [--resolution N] [--set NAME=VALUE]... -o OUT.png\n"
    "\n"
    "Shaded picture of all parts, one colour per part, outlines on silhouettes and sharp\n"
    "edges, soft shadows and ambient occlusion (CPU rasteriser over the part meshes).\n"
    "\n"
    "options:\n"
    "  -r R             bit radius in mm (default: the joint's `tool radius`; 0 = design)\n"
    "  --design         the design: every cut at r = 0, overrides ignored\n"
    "  --state K        show assembly state K (default 0 = assembled)\n"
    "  --exploded       separate the parts along their last assembly state (or along the\n"
    "                   line between part centres when the joint has no states)\n"
    "  --view V         iso (default), front (from -Y), top (from +Z), side (from +X)\n"
    "  --size WxH       image size in pixels (default 960x720)\n"
    "  --resolution N   mesh cells along each part's longest side (default: automatic)\n"
    "  --set NAME=VALUE override a `param` of the file\n"
    "  -o OUT.png       output file\n"
    "\n"
    "example: migumi render joints/koshikake-ari-tsugi.mxg --exploded -o joint.png\n";

int cmd_render(int argc, char **argv)
{
    bool design = false, exploded = false;
    mg_render_opts ro = mg_render_opts_default();
    cli_solid_opts co = {.radius = NAN};
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        bool has = i + 1 < argc;
        if (!strcmp(a, "--design")) {
            design = true;
        } else if (!strcmp(a, "--exploded")) {
            exploded = true;
        } else if (!strcmp(a, "--view")) {
            if (!has || !mg_view_parse(argv[++i], &ro.view))
                return cli_usage_error("render", "--view needs iso, front, top or side");
        } else if (!strcmp(a, "--size")) {
            int w = 0, h = 0;
            char tail = 0;
            if (!has || sscanf(argv[++i], "%dx%d%c", &w, &h, &tail) != 2 || w < 16 || h < 16 ||
                w > CLI_MAX_IMAGE_SIDE || h > CLI_MAX_IMAGE_SIDE)
                return cli_usage_error("render", "--size needs WxH, each in [16, %d]", CLI_MAX_IMAGE_SIDE);
            if ((long)w * h > CLI_MAX_IMAGE_PIXELS)
                return cli_usage_error("render", "--size %dx%d is %ld pixels, more than the budget of %ld",
                                       w, h, (long)w * h, CLI_MAX_IMAGE_PIXELS);
            ro.width = w;
            ro.height = h;
        } else if (!strcmp(a, "--resolution")) {
            if (!has || !cli_parse_int(argv[++i], 4, CLI_MAX_RESOLUTION, &ro.mesh.resolution))
                return cli_usage_error("render", "--resolution needs an integer in [4, %d]", CLI_MAX_RESOLUTION);
        } else {
            int orc = cli_solid_opt("render", argc, argv, &i, &co, "a file name");
            if (orc != EXIT_OK_)
                return orc;
        }
    }
    int rc = cli_solid_opts_check("render", &co, "OUT.png");
    if (rc != EXIT_OK_)
        return rc;
    if (exploded && co.have_state)
        return cli_usage_error("render", "--state and --exploded exclude each other");
    const char *file = co.file, *outp = co.out;
    double radius = co.radius, key = co.key;
    mg_joint *j = NULL;
    rc = cli_load_joint(file, &co.sets, &j);
    if (rc != EXIT_OK_)
        return rc;
    if (!cli_has_state(j, key)) {
        fprintf(stderr, "migumi render: %s has no assembly state %g\n", file, key);
        mg_joint_free(j);
        return EXIT_BADINPUT;
    }
    ro.exploded = exploded;
    mg_error err;
    mg_error_clear(&err);
    mg_eval *s = NULL;
    mg_image im = {0};
    mg_status st = mg_eval_new(j, radius, design ? MG_CUTS_DESIGN : MG_CUTS_OPENED, key, &s, &err);
    if (st == MG_OK)
        st = mg_render_eval(s, &ro, &im, &err);
    if (st == MG_OK)
        st = mg_image_write_png(&im, outp, &err);
    if (st != MG_OK) {
        rc = cli_report(&err);
    } else {
        printf("%s  %dx%d\n", outp, im.w, im.h);
    }
    mg_image_free(&im);
    mg_eval_free(s);
    mg_joint_free(j);
    return rc;
}
