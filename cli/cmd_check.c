/* migumi check / baseline: millability and coupling analysis, and the baselines
 * MO, ODF, dogbone and T-bone (docs/analysis.md). */
#include "cli.h"

#include "migumi/analysis.h"

#include <jansson.h>
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *const help_check =
    "usage: migumi check FILE [-r R] [--method design|mo|odf|dogbone|tbone] [--state K]\n"
    "                    [--tau T] [--eps E] [--voxels N] [--voxel-samples K] [--exact] [--no-air]\n"
    "                    [--fail-on any|millable|coupled|none] [--set NAME=VALUE]... [--json]\n"
    "\n"
    "Millability and coupling of a joint at bit radius R (default: the file's tool radius).\n"
    "FILE is taken as the MXG_0 design. With --method design the file is evaluated as\n"
    "written with the MXG_r semantics (every cut removes open(profile ∪ air, r) within its\n"
    "stock: the bit may run through the air around the stock); the other\n"
    "methods first build that baseline (as `migumi baseline` does) and evaluate its cuts\n"
    "exactly as written. Reports, per cut, whether it is millable (Proposition 1.1:\n"
    "Hausdorff distance of the removed region to its opening <= E, default 0.01 mm) and\n"
    "where its worst deviation is; per pair of parts the overlap and gap volumes; the\n"
    "totals V = overlap + gap, the design deviation D = sum vol(part_r xor part_0), and\n"
    "coupled = V < T (default 135 mm^3). Volumes come from exact slice-wise integration\n"
    "and, for comparison, from a voxel grid of N cells (default 256) across the joint's\n"
    "smallest extent.\n"
    "\n"
    "  -r R            bit radius in mm\n"
    "  --method M      design (default), mo, odf, dogbone or tbone\n"
    "  --state K       assembly state key (default 0, assembled)\n"
    "  --tau T         coupling threshold in mm^3 (default 135)\n"
    "  --eps E         millability threshold in mm (default 0.01)\n"
    "  --voxels N      voxel cells across the smallest extent (default 256, at most 1024;\n"
    "                  N * K at most 1024: the cost grows as (N * K)^3)\n"
    "  --voxel-samples K  sample points per voxel and axis: K^3 stratified points give\n"
    "                  each voxel its occupied fraction (default 2); 1 = the paper's\n"
    "                  cell-centre protocol\n"
    "  --exact         (design) evaluate the cuts as written, without opening\n"
    "  --no-air        (design) open each profile as drawn, without the air around the\n"
    "                  stock (the paper's MO; docs/analysis.md, \"Air is free\")\n"
    "  --set NAME=VALUE  override a `param` of the file\n"
    "  --json          machine-readable output (docs/analysis.md)\n"
    "  --fail-on W     exit 1 when the report says NOT millable (millable), not coupled\n"
    "                  (coupled), either (any, the default) or never (none)\n"
    "  --assembly      instead: check that the assembly states take the design (r = 0)\n"
    "                  apart without any part passing through another (exit 1 if not)\n"
    "  --interlock     instead: at state K of the design (r = 0), the directions each part\n"
    "                  can move 0.5 and 2 mm without overlap; exit 1 unless every part is\n"
    "                  free only along its assembly path (docs/analysis.md)\n"
    "\n"
    "exit status: 0 the joint passes, 1 it fails the --fail-on test (or --assembly),\n"
    "2 usage error, 3 bad input\n"
    "\n"
    "example: migumi check joints/koshikake-ari-tsugi.mxg -r 3.175 --method odf --json\n"
    "         migumi check --assembly joints/kanawa-tsugi.mxg\n"
    "         migumi check --interlock joints/kanawa-tsugi.mxg --state 1\n";

