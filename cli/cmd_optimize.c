/* migumi optimize — the MiGumi co-optimisation of mill paths (docs/optimize.md). */
#include "cli.h"
#include "migumi/analysis.h"
#include "migumi/optimize.h"

#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

const char *const help_optimize =
    "usage: migumi optimize FILE -r R -o OUT.mxg [--init flip|mo|odf] [--no-new-cuts]\n"
    "                       [--clearance C] [--iterations N] [--lr X] [--report REPORT.json]\n"
    "                       [--set NAME=VALUE]... [--no-summary] [--quiet]\n"
    "\n"
    "Change the mill paths of every cut so that the joint is millable with a bit of radius\n"
    "R and its parts stay tightly coupled (MiGumi, SIGGRAPH Asia 2025). Every output cut is\n"
    "written as dilate(polyarc(g), R): the bit's centre follows g, so it is millable as\n"
    "written. Two methods:\n"
    "  flip (default)  start from MO (every profile opened) and grow each cut, pass after\n"
    "                  pass, to the largest millable region that removes no material only its\n"
    "                  own part holds: no gap ever opens and the overlap only shrinks; where a\n"
    "                  residual remains, try new cuts on the mating part along the same\n"
    "                  direction (from either side). Exact 2D geometry, seconds per joint.\n"
    "  mo | odf        the paper's gradient method: equivalence sets of slices, surface gap +\n"
    "                  mill-path distance + occupancy + boundary losses, AdamW, radius ramp\n"
    "                  from R/2, initialised from MO or ODF.\n"
    "A summary table then compares design / MO / ODF / the result on V (overlap + gap), D\n"
    "(deviation from the design), millable and coupled.\n"
    "\n"
    "  -r, --radius R      bit radius in mm (default: the file's tool radius)\n"
    "  -o OUT.mxg          output joint (written atomically)\n"
    "  --init flip|mo|odf  method (default flip, see above)\n"
    "  --no-new-cuts       flip: never add a cut to a part\n"
    "  --clearance C       fit allowance in mm (default 0 = press fit): flip opens a gap of\n"
    "                      about C at every interface a cut can reach; mo/odf add C to the\n"
    "                      target mill-path distance\n"
    "  --iterations N      mo/odf: AdamW iterations per slice (default 250)\n"
    "  --lr X              mo/odf: coordinate learning rate in mm (default 0.09 = 0.003 x 30 mm)\n"
    "  --report FILE.json  write the losses and slice violation areas as JSON\n"
    "  --set NAME=VALUE    override a `param` of the file\n"
    "  --no-summary        skip the comparison table (it evaluates MO and ODF too)\n"
    "  --quiet             no progress on stderr\n"
    "\n"
    "example: migumi optimize joints/koshikake-ari-tsugi.mxg -r 3.175 -o out.mxg\n";

typedef struct progress {
    bool tty;
    char last_stage[96];
    double t0;
} progress;

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void on_progress(void *user, const char *stage, int iter, int total, double loss)
{
    progress *p = user;
    if (!p->tty) {
        if (strcmp(stage, p->last_stage) != 0) {
            fprintf(stderr, "migumi optimize: %s\n", stage);
            snprintf(p->last_stage, sizeof p->last_stage, "%s", stage);
        }
        return;
    }
    if (iter % 5 != 0 && iter != total)
        return;
    int width = 30, filled = total > 0 ? (int)((double)width * iter / total) : width;
    char bar[64];
    for (int k = 0; k < width; k++)
        bar[k] = k < filled ? '#' : '.';
    bar[width] = '\0';
    fprintf(stderr, "\r%-32s [%s] %3d/%d  loss %.5g  %.0fs   ", stage, bar, iter, total, loss, now_s() - p->t0);
    if (iter == total)
        fputc('\n', stderr);
    fflush(stderr);
}

