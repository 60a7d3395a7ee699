/* The migumi command: shared helpers for the sub-command files (cli/cmd_*.c).
 * The CLI only parses arguments, calls libmigumi and prints. */
#ifndef MIGUMI_CLI_H
#define MIGUMI_CLI_H

#include "migumi/common.h"
#include "migumi/mxg.h"

/* Documented maxima of the options whose cost grows with their value (docs/cli.md,
 * docs/reliability.md): each bounds time and memory, and a combination past its budget is
 * refused before any work starts. */
#define CLI_MAX_RESOLUTION 512        /* mesh/render --resolution */
#define CLI_MAX_IMAGE_SIDE 4096       /* render --size W or H */
#define CLI_MAX_IMAGE_PIXELS 8388608L /* render --size W * H (4096 x 2048) */
#define CLI_MAX_VOXELS 1024           /* check --voxels */
#define CLI_MAX_VOXEL_SAMPLES 8       /* check --voxel-samples */
#define CLI_VOXEL_BUDGET 1024L        /* check: voxels * voxel-samples (the voxel pass costs
                                       * (voxels * samples)^3 sample points, here 8 x the
                                       * default 256 * 2; memory grows as voxels^2) */
#define CLI_MAX_ITERATIONS 100000     /* optimize/bench --iterations (400 x the default) */

/* Exit codes. */
enum { EXIT_OK_ = 0, EXIT_FAIL = 1, EXIT_USAGE = 2, EXIT_BADINPUT = 3 };

/* Print err as one line on stderr; return the exit code for its status. */
int cli_report(const mg_error *err);
/* Exit code for a status (MG_ERR_INPUT -> 3, others -> 1). */
int cli_exit_code(mg_status s);
/* Print "migumi CMD: MSG" and a hint to stderr; returns EXIT_USAGE. */
int cli_usage_error(const char *cmd, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Collected --set NAME=VALUE overrides. */
typedef struct cli_sets {
    mg_override items[64];
    size_t n;
} cli_sets;
/* Parse one "NAME=VALUE" into sets; returns false (and prints) on a malformed one. */
bool cli_add_set(cli_sets *s, const char *cmd, const char *arg);
void cli_sets_free(cli_sets *s);

/* Load a joint from .mxg (default) or MiGumi .json (by extension), printing warnings.
 * Returns EXIT_OK_ or the exit code after printing the error. */
int cli_load_joint(const char *path, const cli_sets *sets, mg_joint **out);

/* Parse a number argument strictly (whole string, finite). */
bool cli_parse_double(const char *s, double *out);

/* Parse a bit radius in [0, MG_MAX_RADIUS] mm strictly. */
bool cli_parse_radius(const char *s, double *out);

/* Parse an integer argument in [lo, hi] strictly (see cli_parse_double). */
bool cli_parse_int(const char *s, int lo, int hi, int *out);

/* Take a as the one positional argument *slot (what: "FILE", "DIR"); reject an unknown
 * option or a second one. Returns EXIT_OK_ or EXIT_USAGE after printing. */
int cli_take_arg(const char *cmd, const char *a, const char **slot, const char *what);

/* Whether a is --set or --set=NAME=VALUE. */
bool cli_is_set_opt(const char *a);
/* Take argv[*i] (--set NAME=VALUE or --set=NAME=VALUE) into sets, advancing *i past a
 * separate value. Returns EXIT_OK_ or EXIT_USAGE after printing. */
int cli_set_opt(const char *cmd, int argc, char **argv, int *i, cli_sets *sets);

/* Options shared by the commands that build a solid from one FILE (mesh, render, slice). */
typedef struct cli_solid_opts {
    const char *file, *out;
    double radius, key; /* radius NAN: the joint's tool radius */
    bool have_state;
    cli_sets sets;
} cli_solid_opts;
/* Take argv[*i] as -r, --state, -o, --set, FILE, or reject it as unknown; call it after
 * the command's own options. Advances *i past a value. Returns EXIT_OK_ or EXIT_USAGE
 * after printing; out_what names -o's value in the message ("a file name"). */
int cli_solid_opt(const char *cmd, int argc, char **argv, int *i, cli_solid_opts *o,
                  const char *out_what);
/* After parsing: FILE and -o OUT_NAME given? EXIT_OK_ or EXIT_USAGE after printing. */
int cli_solid_opts_check(const char *cmd, const cli_solid_opts *o, const char *out_name);
/* EXIT_USAGE (after printing) when out names the same file as in (also through a link),
 * else EXIT_OK_. */
int cli_check_output(const char *cmd, const char *in, const char *out);
/* Whether state key is 0 (assembled) or one of j's assembly states. */
bool cli_has_state(const mg_joint *j, double key);

/* Sub-commands: each gets argv starting at the sub-command name. */
int cmd_info(int argc, char **argv);
int cmd_import(int argc, char **argv);
int cmd_export_json(int argc, char **argv);
int cmd_geom(int argc, char **argv);
int cmd_mesh(int argc, char **argv);
int cmd_render(int argc, char **argv);
int cmd_slice(int argc, char **argv);
int cmd_demo(int argc, char **argv);
int cmd_check(int argc, char **argv);
int cmd_baseline(int argc, char **argv);
int cmd_optimize(int argc, char **argv);
int cmd_bench(int argc, char **argv);
int cmd_gallery(int argc, char **argv);
int cmd_validate(int argc, char **argv);
int cmd_simulate(int argc, char **argv);
int cmd_cam(int argc, char **argv);
int cmd_view(int argc, char **argv);

/* Per-command help text printed by `migumi help CMD` and `migumi CMD --help`. */
extern const char *const help_info, *const help_import, *const help_export_json,
    *const help_geom, *const help_mesh, *const help_render, *const help_slice, *const help_demo,
    *const help_check, *const help_baseline, *const help_optimize, *const help_bench,
    *const help_gallery, *const help_validate, *const help_simulate, *const help_cam,
    *const help_view;

#endif