const char *const help_baseline =
    "usage: migumi baseline FILE -r R --method mo|odf|dogbone|tbone -o OUT.mxg [--set NAME=VALUE]...\n"
    "\n"
    "Build a baseline joint from the MXG_0 design FILE at bit radius R and write it as\n"
    "MXG text. mo: every cut profile becomes open(profile, R). odf: mo, then each cut's\n"
    "residual profile - open(profile, R) is added as an extra cut (same plane and depth)\n"
    "to every mating part it lies in. dogbone / tbone: a disk of radius R is added at\n"
    "every convex corner the opening would round (on the corner's bisector / pushed\n"
    "along the longer adjacent edge). The output's extra cuts are meant to be milled as\n"
    "written: check it with `migumi check OUT.mxg -r R --exact`.\n"
    "\n"
    "  -r R          bit radius in mm (default: the file's tool radius)\n"
    "  --method M    mo, odf, dogbone or tbone\n"
    "  -o OUT.mxg    output file (written atomically)\n";

typedef struct check_args {
    const char *file, *out;
    double radius, key, tau, eps;
    int voxels, voxel_samples;
    bool fail_millable, fail_coupled; /* --fail-on */
    mg_method method;
    bool json, exact, no_air, have_method, assembly, interlock;
    cli_sets sets;
} check_args;

static int parse_args(const char *cmd, int argc, char **argv, check_args *a, bool baseline)
{
    memset(a, 0, sizeof *a);
    a->radius = NAN;
    a->method = MG_METHOD_DESIGN;
    a->fail_millable = a->fail_coupled = true;
    for (int i = 1; i < argc; i++) {
        const char *s = argv[i];
        const char *val = NULL;
        bool takes = !strcmp(s, "-r") || !strcmp(s, "--radius") || !strcmp(s, "--method") ||
                     !strcmp(s, "--state") || !strcmp(s, "--tau") || !strcmp(s, "--eps") ||
                     !strcmp(s, "--voxels") || !strcmp(s, "--voxel-samples") || !strcmp(s, "--set") || !strcmp(s, "-o") ||
                     !strcmp(s, "--fail-on");
        if (takes) {
            if (i + 1 >= argc)
                return cli_usage_error(cmd, "%s needs a value", s);
            val = argv[++i];
        }
        if (!strcmp(s, "-r") || !strcmp(s, "--radius")) {
            if (!cli_parse_radius(val, &a->radius))
                return cli_usage_error(cmd, "bad radius '%s' (it must be in [0, %g] mm)", val, MG_MAX_RADIUS);
        } else if (!strcmp(s, "--method")) {
            if (!mg_method_parse(val, &a->method))
                return cli_usage_error(cmd, "unknown method '%s' (design, mo, odf, dogbone, tbone)", val);
            a->have_method = true;
        } else if (!strcmp(s, "--state") && !baseline) {
            if (!cli_parse_double(val, &a->key) || a->key < 0)
                return cli_usage_error(cmd, "bad state '%s'", val);
        } else if (!strcmp(s, "--tau") && !baseline) {
            if (!cli_parse_double(val, &a->tau) || !(a->tau > 0))
                return cli_usage_error(cmd, "bad --tau '%s'", val);
        } else if (!strcmp(s, "--eps") && !baseline) {
            if (!cli_parse_double(val, &a->eps) || !(a->eps > 0))
                return cli_usage_error(cmd, "bad --eps '%s'", val);
        } else if (!strcmp(s, "--voxels") && !baseline) {
            if (!cli_parse_int(val, 4, CLI_MAX_VOXELS, &a->voxels))
                return cli_usage_error(cmd, "bad --voxels '%s' (an integer 4..%d)", val, CLI_MAX_VOXELS);
        } else if (!strcmp(s, "--voxel-samples") && !baseline) {
            if (!cli_parse_int(val, 1, CLI_MAX_VOXEL_SAMPLES, &a->voxel_samples))
                return cli_usage_error(cmd, "bad --voxel-samples '%s' (an integer 1..%d)", val,
                                       CLI_MAX_VOXEL_SAMPLES);
        } else if (!strcmp(s, "--fail-on") && !baseline) {
            bool any = !strcmp(val, "any"), mil = !strcmp(val, "millable"), cou = !strcmp(val, "coupled");
            if (!any && !mil && !cou && strcmp(val, "none"))
                return cli_usage_error(cmd, "--fail-on needs any, millable, coupled or none (got '%s')", val);
            a->fail_millable = any || mil;
            a->fail_coupled = any || cou;
        } else if (!strcmp(s, "--set")) {
            if (!cli_add_set(&a->sets, cmd, val))
                return EXIT_USAGE;
        } else if (!strncmp(s, "--set=", 6)) {
            if (!cli_add_set(&a->sets, cmd, s + 6))
                return EXIT_USAGE;
        } else if (!strcmp(s, "-o") && baseline) {
            a->out = val;
        } else if (!strcmp(s, "--json") && !baseline) {
            a->json = true;
        } else if (!strcmp(s, "--exact") && !baseline) {
            a->exact = true;
        } else if (!strcmp(s, "--no-air") && !baseline) {
            a->no_air = true;
        } else if (!strcmp(s, "--assembly") && !baseline) {
            a->assembly = true;
        } else if (!strcmp(s, "--interlock") && !baseline) {
            a->interlock = true;
        } else {
            int rc = cli_take_arg(cmd, s, &a->file, "FILE");
            if (rc != EXIT_OK_)
                return rc;
        }
    }
    if (!a->file)
        return cli_usage_error(cmd, "missing FILE");
    long nv = a->voxels ? a->voxels : MG_VOXELS_DEFAULT;
    long ns = a->voxel_samples ? a->voxel_samples : MG_VOXEL_SAMPLES_DEFAULT;
    if (nv * ns > CLI_VOXEL_BUDGET)
        return cli_usage_error(cmd,
                               "--voxels %ld with --voxel-samples %ld: voxels * samples = %ld, more "
                               "than the budget of %ld (e.g. --voxels 512 --voxel-samples 2)",
                               nv, ns, nv * ns, CLI_VOXEL_BUDGET);
    if (baseline) {
        if (!a->have_method || a->method == MG_METHOD_DESIGN)
            return cli_usage_error(cmd, "--method mo|odf|dogbone|tbone is required");
        if (!a->out)
            return cli_usage_error(cmd, "missing -o OUT.mxg");
        return cli_check_output(cmd, a->file, a->out);
    }
    return EXIT_OK_;
}

