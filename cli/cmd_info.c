/* migumi info / import / export-json. */
#include "cli.h"

#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *const help_info =
    "usage: migumi info FILE [--set NAME=VALUE]... [--json]\n"
    "\n"
    "Print a joint: its metadata, parameters, every part with its stock size and\n"
    "bounding box, every cut with plane origin, normal, in-plane axes, depth, bit\n"
    "radius, profile vertex count and 2D bounding box, and the assembly states.\n"
    "FILE is .mxg text or a MiGumi editor project (.json, 1 unit = 30 mm).\n"
    "\n"
    "  --set NAME=VALUE  override a `param` of the file (VALUE is an expression)\n"
    "  --json            machine-readable output (documented in docs/cli.md)\n"
    "\n"
    "example: migumi info joints/koshikake-ari-tsugi.mxg --set w=45 --json\n";

const char *const help_import =
    "usage: migumi import IN.json -o OUT.mxg [--unit-mm MM]\n"
    "\n"
    "Convert a MiGumi editor project (legacy or current envelope) into .mxg text.\n"
    "Fix-ups the importer makes are printed as warnings (see docs/json-interop.md).\n"
    "\n"
    "  -o OUT.mxg     output file (written atomically)\n"
    "  --unit-mm MM   millimetres per MiGumi unit (default 30)\n";

const char *const help_export_json =
    "usage: migumi export-json IN.mxg -o OUT.json [--set NAME=VALUE]... [--unit-mm MM]\n"
    "\n"
    "Write the joint as a MiGumi editor project (legacy envelope) that the editor loads.\n"
    "\n"
    "  -o OUT.json    output file (written atomically)\n"
    "  --unit-mm MM   millimetres per MiGumi unit (default 30)\n";

static size_t end_grain_cuts(const mg_part *p)
{
    size_t n = 0;
    for (size_t c = 0; c < p->ncuts; c++)
        n += mg_stock_end_grain(&p->stock, p->cuts[c].frame.n);
    return n;
}

static const char *stock_kind_name(mg_stock_kind k)
{
    switch (k) {
    case MG_STOCK_BOX:
        return "box";
    case MG_STOCK_CYLINDER:
        return "cylinder";
    case MG_STOCK_EXTRUDE:
        return "extrude";
    }
    return "?";
}

static json_t *jvec3(mg_vec3 v)
{
    return json_pack("[f,f,f]", v.x, v.y, v.z);
}

static double clean(double v)
{
    /* Print -0 as 0 and tiny round-off as 0 so output is stable and readable. */
    return fabs(v) < 1e-12 ? 0.0 : v;
}

static mg_vec3 cleanv(mg_vec3 v)
{
    return (mg_vec3){clean(v.x), clean(v.y), clean(v.z)};
}

static size_t loop_count(const mg_csg *c)
{
    if (!c)
        return 0;
    size_t n = c->kind == MG_CSG_LOOP ? 1 : 0;
    for (size_t i = 0; i < c->nkids; i++)
        n += loop_count(c->kids[i]);
    return n;
}

