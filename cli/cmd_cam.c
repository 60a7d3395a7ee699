/* migumi cam: setups, toolpaths and G-code of a joint (issue #12, docs/cam.md). */
#include "cli.h"

#include "migumi/cam.h"
#include "migumi/eval.h"
#include "migumi/solid.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

const char *const help_cam =
    "usage: migumi cam FILE [-r R | --tool T]... [--post grbl|linuxcnc|opensbp] [--part P]\n"
    "                  [--state K] [--stepdown D] [--stepover F] [--climb|--conventional]\n"
    "                  [--through-allowance A] [--safe-height H] [--no-pictures] [--verify]\n"
    "                  [--set NAME=VALUE]... -o DIR\n"
    "\n"
    "Plan the 3-axis milling of every part: the cuts of a part grouped by tool direction\n"
    "into setups (face up or jig tilt, rotation on the bed, work zero on the top face at a\n"
    "stock corner), and per cut the toolpath from the exact removed region: step-down\n"
    "levels to the exact floor, concentric offset clearing, ramp entries, then the finish\n"
    "pass along the mill path. Writes DIR/<part>-<k>-<direction>.nc per setup (.sbp for\n"
    "OpenSBP), DIR/setups.md and DIR/setups.html (the setup sheet), and per setup and cut\n"
    "an SVG (mm) and a DXF R12 of the profiles and mill paths.\n"
    "\n"
    "options:\n"
    "  -r R              bit radius in mm (the tool's diameter becomes 2R)\n"
    "  --tool T          a tool: a preset (upcut-1/4, upcut-1/4-long, upcut-1/8), a JSON\n"
    "                    tool file (.json) or key=value,... (diameter, flute_length, shank_diameter,\n"
    "                    stickout, flutes, rpm, feed, plunge_feed, stepdown, stepover,\n"
    "                    finish_allowance, radius, name, preset); repeatable, in order.\n"
    "                    Default: upcut-1/4, or upcut-1/8 for a joint made for r = 1.5875\n"
    "  --post P          grbl (default), linuxcnc or opensbp\n"
    "  --part P          only this part (name)\n"
    "  --state K         assembly state evaluated (toolpaths are in the part frames)\n"
    "  --stepdown D      depth per pass in mm (the tool's by default)\n"
    "  --stepover F      radial step as a fraction of the diameter, (0, 1]\n"
    "  --climb           climb milling (default); --conventional the reverse\n"
    "  --through-allowance A   mm a through-cut goes past the far face (default 0.5)\n"
    "  --safe-height H   mm above the zero for rapids (default 5)\n"
    "  --no-pictures     no renders (DIR/<stem>.png): the G-code and sheets only\n"
    "  --verify          then read the written programs back with `migumi simulate` (an\n"
    "                    independent G-code reader and dexel cutting simulation) and\n"
    "                    exit 1 unless every part comes out as the model\n"
    "  --set NAME=VALUE  override a `param` of the file\n"
    "  -o DIR            output directory (created if missing)\n"
    "\n"
    "A cut deeper than the flute length is refused with its part and cut named.\n"
    "example: migumi cam joints/ari-tsugi.mxg -o out/cam\n";

static void progress(void *ctx, size_t done, size_t total)
{
    (void)ctx;
    fprintf(stderr, "\rmigumi cam: part %zu/%zu%s", done, total, done == total ? "\n" : "");
}

/* --tool T: a preset name, a JSON file, or key=value pairs. */
static int apply_tool(mg_cam_tool *t, const char *arg)
{
    mg_error err;
    mg_error_clear(&err);
    size_t n = strlen(arg);
    mg_status st;
    if (n > 5 && !strcmp(arg + n - 5, ".json"))
        st = mg_cam_tool_load(t, arg, &err);
    else if (!strchr(arg, '='))
        st = mg_cam_tool_preset(arg, t, &err);
    else
        st = mg_cam_tool_set(t, arg, &err);
    return st == MG_OK ? EXIT_OK_ : cli_report(&err);
}

typedef struct cam_args {
    cli_solid_opts co;
    const char *tools[16];
    size_t ntools;
    const char *part;
    double stepdown, stepover;
    bool verify;
    mg_cam_opts o;
} cam_args;