static double clean(double v)
{
    return fabs(v) < 1e-9 ? 0.0 : v;
}

static const char *part_name(const mg_joint *j, size_t i)
{
    return j->parts[i].name ? j->parts[i].name : "?";
}

static json_t *jvec(mg_vec3 v)
{
    return json_pack("[f,f,f]", clean(v.x), clean(v.y), clean(v.z));
}

static void print_json(const check_args *a, const mg_joint *model, double radius, const mg_mill_report *m,
                       const mg_coupling *c, double secs)
{
    json_t *root = json_object();
    json_object_set_new(root, "file", json_string(a->file));
    json_object_set_new(root, "radius_mm", json_real(radius));
    json_object_set_new(root, "method", json_string(mg_method_name(a->method)));
    json_object_set_new(root, "exact", json_boolean(a->method != MG_METHOD_DESIGN || a->exact));
    json_object_set_new(root, "air_free", json_boolean(a->method == MG_METHOD_DESIGN && !a->exact && !a->no_air));
    json_object_set_new(root, "state", json_real(a->key));
    json_object_set_new(root, "eps_mm", json_real(m->eps));
    json_object_set_new(root, "millable", json_boolean(m->millable));
    json_t *cuts = json_array();
    for (size_t k = 0; k < m->ncuts; k++) {
        const mg_cut_mill *cm = &m->cuts[k];
        const mg_cut *cut = &model->parts[cm->part].cuts[cm->cut];
        json_t *o = json_object();
        json_object_set_new(o, "part", json_string(part_name(model, cm->part)));
        json_object_set_new(o, "cut", json_string(cut->name ? cut->name : "?"));
        json_object_set_new(o, "millable", json_boolean(cm->millable));
        json_object_set_new(o, "nesting", json_boolean(cm->nesting));
        json_object_set_new(o, "max_deviation_mm", json_real(clean(cm->max_deviation)));
        json_object_set_new(o, "where", cm->max_deviation > 0 ? jvec(cm->where) : json_null());
        json_object_set_new(o, "radius_mm", json_real(cm->radius));
        json_array_append_new(cuts, o);
    }
    json_object_set_new(root, "cuts", cuts);
    json_t *pairs = json_array();
    for (size_t k = 0; k < c->npairs; k++) {
        const mg_pair_metrics *p = &c->pairs[k];
        json_t *o = json_object();
        json_object_set_new(o, "a", json_string(part_name(model, p->a)));
        json_object_set_new(o, "b", json_string(part_name(model, p->b)));
        json_object_set_new(o, "mating", json_boolean(p->mating));
        json_object_set_new(o, "overlap_mm3", json_real(clean(p->overlap)));
        json_object_set_new(o, "gap_mm3", json_real(clean(p->gap)));
        json_object_set_new(o, "voxel_overlap_mm3", json_real(clean(p->voxel_overlap)));
        json_object_set_new(o, "voxel_gap_mm3", json_real(clean(p->voxel_gap)));
        json_array_append_new(pairs, o);
    }
    json_object_set_new(root, "pairs", pairs);
    json_t *setups = json_object(); /* setups per part: distinct cut directions */
    for (size_t k = 0; k < model->nparts; k++)
        json_object_set_new(setups, part_name(model, k), json_integer((json_int_t)mg_part_setups(&model->parts[k])));
    json_object_set_new(root, "setups", setups);
    json_object_set_new(root, "overlap_mm3", json_real(clean(c->overlap)));
    json_object_set_new(root, "gap_mm3", json_real(clean(c->gap)));
    json_object_set_new(root, "violation_mm3", json_real(clean(c->violation)));
    json_object_set_new(root, "deviation_mm3", json_real(clean(c->deviation)));
    json_object_set_new(root, "violation_boundary_mm2", json_real(clean(c->violation_area)));
    json_object_set_new(root, "tau_mm3", json_real(c->tau));
    json_object_set_new(root, "coupled", json_boolean(c->coupled));
    json_t *vox = json_object();
    json_object_set_new(vox, "cell_mm", json_real(c->voxel_cell));
    json_object_set_new(vox, "samples", json_integer(c->voxel_samples));
    json_object_set_new(vox, "grid", json_pack("[i,i,i]", c->grid[0], c->grid[1], c->grid[2]));
    json_object_set_new(vox, "overlap_mm3", json_real(clean(c->voxel_overlap)));
    json_object_set_new(vox, "gap_mm3", json_real(clean(c->voxel_gap)));
    json_object_set_new(vox, "violation_mm3", json_real(clean(c->voxel_violation)));
    json_object_set_new(vox, "deviation_mm3", json_real(clean(c->voxel_deviation)));
    json_object_set_new(vox, "coupled", json_boolean(c->voxel_violation < c->tau));
    json_object_set_new(root, "voxel", vox);
    json_t *om = json_object();
    bool have_omega = c->omega_lo.x <= c->omega_hi.x;
    json_object_set_new(om, "lo", have_omega ? jvec(c->omega_lo) : json_null());
    json_object_set_new(om, "hi", have_omega ? jvec(c->omega_hi) : json_null());
    json_object_set_new(root, "omega", om);
    static const char *axes[] = {"x", "y", "z"};
    json_object_set_new(root, "slice_axis", c->axis >= 0 && c->axis < 3 ? json_string(axes[c->axis]) : json_null());
    json_object_set_new(root, "slices", json_integer((json_int_t)c->slices));
    json_object_set_new(root, "time_s", json_real(secs));
    char *s = json_dumps(root, JSON_INDENT(2) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(10));
    if (s)
        printf("%s\n", s);
    free(s);
    json_decref(root);
}

