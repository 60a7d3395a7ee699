/* migumi — command-line entry point: dispatch to sub-commands, shared helpers. */
#include "cli.h"

#include <math.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const main_help =
    "migumi — make traditional integral wood joints millable on a 3-axis CNC router\n"
    "\n"
    "usage: migumi COMMAND [ARGS...]\n"
    "       migumi help COMMAND      detailed help for one command\n"
    "       migumi --version\n"
    "\n"
    "Joints are written in MXG (.mxg text, see docs/mxg-language.md) or imported from\n"
    "MiGumi editor projects (.json). Lengths are millimetres.\n"
    "\n"
    "commands:\n"
    "  info FILE           print parts, stock, cuts and assembly states (--json for machines)\n"
    "  import IN.json      convert a MiGumi editor project to .mxg (-o OUT.mxg)\n"
    "  export-json IN.mxg  write a MiGumi editor project (-o OUT.json)\n"
    "  geom OP ...         the exact 2D kernel: open, offset, boolean, info on JSON shapes\n"
    "  mesh FILE           per-part meshes (STL/OBJ/3MF) at a bit radius\n"
    "  render FILE         shaded PNG picture of the joint\n"
    "  slice FILE          SVG cross-section with design, milled profile and mill path\n"
    "  check FILE          millability and coupling (gap/overlap volumes) at a bit radius\n"
    "  baseline FILE       write the MO / ODF / dogbone / T-bone baseline joint\n"
    "  optimize FILE       co-optimise the mill paths: millable and tightly coupled\n"
    "  validate FILE...    check joints at r = 0: connected parts, no overlap, no voids, assembly\n"
    "  simulate FILE GCODE...  cut G-code out of the stock with dexels, compare with the part\n"
    "  bench DIR           every method on every joint: the paper's Table 1, side by side\n"
    "  gallery DIR         render every joint and write docs/joints.md\n"
    "  view FILE           self-contained interactive HTML viewer (-o joint.html)\n"
    "  demo                run the main job on the bundled joint, write results to out/\n"
    "\n"
    "exit codes: 0 ok, 1 failure, 2 usage error, 3 bad input\n"
    "\n"
    "examples:\n"
    "  migumi info joints/koshikake-ari-tsugi.mxg --set w=45\n"
    "  migumi import project.json -o project.mxg --unit-mm 30\n";

typedef struct command {
    const char *name;
    int (*run)(int, char **);
    const char *const *help;
} command;

static const command commands[] = {
    {"info", cmd_info, &help_info},
    {"import", cmd_import, &help_import},
    {"export-json", cmd_export_json, &help_export_json},
    {"geom", cmd_geom, &help_geom},
    {"mesh", cmd_mesh, &help_mesh},
    {"render", cmd_render, &help_render},
    {"slice", cmd_slice, &help_slice},
    {"check", cmd_check, &help_check},
    {"baseline", cmd_baseline, &help_baseline},
    {"optimize", cmd_optimize, &help_optimize},
    {"cam", cmd_cam, &help_cam},
    {"validate", cmd_validate, &help_validate},
    {"simulate", cmd_simulate, &help_simulate},
    {"bench", cmd_bench, &help_bench},
    {"gallery", cmd_gallery, &help_gallery},
    {"demo", cmd_demo, &help_demo},
    {"view", cmd_view, &help_view},
};
#define NCOMMANDS (sizeof commands / sizeof commands[0])

static const command *find_command(const char *name)
{
    for (size_t i = 0; i < NCOMMANDS; i++)
        if (strcmp(commands[i].name, name) == 0)
            return &commands[i];
    return NULL;
}

int cli_exit_code(mg_status s)
{
    switch (s) {
    case MG_OK:
        return EXIT_OK_;
    case MG_ERR_INPUT:
        return EXIT_BADINPUT;
    default:
        return EXIT_FAIL;
    }
}

int cli_report(const mg_error *err)
{
    char line[2048];
    mg_error_format(err, line, sizeof line);
    fprintf(stderr, "%s\n", line);
    return cli_exit_code(err->code);
}

int cli_usage_error(const char *cmd, const char *fmt, ...)
{
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    fprintf(stderr, "migumi %s: %s (see 'migumi help %s')\n", cmd, msg, cmd);
    return EXIT_USAGE;
}