/* design / MO / ODF / optimised, side by side (stdout). */
static int print_summary(const mg_joint *j, const mg_joint *opt, double r)
{
    mg_error err;
    mg_error_clear(&err);
    mg_eval *design = NULL;
    if (mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &design, &err) != MG_OK)
        return cli_report(&err);
    static const char *const names[4] = {"design", "mo", "odf", "optimised"};
    static const mg_method meth[3] = {MG_METHOD_DESIGN, MG_METHOD_MO, MG_METHOD_ODF};
    printf("%-10s %12s %12s %12s %12s  %-8s %-7s\n", "method", "overlap", "gap", "V", "D", "millable", "coupled");
    int rc = EXIT_OK_;
    for (int m = 0; m < 4; m++) {
        mg_joint *model = NULL;
        mg_status st = MG_OK;
        if (m < 3)
            st = mg_baseline(j, meth[m], r, &model, &err);
        mg_model_eval row;
        mg_coupling_opts co = mg_coupling_opts_default(); co.voxels = 32; /* the voxel figures are not printed; the exact ones are */
        if (!st)
            st = mg_evaluate_model(m < 3 ? model : opt, design, r, &co, true, &row, &err);
        if (st) {
            char msg[512];
            mg_error_format(&err, msg, sizeof msg);
            printf("%-10s (not evaluated: %s)\n", names[m], msg);
            rc = EXIT_FAIL;
        } else {
            printf("%-10s %12.2f %12.2f %12.2f %12.2f  %-8s %-7s\n", names[m], row.overlap, row.gap, row.violation,
                   row.deviation,
                   row.millable ? "yes" : "no", row.coupled ? "yes" : "no");
        }
        mg_joint_free(model);
        mg_error_clear(&err);
    }
    printf("(r = %.4g mm; volumes in mm^3, exact slice-wise; coupled = V < %g mm^3; every method milled as "
           "written)\n",
           r, MG_TAU_DEFAULT);
    mg_eval_free(design);
    return rc;
}