static int parse_args(int argc, char **argv, cam_args *a)
{
    for (int i = 1; i < argc; i++) {
        const char *s = argv[i];
        bool has = i + 1 < argc;
        double *num = NULL;
        const char *what = NULL;
        if (!strcmp(s, "--tool")) {
            if (!has || a->ntools == 16)
                return cli_usage_error("cam", "--tool needs a preset, a .json file or key=value,...");
            a->tools[a->ntools++] = argv[++i];
        } else if (!strcmp(s, "--post")) {
            if (!has || !mg_cam_post_parse(argv[++i], &a->o.post))
                return cli_usage_error("cam", "--post needs grbl, linuxcnc or opensbp");
        } else if (!strcmp(s, "--part")) {
            if (!has)
                return cli_usage_error("cam", "--part needs a part name");
            a->part = argv[++i];
        } else if (!strcmp(s, "--no-pictures")) {
            a->o.pictures = false;
        } else if (!strcmp(s, "--verify")) {
            a->verify = true;
        } else if (!strcmp(s, "--climb") || !strcmp(s, "--conventional")) {
            a->o.conventional = !strcmp(s, "--conventional");
        } else if (!strcmp(s, "--stepdown")) {
            num = &a->stepdown, what = "--stepdown needs a depth > 0 in mm";
        } else if (!strcmp(s, "--stepover")) {
            num = &a->stepover, what = "--stepover needs a fraction in (0, 1]";
        } else if (!strcmp(s, "--through-allowance")) {
            num = &a->o.through_allowance, what = "--through-allowance needs a length >= 0 in mm";
        } else if (!strcmp(s, "--safe-height")) {
            num = &a->o.safe_height, what = "--safe-height needs a height > 0 in mm";
        } else {
            int rc = cli_solid_opt("cam", argc, argv, &i, &a->co, "a directory");
            if (rc != EXIT_OK_)
                return rc;
        }
        if (num && (!has || !cli_parse_double(argv[++i], num) || *num < 0 || (*num == 0 && num != &a->o.through_allowance)))
            return cli_usage_error("cam", "%s", what);
    }
    if (!isnan(a->co.radius) && a->ntools)
        return cli_usage_error("cam", "give -r or --tool, not both");
    if (a->stepover > 1)
        return cli_usage_error("cam", "--stepover needs a fraction in (0, 1]");
    return cli_solid_opts_check("cam", &a->co, "DIR");
}

/* The tool: default preset by the joint's radius, then --tool or -r, then the options. */
static int make_tool(const mg_joint *j, cam_args *a)
{
    mg_cam_tool *t = &a->o.tool;
    double r = isnan(a->co.radius) ? j->tool_radius : a->co.radius;
    mg_error err;
    if (fabs(r - 1.5875) < 1e-9)
        mg_cam_tool_preset("upcut-1/8", t, &err);
    for (size_t i = 0; i < a->ntools; i++)
        if (apply_tool(t, a->tools[i]) != EXIT_OK_)
            return EXIT_BADINPUT;
    if (!isnan(a->co.radius) || (!a->ntools && fabs(t->diameter - 2 * r) > 1e-9)) {
        t->diameter = 2 * r;
        snprintf(t->name, sizeof t->name, "D%.4g", 2 * r);
    }
    if (a->stepdown > 0)
        t->stepdown = a->stepdown;
    if (a->stepover > 0)
        t->stepover = a->stepover;
    mg_error_clear(&err);
    return mg_cam_tool_check(t, &err) == MG_OK ? EXIT_OK_ : cli_report(&err);
}

static void print_job(const mg_cam_job *job, const char *dir)
{
    double total = 0;
    for (size_t i = 0; i < job->nsetups; i++) {
        const mg_cam_setup *s = &job->setups[i];
        char stem[256];
        mg_cam_setup_stem(job, s, stem, sizeof stem);
        printf("%s/%s.%s  part %s setup %d  %zu cuts  %.0f s\n", dir, stem, mg_cam_post_ext(job->opts.post),
               job->eval->joint->parts[s->part].name, s->number, s->ncuts, s->time_s);
        total += s->time_s;
    }
    printf("%s/setups.md  %zu setup%s  estimated %.0f s\n", dir, job->nsetups, job->nsetups == 1 ? "" : "s", total);
    for (size_t i = 0; i < job->warnings.count; i++)
        fprintf(stderr, "migumi cam: warning: %s\n", job->warnings.items[i]);
}

