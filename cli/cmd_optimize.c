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
    "                       [--clearance C] [--bits R2,R3...] [--allow-end-grain]\n"
    "                       [--max-setups N] [--directions +x,-z,...]\n"
    "                       [--iterations N] [--lr X] [--report REPORT.json]\n"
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
    "flip checks its result: it must assemble (`check --assembly` on the output) and have\n"
    "V < tau (with --clearance: no overlap); when it does not, it tries a relief pass and the\n"
    "smaller bits, and says why it cannot fit. It must also lock where the design does (the\n"
    "interlock check of `check --interlock`, at state 0): when a result fits but a hook\n"
    "smaller than the bit was rounded away, it tries the smaller bits on the cuts of the free\n"
    "part and of the part that held it, and else says which part is free, along which\n"
    "direction, and which cuts the bit cannot follow.\n"
    "A summary table then compares design / MO / ODF / the result on V (overlap + gap), D\n"
    "(deviation from the design), millable and coupled.\n"
    "\n"
    "  -r, --radius R      bit radius in mm (default: the file's tool radius)\n"
    "  -o OUT.mxg          output joint (written atomically)\n"
    "  --init flip|mo|odf  method (default flip, see above)\n"
    "  --no-new-cuts       flip: never add a cut to a part\n"
    "  --refine            flip: then, from a result that fits, the flip method in the other\n"
    "                      sweep orders and without new cuts; a candidate is kept when it\n"
    "                      still fits with a lower D (prints V and D before and after)\n"
    "  --refine-gradient   --refine, and then the gradient losses from the best candidate\n"
    "  --bits R2,R3...     flip: smaller bits (radii in mm) a cut may get when the joint does\n"
    "                      not fit with R (default: the file's `tool radius` list after R)\n"
    "  --allow-end-grain   flip: a new cut direction may face a board's end grain (by default\n"
    "                      none does: the board would be clamped upright)\n"
    "  --max-setups N      flip: no new cut direction on a part that has N setups\n"
    "  --directions LIST   flip: new cut directions only among these (+x -x +y -y +z -z)\n"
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

#define SUMMARY_MEMO_VERTS ((size_t)4 << 20) /* vertices of sections the summary's memo holds */

/* design / MO / ODF / optimised, side by side (stdout). */
static int print_summary(const mg_joint *j, const mg_joint *opt, double r, double clearance, bool fits)
{
    mg_error err;
    mg_error_clear(&err);
    mg_eval *design = NULL;
    if (mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &design, &err) != MG_OK)
        return cli_report(&err);
    /* the four evaluations slice the same design at mostly the same heights (exact: a
     * memo hit is the very section computed before; none without memory) */
    mg_memo *memo = mg_memo_new(SUMMARY_MEMO_VERTS);
    mg_eval_set_memo(design, memo);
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
                   row.millable ? "yes" : "no",
                   m == 3 && clearance > 0.0 ? (fits ? "fit C" : "no") : row.coupled ? "yes" : "no");
        }
        mg_joint_free(model);
        mg_error_clear(&err);
    }
    printf("(r = %.4g mm; volumes in mm^3, exact slice-wise; coupled = V < %g mm^3; every method milled as "
           "written)\n",
           r, MG_TAU_DEFAULT);
    if (clearance > 0.0)
        printf("(fit C: the requested clearance of %g mm: no overlap, assembles; its gap is not a violation)\n",
               clearance);
    mg_eval_free(design);
    mg_memo_free(memo);
    return rc;
}

/* "+x,-z": unit axis directions into dirs (at most 6); false on a bad list */
static bool parse_directions(const char *s, mg_vec3 *dirs, size_t *n)
{
    *n = 0;
    while (*s) {
        if ((s[0] != '+' && s[0] != '-') || !s[1] || *n >= 6)
            return false;
        double sg = s[0] == '+' ? 1.0 : -1.0;
        mg_vec3 d = {0, 0, 0};
        if (s[1] == 'x' || s[1] == 'X')
            d.x = sg;
        else if (s[1] == 'y' || s[1] == 'Y')
            d.y = sg;
        else if (s[1] == 'z' || s[1] == 'Z')
            d.z = sg;
        else
            return false;
        dirs[(*n)++] = d;
        s += 2;
        if (*s == ',' && s[1])
            s++;
        else if (*s)
            return false; /* a trailing comma or junk */
    }
    return *n > 0;
}