static void print_text(const check_args *a, const mg_joint *model, double radius, const mg_mill_report *m,
                       const mg_coupling *c, double secs)
{
    printf("%s: method %s at r = %g mm%s, state %g\n", a->file, mg_method_name(a->method), radius,
           (a->method != MG_METHOD_DESIGN || a->exact) ? " (cuts milled as written)"
           : a->no_air                                ? " (cuts opened as drawn)"
                                                      : " (cuts opened, air free)",
           a->key);
    printf("setups:");
    for (size_t k = 0; k < model->nparts; k++)
        printf(" %s %zu", part_name(model, k), mg_part_setups(&model->parts[k]));
    printf("\n");
    printf("\nmillability (eps %g mm): %s\n", m->eps, m->millable ? "millable" : "NOT millable");
    printf("  %-16s %-24s %-9s %12s  %s\n", "part", "cut", "millable", "max dev mm", "worst at (x, y, z)");
    for (size_t k = 0; k < m->ncuts; k++) {
        const mg_cut_mill *cm = &m->cuts[k];
        const mg_cut *cut = &model->parts[cm->part].cuts[cm->cut];
        printf("  %-16s %-24s %-9s %12.4f", part_name(model, cm->part), cut->name ? cut->name : "?",
               cm->millable ? "yes" : "NO", clean(cm->max_deviation));
        if (cm->max_deviation > 0)
            printf("  (%.3f, %.3f, %.3f)", clean(cm->where.x), clean(cm->where.y), clean(cm->where.z));
        printf("\n");
    }
    printf("\ncoupling (mm^3; exact slice-wise, voxel %.4g mm x %d^3 samples in brackets)\n", c->voxel_cell,
           c->voxel_samples);
    printf("  %-16s %-16s %-6s %22s %22s\n", "part a", "part b", "mating", "overlap", "gap");
    for (size_t k = 0; k < c->npairs; k++) {
        const mg_pair_metrics *p = &c->pairs[k];
        printf("  %-16s %-16s %-6s %10.3f [%9.3f] %10.3f [%9.3f]\n", part_name(model, p->a), part_name(model, p->b),
               p->mating ? "yes" : "no", clean(p->overlap), clean(p->voxel_overlap), clean(p->gap), clean(p->voxel_gap));
    }
    printf("\n  overlap   %12.3f [%12.3f]\n", clean(c->overlap), clean(c->voxel_overlap));
    printf("  gap       %12.3f [%12.3f]\n", clean(c->gap), clean(c->voxel_gap));
    printf("  V         %12.3f [%12.3f]\n", clean(c->violation), clean(c->voxel_violation));
    printf("  D         %12.3f [%12.3f]\n", clean(c->deviation), clean(c->voxel_deviation));
    printf("  coupled   %s (V %s tau = %g)\n", c->coupled ? "yes" : "no", c->coupled ? "<" : ">=", c->tau);
    printf("\n%zu slices, voxel grid %d x %d x %d, %.2f s\n", c->slices, c->grid[0], c->grid[1], c->grid[2], secs);
}


