/* migumi simulate: read G-code, cut it out of the stock with dexels, compare with the model. */
#include "cli.h"

#include "migumi/eval.h"
#include "migumi/gcode.h"
#include "migumi/solid.h"

#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *const help_simulate =
    "usage: migumi simulate FILE.mxg GCODE... [--part P] [-r R] [--exact] [--resolution H]\n"
    "                       [--tolerance T] [--setup SPEC]... [--stock SPEC] [--flute L]\n"
    "                       [--plunge-feed F] [--rapid-rate F] [--mesh OUT.stl] [--diff OUT.png]\n"
    "                       [--json] [--lenient] [--set NAME=VALUE]...\n"
    "\n"
    "Proof before wood: read each G-code program (the GRBL/LinuxCNC subset: G0-G3 with\n"
    "I/J/K or R, G17-G19, G20/G21, G90/G91, G90.1/G91.1, F S T M3-M5 M2 M30), sweep a\n"
    "flat-end bit along every move through a tri-dexel model of the part's stock, and\n"
    "compare what is left with the part as the model defines it (the evaluator at the\n"
    "joint's radius). Programs on one part act in the order given; each is placed on the\n"
    "part by its header comment\n"
    "  (migumi-setup part=NAME setup=K origin=X,Y,Z u=X,Y,Z v=X,Y,Z n=X,Y,Z r=R flute=L plunge=F)\n"
    "mapping machine (x, y, z) to origin + x u + y v + z n in the part's assembled frame\n"
    "(see docs/simulate.md). Programs on different parts give one verdict per part.\n"
    "\n"
    "options:\n"
    "  --part P          the part every program cuts (default: the header's part=, or the\n"
    "                    joint's only part)\n"
    "  -r R              model radius in mm, and the bit's unless a header gives r=\n"
    "                    (default: the joint's `tool radius`)\n"
    "  --exact           model cuts milled as written (optimised and baseline joints);\n"
    "                    default: cut profiles opened at the radius, the bit free to run\n"
    "                    through the air around the stock (a plain joint)\n"
    "  --resolution H    dexel spacing in mm (default 0.1)\n"
    "  --tolerance T     largest gouge or leftover accepted, mm (default 0.05)\n"
    "  --setup SPEC      the setup comment's body (\"origin=0,0,30 u=1,0,0 v=0,1,0\"),\n"
    "                    overriding the header: once for every program, or once per program\n"
    "  --stock SPEC      blank in the part frame instead of the part's stock:\n"
    "                    box=X0,Y0,Z0,X1,Y1,Z1 or cylinder=BX,BY,BZ,AX,AY,AZ,RADIUS,LENGTH\n"
    "  --flute L         cutting length of the bit in mm (moves deeper below the stock top\n"
    "                    are reported; default: the header's flute=, else not checked)\n"
    "  --plunge-feed F   fastest feed along the bit into material, mm/min (default: the\n"
    "                    header's plunge=, else not checked)\n"
    "  --rapid-rate F    G0 speed for the time estimate, mm/min (default 5000)\n"
    "  --mesh OUT.stl    the simulated part as a closed STL (OUT-PART.stl with several parts)\n"
    "  --diff OUT.png    views along X, Y and Z: gouges red, leftovers blue\n"
    "  --json            machine-readable report on stdout\n"
    "  --lenient         unsupported words warn and are ignored instead of failing\n"
    "  --set NAME=VALUE  override a `param` of the joint\n"
    "\n"
    "A part passes when no gouge or leftover exceeds the tolerance and no rapid goes\n"
    "through material, no plunge is faster than the plunge feed and no move is deeper\n"
    "than the flute length.\n"
    "exit codes: 0 every part passes, 1 some part does not, 2 usage, 3 bad G-code or model\n"
    "\n"
    "example: migumi simulate joint.mxg left-1.nc left-2.nc right-1.nc --exact\n";

#define MAX_FILES 256

typedef struct sim_args {
    const char *joint, *files[MAX_FILES], *setups[MAX_FILES], *part, *stock, *mesh, *diff;
    size_t nfiles, nsetups;
    double radius, resolution, tolerance, flute, plunge, rapid;
    bool exact, json, lenient;
    cli_sets sets;
} sim_args;

