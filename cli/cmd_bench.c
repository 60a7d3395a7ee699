/* migumi validate / gallery / bench: the joint dataset (project issue #7). */
#include "cli.h"

#include "migumi/analysis.h"
#include "migumi/optimize.h"
#include "migumi/render.h"
#include "migumi/solid.h"

#include <jansson.h>
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

const char *const help_validate =
    "usage: migumi validate FILE... [--cell H] [--step S] [--no-assembly] [--json]\n"
    "\n"
    "Check joint designs at r = 0 (every cut as written): every part is non-empty and one\n"
    "6-connected solid, no two parts overlap (< 0.01 mm^3), the parts leave no enclosed\n"
    "void in the union of their stocks (<= 1 mm^3), and the assembly states take the\n"
    "joint apart: every part follows its path through the states in steps of at most S\n"
    "mm without overlapping another part (<= 0.5 mm^3), and at the last state the parts\n"
    "are at least 1 mm apart. 'open gap' is the empty volume inside the joint region\n"
    "(points in two or more stocks) that reaches the outside: reported, not a failure.\n"
    "'locks' is the interlock check of the assembled design (`check --interlock`): every\n"
    "part free only along its assembly path; reported, not a failure.\n"
    "Definitions: include/migumi/analysis.h. FILE may be a directory (every *.mxg in it).\n"
    "\n"
    "  --cell H        voxel cell in mm (default 0.5)\n"
    "  --step S        assembly step in mm (default 0.5)\n"
    "  --no-assembly   skip the assembly check\n"
    "  --json          machine-readable output\n"
    "\n"
    "exit status: 0 all valid, 3 some joint fails (or cannot be read)\n"
    "\n"
    "example: migumi validate joints/\n";

const char *const help_gallery =
    "usage: migumi gallery DIR -o OUTDIR [--size WxH] [--md FILE] [--no-validate]\n"
    "\n"
    "Render every DIR/*.mxg joint (the design, r = 0): assembled and exploded side by side\n"
    "in OUTDIR/<name>.png, and write a Markdown table (name, Japanese name, family, parts,\n"
    "cuts, distinct cut directions, validation result, picture) to FILE (default: OUTDIR\n"
    "with .md appended, pictures linked relative to it).\n"
    "\n"
    "  -o OUTDIR       picture folder (created if missing)\n"
    "  --size WxH      size of each picture (default 640x240: two 320x240 views)\n"
    "  --md FILE       Markdown output (default OUTDIR.md)\n"
    "  --no-validate   leave the validation column out\n"
    "\n"
    "example: migumi gallery joints -o docs/joints\n";

const char *const help_bench =
    "usage: migumi bench DIR [-r R] [--methods design,mo,odf,dogbone,tbone,ours,gradient] [--ablation] [--refine] [--jobs N]\n"
    "                    [--tau T] [--voxels N] [--iterations N] [--init flip|mo|odf] [--json] [--quiet]\n"
    "\n"
    "Run every method on every DIR/*.mxg joint at bit radius R (default 3.175 mm) and\n"
    "evaluate it against the design: millable (every cut, Proposition 1.1) and the\n"
    "coupling volumes V = overlap + gap and D = deviation from the design (mm^3, exact\n"
    "slice-wise), coupled = V < T (default 135 mm^3). Baselines come from\n"
    "`migumi baseline` (design = the file as written) and are evaluated with their cuts\n"
    "milled as written; 'ours' is `migumi optimize` (default: the flip method) and\n"
    "'gradient' the paper's gradient method (`migumi optimize --init odf`). Prints one\n"
    "row per joint and the summary in the form of the paper's Table 1 (%M, %C) and\n"
    "Table 2 (median V, D), with the published numbers beside ours.\n"
    "\n"
    "  -r R            bit radius in mm (default 3.175)\n"
    "  --methods LIST  comma-separated (default: design,mo,odf,dogbone,tbone,ours; 'gradient'\n"
    "                  adds the paper's gradient method, ODF initialisation at r/2: minutes;\n"
    "                  gradient-no-ls|-no-lp|-no-locc|-no-ramp|-no-odf: its ablations)\n"
    "  --refine        'ours' with the refinement (migumi optimize --refine)\n"
    "  --ablation      the paper's Table 2: 'gradient' and its five ablations, median V and D\n"
    "                  beside the paper's values\n"
    "  --jobs N        joints evaluated in parallel (default 1); output order is fixed\n"
    "  --tau T         coupling threshold (default 135 mm^3)\n"
    "  --voxels N      voxel cells across the smallest extent for the coupling's voxel\n"
    "                  metrics (default 32; they are not reported, V and D are exact)\n"
    "  --quiet         no progress lines on stderr\n"
    "  --iterations N  AdamW iterations of 'gradient' (and of 'ours' with --init mo|odf)\n"
    "  --init I        method of 'ours': flip (default), mo or odf (see migumi optimize)\n"
    "  --bits R2       a smaller bit 'ours' (flip) may give a cut that does not fit with R\n"
    "  --json          machine-readable output\n"
    "\n"
    "example: migumi bench joints/ -r 3.175 --jobs 2\n";