/* `migumi simulate FILE DIR/<setup>.nc...`: the written programs read back as text by the
 * gcode module (never cam's internals), each part against the model. */
static int verify_job(const mg_cam_job *job, const cam_args *a)
{
    size_t n = job->nsetups;
    char **argv = calloc(n + 6, sizeof *argv);
    char *paths = calloc(n ? n : 1, PATH_MAX);
    char rbuf[64];
    if (!argv || !paths) {
        free(argv);
        free(paths);
        fprintf(stderr, "migumi cam: out of memory\n");
        return EXIT_FAIL;
    }
    int k = 0;
    argv[k++] = "simulate";
    argv[k++] = (char *)a->co.file;
    for (size_t i = 0; i < n; i++) {
        char stem[256];
        mg_cam_setup_stem(job, &job->setups[i], stem, sizeof stem);
        char *p = paths + i * PATH_MAX;
        snprintf(p, PATH_MAX, "%s/%s.%s", a->co.out, stem, mg_cam_post_ext(job->opts.post));
        argv[k++] = p;
    }
    snprintf(rbuf, sizeof rbuf, "%.17g", job->opts.tool.diameter / 2);
    argv[k++] = "-r";
    argv[k++] = rbuf;
    fprintf(stderr, "migumi cam: verifying %zu program%s with migumi simulate\n", n, n == 1 ? "" : "s");
    int rc = cmd_simulate(k, argv);
    free(argv);
    free(paths);
    return rc;
}

int cmd_cam(int argc, char **argv)
{
    cam_args a = {.co = {.radius = NAN}, .o = mg_cam_opts_default()};
    int rc = parse_args(argc, argv, &a);
    if (rc != EXIT_OK_)
        return rc;
    mg_joint *j = NULL;
    rc = cli_load_joint(a.co.file, &a.co.sets, &j);
    if (rc != EXIT_OK_)
        return rc;
    rc = make_tool(j, &a);
    if (rc == EXIT_OK_ && !cli_has_state(j, a.co.key)) {
        fprintf(stderr, "migumi cam: %s has no assembly state %g\n", a.co.file, a.co.key);
        rc = EXIT_BADINPUT;
    }
    if (rc == EXIT_OK_ && a.part && (a.o.part = mg_joint_find_part(j, a.part)) < 0) {
        fprintf(stderr, "migumi cam: %s has no part '%s'\n", a.co.file, a.part);
        rc = EXIT_BADINPUT;
    }
    if (rc == EXIT_OK_ && a.verify && a.o.post == MG_POST_OPENSBP) {
        fprintf(stderr, "migumi cam: --verify reads G-code: use --post grbl or linuxcnc\n");
        rc = EXIT_USAGE;
    }
    if (rc != EXIT_OK_) {
        cli_sets_free(&a.co.sets);
        mg_joint_free(j);
        return rc;
    }
    a.o.key = a.co.key;
    mg_error err;
    mg_error_clear(&err);
    mg_eval *e = NULL;
    mg_cam_job job = {0};
    /* The profiles as written: the bit of the tool's radius mills them with the air
     * around the stock free, which is the opened cut whatever the mode. */
    mg_status st = mg_eval_new(j, NAN, MG_CUTS_AS_WRITTEN, a.co.key, &e, &err);
    if (st == MG_OK)
        st = mg_cam_build(e, &a.o, isatty(2) ? progress : NULL, NULL, &job, &err);
    if (st == MG_OK)
        st = mg_make_dirs(a.co.out, &err);
    if (st == MG_OK)
        st = mg_cam_write_dir(&job, a.co.out, &err);
    if (st != MG_OK) {
        if (!err.file[0])
            snprintf(err.file, sizeof err.file, "%s", a.co.file);
        rc = cli_report(&err);
    } else {
        print_job(&job, a.co.out);
        if (a.verify)
            rc = verify_job(&job, &a);
    }
    mg_cam_job_free(&job);
    mg_eval_free(e);
    cli_sets_free(&a.co.sets);
    mg_joint_free(j);
    return rc;
}