static int need_number(const char *opt, int argc, char **argv, int *i, double *out, bool positive)
{
    if (*i + 1 >= argc || !cli_parse_double(argv[*i + 1], out) || (positive && !(*out > 0)))
        return cli_usage_error("simulate", "%s needs a %snumber", opt, positive ? "positive " : "");
    (*i)++;
    return EXIT_OK_;
}

static int need_string(const char *opt, int argc, char **argv, int *i, const char **out)
{
    if (*i + 1 >= argc)
        return cli_usage_error("simulate", "%s needs a value", opt);
    *out = argv[++*i];
    return EXIT_OK_;
}

static int parse_args(int argc, char **argv, sim_args *a)
{
    for (int i = 1; i < argc; i++) {
        const char *s = argv[i];
        int rc = EXIT_OK_;
        if (!strcmp(s, "-r"))
            rc = need_number(s, argc, argv, &i, &a->radius, false);
        else if (!strcmp(s, "--resolution"))
            rc = need_number(s, argc, argv, &i, &a->resolution, true);
        else if (!strcmp(s, "--tolerance"))
            rc = need_number(s, argc, argv, &i, &a->tolerance, true);
        else if (!strcmp(s, "--flute"))
            rc = need_number(s, argc, argv, &i, &a->flute, true);
        else if (!strcmp(s, "--plunge-feed"))
            rc = need_number(s, argc, argv, &i, &a->plunge, true);
        else if (!strcmp(s, "--rapid-rate"))
            rc = need_number(s, argc, argv, &i, &a->rapid, true);
        else if (!strcmp(s, "--part"))
            rc = need_string(s, argc, argv, &i, &a->part);
        else if (!strcmp(s, "--stock"))
            rc = need_string(s, argc, argv, &i, &a->stock);
        else if (!strcmp(s, "--mesh"))
            rc = need_string(s, argc, argv, &i, &a->mesh);
        else if (!strcmp(s, "--diff"))
            rc = need_string(s, argc, argv, &i, &a->diff);
        else if (!strcmp(s, "--setup")) {
            if (a->nsetups >= MAX_FILES)
                return cli_usage_error("simulate", "too many --setup options");
            rc = need_string(s, argc, argv, &i, &a->setups[a->nsetups++]);
        } else if (!strcmp(s, "--exact"))
            a->exact = true;
        else if (!strcmp(s, "--json"))
            a->json = true;
        else if (!strcmp(s, "--lenient"))
            a->lenient = true;
        else if (cli_is_set_opt(s))
            rc = cli_set_opt("simulate", argc, argv, &i, &a->sets);
        else if (s[0] == '-' && s[1])
            return cli_usage_error("simulate", "unknown option '%s'", s);
        else if (!a->joint)
            a->joint = s;
        else if (a->nfiles < MAX_FILES)
            a->files[a->nfiles++] = s;
        else
            return cli_usage_error("simulate", "at most %d G-code files", MAX_FILES);
        if (rc != EXIT_OK_)
            return rc;
    }
    if (!a->joint || a->nfiles == 0)
        return cli_usage_error("simulate", "give FILE.mxg and at least one G-code file");
    if (a->nsetups > 1 && a->nsetups != a->nfiles)
        return cli_usage_error("simulate", "give --setup once, or once per G-code file (%zu files, %zu setups)",
                               a->nfiles, a->nsetups);
    return EXIT_OK_;
}

/* Programs, their setups and the part each one cuts. */
typedef struct program {
    mg_gcode *g;
    mg_gc_setup setup;
    long part;
} program;