/* ------------------------------------------------------------------ shared */

static const char *base_name(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

/* stem of a path: base name without the extension, into buf */
static void stem_of(const char *path, char *buf, size_t cap)
{
    snprintf(buf, cap, "%s", base_name(path));
    char *dot = strrchr(buf, '.');
    if (dot && dot != buf)
        *dot = 0;
}

/* Joints in the order the workers take them: the dearest first (a rough cost, so that
 * the longest joints do not start last and leave one core idle at the end): the file's
 * size, doubled when a cut's direction is not along an axis of its part (every section
 * of such a joint is a boolean: the dovetails of the shiho-ari-tsugi took about twice as
 * long per byte as the others, and started last by size alone); ties in file order. The
 * rows keep the file order. */
typedef struct job {
    long idx;
    long long size;
} job;

static int job_cmp(const void *pa, const void *pb)
{
    const job *a = pa, *b = pb;
    if (a->size != b->size)
        return a->size > b->size ? -1 : 1;
    return (a->idx > b->idx) - (a->idx < b->idx);
}

/* a cut of j whose normal is along none of its part's axes */
static bool has_oblique_cut(const mg_joint *j)
{
    for (size_t k = 0; k < j->nparts; k++)
        for (size_t c = 0; c < j->parts[k].ncuts; c++) {
            mg_vec3 d = j->parts[k].cuts[c].frame.n;
            double m = fmax(fabs(d.x), fmax(fabs(d.y), fabs(d.z))), l = sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
            if (m < (1.0 - 1e-9) * l)
                return true;
        }
    return false;
}

static job *job_order(char **files, size_t n)
{
    job *o = calloc(n ? n : 1, sizeof *o);
    for (size_t i = 0; o && i < n; i++) {
        struct stat sb;
        o[i] = (job){(long)i, stat(files[i], &sb) == 0 ? (long long)sb.st_size : 0};
        mg_error err;
        mg_joint *j = NULL;
        if (mg_mxg_load(files[i], NULL, 0, &j, &err) == MG_OK && has_oblique_cut(j))
            o[i].size *= 2; /* a file that does not load costs its size: its row says why */
        mg_joint_free(j);
    }
    if (o)
        qsort(o, n, sizeof *o, job_cmp);
    return o;
}

static bool is_dir(const char *path)
{
    mg_error e;
    char **v = NULL;
    size_t n = 0;
    if (mg_list_joint_files(path, &v, &n, &e) != MG_OK)
        return false;
    mg_free_joint_files(v, n);
    return true;
}

/* Expand arguments: a directory stands for its *.mxg files. */
static int collect_files(const char *cmd, char **args, int nargs, char ***out, size_t *nout)
{
    char **v = NULL;
    size_t n = 0;
    for (int i = 0; i < nargs; i++) {
        char **sub = NULL;
        size_t ns = 0;
        mg_error e;
        mg_error_clear(&e);
        bool dir = is_dir(args[i]);
        if (dir && mg_list_joint_files(args[i], &sub, &ns, &e) != MG_OK) {
            mg_free_joint_files(v, n);
            return cli_report(&e);
        }
        size_t add = dir ? ns : 1;
        char **nv = realloc(v, (n + add + 1) * sizeof *nv);
        if (!nv) {
            mg_free_joint_files(sub, ns);
            mg_free_joint_files(v, n);
            fprintf(stderr, "migumi %s: out of memory\n", cmd);
            return EXIT_FAIL;
        }
        v = nv;
        if (dir) {
            for (size_t k = 0; k < ns; k++)
                v[n++] = sub[k];
            free(sub);
        } else {
            v[n++] = mg_strdup(args[i]);
        }
    }
    *out = v;
    *nout = n;
    return EXIT_OK_;
}

/* ------------------------------------------------------------------ validate */

static json_t *validation_json(const mg_joint *j, const char *file, const mg_validation *v)
{
    json_t *o = json_object();
    json_object_set_new(o, "file", json_string(file));
    json_object_set_new(o, "ok", json_boolean(v->ok));
    json_object_set_new(o, "reason", json_string(v->reason));
    json_object_set_new(o, "cell_mm", json_real(v->cell));
    json_t *parts = json_array();
    for (size_t p = 0; p < v->nparts; p++) {
        json_t *q = json_object();
        json_object_set_new(q, "name", json_string(j->parts[p].name ? j->parts[p].name : "?"));
        json_object_set_new(q, "volume_mm3", json_real(v->parts[p].volume));
        json_object_set_new(q, "components", json_integer((json_int_t)v->parts[p].components));
        json_object_set_new(q, "stray_mm3", json_real(v->parts[p].stray));
        json_array_append_new(parts, q);
    }
    json_object_set_new(o, "parts", parts);
    json_object_set_new(o, "nonempty", json_boolean(v->nonempty));
    json_object_set_new(o, "connected", json_boolean(v->connected));
    json_object_set_new(o, "overlap_mm3", json_real(v->overlap));
    json_object_set_new(o, "overlap_ok", json_boolean(v->overlap_ok));
    json_object_set_new(o, "envelope_mm3", json_real(v->envelope));
    json_object_set_new(o, "joint_region_mm3", json_real(v->joint_region));
    json_object_set_new(o, "void_mm3", json_real(v->void_volume));
    json_object_set_new(o, "open_gap_mm3", json_real(v->open_gap));
    json_object_set_new(o, "voids_ok", json_boolean(v->voids_ok));
    if (v->assembly_checked) {
        const mg_assembly_report *r = &v->assembly;
        json_t *a = json_object();
        json_object_set_new(a, "ok", json_boolean(r->ok));
        json_object_set_new(a, "has_states", json_boolean(r->has_states));
        json_object_set_new(a, "steps", json_integer((json_int_t)r->steps));
        json_object_set_new(a, "collision", json_boolean(r->collision));
        if (r->collision) {
            json_object_set_new(a, "from_state", json_real(r->from_key));
            json_object_set_new(a, "to_state", json_real(r->to_key));
            json_object_set_new(a, "fraction", json_real(r->fraction));
            json_object_set_new(a, "a", json_string(j->parts[r->a].name));
            json_object_set_new(a, "b", json_string(j->parts[r->b].name));
            json_object_set_new(a, "overlap_mm3", json_real(r->overlap));
        }
        json_object_set_new(a, "max_overlap_mm3", json_real(r->max_overlap));
        json_object_set_new(a, "separated", json_boolean(r->separated));
        json_object_set_new(o, "assembly", a);
    }
    return o;
}

int cmd_validate(int argc, char **argv)
{
    mg_validate_opts vo;
    mg_validate_opts_default(&vo);
    bool json = false;
    char **args = calloc((size_t)argc + 1, sizeof *args);
    int nargs = 0;
    if (!args)
        return EXIT_FAIL;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        bool has = i + 1 < argc;
        if (!strcmp(a, "--cell")) {
            if (!has || !cli_parse_double(argv[++i], &vo.cell) || !(vo.cell >= 0.05)) {
                free(args);
                return cli_usage_error("validate", "--cell needs a size >= 0.05 mm");
            }
        } else if (!strcmp(a, "--step")) {
            if (!has || !cli_parse_double(argv[++i], &vo.assembly.step) || !(vo.assembly.step > 0)) {
                free(args);
                return cli_usage_error("validate", "--step needs a length > 0 in mm");
            }
        } else if (!strcmp(a, "--no-assembly")) {
            vo.skip_assembly = true;
        } else if (!strcmp(a, "--json")) {
            json = true;
        } else if (a[0] == '-' && a[1]) {
            free(args);
            return cli_usage_error("validate", "unknown option '%s'", a);
        } else {
            args[nargs++] = argv[i];
        }
    }
    if (nargs == 0) {
        free(args);
        return cli_usage_error("validate", "missing FILE");
    }
    char **files = NULL;
    size_t nfiles = 0;
    int rc = collect_files("validate", args, nargs, &files, &nfiles);
    free(args);
    if (rc != EXIT_OK_)
        return rc;
    int nfail = 0;
    json_t *root = json ? json_array() : NULL;
    if (!json)
        printf("%-36s %5s %9s %11s %10s %12s %-9s %-5s %s\n", "joint", "parts", "connected", "overlap mm3",
               "void mm3", "open gap mm3", "assembly", "locks", "result");
    for (size_t f = 0; f < nfiles; f++) {
        mg_joint *j = NULL;
        char stem[256];
        stem_of(files[f], stem, sizeof stem);
        if (cli_load_joint(files[f], NULL, &j) != EXIT_OK_) {
            nfail++;
            if (!json)
                printf("%-36s %5s %9s %11s %10s %12s %-9s %-5s %s\n", stem, "-", "-", "-", "-", "-", "-", "-", "FAIL (cannot read)");
            continue;
        }
        mg_validation v;
        mg_error err;
        mg_error_clear(&err);
        mg_status st = mg_validate_joint(j, &vo, &v, &err);
        if (st) {
            nfail++;
            char line[1200];
            mg_error_format(&err, line, sizeof line);
            if (!json)
                printf("%-36s %5zu %9s %11s %10s %12s %-9s %-5s FAIL (%s)\n", stem, j->nparts, "-", "-", "-", "-", "-", "-", line);
            mg_joint_free(j);
            continue;
        }
        if (!v.ok)
            nfail++;
        /* reported, not failed: the interlock check of the assembled design (analysis.h) */
        mg_interlock_report ir;
        const char *locks = mg_interlock_check(j, 0, NULL, &ir, &err) ? "error" : ir.locks ? "yes" : "NO";
        mg_interlock_report_free(&ir);
        if (json) {
            json_t *o = validation_json(j, files[f], &v);
            json_object_set_new(o, "locks", json_string(locks));
            json_array_append_new(root, o);
        } else {
            const char *asmtxt = vo.skip_assembly ? "skipped"
                                 : !v.assembly.has_states ? "no states"
                                 : v.assembly.collision  ? "collides"
                                 : !v.assembly.separated ? "stuck"
                                                         : "ok";
            printf("%-36s %5zu %9s %11.4f %10.3f %12.3f %-9s %-5s %s%s%s\n", stem, j->nparts,
                   v.connected && v.nonempty ? "yes" : "NO", v.overlap, v.void_volume, v.open_gap, asmtxt, locks,
                   v.ok ? "ok" : "FAIL: ", v.ok ? "" : v.reason, "");
        }
        mg_joint_free(j);
    }
    if (json) {
        char *s = json_dumps(root, JSON_INDENT(2) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(8));
        if (s)
            printf("%s\n", s);
        free(s);
        json_decref(root);
    } else {
        printf("\n%zu joint%s, %d failing\n", nfiles, nfiles == 1 ? "" : "s", nfail);
    }
    mg_free_joint_files(files, nfiles);
    return nfail ? EXIT_BADINPUT : EXIT_OK_;
}

