/* migumi view: a self-contained interactive HTML viewer of a joint (docs/viewer.md). */
#include "cli.h"

#include "migumi/view.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *const help_view =
    "usage: migumi view FILE [-r R] [--methods M1,M2,...] [--state K] [--resolution N]\n"
    "                   [--sections N] [--slabs N] [--title T] [--set NAME=VALUE]... -o OUT.html\n"
    "\n"
    "Write one self-contained HTML file (WebGL2, no network access, every mesh embedded)\n"
    "to turn the joint around, switch between methods, see the overlap (red) and gap (blue)\n"
    "regions against the design, move the parts along their assembly states, explode them,\n"
    "cut them with a section plane (with the bit's mill paths), and read V, D, millable per\n"
    "cut and setups per part. Press ? in the page for the keyboard shortcuts.\n"
    "\n"
    "options:\n"
    "  -r R             bit radius in mm (default: the joint's `tool radius`)\n"
    "  --methods LIST   comma-separated: design, mo, odf, dogbone, tbone, optimised (runs the\n"
    "                   flip optimiser, seconds), or a joint file (.mxg / .json) milled as\n"
    "                   written, e.g. the output of `migumi optimize` (default design,mo)\n"
    "  --state K        assembly state shown first (default 0 = assembled)\n"
    "  --resolution N   mesh cells along each part's longest side (default 64)\n"
    "  --sections N     section positions per axis (default 24)\n"
    "  --slabs N        overlap / gap slabs across the joint, at least (default 40)\n"
    "  --title T        page title (default: the joint's name)\n"
    "  --set NAME=VALUE override a `param` of the file\n"
    "  -o OUT.html      output file (written atomically)\n"
    "\n"
    "example: migumi view joints/koshikake-ari-tsugi.mxg --methods design,mo,optimised -o joint.html\n";

typedef struct view_args {
    cli_solid_opts co;
    mg_view_opts vo;
    const char *methods;
} view_args;

static int parse_args(int argc, char **argv, view_args *a)
{
    for (int i = 1; i < argc; i++) {
        const char *s = argv[i];
        bool has = i + 1 < argc;
        if (!strcmp(s, "--methods")) {
            if (!has || !argv[i + 1][0])
                return cli_usage_error("view", "--methods needs a comma-separated list");
            a->methods = argv[++i];
        } else if (!strcmp(s, "--resolution")) {
            if (!has || !cli_parse_int(argv[++i], 8, 400, &a->vo.resolution))
                return cli_usage_error("view", "--resolution needs an integer in [8, 400]");
        } else if (!strcmp(s, "--sections")) {
            if (!has || !cli_parse_int(argv[++i], 1, 200, &a->vo.sections))
                return cli_usage_error("view", "--sections needs an integer in [1, 200]");
        } else if (!strcmp(s, "--slabs")) {
            if (!has || !cli_parse_int(argv[++i], 1, 400, &a->vo.slabs))
                return cli_usage_error("view", "--slabs needs an integer in [1, 400]");
        } else if (!strcmp(s, "--title")) {
            if (!has)
                return cli_usage_error("view", "--title needs a text");
            a->vo.title = argv[++i];
        } else {
            int rc = cli_solid_opt("view", argc, argv, &i, &a->co, "a file name");
            if (rc != EXIT_OK_)
                return rc;
        }
    }
    return cli_solid_opts_check("view", &a->co, "OUT.html");
}

static bool is_file_method(const char *name)
{
    size_t n = strlen(name);
    return (n > 4 && !strcmp(name + n - 4, ".mxg")) || (n > 5 && !strcmp(name + n - 5, ".json"));
}

/* The label of a file method: its base name without the extension. */
static void file_label(const char *path, char *out, size_t cap)
{
    const char *base = strrchr(path, '/');
    base = base ? base + 1 : path;
    snprintf(out, cap, "%s", base);
    char *dot = strrchr(out, '.');
    if (dot && dot != out)
        *dot = '\0';
}

typedef struct method_list {
    mg_view_method m[MG_VIEW_MAX_METHODS];
    mg_joint *owned[MG_VIEW_MAX_METHODS];
    char names[MG_VIEW_MAX_METHODS][128];
    size_t n;
} method_list;

static void methods_free(method_list *l)
{
    for (size_t k = 0; k < l->n; k++)
        mg_joint_free(l->owned[k]);
    l->n = 0;
}

/* Build one method's model: design (none), a named baseline / optimiser, or a file. */
static int add_method(method_list *l, const mg_joint *j, const char *tok, double r)
{
    if (l->n == MG_VIEW_MAX_METHODS)
        return cli_usage_error("view", "--methods lists more than %d methods", MG_VIEW_MAX_METHODS);
    size_t k = l->n;
    mg_joint *model = NULL;
    if (is_file_method(tok)) {
        int rc = cli_load_joint(tok, NULL, &model);
        if (rc != EXIT_OK_)
            return rc;
        file_label(tok, l->names[k], sizeof l->names[k]);
    } else if (strcmp(tok, "design") != 0) {
        mg_error err;
        mg_error_clear(&err);
        if (mg_view_method_model(j, tok, r, &model, &err) != MG_OK) {
            if (err.code == MG_ERR_INPUT && strstr(err.msg, "unknown method"))
                return cli_usage_error("view", "%s", err.msg);
            return cli_report(&err);
        }
        snprintf(l->names[k], sizeof l->names[k], "%s", tok);
    } else {
        snprintf(l->names[k], sizeof l->names[k], "design");
    }
    l->owned[k] = model;
    l->m[k] = (mg_view_method){l->names[k], model};
    l->n++;
    return EXIT_OK_;
}

static int build_methods(method_list *l, const mg_joint *j, const char *list, double r)
{
    char *copy = mg_strdup(list);
    if (!copy)
        return EXIT_FAIL;
    int rc = EXIT_OK_;
    char *save = NULL;
    for (char *tok = strtok_r(copy, ",", &save); tok && rc == EXIT_OK_; tok = strtok_r(NULL, ",", &save))
        rc = add_method(l, j, tok, r);
    if (rc == EXIT_OK_ && l->n == 0)
        rc = cli_usage_error("view", "--methods names no method");
    free(copy);
    return rc;
}

int cmd_view(int argc, char **argv)
{
    view_args a = {.co = {.radius = NAN}, .vo = mg_view_opts_default(), .methods = "design,mo"};
    int rc = parse_args(argc, argv, &a);
    mg_joint *j = NULL;
    if (rc == EXIT_OK_)
        rc = cli_load_joint(a.co.file, &a.co.sets, &j);
    if (rc == EXIT_OK_ && !cli_has_state(j, a.co.key)) {
        fprintf(stderr, "migumi view: %s has no assembly state %g\n", a.co.file, a.co.key);
        rc = EXIT_BADINPUT;
    }
    method_list ml = {0};
    if (rc == EXIT_OK_)
        rc = build_methods(&ml, j, a.methods, a.co.radius);
    if (rc == EXIT_OK_) {
        mg_error err;
        mg_error_clear(&err);
        a.vo.radius = a.co.radius;
        a.vo.key = a.co.key;
        if (mg_view_save(j, ml.m, ml.n, &a.vo, a.co.out, &err) != MG_OK)
            rc = cli_report(&err);
    }
    methods_free(&ml);
    mg_joint_free(j);
    cli_sets_free(&a.co.sets);
    return rc;
}