static int load_programs(const sim_args *a, const mg_joint *j, program *pr)
{
    mg_gcode_opts go = mg_gcode_opts_default();
    go.lenient = a->lenient;
    for (size_t i = 0; i < a->nfiles; i++) {
        mg_error err;
        mg_error_clear(&err);
        mg_warnings w = {0};
        mg_status st = mg_gcode_load(a->files[i], &go, &pr[i].g, &w, &err);
        for (size_t k = 0; k < w.count; k++)
            fprintf(stderr, "%s\n", w.items[k]);
        mg_warnings_free(&w);
        if (st != MG_OK)
            return cli_report(&err);
        pr[i].setup = pr[i].g->setup;
        if (a->nsetups) {
            const char *spec = a->setups[a->nsetups == 1 ? 0 : i];
            if (mg_gc_setup_parse(spec, "--setup", 0, 0, &pr[i].setup, &err) != MG_OK) {
                mg_error_format(&err, err.msg, sizeof err.msg);
                return cli_usage_error("simulate", "%s", err.msg);
            }
        } else if (!pr[i].g->have_setup) {
            fprintf(stderr, "%s:1:1: error: no (migumi-setup ...) comment places this program on a part; "
                            "give --setup (see docs/simulate.md)\n", a->files[i]);
            return EXIT_BADINPUT;
        }
        const char *name = a->part ? a->part : pr[i].setup.part[0] ? pr[i].setup.part : NULL;
        if (!name && j->nparts == 1)
            name = j->parts[0].name;
        if (!name)
            return cli_usage_error("simulate", "%s names no part and the joint has %zu: give --part", a->files[i],
                                   j->nparts);
        pr[i].part = mg_joint_find_part(j, name);
        if (pr[i].part < 0) {
            fprintf(stderr, "%s: error: the joint %s has no part '%s'\n", a->files[i], a->joint, name);
            return EXIT_BADINPUT;
        }
    }
    return EXIT_OK_;
}

static void out_name(const char *base, const char *part, bool several, char *buf, size_t cap)
{
    if (!several) {
        snprintf(buf, cap, "%s", base);
        return;
    }
    const char *dot = strrchr(base, '.'), *slash = strrchr(base, '/');
    if (!dot || (slash && dot < slash))
        dot = base + strlen(base);
    snprintf(buf, cap, "%.*s-%s%s", (int)(dot - base), base, part, dot);
}

static json_t *issue_json(const mg_sim_issue *is)
{
    json_t *o = json_object();
    json_object_set_new(o, "count", json_integer((json_int_t)is->count));
    if (is->count) {
        json_object_set_new(o, "file", json_string(is->file));
        json_object_set_new(o, "line", json_integer(is->line));
        json_object_set_new(o, "at", json_pack("[f,f,f]", is->at.x, is->at.y, is->at.z));
        json_object_set_new(o, "amount", json_real(is->amount));
    }
    return o;
}

static json_t *verdict_json(const char *part, size_t nprog, const mg_sim_verdict *v, bool ok, double tol)
{
    const mg_sim_compare *c = &v->cmp;
    const mg_sim_report *r = &v->rep;
    json_t *o = json_object();
    json_object_set_new(o, "part", json_string(part));
    json_object_set_new(o, "programs", json_integer((json_int_t)nprog));
    json_object_set_new(o, "tool_radius_mm", json_real(v->tool_radius));
    json_object_set_new(o, "moves", json_integer((json_int_t)r->moves));
    json_object_set_new(o, "arcs", json_integer((json_int_t)r->arcs));
    json_object_set_new(o, "dexel_moves", json_integer((json_int_t)r->dexel_moves));
    json_object_set_new(o, "stock_volume_mm3", json_real(v->stock_volume));
    json_object_set_new(o, "removed_volume_mm3", json_real(v->removed_volume));
    json_object_set_new(o, "simulated_volume_mm3", json_real(c->sim_volume));
    json_object_set_new(o, "model_volume_mm3", json_real(c->model_volume));
    json_object_set_new(o, "volume_error", json_real(v->volume_error));
    json_object_set_new(o, "gouge_volume_mm3", json_real(c->gouge_volume));
    json_object_set_new(o, "leftover_volume_mm3", json_real(c->leftover_volume));
    json_object_set_new(o, "max_gouge_mm", json_real(c->max_gouge));
    json_object_set_new(o, "max_gouge_at", json_pack("[f,f,f]", c->gouge_at.x, c->gouge_at.y, c->gouge_at.z));
    json_object_set_new(o, "max_leftover_mm", json_real(c->max_leftover));
    json_object_set_new(o, "max_leftover_at",
                        json_pack("[f,f,f]", c->leftover_at.x, c->leftover_at.y, c->leftover_at.z));
    json_object_set_new(o, "rapids_in_material", issue_json(&r->rapid_in_material));
    json_object_set_new(o, "fast_plunges", issue_json(&r->fast_plunge));
    json_object_set_new(o, "deeper_than_flute", issue_json(&r->too_deep));
    json_object_set_new(o, "cutting_with_spindle_off", issue_json(&r->spindle_off));
    json_object_set_new(o, "feed_length_mm", json_real(r->feed_length));
    json_object_set_new(o, "rapid_length_mm", json_real(r->rapid_length));
    json_object_set_new(o, "time_s", json_real(r->time_s));
    json_object_set_new(o, "tolerance_mm", json_real(tol));
    json_object_set_new(o, "ok", json_boolean(ok));
    return o;
}