/* ------------------------------------------------------------------ gallery */

/* Render assembled and exploded design views side by side into one image. */
static mg_status render_pair(const mg_joint *j, int w, int h, mg_image *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    mg_eval *s = NULL;
    mg_status st = mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &s, err);
    if (st)
        return st;
    int half = w / 2;
    mg_render_opts ro = mg_render_opts_default();
    ro.width = half;
    ro.height = h;
    mg_image a = {0}, b = {0};
    st = mg_render_eval(s, &ro, &a, err);
    if (!st) {
        ro.exploded = true;
        st = mg_render_eval(s, &ro, &b, err);
    }
    if (!st) {
        out->w = 2 * half;
        out->h = h;
        out->rgb = malloc((size_t)out->w * (size_t)h * 3);
        if (!out->rgb) {
            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        } else {
            for (int y = 0; y < h; y++) {
                memcpy(out->rgb + ((size_t)y * (size_t)out->w) * 3, a.rgb + (size_t)y * (size_t)half * 3,
                       (size_t)half * 3);
                memcpy(out->rgb + ((size_t)y * (size_t)out->w + (size_t)half) * 3,
                       b.rgb + (size_t)y * (size_t)half * 3, (size_t)half * 3);
            }
        }
    }
    mg_image_free(&a);
    mg_image_free(&b);
    mg_eval_free(s);
    return st;
}