/* migumi check --assembly: the assemblability check of the design (dataset.h). */
static int check_assembly(const check_args *a, const mg_joint *j)
{
    mg_assembly_report r;
    mg_error err;
    mg_error_clear(&err);
    double t0 = omp_get_wtime();
    if (mg_assembly_check(j, NULL, &r, &err) != MG_OK)
        return cli_report(&err);
    double secs = omp_get_wtime() - t0;
    const char *pa = r.collision ? part_name(j, r.a) : NULL, *pb = r.collision ? part_name(j, r.b) : NULL;
    if (a->json) {
        json_t *o = json_object();
        json_object_set_new(o, "file", json_string(a->file));
        json_object_set_new(o, "assemblable", json_boolean(r.ok));
        json_object_set_new(o, "has_states", json_boolean(r.has_states));
        json_object_set_new(o, "steps", json_integer((json_int_t)r.steps));
        json_object_set_new(o, "collision", r.collision ? json_pack("{s:f,s:f,s:f,s:s,s:s,s:f}", "from_state", r.from_key,
                                                                    "to_state", r.to_key, "fraction", r.fraction, "a", pa,
                                                                    "b", pb, "overlap_mm3", r.overlap)
                                                        : json_null());
        json_object_set_new(o, "max_overlap_mm3", json_real(clean(r.max_overlap)));
        json_object_set_new(o, "separated", json_boolean(r.separated));
        json_object_set_new(o, "seconds", json_real(secs));
        char *txt = json_dumps(o, JSON_INDENT(2) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(10));
        if (txt)
            printf("%s\n", txt);
        free(txt);
        json_decref(o);
    } else {
        printf("%s: assembly %s (%zu steps, %.2f s)\n", a->file, r.ok ? "ok" : "FAILS", r.steps, secs);
        if (!r.has_states)
            printf("  the joint has no assembly states\n");
        if (r.collision) {
            char where[96];
            mg_assembly_where(&r, where, sizeof where);
            printf("  first collision: %s and %s overlap %.3g mm^3 %s\n", pa, pb, r.overlap, where);
        }
        if (r.has_states && !r.collision && !r.separated) /* a collision stops the check first */
            printf("  at the last state %s and %s are still within %.3g mm\n", part_name(j, r.sep_a),
                   part_name(j, r.sep_b), r.sep_distance);
    }
    return r.ok ? EXIT_OK_ : EXIT_FAIL;
}