static void print_issue(const char *what, const mg_sim_issue *is, const char *unit)
{
    if (!is->count)
        return;
    printf("  %s: %zu, first at %s:%d (%.3f, %.3f, %.3f), %.4g %s\n", what, is->count, is->file, is->line, is->at.x,
           is->at.y, is->at.z, is->amount, unit);
}

static void print_verdict(const char *part, size_t nprog, const mg_sim_verdict *v, bool ok, double tol, double h)
{
    const mg_sim_compare *c = &v->cmp;
    const mg_sim_report *r = &v->rep;
    printf("part %s: %zu program%s, %zu moves (%zu arcs), bit r %.4g mm, dexels %.4g mm\n", part, nprog,
           nprog == 1 ? "" : "s", r->moves, r->arcs, v->tool_radius, h);
    printf("  removed %.3f mm^3 of %.3f; simulated %.3f mm^3, model %.3f mm^3 (%+.4f%%)\n", v->removed_volume,
           v->stock_volume, c->sim_volume, c->model_volume, 100 * v->volume_error);
    printf("  max gouge %.4f mm at (%.3f, %.3f, %.3f), %.3f mm^3\n", c->max_gouge, c->gouge_at.x, c->gouge_at.y,
           c->gouge_at.z, c->gouge_volume);
    printf("  max leftover %.4f mm at (%.3f, %.3f, %.3f), %.3f mm^3\n", c->max_leftover, c->leftover_at.x,
           c->leftover_at.y, c->leftover_at.z, c->leftover_volume);
    print_issue("rapids through material", &r->rapid_in_material, "mm of material");
    print_issue("plunges faster than the plunge feed", &r->fast_plunge, "mm/min along the bit");
    print_issue("cuts deeper than the flute", &r->too_deep, "mm below the stock top");
    print_issue("cuts with the spindle off", &r->spindle_off, "mm of material");
    int t = (int)lround(r->time_s);
    printf("  machining time %d min %02d s (feed %.1f mm, rapid %.1f mm)\n", t / 60, t % 60, r->feed_length,
           r->rapid_length);
    printf("  %s (tolerance %.4g mm)\n", ok ? "OK: the part comes out as the model" : "FAIL", tol);
}

/* One part: its programs in order, the verdict, the optional outputs. */
static int simulate_one(const sim_args *a, const mg_eval *ev, const program *pr, long part, bool several,
                        json_t *arr, bool *all_ok)
{
    const mg_eval_part *p = &ev->parts[part];
    mg_gcode *files[MAX_FILES];
    mg_gc_setup setups[MAX_FILES];
    size_t n = 0;
    for (size_t i = 0; i < a->nfiles; i++)
        if (pr[i].part == part) {
            files[n] = pr[i].g;
            setups[n++] = pr[i].setup;
        }
    mg_sim_opts o = mg_sim_opts_default();
    o.resolution = a->resolution;
    o.tool_radius = ev->radius > 0 ? ev->radius : MG_DEFAULT_TOOL_RADIUS;
    o.flute = a->flute;
    o.plunge_feed = a->plunge;
    o.rapid_rate = a->rapid;
    for (size_t i = 0; i < n; i++) { /* the command line overrides headers' checks */
        if (isfinite(a->flute))
            setups[i].flute = NAN;
        if (isfinite(a->plunge))
            setups[i].plunge_feed = NAN;
    }
    mg_stock stock, *sp = NULL;
    mg_error err;
    mg_error_clear(&err);
    if (a->stock) {
        if (mg_sim_stock_parse(a->stock, &stock, &err) != MG_OK)
            return cli_usage_error("simulate", "%s", err.msg);
        sp = &stock;
    }
    mg_sim_verdict v;
    mg_sim *sim = NULL, *model = NULL;
    bool keep = a->mesh || a->diff;
    mg_status st = mg_simulate_part(p, sp, files, setups, n, &o, &v, keep ? &sim : NULL, keep ? &model : NULL, &err);
    if (st != MG_OK)
        return cli_report(&err);
    bool ok = mg_sim_verdict_ok(&v, a->tolerance);
    *all_ok = *all_ok && ok;
    const char *name = p->src->name;
    char path[1024];
    int rc = EXIT_OK_;
    if (a->mesh) {
        mg_mesh m;
        mg_mesh_init(&m);
        out_name(a->mesh, name, several, path, sizeof path);
        st = mg_sim_mesh(sim, &m, &err);
        if (st == MG_OK)
            st = mg_mesh_write_stl(&m, name, path, &err);
        mg_mesh_free(&m);
        if (st != MG_OK)
            rc = cli_report(&err);
    }
    if (a->diff && rc == EXIT_OK_) {
        out_name(a->diff, name, several, path, sizeof path);
        if (mg_sim_diff_png(sim, model, a->tolerance, path, &err) != MG_OK)
            rc = cli_report(&err);
    }
    mg_sim_free(sim);
    mg_sim_free(model);
    if (a->json)
        json_array_append_new(arr, verdict_json(name, n, &v, ok, a->tolerance));
    else
        print_verdict(name, n, &v, ok, a->tolerance, a->resolution);
    return rc;
}