static void md_escape(mg_buf *b, const char *s)
{
    for (; s && *s; s++) {
        if (*s == '|')
            mg_buf_append(b, "\\|", 2);
        else if (*s == '\n')
            mg_buf_append(b, " ", 1);
        else
            mg_buf_append(b, s, 1);
    }
}

/* The joints that have a crop of the paper's dataset figure beside their pictures
 * (OUTDIR/figure-NAME.png, put there by hand, issue #16): a second table with the two. */
static void figure_section(mg_buf *md, const char *od, const char *rel, char **files, size_t nfiles)
{
    bool any = false;
    for (size_t f = 0; f < nfiles; f++) {
        char stem[256], fig[1400];
        stem_of(files[f], stem, sizeof stem);
        snprintf(fig, sizeof fig, "%s/figure-%s.png", od, stem);
        FILE *fp = fopen(fig, "rb");
        if (!fp)
            continue;
        fclose(fp);
        if (!any)
            mg_buf_printf(md, "\n## Beside the paper's figure\n\n"
                              "Joints with a crop of their cell of the paper's dataset figure (`%s/figure-*.png`,\n"
                              "from `full_dataset.png`, MIT licence, see docs/joints-notes.md): ours (design, assembled\n"
                              "and exploded) on the left, the paper's render on the right.\n\n"
                              "| joint | ours | paper's figure |\n|---|---|---|\n", rel);
        any = true;
        mg_buf_printf(md, "| %s | ![%s](%s/%s.png) | ![figure %s](%s/figure-%s.png) |\n", stem, stem, rel, stem, stem,
                      rel, stem);
    }
}