/* migumi check --interlock: the free directions of every part (analysis.h). */
static void print_dir_row(const mg_joint *j, const mg_interlock_report *r, const mg_interlock_dir *d)
{
    printf("    (%6.3f, %6.3f, %6.3f)", clean(d->d.x), clean(d->d.y), clean(d->d.z));
    for (size_t k = 0; k < r->opts.nsteps; k++)
        printf(" %10.3f", clean(d->overlap[k]));
    const char *note = d->path ? "path" : d->reverse ? "reverse of path" : "";
    printf("  %-8s %s%s%s\n", d->free ? "free" : d->play ? "play" : "blocked", note, *note && !d->free ? ", " : "",
           d->free ? "" : part_name(j, d->blocker));
}

static int check_interlock(const check_args *a, const mg_joint *j)
{
    if (a->json)
        return cli_usage_error("check", "--interlock has no --json output");
    mg_interlock_report r;
    mg_error err;
    mg_error_clear(&err);
    if (mg_interlock_check(j, a->key, NULL, &r, &err) != MG_OK)
        return cli_report(&err);
    printf("%s: interlock at state %g (design, r = 0): %s\n", a->file, a->key, r.locks ? "locks" : "DOES NOT LOCK");
    for (size_t i = 0; i < r.nparts; i++) {
        const mg_interlock_part *q = &r.parts[i];
        printf("\n  %s: %s, %zu of %zu directions free", part_name(j, i),
               q->loose ? "loose (taken out)" : q->locked ? "locked" : "NOT LOCKED", q->nfree, q->ndirs);
        if (q->has_path)
            printf(", path (%.3f, %.3f, %.3f)%s", clean(q->path.x), clean(q->path.y), clean(q->path.z),
                   q->straight ? " straight" : "");
        else
            printf(", no path (must not move)");
        printf("\n    %-26s", "direction");
        for (size_t k = 0; k < r.opts.nsteps; k++)
            printf("  %5.2g mm^3", r.opts.steps[k]);
        printf("  state    note / blocked by\n");
        for (size_t k = 0; k < q->ndirs; k++)
            if (!q->loose && (q->dirs[k].free || q->dirs[k].play || q->dirs[k].path || q->dirs[k].reverse))
                print_dir_row(j, &r, &q->dirs[k]);
        if (!q->loose)
            printf("    (the directions not listed are blocked)\n");
    }
    bool ok = r.locks;
    mg_interlock_report_free(&r);
    return ok ? EXIT_OK_ : EXIT_FAIL;
}

/* Parse the arguments and load the joint: EXIT_OK_ or the exit code after printing. */
static int parse_and_load(const char *cmd, int argc, char **argv, check_args *a, bool baseline,
                          mg_joint **j)
{
    int rc = parse_args(cmd, argc, argv, a, baseline);
    if (rc == EXIT_OK_)
        rc = cli_load_joint(a->file, &a->sets, j);
    return rc;
}