bool cli_parse_double(const char *s, double *out)
{
    if (!s || !*s)
        return false;
    char *end = NULL;
    double v = strtod(s, &end);
    if (!end || *end != '\0' || !isfinite(v))
        return false;
    *out = v;
    return true;
}

bool cli_add_set(cli_sets *s, const char *cmd, const char *arg)
{
    const char *eq = strchr(arg, '=');
    if (!eq || eq == arg || !eq[1]) {
        cli_usage_error(cmd, "--set expects NAME=VALUE, got '%s'", arg);
        return false;
    }
    if (s->n >= sizeof s->items / sizeof s->items[0]) {
        cli_usage_error(cmd, "too many --set options (at most 64)");
        return false;
    }
    /* The name is NUL-terminated in a copy we keep for the process lifetime. */
    size_t nlen = (size_t)(eq - arg);
    char *name = malloc(nlen + 1);
    if (!name)
        return false;
    memcpy(name, arg, nlen);
    name[nlen] = '\0';
    s->items[s->n].name = name;
    s->items[s->n].value = eq + 1;
    s->n++;
    return true;
}

void cli_sets_free(cli_sets *s)
{
    for (size_t i = 0; i < s->n; i++)
        free((char *)s->items[i].name);
    s->n = 0;
}

static bool has_suffix(const char *s, const char *suf)
{
    size_t n = strlen(s), m = strlen(suf);
    return n >= m && strcmp(s + n - m, suf) == 0;
}

int cli_load_joint(const char *path, const cli_sets *sets, mg_joint **out)
{
    mg_error err;
    mg_error_clear(&err);
    mg_status st;
    if (has_suffix(path, ".json") || has_suffix(path, ".JSON")) {
        if (sets && sets->n)
            fprintf(stderr, "%s: warning: --set is ignored for MiGumi JSON input\n", path);
        mg_warnings w = {0};
        st = mg_json_import_file(path, NULL, out, &w, &err);
        for (size_t i = 0; i < w.count; i++)
            fprintf(stderr, "%s: warning: %s\n", path, w.items[i]);
        mg_warnings_free(&w);
    } else {
        st = mg_mxg_load(path, sets ? sets->items : NULL, sets ? sets->n : 0, out, &err);
    }
    if (st != MG_OK)
        return cli_report(&err);
    return EXIT_OK_;
}

static int print_help(const char *name)
{
    const command *c = find_command(name);
    if (!c) {
        fprintf(stderr, "migumi: unknown command '%s' (see 'migumi --help')\n", name);
        return EXIT_USAGE;
    }
    fputs(*c->help, stdout);
    return EXIT_OK_;
}

/* The kernel allocates a few MiB of scratch per offset and frees it when the call
 * returns. By default glibc hands such blocks back to the system and faults them in
 * again on the next call: a quarter of the CPU time of a 2 000-edge opening went to
 * page faults (docs/benchmarks.md, geom2). Keeping freed memory is the application's
 * choice, so it is made here, not in the library. */
static void keep_freed_memory(void)
{
#if defined(__GLIBC__)
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_TRIM_THRESHOLD, 256 << 20);
#endif
}

int main(int argc, char **argv)
{
    keep_freed_memory();
    if (argc < 2) {
        fputs(main_help, stderr);
        return EXIT_USAGE;
    }
    const char *cmd = argv[1];
    if (!strcmp(cmd, "--help") || !strcmp(cmd, "-h")) {
        fputs(main_help, stdout);
        return EXIT_OK_;
    }
    if (!strcmp(cmd, "--version") || !strcmp(cmd, "-V")) {
        printf("migumi %s\n", mg_version());
        return EXIT_OK_;
    }
    if (!strcmp(cmd, "help")) {
        if (argc < 3) {
            fputs(main_help, stdout);
            return EXIT_OK_;
        }
        return print_help(argv[2]);
    }
    const command *c = find_command(cmd);
    if (!c) {
        fprintf(stderr, "migumi: unknown command '%s' (see 'migumi --help')\n", cmd);
        return EXIT_USAGE;
    }
    for (int i = 2; i < argc; i++)
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h"))
            return print_help(cmd);
    return c->run(argc - 1, argv + 1);
}