int cmd_gallery(int argc, char **argv)
{
    const char *dir = NULL, *outdir = NULL, *mdpath = NULL;
    int w = 640, h = 240;
    bool validate = true;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        bool has = i + 1 < argc;
        if (!strcmp(a, "-o") || !strcmp(a, "--output")) {
            if (!has)
                return cli_usage_error("gallery", "-o needs a folder");
            outdir = argv[++i];
        } else if (!strcmp(a, "--md")) {
            if (!has)
                return cli_usage_error("gallery", "--md needs a file name");
            mdpath = argv[++i];
        } else if (!strcmp(a, "--size")) {
            char tail = 0;
            if (!has || sscanf(argv[++i], "%dx%d%c", &w, &h, &tail) != 2 || w < 32 || h < 16 ||
                w > CLI_MAX_IMAGE_SIDE || h > CLI_MAX_IMAGE_SIDE || (long)w * h > CLI_MAX_IMAGE_PIXELS)
                return cli_usage_error("gallery", "--size needs WxH (W in [32, %d], H in [16, %d], W*H <= %ld)",
                                       CLI_MAX_IMAGE_SIDE, CLI_MAX_IMAGE_SIDE, CLI_MAX_IMAGE_PIXELS);
        } else if (!strcmp(a, "--no-validate")) {
            validate = false;
        } else {
            int rc = cli_take_arg("gallery", a, &dir, "DIR");
            if (rc != EXIT_OK_)
                return rc;
        }
    }
    if (!dir)
        return cli_usage_error("gallery", "missing DIR");
    if (!outdir)
        return cli_usage_error("gallery", "missing -o OUTDIR");
    mg_error err;
    mg_error_clear(&err);
    char **files = NULL;
    size_t nfiles = 0;
    if (mg_list_joint_files(dir, &files, &nfiles, &err) != MG_OK)
        return cli_report(&err);
    if (mg_make_dirs(outdir, &err) != MG_OK) {
        mg_free_joint_files(files, nfiles);
        return cli_report(&err);
    }
    /* Markdown path and the picture folder relative to it */
    char mdbuf[1100], od[1024];
    snprintf(od, sizeof od, "%s", outdir);
    size_t ol = strlen(od);
    while (ol > 1 && od[ol - 1] == '/')
        od[--ol] = 0;
    if (!mdpath) {
        snprintf(mdbuf, sizeof mdbuf, "%s.md", od);
        mdpath = mdbuf;
    }
    const char *rel = base_name(od);
    mg_buf md = {0};
    mg_buf_printf(&md, "# The joint dataset\n\n"
                       "Generated by `make gallery` (`migumi gallery %s -o %s`); do not edit by hand.\n"
                       "Each picture shows the design (r = 0) assembled (left) and exploded along its last\n"
                       "assembly state (right). *Cuts* counts the cuts of all parts, *dirs* the distinct\n"
                       "cut normals (tool directions). *Valid* is `migumi validate` (connected parts, no\n"
                       "overlap, no enclosed void, assemblable; definitions in include/migumi/analysis.h).\n\n",
                  dir, od);
    mg_buf_printf(&md, "| joint | Japanese | family | parts | cuts | dirs |%s picture |\n", validate ? " valid |" : "");
    mg_buf_printf(&md, "|---|---|---|---|---|---|%s---|\n", validate ? "---|" : "");
    int rc = EXIT_OK_;
    size_t nok = 0;
    for (size_t f = 0; f < nfiles; f++) {
        char stem[256];
        stem_of(files[f], stem, sizeof stem);
        mg_joint *j = NULL;
        if (cli_load_joint(files[f], NULL, &j) != EXIT_OK_) {
            rc = EXIT_BADINPUT;
            continue;
        }
        char png[1400];
        snprintf(png, sizeof png, "%s/%s.png", od, stem);
        mg_image im = {0};
        mg_status st = render_pair(j, w, h, &im, &err);
        if (!st)
            st = mg_image_write_png(&im, png, &err);
        mg_image_free(&im);
        if (st) {
            rc = cli_report(&err);
            mg_joint_free(j);
            continue;
        }
        const char *valid = "";
        char vbuf[320];
        if (validate) {
            mg_validation v;
            mg_error verr;
            mg_error_clear(&verr);
            if (mg_validate_joint(j, NULL, &v, &verr) != MG_OK) {
                mg_error_format(&verr, vbuf, sizeof vbuf);
                valid = vbuf;
            } else if (v.ok) {
                valid = "yes";
            } else {
                snprintf(vbuf, sizeof vbuf, "**no**: %s", v.reason);
                valid = vbuf;
            }
        }
        mg_buf_printf(&md, "| %s | ", j->meta.name ? j->meta.name : stem);
        md_escape(&md, j->meta.japanese ? j->meta.japanese : "");
        mg_buf_printf(&md, " | ");
        md_escape(&md, j->meta.family ? j->meta.family : "");
        mg_buf_printf(&md, " | %zu | %zu | %zu | ", j->nparts, mg_joint_cut_count(j), mg_joint_directions(j));
        if (validate) {
            md_escape(&md, valid);
            mg_buf_printf(&md, " | ");
        }
        mg_buf_printf(&md, "![%s](%s/%s.png) |\n", stem, rel, stem);
        printf("%s\n", png);
        nok++;
        mg_joint_free(j);
    }
    figure_section(&md, od, rel, files, nfiles);
    if (md.failed) {
        fprintf(stderr, "migumi gallery: out of memory\n");
        rc = EXIT_FAIL;
    } else if (mg_write_file_atomic(mdpath, md.data, md.len, &err) != MG_OK) {
        rc = cli_report(&err);
    } else {
        printf("%s: %zu joint%s\n", mdpath, nok, nok == 1 ? "" : "s");
    }
    mg_buf_free(&md);
    mg_free_joint_files(files, nfiles);
    return rc;
}

/* ------------------------------------------------------------------ bench */














static void fmt_num(char *buf, size_t cap, double v, const char *fmt)
{
    if (isnan(v))
        snprintf(buf, cap, "-");
    else
        snprintf(buf, cap, fmt, v);
}

