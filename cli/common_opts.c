/* Options shared by the commands that build a solid from one FILE (mesh, render, slice). */
#include "cli.h"

#include <math.h>
#include <string.h>
#include <sys/stat.h>

bool cli_parse_radius(const char *s, double *out)
{
    double r;
    if (!cli_parse_double(s, &r) || !(r >= 0 && r <= MG_MAX_RADIUS))
        return false;
    *out = r;
    return true;
}

bool cli_parse_int(const char *s, int lo, int hi, int *out)
{
    double v;
    if (!cli_parse_double(s, &v) || v < lo || v > hi || v != floor(v))
        return false;
    *out = (int)v;
    return true;
}

int cli_take_arg(const char *cmd, const char *a, const char **slot, const char *what)
{
    if (a[0] == '-' && a[1])
        return cli_usage_error(cmd, "unknown option '%s'", a);
    if (*slot)
        return cli_usage_error(cmd, "more than one %s given", what);
    *slot = a;
    return EXIT_OK_;
}

bool cli_is_set_opt(const char *a)
{
    return !strcmp(a, "--set") || !strncmp(a, "--set=", 6);
}

int cli_set_opt(const char *cmd, int argc, char **argv, int *i, cli_sets *sets)
{
    const char *a = argv[*i];
    if (a[5] == '=')
        return cli_add_set(sets, cmd, a + 6) ? EXIT_OK_ : EXIT_USAGE;
    if (*i + 1 >= argc)
        return cli_usage_error(cmd, "--set needs NAME=VALUE");
    return cli_add_set(sets, cmd, argv[++*i]) ? EXIT_OK_ : EXIT_USAGE;
}

int cli_solid_opt(const char *cmd, int argc, char **argv, int *i, cli_solid_opts *o,
                  const char *out_what)
{
    const char *a = argv[*i];
    bool has = *i + 1 < argc;
    if (!strcmp(a, "-r") || !strcmp(a, "--radius")) {
        if (!has || !cli_parse_radius(argv[++*i], &o->radius))
            return cli_usage_error(cmd, "%s needs a radius in [0, %g] mm", a, MG_MAX_RADIUS);
    } else if (!strcmp(a, "--state")) {
        if (!has || !cli_parse_double(argv[++*i], &o->key) || o->key < 0)
            return cli_usage_error(cmd, "--state needs a state key >= 0");
        o->have_state = true;
    } else if (!strcmp(a, "-o") || !strcmp(a, "--output")) {
        if (!has)
            return cli_usage_error(cmd, "-o needs %s", out_what);
        o->out = argv[++*i];
    } else if (cli_is_set_opt(a)) {
        return cli_set_opt(cmd, argc, argv, i, &o->sets);
    } else {
        return cli_take_arg(cmd, a, &o->file, "FILE");
    }
    return EXIT_OK_;
}

int cli_solid_opts_check(const char *cmd, const cli_solid_opts *o, const char *out_name)
{
    if (!o->file)
        return cli_usage_error(cmd, "missing FILE");
    if (!o->out)
        return cli_usage_error(cmd, "missing -o %s", out_name);
    return cli_check_output(cmd, o->file, o->out);
}

int cli_check_output(const char *cmd, const char *in, const char *out)
{
    struct stat si, so;
    if (!in || !out || stat(in, &si) != 0 || stat(out, &so) != 0)
        return EXIT_OK_; /* an output that does not exist yet cannot be the input */
    if (si.st_dev == so.st_dev && si.st_ino == so.st_ino)
        return cli_usage_error(cmd, "-o %s is the input file; write the output elsewhere", out);
    return EXIT_OK_;
}

bool cli_has_state(const mg_joint *j, double key)
{
    bool found = key == 0;
    for (size_t k = 0; k < j->nstates; k++)
        found |= j->states[k].key == key;
    return found;
}