int cmd_check(int argc, char **argv)
{
    check_args a;
    mg_joint *j = NULL, *model = NULL;
    mg_eval *an = NULL, *des = NULL;
    mg_mill_report m = {0};
    mg_coupling c = {0};
    mg_error err;
    memset(&err, 0, sizeof err);
    int rc = parse_and_load("check", argc, argv, &a, false, &j);
    if (rc != EXIT_OK_)
        goto done;
    if (a.assembly) {
        rc = check_assembly(&a, j);
        goto done;
    }
    if (a.interlock) {
        rc = check_interlock(&a, j);
        goto done;
    }
    if (!cli_has_state(j, a.key)) {
        rc = cli_usage_error("check", "the joint has no state %g", a.key);
        goto done;
    }
    double t0 = omp_get_wtime();
    double radius = isnan(a.radius) ? j->tool_radius : a.radius;
    mg_cut_mode mode = MG_CUTS_OPENED;
    mg_status st;
    if (a.method == MG_METHOD_DESIGN) {
        model = j;
        mode = a.exact ? MG_CUTS_AS_WRITTEN : MG_CUTS_OPENED;
        st = MG_OK;
    } else {
        st = mg_baseline(j, a.method, radius, &model, &err);
        mode = MG_CUTS_AS_WRITTEN;
    }
    mg_eval_opts eo = mg_eval_opts_default();
    eo.radius = isnan(a.radius) ? NAN : radius;
    eo.mode = mode;
    eo.key = a.key;
    eo.air_free = !a.no_air;
    if (!st)
        st = mg_eval_build(model, &eo, &an, &err);
    if (!st)
        st = mg_eval_new(j, 0, MG_CUTS_DESIGN, a.key, &des, &err);
    if (!st)
        st = mg_millability(an, NAN, a.eps, &m, &err);
    mg_coupling_opts o = mg_coupling_opts_default();
    o.tau = a.tau;
    o.voxels = a.voxels;
    o.voxel_samples = a.voxel_samples;
    if (!st)
        st = mg_coupling_compute(an, des, &o, &c, &err);
    double secs = omp_get_wtime() - t0;
    if (st) {
        rc = cli_report(&err);
        goto done;
    }
    if (a.json)
        print_json(&a, model, radius, &m, &c, secs);
    else
        print_text(&a, model, radius, &m, &c, secs);
    /* like a linter: a failed verdict is a failed run, unless --fail-on says otherwise */
    rc = (a.fail_millable && !m.millable) || (a.fail_coupled && !c.coupled) ? EXIT_FAIL : EXIT_OK_;
done:
    mg_mill_report_free(&m);
    mg_coupling_free(&c);
    mg_eval_free(an);
    mg_eval_free(des);
    if (model && model != j)
        mg_joint_free(model);
    mg_joint_free(j);
    cli_sets_free(&a.sets);
    return rc;
}

int cmd_baseline(int argc, char **argv)
{
    check_args a;
    mg_joint *j = NULL, *model = NULL;
    mg_error err;
    memset(&err, 0, sizeof err);
    int rc = parse_and_load("baseline", argc, argv, &a, true, &j);
    if (rc != EXIT_OK_)
        goto done;
    mg_status st = mg_baseline(j, a.method, isnan(a.radius) ? j->tool_radius : a.radius, &model, &err);
    if (!st)
        st = mg_mxg_save(model, a.out, &err);
    if (st) {
        rc = cli_report(&err);
        goto done;
    }
    size_t added = 0;
    for (size_t i = 0; i < model->nparts; i++)
        added += model->parts[i].ncuts - j->parts[i].ncuts;
    fprintf(stderr, "migumi baseline: %s at r = %g mm: wrote %s (%zu extra cut%s)\n", mg_method_name(a.method),
            isnan(a.radius) ? j->tool_radius : a.radius, a.out, added, added == 1 ? "" : "s");
    rc = EXIT_OK_;
done:
    mg_joint_free(model);
    mg_joint_free(j);
    cli_sets_free(&a.sets);
    return rc;
}