static json_t *info_json(const char *path, const mg_joint *j)
{
    json_t *root = json_object();
    json_object_set_new(root, "file", json_string(path));
    json_t *meta = json_object();
    const char *keys[] = {"name", "japanese", "family", "source", "description"};
    const char *vals[] = {j->meta.name, j->meta.japanese, j->meta.family, j->meta.source, j->meta.description};
    for (int i = 0; i < 5; i++)
        json_object_set_new(meta, keys[i], vals[i] ? json_string(vals[i]) : json_null());
    json_object_set_new(root, "joint", meta);
    json_object_set_new(root, "source_units", json_string(j->units_inch ? "in" : "mm"));
    json_object_set_new(root, "tool_radius_mm", json_real(j->tool_radius));
    json_t *params = json_array();
    for (size_t i = 0; i < j->nparams; i++)
        json_array_append_new(params, json_pack("{s:s,s:f,s:b}", "name", j->params[i].name, "value",
                                                clean(j->params[i].value), "overridden",
                                                j->params[i].overridden));
    json_object_set_new(root, "params", params);
    json_t *parts = json_array();
    for (size_t i = 0; i < j->nparts; i++) {
        const mg_part *p = &j->parts[i];
        mg_vec3 lo, hi;
        mg_stock_bbox(&p->stock, &lo, &hi);
        json_t *stock = json_object();
        json_object_set_new(stock, "kind", json_string(stock_kind_name(p->stock.kind)));
        json_object_set_new(stock, "size_mm", jvec3(cleanv((mg_vec3){hi.x - lo.x, hi.y - lo.y, hi.z - lo.z})));
        if (p->stock.kind == MG_STOCK_CYLINDER) {
            json_object_set_new(stock, "base", jvec3(cleanv(p->stock.base)));
            json_object_set_new(stock, "axis", jvec3(cleanv(p->stock.axis)));
            json_object_set_new(stock, "radius_mm", json_real(p->stock.radius));
            json_object_set_new(stock, "length_mm", json_real(p->stock.length));
        } else if (p->stock.kind == MG_STOCK_EXTRUDE) {
            json_object_set_new(stock, "origin", jvec3(cleanv(p->stock.frame.origin)));
            json_object_set_new(stock, "normal", jvec3(cleanv(p->stock.frame.n)));
            json_object_set_new(stock, "height_mm", json_real(p->stock.height));
            json_object_set_new(stock, "profile_vertices", json_integer((json_int_t)mg_csg_vertex_count(p->stock.profile)));
        }
        json_t *cuts = json_array();
        for (size_t k = 0; k < p->ncuts; k++) {
            const mg_cut *c = &p->cuts[k];
            mg_bbox2 b = mg_csg_bbox(c->profile);
            json_t *jc = json_object();
            json_object_set_new(jc, "name", json_string(c->name));
            json_object_set_new(jc, "origin", jvec3(cleanv(c->frame.origin)));
            json_object_set_new(jc, "normal", jvec3(cleanv(c->frame.n)));
            json_object_set_new(jc, "u", jvec3(cleanv(c->frame.u)));
            json_object_set_new(jc, "v", jvec3(cleanv(c->frame.v)));
            json_object_set_new(jc, "depth_mm", json_real(c->depth));
            json_object_set_new(jc, "radius_mm", json_real(mg_cut_radius(j, c, NAN)));
            json_object_set_new(jc, "radius_override", json_boolean(!isnan(c->radius)));
            json_object_set_new(jc, "profile_loops", json_integer((json_int_t)loop_count(c->profile)));
            json_object_set_new(jc, "profile_vertices", json_integer((json_int_t)mg_csg_vertex_count(c->profile)));
            if (b.minx <= b.maxx && isfinite(b.minx) && isfinite(b.maxx))
                json_object_set_new(jc, "profile_bbox", json_pack("{s:[f,f],s:[f,f]}", "min", clean(b.minx), clean(b.miny),
                                                                  "max", clean(b.maxx), clean(b.maxy)));
            else
                json_object_set_new(jc, "profile_bbox", json_null());
            json_array_append_new(cuts, jc);
        }
        json_t *jp = json_object();
        json_object_set_new(jp, "name", json_string(p->name));
        json_object_set_new(jp, "stock", stock);
        json_object_set_new(jp, "bbox_mm", json_pack("{s:o,s:o}", "min", jvec3(cleanv(lo)), "max", jvec3(cleanv(hi))));
        json_object_set_new(jp, "cuts", cuts);
        json_object_set_new(jp, "setups", json_integer((json_int_t)mg_part_setups(p)));
        json_object_set_new(jp, "end_grain_cuts", json_integer((json_int_t)end_grain_cuts(p)));
        json_object_set_new(jp, "allow_end_grain", json_boolean(p->allow_end_grain));
        json_array_append_new(parts, jp);
    }
    json_object_set_new(root, "parts", parts);
    json_t *states = json_array();
    for (size_t s = 0; s < j->nstates; s++) {
        json_t *moves = json_array();
        for (size_t m = 0; m < j->states[s].nmoves; m++) {
            const mg_placement *pl = &j->states[s].moves[m];
            json_t *rot = json_array();
            for (int r = 0; r < 3; r++)
                json_array_append_new(rot, json_pack("[f,f,f]", clean(pl->x.rot[r][0]), clean(pl->x.rot[r][1]),
                                                     clean(pl->x.rot[r][2])));
            json_array_append_new(moves, json_pack("{s:s,s:o,s:o}", "part", j->parts[pl->part].name, "rotation", rot,
                                                   "translation", jvec3(cleanv(pl->x.t))));
        }
        json_array_append_new(states, json_pack("{s:f,s:o}", "key", j->states[s].key, "moves", moves));
    }
    json_object_set_new(root, "states", states);
    return root;
}