static int run(sim_args *a)
{
    mg_joint *j = NULL;
    int rc = cli_load_joint(a->joint, &a->sets, &j);
    if (rc != EXIT_OK_)
        return rc;
    program *pr = calloc(a->nfiles, sizeof *pr);
    mg_eval *ev = NULL;
    json_t *arr = json_array();
    if (!pr || !arr) {
        rc = EXIT_FAIL;
        goto done;
    }
    rc = load_programs(a, j, pr);
    if (rc != EXIT_OK_)
        goto done;
    mg_error err;
    mg_error_clear(&err);
    mg_eval_opts eo = mg_eval_opts_default();
    eo.radius = a->radius;
    eo.mode = a->exact ? MG_CUTS_AS_WRITTEN : MG_CUTS_OPENED;
    eo.air_free = !a->exact; /* the bit may run out past the stock, as CAM lets it */
    if (mg_eval_build(j, &eo, &ev, &err) != MG_OK) {
        rc = cli_report(&err);
        goto done;
    }
    bool all_ok = true, several = false;
    for (size_t i = 1; i < a->nfiles; i++)
        several |= pr[i].part != pr[0].part;
    for (size_t part = 0; part < j->nparts && rc == EXIT_OK_; part++) {
        bool used = false;
        for (size_t i = 0; i < a->nfiles; i++)
            used |= pr[i].part == (long)part;
        if (used)
            rc = simulate_one(a, ev, pr, (long)part, several, arr, &all_ok);
    }
    if (rc == EXIT_OK_ && a->json) {
        json_t *root = json_object();
        json_object_set_new(root, "joint", json_string(a->joint));
        json_object_set_new(root, "resolution_mm", json_real(a->resolution));
        json_object_set_new(root, "exact", json_boolean(a->exact));
        json_object_set_new(root, "ok", json_boolean(all_ok));
        json_object_set(root, "parts", arr);
        char *s = json_dumps(root, JSON_INDENT(2) | JSON_REAL_PRECISION(10));
        if (s)
            puts(s);
        free(s);
        json_decref(root);
    }
    if (rc == EXIT_OK_ && !all_ok)
        rc = EXIT_FAIL;
done:
    for (size_t i = 0; pr && i < a->nfiles; i++)
        mg_gcode_free(pr[i].g);
    free(pr);
    json_decref(arr);
    mg_eval_free(ev);
    mg_joint_free(j);
    return rc;
}

int cmd_simulate(int argc, char **argv)
{
    sim_args a = {.radius = NAN, .resolution = 0.1, .tolerance = 0.05, .flute = NAN, .plunge = NAN, .rapid = 5000};
    int rc = parse_args(argc, argv, &a);
    if (rc == EXIT_OK_)
        rc = run(&a);
    cli_sets_free(&a.sets);
    return rc;
}