/* "1.5875,0.8": positive radii (at most 8) */
static bool parse_bits(const char *s, double *bits, size_t *n)
{
    *n = 0;
    char buf[256];
    snprintf(buf, sizeof buf, "%s", s);
    for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
        if (*n >= 8 || !cli_parse_double(tok, &bits[*n]) || !(bits[*n] > 0.0) || bits[*n] > 1000.0)
            return false;
        (*n)++;
    }
    return *n > 0;
}

/* The fit verdict, setups per part and the bit of every cut (stdout). */
static void print_fit(const mg_joint *j, const mg_joint *out, double r, double clearance,
                      const mg_joint_opt_report *rep)
{
    if (rep->guard_checked)
        printf("joint guard: V gradient %.2f, MO %.2f -> %.2f mm^3 (%zu cut(s) on MO, %zu added cut(s) dropped, "
               "%zu cut(s) on another candidate of the slice stage (%zu of them its air opening; %zu air "
               "opening(s) not millable, left out), %zu evaluations%s)\n",
               rep->guard_V_gradient, rep->guard_V_mo, rep->guard_V, rep->guard_mo_cuts, rep->guard_dropped,
               rep->guard_alt_cuts, rep->guard_air_cuts, rep->guard_air_unmillable, rep->guard_evals, rep->guard_odf ? "; the ODF model, millable as written, kept whole" : "");
    if (!rep->fit_checked)
        return;
    printf("fit: %s (assembles %s, overlap %.2f, gap %.2f, V %.2f, D %.2f mm^3%s%s)\n",
           rep->fits ? (clearance > 0.0 ? "yes, the requested clearance" : "yes") : "NO",
           rep->assembles ? "yes" : "no", rep->fit_overlap, rep->fit_gap, rep->fit_violation, rep->fit_deviation,
           rep->relief ? ", relief pass" : "", rep->bit_changes ? ", smaller bit" : "");
    if (!rep->fits)
        printf("  why: %s\n", rep->fit_reason);
    if (rep->refine_tried)
        printf("refine: V %.2f -> %.2f mm^3, D %.2f -> %.2f mm^3 (%s; %zu candidate(s))\n", rep->refine_V0,
               rep->refine_V1, rep->refine_D0, rep->refine_D1,
               rep->refined ? rep->refine_from : "flip result kept: no candidate fits with a lower D",
               rep->refine_candidates);
    for (size_t k = 0; k < out->nparts; k++) {
        const mg_part *p = &out->parts[k];
        printf("  %s: %zu setup(s) (design %zu):", p->name ? p->name : "?", mg_part_setups(p),
               k < j->nparts ? mg_part_setups(&j->parts[k]) : 0);
        for (size_t c = 0; c < p->ncuts; c++) {
            const mg_cut *cut = &p->cuts[c];
            printf(" %s r=%g%s", cut->name ? cut->name : "cut", mg_cut_radius(out, cut, r),
                   mg_stock_end_grain(&p->stock, cut->frame.n) ? " (end grain)" : "");
        }
        printf("\n");
    }
}

/* Whether the result still locks where the design does (stdout), the optimiser's
 * verdict (mg_joint_opt_report, the interlock check of `check --interlock` at state 0):
 * a feature smaller than the bit can be rounded away while the fit stays tight, and the
 * joint then comes apart in a direction the design blocked. */