static void print_text(const char *path, const mg_joint *j)
{
    printf("%s\n", path);
    if (j->meta.name)
        printf("joint: %s%s%s%s\n", j->meta.name, j->meta.japanese ? " (" : "", j->meta.japanese ? j->meta.japanese : "",
               j->meta.japanese ? ")" : "");
    if (j->meta.family)
        printf("family: %s\n", j->meta.family);
    if (j->meta.description)
        printf("description: %s\n", j->meta.description);
    printf("tool radius: %g mm%s", j->tool_radius, j->units_inch ? " (source in inches)" : "");
    for (size_t b = 1; b < j->nbits && b < MG_MAX_BITS; b++)
        printf("%s%g", b == 1 ? "; other bits: " : ", ", j->bits[b]);
    printf("\n");
    if (j->nparams) {
        printf("params:");
        for (size_t i = 0; i < j->nparams; i++)
            printf(" %s=%g%s", j->params[i].name, j->params[i].value, j->params[i].overridden ? "*" : "");
        printf("\n");
    }
    for (size_t i = 0; i < j->nparts; i++) {
        const mg_part *p = &j->parts[i];
        mg_vec3 lo, hi;
        mg_stock_bbox(&p->stock, &lo, &hi);
        printf("part %s: stock %s %g x %g x %g mm, bbox [%g, %g, %g] .. [%g, %g, %g], %zu cut%s, %zu setup%s%s\n",
               p->name, stock_kind_name(p->stock.kind), clean(hi.x - lo.x), clean(hi.y - lo.y), clean(hi.z - lo.z),
               clean(lo.x), clean(lo.y), clean(lo.z), clean(hi.x), clean(hi.y), clean(hi.z), p->ncuts,
               p->ncuts == 1 ? "" : "s", mg_part_setups(p), mg_part_setups(p) == 1 ? "" : "s",
               p->allow_end_grain ? ", end grain allowed" : "");
        for (size_t k = 0; k < p->ncuts; k++) {
            const mg_cut *c = &p->cuts[k];
            mg_vec3 o = cleanv(c->frame.origin), n = cleanv(c->frame.n);
            mg_bbox2 b = mg_csg_bbox(c->profile);
            printf("  cut %s: origin [%g, %g, %g] normal [%.6g, %.6g, %.6g] depth %g r %g%s%s, %zu vertices, "
                   "2D bbox [%g, %g] .. [%g, %g]\n",
                   c->name, o.x, o.y, o.z, n.x, n.y, n.z, c->depth, mg_cut_radius(j, c, NAN),
                   isnan(c->radius) ? "" : " (override)", mg_stock_end_grain(&p->stock, c->frame.n) ? ", end grain" : "",
                   mg_csg_vertex_count(c->profile), clean(b.minx), clean(b.miny), clean(b.maxx), clean(b.maxy));
        }
    }
    for (size_t s = 0; s < j->nstates; s++) {
        printf("state %g:", j->states[s].key);
        for (size_t m = 0; m < j->states[s].nmoves; m++) {
            const mg_placement *pl = &j->states[s].moves[m];
            mg_vec3 t = cleanv(pl->x.t);
            mg_xform rot_only = pl->x;
            rot_only.t = (mg_vec3){0, 0, 0};
            bool rotated = !mg_xform_is_identity(&rot_only, 1e-12);
            printf(" %s by [%g, %g, %g]%s", j->parts[pl->part].name, t.x, t.y, t.z, rotated ? " (rotated)" : "");
        }
        printf("\n");
    }
}