static void print_bench_text(const mg_bench_row *rows, size_t n, const mg_bench_opts *ba)
{
    printf("migumi bench: %zu joints at r = %g mm, tau = %g mm^3 (V, D in mm^3; M = millable, C = coupled,\n"
           "A = assembles, F = fits = A and C; S = setups summed over the parts, B = bits)\n\n",
           n,
           ba->radius, ba->tau > 0 ? ba->tau : MG_TAU_DEFAULT);
    printf("%-34s", "joint");
    for (int m = 0; m < MG_BENCH_COUNT; m++)
        if (ba->want[m])
            printf(" | %-40s", mg_bench_method_name(m));
    printf("\n%-34s", "");
    for (int m = 0; m < MG_BENCH_COUNT; m++)
        if (ba->want[m])
            printf(" | %10s %10s %4s %3s %1s %7s", "V", "D", "MCAF", "S", "B", "time s");
    printf("\n");
    for (size_t i = 0; i < n; i++) {
        printf("%-34s", rows[i].name);
        for (int m = 0; m < MG_BENCH_COUNT; m++) {
            const mg_bench_cell *c = &rows[i].m[m];
            if (!c->run)
                continue;
            if (c->ok)
                printf(" | %10.2f %10.2f %c%c%c%c %3zu %1zu %7.2f", c->V, c->D, c->millable ? 'M' : '-',
                       c->coupled ? 'C' : '-', c->assembles ? 'A' : '-', c->fits ? 'F' : '-', c->setups, c->bits,
                       c->secs);
            else
                printf(" | %-32s %7.2f", c->unavailable ? "unavailable" : "error", c->secs);
        }
        printf("\n");
    }
    bool any_eg = false;
    for (size_t i = 0; i < n; i++)
        if (rows[i].end_grain[0]) {
            if (!any_eg)
                printf("\nend-grain setups allowed by the joint file (`allow end_grain`):\n");
            any_eg = true;
            printf("  %s: %s\n", rows[i].name, rows[i].end_grain);
        }
    bool any_err = false;
    for (size_t i = 0; i < n; i++)
        for (int m = 0; m < MG_BENCH_COUNT; m++)
            if (rows[i].m[m].run && !rows[i].m[m].ok) {
                if (!any_err)
                    printf("\nerrors / unavailable:\n");
                any_err = true;
                printf("  %s %s: %s\n", rows[i].name, mg_bench_method_name(m), rows[i].m[m].error);
            }
    printf("\nsummary (ours | paper; %%M, %%C over all joints, errors count as neither; medians over the\n"
           "evaluated joints; paper: Table 1 %%M, %%C_tau, Table 2 median V, D of the full method)\n");
    printf("%-16s %5s %5s | %7s %7s | %7s %7s | %7s %7s | %10s %10s | %10s %10s | %9s\n", "method", "runs", "errs", "%M",
           "paper", "%C", "paper", "%A", "%fits", "median V", "paper", "median D", "paper", "total s");
    for (int m = 0; m < MG_BENCH_COUNT; m++) {
        if (!ba->want[m])
            continue;
        mg_bench_summary s;
        mg_bench_summarise(rows, n, m, &s);
        double pm, pc, pv, pd;
        mg_bench_paper_values(m, &pm, &pc, &pv, &pd);
        char a[6][32];
        if (s.evaluated == 0) {
            printf("%-16s %5zu %5zu | %7s %7s | %7s %7s | %7s %7s | %10s %10s | %10s %10s | %9.2f  unavailable\n",
                   mg_bench_method_name(m), s.n, s.failed, "-", "", "-", "", "-", "-", "-", "", "-", "", s.total);
            continue;
        }
        fmt_num(a[0], 32, pm, "%.2f");
        fmt_num(a[1], 32, pc, "%.2f");
        fmt_num(a[2], 32, pv, "%.2f");
        fmt_num(a[3], 32, pd, "%.2f");
        fmt_num(a[4], 32, s.medV, "%.2f");
        fmt_num(a[5], 32, s.medD, "%.2f");
        printf("%-16s %5zu %5zu | %7.2f %7s | %7.2f %7s | %7.2f %7.2f | %10s %10s | %10s %10s | %9.2f\n",
               mg_bench_method_name(m), s.n, s.failed, 100.0 * (double)s.millable / (double)s.n, a[0],
               100.0 * (double)s.coupled / (double)s.n, a[1], 100.0 * (double)s.assembles / (double)s.n,
               100.0 * (double)s.fits / (double)s.n, a[4], a[2], a[5], a[3], s.total);
    }
}

/* The paper's Table 2 form: median V and D of the full method and of each ablation. */
static void print_ablation(const mg_bench_row *rows, size_t n)
{
    printf("\nablation (paper Table 2 form; V, D medians in mm^3 over the evaluated joints)\n");
    printf("%-18s | %10s %10s | %10s %10s | %6s\n", "variant", "median V", "paper", "median D", "paper", "%C");
    for (int m = MG_BENCH_GRADIENT; m <= MG_BENCH_GRAD_NO_ODF; m++) {
        mg_bench_summary s;
        mg_bench_summarise(rows, n, m, &s);
        double pm, pc, pv, pd;
        mg_bench_paper_values(m, &pm, &pc, &pv, &pd);
        char a[4][32];
        fmt_num(a[0], 32, s.medV, "%.2f");
        fmt_num(a[1], 32, pv, "%.2f");
        fmt_num(a[2], 32, s.medD, "%.2f");
        fmt_num(a[3], 32, pd, "%.2f");
        printf("%-18s | %10s %10s | %10s %10s | %6.2f\n", m == MG_BENCH_GRADIENT ? "full method" : mg_bench_method_name(m),
               a[0], a[1], a[2], a[3], s.n ? 100.0 * (double)s.coupled / (double)s.n : 0.0);
    }
}