static void print_interlock(const mg_joint_opt_report *rep)
{
    if (!rep->lock_checked)
        return;
    if (!rep->design_locks)
        printf("interlock: the design does not lock at state 0 either (migumi check --interlock)\n");
    else if (rep->locks)
        printf("interlock: the result locks at state 0, as the design does\n");
    else
        printf("interlock: DOES NOT LOCK at state 0 (the design does): %s (migumi check --interlock on the "
               "output)\n",
               rep->lock_reason);
}

int cmd_optimize(int argc, char **argv)
{
    const char *in = NULL, *outp = NULL, *report = NULL;
    mg_opt_method method = MG_OPT_FLIP;
    double r = NAN;
    bool quiet = false, summary = true;
    cli_sets sets = {0};
    mg_opt_options o;
    mg_opt_options_default(&o);
    int rc = EXIT_OK_;
    mg_vec3 dirs[6];
    double bits[8];
    bool have_bits = false;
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
            if (!has || !mg_opt_method_parse(argv[i + 1], &method)) {
                cli_sets_free(&sets);
                return cli_usage_error("optimize", "--init expects flip, mo or odf");
            }
            i++;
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
        } else if (!strcmp(a, "--refine")) {
            o.refine = true;
        } else if (!strcmp(a, "--refine-gradient")) {
            o.refine = o.refine_gradient = true;
        } else if (!strcmp(a, "--allow-end-grain")) {
            o.allow_end_grain = true;
        } else if (!strcmp(a, "--no-end-grain")) {
            o.allow_end_grain = false; /* the default, spelt out */
        } else if (!strcmp(a, "--max-setups")) {
            if (!has || !cli_parse_int(argv[++i], 1, 64, &o.max_setups)) {
                cli_sets_free(&sets);
                return cli_usage_error("optimize", "--max-setups expects a whole number 1..64");
            }
        } else if (!strcmp(a, "--directions")) {
            if (!has || !parse_directions(argv[++i], dirs, &o.ndirections)) {
                cli_sets_free(&sets);
                return cli_usage_error("optimize", "--directions expects a list like +x,-z (at most 6)");
            }
            o.directions = dirs;
        } else if (!strcmp(a, "--bits")) {
            if (!has || !parse_bits(argv[++i], bits, &o.nbits)) {
                cli_sets_free(&sets);
                return cli_usage_error("optimize", "--bits expects radii in mm, like 1.5875 or 1.5875,0.8");
            }
            o.bits = bits;
            have_bits = true;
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
    if (!have_bits && j->nbits > 1) { /* the file's `tool radius R, R2, ...` */
        o.bits = j->bits + 1;
        o.nbits = j->nbits - 1;
    }
    progress pr = {isatty(2) != 0, "", now_s()};
    if (!quiet) {
        o.progress = on_progress;
        o.progress_user = &pr;
    }
    mg_error err;
    mg_error_clear(&err);
    mg_joint *out = NULL;
    mg_joint_opt_report rep;
    memset(&rep, 0, sizeof rep);
    double t0 = now_s();
    mg_status st = mg_joint_optimize(j, r, method, &o, &out, &rep, &err);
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
    if (!quiet && method == MG_OPT_FLIP)
        fprintf(stderr, "migumi optimize: flip: %d pass(es), %zu cut update(s), %zu new cut(s) in %.1f s; wrote %s\n",
                rep.flip_passes, rep.flip_grown, rep.flip_new_cuts, secs, outp);
    else if (!quiet)
        fprintf(stderr,
                "migumi optimize: %zu slice(s) (%zu kept at their baseline; %zu baseline(s) ODF, the rest "
                "MO; %zu restarted at the baseline), %zu cut(s) optimised in %.1f s; slice violation (overlap + gap, mm^3) %.3f -> %.3f; "
                "wrote %s\n",
                rep.nslices, rep.nslices_kept_mo, rep.nslices_odf_baseline, rep.nslices_restarted, rep.ncuts_optimised, secs, rep.overlap_before + rep.gap_before,
                rep.overlap_after + rep.gap_after, outp);
    print_fit(j, out, r, o.clearance, &rep);
    print_interlock(&rep);
    if (summary) {
        fflush(stderr);
        int src = print_summary(j, out, r, method == MG_OPT_FLIP ? o.clearance : 0.0, rep.fits);
        if (src != EXIT_OK_)
            rc = src;
    }
    if (report) {
        json_t *root = json_pack(
            "{s:s, s:s, s:f, s:f, s:i, s:f, s:s, s:I, s:I, s:I, s:f, s:f, s:f, s:f, s:f, s:f, s:f,"
            " s:{s:f, s:f, s:f, s:f}}",
            "input", in, "output", outp, "radius_mm", r, "clearance_mm", o.clearance, "iterations", o.iterations,
            "lr_mm", o.lr, "init", mg_opt_method_name(method), "slices", (json_int_t)rep.nslices, "slices_kept_mo", (json_int_t)rep.nslices_kept_mo,
            "cuts_optimised",
            (json_int_t)rep.ncuts_optimised, "seconds", secs, "loss_before", rep.loss_before, "loss_after",
            rep.loss_after, "slice_overlap_before_mm3", rep.overlap_before, "slice_gap_before_mm3", rep.gap_before,
            "slice_overlap_after_mm3", rep.overlap_after, "slice_gap_after_mm3", rep.gap_after, "weights",
            "lambda_s", o.lambda_s, "lambda_p", o.lambda_p, "lambda_occ", o.lambda_occ, "lambda_b", o.lambda_b);
        if (root) {
            json_object_set_new(root, "flip_passes", json_integer(rep.flip_passes));
            json_object_set_new(root, "flip_cut_updates", json_integer((json_int_t)rep.flip_grown));
            json_object_set_new(root, "flip_new_cuts", json_integer((json_int_t)rep.flip_new_cuts));
            if (rep.guard_checked) {
                json_object_set_new(root, "guard_V_gradient_mm3", json_real(rep.guard_V_gradient));
                json_object_set_new(root, "guard_V_mo_mm3", json_real(rep.guard_V_mo));
                json_object_set_new(root, "guard_V_mm3", json_real(rep.guard_V));
                json_object_set_new(root, "guard_mo_cuts", json_integer((json_int_t)rep.guard_mo_cuts));
                json_object_set_new(root, "guard_dropped_cuts", json_integer((json_int_t)rep.guard_dropped));
            }
            if (rep.fit_checked) {
                json_object_set_new(root, "assembles", json_boolean(rep.assembles));
                json_object_set_new(root, "fits", json_boolean(rep.fits));
                json_object_set_new(root, "fit_reason", json_string(rep.fit_reason));
                json_object_set_new(root, "overlap_mm3", json_real(rep.fit_overlap));
                json_object_set_new(root, "gap_mm3", json_real(rep.fit_gap));
                json_object_set_new(root, "violation_mm3", json_real(rep.fit_violation));
                json_object_set_new(root, "deviation_mm3", json_real(rep.fit_deviation));
                json_object_set_new(root, "relief", json_boolean(rep.relief));
                json_object_set_new(root, "bit_changes", json_integer((json_int_t)rep.bit_changes));
                json_object_set_new(root, "new_setups", json_integer((json_int_t)rep.new_setups));
            }
            if (rep.lock_checked) {
                json_object_set_new(root, "design_locks", json_boolean(rep.design_locks));
                json_object_set_new(root, "locks", json_boolean(rep.locks));
                if (rep.design_locks && !rep.locks) {
                    const char *pn = rep.lock_part < out->nparts ? out->parts[rep.lock_part].name : NULL;
                    json_object_set_new(root, "lock_free_part", json_string(pn ? pn : "?"));
                    json_object_set_new(root, "lock_free_direction",
                                        json_pack("[f, f, f]", rep.lock_dir.x, rep.lock_dir.y, rep.lock_dir.z));
                    json_object_set_new(root, "lock_reason", json_string(rep.lock_reason));
                }
            }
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