int cmd_info(int argc, char **argv)
{
    const char *file = NULL;
    bool as_json = false;
    cli_sets sets = {0};
    int rc = EXIT_OK_;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--json")) {
            as_json = true;
        } else if (cli_is_set_opt(argv[i])) {
            if ((rc = cli_set_opt("info", argc, argv, &i, &sets)) != EXIT_OK_)
                goto done;
        } else if ((rc = cli_take_arg("info", argv[i], &file, "FILE")) != EXIT_OK_) {
            goto done;
        }
    }
    if (!file) {
        rc = cli_usage_error("info", "missing FILE");
        goto done;
    }
    mg_joint *j = NULL;
    rc = cli_load_joint(file, &sets, &j);
    if (rc != EXIT_OK_)
        goto done;
    if (as_json) {
        json_t *root = info_json(file, j);
        char *s = json_dumps(root, JSON_INDENT(2) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(12));
        if (s)
            printf("%s\n", s);
        else
            rc = EXIT_FAIL;
        free(s);
        json_decref(root);
    } else {
        print_text(file, j);
    }
    mg_joint_free(j);
done:
    cli_sets_free(&sets);
    return rc;
}

/* Shared by import and export-json: IN -o OUT [--unit-mm MM] [--set K=V]. */
typedef struct conv_args {
    const char *in, *out;
    double unit_mm;
    cli_sets sets;
} conv_args;

static int parse_conv(const char *cmd, int argc, char **argv, conv_args *a, bool allow_set)
{
    a->unit_mm = 30.0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "-o")) {
            if (i + 1 >= argc)
                return cli_usage_error(cmd, "-o needs a file name");
            a->out = argv[++i];
        } else if (!strcmp(argv[i], "--unit-mm")) {
            if (i + 1 >= argc || !cli_parse_double(argv[i + 1], &a->unit_mm) || !(a->unit_mm > 0))
                return cli_usage_error(cmd, "--unit-mm needs a positive number");
            i++;
        } else if (allow_set && cli_is_set_opt(argv[i])) {
            int rc = cli_set_opt(cmd, argc, argv, &i, &a->sets);
            if (rc != EXIT_OK_)
                return rc;
        } else {
            int rc = cli_take_arg(cmd, argv[i], &a->in, "input file");
            if (rc != EXIT_OK_)
                return rc;
        }
    }
    if (!a->in)
        return cli_usage_error(cmd, "missing input file");
    if (!a->out)
        return cli_usage_error(cmd, "missing -o OUTPUT");
    return cli_check_output(cmd, a->in, a->out);
}

int cmd_import(int argc, char **argv)
{
    conv_args a = {0};
    int rc = parse_conv("import", argc, argv, &a, false);
    if (rc != EXIT_OK_)
        return rc;
    mg_error err;
    mg_error_clear(&err);
    mg_warnings w = {0};
    mg_json_options opt = {a.unit_mm};
    mg_joint *j = NULL;
    mg_status st = mg_json_import_file(a.in, &opt, &j, &w, &err);
    for (size_t i = 0; i < w.count; i++)
        fprintf(stderr, "%s: warning: %s\n", a.in, w.items[i]);
    mg_warnings_free(&w);
    if (st == MG_OK)
        st = mg_mxg_save(j, a.out, &err);
    mg_joint_free(j);
    if (st != MG_OK)
        return cli_report(&err);
    fprintf(stderr, "wrote %s\n", a.out);
    return EXIT_OK_;
}

int cmd_export_json(int argc, char **argv)
{
    conv_args a = {0};
    int rc = parse_conv("export-json", argc, argv, &a, true);
    if (rc == EXIT_OK_) {
        mg_joint *j = NULL;
        rc = cli_load_joint(a.in, &a.sets, &j);
        if (rc == EXIT_OK_) {
            mg_error err;
            mg_error_clear(&err);
            mg_json_options opt = {a.unit_mm};
            if (mg_json_export_file(j, &opt, a.out, &err) != MG_OK)
                rc = cli_report(&err);
            else
                fprintf(stderr, "wrote %s\n", a.out);
        }
        mg_joint_free(j);
    }
    cli_sets_free(&a.sets);
    return rc;
}