int cmd_optimize(int argc, char **argv)
{
    const char *in = NULL, *outp = NULL, *report = NULL, *init = "flip";
    double r = NAN;
    bool quiet = false, summary = true;
    cli_sets sets = {0};
    mg_opt_options o;
    mg_opt_options_default(&o);
    int rc = EXIT_OK_;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        bool has = i + 1 < argc;
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
            fputs(help_optimize, stdout);
            cli_sets_free(&sets);
            return EXIT_OK_;
        } else if (!strcmp(a, "-r") || !strcmp(a, "--radius")) {
            if (!has || !cli_parse_radius(argv[++i], &r) || !(r > 0.0)) {
                cli_sets_free(&sets);
                return cli_usage_error("optimize", "-r expects a radius in (0, %g] mm", MG_MAX_RADIUS);
            }
        } else if (!strcmp(a, "-o") || !strcmp(a, "--output")) {
            if (!has) {
                cli_sets_free(&sets);
                return cli_usage_error("optimize", "-o expects a file name");
            }
            outp = argv[++i];
        } else if (!strcmp(a, "--clearance")) {
            if (!has || !cli_parse_double(argv[++i], &o.clearance) || o.clearance < 0.0) {
                cli_sets_free(&sets);
                return cli_usage_error("optimize", "--clearance expects a number >= 0 (mm)");
            }
        } else if (!strcmp(a, "--iterations")) {
            double v;
            if (!has || !cli_parse_double(argv[++i], &v) || v < 0 || v > CLI_MAX_ITERATIONS || v != floor(v)) {
                cli_sets_free(&sets);
                return cli_usage_error("optimize", "--iterations expects a whole number in [0, %d]",
                                       CLI_MAX_ITERATIONS);
            }
            o.iterations = (int)v;
        } else if (!strcmp(a, "--lr")) {
            if (!has || !cli_parse_double(argv[++i], &o.lr) || !(o.lr > 0.0)) {
                cli_sets_free(&sets);
                return cli_usage_error("optimize", "--lr expects a positive number (mm)");
            }
        } else if (!strcmp(a, "--init")) {
            if (!has || (strcmp(argv[i + 1], "mo") && strcmp(argv[i + 1], "odf") && strcmp(argv[i + 1], "flip"))) {
                cli_sets_free(&sets);
                return cli_usage_error("optimize", "--init expects flip, mo or odf");
            }
            init = argv[++i];
        } else if (!strcmp(a, "--report")) {
            if (!has) {
                cli_sets_free(&sets);
                return cli_usage_error("optimize", "--report expects a file name");
            }
            report = argv[++i];
        } else if (!strcmp(a, "--set")) {
            if (!has || !cli_add_set(&sets, "optimize", argv[++i])) {
                cli_sets_free(&sets);
                return EXIT_USAGE;
            }
        } else if (!strcmp(a, "--quiet") || !strcmp(a, "-q")) {
            quiet = true;
        } else if (!strcmp(a, "--no-summary")) {
            summary = false;
        } else if (!strcmp(a, "--no-new-cuts")) {
            o.no_new_cuts = true;
        } else if (a[0] == '-' && a[1]) {
            cli_sets_free(&sets);
            return cli_usage_error("optimize", "unknown option '%s'", a);
        } else if (!in) {
            in = a;
        } else {
            cli_sets_free(&sets);
            return cli_usage_error("optimize", "more than one input file");
        }
    }
    if (!in || !outp) {
        cli_sets_free(&sets);
        return cli_usage_error("optimize", "needs FILE and -o OUT.mxg");
    }
    if (cli_check_output("optimize", in, outp) != EXIT_OK_ || cli_check_output("optimize", in, report) != EXIT_OK_) {
        cli_sets_free(&sets);
        return EXIT_USAGE;
    }
    mg_joint *j = NULL;
    rc = cli_load_joint(in, &sets, &j);
    if (rc != EXIT_OK_) {
        cli_sets_free(&sets);
        return rc;
    }
    if (isnan(r))
        r = j->tool_radius;
    progress pr = {isatty(2) != 0, "", now_s()};
    if (!quiet) {
        o.progress = on_progress;
        o.progress_user = &pr;
    }
    mg_error err;
    mg_error_clear(&err);
    mg_joint *out = NULL;
    mg_joint_opt_report rep;
    double t0 = now_s();
    mg_status st = mg_joint_optimize(j, r, init, &o, &out, &rep, &err);
    double secs = now_s() - t0;
    if (st != MG_OK) {
        rc = cli_report(&err);
        goto done;
    }
    st = mg_mxg_save(out, outp, &err);
    if (st != MG_OK) {
        rc = cli_report(&err);
        goto done;
    }
    if (!quiet && !strcmp(init, "flip"))
        fprintf(stderr, "migumi optimize: flip: %d pass(es), %zu cut update(s), %zu new cut(s) in %.1f s; wrote %s\n",
                rep.flip_passes, rep.flip_grown, rep.flip_new_cuts, secs, outp);
    else if (!quiet)
        fprintf(stderr,
                "migumi optimize: %zu slice(s) (%zu kept at MO), %zu cut(s) optimised in %.1f s; slice "
                "violation (overlap + gap, mm^3) %.3f -> %.3f; wrote %s\n",
                rep.nslices, rep.nslices_kept_mo, rep.ncuts_optimised, secs, rep.overlap_before + rep.gap_before,
                rep.overlap_after + rep.gap_after, outp);
    if (summary) {
        fflush(stderr);
        int src = print_summary(j, out, r);
        if (src != EXIT_OK_)
            rc = src;
    }
    if (report) {
        json_t *root = json_pack(
            "{s:s, s:s, s:f, s:f, s:i, s:f, s:s, s:I, s:I, s:I, s:f, s:f, s:f, s:f, s:f, s:f, s:f,"
            " s:{s:f, s:f, s:f, s:f}}",
            "input", in, "output", outp, "radius_mm", r, "clearance_mm", o.clearance, "iterations", o.iterations,
            "lr_mm", o.lr, "init", init, "slices", (json_int_t)rep.nslices, "slices_kept_mo", (json_int_t)rep.nslices_kept_mo,
            "cuts_optimised",
            (json_int_t)rep.ncuts_optimised, "seconds", secs, "loss_before", rep.loss_before, "loss_after",
            rep.loss_after, "slice_overlap_before_mm3", rep.overlap_before, "slice_gap_before_mm3", rep.gap_before,
            "slice_overlap_after_mm3", rep.overlap_after, "slice_gap_after_mm3", rep.gap_after, "weights",
            "lambda_s", o.lambda_s, "lambda_p", o.lambda_p, "lambda_occ", o.lambda_occ, "lambda_b", o.lambda_b);
        if (root) {
            json_object_set_new(root, "flip_passes", json_integer(rep.flip_passes));
            json_object_set_new(root, "flip_cut_updates", json_integer((json_int_t)rep.flip_grown));
            json_object_set_new(root, "flip_new_cuts", json_integer((json_int_t)rep.flip_new_cuts));
        }
        char *text = root ? json_dumps(root, JSON_INDENT(2) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(17)) : NULL;
        json_decref(root);
        if (!text) {
            fprintf(stderr, "migumi optimize: out of memory\n");
            rc = EXIT_FAIL;
            goto done;
        }
        size_t tl = strlen(text);
        char *t2 = realloc(text, tl + 2);
        if (t2) {
            text = t2;
            text[tl++] = '\n';
            text[tl] = '\0';
        }
        st = mg_write_file_atomic(report, text, tl, &err);
        free(text);
        if (st != MG_OK) {
            rc = cli_report(&err);
            goto done;
        }
    }
done:
    mg_joint_free(out);
    mg_joint_free(j);
    cli_sets_free(&sets);
    return rc;
}