static void print_bench_json(const mg_bench_row *rows, size_t n, const mg_bench_opts *ba)
{
    json_t *root = json_object();
    json_object_set_new(root, "radius_mm", json_real(ba->radius));
    json_object_set_new(root, "tau_mm3", json_real(ba->tau > 0 ? ba->tau : MG_TAU_DEFAULT));
    json_t *jr = json_array();
    for (size_t i = 0; i < n; i++) {
        json_t *o = json_object();
        json_object_set_new(o, "joint", json_string(rows[i].name));
        if (rows[i].end_grain[0])
            json_object_set_new(o, "end_grain_allowed", json_string(rows[i].end_grain));
        for (int m = 0; m < MG_BENCH_COUNT; m++) {
            const mg_bench_cell *c = &rows[i].m[m];
            if (!c->run)
                continue;
            json_t *q = json_object();
            json_object_set_new(q, "ok", json_boolean(c->ok));
            if (c->ok) {
                json_object_set_new(q, "V_mm3", json_real(c->V));
                json_object_set_new(q, "D_mm3", json_real(c->D));
                json_object_set_new(q, "millable", json_boolean(c->millable));
                json_object_set_new(q, "coupled", json_boolean(c->coupled));
                json_object_set_new(q, "assembles", json_boolean(c->assembles));
                json_object_set_new(q, "fits", json_boolean(c->fits));
                json_object_set_new(q, "setups", json_integer((json_int_t)c->setups));
                json_object_set_new(q, "bits", json_integer((json_int_t)c->bits));
            } else {
                json_object_set_new(q, "unavailable", json_boolean(c->unavailable));
                json_object_set_new(q, "error", json_string(c->error));
            }
            json_object_set_new(q, "time_s", json_real(c->secs));
            json_object_set_new(o, mg_bench_method_name(m), q);
        }
        json_array_append_new(jr, o);
    }
    json_object_set_new(root, "joints", jr);
    json_t *sum = json_object();
    for (int m = 0; m < MG_BENCH_COUNT; m++) {
        if (!ba->want[m])
            continue;
        mg_bench_summary s;
        mg_bench_summarise(rows, n, m, &s);
        double pm, pc, pv, pd;
        mg_bench_paper_values(m, &pm, &pc, &pv, &pd);
        json_t *q = json_object();
        json_object_set_new(q, "runs", json_integer((json_int_t)s.n));
        json_object_set_new(q, "errors", json_integer((json_int_t)s.failed));
        json_object_set_new(q, "available", json_boolean(s.evaluated > 0));
        json_object_set_new(q, "percent_millable", s.n ? json_real(100.0 * (double)s.millable / (double)s.n) : json_null());
        json_object_set_new(q, "percent_coupled", s.n ? json_real(100.0 * (double)s.coupled / (double)s.n) : json_null());
        json_object_set_new(q, "percent_assembles", s.n ? json_real(100.0 * (double)s.assembles / (double)s.n) : json_null());
        json_object_set_new(q, "percent_fits", s.n ? json_real(100.0 * (double)s.fits / (double)s.n) : json_null());
        json_object_set_new(q, "median_V_mm3", isnan(s.medV) ? json_null() : json_real(s.medV));
        json_object_set_new(q, "median_D_mm3", isnan(s.medD) ? json_null() : json_real(s.medD));
        json_object_set_new(q, "total_time_s", json_real(s.total));
        json_t *p = json_object();
        json_object_set_new(p, "percent_millable", isnan(pm) ? json_null() : json_real(pm));
        json_object_set_new(p, "percent_coupled", isnan(pc) ? json_null() : json_real(pc));
        json_object_set_new(p, "median_V_mm3", isnan(pv) ? json_null() : json_real(pv));
        json_object_set_new(p, "median_D_mm3", isnan(pd) ? json_null() : json_real(pd));
        json_object_set_new(q, "paper", p);
        json_object_set_new(sum, mg_bench_method_name(m), q);
    }
    json_object_set_new(root, "summary", sum);
    char *s = json_dumps(root, JSON_INDENT(2) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(10));
    if (s)
        printf("%s\n", s);
    free(s);
    json_decref(root);
}

static bool parse_methods(const char *list, bool want[MG_BENCH_COUNT])
{
    for (int m = 0; m < MG_BENCH_COUNT; m++)
        want[m] = false;
    const char *p = list;
    bool any = false;
    while (*p) {
        const char *e = strchr(p, ',');
        size_t l = e ? (size_t)(e - p) : strlen(p);
        bool found = false;
        for (int m = 0; m < MG_BENCH_COUNT; m++)
            if (strlen(mg_bench_method_name(m)) == l && !strncmp(p, mg_bench_method_name(m), l)) {
                want[m] = found = any = true;
            }
        if (!found)
            return false;
        p += l;
        if (*p == ',')
            p++;
    }
    return any;
}

int cmd_bench(int argc, char **argv)
{
    mg_bench_opts ba = mg_bench_opts_default();
    const char *dir = NULL;
    int jobs = 1;
    bool json = false, quiet = false, ablation = false;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        bool has = i + 1 < argc;
        if (!strcmp(a, "--quiet")) {
            quiet = true;
            continue;
        }
        if (!strcmp(a, "-r") || !strcmp(a, "--radius")) {
            if (!has || !cli_parse_radius(argv[++i], &ba.radius) || !(ba.radius > 0))
                return cli_usage_error("bench", "%s needs a radius in (0, %g] mm", a, MG_MAX_RADIUS);
        } else if (!strcmp(a, "--methods")) {
            if (!has || !parse_methods(argv[++i], ba.want))
                return cli_usage_error("bench", "--methods needs a list of design,mo,odf,dogbone,tbone,ours");
        } else if (!strcmp(a, "--jobs") || !strcmp(a, "-j")) {
            if (!has || !cli_parse_int(argv[++i], 1, 256, &jobs))
                return cli_usage_error("bench", "--jobs needs an integer in [1, 256]");
        } else if (!strcmp(a, "--tau")) {
            if (!has || !cli_parse_double(argv[++i], &ba.tau) || !(ba.tau > 0))
                return cli_usage_error("bench", "--tau needs a volume > 0 in mm^3");
        } else if (!strcmp(a, "--voxels")) {
            if (!has || !cli_parse_int(argv[++i], 4, (int)CLI_VOXEL_BUDGET / MG_VOXEL_SAMPLES_DEFAULT, &ba.voxels))
                return cli_usage_error("bench", "--voxels needs an integer in [4, %d] (the check budget "
                                       "at the default --voxel-samples)", (int)CLI_VOXEL_BUDGET / MG_VOXEL_SAMPLES_DEFAULT);
        } else if (!strcmp(a, "--iterations")) {
            if (!has || !cli_parse_int(argv[++i], 1, CLI_MAX_ITERATIONS, &ba.iterations))
                return cli_usage_error("bench", "--iterations needs an integer in [1, 100000]");
        } else if (!strcmp(a, "--init")) {
            if (!has || !mg_opt_method_parse(argv[i + 1], &ba.init))
                return cli_usage_error("bench", "--init expects flip, mo or odf");
            i++;
        } else if (!strcmp(a, "--bits")) {
            if (!has || !cli_parse_double(argv[++i], &ba.bit) || !(ba.bit > 0.0))
                return cli_usage_error("bench", "--bits expects a positive radius in mm");
        } else if (!strcmp(a, "--json")) {
            json = true;
        } else if (!strcmp(a, "--refine")) {
            ba.refine = true;
        } else if (!strcmp(a, "--ablation")) {
            ablation = true;
            for (int m = 0; m < MG_BENCH_COUNT; m++)
                ba.want[m] = m >= MG_BENCH_GRADIENT && m <= MG_BENCH_GRAD_NO_ODF;
        } else {
            int rc = cli_take_arg("bench", a, &dir, "DIR");
            if (rc != EXIT_OK_)
                return rc;
        }
    }
    if (!dir)
        return cli_usage_error("bench", "missing DIR");
    mg_error err;
    mg_error_clear(&err);
    char **files = NULL;
    size_t n = 0;
    if (mg_list_joint_files(dir, &files, &n, &err) != MG_OK)
        return cli_report(&err);
    if (n == 0) {
        fprintf(stderr, "migumi bench: no .mxg files in %s\n", dir);
        mg_free_joint_files(files, n);
        return EXIT_BADINPUT;
    }
    mg_bench_row *rows = calloc(n, sizeof *rows);
    job *order = job_order(files, n);
    if (!rows || !order) {
        free(rows);
        free(order);
        mg_free_joint_files(files, n);
        return EXIT_FAIL;
    }
    double t0 = omp_get_wtime();
    long nl = (long)n;
#pragma omp parallel for schedule(dynamic, 1) num_threads(jobs)
    for (long q = 0; q < nl; q++) {
        long i = order[q].idx;
        mg_bench_joint_file(files[i], &ba, &rows[i]);
        if (!quiet) {
            double secs = 0;
            for (int m = 0; m < MG_BENCH_COUNT; m++)
                secs += rows[i].m[m].secs;
#pragma omp critical(bench_progress)
            fprintf(stderr, "migumi bench: %s done (%.1f s)\n", rows[i].name, secs);
        }
    }
    double wall = omp_get_wtime() - t0;
    if (json)
        print_bench_json(rows, n, &ba);
    else {
        print_bench_text(rows, n, &ba);
        if (ablation)
            print_ablation(rows, n);
        printf("\nwall clock %.2f s with --jobs %d\n", wall, jobs);
    }
    free(rows);
    free(order);
    mg_free_joint_files(files, n);
    return EXIT_OK_;
}
